//! The learned surrogates: each predicts every turbine's power from layout, yaw and wind,
//! and answers the same batched farm-power trait as the wake simulator, so every optimiser,
//! the controller and replay take it unchanged. Two architectures ([`Architecture`]):
//! - the residual surrogate (`residual.rs`, the shipped one): the wake simulator's result
//!   plus a correction from a compact graph transformer over upstream neighbourhoods;
//! - the paper's graph transformer (`model.rs`, `layers.rs`, `prior.rs`), which rebuilds the
//!   wake model inside the network.
//!
//! Features per turbine (5, as in the paper), for wind direction wd:
//! - the stream-wise and span-wise coordinates in the wind frame ([`WindFrame`]: x along the
//!   wind, y across it), less their farm mean (so the model is translation-invariant), divided
//!   by `coordinate_scale` metres;
//! - yaw / `yaw_scale` degrees;
//! - (ws − `ws_mean`) / `ws_scale` and (TI − `ti_mean`) / `ti_scale`, the farm's wind on every
//!   turbine.
//!
//! The residual surrogate adds the prior's own results for the turbine. The output is each
//! turbine's power as a fraction of the free-stream power: what the same turbine, unyawed and
//! unwaked, makes at the farm's ws (its power curve, which the config carries). The models
//! then learn only the wake and yaw losses, not the power curve, and their errors are
//! relative ones, as the accuracy metric is. A model directory holds `model.safetensors`,
//! `config.json` (architecture, normalisation, turbine) and `metrics.json`.

pub mod config;
pub mod evaluate;
pub mod layers;
pub mod model;
pub mod prior;
pub mod residual;
pub mod train;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use serde::{Deserialize, Serialize};

use crate::error::{read_bytes, read_json, write_file, Error, Result};
use crate::farm::turbine::Turbine;
use crate::objective::{
    check_power_batch, check_yaw_batch, FarmModel, FarmPower, WindCondition, WindFrame,
};
use crate::wake::{FarmFlow, RotorAverage, Variant, WakeModel};
pub use config::{ModelConfig, PRESETS};
pub use model::GraphTransformer;
pub use residual::{FarmGraph, ResidualConfig, ResidualTransformer};

/// How raw quantities become features and targets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalisation {
    pub coordinate_scale: f64,
    pub yaw_scale: f64,
    pub ws_mean: f64,
    pub ws_scale: f64,
    pub ti_mean: f64,
    pub ti_scale: f64,
}

impl Normalisation {
    /// For the datasets' ranges (ws 8–15 m/s, TI 0.05–0.15, yaw ±30°) and the V80's 80 m.
    pub fn v80() -> Self {
        Normalisation {
            coordinate_scale: 20.0 * 80.0,
            yaw_scale: 30.0,
            ws_mean: 11.5,
            ws_scale: 3.5,
            ti_mean: 0.1,
            ti_scale: 0.05,
        }
    }

    /// The yaw-independent features of a farm: (N × 5) row-major, the yaw column left 0.
    pub fn farm_features(&self, xy: &[[f64; 2]], wind: WindCondition) -> Vec<f32> {
        let frame = WindFrame::new(wind.wd);
        let n = xy.len().max(1) as f64;
        let (mx, my) = xy.iter().fold((0.0, 0.0), |(a, b), p| {
            (a + frame.downwind(*p) / n, b + frame.crosswind(*p) / n)
        });
        let ws = (wind.ws - self.ws_mean) / self.ws_scale;
        let ti = (wind.ti - self.ti_mean) / self.ti_scale;
        xy.iter()
            .flat_map(|p| {
                [
                    (frame.downwind(*p) - mx) / self.coordinate_scale,
                    (frame.crosswind(*p) - my) / self.coordinate_scale,
                    0.0,
                    ws,
                    ti,
                ]
            })
            .map(|v| v as f32)
            .collect()
    }
}

/// An architecture: the paper's graph transformer, or the residual one over the wake
/// simulator's prior.
#[derive(Debug, Clone, PartialEq)]
pub enum Architecture {
    Graph(ModelConfig),
    Residual(ResidualConfig),
}

impl Architecture {
    /// The residual presets' names; the others are [`PRESETS`].
    pub const RESIDUAL_PRESETS: [&'static str; 2] = ["residual", "residual-dense"];

    /// The preset named `name`: `residual`, `residual-dense` (every upstream turbine in each
    /// neighbourhood, to measure what the sparsity costs), or one of [`PRESETS`].
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "residual" => Ok(Architecture::Residual(residual::preset())),
            "residual-dense" => Ok(Architecture::Residual(ResidualConfig {
                neighbourhood: residual::Neighbourhood { min_deficit: 0.0 },
                ..residual::preset()
            })),
            _ if ModelConfig::preset_names().any(|p| p == name) => {
                ModelConfig::preset(name).map(Architecture::Graph)
            }
            _ => Err(Error::invalid(
                "preset",
                format!(
                    "unknown preset {name:?}; presets: {}",
                    Self::preset_names().collect::<Vec<_>>().join(", ")
                ),
            )),
        }
    }

    /// Every preset's name: the residual ones first.
    pub fn preset_names() -> impl Iterator<Item = &'static str> {
        Self::RESIDUAL_PRESETS
            .into_iter()
            .chain(ModelConfig::preset_names())
    }

    pub fn validate(&self) -> Result<()> {
        match self {
            Architecture::Graph(m) => m.validate(),
            Architecture::Residual(r) => r.validate(),
        }
    }
}

/// `config.json`: everything a model directory needs besides its weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SurrogateConfigFile", into = "SurrogateConfigFile")]
pub struct SurrogateConfig {
    /// Preset the architecture came from, if any.
    pub preset: Option<String>,
    pub architecture: Architecture,
    pub normalisation: Normalisation,
    /// The turbine type of every training farm: its power curve scales the output.
    pub turbine: Turbine,
    /// The wake model the training data came from, e.g. "niayifar gq4x4".
    pub trained_on: String,
}

/// `config.json` as written: the architecture under `model` (the graph transformer's) or
/// `residual`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SurrogateConfigFile {
    preset: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    model: Option<ModelConfig>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    residual: Option<ResidualConfig>,
    normalisation: Normalisation,
    turbine: Turbine,
    trained_on: String,
}

impl TryFrom<SurrogateConfigFile> for SurrogateConfig {
    type Error = String;

    fn try_from(f: SurrogateConfigFile) -> std::result::Result<Self, String> {
        let architecture = match (f.model, f.residual) {
            (Some(m), None) => Architecture::Graph(m),
            (None, Some(r)) => Architecture::Residual(r),
            (Some(_), Some(_)) => {
                return Err("holds both `model` and `residual`: one architecture only".into())
            }
            (None, None) => return Err("needs `model` (a graph transformer) or `residual`".into()),
        };
        Ok(SurrogateConfig {
            preset: f.preset,
            architecture,
            normalisation: f.normalisation,
            turbine: f.turbine,
            trained_on: f.trained_on,
        })
    }
}

impl From<SurrogateConfig> for SurrogateConfigFile {
    fn from(c: SurrogateConfig) -> Self {
        let (model, residual) = match c.architecture {
            Architecture::Graph(m) => (Some(m), None),
            Architecture::Residual(r) => (None, Some(r)),
        };
        SurrogateConfigFile {
            preset: c.preset,
            model,
            residual,
            normalisation: c.normalisation,
            turbine: c.turbine,
            trained_on: c.trained_on,
        }
    }
}

impl SurrogateConfig {
    /// The wind the model reads for a measured one: the direction less the prior's
    /// calibrated bias (none for a graph transformer).
    pub fn model_wind(&self, measured: WindCondition) -> WindCondition {
        match &self.architecture {
            Architecture::Residual(r) if r.prior.calibration.direction_bias != 0.0 => {
                WindCondition {
                    wd: crate::objective::wrap_direction(
                        measured.wd - r.prior.calibration.direction_bias,
                    ),
                    ..measured
                }
            }
            _ => measured,
        }
    }

    /// An architecture for the V80 datasets wakesteer makes (`niayifar`, `gq4x4`).
    pub fn v80(preset: Option<String>, architecture: Architecture) -> Self {
        SurrogateConfig {
            preset,
            architecture,
            normalisation: Normalisation::v80(),
            turbine: Turbine::v80(),
            trained_on: "niayifar gq4x4".into(),
        }
    }

    /// The power the model's output is a fraction of: the turbine unyawed in free stream ws.
    pub fn reference_power(&self, ws: f64) -> f64 {
        self.turbine.operating_point(ws, 1.0).power
    }

    /// A turbine's `power` [W] as predicted, held within what the physics allows in free
    /// stream `ws` at `yaw` degrees: wakes only slow the wind, so a turbine makes between
    /// nothing and what it would unwaked; a raw prediction overshoots both, slightly. The
    /// graph transformer learns the wake model, whose yaw loss is the cosine projection, so
    /// its bound is the unwaked power at that yaw. The residual surrogate learns a farm whose
    /// yaw loss is what its data say (milder than the projection where p < 3): its bound
    /// is the unwaked, unyawed power, or it would cut every yawed front-row turbine short.
    pub fn clamp_power(&self, power: f64, ws: f64, yaw: f64) -> f64 {
        let projection = match self.architecture {
            Architecture::Residual(_) => 1.0,
            Architecture::Graph(_) => yaw.to_radians().cos(),
        };
        let most = self.turbine.max_power_up_to(ws, projection);
        power.max(0.0).min(most)
    }

    pub fn load(dir: &Path) -> Result<Self> {
        let path = dir.join("config.json");
        let config: SurrogateConfig = read_json(&path)?;
        config.validate().map_err(|e| e.within(path.display()))?;
        Ok(config)
    }

    /// Checks the architecture, its restatement of the normalisation and the turbine.
    pub fn validate(&self) -> Result<()> {
        self.architecture.validate()?;
        self.restated_problem()
            .map_err(|reason| Error::invalid("model", reason))?;
        self.turbine.validate()
    }

    /// The wake cones restate the normalisation (the model config does not see it): a
    /// mismatch would silently put the cones, deflection or Niayifar's k in the wrong place.
    fn restated_problem(&self) -> std::result::Result<(), String> {
        let Architecture::Graph(model) = &self.architecture else {
            return Ok(());
        };
        let Some(cone) = &model.wake_cone else {
            return Ok(());
        };
        let n = &self.normalisation;
        let mut restated = vec![(
            "wake_cone.diameters_per_unit",
            cone.diameters_per_unit,
            n.coordinate_scale / self.turbine.diameter,
        )];
        if let Some(d) = &cone.deflection {
            restated.push((
                "wake_cone.deflection.degrees_per_unit",
                d.degrees_per_unit,
                n.yaw_scale,
            ));
        }
        if let Some(ti) = cone.niayifar().map(|c| c.ti) {
            restated.push(("wake_cone.prior_ti.mean", ti.mean, n.ti_mean));
            restated.push(("wake_cone.prior_ti.scale", ti.scale, n.ti_scale));
        }
        if let Some(thrust) = cone.prior_thrust() {
            restated.push(("wake_cone.prior_thrust.ws.mean", thrust.ws.mean, n.ws_mean));
            restated.push((
                "wake_cone.prior_thrust.ws.scale",
                thrust.ws.scale,
                n.ws_scale,
            ));
            let t = &self.turbine;
            let (curve_ws, curve_ct) = t.ct_table();
            if thrust.curve_ws != curve_ws || thrust.curve_ct != curve_ct {
                return Err(format!(
                    "wake_cone.prior_thrust's ct curve does not match turbine {}'s tables",
                    t.name
                ));
            }
            let table_power = t.tables().map(|t| &t.power);
            if thrust
                .curve_power
                .as_ref()
                .is_some_and(|p| Some(p) != table_power)
            {
                return Err(format!(
                    "wake_cone.prior_thrust's curve_power does not match turbine {}'s power table",
                    t.name
                ));
            }
        }
        match restated
            .iter()
            .find(|(_, got, want)| (got / want - 1.0).abs() > 1e-9)
        {
            Some((name, got, want)) => Err(format!(
                "{name} {got} does not match the normalisation and turbine ({want})"
            )),
            None => Ok(()),
        }
    }

    pub fn save(&self, dir: &Path) -> Result<()> {
        write_file(
            &dir.join("config.json"),
            serde_json::to_string_pretty(self).expect("configs serialise") + "\n",
        )
    }
}

fn candle_err(context: impl std::fmt::Display) -> impl Fn(candle_core::Error) -> Error {
    move |e| Error::invalid("surrogate", format!("{context}: {e}"))
}

/// A model's layers, with the prior it corrects.
#[derive(Debug, Clone)]
pub enum Network {
    Graph(GraphTransformer),
    /// The learned correction and the wake model it corrects.
    Residual(ResidualTransformer, WakeModel),
}

impl Network {
    pub fn load(vb: VarBuilder, config: &SurrogateConfig) -> candle_core::Result<Self> {
        Ok(match &config.architecture {
            Architecture::Graph(m) => Network::Graph(GraphTransformer::load(vb, m)?),
            Architecture::Residual(r) => Network::Residual(
                ResidualTransformer::load(vb, r)?,
                r.prior_model(&config.turbine),
            ),
        })
    }
}

/// The parameter names and shapes the architecture has, from a fresh build.
pub fn expected_shapes(config: &SurrogateConfig) -> Result<HashMap<String, Vec<usize>>> {
    let vm = VarMap::new();
    Network::load(
        VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu),
        config,
    )
    .map_err(candle_err("building the model"))?;
    let data = vm.data().lock().expect("not poisoned");
    Ok(data
        .iter()
        .map(|(k, v)| (k.clone(), v.dims().to_vec()))
        .collect())
}

/// Parses weights (`bytes`, read from `path`) and checks them against the architecture: a
/// missing, extra or wrong-shaped tensor is named.
pub fn load_weights(
    path: &Path,
    bytes: &[u8],
    config: &SurrogateConfig,
    device: &Device,
) -> Result<HashMap<String, Tensor>> {
    let bad = |reason: String| Error::Parse {
        path: path.to_owned(),
        reason,
    };
    let tensors = candle_core::safetensors::load_buffer(bytes, device)
        .map_err(|e| bad(format!("not readable as safetensors: {e}")))?;
    let expected = expected_shapes(config)?;
    let mut names: Vec<&String> = expected.keys().collect();
    names.sort();
    for name in names {
        match tensors.get(name) {
            None => {
                return Err(bad(format!(
                    "tensor {name} is missing: the weights do not match config.json"
                )))
            }
            Some(t) if t.dims() != expected[name].as_slice() => {
                return Err(bad(format!(
                    "tensor {name} has shape {:?}, config.json expects {:?}",
                    t.dims(),
                    expected[name]
                )))
            }
            Some(t) if t.dtype() != DType::F32 => {
                return Err(bad(format!(
                    "tensor {name} is {:?}, expected F32",
                    t.dtype()
                )))
            }
            Some(_) => {}
        }
    }
    let mut extra: Vec<&String> = tensors
        .keys()
        .filter(|k| !expected.contains_key(*k))
        .collect();
    extra.sort();
    if let Some(name) = extra.first() {
        return Err(bad(format!(
            "unexpected tensor {name}: the weights do not match config.json"
        )));
    }
    let mut names: Vec<&String> = tensors.keys().collect();
    names.sort();
    for name in names {
        let values = tensors[name]
            .flatten_all()
            .and_then(|t| t.to_vec1::<f32>())
            .map_err(|e| bad(format!("tensor {name}: {e}")))?;
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(bad(format!(
                "tensor {name} holds {v}, not finite: the weights are damaged"
            )));
        }
    }
    Ok(tensors)
}

/// A trained surrogate, ready for inference (weights as plain tensors: no autograd graph).
pub struct Surrogate {
    pub config: SurrogateConfig,
    pub dir: PathBuf,
    /// `surrogate sha256:…` of the weights file as loaded: names the model in what it made.
    pub identity: String,
    network: Network,
    device: Device,
}

/// Configurations per forward pass of the graph transformer. The passes run one at a time:
/// candle spreads each op over the cores itself, and running chunks in parallel on top was
/// 10 % slower (its thread pool spins while another caller holds it). The size is fixed, so
/// that outputs do not depend on the batch.
const CHUNK: usize = 32;

/// Configurations per forward pass of the residual surrogate: larger, since its passes are
/// cheap and each op's fixed cost is then shared by more rows.
const RESIDUAL_CHUNK: usize = 128;

/// Pins the thread count that candle asks for on every matrix product. Unless
/// `RAYON_NUM_THREADS` is set, candle 0.11 re-counts the physical cores on each one, by
/// reading /proc/cpuinfo: on Horns Rev 1 that was a third of a controller decision's time.
/// Sets it to what rayon uses anyway, so rayon's pool keeps its size and candle's takes the
/// same (on hosts with SMT, every hardware thread rather than every core). Call it first
/// thing in `main`, before any thread starts (the environment is process-wide).
pub fn pin_thread_count() {
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        std::env::set_var("RAYON_NUM_THREADS", threads.to_string());
    }
}

/// Where candle runs a model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DeviceKind {
    Cpu,
    /// Needs a build with `--features cuda`.
    Cuda,
}

impl DeviceKind {
    pub fn device(self) -> Result<Device> {
        match self {
            DeviceKind::Cpu => Ok(Device::Cpu),
            DeviceKind::Cuda => Device::new_cuda(0).map_err(|e| {
                Error::invalid(
                    "device",
                    format!(
                        "no CUDA device (is this a --features cuda build on a GPU machine?): {e}"
                    ),
                )
            }),
        }
    }
}

impl Surrogate {
    /// The model shipped in `models/` (used when none is named).
    pub const DEFAULT_DIR: &'static str = "models/wakesteer-residual";

    /// The model in `dir` on the CPU, or the shipped one when none is named.
    pub fn load_or_shipped(dir: Option<&Path>) -> Result<Self> {
        Self::load(dir.unwrap_or(Path::new(Self::DEFAULT_DIR)), &Device::Cpu)
    }

    pub fn load(dir: &Path, device: &Device) -> Result<Self> {
        // Inference allocates large tensors op by op: page-faulting each one in anew would
        // cost more than the ops (train::keep_freed_memory).
        train::keep_freed_memory();
        let config = SurrogateConfig::load(dir)?;
        let weights = dir.join("model.safetensors");
        // Read once: the identity names exactly the weights that were loaded.
        let bytes = read_bytes(&weights)?;
        let identity = format!("surrogate sha256:{}", crate::dataset::sha256(&bytes));
        let tensors = load_weights(&weights, &bytes, &config, device)?;
        let vb = VarBuilder::from_tensors(tensors, DType::F32, device);
        let network = Network::load(vb, &config).map_err(candle_err(dir.display()))?;
        let surrogate = Surrogate {
            config,
            dir: dir.to_owned(),
            identity,
            network,
            device: device.clone(),
        };
        surrogate.check_reference_case()?;
        Ok(surrogate)
    }

    /// Refuses a model whose weights are finite but whose predictions are not usable: for
    /// three turbines in a row, 7 D apart, at 8 m/s, every turbine must make finite, positive
    /// power (weights scaled to 1e30, say, give 0 W or NaN).
    fn check_reference_case(&self) -> Result<()> {
        let d = self.config.turbine.diameter;
        let xy = [[0.0, 0.0], [7.0 * d, 0.0], [14.0 * d, 0.0]];
        let mut power = [0.0; 3];
        let predicted = self
            .prepare(&xy, WindCondition::new(8.0, 270.0, 0.06))
            .and_then(|farm| farm.turbine_power_batch(&[0.0; 3], &mut power));
        let problem = match predicted {
            Err(e) => Some(e.to_string()),
            Ok(()) if power.iter().all(|p| p.is_finite() && *p > 0.0) => None,
            Ok(()) => Some(format!("it predicts {power:?} W")),
        };
        match problem {
            Some(reason) => Err(Error::Parse {
                path: self.dir.clone(),
                reason: format!(
                    "the model fails its reference case (three turbines in a row at 8 m/s): {reason}"
                ),
            }),
            None => Ok(()),
        }
    }

    pub fn network(&self) -> &Network {
        &self.network
    }

    /// Refuses to stand in for a wake model other than a residual model's prior: its
    /// correction was learned on top of that one. A graph transformer has no prior.
    pub fn check_prior(&self, variant: Variant, rotor_average: RotorAverage) -> Result<()> {
        let Network::Residual(_, prior) = &self.network else {
            return Ok(());
        };
        if (prior.variant, prior.rotor_average) == (variant, rotor_average) {
            return Ok(());
        }
        Err(Error::invalid(
            "objective",
            format!(
                "the residual model in {} corrects {} with {} rotor averaging, not the {} with {} \
                 asked for: train one on that prior, or ask for its own",
                self.dir.display(),
                prior.variant.as_str(),
                prior.rotor_average.as_str(),
                variant.as_str(),
                rotor_average.as_str()
            ),
        ))
    }

    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Features of B configurations of one farm: (B, N, 5).
    pub fn features(&self, base: &[f32], n: usize, yaw: &[f64]) -> Result<Tensor> {
        let b = yaw.len() / n;
        let scale = self.config.normalisation.yaw_scale;
        let mut data = Vec::with_capacity(b * n * 5);
        for row in yaw.chunks(n) {
            for (i, y) in row.iter().enumerate() {
                let f = &base[5 * i..5 * i + 5];
                data.extend_from_slice(&[f[0], f[1], (y / scale) as f32, f[3], f[4]]);
            }
        }
        Tensor::from_vec(data, (b, n, 5), &self.device).map_err(candle_err("features"))
    }

    /// Last block's attention averaged over heads (N × N, row i: where turbine i looks).
    pub fn attention(
        &self,
        xy: &[[f64; 2]],
        wind: WindCondition,
        yaw: &[f64],
    ) -> Result<Vec<Vec<f32>>> {
        let n = xy.len();
        check_yaw_batch(yaw, n, 1)?;
        let wind = self.config.model_wind(wind);
        match &self.network {
            Network::Graph(model) => {
                let base = self.config.normalisation.farm_features(xy, wind);
                let x = self.features(&base, n, yaw)?;
                let (_, weights) = model
                    .forward_with_attention(&x, None)
                    .map_err(candle_err("forward"))?;
                let Some(w) = weights else {
                    return Ok(vec![vec![0.0; n]; n]);
                };
                w.mean(1)
                    .and_then(|m| m.squeeze(0))
                    .and_then(|m| m.to_vec2::<f32>())
                    .map_err(candle_err("attention"))
            }
            Network::Residual(transformer, prior) => {
                let graph = FarmGraph::new(xy, wind, prior, &transformer.neighbourhood);
                let farm = residual::FarmRows::new(&graph, &self.config, prior, xy, wind, yaw)?;
                let rows =
                    residual::Rows::new(&[farm], &self.device).map_err(candle_err("rows"))?;
                // (K, N): each slot's weight, mean of heads.
                let weights = transformer
                    .last_attention(&rows)
                    .and_then(|w| w.mean(2))
                    .and_then(|w| w.to_vec2::<f32>())
                    .map_err(candle_err("attention"))?;
                let mut out = vec![vec![0.0; n]; n];
                for (s, row) in weights.iter().enumerate() {
                    for (i, w) in row.iter().enumerate() {
                        let slot = i * graph.slots + s;
                        if graph.real[slot] {
                            out[i][graph.neighbours[slot] as usize] += w;
                        }
                    }
                }
                Ok(out)
            }
        }
    }
}

/// A farm prepared for the graph transformer: its yaw-independent features.
pub struct SurrogateFarm<'a> {
    surrogate: &'a Surrogate,
    model: &'a GraphTransformer,
    n: usize,
    base: Vec<f32>,
    /// The free stream's speed [m/s].
    ws: f64,
    /// [`SurrogateConfig::reference_power`] at `ws` [W], read once per farm and wind.
    reference_power: f64,
}

/// A farm prepared for the residual surrogate: the prior prepared for it, its neighbourhoods,
/// and what every chunk of configurations shares, built once.
pub struct ResidualFarm<'a> {
    surrogate: &'a Surrogate,
    transformer: &'a ResidualTransformer,
    flow: FarmFlow<'a>,
    n: usize,
    base: Vec<f32>,
    ws: f64,
    reference_power: f64,
    /// (K, RESIDUAL_CHUNK·N) each slot's key row: a smaller chunk takes the first rows.
    neighbours: Tensor,
    /// Each block's pair biases (K, RESIDUAL_CHUNK·N, H).
    biases: Vec<Tensor>,
}

impl FarmModel for Surrogate {
    fn name(&self) -> &str {
        "surrogate"
    }

    fn rotor_diameter(&self) -> f64 {
        self.config.turbine.diameter
    }

    fn prepare<'a>(
        &'a self,
        xy: &[[f64; 2]],
        wind: WindCondition,
    ) -> Result<Box<dyn FarmPower + 'a>> {
        wind.validate()?;
        crate::farm::layout::validate_positions(xy)?;
        let wind = self.config.model_wind(wind);
        let base = self.config.normalisation.farm_features(xy, wind);
        let reference_power = self.config.reference_power(wind.ws);
        Ok(match &self.network {
            Network::Graph(model) => Box::new(SurrogateFarm {
                surrogate: self,
                model,
                n: xy.len(),
                base,
                ws: wind.ws,
                reference_power,
            }),
            Network::Residual(transformer, prior) => {
                let graph = FarmGraph::new(xy, wind, prior, &transformer.neighbourhood);
                let (neighbours, biases) = chunk_structure(transformer, &graph, &self.device)
                    .map_err(candle_err("neighbourhoods"))?;
                Box::new(ResidualFarm {
                    surrogate: self,
                    transformer,
                    flow: prior.prepare(xy, wind)?,
                    n: xy.len(),
                    base,
                    ws: wind.ws,
                    reference_power,
                    neighbours,
                    biases,
                })
            }
        })
    }
}

/// RESIDUAL_CHUNK configurations' slot key rows (K, RESIDUAL_CHUNK·N) and each block's pair
/// biases (K, RESIDUAL_CHUNK·N, H): a smaller chunk takes the first rows of each slot. The
/// biases are every configuration's alike, so the pair MLP runs on one and they are repeated.
fn chunk_structure(
    transformer: &ResidualTransformer,
    graph: &FarmGraph,
    device: &Device,
) -> candle_core::Result<(Tensor, Vec<Tensor>)> {
    let rows = |configurations: usize| {
        residual::Rows::new(
            &[residual::FarmRows {
                graph,
                nodes: vec![0.0; configurations * graph.n * residual::NODE_FEATURES],
            }],
            device,
        )
    };
    let (k, n) = (graph.slots, graph.n);
    let one = rows(1)?;
    let biases = transformer
        .pair_biases(&one.pairs, &one.padding)?
        .iter()
        .map(|b| {
            let h = b.dim(2)?;
            b.unsqueeze(1)?
                .broadcast_as((k, RESIDUAL_CHUNK, n, h))?
                .reshape((k, RESIDUAL_CHUNK * n, h))
        })
        .collect::<candle_core::Result<_>>()?;
    let neighbours = rows(RESIDUAL_CHUNK)?.neighbours.reshape((k, ()))?;
    Ok((neighbours, biases))
}

/// Refuses a non-finite network output before the clamp to the power curve, which would
/// turn NaN into 0 W: a model failure, which the controller falls back on, with this.
fn check_finite(v: f32) -> Result<()> {
    match v.is_finite() {
        true => Ok(()),
        false => Err(Error::invalid(
            "surrogate",
            format!("the network's output is {v}, not finite"),
        )),
    }
}

impl FarmPower for SurrogateFarm<'_> {
    fn n_turbines(&self) -> usize {
        self.n
    }

    fn turbine_power_batch(&self, yaw: &[f64], power: &mut [f64]) -> Result<()> {
        let n = self.n;
        check_power_batch(yaw, n, power)?;
        let config = &self.surrogate.config;
        yaw.chunks(CHUNK * n)
            .zip(power.chunks_mut(CHUNK * n))
            .try_for_each(|(rows, out)| {
                let x = self.surrogate.features(&self.base, n, rows)?;
                let y = self
                    .model
                    .forward(&x, None)
                    .and_then(|y| y.flatten_all())
                    .and_then(|y| y.to_vec1::<f32>())
                    .map_err(candle_err("forward"))?;
                for ((o, v), yaw) in out.iter_mut().zip(y).zip(rows) {
                    check_finite(v)?;
                    *o = config.clamp_power(v as f64 * self.reference_power, self.ws, *yaw);
                }
                Ok(())
            })
    }
}

impl FarmPower for ResidualFarm<'_> {
    fn n_turbines(&self) -> usize {
        self.n
    }

    fn turbine_power_batch(&self, yaw: &[f64], power: &mut [f64]) -> Result<()> {
        let n = self.n;
        check_power_batch(yaw, n, power)?;
        let config = &self.surrogate.config;
        yaw.chunks(RESIDUAL_CHUNK * n)
            .zip(power.chunks_mut(RESIDUAL_CHUNK * n))
            .try_for_each(|(rows, out)| {
                let prior = self.flow.evaluate_batch(rows)?;
                let m = rows.len();
                let nodes = residual::node_features(
                    &config.normalisation,
                    &self.base,
                    rows,
                    self.ws,
                    self.reference_power,
                    &prior,
                );
                let correction =
                    Tensor::from_vec(nodes, (m, residual::NODE_FEATURES), &self.surrogate.device)
                        .and_then(|nodes| {
                            let first = |t: &Tensor| t.narrow(1, 0, m)?.contiguous();
                            let neighbours = first(&self.neighbours)?.flatten_all()?;
                            let biases = self
                                .biases
                                .iter()
                                .map(first)
                                .collect::<candle_core::Result<Vec<_>>>()?;
                            self.transformer.forward(&nodes, &neighbours, &biases)
                        })
                        .and_then(|c| c.to_vec1::<f32>())
                        .map_err(candle_err("forward"))?;
                for (((o, c), p), yaw) in out.iter_mut().zip(correction).zip(&prior.power).zip(rows)
                {
                    check_finite(c)?;
                    *o = config.clamp_power(p + c as f64 * self.reference_power, self.ws, *yaw);
                }
                Ok(())
            })
    }
}
