//! Turbine models: power and thrust curves (tables, or IEA 37's cube law), read from YAML,
//! with PyWake's yaw model.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{ensure_finite, read_yaml, Error, Result};
use crate::limits;

/// A turbine type as data: rotor size and its power and thrust curves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TurbineFile", into = "TurbineFile")]
pub struct Turbine {
    pub name: String,
    /// Rotor diameter [m].
    pub diameter: f64,
    /// Hub height [m].
    pub hub_height: f64,
    pub curves: Curves,
}

/// How a turbine's power and thrust follow the wind speed on its rotor axis.
#[derive(Debug, Clone, PartialEq)]
pub enum Curves {
    /// Tabulated curves (PyWake's `PowerCtTabular`), as the V80's.
    Table(Tables),
    /// A cube law of power and a constant thrust (PyWake's `CubePowerSimpleCt` with no idle
    /// thrust), as IEA Wind Task 37's 3.35 MW turbine is defined.
    Cubic(CubicCurve),
}

/// Power and thrust tables, interpolated linearly and clamped at both ends as `numpy.interp`
/// does in PyWake: below the first speed the first entry applies, above the last the last
/// entry (so there is no cut-out unless the table has one).
#[derive(Debug, Clone, PartialEq)]
pub struct Tables {
    /// Wind speeds [m/s], strictly increasing.
    pub ws: Vec<f64>,
    /// Electrical power [W] at each speed.
    pub power: Vec<f64>,
    /// Thrust coefficient [-] at each speed.
    pub ct: Vec<f64>,
}

/// Power rated·((u − cut_in)/(rated_speed − cut_in))³ above cut-in, capped at rated, zero
/// above cut-out; thrust `ct` at every speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CubicCurve {
    /// [m/s]
    pub cut_in: f64,
    pub rated_speed: f64,
    pub cut_out: f64,
    /// [W]
    pub rated_power: f64,
    /// [-]
    pub ct: f64,
}

/// A turbine file's keys: `ws`, `power` and `ct` tables, or a `cubic` curve.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TurbineFile {
    name: String,
    diameter: f64,
    hub_height: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    ws: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    power: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    ct: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cubic: Option<CubicCurve>,
}

impl TryFrom<TurbineFile> for Turbine {
    type Error = String;

    fn try_from(f: TurbineFile) -> std::result::Result<Self, String> {
        let curves = match (f.ws, f.power, f.ct, f.cubic) {
            (Some(ws), Some(power), Some(ct), None) => Curves::Table(Tables { ws, power, ct }),
            (None, None, None, Some(cubic)) => Curves::Cubic(cubic),
            (None, None, None, None) => {
                return Err("needs its curves: ws, power and ct tables, or a cubic curve".into())
            }
            (_, _, _, Some(_)) => {
                return Err("gives a cubic curve and tables: give one or the other".into())
            }
            (ws, power, _, None) => {
                let missing = if ws.is_none() {
                    "ws"
                } else if power.is_none() {
                    "power"
                } else {
                    "ct"
                };
                return Err(format!("has tables but no {missing} table"));
            }
        };
        Ok(Turbine {
            name: f.name,
            diameter: f.diameter,
            hub_height: f.hub_height,
            curves,
        })
    }
}

impl From<Turbine> for TurbineFile {
    fn from(t: Turbine) -> Self {
        let (ws, power, ct, cubic) = match t.curves {
            Curves::Table(Tables { ws, power, ct }) => (Some(ws), Some(power), Some(ct), None),
            Curves::Cubic(c) => (None, None, None, Some(c)),
        };
        TurbineFile {
            name: t.name,
            diameter: t.diameter,
            hub_height: t.hub_height,
            ws,
            power,
            ct,
            cubic,
        }
    }
}

/// Power and thrust of one turbine at one operating point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatingPoint {
    /// Electrical power [W].
    pub power: f64,
    /// Thrust coefficient after the yaw reduction [-].
    pub ct: f64,
}

impl Turbine {
    /// The Vestas V80 as shipped in `config/turbines/v80.yaml`, built in so that
    /// examples and tests need no file.
    pub fn v80() -> Self {
        serde_norway::from_str(include_str!("../../config/turbines/v80.yaml"))
            .expect("built-in V80 table parses")
    }

    /// A turbine with tabulated curves.
    pub fn tabulated(
        name: &str,
        diameter: f64,
        hub_height: f64,
        ws: Vec<f64>,
        power: Vec<f64>,
        ct: Vec<f64>,
    ) -> Self {
        Turbine {
            name: name.into(),
            diameter,
            hub_height,
            curves: Curves::Table(Tables { ws, power, ct }),
        }
    }

    /// Loads and validates a turbine YAML file.
    pub fn load(path: &Path) -> Result<Self> {
        let turbine: Turbine = read_yaml(path)?;
        turbine.validate().map_err(|e| e.within(path.display()))?;
        Ok(turbine)
    }

    /// Checks the curves: tables of the same lengths, finite, speeds strictly increasing,
    /// no negatives, ct within [`limits::THRUST`]; a cubic curve's speeds in order.
    pub fn validate(&self) -> Result<()> {
        limits::POSITIVE.check("diameter", self.diameter)?;
        limits::POSITIVE.check("hub_height", self.hub_height)?;
        match &self.curves {
            Curves::Table(t) => t.validate(),
            Curves::Cubic(c) => c.validate(),
        }
    }

    /// The tables, for what reads them as such (a cubic curve has none).
    pub fn tables(&self) -> Option<&Tables> {
        match &self.curves {
            Curves::Table(t) => Some(t),
            Curves::Cubic(_) => None,
        }
    }

    /// The speeds the curves are defined over [m/s]: a table's first and last, a cubic
    /// curve's cut-in and cut-out.
    pub fn speed_range(&self) -> (f64, f64) {
        match &self.curves {
            Curves::Table(t) => (t.ws[0], t.ws[t.ws.len() - 1]),
            Curves::Cubic(c) => (c.cut_in, c.cut_out),
        }
    }

    /// The ct curve as a table (a cubic curve's constant ct, at its cut-in and cut-out:
    /// clamped, that is the same ct everywhere).
    pub fn ct_table(&self) -> (Vec<f64>, Vec<f64>) {
        match &self.curves {
            Curves::Table(t) => (t.ws.clone(), t.ct.clone()),
            Curves::Cubic(c) => (vec![c.cut_in, c.cut_out], vec![c.ct, c.ct]),
        }
    }

    /// The most power any speed gives [W].
    pub fn rated_power(&self) -> f64 {
        match &self.curves {
            Curves::Table(t) => t.power.iter().copied().fold(0.0, f64::max),
            Curves::Cubic(c) => c.rated_power,
        }
    }

    /// The largest thrust coefficient (bounds the wake's width and deflection).
    pub fn max_ct(&self) -> f64 {
        match &self.curves {
            Curves::Table(t) => t.ct.iter().copied().fold(0.0, f64::max),
            Curves::Cubic(c) => c.ct,
        }
    }

    /// Power [W] and yaw-reduced thrust coefficient for effective wind speed `ws_eff` [m/s]
    /// and yaw misalignment whose cosine is `cos_yaw` (PyWake's `SimpleYawModel`, exponent 2):
    /// the curves are read at the speed projected on the rotor axis, and ct is scaled by cos².
    pub fn operating_point(&self, ws_eff: f64, cos_yaw: f64) -> OperatingPoint {
        let u = ws_eff * cos_yaw;
        let ct = match &self.curves {
            Curves::Table(t) => interp(u, &t.ws, &t.ct),
            Curves::Cubic(c) => c.ct,
        };
        OperatingPoint {
            power: self.power(u),
            ct: ct * cos_yaw * cos_yaw,
        }
    }

    /// The power curve [W] at `u` [m/s] on the rotor axis.
    pub fn power(&self, u: f64) -> f64 {
        match &self.curves {
            Curves::Table(t) => interp(u, &t.ws, &t.power),
            Curves::Cubic(c) => c.power(u),
        }
    }

    /// The most power [W] that any effective wind speed up to `ws_eff` gives, with the yaw
    /// projection as in [`Self::operating_point`]. Wakes only slow the wind, so this bounds a
    /// waked turbine's power; it is the power at `ws_eff` itself unless the curve falls
    /// somewhere below it (a cut-out).
    pub fn max_power_up_to(&self, ws_eff: f64, cos_yaw: f64) -> f64 {
        let u = ws_eff * cos_yaw;
        match &self.curves {
            Curves::Table(t) => {
                t.ws.iter()
                    .zip(&t.power)
                    .take_while(|(w, _)| **w <= u)
                    .map(|(_, p)| *p)
                    .fold(interp(u, &t.ws, &t.power), f64::max)
            }
            Curves::Cubic(c) if u > c.cut_out => c.rated_power,
            Curves::Cubic(c) => c.power(u),
        }
    }
}

impl Tables {
    fn validate(&self) -> Result<()> {
        if self.ws.len() < 2 {
            return Err(Error::invalid("ws", "the table needs at least two speeds"));
        }
        for (name, table) in [("power", &self.power), ("ct", &self.ct)] {
            if table.len() != self.ws.len() {
                return Err(Error::invalid(
                    name,
                    format!("has {} entries but ws has {}", table.len(), self.ws.len()),
                ));
            }
        }
        for (name, table) in [("ws", &self.ws), ("power", &self.power), ("ct", &self.ct)] {
            ensure_finite(name, table)?;
            if let Some(i) = table.iter().position(|v| *v < 0.0) {
                return Err(Error::invalid(
                    format!("{name}[{i}]"),
                    format!("{} must not be negative", table[i]),
                ));
            }
        }
        if let Some(i) = self.ct.iter().position(|v| !limits::THRUST.contains(*v)) {
            return limits::THRUST.check(format!("ct[{i}]"), self.ct[i]);
        }
        if let Some(i) = self.ws.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                format!("ws[{}]", i + 1),
                "wind speeds must be strictly increasing",
            ));
        }
        Ok(())
    }
}

impl CubicCurve {
    fn validate(&self) -> Result<()> {
        limits::NON_NEGATIVE.check("cubic.cut_in", self.cut_in)?;
        limits::WIND_SPEED.check("cubic.rated_speed", self.rated_speed)?;
        limits::WIND_SPEED.check("cubic.cut_out", self.cut_out)?;
        limits::POSITIVE.check("cubic.rated_power", self.rated_power)?;
        limits::THRUST.check("cubic.ct", self.ct)?;
        if !(self.cut_in < self.rated_speed && self.rated_speed <= self.cut_out) {
            return Err(Error::invalid(
                "cubic",
                format!(
                    "needs cut_in < rated_speed <= cut_out, got {}, {}, {} m/s",
                    self.cut_in, self.rated_speed, self.cut_out
                ),
            ));
        }
        Ok(())
    }

    /// Power [W] at speed `u` on the rotor axis, in PyWake's operations.
    fn power(&self, u: f64) -> f64 {
        if u > self.cut_in && u <= self.cut_out {
            let x = (u - self.cut_in) / (self.rated_speed - self.cut_in);
            (self.rated_power * (x * x * x)).min(self.rated_power)
        } else {
            0.0
        }
    }
}

/// `numpy.interp`: piecewise linear, clamped to the end values outside the table.
pub fn interp(x: f64, xp: &[f64], fp: &[f64]) -> f64 {
    let last = xp.len() - 1;
    if x <= xp[0] {
        return fp[0];
    }
    if x >= xp[last] {
        return fp[last];
    }
    // First index with xp[j] > x, minus one: xp[j] <= x < xp[j + 1].
    let j = xp.partition_point(|&v| v <= x) - 1;
    let slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]);
    slope * (x - xp[j]) + fp[j]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn v80_reads_and_clamps_like_numpy_interp() {
        let t = Turbine::v80();
        t.validate().unwrap();
        assert_eq!(t.operating_point(2.0, 1.0).power, 0.0);
        assert_eq!(t.operating_point(30.0, 1.0).power, 2_000_000.0);
        assert_eq!(t.operating_point(30.0, 1.0).ct, 0.053);
        assert_eq!(t.operating_point(10.0, 1.0).power, 1_341_000.0);
        // Halfway between 3 and 4 m/s ct ramps, it does not jump.
        assert!((t.operating_point(3.5, 1.0).ct - 0.409).abs() < 1e-12);
    }

    #[test]
    fn the_most_power_up_to_a_speed_sees_past_a_cut_out() {
        let v80 = Turbine::v80();
        for ws in [2.0, 3.5, 10.0, 14.2, 30.0] {
            let cos_yaw = 20f64.to_radians().cos();
            let at = v80.operating_point(ws, cos_yaw).power;
            assert_eq!(
                v80.max_power_up_to(ws, cos_yaw),
                at,
                "monotone V80 at {ws} m/s"
            );
        }
        let (_, ct) = v80.ct_table();
        let cut_out = Turbine::tabulated(
            "cut-out",
            80.0,
            70.0,
            vec![3.0, 12.0, 25.0, 25.1],
            vec![0.0, 2e6, 2e6, 0.0],
            ct[..4].to_vec(),
        );
        assert_eq!(cut_out.operating_point(26.0, 1.0).power, 0.0);
        assert_eq!(cut_out.max_power_up_to(26.0, 1.0), 2e6);
        assert_eq!(cut_out.max_power_up_to(7.5, 1.0), 1e6);
    }

    #[test]
    fn yawed_v80_matches_pywake_sanity_numbers() {
        // docs/wake-model.md §10: 10 m/s, 25 deg gives 1 017 761.865 W and ct 0.662139436.
        let t = Turbine::v80();
        let op = t.operating_point(10.0, (25.0f64 * std::f64::consts::PI / 180.0).cos());
        assert!((op.power - 1_017_761.865).abs() < 1e-3);
        assert!((op.ct - 0.662139436).abs() < 1e-9);
    }

    #[test]
    fn bad_tables_are_named() {
        let edit = |f: fn(&mut Tables)| {
            let mut t = Turbine::v80();
            let Curves::Table(tables) = &mut t.curves else {
                unreachable!()
            };
            f(tables);
            t.validate().unwrap_err().to_string()
        };
        assert!(edit(|t| t.ct.truncate(3)).contains("ct"));
        assert!(edit(|t| t.ws[3] = t.ws[2]).contains("ws[3]"));
        assert!(edit(|t| t.power[5] = f64::NAN).contains("power[5]"));
        let file = |text: &str| {
            serde_norway::from_str::<Turbine>(&format!(
                "name: t\ndiameter: 1\nhub_height: 1\n{text}"
            ))
            .unwrap_err()
            .to_string()
        };
        assert!(file("ws: [3, 4]\nct: [0.8, 0.8]").contains("no power table"));
        assert!(file("").contains("needs its curves"));
        let cubic =
            "cubic: {cut_in: 4, rated_speed: 9.8, cut_out: 25, rated_power: 3.35e6, ct: 0.8}";
        assert!(file(&format!("{cubic}\nws: [1, 2]")).contains("one or the other"));
    }

    #[test]
    fn the_iea37_turbine_follows_its_cube_law_and_round_trips() {
        let t = Turbine::load(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/config/turbines/iea37_335mw.yaml"
        )))
        .unwrap();
        assert_eq!(t.operating_point(9.8, 1.0).power, 3.35e6);
        assert_eq!(t.operating_point(30.0, 1.0).power, 0.0);
        assert_eq!(t.max_power_up_to(30.0, 1.0), 3.35e6);
        let half = t.operating_point(4.0 + 2.9, 1.0);
        assert!((half.power - 3.35e6 / 8.0).abs() < 1e-6);
        assert_eq!(half.ct, 0.888888888888889);
        assert_eq!(t.operating_point(2.0, 1.0).ct, 0.888888888888889);
        let again: Turbine = serde_norway::from_str(&serde_norway::to_string(&t).unwrap()).unwrap();
        assert_eq!(again, t);
    }
}
