//! The paper's evaluation of a trained surrogate: accuracy on the test split (layouts never
//! seen in training), wind-direction sweeps against the wake simulator on Horns Rev 1 and two
//! unseen generated layouts, the last block's attention drawn on the farm, and the yaw
//! quality: the GA on the surrogate, re-scored by the wake simulator, against the GA on the
//! wake simulator itself.

use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::train::{accuracy_sums, prior_accuracy_sums, Accuracy, AccuracySums};
use super::{Network, Surrogate};
use crate::dataset::load_split;
use crate::error::{write_file, Error, Result};
use crate::farm::layout::Layout;
use crate::farm::playgen::{self, Limits, Style, TurbineCount, PLAYGEN_SPACING};
use crate::objective::{FarmModel, WindCondition};
use crate::optimise::{optimise_farm, Budget, GaSettings, Optimiser};
use crate::plot::{AttentionFigure, Mark, Panel, RGBColor, Series, TimeSeriesFigure};
use crate::wake::{RotorAverage, Variant, WakeModel};

/// One farm's direction sweep at zero yaw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    pub farm: String,
    pub turbines: usize,
    pub ws: f64,
    pub ti: f64,
    /// Relative farm-power accuracy 1 − |P̂ − P|/P over the 360 directions.
    pub mean_accuracy: f64,
    pub min_accuracy: f64,
    pub plot: PathBuf,
    pub attention_plot: PathBuf,
}

/// The GA on the surrogate against the GA on the wake simulator, both re-scored by the wake
/// simulator, over several GA seeds: one GA run's result moves by a percent or so with its
/// seed, as much as two models differ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct YawQuality {
    pub farm: String,
    pub wind: WindCondition,
    pub ga: String,
    pub seeds: Vec<u64>,
    /// Farm power [W] by the wake simulator: at zero yaw, and the mean over the seeds at the
    /// wake GA's best yaw and at the surrogate GA's best yaw.
    pub zero: f64,
    pub wake_ga: f64,
    pub surrogate_ga: f64,
    /// surrogate_ga / wake_ga.
    pub ratio: f64,
    /// Each seed's surrogate-GA power over its wake-GA power.
    pub ratio_by_seed: Vec<f64>,
}

/// One dataset's test-split sums: the model's, and a residual model's prior's alone.
struct DataSums {
    model: AccuracySums,
    prior: Option<AccuracySums>,
}

/// The GA of the yaw-quality runs.
#[derive(Debug, Clone, PartialEq)]
pub struct YawQualitySettings {
    pub population: usize,
    pub generations: usize,
    pub seeds: Vec<u64>,
}

impl Default for YawQualitySettings {
    /// The paper's GA, 100 × 50, over seeds 1, 2 and 3.
    fn default() -> Self {
        YawQualitySettings {
            population: 100,
            generations: 50,
            seeds: vec![1, 2, 3],
        }
    }
}

/// The test split of one dataset directory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DataTest {
    pub data: PathBuf,
    pub test: Accuracy,
    /// A residual model's prior alone on the same samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior: Option<Accuracy>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub model: PathBuf,
    /// All the datasets' test splits together, then each one's (when there are several):
    /// the model can be accurate on random yaws and wrong on its own optima.
    pub test: Accuracy,
    /// A residual model's prior alone on the same test splits: what the learned correction
    /// is measured against.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior_test: Option<Accuracy>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub test_by_data: Vec<DataTest>,
    pub sweeps: Vec<Sweep>,
    pub yaw_quality: Vec<YawQuality>,
}

/// The farms of the sweeps: Horns Rev 1 and two generated layouts whose seeds no dataset
/// uses (datasets seed per scenario stream; these come from a plain seeded generator).
pub fn sweep_farms() -> Result<Vec<(String, Vec<[f64; 2]>)>> {
    let hr1 = Layout::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/layouts/hornsrev1.yaml"
    )))?;
    let mut farms = vec![("Horns Rev 1".to_string(), hr1.positions())];
    for (style, n, seed) in [
        (Style::Cluster, 40, 90_001),
        (Style::ParallelString, 60, 90_002),
    ] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let xy = playgen::generate(
            &mut rng,
            style,
            TurbineCount::Exactly(n),
            80.0,
            PLAYGEN_SPACING,
            &Limits::default(),
        )?;
        farms.push((format!("generated {} ({n})", style.as_str()), xy));
    }
    Ok(farms)
}

pub fn evaluate(
    surrogate: &Surrogate,
    data: &[PathBuf],
    yaw_settings: &YawQualitySettings,
    out: &Path,
) -> Result<Report> {
    if yaw_settings.seeds.is_empty() {
        return Err(Error::invalid("yaw-quality seeds", "none given"));
    }
    // Checked before minutes of test splits and sweeps, not after them.
    let YawQualitySettings {
        population,
        generations,
        ..
    } = *yaw_settings;
    let ga = GaSettings {
        population,
        generations,
        ..GaSettings::default()
    };
    ga.validate().map_err(|e| match e {
        Error::Invalid { field, reason } => Error::invalid(format!("yaw_{field}"), reason),
        other => other,
    })?;
    crate::error::check_output_dir(out)?;
    // Each dataset's test split is scored once; one listed twice counts twice in the total.
    let mut distinct: Vec<(&PathBuf, usize)> = Vec::new();
    for d in data {
        match distinct.iter_mut().find(|(seen, _)| *seen == d) {
            Some((_, times)) => *times += 1,
            None => distinct.push((d, 1)),
        }
    }
    // Each dataset's sums: the model's, and its prior's alone (a residual model's).
    let prior = match surrogate.network() {
        Network::Residual(_, prior) => Some(prior),
        Network::Graph(_) => None,
    };
    let sums = distinct
        .iter()
        .map(|(d, _)| {
            let samples = load_split(d, 2)?;
            if samples.is_empty() {
                return Err(Error::invalid(
                    "data",
                    format!("{}: no test samples", d.display()),
                ));
            }
            let model = accuracy_sums(
                surrogate.network(),
                &surrogate.config,
                &samples,
                surrogate.device(),
            )?;
            let prior = prior
                .map(|p| prior_accuracy_sums(p, &surrogate.config, &samples))
                .transpose()?;
            Ok(DataSums { model, prior })
        })
        .collect::<Result<Vec<_>>>()?;
    let total = |pick: &dyn Fn(&DataSums) -> AccuracySums| {
        distinct
            .iter()
            .zip(&sums)
            .flat_map(|((_, times), s)| std::iter::repeat_n(pick(s), *times))
            .fold(AccuracySums::ZERO, |total, s| total + s)
            .accuracy()
    };
    let test = total(&|s| s.model);
    let prior_test = prior.map(|_| total(&|s| s.prior.unwrap_or(AccuracySums::ZERO)));
    let test_by_data = match distinct.len() {
        1 => Vec::new(),
        _ => distinct
            .iter()
            .zip(&sums)
            .map(|((d, _), s)| DataTest {
                data: (*d).clone(),
                test: s.model.accuracy(),
                prior: s.prior.map(|p| p.accuracy()),
            })
            .collect(),
    };
    // Made once the data has been read and checked: a refused run leaves no folder.
    std::fs::create_dir_all(out).map_err(Error::io(out))?;
    let truth = WakeModel::new(
        crate::farm::turbine::Turbine::v80(),
        Variant::Niayifar,
        RotorAverage::Gq4x4,
    );
    let (ws, ti) = (10.0, 0.05);
    let mut sweeps = Vec::new();
    for (k, (name, xy)) in sweep_farms()?.into_iter().enumerate() {
        let n = xy.len();
        let zero = vec![0.0; n];
        let (mut predicted, mut actual) = (Vec::new(), Vec::new());
        for wd in 0..360 {
            let wind = WindCondition::new(ws, wd as f64, ti);
            predicted.push(surrogate.prepare(&xy, wind)?.farm_power(&zero)?);
            actual.push(FarmModel::prepare(&truth, &xy, wind)?.farm_power(&zero)?);
        }
        let acc: Vec<f64> = predicted
            .iter()
            .zip(&actual)
            .map(|(p, a)| 1.0 - (p - a).abs() / a)
            .collect();
        let plot = out.join(format!("sweep_{k}.png"));
        let line = |label: &str, colour, v: &[f64], scale: f64| Series {
            label: label.into(),
            colour,
            mark: Mark::Line,
            points: v
                .iter()
                .enumerate()
                .map(|(d, p)| (d as f64, p * scale))
                .collect(),
        };
        let errors: Vec<f64> = predicted
            .iter()
            .zip(&actual)
            .map(|(p, a)| (p - a) / a)
            .collect();
        TimeSeriesFigure {
            title: format!("{name}: farm power at {ws} m/s, TI {ti}, zero yaw"),
            x_desc: "wind direction [deg]".into(),
            panels: vec![
                Panel {
                    y_desc: "farm power [MW]".into(),
                    series: vec![
                        line(
                            "wake simulator (niayifar, gq4x4)",
                            RGBColor(40, 40, 40),
                            &actual,
                            1e-6,
                        ),
                        line("surrogate", RGBColor(200, 40, 40), &predicted, 1e-6),
                    ],
                },
                Panel {
                    y_desc: "relative error [%]".into(),
                    series: vec![line("", RGBColor(40, 90, 200), &errors, 100.0)],
                },
            ],
        }
        .save(&plot)?;
        let wd = 270.0;
        let attention = surrogate.attention(&xy, WindCondition::new(ws, wd, ti), &zero)?;
        let attention_plot = out.join(format!("attention_{k}.png"));
        AttentionFigure {
            title: &format!(
                "{name}: last block's attention (mean of heads) > 0.1, wind from {wd}°"
            ),
            xy: &xy,
            wd,
            attention: &attention,
            threshold: 0.1,
        }
        .save(&attention_plot)?;
        sweeps.push(Sweep {
            farm: name,
            turbines: n,
            ws,
            ti,
            mean_accuracy: acc.iter().sum::<f64>() / acc.len() as f64,
            min_accuracy: acc.iter().copied().fold(f64::INFINITY, f64::min),
            plot,
            attention_plot,
        });
    }
    let mut yaw_quality = Vec::new();
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    for (name, xy) in sweep_farms()? {
        let n = xy.len();
        let flow = FarmModel::prepare(&truth, &xy, wind)?;
        // The wake simulator's power at the GA's best yaw on `model`, with `seed`.
        let scored = |model: &dyn FarmModel, seed: u64| -> Result<f64> {
            let ga = GaSettings { seed, ..ga.clone() };
            let yaw = optimise_farm(
                model,
                &xy,
                &vec![true; n],
                wind,
                (-30.0, 30.0),
                &Optimiser::Ga(ga),
                Budget::default(),
                None,
                None,
            )?
            .yaw;
            flow.farm_power(&yaw)
        };
        let mut runs = Vec::new();
        for &seed in &yaw_settings.seeds {
            runs.push((scored(&truth, seed)?, scored(surrogate, seed)?));
        }
        let mean = |f: fn(&(f64, f64)) -> f64| runs.iter().map(f).sum::<f64>() / runs.len() as f64;
        let (wake_ga, surrogate_ga) = (mean(|r| r.0), mean(|r| r.1));
        yaw_quality.push(YawQuality {
            farm: name,
            wind,
            ga: format!("{population} x {generations}"),
            seeds: yaw_settings.seeds.clone(),
            zero: flow.farm_power(&vec![0.0; n])?,
            wake_ga,
            surrogate_ga,
            ratio: surrogate_ga / wake_ga,
            ratio_by_seed: runs.iter().map(|(w, s)| s / w).collect(),
        });
    }
    let report = Report {
        model: surrogate.dir.clone(),
        test,
        prior_test,
        test_by_data,
        sweeps,
        yaw_quality,
    };
    write_file(
        &out.join("evaluation.json"),
        serde_json::to_string_pretty(&report).expect("reports serialise") + "\n",
    )?;
    Ok(report)
}
