//! `wakesteer demo`: the plant and the controller in one process over loopback DDS, in sim
//! time, then the same wind with steering off; the energy of each and a figure.

use serde::Serialize;

use super::{run, run_plant};
use crate::control::config::NodeConfig;
use crate::control::session::SessionReport;
use crate::error::{Error, Result};
use crate::plant::{Plant, PlantConfig, Trace};
use crate::plot::{Panel, RGBColor, Series, TimeSeriesFigure};

/// The closed loop and its greedy twin: what `wakesteer demo` reports.
pub struct DemoReport {
    /// The plant steered by the controller over DDS.
    pub steered: Trace,
    /// The same plant and wind with every offset commanded 0 (run offline, no controller).
    pub greedy: Trace,
    pub node: SessionReport,
    /// Wall time of the closed-loop run [s].
    pub wall_seconds: f64,
}

/// Runs the plant and the controller (in sim time) together over DDS until the plant's
/// duration has run, then the same wind with steering off.
pub async fn run_demo(mut node: NodeConfig, plant: PlantConfig) -> Result<DemoReport> {
    node.use_sim_time = true;
    let started = std::time::Instant::now();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let controller = tokio::spawn(run(node, async {
        let _ = stop_rx.await;
    }));
    let steered = run_plant(plant.clone(), async {
        let _ = tokio::signal::ctrl_c().await;
    })
    .await;
    let _ = stop_tx.send(());
    let node = controller.await.map_err(Error::ros("controller task"))??;
    let steered = steered?;
    let wall_seconds = started.elapsed().as_secs_f64();
    let (layout, model) = plant.load_farm()?;
    let greedy =
        tokio::task::block_in_place(|| Plant::new(&plant, &layout, model)?.run_open_loop())?;
    Ok(DemoReport {
        steered,
        greedy,
        node,
        wall_seconds,
    })
}

/// The demo's figures: energy with and without steering over the sim time both runs covered
/// (a Ctrl-C ends the steered one early).
#[derive(Debug, Clone, Serialize)]
pub struct DemoSummary {
    pub sim_seconds: f64,
    pub wall_seconds: f64,
    pub energy_steering_mwh: f64,
    pub energy_greedy_mwh: f64,
    pub gain: f64,
    pub decisions: u64,
    pub fallbacks: u64,
    pub invalid_wind: u64,
    pub invalid_turbine_states: u64,
    pub recordings: Vec<std::path::PathBuf>,
}

impl DemoReport {
    /// Samples both runs covered.
    fn samples(&self) -> usize {
        self.steered.t.len().min(self.greedy.t.len())
    }

    /// Energy and gain over the common sim time; `publish_period` is the plant's [s].
    pub fn summary(&self, publish_period: f64) -> DemoSummary {
        let n = self.samples();
        let energy = |tr: &Trace| tr.farm_power[..n].iter().sum::<f64>() * publish_period / 3.6e9;
        let (steered, greedy) = (energy(&self.steered), energy(&self.greedy));
        let c = self.node.counters;
        DemoSummary {
            sim_seconds: n as f64 * publish_period,
            wall_seconds: self.wall_seconds,
            energy_steering_mwh: steered,
            energy_greedy_mwh: greedy,
            gain: if greedy > 0.0 {
                steered / greedy - 1.0
            } else {
                0.0
            },
            decisions: self.node.decisions,
            fallbacks: c.fallbacks,
            invalid_wind: c.invalid_wind,
            invalid_turbine_states: c.invalid_turbines,
            recordings: self.node.files.clone(),
        }
    }

    /// Farm power of both runs, the actual yaw offsets and the true wind direction over time.
    pub fn figure(&self, summary: &DemoSummary) -> TimeSeriesFigure {
        let n = self.samples();
        let t: Vec<f64> = self.steered.t[..n].iter().map(|t| t / 60.0).collect();
        let power = |tr: &Trace| {
            t.iter()
                .zip(&tr.farm_power)
                .map(|(t, p)| (*t, p / 1e6))
                .collect()
        };
        let turbines = self.steered.yaw_offset.first().map_or(0, |y| y.len());
        let yaw_series = (0..turbines)
            .map(|i| Series {
                label: String::new(),
                colour: RGBColor(
                    40 + (150 * i / turbines.max(1)) as u8,
                    90,
                    200 - (150 * i / turbines.max(1)) as u8,
                ),
                points: t
                    .iter()
                    .zip(&self.steered.yaw_offset)
                    .map(|(t, y)| (*t, y[i]))
                    .collect(),
            })
            .collect();
        TimeSeriesFigure {
            title: format!(
                "wakesteer demo: steering {:+.2} % energy over {:.0} min",
                100.0 * summary.gain,
                summary.sim_seconds / 60.0
            ),
            x_desc: "sim time [min]".into(),
            panels: vec![
                Panel {
                    y_desc: "farm power [MW]".into(),
                    series: vec![
                        Series {
                            label: "steering".into(),
                            colour: RGBColor(200, 40, 40),
                            points: power(&self.steered),
                        },
                        Series {
                            label: "greedy (zero offsets)".into(),
                            colour: RGBColor(60, 60, 60),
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
                        points: t
                            .iter()
                            .zip(&self.steered.wind)
                            .map(|(t, w)| (*t, w.wd))
                            .collect(),
                    }],
                },
            ],
        }
    }
}
