//! Expected farm power under wind-direction uncertainty: a [`FarmModel`] over another that
//! averages its power over wd ~ N(wd, σ²).
//!
//! The nacelles hold their headings while the wind swings, as FLORIS's
//! `fix_yaw_to_nominal_direction` does: at direction wd + δ every turbine's offset (wind
//! direction minus heading) is the commanded offset + δ, the greedy ones' included. Each
//! quadrature node is the inner model prepared for its own direction, and every candidate
//! configuration of a batch is evaluated at every node.
//!
//! The rule is evenly spaced directions over ±3.5σ with Gaussian weights, no two more than
//! `spacing` apart, not Gauss-Hermite: a farm's power is a kinked function of direction
//! (wakes switch which one dominates the added turbulence within a degree or two), so
//! Gauss-Hermite converges slowly. On Horns Rev 1 (gq4x4, 8 m/s, TI 0.06, 270°, zero and
//! optimised yaw, σ 1–4°) 5 Gauss-Hermite nodes were up to 0.66 % off a 200-direction
//! average and 31 still 0.14 %; spacing 1.75° (5 to 17 nodes) stays within 0.1 %.

use serde::{Deserialize, Serialize};

use super::{check_power_batch, wrap_direction, FarmModel, FarmPower, WindCondition};
use crate::error::Result;
use crate::limits;

/// The direction uncertainty an objective averages over (`objective.uncertainty` in
/// controller.yaml).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Uncertainty {
    /// σ of the direction over what a decision is held for [deg], or `estimate`: the
    /// circular standard deviation of the measured direction over `spread_seconds`.
    pub wd_std: WdStd,
    /// The direction error common to a whole window (vane calibration, nacelle bias), which
    /// its spread cannot show [deg]; added in quadrature.
    pub sensor_std: f64,
    /// Largest angle between two quadrature directions [deg]: the node count grows with σ.
    pub spacing: f64,
    /// With `wd_std: estimate`, the window the direction's spread is taken over [s]: longer
    /// than the filter's, since a decision stands while the wind wanders beyond it.
    pub spread_seconds: f64,
}

/// σ of the wind direction: fixed, or estimated on line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged, expecting = "a number of degrees or \"estimate\"")]
pub enum WdStd {
    Fixed(f64),
    Estimate(Estimate),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Estimate {
    Estimate,
}

/// Spacing unless set [deg]: within 0.1 % of a 200-direction average on Horns Rev 1.
pub const DEFAULT_SPACING: f64 = 1.75;

/// The spread window unless set [s].
pub const DEFAULT_SPREAD_SECONDS: f64 = 300.0;

/// The rule's reach, in σ either side of the nominal direction (the weight beyond, 0.05 %,
/// is left out and the rest renormalised).
pub const REACH: f64 = 3.5;

/// Most nodes a rule takes, whatever σ and spacing ask (σ up to 10° at the default spacing).
pub const MAX_NODES: usize = 41;

/// The controller's default: σ the spread of the measured direction over five minutes, no
/// sensor term (the vane's noise is in that spread; a known bias is not). Over 8 seeds of the
/// demo's wind at direction_std 2° and 4° it gained more than the deterministic objective, with
/// less yaw travel and no 10-minute window lost to greedy (docs/benchmarks.md).
impl Default for Uncertainty {
    fn default() -> Self {
        Uncertainty {
            wd_std: WdStd::Estimate(Estimate::Estimate),
            sensor_std: 0.0,
            spacing: DEFAULT_SPACING,
            spread_seconds: DEFAULT_SPREAD_SECONDS,
        }
    }
}

impl Uncertainty {
    pub fn validate(&self) -> Result<()> {
        if let WdStd::Fixed(s) = self.wd_std {
            limits::DIRECTION_STD.check("uncertainty.wd_std", s)?;
        }
        limits::DIRECTION_STD.check("uncertainty.sensor_std", self.sensor_std)?;
        limits::SPREAD_SECONDS.check("uncertainty.spread_seconds", self.spread_seconds)?;
        limits::QUADRATURE_SPACING.check("uncertainty.spacing", self.spacing)
    }

    /// σ [deg] for a decision whose spread window had a direction spread of `spread`.
    pub fn std(&self, spread: f64) -> f64 {
        let base = match self.wd_std {
            WdStd::Fixed(s) => s,
            WdStd::Estimate(_) => spread,
        };
        base.hypot(self.sensor_std).min(limits::DIRECTION_STD.hi)
    }
}

/// `inner`'s expected power over wd ~ N(wd, σ²).
pub struct Uncertain<'m> {
    inner: &'m dyn FarmModel,
    /// (direction offset [deg], weight), the weights summing to 1.
    nodes: Vec<(f64, f64)>,
    name: String,
}

impl<'m> Uncertain<'m> {
    /// Nodes no more than `spacing` apart [deg]; σ = 0 is `inner` itself (one node of
    /// weight 1).
    pub fn new(inner: &'m dyn FarmModel, std: f64, spacing: f64) -> Result<Self> {
        limits::DIRECTION_STD.check("wd_std", std)?;
        limits::QUADRATURE_SPACING.check("spacing", spacing)?;
        let nodes = if std > 0.0 {
            // An odd count keeps the nominal direction.
            let gaps = ((2.0 * REACH * std / spacing).ceil() as usize).max(2);
            let count = (gaps + gaps % 2 + 1).min(MAX_NODES);
            let step = 2.0 * REACH * std / (count - 1) as f64;
            let half = (count / 2) as f64;
            let deltas: Vec<f64> = (0..count).map(|k| step * (k as f64 - half)).collect();
            let density: Vec<f64> = deltas
                .iter()
                .map(|d| (-0.5 * (d / std).powi(2)).exp())
                .collect();
            let total: f64 = density.iter().sum();
            deltas
                .into_iter()
                .zip(density.into_iter().map(|w| w / total))
                .collect()
        } else {
            vec![(0.0, 1.0)]
        };
        let name = if std > 0.0 {
            format!(
                "{} over wd σ {std:.2}° ({} nodes)",
                inner.name(),
                nodes.len()
            )
        } else {
            inner.name().to_owned()
        };
        Ok(Uncertain { inner, nodes, name })
    }

    /// (direction offset [deg], weight) of each node.
    pub fn nodes(&self) -> &[(f64, f64)] {
        &self.nodes
    }
}

impl FarmModel for Uncertain<'_> {
    fn name(&self) -> &str {
        &self.name
    }

    fn rotor_diameter(&self) -> f64 {
        self.inner.rotor_diameter()
    }

    fn prepare<'a>(
        &'a self,
        xy: &[[f64; 2]],
        wind: WindCondition,
    ) -> Result<Box<dyn FarmPower + 'a>> {
        let farms = self
            .nodes
            .iter()
            .map(|&(delta, weight)| {
                let at = WindCondition {
                    wd: wrap_direction(wind.wd + delta),
                    ..wind
                };
                Ok((delta, weight, self.inner.prepare(xy, at)?))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Box::new(UncertainFarm { farms, n: xy.len() }))
    }
}

struct UncertainFarm<'a> {
    farms: Vec<(f64, f64, Box<dyn FarmPower + 'a>)>,
    n: usize,
}

/// Offsets are kept inside the wake model's domain when a swing would carry them past it.
pub(crate) const MAX_SHIFTED_YAW: f64 = 89.0;

impl FarmPower for UncertainFarm<'_> {
    fn n_turbines(&self) -> usize {
        self.n
    }

    fn cost(&self) -> u64 {
        self.farms.iter().map(|(_, _, f)| f.cost()).sum()
    }

    fn turbine_power_batch(&self, yaw: &[f64], power: &mut [f64]) -> Result<()> {
        check_power_batch(yaw, self.n, power)?;
        power.fill(0.0);
        let (mut shifted, mut at_node) = (vec![0.0; yaw.len()], vec![0.0; yaw.len()]);
        for (delta, weight, farm) in &self.farms {
            for (s, y) in shifted.iter_mut().zip(yaw) {
                *s = (y + delta).clamp(-MAX_SHIFTED_YAW, MAX_SHIFTED_YAW);
            }
            farm.turbine_power_batch(&shifted, &mut at_node)?;
            for (p, q) in power.iter_mut().zip(&at_node) {
                *p += weight * q;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodes_are_symmetric_no_further_apart_than_the_spacing_and_weigh_one() {
        let model = crate::wake::WakeModel::default_v80();
        for (std, count) in [
            (1.0, 5),
            (2.0, 9),
            (3.0, 13),
            (4.0, 17),
            (0.1, 3),
            (30.0, 41),
        ] {
            let u = Uncertain::new(&model, std, DEFAULT_SPACING).unwrap();
            let nodes = u.nodes();
            assert_eq!(nodes.len(), count, "σ {std}");
            let total: f64 = nodes.iter().map(|(_, w)| w).sum();
            assert!((total - 1.0).abs() < 1e-12, "{total}");
            assert_eq!(nodes[count / 2].0, 0.0, "the nominal direction is a node");
            assert!((nodes[0].0 + nodes[count - 1].0).abs() < 1e-12);
            if count < MAX_NODES {
                assert!(nodes[1].0 - nodes[0].0 <= DEFAULT_SPACING + 1e-12);
            }
            // The variance of a rule this fine is σ²'s, short of the tails left out.
            let var: f64 = nodes.iter().map(|(d, w)| w * d * d).sum();
            assert!(
                count < 9 || (var / (std * std) - 1.0).abs() < 0.02,
                "σ {std}: {var}"
            );
        }
        assert_eq!(
            Uncertain::new(&model, 0.0, 1.0).unwrap().nodes(),
            [(0.0, 1.0)]
        );
    }

    #[test]
    fn bad_settings_are_named() {
        let bad = |u: Uncertainty| u.validate().unwrap_err().to_string();
        assert!(bad(Uncertainty {
            spacing: 0.0,
            ..Uncertainty::default()
        })
        .contains("spacing"));
        assert!(bad(Uncertainty {
            wd_std: WdStd::Fixed(-1.0),
            ..Uncertainty::default()
        })
        .contains("wd_std"));
        assert!(bad(Uncertainty {
            sensor_std: f64::NAN,
            ..Uncertainty::default()
        })
        .contains("sensor_std"));
        let parsed: Uncertainty = serde_norway::from_str("wd_std: 3\n").unwrap();
        assert_eq!(parsed.wd_std, WdStd::Fixed(3.0));
        assert_eq!(
            (parsed.sensor_std, parsed.spread_seconds),
            (0.0, DEFAULT_SPREAD_SECONDS),
            "the other keys keep their defaults"
        );
        let e = serde_norway::from_str::<Uncertainty>("wd_std: guess\n").unwrap_err();
        assert!(e.to_string().contains("estimate"), "{e}");
    }
}
