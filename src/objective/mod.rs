//! The one question every model answers: farm power for a batch of yaw configurations.
//!
//! A [`FarmModel`] (the wake simulator, the surrogate, or either averaged over the wind
//! direction's uncertainty, [`uncertainty`]) is *prepared* for one farm and one wind
//! condition, giving a [`FarmPower`] that evaluates many yaw vectors. Optimisers, the
//! controller and replay take a `&dyn FarmPower` and never know which model is behind it.
//! The controller may charge a prepared farm for yaw travel ([`travel`]).

pub mod travel;
pub mod uncertainty;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::limits;

/// A free-stream wind condition, uniform over the farm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WindCondition {
    /// Hub-height wind speed [m/s], > 0.
    pub ws: f64,
    /// Meteorological direction the wind comes from [deg], clockwise from north.
    pub wd: f64,
    /// Ambient turbulence intensity [-], in (0, 1).
    pub ti: f64,
}

impl WindCondition {
    pub fn new(ws: f64, wd: f64, ti: f64) -> Self {
        WindCondition { ws, wd, ti }
    }

    /// Refuses values outside [`limits::WIND_SPEED`], [`limits::WIND_DIRECTION`] and
    /// [`limits::TURBULENCE`].
    pub fn validate(&self) -> Result<()> {
        limits::WIND_SPEED.check("ws", self.ws)?;
        limits::WIND_DIRECTION.check("wd", self.wd)?;
        limits::TURBULENCE.check("ti", self.ti)
    }
}

/// The wind frame of docs/wake-model.md §2.1: downwind and cross-wind (left-positive) axes.
#[derive(Debug, Clone, Copy)]
pub struct WindFrame {
    c: f64,
    s: f64,
}

impl WindFrame {
    pub fn new(wd: f64) -> Self {
        let theta = (90.0 - wd) * std::f64::consts::PI / 180.0;
        WindFrame {
            c: theta.cos(),
            s: theta.sin(),
        }
    }

    /// (downwind, cross-wind) offset of `to` from `from` [m].
    pub fn offset(&self, from: [f64; 2], to: [f64; 2]) -> (f64, f64) {
        let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
        (-self.c * dx - self.s * dy, self.s * dx - self.c * dy)
    }

    /// Downwind coordinate of a point [m].
    pub fn downwind(&self, p: [f64; 2]) -> f64 {
        -self.c * p[0] - self.s * p[1]
    }

    /// Cross-wind coordinate of a point [m], positive to the left looking downstream.
    pub fn crosswind(&self, p: [f64; 2]) -> f64 {
        self.s * p[0] - self.c * p[1]
    }
}

/// A direction wrapped into [0, 360) [deg] (rem_euclid alone can round up to 360).
pub fn wrap_direction(wd: f64) -> f64 {
    let w = wd.rem_euclid(360.0);
    if w >= 360.0 {
        0.0
    } else {
        w
    }
}

/// The circular mean [deg, in [0, 360)] and circular standard deviation √(−2 ln R) [deg] of
/// directions, R their mean resultant length; `None` for none.
pub fn circular_mean_std(directions: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let mut sum = DirectionSum::default();
    for wd in directions {
        sum.add(wd);
    }
    sum.mean_std()
}

/// Directions summed as unit vectors, one at a time: [`circular_mean_std`] of a stream.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DirectionSum {
    s: f64,
    c: f64,
    n: usize,
}

impl DirectionSum {
    pub fn add(&mut self, wd: f64) {
        let (sin, cos) = wd.to_radians().sin_cos();
        self.s += sin;
        self.c += cos;
        self.n += 1;
    }

    /// The circular mean and standard deviation of the directions added [deg].
    pub fn mean_std(&self) -> Option<(f64, f64)> {
        let DirectionSum { s, c, n } = *self;
        if n == 0 {
            return None;
        }
        let r = ((s * s + c * c).sqrt() / n as f64).min(1.0);
        Some((
            wrap_direction(s.atan2(c).to_degrees()),
            (-2.0 * r.ln()).max(0.0).sqrt().to_degrees(),
        ))
    }
}

/// b − a wrapped to (−180, 180] [deg].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (b - a).rem_euclid(360.0);
    if d > 180.0 {
        d - 360.0
    } else {
        d
    }
}

/// A model prepared for one farm and one wind condition: evaluates batches of yaw vectors.
///
/// `yaw` holds B configurations of N turbines, row-major (`yaw[b * N + i]`), in degrees with
/// PyWake's sign (docs/wake-model.md §2.3). Implementations must give the same answer for a
/// configuration whatever else is in the batch and however many threads run.
pub trait FarmPower: Sync {
    /// N, the number of turbines in the prepared farm.
    fn n_turbines(&self) -> usize;

    /// Model evaluations one configuration costs against an optimiser's budget: 1, or one
    /// per direction for an average over directions ([`uncertainty`]).
    fn cost(&self) -> u64 {
        1
    }

    /// Per-turbine power [W] into `power` (B×N).
    fn turbine_power_batch(&self, yaw: &[f64], power: &mut [f64]) -> Result<()>;

    /// Farm power [W] of each configuration into `farm` (length B).
    fn farm_power_batch(&self, yaw: &[f64], farm: &mut [f64]) -> Result<()> {
        let n = self.n_turbines();
        let mut power = vec![0.0; yaw.len()];
        self.turbine_power_batch(yaw, &mut power)?;
        for (f, row) in farm.iter_mut().zip(power.chunks(n)) {
            *f = row.iter().sum();
        }
        Ok(())
    }

    /// Farm power of a single configuration.
    fn farm_power(&self, yaw: &[f64]) -> Result<f64> {
        let mut farm = [0.0];
        self.farm_power_batch(yaw, &mut farm)?;
        Ok(farm[0])
    }
}

/// Builds [`FarmPower`] evaluators: the wake simulator or a surrogate.
pub trait FarmModel: Send + Sync {
    /// Short name for records and reports, e.g. `wake_model`.
    fn name(&self) -> &str;

    /// Rotor diameter [m] of the turbines this model describes.
    fn rotor_diameter(&self) -> f64;

    /// Prepares the evaluator for turbines at `xy` (east, north in metres) and `wind`.
    fn prepare<'a>(
        &'a self,
        xy: &[[f64; 2]],
        wind: WindCondition,
    ) -> Result<Box<dyn FarmPower + 'a>>;
}

/// A model read at the measured direction less a known bias: what a calibration's
/// `direction_bias` (a vane or nacelle error common to the farm) corrects. Offsets stay
/// relative to the wind, so only the direction the inner model is prepared for moves.
pub struct DirectionCorrected {
    pub inner: Box<dyn FarmModel>,
    /// Measured − true direction [deg].
    pub bias: f64,
}

impl FarmModel for DirectionCorrected {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn rotor_diameter(&self) -> f64 {
        self.inner.rotor_diameter()
    }

    fn prepare<'a>(
        &'a self,
        xy: &[[f64; 2]],
        wind: WindCondition,
    ) -> Result<Box<dyn FarmPower + 'a>> {
        let wd = wrap_direction(wind.wd - self.bias);
        self.inner.prepare(xy, WindCondition { wd, ..wind })
    }
}

/// Checks a yaw batch's shape and values against N turbines; returns B.
pub fn check_yaw_batch(yaw: &[f64], n: usize, outputs: usize) -> Result<usize> {
    if n == 0 || !yaw.len().is_multiple_of(n) {
        return Err(Error::invalid(
            "yaw",
            format!(
                "{} values is not a whole number of {n}-turbine configurations",
                yaw.len()
            ),
        ));
    }
    let b = yaw.len() / n;
    if outputs != b && outputs != yaw.len() {
        return Err(Error::invalid(
            "output",
            format!("room for {outputs} values, but the batch has {b} configurations"),
        ));
    }
    if let Some(i) = yaw.iter().position(|v| !limits::YAW.contains(*v)) {
        return Err(Error::invalid(
            format!("yaw[{}] of configuration {}", i % n, i / n),
            format!("{} is outside {}", yaw[i], limits::YAW),
        ));
    }
    Ok(b)
}

/// Checks a per-turbine batch: its yaw as [`check_yaw_batch`] does, and room for one power
/// value per turbine and configuration.
pub fn check_power_batch(yaw: &[f64], n: usize, power: &[f64]) -> Result<()> {
    check_yaw_batch(yaw, n, power.len())?;
    if power.len() != yaw.len() {
        return Err(Error::invalid(
            "power",
            "needs one value per turbine and configuration",
        ));
    }
    Ok(())
}

/// Per-turbine power [W] for a batch of whole-farm yaw configurations (B×N, row-major) when
/// only the `available` turbines stand: the others make nothing and cast no wake.
pub fn available_power_batch(
    model: &dyn FarmModel,
    xy: &[[f64; 2]],
    available: &[bool],
    wind: WindCondition,
    yaw: &[f64],
) -> Result<Vec<f64>> {
    let n = xy.len();
    if available.len() != n {
        return Err(Error::invalid(
            "available",
            format!("{} flags for {n} turbines", available.len()),
        ));
    }
    let batch = check_yaw_batch(yaw, n, yaw.len().checked_div(n).unwrap_or(0))?;
    let kept: Vec<usize> = (0..n).filter(|&i| available[i]).collect();
    let mut power = vec![0.0; yaw.len()];
    if kept.is_empty() {
        return Ok(power);
    }
    let sub_xy: Vec<[f64; 2]> = kept.iter().map(|&i| xy[i]).collect();
    let sub_yaw: Vec<f64> = yaw
        .chunks(n)
        .flat_map(|row| kept.iter().map(|&i| row[i]))
        .collect();
    let mut sub = vec![0.0; kept.len() * batch];
    model
        .prepare(&sub_xy, wind)?
        .turbine_power_batch(&sub_yaw, &mut sub)?;
    for (row, sub_row) in power.chunks_mut(n).zip(sub.chunks(kept.len())) {
        for (&i, p) in kept.iter().zip(sub_row) {
            row[i] = *p;
        }
    }
    Ok(power)
}
