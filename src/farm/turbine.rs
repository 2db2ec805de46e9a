//! Turbine models: a power and thrust curve, read from YAML, with PyWake's yaw model.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{ensure_finite, read_yaml, Error, Result};
use crate::limits;

/// A turbine type as data: rotor size and tabulated power and thrust curves.
///
/// The tables are interpolated linearly and clamped at both ends, as `numpy.interp`
/// does in PyWake: below the first speed the first entry applies, above the last the
/// last entry (so there is no cut-out unless the table has one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Turbine {
    pub name: String,
    /// Rotor diameter [m].
    pub diameter: f64,
    /// Hub height [m].
    pub hub_height: f64,
    /// Wind speeds of the tables [m/s], strictly increasing.
    pub ws: Vec<f64>,
    /// Electrical power [W] at each speed.
    pub power: Vec<f64>,
    /// Thrust coefficient [-] at each speed.
    pub ct: Vec<f64>,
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

    /// Loads and validates a turbine YAML file.
    pub fn load(path: &Path) -> Result<Self> {
        let turbine: Turbine = read_yaml(path)?;
        turbine.validate().map_err(|e| e.within(path.display()))?;
        Ok(turbine)
    }

    /// Checks the tables: same lengths, finite, speeds strictly increasing, no negatives,
    /// ct within [`limits::THRUST`].
    pub fn validate(&self) -> Result<()> {
        limits::POSITIVE.check("diameter", self.diameter)?;
        limits::POSITIVE.check("hub_height", self.hub_height)?;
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

    /// The largest thrust coefficient in the table (bounds the wake's width and deflection).
    pub fn max_ct(&self) -> f64 {
        self.ct.iter().copied().fold(0.0, f64::max)
    }

    /// Power [W] and yaw-reduced thrust coefficient for effective wind speed `ws_eff` [m/s]
    /// and yaw misalignment whose cosine is `cos_yaw` (PyWake's `SimpleYawModel`, exponent 2):
    /// the curves are read at the speed projected on the rotor axis, and ct is scaled by cos².
    pub fn operating_point(&self, ws_eff: f64, cos_yaw: f64) -> OperatingPoint {
        let u = ws_eff * cos_yaw;
        OperatingPoint {
            power: interp(u, &self.ws, &self.power),
            ct: interp(u, &self.ws, &self.ct) * cos_yaw * cos_yaw,
        }
    }

    /// The most power [W] that any effective wind speed up to `ws_eff` gives, with the yaw
    /// projection as in [`Self::operating_point`]. Wakes only slow the wind, so this bounds a
    /// waked turbine's power; it is the power at `ws_eff` itself unless the table falls
    /// somewhere below it (a cut-out).
    pub fn max_power_up_to(&self, ws_eff: f64, cos_yaw: f64) -> f64 {
        let u = ws_eff * cos_yaw;
        self.ws
            .iter()
            .zip(&self.power)
            .take_while(|(w, _)| **w <= u)
            .map(|(_, p)| *p)
            .fold(interp(u, &self.ws, &self.power), f64::max)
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
        let cut_out = Turbine {
            ws: vec![3.0, 12.0, 25.0, 25.1],
            power: vec![0.0, 2e6, 2e6, 0.0],
            ..v80
        };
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
        let mut t = Turbine::v80();
        t.ct.pop();
        assert!(t.validate().unwrap_err().to_string().contains("ct"));
        let mut t = Turbine::v80();
        t.ws[3] = t.ws[2];
        assert!(t.validate().unwrap_err().to_string().contains("ws[3]"));
        let mut t = Turbine::v80();
        t.power[5] = f64::NAN;
        assert!(t.validate().unwrap_err().to_string().contains("power[5]"));
    }
}
