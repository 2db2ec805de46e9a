//! The network's layers, each a struct with `load(vb, ...)` and `forward`, shapes in the
//! comments: layer norm, MLP, attention, block, and the edge features (pair inputs, pair
//! bias, messages, the prior's map).

use candle_core::{Module, Result, Tensor, D};
use candle_nn::{Init, Linear, VarBuilder};

use super::config::{ModelConfig, WakeCone};

/// LayerNorm over the last dimension, with `weight` and `bias`.
#[derive(Debug, Clone)]
pub struct LayerNorm {
    weight: Tensor,
    bias: Tensor,
    eps: f32,
}

impl LayerNorm {
    pub fn load(vb: VarBuilder, size: usize, eps: f64) -> Result<Self> {
        Ok(LayerNorm {
            weight: vb.get_with_hints(size, "weight", Init::Const(1.0))?,
            bias: vb.get_with_hints(size, "bias", Init::Const(0.0))?,
            eps: eps as f32,
        })
    }

    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        candle_nn::ops::layer_norm_slow(x, &self.weight, &self.bias, self.eps)
    }
}

/// Linear → activation → Linear.
#[derive(Debug, Clone)]
pub struct Mlp {
    fc1: Linear,
    fc2: Linear,
    activation: Activation,
}

/// An MLP's activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activation {
    /// The exact GELU (the graph transformer's).
    GeluErf,
    /// x·σ(x): as smooth, and a third of the exact GELU's cost on a CPU (the residual
    /// surrogate's, whose inference runs in the control loop).
    Silu,
}

/// An MLP's output layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputLayer {
    Biased,
    /// No bias.
    Unbiased,
    /// Weight and bias start at zero, so that the MLP starts by giving 0.
    Zero,
}

impl Mlp {
    pub fn load(vb: VarBuilder, input: usize, hidden: usize, output: usize) -> Result<Self> {
        Self::load_with(vb, input, hidden, output, OutputLayer::Biased)
    }

    /// As [`Mlp::load`], with the output layer `out`.
    pub fn load_with(
        vb: VarBuilder,
        input: usize,
        hidden: usize,
        output: usize,
        out: OutputLayer,
    ) -> Result<Self> {
        let fc1 = candle_nn::linear(input, hidden, vb.pp("fc1"))?;
        let fc2 = match out {
            OutputLayer::Biased => candle_nn::linear(hidden, output, vb.pp("fc2"))?,
            OutputLayer::Unbiased => candle_nn::linear_no_bias(hidden, output, vb.pp("fc2"))?,
            OutputLayer::Zero => zero_linear(vb.pp("fc2"), hidden, output)?,
        };
        Ok(Mlp {
            fc1,
            fc2,
            activation: Activation::GeluErf,
        })
    }

    /// The same MLP with `activation` instead.
    pub fn with_activation(self, activation: Activation) -> Self {
        Mlp { activation, ..self }
    }

    /// (.., input) → (.., output)
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        Ok(self.forward_with_hidden(x)?.0)
    }

    /// (.., input) → (.., output) and the hidden layer after its activation (.., hidden).
    pub fn forward_with_hidden(&self, x: &Tensor) -> Result<(Tensor, Tensor)> {
        let pre = self.fc1.forward(x)?;
        let hidden = match self.activation {
            Activation::GeluErf => pre.gelu_erf()?,
            Activation::Silu => pre.silu()?,
        };
        Ok((self.fc2.forward(&hidden)?, hidden))
    }
}

/// Multi-head self-attention over all turbines of a farm.
#[derive(Debug, Clone)]
pub struct Attention {
    query: Linear,
    /// No bias: q·b_k is the same for every key of a query, and the softmax cancels it.
    key: Linear,
    value: Linear,
    out: Linear,
    heads: usize,
}

impl Attention {
    pub fn load(vb: VarBuilder, cfg: &ModelConfig) -> Result<Self> {
        let d = cfg.hidden;
        Ok(Attention {
            query: candle_nn::linear(d, d, vb.pp("query"))?,
            key: candle_nn::linear_no_bias(d, d, vb.pp("key"))?,
            value: candle_nn::linear(d, d, vb.pp("value"))?,
            out: candle_nn::linear(d, d, vb.pp("out"))?,
            heads: cfg.heads,
        })
    }

    /// x (B, N, d), bias added to the scores (broadcast to (B, H, N, N): the key-padding
    /// mask, the pair biases) → (B, N, d) and the attention weights (B, H, N, N).
    pub fn forward(&self, x: &Tensor, bias: Option<&Tensor>) -> Result<(Tensor, Tensor)> {
        let (b, n, d) = x.dims3()?;
        let hd = d / self.heads;
        // (B, N, d) → (B, H, N, hd)
        let heads = |projection: &Linear| -> Result<Tensor> {
            projection
                .forward(x)?
                .reshape((b, n, self.heads, hd))?
                .transpose(1, 2)?
                .contiguous()
        };
        let (q, k, v) = (heads(&self.query)?, heads(&self.key)?, heads(&self.value)?);
        // (B, H, N, N)
        let mut scores = (q.matmul(&k.transpose(2, 3)?.contiguous()?)? / (hd as f64).sqrt())?;
        if let Some(bias) = bias {
            scores = scores.broadcast_add(bias)?;
        }
        let weights = candle_nn::ops::softmax(&scores, D::Minus1)?;
        // (B, H, N, hd) → (B, N, d)
        let y = weights
            .matmul(&v)?
            .transpose(1, 2)?
            .contiguous()?
            .reshape((b, n, d))?;
        Ok((self.out.forward(&y)?, weights))
    }
}

/// One block: x + LN(MHA(LN(x))), then h + FFN(LN(h)) with a GELU feed-forward.
#[derive(Debug, Clone)]
pub struct Block {
    ln_attn: LayerNorm,
    attn: Attention,
    ln_post_attn: LayerNorm,
    ln_ffn: LayerNorm,
    ffn: Mlp,
}

impl Block {
    pub fn load(vb: VarBuilder, cfg: &ModelConfig) -> Result<Self> {
        let eps = cfg.layer_norm_eps;
        Ok(Block {
            ln_attn: LayerNorm::load(vb.pp("ln_attn"), cfg.hidden, eps)?,
            attn: Attention::load(vb.pp("attn"), cfg)?,
            ln_post_attn: LayerNorm::load(vb.pp("ln_post_attn"), cfg.hidden, eps)?,
            ln_ffn: LayerNorm::load(vb.pp("ln_ffn"), cfg.hidden, eps)?,
            ffn: Mlp::load(vb.pp("ffn"), cfg.hidden, cfg.ffn, cfg.hidden)?,
        })
    }

    /// (B, N, d) and the scores' bias (see [`Attention::forward`]) → (B, N, d) and the
    /// attention weights (B, H, N, N).
    pub fn forward(&self, x: &Tensor, bias: Option<&Tensor>) -> Result<(Tensor, Tensor)> {
        let (a, weights) = self.attn.forward(&self.ln_attn.forward(x)?, bias)?;
        let h = (x + self.ln_post_attn.forward(&a)?)?;
        let out = (&h + self.ffn.forward(&self.ln_ffn.forward(&h)?)?)?;
        Ok((out, weights))
    }
}

/// What every ordered pair (query i, key j) feeds the pair MLP.
#[derive(Debug, Clone)]
pub struct PairInputs {
    offset_scale: f64,
    wake_cone: Option<WakeCone>,
}

impl PairInputs {
    pub fn new(cfg: &ModelConfig) -> Self {
        PairInputs {
            offset_scale: cfg.pair_offset_scale,
            wake_cone: cfg.wake_cone.clone(),
        }
    }

    /// x (B, N, F), features 0 and 1 the coordinates, and the key mask (B, N) → (B, N, N,
    /// P): row i, column j holds position i less position j (scaled), key j's features
    /// after its coordinates, and the wake cones; with the wake prior, also its channels'
    /// deficits (B, N, N, channels).
    pub fn forward(&self, x: &Tensor, mask: Option<&Tensor>) -> Result<(Tensor, Option<Tensor>)> {
        let (b, n, f) = x.dims3()?;
        let xy = x.narrow(2, 0, 2)?;
        let offset = xy.unsqueeze(2)?.broadcast_sub(&xy.unsqueeze(1)?)?;
        let key = x
            .narrow(2, 2, f - 2)?
            .unsqueeze(1)?
            .broadcast_as((b, n, n, f - 2))?
            .contiguous()?;
        let (cones, deficits) = match &self.wake_cone {
            Some(cone) => {
                let (cones, deficits) = cone.forward(&offset, &key, mask)?;
                (Some(cones), deficits)
            }
            None => (None, None),
        };
        let mut parts = vec![(&offset * self.offset_scale)?, key];
        parts.extend(cones);
        Ok((Tensor::cat(&parts, 3)?, deficits))
    }
}

/// The edge features: one attention bias per head and block for every ordered pair.
///
/// The MLP's output layer has no bias: a constant added to every score of a row is
/// cancelled by the softmax, so such a bias could never learn (its gradient is zero but
/// for rounding).
#[derive(Debug, Clone)]
pub struct PairBias {
    mlp: Mlp,
    heads: usize,
}

impl PairBias {
    pub fn load(vb: VarBuilder, cfg: &ModelConfig) -> Result<Self> {
        Ok(PairBias {
            mlp: Mlp::load_with(
                vb,
                cfg.pair_inputs(),
                cfg.pair_hidden,
                cfg.heads * cfg.blocks,
                OutputLayer::Unbiased,
            )?,
            heads: cfg.heads,
        })
    }

    /// pair inputs (B, N, N, P) → one (B, H, N, N) bias per block, and the hidden layer
    /// after its GELU (B, N, N, pair_hidden) for the [`Message`]s.
    pub fn forward(&self, pair: &Tensor) -> Result<(Vec<Tensor>, Tensor)> {
        let (b, n, _, p) = pair.dims4()?;
        // (B·N·N, P) → (B·N·N, L·H): one matrix product for every block → (B, L·H, N, N)
        let (bias, hidden) = self
            .mlp
            .forward_with_hidden(&pair.reshape((b * n * n, p))?)?;
        let bias = bias.reshape((b, n, n, ()))?.permute((0, 3, 1, 2))?;
        let blocks = bias.dim(1)? / self.heads;
        let biases = (0..blocks)
            .map(|l| bias.narrow(1, l * self.heads, self.heads)?.contiguous())
            .collect::<Result<_>>()?;
        Ok((biases, hidden.reshape((b, n, n, ()))?))
    }
}

/// A linear map whose weight and bias start at zero, so that a model grown with it computes
/// what it did without.
fn zero_linear(vb: VarBuilder, input: usize, output: usize) -> Result<Linear> {
    Ok(Linear::new(
        vb.get_with_hints((output, input), "weight", Init::Const(0.0))?,
        Some(vb.get_with_hints(output, "bias", Init::Const(0.0))?),
    ))
}

/// pairs (B, N, N, C), key mask (B, N) of 1 and 0 → the sum over real keys (B, N, C).
fn sum_over_keys(pairs: &Tensor, mask: Option<&Tensor>) -> Result<Tensor> {
    let (b, n, _, _) = pairs.dims4()?;
    match mask {
        Some(m) => pairs.broadcast_mul(&m.reshape((b, 1, n, 1))?)?.sum(2),
        None => pairs.sum(2),
    }
}

/// The messages' sum over keys is multiplied by this.
pub const MESSAGE_SCALE: f64 = 1.0 / 16.0;

/// Messages: W · (Σ over keys j of the pair MLP's hidden layer h_ij) / 16 + b, added to each
/// query's encoding. Sharing the pair MLP's hidden layer keeps them nearly free: an MLP of
/// their own over the N² pairs tripled the training step.
#[derive(Debug, Clone)]
pub struct Message {
    out: Linear,
}

impl Message {
    pub fn load(vb: VarBuilder, cfg: &ModelConfig) -> Result<Self> {
        Ok(Message {
            out: zero_linear(vb, cfg.pair_hidden, cfg.hidden)?,
        })
    }

    /// pair hidden layer (B, N, N, pair_hidden), key mask (B, N) of 1 and 0 → (B, N, d).
    pub fn forward(&self, hidden: &Tensor, mask: Option<&Tensor>) -> Result<Tensor> {
        let sum = sum_over_keys(hidden, mask)?;
        // A sum over up to ~100 keys: scaled so that the map's inputs are O(1), as other
        // layers' are, and Adam's steps on it move the output no more than theirs.
        self.out.forward(&(sum * MESSAGE_SCALE)?)
    }
}

/// The wake prior's root is multiplied by this. Adam moves each weight about lr a step, so
/// a linear map's output moves about lr·Σ|inputs|: at 2, a map grown in at zero beside
/// trained layers barely moved in 500 steps (weights under 0.01), and at 16 a deep row's two
/// roots, about 0.5 each, sum to 16, near what the encoder's output layer reads from its 128
/// GELU units.
pub const PRIOR_SCALE: f64 = 16.0;

/// The wake prior: for each spread, √(Σ over keys j of the cone's deficit d_ij²), the
/// squared-sum superposition of docs/wake-model.md §6, mapped by W·(·) + b onto each query's
/// encoding. The softmax's weights sum to one, so attention expresses a sum over a deep
/// array's wakes only indirectly, and the models without it erred most in the deepest rows.
#[derive(Debug, Clone)]
pub struct WakePrior {
    out: Linear,
}

impl WakePrior {
    pub fn load(vb: VarBuilder, cfg: &ModelConfig) -> Result<Self> {
        let channels = cfg.wake_cone.as_ref().map_or(0, WakeCone::prior_channels);
        // Growing a channel more adds a zero column (train::grow): the same holds then.
        Ok(WakePrior {
            out: zero_linear(vb, channels, cfg.hidden)?,
        })
    }

    /// The channels' deficits (B, N, N, channels), key mask (B, N) of 1 and 0 → the
    /// squared-sum deficits (B, N, channels).
    pub fn deficits(deficits: &Tensor, mask: Option<&Tensor>) -> Result<Tensor> {
        sum_over_keys(&deficits.sqr()?, mask)?.sqrt()
    }

    /// The squared-sum deficits (B, N, channels; [`Self::deficits`]) → (B, N, d).
    pub fn forward(&self, deficits: &Tensor) -> Result<Tensor> {
        self.out.forward(&(deficits * PRIOR_SCALE)?)
    }
}
