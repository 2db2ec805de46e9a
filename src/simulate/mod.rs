//! The closed loop: the simulated plant ([`crate::plant`]) under the control core, and the same
//! wind with steering off, judged by energy, yaw-drive wear and 10-minute windows.
//!
//! [`simulate`] runs the loop in one process through the same [`Session`] as the node, in
//! lockstep by construction: at each step the plant's measurements go in, a decision that
//! falls due is made and its setpoints reach the drives, then sim time moves on. The DDS demo
//! (`ros::run_demo`) runs the same loop in lockstep sim time, so a seed gives the same
//! energies, decisions and fallbacks on any machine. [`seeds`] evaluates many seeds, with
//! and without direction uncertainty in the objective.

pub mod seeds;

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use crate::control::config::NodeConfig;
use crate::control::session::{Session, SessionReport, Tick};
use crate::error::{Error, Result};
use crate::io::record::{Qos, Recorder, Topic};
use crate::memory::MemoryHour;
use crate::plant::{Plant, PlantConfig, Sample, Trace};
use crate::plot::{Mark, Panel, RGBColor, Series, TimeSeriesFigure};

/// One closed-loop run and its greedy twin.
pub struct ClosedLoop {
    /// The plant steered by the controller.
    pub steered: Trace,
    /// The same plant and wind with every offset commanded 0.
    pub greedy: Trace,
    pub session: SessionReport,
    /// Wall time of the steered run [s].
    pub wall_seconds: f64,
    /// Whether sim time waited for every decision (always offline; over DDS when the plant's
    /// lockstep is on).
    pub lockstep: bool,
}

/// A steering loses a window when it makes this much less energy than greedy in it.
pub const LOSING_MARGIN: f64 = 0.005;

/// The topic of the plant's true wind in `simulate`'s recordings (simulation only).
pub const TRUE_WIND_TOPIC: &str = "/wakesteer/sim/true_wind";

/// Runs `plant` under the controller `node` describes, offline and in lockstep, recording to
/// `record` if given, then the same plant with steering off.
pub fn simulate(
    node: &NodeConfig,
    plant: &PlantConfig,
    record: Option<&Path>,
) -> Result<ClosedLoop> {
    let (farm, model) = node.load_farm()?;
    let (plant_layout, plant_model) = plant.load_farm()?;
    if plant_layout.ids() != farm.layout.ids() {
        return Err(Error::invalid(
            "layout",
            "the controller's and the plant's layouts name different turbines",
        ));
    }
    if node
        .recorded_topics()
        .iter()
        .any(|t| t.name == TRUE_WIND_TOPIC)
    {
        return Err(Error::invalid(
            "topics",
            format!("{TRUE_WIND_TOPIC} is the simulation's own topic"),
        ));
    }
    let recorder = record
        .map(|dir| {
            Recorder::create(
                dir,
                "simulate",
                recorded_topics(node),
                node.session_metadata(&farm, "simulate"),
                node.rotation(),
            )
        })
        .transpose()?;
    let mut session = Session::new(node, &farm, model.as_ref(), recorder)?;
    let mut p = Plant::new(plant, &plant_layout, plant_model.clone())?;
    let started = Instant::now();
    while !p.finished() {
        let now = p.now();
        if let Some(m) = p.publication()? {
            session.record(TRUE_WIND_TOPIC, now, &m.true_wind)?;
            if let Err(e) = session.on_wind(now, &m.wind)? {
                tracing::warn!("{e}");
            }
            if let Err(e) = session.on_turbines(now, &m.states)? {
                tracing::warn!("{e}");
            }
        }
        match session.tick(now)? {
            Tick::Idle => {}
            Tick::Setpoints(sp) => p.command(&sp)?,
            Tick::Decide => {
                let out = session.decide(now)?;
                if !out.decision.fallback.is_empty() {
                    tracing::warn!(
                        "decision {}: fallback: {}",
                        out.decision.sequence,
                        out.decision.fallback
                    );
                }
                p.command(&out.setpoints)?;
            }
        }
        p.step()?;
    }
    let wall_seconds = started.elapsed().as_secs_f64();
    let steered = p.trace;
    let greedy = Plant::new(plant, &plant_layout, plant_model)?.run_open_loop(steered.rows)?;
    Ok(ClosedLoop {
        steered,
        greedy,
        session: session.finish(),
        wall_seconds,
        lockstep: true,
    })
}

/// The node's topics and the plant's truth.
fn recorded_topics(node: &NodeConfig) -> Vec<Topic> {
    let mut topics = node.recorded_topics();
    topics.push(Topic {
        name: TRUE_WIND_TOPIC.into(),
        type_name: "wakesteer_msgs/msg/WindCondition",
        qos: Qos {
            depth: node.topics.depth,
            transient_local: false,
        },
        simulation_only: true,
    });
    topics
}

/// Energy of both runs over one window of sim time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Window {
    /// Start of the window [sim s].
    pub start: f64,
    /// Circular standard deviation of the true wind direction in the window [deg].
    pub direction_spread: f64,
    /// Energy with steering over greedy, − 1.
    pub gain: f64,
}

/// The figures of one closed-loop run: what `demo` and `simulate` print.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub sim_seconds: f64,
    pub wall_seconds: f64,
    /// Sim seconds per wall second the steered run reached.
    pub speed_up: f64,
    pub lockstep: bool,
    /// Control instants at which the lockstep gave up waiting for a decision.
    pub overruns: u64,
    pub energy_steering_mwh: f64,
    pub energy_greedy_mwh: f64,
    pub gain: f64,
    pub yaw_travel_deg_per_turbine_hour: f64,
    pub greedy_yaw_travel_deg_per_turbine_hour: f64,
    pub drive_starts: u64,
    pub greedy_drive_starts: u64,
    /// Share of whole 10-minute windows in which steering made over 0.5 % less than greedy.
    pub losing_window_share: f64,
    pub decisions: u64,
    pub fallbacks: u64,
    pub invalid_wind: u64,
    pub invalid_turbine_states: u64,
    /// Times the controller node joined DDS again after hearing nothing, and the samples
    /// DDS lost before it read them (0 outside DDS).
    pub rejoins: u64,
    pub lost_wind: u64,
    pub lost_turbine_states: u64,
    /// Wall time of a decision, median and 99th percentile [s].
    pub latency_p50_s: f64,
    pub latency_p99_s: f64,
    /// Resident memory right after each decision, by hour of sim time, and the last hour's
    /// most over the first hour's, − 1 (none under two hours).
    pub memory: Vec<MemoryHour>,
    pub resident_growth: Option<f64>,
    pub recordings: Vec<std::path::PathBuf>,
}

/// The `q`-quantile of `values` (nearest rank; 0 when empty).
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n => v[((q * n as f64).ceil() as usize).clamp(1, n) - 1],
    }
}

fn gain(steered: f64, greedy: f64) -> f64 {
    if greedy > 0.0 {
        steered / greedy - 1.0
    } else {
        0.0
    }
}

impl ClosedLoop {
    /// The whole 10-minute windows both runs covered.
    pub fn windows(&self) -> Vec<Window> {
        self.steered
            .windows
            .iter()
            .zip(&self.greedy.windows)
            .map(|(s, g)| Window {
                start: s.start,
                direction_spread: s.direction.mean_std().map_or(0.0, |(_, std)| std),
                gain: gain(s.power_sum, g.power_sum),
            })
            .collect()
    }

    pub fn summary(&self) -> Summary {
        let (steered, greedy) = (self.steered.energy_mwh(), self.greedy.energy_mwh());
        let c = self.session.counters;
        let windows = self.windows();
        let sim_seconds = self.steered.sim_seconds();
        let latency = &self.session.compute_seconds;
        Summary {
            sim_seconds,
            wall_seconds: self.wall_seconds,
            speed_up: sim_seconds / self.wall_seconds.max(1e-9),
            lockstep: self.lockstep,
            overruns: self.steered.overruns,
            energy_steering_mwh: steered,
            energy_greedy_mwh: greedy,
            gain: gain(steered, greedy),
            yaw_travel_deg_per_turbine_hour: self.steered.travel_per_turbine_hour(),
            greedy_yaw_travel_deg_per_turbine_hour: self.greedy.travel_per_turbine_hour(),
            drive_starts: self.steered.drive_starts,
            greedy_drive_starts: self.greedy.drive_starts,
            losing_window_share: losing_share(&windows),
            decisions: self.session.decisions,
            fallbacks: c.fallbacks,
            invalid_wind: c.invalid_wind,
            invalid_turbine_states: c.invalid_turbines,
            rejoins: self.session.transport.rejoins,
            lost_wind: self.session.transport.lost_wind,
            lost_turbine_states: self.session.transport.lost_turbines,
            latency_p50_s: quantile(latency, 0.5),
            latency_p99_s: quantile(latency, 0.99),
            memory: self.session.memory.hours.clone(),
            resident_growth: self.session.memory.growth(),
            recordings: self.session.files.clone(),
        }
    }

    /// Farm power of both runs, the actual yaw offsets and the true wind direction over time.
    pub fn figure(&self, summary: &Summary) -> TimeSeriesFigure {
        let over_time = |tr: &Trace, value: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
            tr.samples.iter().map(|s| (s.t / 60.0, value(s))).collect()
        };
        let power = |tr: &Trace| over_time(tr, &|s| s.farm_power / 1e6);
        let drawn = self.steered.drawn.len();
        let yaw_series = (0..drawn)
            .map(|i| Series {
                label: String::new(),
                colour: RGBColor(
                    40 + (150 * i / drawn.max(1)) as u8,
                    90,
                    200 - (150 * i / drawn.max(1)) as u8,
                ),
                mark: Mark::Line,
                points: over_time(&self.steered, &|s| s.yaw_offset[i]),
            })
            .collect();
        TimeSeriesFigure {
            title: format!(
                "closed loop: steering {:+.2} % energy over {:.0} min, yaw travel {:.0} deg per turbine-hour",
                100.0 * summary.gain,
                summary.sim_seconds / 60.0,
                summary.yaw_travel_deg_per_turbine_hour
            ),
            x_desc: "sim time [min]".into(),
            panels: vec![
                Panel {
                    y_desc: "farm power [MW]".into(),
                    series: vec![
                        Series {
                            label: "steering".into(),
                            colour: RGBColor(200, 40, 40),
                            mark: Mark::Line,
                            points: power(&self.steered),
                        },
                        Series {
                            label: "greedy (zero offsets)".into(),
                            colour: RGBColor(60, 60, 60),
                            mark: Mark::Line,
                            points: power(&self.greedy),
                        },
                    ],
                },
                Panel {
                    y_desc: "actual yaw offset [deg]".into(),
                    series: yaw_series,
                },
                Panel {
                    y_desc: "true wind direction [deg]".into(),
                    series: vec![Series {
                        label: String::new(),
                        colour: RGBColor(30, 120, 60),
                        mark: Mark::Line,
                        points: over_time(&self.steered, &|s| s.wd),
                    }],
                },
            ],
        }
    }
}

/// The share of `windows` in which steering lost more than [`LOSING_MARGIN`] to greedy.
pub fn losing_share(windows: &[Window]) -> f64 {
    if windows.is_empty() {
        return 0.0;
    }
    let losing = windows.iter().filter(|w| w.gain < -LOSING_MARGIN).count();
    losing as f64 / windows.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::circular_mean_std;

    #[test]
    fn quantiles_and_circular_spread() {
        assert_eq!(quantile(&[3.0, 1.0, 2.0, 4.0], 0.5), 2.0);
        assert_eq!(quantile(&[3.0, 1.0, 2.0, 4.0], 0.99), 4.0);
        assert_eq!(quantile(&[], 0.5), 0.0);
        let (_, steady) = circular_mean_std([270.0; 5].into_iter()).unwrap();
        assert!(steady < 1e-6);
        // ±2° either side of north, across 360: a mean of 0 and a spread of 2°.
        let (mean, s) = circular_mean_std([358.0, 2.0].into_iter()).unwrap();
        assert!(
            (s - 2.0).abs() < 1e-3 && mean.min(360.0 - mean) < 1e-9,
            "{mean} {s}"
        );
        assert_eq!(circular_mean_std(std::iter::empty()), None);
    }
}
