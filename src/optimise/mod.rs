//! Yaw optimisers over any [`FarmPower`]: the paper's genetic algorithm, FLORIS-style
//! Serial-Refine, zero-model geometric yaw, and an anytime combination for live control.
//!
//! Every optimiser works through [`Search`], which owns the bookkeeping they share: which
//! turbines are free (only those whose wake reaches another turbine), the evaluation and
//! wall-clock budget, the best configuration found so far (so any stop returns it), and the
//! optional record of every evaluated configuration. The zero-yaw baseline is always
//! evaluated first, so even a zero budget returns a valid answer.

mod anytime;
mod ga;
mod geometric;
mod serial_refine;

use std::time::Instant;

use serde::{Deserialize, Serialize};

pub use anytime::AnytimeSettings;
pub use ga::GaSettings;
pub use geometric::{geometric_yaw, GeometricSettings};
pub use serial_refine::SerialRefineSettings;

use crate::error::{Error, Result};
use crate::limits;
use crate::objective::travel::{Travel, TravelCharged};
use crate::objective::{FarmModel, FarmPower, WindCondition, WindFrame};

/// One yaw-optimisation problem: a prepared objective plus the geometry the optimisers need.
pub struct Problem<'a> {
    pub objective: &'a dyn FarmPower,
    /// Turbine positions (east, north) [m], in the objective's turbine order.
    pub xy: &'a [[f64; 2]],
    /// Wind direction the objective was prepared for [deg].
    pub wd: f64,
    pub rotor_diameter: f64,
    /// Yaw bounds [deg], lo ≤ hi.
    pub bounds: (f64, f64),
    /// Which turbines may move; `None` frees exactly those whose wake reaches another
    /// turbine ([`wake_reaches`]). The data generator frees all, as the paper's GA did.
    pub free: Option<&'a [bool]>,
}

/// When to stop: whichever limit comes first. `None` means no limit of that kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// Farm-power evaluations (a configuration costs [`FarmPower::cost`]), the zero-yaw
    /// baseline not counted.
    pub evaluations: Option<u64>,
    /// Wall-clock seconds.
    pub seconds: Option<f64>,
}

/// A configuration the search evaluated (kept only when asked; the data generator needs it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluated {
    /// GA generation, or the optimiser's step index.
    pub step: usize,
    pub yaw: Vec<f64>,
    pub farm_power: f64,
}

/// What an optimiser returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Best yaw found [deg], one per turbine.
    pub yaw: Vec<f64>,
    /// Farm power at `yaw` [W].
    pub farm_power: f64,
    /// Farm power at zero yaw, same model [W].
    pub baseline_farm_power: f64,
    /// Model evaluations spent, the baseline included.
    pub evaluations: u64,
    pub seconds: f64,
    /// Best farm power after each generation or pass [W].
    pub history: Vec<f64>,
    /// Every evaluated configuration, when recording was asked for.
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub evaluated: Vec<Evaluated>,
}

impl Outcome {
    /// (P − P0)/P0; 0 when the farm makes nothing at zero yaw (below cut-in).
    pub fn gain(&self) -> f64 {
        if self.baseline_farm_power > 0.0 {
            self.farm_power / self.baseline_farm_power - 1.0
        } else {
            0.0
        }
    }
}

impl Budget {
    /// Checks a budget a user gives: one that allows no evaluation would never steer
    /// (optimisers themselves take any budget, and return the baseline on a zero one).
    pub fn validate(&self) -> Result<()> {
        if let Some(e) = self.evaluations {
            limits::check_count("budget_evaluations", e, 1, limits::MAX_EVALUATIONS)?;
        }
        if let Some(s) = self.seconds {
            limits::POSITIVE.check("budget_seconds", s)?;
        }
        Ok(())
    }
}

/// Checks yaw bounds: each within [`limits::YAW`], `yaw_min ≤ yaw_max`.
pub fn check_bounds(yaw_min: f64, yaw_max: f64) -> Result<()> {
    limits::YAW.check("yaw_min", yaw_min)?;
    limits::YAW.check("yaw_max", yaw_max)?;
    if yaw_min > yaw_max {
        return Err(Error::invalid(
            "yaw bounds",
            format!("yaw_min {yaw_min} is above yaw_max {yaw_max}"),
        ));
    }
    Ok(())
}

/// The optimisers, with their settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Optimiser {
    Ga(GaSettings),
    SerialRefine(SerialRefineSettings),
    Geometric(GeometricSettings),
    Anytime(AnytimeSettings),
}

impl Optimiser {
    /// Checks the settings against their ranges and the stated maxima ([`limits`]).
    pub fn validate(&self) -> Result<()> {
        match self {
            Optimiser::Ga(s) => s.validate(),
            Optimiser::SerialRefine(s) => s.validate(),
            Optimiser::Geometric(s) => s.validate(),
            Optimiser::Anytime(s) => s.validate(),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Optimiser::Ga(_) => "ga",
            Optimiser::SerialRefine(_) => "serial-refine",
            Optimiser::Geometric(_) => "geometric",
            Optimiser::Anytime(_) => "anytime",
        }
    }

    /// Runs the optimiser. `seed` (a yaw vector) warm-starts the optimisers that take one.
    pub fn run(
        &self,
        problem: &Problem<'_>,
        budget: Budget,
        warm_start: Option<&[f64]>,
        record: bool,
    ) -> Result<Outcome> {
        self.validate()?;
        let mut search = Search::new(problem, budget, record)?;
        if let Some(seed) = warm_start {
            search.check_seed(seed)?;
        }
        match self {
            Optimiser::Ga(s) => ga::run(&mut search, s, warm_start)?,
            Optimiser::SerialRefine(s) => serial_refine::run(&mut search, s, warm_start)?,
            Optimiser::Geometric(s) => {
                let yaw = geometric_yaw(problem, s);
                search.evaluate(&yaw, 0)?;
            }
            Optimiser::Anytime(s) => anytime::run(&mut search, s, warm_start)?,
        }
        Ok(search.finish())
    }
}

/// A turbine's wake counts as reaching another turbine when that one stands downstream
/// inside the Jensen-like cone |cross-wind| < D + 0.1·downwind (the cone geometric yaw uses).
pub const WAKE_CONE_SLOPE: f64 = 0.1;

/// For each turbine, whether its wake reaches any other turbine for wind from `wd`.
pub fn wake_reaches(xy: &[[f64; 2]], wd: f64, rotor_diameter: f64) -> Vec<bool> {
    let frame = WindFrame::new(wd);
    (0..xy.len())
        .map(|i| {
            (0..xy.len()).any(|j| {
                j != i && wake_cone_distance(&frame, xy[i], xy[j], rotor_diameter).is_some()
            })
        })
        .collect()
}

/// How far downstream of `from` a turbine at `to` stands [m] when it is inside `from`'s wake
/// cone in `frame`; `None` outside it.
pub fn wake_cone_distance(
    frame: &WindFrame,
    from: [f64; 2],
    to: [f64; 2],
    rotor_diameter: f64,
) -> Option<f64> {
    let (dw, cw) = frame.offset(from, to);
    (dw > 0.0 && cw.abs() < rotor_diameter + WAKE_CONE_SLOPE * dw).then_some(dw)
}

/// The shared state of one optimisation run.
pub struct Search<'p> {
    problem: &'p Problem<'p>,
    /// Turbines the optimiser may move; the rest stay at [`Search::rest_yaw`].
    free: Vec<usize>,
    rest_yaw: f64,
    budget: Budget,
    start: Instant,
    spent: u64,
    best_yaw: Vec<f64>,
    best_power: f64,
    baseline: f64,
    history: Vec<f64>,
    record: bool,
    evaluated: Vec<Evaluated>,
    scratch: Vec<f64>,
}

impl<'p> Search<'p> {
    fn new(problem: &'p Problem<'p>, budget: Budget, record: bool) -> Result<Self> {
        let n = problem.objective.n_turbines();
        if problem.xy.len() != n {
            return Err(Error::invalid(
                "layout",
                format!(
                    "{} positions for an objective of {n} turbines",
                    problem.xy.len()
                ),
            ));
        }
        let (lo, hi) = problem.bounds;
        check_bounds(lo, hi)?;
        if let Some(s) = budget.seconds {
            limits::NON_NEGATIVE.check("budget_seconds", s)?;
        }
        // Turbines held still sit at the allowed yaw closest to zero.
        let rest_yaw = 0f64.clamp(lo, hi);
        let mask = match problem.free {
            Some(m) if m.len() != n => {
                return Err(Error::invalid(
                    "free",
                    format!("{} flags for {n} turbines", m.len()),
                ))
            }
            Some(m) => m.to_vec(),
            None => wake_reaches(problem.xy, problem.wd, problem.rotor_diameter),
        };
        let free = mask
            .iter()
            .enumerate()
            .filter(|(_, r)| **r)
            .map(|(i, _)| i)
            .collect();
        let zero = vec![0.0; n];
        let baseline = problem.objective.farm_power(&zero)?;
        if !baseline.is_finite() {
            return Err(Error::invalid(
                "objective",
                format!("returned farm power {baseline} at zero yaw"),
            ));
        }
        let rest = vec![rest_yaw; n];
        let rest_power = if rest_yaw == 0.0 {
            baseline
        } else {
            problem.objective.farm_power(&rest)?
        };
        let mut search = Search {
            problem,
            free,
            rest_yaw,
            budget,
            start: Instant::now(),
            spent: 0,
            best_yaw: rest,
            best_power: rest_power,
            baseline,
            history: Vec::new(),
            record,
            evaluated: Vec::new(),
            scratch: Vec::new(),
        };
        if record {
            search.evaluated.push(Evaluated {
                step: 0,
                yaw: zero,
                farm_power: baseline,
            });
        }
        Ok(search)
    }

    pub fn n_turbines(&self) -> usize {
        self.best_yaw.len()
    }

    /// Indices of the turbines being optimised.
    pub fn free(&self) -> &[usize] {
        &self.free
    }

    pub fn bounds(&self) -> (f64, f64) {
        self.problem.bounds
    }

    pub fn problem(&self) -> &Problem<'_> {
        self.problem
    }

    /// A yaw vector with every turbine at rest (held turbines keep this value throughout).
    pub fn rest(&self) -> Vec<f64> {
        vec![self.rest_yaw; self.n_turbines()]
    }

    pub fn best(&self) -> (&[f64], f64) {
        (&self.best_yaw, self.best_power)
    }

    /// Configurations still allowed (u64::MAX when unlimited; 0 once time is up).
    pub fn remaining(&self) -> u64 {
        if let Some(s) = self.budget.seconds {
            if self.start.elapsed().as_secs_f64() >= s {
                return 0;
            }
        }
        match self.budget.evaluations {
            Some(max) => max.saturating_sub(self.spent) / self.problem.objective.cost().max(1),
            None => u64::MAX,
        }
    }

    pub fn exhausted(&self) -> bool {
        self.remaining() == 0
    }

    fn check_seed(&self, seed: &[f64]) -> Result<()> {
        if seed.len() != self.n_turbines() {
            return Err(Error::invalid(
                "warm start",
                format!("{} yaws for {} turbines", seed.len(), self.n_turbines()),
            ));
        }
        crate::error::ensure_finite("warm start", seed)
    }

    /// Makes a candidate legal: clamps free turbines to the bounds, resets held ones.
    pub fn legalise(&self, yaw: &mut [f64]) {
        let (lo, hi) = self.problem.bounds;
        let mut held = vec![true; yaw.len()];
        for &i in &self.free {
            held[i] = false;
            yaw[i] = yaw[i].clamp(lo, hi);
        }
        for (y, h) in yaw.iter_mut().zip(held) {
            if h {
                *y = self.rest_yaw;
            }
        }
    }

    /// Evaluates candidate rows (B×N) in one batch, as many as the budget allows, after
    /// [`Search::legalise`]. Returns the powers of the rows evaluated (maybe fewer than B).
    pub fn evaluate(&mut self, candidates: &[f64], step: usize) -> Result<Vec<f64>> {
        let n = self.n_turbines();
        let rows = (candidates.len() / n).min(self.remaining().min(usize::MAX as u64) as usize);
        if rows == 0 {
            return Ok(Vec::new());
        }
        let mut batch = std::mem::take(&mut self.scratch);
        batch.clear();
        batch.extend_from_slice(&candidates[..rows * n]);
        for row in batch.chunks_mut(n) {
            self.legalise(row);
        }
        let mut powers = vec![0.0; rows];
        self.problem
            .objective
            .farm_power_batch(&batch, &mut powers)?;
        self.spent += rows as u64 * self.problem.objective.cost();
        for (row, &p) in batch.chunks(n).zip(&powers) {
            if !p.is_finite() {
                return Err(Error::invalid(
                    "objective",
                    format!("returned farm power {p}"),
                ));
            }
            if p > self.best_power {
                self.best_power = p;
                self.best_yaw.copy_from_slice(row);
            }
            if self.record {
                self.evaluated.push(Evaluated {
                    step,
                    yaw: row.to_vec(),
                    farm_power: p,
                });
            }
        }
        self.scratch = batch;
        Ok(powers)
    }

    /// Appends the best power so far to the convergence history.
    pub fn mark_step(&mut self) {
        self.history.push(self.best_power);
    }

    fn finish(self) -> Outcome {
        Outcome {
            yaw: self.best_yaw,
            farm_power: self.best_power,
            baseline_farm_power: self.baseline,
            evaluations: self.spent + self.problem.objective.cost(),
            seconds: self.start.elapsed().as_secs_f64(),
            history: self.history,
            evaluated: self.evaluated,
        }
    }
}

/// The result for the whole farm when some turbines are unavailable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FarmOutcome {
    /// Yaw per turbine of the full layout [deg]; 0 for unavailable turbines.
    pub yaw: Vec<f64>,
    pub available: Vec<bool>,
    /// The optimisation over the available turbines only (their order, their count).
    pub outcome: Outcome,
}

/// Optimises the available turbines of a farm: unavailable ones are removed from the model
/// (their wakes are gone), then commanded 0. With `travel`, the objective is charged for
/// the change of offsets ([`TravelCharged`]), and so is the outcome's farm power.
#[allow(clippy::too_many_arguments)]
pub fn optimise_farm(
    model: &dyn FarmModel,
    xy: &[[f64; 2]],
    available: &[bool],
    wind: WindCondition,
    bounds: (f64, f64),
    optimiser: &Optimiser,
    budget: Budget,
    warm_start: Option<&[f64]>,
    travel: Option<Travel<'_>>,
) -> Result<FarmOutcome> {
    if available.len() != xy.len() {
        return Err(Error::invalid(
            "available",
            format!("{} flags for {} turbines", available.len(), xy.len()),
        ));
    }
    let kept: Vec<usize> = (0..xy.len()).filter(|&i| available[i]).collect();
    if kept.is_empty() {
        return Err(Error::invalid("available", "no turbine is available"));
    }
    let sub_xy: Vec<[f64; 2]> = kept.iter().map(|&i| xy[i]).collect();
    let sub_seed: Option<Vec<f64>> = warm_start.map(|w| kept.iter().map(|&i| w[i]).collect());
    let prepared = model.prepare(&sub_xy, wind)?;
    let charged = match travel {
        Some(t) if t.from.len() != xy.len() => {
            return Err(Error::invalid(
                "travel",
                format!("{} offsets for {} turbines", t.from.len(), xy.len()),
            ))
        }
        Some(t) => Some(TravelCharged {
            inner: prepared.as_ref(),
            from: kept.iter().map(|&i| t.from[i]).collect(),
            watts_per_degree: t.watts_per_degree,
        }),
        None => None,
    };
    let objective: &dyn FarmPower = match &charged {
        Some(c) => c,
        None => prepared.as_ref(),
    };
    let problem = Problem {
        objective,
        xy: &sub_xy,
        wd: wind.wd,
        rotor_diameter: model.rotor_diameter(),
        bounds,
        free: None,
    };
    let outcome = optimiser.run(&problem, budget, sub_seed.as_deref(), false)?;
    let mut yaw = vec![0.0; xy.len()];
    for (k, &i) in kept.iter().enumerate() {
        yaw[i] = outcome.yaw[k];
    }
    Ok(FarmOutcome {
        yaw,
        available: available.to_vec(),
        outcome,
    })
}
