//! The ranges every input is checked against, stated once (docs/architecture.md, "Input
//! ranges"). Each input kind's own `validate` (wind condition, turbine, layout, optimiser,
//! configs, datasets, models) uses these, so a value means the same in every command and in
//! the node. The maxima bound the work any input can ask for.

use std::fmt;

use crate::error::{Error, Result};

/// An interval of the real line; its ends open or closed. Non-finite values are never in it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
    pub lo_closed: bool,
    pub hi_closed: bool,
}

impl Interval {
    pub const fn open(lo: f64, hi: f64) -> Self {
        Interval {
            lo,
            hi,
            lo_closed: false,
            hi_closed: false,
        }
    }

    pub const fn closed(lo: f64, hi: f64) -> Self {
        Interval {
            lo,
            hi,
            lo_closed: true,
            hi_closed: true,
        }
    }

    /// (lo, hi]
    pub const fn open_closed(lo: f64, hi: f64) -> Self {
        Interval {
            lo,
            hi,
            lo_closed: false,
            hi_closed: true,
        }
    }

    /// [lo, hi)
    pub const fn closed_open(lo: f64, hi: f64) -> Self {
        Interval {
            lo,
            hi,
            lo_closed: true,
            hi_closed: false,
        }
    }

    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && (v > self.lo || (self.lo_closed && v == self.lo))
            && (v < self.hi || (self.hi_closed && v == self.hi))
    }

    /// Refuses `value` outside the interval, naming the field, the value and the interval.
    pub fn check(&self, field: impl Into<String>, value: f64) -> Result<()> {
        if self.contains(value) {
            Ok(())
        } else {
            Err(Error::invalid(field, format!("{value} is outside {self}")))
        }
    }
}

impl fmt::Display for Interval {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let hi = if self.hi == f64::INFINITY {
            "∞".to_string()
        } else {
            self.hi.to_string()
        };
        write!(
            f,
            "{}{}, {hi}{}",
            if self.lo_closed { '[' } else { '(' },
            self.lo,
            if self.hi_closed { ']' } else { ')' }
        )
    }
}

/// Refuses a count outside `lo..=hi` (`hi` = `u64::MAX`: no upper limit), naming the field.
pub fn check_count(field: impl Into<String>, value: u64, lo: u64, hi: u64) -> Result<()> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else if hi == u64::MAX {
        Err(Error::invalid(field, format!("{value} is outside {lo}..")))
    } else {
        Err(Error::invalid(
            field,
            format!("{value} is outside {lo}..={hi}"),
        ))
    }
}

/// Free-stream wind speed [m/s]: no ten-minute mean on record exceeds 70 m/s.
pub const WIND_SPEED: Interval = Interval::open_closed(0.0, 70.0);
/// Wind direction [deg], meteorological, as the message contract has it. Refused outside
/// (never wrapped), everywhere: a direction of 400 is more likely a unit or sign error.
pub const WIND_DIRECTION: Interval = Interval::closed_open(0.0, 360.0);
/// Ambient turbulence intensity [-].
pub const TURBULENCE: Interval = Interval::open(0.0, 1.0);
/// A yaw offset or yaw bound [deg]: at ±90° the rotor is edge-on to the wind.
pub const YAW: Interval = Interval::open(-90.0, 90.0);
/// A half-width of yaw [deg]: what the yaw range allows.
pub const YAW_RANGE: Interval = Interval::open_closed(0.0, 90.0);
/// Thrust coefficient [-]: momentum theory's limit; the Gaussian wake's β clamps at 0.899.
pub const THRUST: Interval = Interval::closed(0.0, 1.0);
/// A probability (GA crossover and mutation).
pub const PROBABILITY: Interval = Interval::closed(0.0, 1.0);
/// A length that must be positive [m or s], up to 10⁹ (30 years of seconds).
pub const POSITIVE: Interval = Interval::open_closed(0.0, 1e9);
/// A threshold or width that may be 0.
pub const NON_NEGATIVE: Interval = Interval::closed(0.0, 1e9);
/// Times of a wind series [s]: within ±10⁹ s, so that nanosecond clocks cannot overflow.
pub const SERIES_TIME: Interval = Interval::closed(-1e9, 1e9);
/// Setpoint and decision periods [s]: 10 ms to a day.
pub const PERIOD: Interval = Interval::closed(0.01, 86_400.0);
/// Sim time of a plant or demo run [s]: up to a year.
pub const SIM_SECONDS: Interval = Interval::open_closed(0.0, 366.0 * 86_400.0);
/// Sim seconds per wall second.
pub const SIM_SPEED: Interval = Interval::open_closed(0.0, 1e6);
/// σ of the wind direction an objective averages over [deg], fixed or estimated: past 30°,
/// steering for a direction means little.
pub const DIRECTION_STD: Interval = Interval::closed(0.0, 30.0);
/// Largest angle between two quadrature directions of that average [deg].
pub const QUADRATURE_SPACING: Interval = Interval::closed(0.1, 10.0);
/// Window the direction's spread is estimated over [s]: a second to an hour.
pub const SPREAD_SECONDS: Interval = Interval::closed(1.0, 3600.0);
/// A factor on the wake expansion rate k (docs/wake-model.md §11).
pub const EXPANSION_SCALE: Interval = Interval::closed(0.1, 10.0);
/// The yaw power loss exponent p (docs/wake-model.md §11): 0 (no loss) to twice the cube.
pub const YAW_LOSS_EXPONENT: Interval = Interval::closed(0.0, 6.0);
/// A wind direction measurement's bias [deg].
pub const DIRECTION_BIAS: Interval = Interval::closed(-45.0, 45.0);
/// A factor on one turbine's power, for a degraded (or better) turbine.
pub const POWER_SCALE: Interval = Interval::closed(0.0, 2.0);
/// The deficit cutoff of a large farm's wake model, a fraction of U∞ (docs/wake-model.md §9).
pub const DEFICIT_CUTOFF: Interval = Interval::open_closed(0.0, 0.1);
/// Peak learning rate.
pub const LEARNING_RATE: Interval = Interval::open_closed(0.0, 1.0);

/// Turbines in a farm: large enough for the largest farms built, small enough that an
/// optimisation's B×N batches stay in memory.
pub const MAX_TURBINES: u64 = 1_000;
/// Turbines of a generated layout in one of PLayGen's styles: its largest farms have 200,
/// and every style's draws stay within seconds up to this (a grid may have MAX_TURBINES).
pub const MAX_GENERATED_TURBINES: u64 = 300;
/// GA population and generations.
pub const MAX_POPULATION: u64 = 10_000;
pub const MAX_GENERATIONS: u64 = 100_000;
/// Serial-Refine points per pass, and passes.
pub const MAX_PASS_POINTS: u64 = 1_000;
pub const MAX_PASSES: u64 = 32;
/// Farm-power evaluations of one optimisation or bound.
pub const MAX_EVALUATIONS: u64 = 1_000_000_000;
/// Scenarios of one dataset, and samples per scenario.
pub const MAX_SCENARIOS: u64 = 1_000_000_000;
pub const MAX_SAMPLES_PER_SCENARIO: u64 = 100_000;
/// Optimiser steps of one training run.
pub const MAX_TRAIN_STEPS: u64 = 100_000_000;
