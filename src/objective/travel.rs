//! Yaw travel charged against farm power: what a decision is worth once the drives' wear is
//! paid for.
//!
//! Turning a nacelle wears its yaw drive and bearing. [`TravelPenalty`] prices that as energy
//! per degree, spread over the time a decision is expected to stand, so the optimiser weighs
//! a change of offsets against the power it gains: it maximises
//! P(γ) − w · Σ|γᵢ − γᵢ⁰|, γ⁰ the offsets commanded now and w the penalty in watts per degree.
//! Following the wind costs every candidate the same, so only the change of offsets is
//! charged. A sign flip of a large offset is expensive, so the penalty also acts as an
//! energy-aware hysteresis.

use serde::{Deserialize, Serialize};

use super::{check_power_batch, FarmPower};
use crate::error::Result;
use crate::limits;

/// The price of yaw travel (`control.travel_penalty` in controller.yaml).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TravelPenalty {
    /// Energy one degree of offset change costs [Wh].
    pub energy_per_degree: f64,
    /// Seconds a decision is expected to stand, over which that energy is charged.
    pub horizon: f64,
}

impl TravelPenalty {
    pub fn validate(&self) -> Result<()> {
        limits::NON_NEGATIVE.check("travel_penalty.energy_per_degree", self.energy_per_degree)?;
        limits::POSITIVE.check("travel_penalty.horizon", self.horizon)
    }

    /// The penalty as power per degree [W/deg].
    pub fn watts_per_degree(&self) -> f64 {
        self.energy_per_degree * 3600.0 / self.horizon
    }
}

/// Where the drives stand and what moving them costs, for one optimisation.
#[derive(Debug, Clone, Copy)]
pub struct Travel<'a> {
    /// The offsets commanded now [deg], one per turbine of the farm.
    pub from: &'a [f64],
    /// [W/deg].
    pub watts_per_degree: f64,
}

/// A prepared farm whose power is charged for the travel from `from`: each turbine's power
/// less w·|γᵢ − γᵢ⁰|, so farm power is charged for the whole farm's travel.
pub struct TravelCharged<'a> {
    pub inner: &'a dyn FarmPower,
    pub from: Vec<f64>,
    pub watts_per_degree: f64,
}

impl FarmPower for TravelCharged<'_> {
    fn n_turbines(&self) -> usize {
        self.inner.n_turbines()
    }

    fn cost(&self) -> u64 {
        self.inner.cost()
    }

    fn turbine_power_batch(&self, yaw: &[f64], power: &mut [f64]) -> Result<()> {
        check_power_batch(yaw, self.from.len(), power)?;
        self.inner.turbine_power_batch(yaw, power)?;
        for (row_yaw, row_power) in yaw
            .chunks(self.from.len())
            .zip(power.chunks_mut(self.from.len()))
        {
            for ((p, y), y0) in row_power.iter_mut().zip(row_yaw).zip(&self.from) {
                *p -= self.watts_per_degree * (y - y0).abs();
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::WindCondition;
    use crate::wake::WakeModel;

    #[test]
    fn farm_power_is_charged_for_the_change_of_offsets_only() {
        let model = WakeModel::default_v80();
        let xy = [[0.0, 0.0], [560.0, 0.0], [1120.0, 0.0]];
        let farm = model
            .prepare(&xy, WindCondition::new(8.0, 270.0, 0.06))
            .unwrap();
        let charged = TravelCharged {
            inner: &farm,
            from: vec![10.0, 0.0, 0.0],
            watts_per_degree: 1000.0,
        };
        let yaw = [10.0, 0.0, 0.0, -5.0, 5.0, 0.0];
        let mut plain = [0.0; 2];
        let mut less = [0.0; 2];
        farm.farm_power_batch(&yaw, &mut plain).unwrap();
        charged.farm_power_batch(&yaw, &mut less).unwrap();
        assert_eq!(less[0], plain[0], "standing still costs nothing");
        assert!(
            (plain[1] - less[1] - 1000.0 * 20.0).abs() < 1e-6,
            "15 + 5 degrees at 1 kW each: {} W",
            plain[1] - less[1]
        );
    }

    #[test]
    fn energy_over_the_horizon_is_power() {
        let p = TravelPenalty {
            energy_per_degree: 100.0,
            horizon: 600.0,
        };
        assert_eq!(p.watts_per_degree(), 600.0);
        assert!(TravelPenalty { horizon: 0.0, ..p }.validate().is_err());
        assert!(TravelPenalty {
            energy_per_degree: -1.0,
            ..p
        }
        .validate()
        .is_err());
    }
}
