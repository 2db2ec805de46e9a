//! Training and evaluation of the surrogate on wakesteer datasets: AdamW on the masked MSE of
//! per-turbine power as a fraction of the free stream's, a linear warm-up then a cosine
//! learning rate, batches bucketed by turbine count (little padding), validation and a
//! checkpoint every K steps.
//! A run resumes from its checkpoint: weights and step (AdamW's moments start afresh).
//! A new run can instead start from another model's weights and config (fine-tuning, e.g.
//! on new data), with a schedule of its own; its metrics name that model. Growing it instead
//! takes a wider architecture (more pair inputs, a message path) and keeps the model's
//! outputs at the start ([`grow`]).

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use candle_core::{DType, Device, Shape, Tensor, Var};
use candle_nn::init::{Init as ParameterInit, NormalOrUniform};
use candle_nn::var_builder::SimpleBackend;
use candle_nn::{AdamW, Optimizer, ParamsAdamW, VarBuilder, VarMap};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::residual::PriorModel;
use super::{candle_err, residual, Architecture, FarmGraph, Network, SurrogateConfig};
use crate::dataset::{load_split, Sample};
use crate::error::{read_json, write_file, Error, Result};
use crate::farm::playgen::Style;
use crate::limits;
use crate::wake::{Turbulence, WakeModel};
use crate::WindCondition;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainSettings {
    /// Total optimiser steps of the run (a resumed run continues to this).
    pub steps: u64,
    /// Farms per batch.
    pub batch: usize,
    pub lr: f64,
    /// The cosine ends here.
    pub min_lr: f64,
    pub warmup: u64,
    pub weight_decay: f64,
    /// Weight of the farm-power term of the loss (see [`loss`]); 0: per-turbine MSE only.
    pub farm_weight: f64,
    /// Validate and checkpoint every this many steps.
    pub validate_every: u64,
    /// Validation samples used (the first of a seeded shuffle); 0: all.
    pub validation_samples: usize,
    /// Seeds the initial weights, the validation subset and the batch order: on the CPU a
    /// run is reproducible from it, to the bit.
    pub seed: u64,
}

impl Default for TrainSettings {
    fn default() -> Self {
        TrainSettings {
            steps: 20_000,
            batch: 64,
            lr: 1e-3,
            min_lr: 1e-5,
            warmup: 500,
            weight_decay: 1e-4,
            farm_weight: 0.0,
            validate_every: 500,
            validation_samples: 2_000,
            seed: 1,
        }
    }
}

impl TrainSettings {
    /// Refuses settings no run can use, naming the setting.
    pub fn validate(&self) -> Result<()> {
        limits::check_count("steps", self.steps, 1, limits::MAX_TRAIN_STEPS)?;
        limits::LEARNING_RATE.check("lr", self.lr)?;
        limits::NON_NEGATIVE.check("min_lr", self.min_lr)?;
        limits::NON_NEGATIVE.check("weight_decay", self.weight_decay)?;
        limits::NON_NEGATIVE.check("farm_loss_weight", self.farm_weight)?;
        limits::check_count("batch", self.batch as u64, 1, 1 << 16)?;
        limits::check_count("validate_every", self.validate_every, 1, u64::MAX)?;
        limits::check_count("warmup", self.warmup, 0, limits::MAX_TRAIN_STEPS)
    }

    /// The learning rate at `step`: linear warm-up, then cosine down to `min_lr`, or flat
    /// when `lr` is below it (a fine-tune at a small lr must not climb to the default floor).
    pub fn learning_rate(&self, step: u64) -> f64 {
        if step < self.warmup {
            return self.lr * (step + 1) as f64 / self.warmup as f64;
        }
        let floor = self.min_lr.min(self.lr);
        let span = self.steps.saturating_sub(self.warmup).max(1) as f64;
        let t = ((step - self.warmup) as f64 / span).min(1.0);
        floor + 0.5 * (self.lr - floor) * (1.0 + (std::f64::consts::PI * t).cos())
    }
}

/// candle allocates a fresh buffer for every op's output, and glibc serves the large ones
/// with mmap and unmaps them on free, so every training step page-faulted its tensors in
/// anew: 25 s of 83 s CPU time over 40 steps went to the kernel. Serving everything from the
/// heap, and keeping what is freed, cut that to 5 s.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; any value is valid to pass.
    unsafe {
        libc::mallopt(libc::M_MMAP_MAX, 0);
        libc::mallopt(libc::M_TRIM_THRESHOLD, libc::c_int::MAX);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_learning_rate_never_exceeds_lr() {
        let s = TrainSettings {
            steps: 100,
            warmup: 10,
            ..TrainSettings::default()
        };
        assert_eq!(s.learning_rate(10), s.lr);
        assert!((s.learning_rate(100) - s.min_lr).abs() < 1e-15);
        let small = TrainSettings { lr: 1e-7, ..s };
        for step in 0..=100 {
            assert!(small.learning_rate(step) <= 1e-7, "step {step}");
        }
    }
}

/// The paper's accuracy metrics over a set of samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Accuracy {
    pub samples: usize,
    /// Per-turbine MSE of power as a fraction of the free stream's.
    pub mse: f64,
    /// 1 − |P̂ − P| / P of farm power: mean and minimum.
    pub mean: f64,
    pub min: f64,
    /// How many samples fall below [`MIN_ACCURACY_TARGET`]: the minimum alone does not tell
    /// one outlier from a tail.
    #[serde(default)]
    pub below_target: usize,
    /// The sample of the minimum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst: Option<WorstSample>,
}

/// The acceptance target for every sample's farm-power accuracy (the minimum).
pub const MIN_ACCURACY_TARGET: f64 = 0.975;

/// The sample of lowest accuracy, so that a poor minimum can be traced to its farm and wind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WorstSample {
    /// The scenario's id in its dataset.
    pub scenario: u64,
    pub style: Style,
    pub turbines: usize,
    pub wind: WindCondition,
    /// The largest |yaw| of the configuration [deg].
    pub max_abs_yaw: f64,
    /// Farm power [W]: the dataset's (the wake simulator's) and the surrogate's.
    pub farm_power: f64,
    pub predicted: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Validation {
    pub step: u64,
    pub train_loss: f64,
    pub learning_rate: f64,
    pub validation: Accuracy,
    pub elapsed_seconds: f64,
}

/// `metrics.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    pub step: u64,
    pub settings: TrainSettings,
    pub data: Vec<PathBuf>,
    pub train_samples: usize,
    pub validation_samples: usize,
    pub parameters: usize,
    pub history: Vec<Validation>,
    /// Wall time over all sittings [s].
    pub wall_seconds: f64,
    /// The model this run started from, when it was fine-tuned.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init: Option<Init>,
}

/// Where a fine-tuned run's starting weights came from: that model's own record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Init {
    pub model: PathBuf,
    pub step: u64,
    pub data: Vec<PathBuf>,
    pub wall_seconds: f64,
}

/// A padded batch of B farms of up to N turbines: the network's inputs, mask (B, N) and
/// targets (B, N), each turbine's power as a fraction of the free stream's.
pub struct Batch {
    pub inputs: Inputs,
    pub mask: Tensor,
    pub target: Tensor,
}

/// What each architecture reads.
pub enum Inputs {
    /// Features (B, N, 5).
    Graph(Tensor),
    /// The farms' rows, and for each of the B·N padded places its row (R: padding).
    Residual {
        rows: residual::Rows,
        places: Tensor,
    },
}

impl Network {
    /// Each turbine's power as a fraction of the free stream's (B, N); 0 on padding for the
    /// residual architecture.
    pub fn forward(&self, b: &Batch) -> candle_core::Result<Tensor> {
        match (self, &b.inputs) {
            (Network::Graph(model), Inputs::Graph(x)) => model.forward(x, Some(&b.mask)),
            (Network::Residual(model, _), Inputs::Residual { rows, places }) => {
                let y = (residual::prior_fraction(&rows.nodes)? + model.forward_rows(rows)?)?;
                let y = Tensor::cat(&[&y, &y.zeros_like()?.narrow(0, 0, 1)?], 0)?;
                y.index_select(places, 0)?.reshape(b.mask.dims2()?)
            }
            _ => candle_core::bail!("the batch was made for another architecture"),
        }
    }
}

/// Pads the samples `idx` to their largest farm, as `network` reads them.
pub fn batch(
    network: &Network,
    samples: &[Sample],
    idx: &[usize],
    config: &SurrogateConfig,
    device: &Device,
) -> Result<Batch> {
    let norm = &config.normalisation;
    let n = idx.iter().map(|&i| samples[i].xy.len()).max().unwrap_or(1);
    let b = idx.len();
    let (mut mask, mut target) = (vec![0f32; b * n], vec![0f32; b * n]);
    for (k, &i) in idx.iter().enumerate() {
        let s = &samples[i];
        let reference = config.reference_power(s.wind.ws);
        for t in 0..s.xy.len() {
            mask[k * n + t] = 1.0;
            target[k * n + t] = fraction(s.power[t], reference) as f32;
        }
    }
    let err = candle_err("batch");
    let inputs = match network {
        Network::Graph(_) => {
            let mut x = vec![0f32; b * n * 5];
            for (k, &i) in idx.iter().enumerate() {
                let s = &samples[i];
                let base = norm.farm_features(&s.xy, s.wind);
                for t in 0..s.xy.len() {
                    let row = (k * n + t) * 5;
                    x[row..row + 5].copy_from_slice(&base[5 * t..5 * t + 5]);
                    x[row + 2] = (s.yaw[t] / norm.yaw_scale) as f32;
                }
            }
            Inputs::Graph(Tensor::from_vec(x, (b, n, 5), device).map_err(&err)?)
        }
        Network::Residual(transformer, prior) => {
            // The prior runs on every batch: it is the simulator's work, a small part of a
            // step's, and keeps the datasets free of any one prior's features.
            let graphs: Vec<FarmGraph> = idx
                .iter()
                .map(|&i| {
                    let s = &samples[i];
                    FarmGraph::new(&s.xy, s.wind, prior, &transformer.neighbourhood)
                })
                .collect();
            let farms = idx
                .iter()
                .zip(&graphs)
                .map(|(&i, graph)| {
                    let s = &samples[i];
                    residual::FarmRows::new(graph, config, prior, &s.xy, s.wind, &s.yaw)
                })
                .collect::<Result<Vec<_>>>()?;
            let rows = residual::Rows::new(&farms, device).map_err(&err)?;
            let total: usize = idx.iter().map(|&i| samples[i].xy.len()).sum();
            let mut places = vec![total as u32; b * n];
            let mut row = 0;
            for (k, &i) in idx.iter().enumerate() {
                for t in 0..samples[i].xy.len() {
                    places[k * n + t] = row;
                    row += 1;
                }
            }
            Inputs::Residual {
                rows,
                places: Tensor::from_vec(places, b * n, device).map_err(&err)?,
            }
        }
    };
    Ok(Batch {
        inputs,
        mask: Tensor::from_vec(mask, (b, n), device).map_err(&err)?,
        target: Tensor::from_vec(target, (b, n), device).map_err(&err)?,
    })
}

/// `power` as a fraction of `reference`; 0 where the reference is 0 (below cut-in).
fn fraction(power: f64, reference: f64) -> f64 {
    if reference > 0.0 {
        power / reference
    } else {
        0.0
    }
}

/// A [`VarMap`] whose new parameters are drawn from a generator seeded by the run's seed,
/// in the order the model asks for them: candle draws them from an unseeded one on the CPU,
/// and a run should be reproducible from its seed.
struct SeededInit {
    vars: VarMap,
    rng: Mutex<ChaCha8Rng>,
}

impl SeededInit {
    fn var_builder(vars: &VarMap, seed: u64, device: &Device) -> VarBuilder<'static> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // A stream of its own: the seed's first stream shuffles the data.
        rng.set_stream(1);
        let backend: Box<dyn SimpleBackend> = Box::new(SeededInit {
            vars: vars.clone(),
            rng: Mutex::new(rng),
        });
        VarBuilder::from_backend(backend, DType::F32, device.clone())
    }

    /// The values of a parameter of `shape`, drawn as `init` says.
    fn draw(&self, init: ParameterInit, shape: &Shape) -> candle_core::Result<Vec<f32>> {
        let count = shape.elem_count();
        let mut rng = self.rng.lock().expect("not poisoned");
        let normal = |rng: &mut ChaCha8Rng, mean: f64, std: f64| -> candle_core::Result<Vec<f32>> {
            let d = Normal::new(mean, std).map_err(candle_core::Error::wrap)?;
            Ok((0..count).map(|_| d.sample(rng) as f32).collect())
        };
        let uniform = |rng: &mut ChaCha8Rng, lo: f64, up: f64| -> Vec<f32> {
            (0..count).map(|_| rng.gen_range(lo..up) as f32).collect()
        };
        Ok(match init {
            ParameterInit::Const(c) => vec![c as f32; count],
            ParameterInit::Randn { mean, stdev } => normal(&mut rng, mean, stdev)?,
            ParameterInit::Uniform { lo, up } => uniform(&mut rng, lo, up),
            ParameterInit::Kaiming {
                dist,
                fan,
                non_linearity,
            } => {
                let std = non_linearity.gain() / (fan.for_shape(shape) as f64).sqrt();
                match dist {
                    NormalOrUniform::Normal => normal(&mut rng, 0.0, std)?,
                    NormalOrUniform::Uniform => {
                        let bound = 3f64.sqrt() * std;
                        uniform(&mut rng, -bound, bound)
                    }
                }
            }
        })
    }
}

impl SimpleBackend for SeededInit {
    fn get(
        &self,
        shape: Shape,
        name: &str,
        init: ParameterInit,
        dtype: DType,
        device: &Device,
    ) -> candle_core::Result<Tensor> {
        if !self.contains_tensor(name) {
            let values = self.draw(init, &shape)?;
            let var = Var::from_tensor(
                &Tensor::from_vec(values, shape.clone(), device)?.to_dtype(dtype)?,
            )?;
            let mut vars = self.vars.data().lock().expect("not poisoned");
            vars.insert(name.to_owned(), var);
        }
        // An existing parameter, its shape checked.
        self.vars.get(shape, name, init, dtype, device)
    }

    fn get_unchecked(
        &self,
        name: &str,
        dtype: DType,
        device: &Device,
    ) -> candle_core::Result<Tensor> {
        let vars = self.vars.data().lock().expect("not poisoned");
        match vars.get(name) {
            Some(var) => var.as_tensor().to_device(device)?.to_dtype(dtype),
            None => candle_core::bail!("no parameter {name}"),
        }
    }

    fn contains_tensor(&self, name: &str) -> bool {
        let vars = self.vars.data().lock().expect("not poisoned");
        vars.contains_key(name)
    }
}

/// Batches of similar turbine counts: a seeded shuffle, a stable sort by count, chunks of
/// `size`, then the chunks shuffled.
pub fn bucketed(samples: &[Sample], size: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<usize>> {
    let mut idx: Vec<usize> = (0..samples.len()).collect();
    idx.shuffle(rng);
    idx.sort_by_key(|&i| samples[i].xy.len());
    let mut batches: Vec<Vec<usize>> = idx.chunks(size.max(1)).map(|c| c.to_vec()).collect();
    batches.shuffle(rng);
    batches
}

/// Masked mean squared error of turbine power, plus `farm_weight` times the mean squared
/// relative error of farm power. The paper's accuracy is a farm sum, where errors of one sign
/// down a string add up while each turbine's stays small: the per-turbine MSE barely sees them.
pub fn loss(network: &Network, b: &Batch, farm_weight: f64) -> candle_core::Result<Tensor> {
    let y = network.forward(b)?;
    let err = ((y - &b.target)? * &b.mask)?; // (B, N)
    let mse = (err.sqr()?.sum_all()? / b.mask.sum_all()?.to_scalar::<f32>()? as f64)?;
    if farm_weight == 0.0 {
        return Ok(mse);
    }
    // A farm below cut-in makes no power: its denominator is floored, not divided by.
    let farm_power = (&b.target * &b.mask)?.sum(1)?.maximum(1e-3)?; // (B)
    let farm_error = (err.sum(1)? / farm_power)?; // (B)
    mse + (farm_error.sqr()?.mean_all()? * farm_weight)?
}

/// The paper's metrics of `model` on `samples`.
pub fn accuracy(
    network: &Network,
    config: &SurrogateConfig,
    samples: &[Sample],
    device: &Device,
) -> Result<Accuracy> {
    Ok(accuracy_sums(network, config, samples, device)?.accuracy())
}

/// The sums behind an [`Accuracy`]: those of several sample sets add up to the figures of
/// all of them together, without evaluating them again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccuracySums {
    samples: usize,
    turbines: usize,
    squared_error: f64,
    accuracy: f64,
    min: f64,
    below_target: usize,
    worst: Option<WorstSample>,
}

impl AccuracySums {
    pub const ZERO: Self = AccuracySums {
        samples: 0,
        turbines: 0,
        squared_error: 0.0,
        accuracy: 0.0,
        min: f64::INFINITY,
        below_target: 0,
        worst: None,
    };

    pub fn accuracy(&self) -> Accuracy {
        Accuracy {
            samples: self.samples,
            mse: self.squared_error / self.turbines.max(1) as f64,
            mean: self.accuracy / self.samples.max(1) as f64,
            min: self.min,
            below_target: self.below_target,
            worst: self.worst,
        }
    }
}

impl std::ops::Add for AccuracySums {
    type Output = Self;

    /// These sums and `other`'s, as if `other`'s samples were among these.
    fn add(self, other: Self) -> Self {
        AccuracySums {
            samples: self.samples + other.samples,
            turbines: self.turbines + other.turbines,
            squared_error: self.squared_error + other.squared_error,
            accuracy: self.accuracy + other.accuracy,
            min: self.min.min(other.min),
            below_target: self.below_target + other.below_target,
            worst: match other.min < self.min {
                true => other.worst,
                false => self.worst,
            },
        }
    }
}

/// [`accuracy`]'s sums.
pub fn accuracy_sums(
    network: &Network,
    config: &SurrogateConfig,
    samples: &[Sample],
    device: &Device,
) -> Result<AccuracySums> {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut sums = AccuracySums::ZERO;
    for idx in bucketed(samples, 64, &mut rng) {
        let b = batch(network, samples, &idx, config, device)?;
        let y = network
            .forward(&b)
            .and_then(|y| y.to_vec2::<f32>())
            .map_err(candle_err("forward"))?;
        for (row, &i) in y.iter().zip(&idx) {
            sums.record(&samples[i], row.iter().map(|v| *v as f64), config);
        }
    }
    Ok(sums)
}

/// The sums of a wake model's own predictions (the residual surrogate's prior, alone).
pub fn prior_accuracy_sums(
    prior: &WakeModel,
    config: &SurrogateConfig,
    samples: &[Sample],
) -> Result<AccuracySums> {
    let mut sums = AccuracySums::ZERO;
    for s in samples {
        let power = prior.prepare(&s.xy, s.wind)?.evaluate(&s.yaw)?.power;
        let reference = config.reference_power(s.wind.ws);
        sums.record(s, power.iter().map(|p| fraction(*p, reference)), config);
    }
    Ok(sums)
}

impl AccuracySums {
    /// Adds sample `s`, for which each turbine's predicted power as a fraction of the free
    /// stream's is `fractions`.
    fn record(
        &mut self,
        s: &Sample,
        fractions: impl Iterator<Item = f64>,
        config: &SurrogateConfig,
    ) {
        let reference = config.reference_power(s.wind.ws);
        let mut predicted = 0.0;
        for ((v, p), yaw) in fractions.zip(&s.power).zip(&s.yaw) {
            self.squared_error += (v - fraction(*p, reference)).powi(2);
            predicted += config.clamp_power(v * reference, s.wind.ws, *yaw);
        }
        self.samples += 1;
        self.turbines += s.power.len();
        let acc = 1.0 - (predicted - s.farm_power).abs() / s.farm_power;
        self.accuracy += acc;
        self.below_target += usize::from(acc < MIN_ACCURACY_TARGET);
        if acc < self.min {
            self.min = acc;
            self.worst = Some(WorstSample {
                scenario: s.scenario,
                style: s.style,
                turbines: s.power.len(),
                wind: s.wind,
                max_abs_yaw: s.yaw.iter().fold(0.0, |m, y| y.abs().max(m)),
                farm_power: s.farm_power,
                predicted,
            });
        }
    }
}

/// `config` with the residual prior `prior` (a calibrated one, for a model of one farm).
fn with_prior(mut config: SurrogateConfig, prior: PriorModel) -> Result<SurrogateConfig> {
    match &mut config.architecture {
        Architecture::Residual(r) => r.prior = prior,
        Architecture::Graph(_) => {
            return Err(Error::invalid(
                "prior",
                "only a residual model has a prior to calibrate",
            ))
        }
    }
    let calibrated = !prior.calibration.is_default() || prior.turbulence != Turbulence::None;
    config.trained_on = format!(
        "operation, over the prior {} {}{}",
        prior.variant.as_str(),
        prior.rotor_average.as_str(),
        if calibrated { " (calibrated)" } else { "" }
    );
    Ok(config)
}

/// Samples of a split from several datasets.
pub fn load_samples(dirs: &[PathBuf], split: u8) -> Result<Vec<Sample>> {
    let mut out = Vec::new();
    for d in dirs {
        out.extend(load_split(d, split)?);
    }
    Ok(out)
}

/// Copies a model's weights into fresh ones, of its own architecture (every tensor as is)
/// or of a grown one, so that the run starts by computing what the model did: a tensor of
/// the same shape is copied; a weight with more input columns (new pair inputs) gets the
/// model's columns first and zeros after; a tensor the model lacks keeps its
/// initialisation (the message path's output layer starts at zero).
/// A model tensor that the architecture drops or narrows is not growth, and is named.
pub fn grow(vm: &VarMap, from: &std::collections::HashMap<String, Tensor>) -> Result<()> {
    let vars = vm.data().lock().expect("not poisoned");
    let mut names: Vec<&String> = from.keys().collect();
    names.sort();
    for name in names {
        let tensor = format!("tensor {name}");
        let old = &from[name];
        let var = vars
            .get(name)
            .ok_or_else(|| Error::invalid(&tensor, "the grown architecture has no such tensor"))?;
        let (o, n) = (old.dims(), var.dims());
        let value = if o == n {
            old.clone()
        } else if o.len() == 2 && n.len() == 2 && o[0] == n[0] && o[1] < n[1] {
            let zeros = Tensor::zeros((n[0], n[1] - o[1]), old.dtype(), old.device())
                .map_err(candle_err(&tensor))?;
            Tensor::cat(&[old, &zeros], 1).map_err(candle_err(&tensor))?
        } else {
            return Err(Error::invalid(
                &tensor,
                format!("has shape {o:?}; growing to {n:?} only adds input columns"),
            ));
        };
        var.set(&value).map_err(candle_err(&tensor))?;
    }
    Ok(())
}

/// Sets the decoder's output layer to zero: with the prior's own power
/// (`prior_thrust.curve_power`), the model's output is then the prior alone.
pub fn zero_output_layer(vm: &VarMap) -> candle_core::Result<()> {
    let vars = vm.data().lock().expect("not poisoned");
    for name in ["decoder.fc2.weight", "decoder.fc2.bias"] {
        let var = &vars[name];
        var.set(&var.zeros_like()?)?;
    }
    Ok(())
}

/// Whether a graph transformer's output adds the prior's own power
/// (`prior_thrust.curve_power`).
fn adds_prior_power(config: &SurrogateConfig) -> bool {
    matches!(&config.architecture, Architecture::Graph(m) if m.adds_prior_power())
}

fn read_metrics(dir: &Path) -> Result<Metrics> {
    let path = dir.join("metrics.json");
    read_json(&path)
}

/// A run that diverged: it stops before saving, so the last good checkpoint (if any) stays.
fn diverged(out: &Path, what: String) -> Error {
    Error::invalid(
        "training",
        format!(
            "diverged: {what}; {} keeps the last good checkpoint (try a smaller --lr)",
            out.display()
        ),
    )
}

/// Where a new run's weights come from, when not fresh.
#[derive(Debug, Clone, Copy)]
pub struct InitFrom<'a> {
    /// A model directory.
    pub model: &'a Path,
    /// Use the architecture of the config passed to [`train`], a superset of the model's,
    /// instead of the model's own (see [`grow`]).
    pub grow: bool,
    /// A residual model's new prior (a calibrated one, for a model of one farm).
    pub prior: Option<PriorModel>,
}

/// Trains (or resumes) the model in `out`. A new run uses `config` and fresh weights, or,
/// with `init`, that model's weights and config (its normalisation and turbine always; its
/// architecture unless growing); a resumed run keeps what is in `out`.
pub fn train(
    data: &[PathBuf],
    out: &Path,
    config: SurrogateConfig,
    init: Option<InitFrom>,
    settings: TrainSettings,
    device: &Device,
) -> Result<Metrics> {
    settings.validate()?;
    // The folder is made only once everything has been checked: a refused run leaves none.
    crate::error::check_output_dir(out)?;
    let weights = out.join("model.safetensors");
    let resuming = weights.exists();
    // A resumed run starts from its own checkpoint; `init` only seeds a new one.
    if let (true, Some(from)) = (resuming, &init) {
        tracing::warn!(
            "{} holds a checkpoint, so the run resumes it and ignores the model to start from, {}",
            out.display(),
            from.model.display()
        );
    }
    let init = if resuming { None } else { init };
    let start_from = if resuming {
        Some(InitFrom {
            model: out,
            grow: false,
            prior: None,
        })
    } else {
        init
    };
    // The starting model's own config: its architecture is what its weights have.
    let start_config = start_from
        .map(|from| SurrogateConfig::load(from.model))
        .transpose()?;
    let config = match (start_from, &start_config) {
        (Some(InitFrom { grow: true, .. }), Some(own)) => SurrogateConfig {
            preset: config.preset,
            architecture: config.architecture,
            ..own.clone()
        },
        (_, Some(own)) => own.clone(),
        (_, None) => config,
    };
    let config = match start_from.and_then(|from| from.prior) {
        Some(p) => with_prior(config, p)?,
        None => config,
    };
    config.validate()?;
    // The model reads the measured wind less its calibrated bias, in training as in use.
    let model_wind = |mut samples: Vec<Sample>| {
        for s in &mut samples {
            s.wind = config.model_wind(s.wind);
        }
        samples
    };
    let train_set = model_wind(load_samples(data, 0)?);
    let mut validation = model_wind(load_samples(data, 1)?);
    if train_set.is_empty() || validation.is_empty() {
        return Err(Error::invalid(
            "data",
            "needs training and validation samples",
        ));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    validation.shuffle(&mut rng);
    if settings.validation_samples > 0 {
        validation.truncate(settings.validation_samples);
    }

    let vm = VarMap::new();
    let network = Network::load(SeededInit::var_builder(&vm, settings.seed, device), &config)
        .map_err(candle_err("building the model"))?;
    if let (Some(from), Some(own)) = (start_from, &start_config) {
        let w = from.model.join("model.safetensors");
        let bytes = crate::error::read_bytes(&w)?;
        let tensors = super::load_weights(&w, &bytes, own, device)?;
        // Into the model's own architecture this is a plain copy of every tensor.
        grow(&vm, &tensors).map_err(|e| e.within(w.display()))?;
        if adds_prior_power(&config) && !adds_prior_power(own) {
            // The old output already approximates the prior's power, which is now added to
            // it: the grown model starts from the prior alone instead of twice that.
            zero_output_layer(&vm).map_err(candle_err("zeroing the decoder's output"))?;
        }
    }
    let mut metrics = if resuming {
        Metrics {
            settings: settings.clone(),
            ..read_metrics(out)?
        }
    } else {
        Metrics {
            step: 0,
            settings: settings.clone(),
            data: data.to_vec(),
            train_samples: train_set.len(),
            validation_samples: validation.len(),
            parameters: vm.all_vars().iter().map(|v| v.elem_count()).sum(),
            history: Vec::new(),
            wall_seconds: 0.0,
            init: init
                .map(|from| -> Result<Init> {
                    let m = read_metrics(from.model)?;
                    Ok(Init {
                        model: from.model.to_owned(),
                        step: m.step,
                        data: m.data,
                        wall_seconds: m.wall_seconds,
                    })
                })
                .transpose()?,
        }
    };
    std::fs::create_dir_all(out).map_err(Error::io(out))?;
    config.save(out)?;
    let mut opt = AdamW::new(
        vm.all_vars(),
        ParamsAdamW {
            lr: settings.learning_rate(metrics.step),
            weight_decay: settings.weight_decay,
            ..Default::default()
        },
    )
    .map_err(candle_err("optimiser"))?;
    let started = Instant::now();
    let wall_before = metrics.wall_seconds;
    let bar = indicatif::ProgressBar::new(settings.steps);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} steps, {per_sec}, eta {eta} {msg}",
        )
        .expect("a valid template"),
    );
    bar.set_position(metrics.step);
    // The epoch's batch order depends on the seed and the epoch only, so a resumed run
    // sees the batches it would have seen.
    let per_epoch = train_set.len().div_ceil(settings.batch) as u64;
    let epoch_batches = |epoch: u64| {
        let mut r = ChaCha8Rng::seed_from_u64(settings.seed);
        r.set_stream(epoch + 1);
        bucketed(&train_set, settings.batch, &mut r)
    };
    let mut epoch = metrics.step / per_epoch;
    let mut batches = epoch_batches(epoch);
    let (mut loss_sum, mut loss_count) = (0.0, 0u64);
    let save = |metrics: &Metrics| -> Result<()> {
        vm.save(&weights).map_err(candle_err(weights.display()))?;
        write_file(
            &out.join("metrics.json"),
            serde_json::to_string_pretty(metrics).expect("metrics serialise") + "\n",
        )
    };
    while metrics.step < settings.steps {
        let step = metrics.step;
        if step / per_epoch != epoch {
            epoch = step / per_epoch;
            batches = epoch_batches(epoch);
        }
        let b = batch(
            &network,
            &train_set,
            &batches[(step % per_epoch) as usize],
            &config,
            device,
        )?;
        let lr = settings.learning_rate(step);
        opt.set_learning_rate(lr);
        let l = loss(&network, &b, settings.farm_weight).map_err(candle_err("loss"))?;
        let value = l.to_scalar::<f32>().map_err(candle_err("loss"))? as f64;
        if !value.is_finite() {
            return Err(diverged(
                out,
                format!("the loss became {value} at step {step}"),
            ));
        }
        opt.backward_step(&l).map_err(candle_err("backward"))?;
        loss_sum += value;
        loss_count += 1;
        metrics.step += 1;
        bar.set_position(metrics.step);
        bar.set_message(format!("loss {value:.3e}"));
        if bar.is_hidden() && metrics.step % 100 == 0 {
            // No terminal for the bar (a background run): a log line instead.
            tracing::info!(
                "step {}/{}: loss {value:.3e}, lr {lr:.2e}",
                metrics.step,
                settings.steps
            );
        }
        if metrics.step % settings.validate_every == 0 || metrics.step == settings.steps {
            let v = accuracy(&network, &config, &validation, device)?;
            if ![v.mse, v.mean, v.min].iter().all(|x| x.is_finite()) {
                return Err(diverged(
                    out,
                    format!("validation at step {} gave mse {}", metrics.step, v.mse),
                ));
            }
            metrics.wall_seconds = wall_before + started.elapsed().as_secs_f64();
            metrics.history.push(Validation {
                step: metrics.step,
                train_loss: loss_sum / loss_count.max(1) as f64,
                learning_rate: lr,
                validation: v,
                elapsed_seconds: metrics.wall_seconds,
            });
            tracing::info!(
                "step {}: train loss {:.3e}, validation mse {:.3e}, accuracy mean {:.4} % min {:.3} %",
                metrics.step,
                loss_sum / loss_count.max(1) as f64,
                v.mse,
                100.0 * v.mean,
                100.0 * v.min
            );
            (loss_sum, loss_count) = (0.0, 0);
            save(&metrics)?;
        }
    }
    bar.finish();
    Ok(metrics)
}
