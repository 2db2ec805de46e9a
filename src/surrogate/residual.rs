//! The residual surrogate: the wake simulator's own answer for a configuration (the prior)
//! plus a learned correction, from a compact graph transformer over each turbine's upstream
//! neighbourhood.
//!
//! The simulator computes the prior exactly, in f64, far faster than any network could
//! rebuild it; the network reads its per-turbine results as features and learns only what
//! the engineering model gets wrong. No gradient flows through the prior, so training runs
//! the simulator on each batch (`train::batch`): a dataset then needs only layouts, yaw,
//! wind and measured power, and one dataset trains corrections to any prior.
//!
//! Attention is sparse: turbine i attends to itself and to every upstream turbine whose wake
//! can take at least `min_deficit` of the free stream anywhere on i's rotor at some yaw
//! ([`crate::wake::DeficitBound`]), padded to the largest neighbourhood (K slots). Rows are
//! turbines of any number of farms, flattened (R = Σ N); a slot names its key by row, so
//! farms of different sizes share a batch without padding turbines, and the model is
//! permutation-equivariant. The pair biases depend on geometry only (not yaw), so inference
//! computes them once per farm and wind ([`ResidualFarm`](super::ResidualFarm)). The MLPs
//! use SiLU, a third of the exact GELU's cost on a CPU.
//!
//! The decoder's output layer starts at zero: an untrained model is the prior exactly.

use candle_core::{Device, Module, Result, Tensor, D};
use candle_nn::{Linear, VarBuilder};
use serde::{Deserialize, Serialize};

use super::layers::{Activation, LayerNorm, Mlp, OutputLayer};
use super::{Normalisation, SurrogateConfig};
use crate::calibrate::Calibration;
use crate::objective::{WindCondition, WindFrame};
use crate::wake::{FlowBatch, RotorAverage, Turbulence, Variant, WakeModel};

/// The architecture, as `config.json`'s `residual` holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResidualConfig {
    /// The wake model whose results the network reads and corrects.
    pub prior: PriorModel,
    pub neighbourhood: Neighbourhood,
    /// Width of the attention blocks.
    pub hidden: usize,
    pub heads: usize,
    pub blocks: usize,
    /// Width of the encoder and decoder MLPs' hidden layer.
    pub mlp: usize,
    /// Width of each block's feed-forward layer.
    pub ffn: usize,
    /// Width of the pair MLP's hidden layer.
    pub pair_hidden: usize,
    pub layer_norm_eps: f64,
}

/// The prior: the wake simulator with the model's turbine, this variant and rotor average,
/// and, for a model of one farm, the turbulence and calibration `wakesteer calibrate` fitted
/// to its operation (the network then learns what the calibration misses).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PriorModel {
    pub variant: Variant,
    pub rotor_average: RotorAverage,
    #[serde(default, skip_serializing_if = "Turbulence::is_none")]
    pub turbulence: Turbulence,
    /// Its direction bias applies to the whole model: it reads the measured direction less it.
    #[serde(default, skip_serializing_if = "Calibration::is_default")]
    pub calibration: Calibration,
}

/// Which upstream turbines a turbine attends to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Neighbourhood {
    /// Keep a key whose wake can take at least this fraction of the free stream on the
    /// query's rotor at some yaw; 0 keeps every turbine upstream.
    pub min_deficit: f64,
}

/// Features per turbine: the graph transformer's five (coordinates, yaw, ws, TI; see
/// [`Normalisation`]), then the prior's effective wind speed over the free stream's, its
/// yawed ct, and its power over the free-stream power.
pub const NODE_FEATURES: usize = 8;

/// Features per slot: 1 for the turbine itself, the key's downwind distance / 10 D, the
/// crosswind offset / 2 D (query less key), and the overlap exp(−½ (offset/σ)²) of an
/// undeflected wake of σ = 0.25 D + k·dw.
pub const PAIR_FEATURES: usize = 4;

/// The `residual` preset: 2 blocks of width 16 (2 heads) over neighbourhoods at 0.1 % of the
/// free stream, correcting `niayifar`/`gq4x4`, the wake model anything modelling a real farm
/// uses. Width 32 (4 heads) ran at half this speed on a Horns Rev 1 generation.
pub fn preset() -> ResidualConfig {
    ResidualConfig {
        prior: PriorModel {
            variant: Variant::Niayifar,
            rotor_average: RotorAverage::Gq4x4,
            turbulence: Turbulence::None,
            calibration: Calibration::default(),
        },
        neighbourhood: Neighbourhood { min_deficit: 1e-3 },
        hidden: 16,
        heads: 2,
        blocks: 2,
        mlp: 32,
        ffn: 32,
        pair_hidden: 16,
        layer_norm_eps: 1e-5,
    }
}

impl ResidualConfig {
    pub fn validate(&self) -> crate::Result<()> {
        let widths = [
            self.hidden,
            self.heads,
            self.blocks,
            self.mlp,
            self.ffn,
            self.pair_hidden,
        ];
        let problem = if widths.contains(&0) {
            Some("every width, heads and blocks must be > 0".to_owned())
        } else if !self.hidden.is_multiple_of(self.heads) {
            Some(format!(
                "hidden {} is not a multiple of heads {}",
                self.hidden, self.heads
            ))
        } else if !(0.0..1.0).contains(&self.neighbourhood.min_deficit) {
            Some(format!(
                "neighbourhood.min_deficit {} must be in [0, 1)",
                self.neighbourhood.min_deficit
            ))
        } else if !(self.layer_norm_eps.is_finite() && self.layer_norm_eps > 0.0) {
            Some(format!(
                "layer_norm_eps {} must be > 0",
                self.layer_norm_eps
            ))
        } else {
            None
        };
        match problem {
            Some(reason) => Err(crate::Error::invalid("residual", reason)),
            None => {
                self.prior.turbulence.check_variant(self.prior.variant)?;
                self.prior
                    .calibration
                    .validate()
                    .map_err(|e| e.within("residual.prior.calibration"))
            }
        }
    }

    /// The prior as a wake model for `turbine` (its direction bias aside).
    pub fn prior_model(&self, turbine: &crate::farm::turbine::Turbine) -> WakeModel {
        WakeModel {
            turbulence: self.prior.turbulence,
            tuning: self.prior.calibration.tuning(),
            ..WakeModel::new(
                turbine.clone(),
                self.prior.variant,
                self.prior.rotor_average,
            )
        }
    }
}

/// What one farm in one wind gives every configuration alike: each turbine's neighbours
/// (K slots, itself first, padding pointing at itself) and the slots' pair features.
#[derive(Debug, Clone, PartialEq)]
pub struct FarmGraph {
    pub n: usize,
    /// K.
    pub slots: usize,
    /// (N·K) the key of each slot, a turbine of this farm.
    pub neighbours: Vec<u32>,
    /// (N·K) whether the slot holds a key (padding does not).
    pub real: Vec<bool>,
    /// (N·K·PAIR_FEATURES).
    pub pairs: Vec<f32>,
}

impl FarmGraph {
    /// The neighbourhoods of turbines at `xy` in `wind` under `prior`'s wakes.
    pub fn new(
        xy: &[[f64; 2]],
        wind: WindCondition,
        prior: &WakeModel,
        neighbourhood: &Neighbourhood,
    ) -> Self {
        let n = xy.len();
        let d = prior.turbine.diameter;
        let frame = WindFrame::new(wind.wd);
        let bound = prior.deficit_bound(wind.ti);
        let k = prior.variant.expansion_rate(wind.ti);
        let keys: Vec<Vec<(usize, f64, f64)>> = (0..n)
            .map(|i| {
                (0..n)
                    .filter(|&j| j != i)
                    .filter_map(|j| {
                        let (dw, cw) = frame.offset(xy[j], xy[i]);
                        (dw >= 0.0 && bound.max_deficit(dw, cw) >= neighbourhood.min_deficit)
                            .then_some((j, dw, cw))
                    })
                    .collect()
            })
            .collect();
        let slots = 1 + keys.iter().map(Vec::len).max().unwrap_or(0);
        let mut graph = FarmGraph {
            n,
            slots,
            neighbours: Vec::with_capacity(n * slots),
            real: Vec::with_capacity(n * slots),
            pairs: Vec::with_capacity(n * slots * PAIR_FEATURES),
        };
        for (i, keys) in keys.iter().enumerate() {
            graph.neighbours.push(i as u32);
            graph.real.push(true);
            graph.pairs.extend_from_slice(&[1.0, 0.0, 0.0, 1.0]);
            for &(j, dw, cw) in keys {
                let sigma = 0.25 * d + k * dw;
                let overlap = (-0.5 * (cw / sigma).powi(2)).exp();
                graph.neighbours.push(j as u32);
                graph.real.push(true);
                graph.pairs.extend_from_slice(&[
                    0.0,
                    (dw / (10.0 * d)) as f32,
                    (cw / (2.0 * d)) as f32,
                    overlap as f32,
                ]);
            }
            for _ in keys.len() + 1..slots {
                graph.neighbours.push(i as u32);
                graph.real.push(false);
                graph.pairs.extend_from_slice(&[0.0; PAIR_FEATURES]);
            }
        }
        graph
    }

    /// Whether `key` is in `query`'s neighbourhood.
    pub fn contains(&self, query: usize, key: usize) -> bool {
        (query * self.slots..(query + 1) * self.slots)
            .any(|s| self.real[s] && self.neighbours[s] == key as u32)
    }
}

/// One farm's rows: its graph and, for each of its configurations, the node features.
pub struct FarmRows<'a> {
    pub graph: &'a FarmGraph,
    /// (configurations · N · NODE_FEATURES).
    pub nodes: Vec<f32>,
}

impl<'a> FarmRows<'a> {
    /// Configurations `yaw` (B × N) of the farm at `xy` in `wind`: the prior run on them,
    /// and their features.
    pub fn new(
        graph: &'a FarmGraph,
        config: &SurrogateConfig,
        prior: &WakeModel,
        xy: &[[f64; 2]],
        wind: WindCondition,
        yaw: &[f64],
    ) -> crate::Result<Self> {
        let flow = prior.prepare(xy, wind)?.evaluate_batch(yaw)?;
        let norm = &config.normalisation;
        Ok(FarmRows {
            graph,
            nodes: node_features(
                norm,
                &norm.farm_features(xy, wind),
                yaw,
                wind.ws,
                config.reference_power(wind.ws),
                &flow,
            ),
        })
    }
}

/// The node features of configurations of one farm, from the graph transformer's five
/// (`base`, N × 5 with the yaw column 0), the yaw and the prior's results for them.
pub fn node_features(
    norm: &Normalisation,
    base: &[f32],
    yaw: &[f64],
    ws: f64,
    reference_power: f64,
    prior: &FlowBatch,
) -> Vec<f32> {
    let n = prior.n_turbines;
    let mut nodes = Vec::with_capacity(yaw.len() * NODE_FEATURES);
    for (t, y) in yaw.iter().enumerate() {
        let f = &base[5 * (t % n)..5 * (t % n) + 5];
        let fraction = match reference_power > 0.0 {
            true => prior.power[t] / reference_power,
            false => 0.0,
        };
        nodes.extend_from_slice(&[
            f[0],
            f[1],
            (y / norm.yaw_scale) as f32,
            f[3],
            f[4],
            (prior.ws_eff[t] / ws) as f32,
            prior.ct[t] as f32,
            fraction as f32,
        ]);
    }
    nodes
}

/// Rows of several farms as tensors: the network's inputs. Slot-major: slot s of every row,
/// then slot s + 1, so that each slot is one contiguous block (candle reduces over a
/// leading dimension element by element, and adds contiguous blocks 20× faster).
pub struct Rows {
    /// (R, NODE_FEATURES).
    pub nodes: Tensor,
    /// (K·R) the row of each slot's key.
    pub neighbours: Tensor,
    /// (K·R, PAIR_FEATURES).
    pub pairs: Tensor,
    /// (K, R, 1): 0 on a key, −1e9 on padding.
    pub padding: Tensor,
}

impl Rows {
    /// The farms' rows in order, each farm's configurations one after another, padded to the
    /// largest K among them.
    pub fn new(farms: &[FarmRows], device: &Device) -> Result<Self> {
        let slots = farms.iter().map(|f| f.graph.slots).max().unwrap_or(1);
        let rows: usize = farms.iter().map(|f| f.nodes.len() / NODE_FEATURES).sum();
        let mut nodes = Vec::with_capacity(rows * NODE_FEATURES);
        let mut neighbours = vec![0u32; slots * rows];
        let mut pairs = vec![0f32; slots * rows * PAIR_FEATURES];
        let mut padding = vec![-1e9f32; slots * rows];
        let mut row = 0;
        for farm in farms {
            let g = farm.graph;
            nodes.extend_from_slice(&farm.nodes);
            for _ in 0..farm.nodes.len() / (NODE_FEATURES * g.n) {
                let first = row as u32;
                for i in 0..g.n {
                    for s in 0..slots {
                        let at = s * rows + row;
                        if s < g.slots && g.real[i * g.slots + s] {
                            let own = i * g.slots + s;
                            neighbours[at] = first + g.neighbours[own];
                            padding[at] = 0.0;
                            pairs[at * PAIR_FEATURES..(at + 1) * PAIR_FEATURES].copy_from_slice(
                                &g.pairs[own * PAIR_FEATURES..(own + 1) * PAIR_FEATURES],
                            );
                        } else {
                            neighbours[at] = row as u32;
                        }
                    }
                    row += 1;
                }
            }
        }
        Ok(Rows {
            nodes: Tensor::from_vec(nodes, (rows, NODE_FEATURES), device)?,
            neighbours: Tensor::from_vec(neighbours, slots * rows, device)?,
            pairs: Tensor::from_vec(pairs, (slots * rows, PAIR_FEATURES), device)?,
            padding: Tensor::from_vec(padding, (slots, rows, 1), device)?,
        })
    }
}

/// x (K, ...) → the sum over its slots (...), as K − 1 additions of contiguous blocks.
fn sum_slots(x: &Tensor) -> Result<Tensor> {
    (1..x.dim(0)?).try_fold(x.get(0)?, |sum, s| sum + x.get(s)?)
}

/// Softmax over the slots of x (K, ...).
fn softmax_slots(x: &Tensor) -> Result<Tensor> {
    // Any constant keeps the softmax; the largest score keeps exp in range.
    let max = (1..x.dim(0)?)
        .try_fold(x.get(0)?, |m, s| m.maximum(&x.get(s)?))?
        .detach();
    let e = x.broadcast_sub(&max)?.exp()?;
    e.broadcast_div(&sum_slots(&e)?)
}

/// Multi-head attention of each row over its K slots.
#[derive(Debug, Clone)]
pub struct SparseAttention {
    query: Linear,
    /// No bias: q·b_k is the same for every key of a query, and the softmax cancels it.
    key: Linear,
    value: Linear,
    out: Linear,
}

impl SparseAttention {
    pub fn load(vb: VarBuilder, cfg: &ResidualConfig) -> Result<Self> {
        let d = cfg.hidden;
        Ok(SparseAttention {
            query: candle_nn::linear(d, d, vb.pp("query"))?,
            key: candle_nn::linear_no_bias(d, d, vb.pp("key"))?,
            value: candle_nn::linear(d, d, vb.pp("value"))?,
            out: candle_nn::linear(d, d, vb.pp("out"))?,
        })
    }

    /// x (R, d), each slot's key row (K·R), the scores' bias (K, R, H: it sets the heads)
    /// → (R, d) and the attention weights (K, R, H).
    pub fn forward(
        &self,
        x: &Tensor,
        neighbours: &Tensor,
        bias: &Tensor,
    ) -> Result<(Tensor, Tensor)> {
        let (r, d) = x.dims2()?;
        let (k, _, h) = bias.dims3()?;
        let hd = d / h;
        let q = self.query.forward(x)?.reshape((1, r, h, hd))?;
        // (K·R, d) → (K, R, H, hd)
        let gather = |projection: &Linear| -> Result<Tensor> {
            projection
                .forward(x)?
                .index_select(neighbours, 0)?
                .reshape((k, r, h, hd))
        };
        let (keys, values) = (gather(&self.key)?, gather(&self.value)?);
        // (K, R, H)
        let scores = (keys.broadcast_mul(&q)?.sum(D::Minus1)? / (hd as f64).sqrt())?;
        let weights = softmax_slots(&(scores + bias)?)?;
        // (K, R, H, hd) summed over the slots → (R, d)
        let y = sum_slots(&values.broadcast_mul(&weights.unsqueeze(3)?)?)?.reshape((r, d))?;
        Ok((self.out.forward(&y)?, weights))
    }
}

/// One block: x + LN(MHA(LN(x))), then h + FFN(LN(h)), as the graph transformer's.
#[derive(Debug, Clone)]
pub struct SparseBlock {
    ln_attn: LayerNorm,
    attn: SparseAttention,
    ln_post_attn: LayerNorm,
    ln_ffn: LayerNorm,
    ffn: Mlp,
}

impl SparseBlock {
    pub fn load(vb: VarBuilder, cfg: &ResidualConfig) -> Result<Self> {
        let eps = cfg.layer_norm_eps;
        Ok(SparseBlock {
            ln_attn: LayerNorm::load(vb.pp("ln_attn"), cfg.hidden, eps)?,
            attn: SparseAttention::load(vb.pp("attn"), cfg)?,
            ln_post_attn: LayerNorm::load(vb.pp("ln_post_attn"), cfg.hidden, eps)?,
            ln_ffn: LayerNorm::load(vb.pp("ln_ffn"), cfg.hidden, eps)?,
            ffn: Mlp::load(vb.pp("ffn"), cfg.hidden, cfg.ffn, cfg.hidden)?
                .with_activation(Activation::Silu),
        })
    }

    /// (R, d), the slots' key rows (K·R) and biases (K, R, H) → (R, d) and the attention
    /// weights (K, R, H).
    pub fn forward(
        &self,
        x: &Tensor,
        neighbours: &Tensor,
        bias: &Tensor,
    ) -> Result<(Tensor, Tensor)> {
        let (a, weights) = self
            .attn
            .forward(&self.ln_attn.forward(x)?, neighbours, bias)?;
        let h = (x + self.ln_post_attn.forward(&a)?)?;
        Ok((
            (&h + self.ffn.forward(&self.ln_ffn.forward(&h)?)?)?,
            weights,
        ))
    }
}

/// The learned layers: encoder, pair-bias MLP, blocks, decoder.
#[derive(Debug, Clone)]
pub struct ResidualTransformer {
    encoder: Mlp,
    /// No output bias: a constant on every slot of a row is cancelled by the softmax.
    pair_bias: Mlp,
    blocks: Vec<SparseBlock>,
    ln_out: LayerNorm,
    /// Its output layer starts at zero, so that an untrained model is its prior.
    decoder: Mlp,
    heads: usize,
    /// Which keys each turbine attends to: the architecture's, kept with its layers.
    pub neighbourhood: Neighbourhood,
}

impl ResidualTransformer {
    pub fn load(vb: VarBuilder, cfg: &ResidualConfig) -> Result<Self> {
        Ok(ResidualTransformer {
            encoder: Mlp::load(vb.pp("encoder"), NODE_FEATURES, cfg.mlp, cfg.hidden)?
                .with_activation(Activation::Silu),
            pair_bias: Mlp::load_with(
                vb.pp("pair_bias"),
                PAIR_FEATURES,
                cfg.pair_hidden,
                cfg.heads * cfg.blocks,
                OutputLayer::Unbiased,
            )?
            .with_activation(Activation::Silu),
            blocks: (0..cfg.blocks)
                .map(|i| SparseBlock::load(vb.pp(format!("blocks.{i}")), cfg))
                .collect::<Result<_>>()?,
            ln_out: LayerNorm::load(vb.pp("ln_out"), cfg.hidden, cfg.layer_norm_eps)?,
            decoder: Mlp::load_with(vb.pp("decoder"), cfg.hidden, cfg.mlp, 1, OutputLayer::Zero)?
                .with_activation(Activation::Silu),
            heads: cfg.heads,
            neighbourhood: cfg.neighbourhood,
        })
    }

    /// pair features (K·M, PAIR_FEATURES) and padding (K, M, 1) → each block's scores' bias
    /// (K, M, H), −1e9 on padding.
    pub fn pair_biases(&self, pairs: &Tensor, padding: &Tensor) -> Result<Vec<Tensor>> {
        let (k, m, _) = padding.dims3()?;
        // (K·M, L·H) → (K, M, L·H): every block's biases in one matrix product.
        let all = self
            .pair_bias
            .forward(pairs)?
            .reshape((k, m, ()))?
            .broadcast_add(padding)?;
        let blocks = all.dim(2)? / self.heads;
        (0..blocks)
            .map(|l| all.narrow(2, l * self.heads, self.heads)?.contiguous())
            .collect()
    }

    /// node features (R, NODE_FEATURES), each slot's key row (K·R), each block's biases
    /// (K, R, H; [`Self::pair_biases`]) → each turbine's correction to the prior's power,
    /// as a fraction of the free stream's (R).
    pub fn forward(
        &self,
        nodes: &Tensor,
        neighbours: &Tensor,
        biases: &[Tensor],
    ) -> Result<Tensor> {
        Ok(self.forward_with_attention(nodes, neighbours, biases)?.0)
    }

    /// [`Self::forward`] and the last block's attention weights (K, R, H).
    fn forward_with_attention(
        &self,
        nodes: &Tensor,
        neighbours: &Tensor,
        biases: &[Tensor],
    ) -> Result<(Tensor, Tensor)> {
        let mut h = self.encoder.forward(nodes)?;
        let mut last = None;
        for (block, bias) in self.blocks.iter().zip(biases) {
            let (next, weights) = block.forward(&h, neighbours, bias)?;
            h = next;
            last = Some(weights);
        }
        let correction = self
            .decoder
            .forward(&self.ln_out.forward(&h)?)?
            .squeeze(1)?;
        Ok((correction, last.expect("validated: blocks > 0")))
    }

    /// [`Self::forward`] on [`Rows`].
    pub fn forward_rows(&self, rows: &Rows) -> Result<Tensor> {
        let biases = self.pair_biases(&rows.pairs, &rows.padding)?;
        self.forward(&rows.nodes, &rows.neighbours, &biases)
    }

    /// The last block's attention weights on [`Rows`] (K, R, H).
    pub fn last_attention(&self, rows: &Rows) -> Result<Tensor> {
        let biases = self.pair_biases(&rows.pairs, &rows.padding)?;
        Ok(self
            .forward_with_attention(&rows.nodes, &rows.neighbours, &biases)?
            .1)
    }
}

/// The prior's power as a fraction of the free stream's: the last node feature (R).
pub fn prior_fraction(nodes: &Tensor) -> Result<Tensor> {
    nodes.narrow(1, NODE_FEATURES - 1, 1)?.squeeze(1)
}
