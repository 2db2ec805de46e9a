//! Many seeds of the plant's wind, each run offline ([`super::simulate`]) with the controller
//! as configured and with its twin (deterministic if the configuration is robust, robust with
//! the default uncertainty if not), each against the greedy run of its seed (`simulate`
//! makes it again for each controller; it is the same run, and cheap beside the steered one).

use serde::Serialize;

use super::{losing_share, simulate, ClosedLoop, Window};
use crate::control::config::NodeConfig;
use crate::error::{Error, Result};
use crate::objective::uncertainty::Uncertainty;
use crate::plant::{PlantConfig, WindSource};
use crate::plot::{Mark, Panel, RGBColor, Series, TimeSeriesFigure};

/// One controller over one seed.
#[derive(Debug, Clone, Serialize)]
pub struct SeedResult {
    pub seed: u64,
    pub steered_mwh: f64,
    pub greedy_mwh: f64,
    pub mean_gain_pct: f64,
    pub yaw_travel_deg_per_turbine_hour: f64,
    pub drive_starts: u64,
    pub losing_window_share: f64,
    pub decisions: u64,
    pub fallbacks: u64,
    pub windows: Vec<Window>,
}

/// One controller over every seed: means over the seeds, totals of the counts.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    /// The objective, as its decisions name it.
    pub objective: String,
    pub uncertainty: Option<Uncertainty>,
    pub mean_gain_pct: f64,
    pub yaw_travel_deg_per_turbine_hour: f64,
    pub greedy_yaw_travel_deg_per_turbine_hour: f64,
    /// Over the windows of every seed.
    pub losing_window_share: f64,
    pub decisions: u64,
    pub fallbacks: u64,
    pub seeds: Vec<SeedResult>,
}

/// What `wakesteer demo --seeds` writes: the configured controller's figures at the top,
/// its twin's under `compared`.
#[derive(Debug, Clone, Serialize)]
pub struct SeedsReport {
    #[serde(flatten)]
    pub configured: Evaluation,
    pub compared: Evaluation,
    /// The plant's direction fluctuation [deg] and the sim minutes of each run.
    pub direction_std: f64,
    pub minutes: f64,
}

/// The configured controller's twin: robust if it is deterministic, and the reverse.
pub fn twin(node: &NodeConfig) -> NodeConfig {
    let mut other = node.clone();
    other.objective.uncertainty = match node.objective.uncertainty {
        Some(_) => None,
        None => Some(Uncertainty::default()),
    };
    other
}

/// Runs every seed of `plant` (its generator reseeded) under `node` and its twin;
/// `progress` hears after each run.
pub fn evaluate(
    node: &NodeConfig,
    plant: &PlantConfig,
    seeds: &[u64],
    mut progress: impl FnMut(),
) -> Result<SeedsReport> {
    let WindSource::Generator(g) = &plant.wind else {
        return Err(Error::invalid(
            "wind",
            "seeds need the plant's wind generator, not a CSV series",
        ));
    };
    if seeds.is_empty() {
        return Err(Error::invalid("seeds", "none given"));
    }
    let controllers = [node.clone(), twin(node)];
    let mut results: [Vec<(SeedResult, f64)>; 2] = [Vec::new(), Vec::new()];
    for &seed in seeds {
        let plant = PlantConfig {
            seed,
            ..plant.clone()
        };
        for (c, out) in controllers.iter().zip(results.iter_mut()) {
            let run = simulate(c, &plant, None)?;
            out.push(seed_result(seed, &run));
            progress();
        }
    }
    let [configured, compared] = results;
    Ok(SeedsReport {
        configured: aggregate(&controllers[0], configured),
        compared: aggregate(&controllers[1], compared),
        direction_std: g.direction_std,
        minutes: plant.duration / 60.0,
    })
}

/// A seed's figures and the greedy run's yaw travel.
fn seed_result(seed: u64, run: &ClosedLoop) -> (SeedResult, f64) {
    let s = run.summary();
    let windows = run.windows();
    (
        SeedResult {
            seed,
            steered_mwh: s.energy_steering_mwh,
            greedy_mwh: s.energy_greedy_mwh,
            mean_gain_pct: 100.0 * s.gain,
            yaw_travel_deg_per_turbine_hour: s.yaw_travel_deg_per_turbine_hour,
            drive_starts: s.drive_starts,
            losing_window_share: s.losing_window_share,
            decisions: s.decisions,
            fallbacks: s.fallbacks,
            windows,
        },
        s.greedy_yaw_travel_deg_per_turbine_hour,
    )
}

/// The objective a controller maximises, in words.
pub fn objective_label(node: &NodeConfig) -> String {
    use crate::objective::uncertainty::WdStd;
    let base = node.objective.kind.name();
    match &node.objective.uncertainty {
        None => format!("{base}, deterministic"),
        Some(u) => {
            let std = match u.wd_std {
                WdStd::Fixed(s) => format!("{s}°"),
                WdStd::Estimate(_) => format!("estimated over {} s", u.spread_seconds),
            };
            format!(
                "{base} over wd σ {std} ⊕ sensor {}° (spacing {}°)",
                u.sensor_std, u.spacing
            )
        }
    }
}

fn aggregate(node: &NodeConfig, runs: Vec<(SeedResult, f64)>) -> Evaluation {
    let n = runs.len().max(1) as f64;
    let mean = |f: &dyn Fn(&SeedResult) -> f64| runs.iter().map(|(r, _)| f(r)).sum::<f64>() / n;
    let windows: Vec<Window> = runs
        .iter()
        .flat_map(|(r, _)| r.windows.iter().copied())
        .collect();
    Evaluation {
        objective: objective_label(node),
        uncertainty: node.objective.uncertainty,
        mean_gain_pct: mean(&|r| r.mean_gain_pct),
        yaw_travel_deg_per_turbine_hour: mean(&|r| r.yaw_travel_deg_per_turbine_hour),
        greedy_yaw_travel_deg_per_turbine_hour: runs.iter().map(|(_, g)| g).sum::<f64>() / n,
        losing_window_share: losing_share(&windows),
        decisions: runs.iter().map(|(r, _)| r.decisions).sum(),
        fallbacks: runs.iter().map(|(r, _)| r.fallbacks).sum(),
        seeds: runs.into_iter().map(|(r, _)| r).collect(),
    }
}

impl SeedsReport {
    /// Gain per 10-minute window against the wind's direction spread in it, both controllers.
    pub fn figure(&self) -> TimeSeriesFigure {
        let dots = |e: &Evaluation, colour| Series {
            label: format!(
                "{}: mean {:+.2} %, {:.0} % of windows losing",
                if e.uncertainty.is_some() {
                    "robust"
                } else {
                    "deterministic"
                },
                e.mean_gain_pct,
                100.0 * e.losing_window_share
            ),
            colour,
            mark: Mark::Dots,
            points: e
                .seeds
                .iter()
                .flat_map(|s| &s.windows)
                .map(|w| (w.direction_spread, 100.0 * w.gain))
                .collect(),
        };
        let (robust, deterministic) = match self.configured.uncertainty {
            Some(_) => (&self.configured, &self.compared),
            None => (&self.compared, &self.configured),
        };
        TimeSeriesFigure {
            title: format!(
                "steering gain per 10-minute window, {} seeds, direction_std {}°",
                self.configured.seeds.len(),
                self.direction_std
            ),
            x_desc: "circular std of the true wind direction in the window [deg]".into(),
            panels: vec![Panel {
                y_desc: "energy gain over greedy [%]".into(),
                series: vec![
                    dots(deterministic, RGBColor(200, 40, 40)),
                    dots(robust, RGBColor(30, 90, 200)),
                ],
            }],
        }
    }
}
