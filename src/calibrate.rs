//! Calibration: the engineering model's own parameters fitted to operation data, the way
//! FLASC-style tuning corrects FLORIS from SCADA (docs/learning.md).
//!
//! [`Calibration`] is what the controller's objective takes (`objective.tuning`): the wake
//! model's [`Tuning`] (expansion scale, yaw loss exponent) and the bias of the measured wind
//! direction.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::control::config::ObjectiveConfig;
use crate::dataset::Sample;
use crate::error::{Error, Result};
use crate::farm::turbine::Turbine;
use crate::limits;
use crate::objective::{DirectionCorrected, FarmModel};
use crate::wake::{RotorAverage, Tuning, Turbulence, Variant, WakeModel};

/// The parameters a calibration fits. The default changes nothing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Calibration {
    /// Multiplies the wake expansion rate k.
    pub expansion_scale: f64,
    /// The yaw power loss exponent p (docs/wake-model.md §11).
    pub yaw_loss_exponent: f64,
    /// Measured − true wind direction [deg]: the model is read at the measured direction
    /// less this.
    pub direction_bias: f64,
}

impl Default for Calibration {
    fn default() -> Self {
        let t = Tuning::default();
        Calibration {
            expansion_scale: t.expansion_scale,
            yaw_loss_exponent: t.yaw_loss_exponent,
            direction_bias: 0.0,
        }
    }
}

impl Calibration {
    pub fn is_default(&self) -> bool {
        *self == Calibration::default()
    }

    /// The wake model's share.
    pub fn tuning(&self) -> Tuning {
        Tuning {
            expansion_scale: self.expansion_scale,
            yaw_loss_exponent: self.yaw_loss_exponent,
        }
    }

    pub fn validate(&self) -> Result<()> {
        self.tuning().validate()?;
        limits::DIRECTION_BIAS.check("direction_bias", self.direction_bias)
    }

    /// `model` read at the measured direction less the bias (itself when there is none).
    pub fn correct_direction(&self, model: Box<dyn FarmModel>) -> Box<dyn FarmModel> {
        if self.direction_bias == 0.0 {
            model
        } else {
            Box::new(DirectionCorrected {
                inner: model,
                bias: self.direction_bias,
            })
        }
    }
}

/// How well a model predicts operation windows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Score {
    pub windows: usize,
    /// RMSE of farm power, % of the mean measured farm power.
    pub farm_rmse_pct: f64,
    /// Mean farm power error (predicted − measured), % of the mean measured farm power: the
    /// part of the RMSE every window shares.
    pub farm_bias_pct: f64,
    /// RMSE of turbine power, % of the turbine's rated power.
    pub turbine_rmse_pct: f64,
}

/// Scores `model` on `samples` (each its own farm, wind and measured yaw).
pub fn score(model: &dyn FarmModel, samples: &[Sample], rated: f64) -> Result<Score> {
    let errors = residuals(model, samples)?;
    let n = samples.len().max(1) as f64;
    let mean_farm = samples.iter().map(|s| s.farm_power).sum::<f64>() / n;
    let farm_se: f64 = errors.iter().map(|(farm, _)| farm * farm).sum();
    let farm_error: f64 = errors.iter().map(|(farm, _)| farm).sum();
    let (turbine_se, turbines) = errors
        .iter()
        .fold((0.0, 0usize), |(se, k), (_, t)| (se + t.0, k + t.1));
    Ok(Score {
        windows: samples.len(),
        farm_rmse_pct: 100.0 * (farm_se / n).sqrt() / mean_farm.max(1e-9),
        farm_bias_pct: 100.0 * (farm_error / n) / mean_farm.max(1e-9),
        turbine_rmse_pct: 100.0 * (turbine_se / turbines.max(1) as f64).sqrt() / rated,
    })
}

/// Per sample: the farm power error [W], and the sum of squared turbine power errors [W²]
/// with its count.
fn residuals(model: &dyn FarmModel, samples: &[Sample]) -> Result<Vec<(f64, (f64, usize))>> {
    samples
        .par_iter()
        .map(|s| {
            let mut power = vec![0.0; s.yaw.len()];
            model
                .prepare(&s.xy, s.wind)?
                .turbine_power_batch(&s.yaw, &mut power)?;
            let farm: f64 = power.iter().sum();
            let se = power
                .iter()
                .zip(&s.power)
                .map(|(p, m)| (p - m) * (p - m))
                .sum();
            Ok((farm - s.farm_power, (se, power.len())))
        })
        .collect()
}

/// What `calibrate` fits over, and with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    pub variant: Variant,
    pub rotor_average: RotorAverage,
    /// The model's added turbulence (none: the engineering model's own).
    pub turbulence: Turbulence,
}

/// A calibration and how it scores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fit {
    pub variant: Variant,
    pub rotor_average: RotorAverage,
    pub turbulence: Turbulence,
    pub calibration: Calibration,
    /// Model evaluations of the training windows the search made.
    pub evaluations: u64,
    /// The uncalibrated model (default tuning, no added turbulence) and the calibrated one,
    /// on the training windows and on the held-out (test) ones.
    pub train_before: Score,
    pub train_after: Score,
    pub test_before: Score,
    pub test_after: Score,
}

impl Fit {
    /// The controller's objective this calibration gives (`objective:` in controller.yaml).
    pub fn objective(&self) -> ObjectiveConfig {
        ObjectiveConfig {
            variant: self.variant,
            rotor_average: self.rotor_average,
            turbulence: self.turbulence,
            tuning: self.calibration,
            ..ObjectiveConfig::default()
        }
    }
}

/// The calibrated wake model (direction bias included).
pub fn model(
    turbine: &Turbine,
    variant: Variant,
    rotor_average: RotorAverage,
    turbulence: Turbulence,
    c: &Calibration,
) -> Result<Box<dyn FarmModel>> {
    let wake = WakeModel::new(turbine.clone(), variant, rotor_average)
        .with_turbulence(turbulence)?
        .with_tuning(c.tuning())?;
    Ok(c.correct_direction(Box::new(wake)))
}

/// The steps the search starts from (expansion scale, yaw loss exponent, bias [deg]) and
/// stops below: a calibration finer than these is within the noise of operation data.
const START_STEPS: [f64; 3] = [0.2, 0.5, 2.0];
const END_STEPS: [f64; 3] = [0.005, 0.02, 0.05];
/// The bias is first scanned over this range [deg] in whole degrees: the farm's power has
/// a minimum near each direction a row aligns, so a local search alone can stop at the wrong
/// one.
const BIAS_SCAN: i32 = 10;

/// Fits a [`Calibration`] to the `train` windows by least squares on turbine power, scanning
/// the bias and then refining all three by a pattern search; scores it on `test`.
pub fn fit(
    turbine: &Turbine,
    train: &[Sample],
    test: &[Sample],
    opts: FitOptions,
    progress: &dyn Fn(u64),
) -> Result<Fit> {
    if train.is_empty() {
        return Err(Error::invalid(
            "data",
            "no training windows to calibrate on",
        ));
    }
    let rated = turbine.rated_power();
    let evaluations = std::cell::Cell::new(0u64);
    let cost = |turbulence: Turbulence, x: [f64; 3]| -> Result<f64> {
        let c = Calibration {
            expansion_scale: x[0],
            yaw_loss_exponent: x[1],
            direction_bias: x[2],
        };
        if c.validate().is_err() {
            return Ok(f64::INFINITY);
        }
        let m = model(turbine, opts.variant, opts.rotor_average, turbulence, &c)?;
        evaluations.set(evaluations.get() + 1);
        progress(evaluations.get());
        Ok(score(m.as_ref(), train, rated)?.turbine_rmse_pct)
    };
    let turbulence = opts.turbulence;
    turbulence.check_variant(opts.variant)?;
    let d = Calibration::default();
    let mut x = [d.expansion_scale, d.yaw_loss_exponent, 0.0];
    let mut fx = f64::INFINITY;
    for b in -BIAS_SCAN..=BIAS_SCAN {
        let y = [x[0], x[1], b as f64];
        let fy = cost(turbulence, y)?;
        if fy < fx {
            (fx, x[2]) = (fy, y[2]);
        }
    }
    let mut step = START_STEPS;
    while (0..3).any(|k| step[k] >= END_STEPS[k]) {
        let mut moved = false;
        for k in (0..3).filter(|&k| step[k] >= END_STEPS[k]) {
            for sign in [1.0, -1.0] {
                let mut y = x;
                y[k] += sign * step[k];
                let fy = cost(turbulence, y)?;
                if fy < fx {
                    (fx, x, moved) = (fy, y, true);
                    break;
                }
            }
        }
        if !moved {
            step = step.map(|s| s / 2.0);
        }
    }
    let calibration = Calibration {
        expansion_scale: x[0],
        yaw_loss_exponent: x[1],
        direction_bias: x[2],
    };
    let before = model(
        turbine,
        opts.variant,
        opts.rotor_average,
        Turbulence::None,
        &Calibration::default(),
    )?;
    let after = model(
        turbine,
        opts.variant,
        opts.rotor_average,
        turbulence,
        &calibration,
    )?;
    Ok(Fit {
        variant: opts.variant,
        rotor_average: opts.rotor_average,
        turbulence,
        calibration,
        evaluations: evaluations.get(),
        train_before: score(before.as_ref(), train, rated)?,
        train_after: score(after.as_ref(), train, rated)?,
        test_before: score(before.as_ref(), test, rated)?,
        test_after: score(after.as_ref(), test, rated)?,
    })
}
