//! The controller's optimiser: seed, then Serial-Refine sweeps until the budget runs out.
//!
//! It starts from the best of zero yaw, the warm start (the previous decision), its mirror
//! image and geometric yaw: once the wind has crossed a row's direction the mirrored offsets
//! are the other basin, which one-turbine-at-a-time sweeps would not reach from the warm
//! start. Each round is a Serial-Refine schedule whose first pass has an odd number of points,
//! so that zero and small offsets are always tried (plain Serial-Refine with 5 points over
//! ±30° never tries below ±15°). Rounds repeat while they gain; then the search window
//! halves. Any stop returns the best configuration so far.

use serde::{Deserialize, Serialize};

use super::{geometric_yaw, serial_refine, GeometricSettings, Search};
use crate::error::{Error, Result};
use crate::limits;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnytimeSettings {
    /// Serial-Refine passes of each round; the first must be odd.
    pub passes: Vec<usize>,
    /// A round counts as gaining when it improves farm power by more than this fraction.
    pub min_gain: f64,
    /// The window half-width [deg] below which the search stops.
    pub min_window: f64,
    /// The first window's half-width [deg] when warm-started; the bounds' half-range when
    /// absent. A yaw table's bins start from their neighbour's optimum, a degree away.
    pub warm_window: Option<f64>,
}

impl Default for AnytimeSettings {
    fn default() -> Self {
        AnytimeSettings {
            passes: vec![9, 4, 4],
            min_gain: 1e-6,
            min_window: 0.5,
            warm_window: None,
        }
    }
}

impl AnytimeSettings {
    pub fn validate(&self) -> Result<()> {
        serial_refine::SerialRefineSettings {
            passes: self.passes.clone(),
        }
        .validate()?;
        if self.passes[0].is_multiple_of(2) {
            return Err(Error::invalid(
                "passes[0]",
                format!("{} must be odd, so that zero is tried", self.passes[0]),
            ));
        }
        limits::NON_NEGATIVE.check("min_gain", self.min_gain)?;
        if let Some(w) = self.warm_window {
            limits::YAW_RANGE.check("warm_window", w)?;
        }
        // The window halves until below this: at 0 it never would be.
        limits::POSITIVE.check("min_window", self.min_window)
    }
}

pub(super) fn run(
    search: &mut Search<'_>,
    s: &AnytimeSettings,
    warm_start: Option<&[f64]>,
) -> Result<()> {
    let geometric = geometric_yaw(search.problem(), &GeometricSettings::default());
    let mut seeds = geometric;
    if let Some(w) = warm_start {
        seeds.extend_from_slice(w);
        seeds.extend(w.iter().map(|y| -y));
    }
    search.evaluate(&seeds, 0)?;
    let (lo, hi) = search.bounds();
    let mut window = match (warm_start, s.warm_window) {
        (Some(_), Some(w)) => w.min((hi - lo) / 2.0),
        _ => (hi - lo) / 2.0,
    };
    while !search.exhausted() && window >= s.min_window {
        let (start, before) = {
            let (y, p) = search.best();
            (y.to_vec(), p)
        };
        let (_, after) = serial_refine::refine(search, &s.passes, start, window)?;
        if after <= before * (1.0 + s.min_gain) {
            window /= 2.0;
        }
    }
    Ok(())
}
