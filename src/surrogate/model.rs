//! The graph transformer (the paper's Methodology): an encoder MLP, L NormFormer-style
//! attention blocks over the fully connected graph of turbines, and a decoder MLP. No
//! positional encoding, so the model is permutation-equivariant; farms of different sizes
//! share a batch through a key-padding mask.
//!
//! Optionally (`pair_hidden` > 0; off in the paper's presets) the edges carry features too,
//! as in Graphormer's spatial encoding ([`PairBias`]): a pair MLP maps each ordered pair's
//! offset (query's position less the key's) and the key's yaw, ws and TI to one attention
//! bias per head and block. A wake is a function of exactly that pair geometry, which plain
//! dot-product attention over absolute coordinates must otherwise learn to compute; the bias
//! depends on pairs only, so the model stays permutation-equivariant.
//!
//! Two more edge options (in the `cpu` preset, not the paper's):
//! - [`WakeCone`] appends engineered pair inputs: how deep the query sits in a Gaussian cone
//!   behind the key, for a few spread rates. A distant wake is a narrow dip in the cross-wind
//!   offset (about a rotor at 15 D), which an MLP on raw offsets resolves only slowly.
//!   With [`Deflection`] the cones follow the key's yawed wake, and with its
//!   [`Prior`] each turbine is also given the wake model's own estimate of its deficit
//!   ([`WakePrior`], computed in `prior.rs`).
//! - [`Message`] sums the pair MLP's hidden layer over the keys and maps it to each query's
//!   encoding: the squared-sum superposition adds deficits, which a softmax, whose weights sum
//!   to one, can only express indirectly. It starts at zero, so a model grown with it
//!   computes what it did before.
//! - With [`PriorThrust::curve_power`] (the `cpu-prior-power` preset) the output is the
//!   prior's own power plus the decoder's, so the learned layers predict only the prior's
//!   error. The prior is then most of the answer: measure the model against the prior alone
//!   (the decoder's output layer at zero), not only against the wake simulator.
//!
//! Layer norms and the softmax use candle's unfused ops: the fused ones have no backward pass
//! and would silently leave most parameters without a gradient (docs/surrogate.md).
//!
//! The options are types (`config.rs`), the layers are in `layers.rs`, and the wake model
//! inside the network in `prior.rs`; this file puts them together.

use candle_core::{Result, Tensor, D};
use candle_nn::VarBuilder;

pub use super::config::{
    Deflection, FeatureScale, ModelConfig, NiayifarChannel, Prior, PriorThrust, WakeCone,
};
pub use super::layers::{
    Attention, Block, LayerNorm, Message, Mlp, PairBias, PairInputs, WakePrior, MESSAGE_SCALE,
    PRIOR_SCALE,
};
use super::prior::PriorPower;

/// The whole model: features (B, N, F) → power as a fraction of the free stream's (B, N).
#[derive(Debug, Clone)]
pub struct GraphTransformer {
    encoder: Mlp,
    pairs: PairInputs,
    pair_bias: Option<PairBias>,
    message: Option<Message>,
    wake_prior: Option<WakePrior>,
    blocks: Vec<Block>,
    ln_out: LayerNorm,
    decoder: Mlp,
    /// With `prior_thrust.curve_power`.
    prior_power: Option<PriorPower>,
    mirror_average: bool,
}

impl GraphTransformer {
    pub fn load(vb: VarBuilder, cfg: &ModelConfig) -> Result<Self> {
        Ok(GraphTransformer {
            encoder: Mlp::load(vb.pp("encoder"), cfg.features, cfg.mlp, cfg.hidden)?,
            pairs: PairInputs::new(cfg),
            pair_bias: match cfg.pair_hidden {
                0 => None,
                _ => Some(PairBias::load(vb.pp("pair_bias"), cfg)?),
            },
            message: match cfg.messages {
                false => None,
                true => Some(Message::load(vb.pp("message"), cfg)?),
            },
            wake_prior: match cfg.wake_cone.as_ref().is_some_and(|c| c.prior().is_some()) {
                false => None,
                true => Some(WakePrior::load(vb.pp("wake_prior"), cfg)?),
            },
            blocks: (0..cfg.blocks)
                .map(|i| Block::load(vb.pp(format!("blocks.{i}")), cfg))
                .collect::<Result<_>>()?,
            ln_out: LayerNorm::load(vb.pp("ln_out"), cfg.hidden, cfg.layer_norm_eps)?,
            decoder: Mlp::load(vb.pp("decoder"), cfg.hidden, cfg.mlp, 1)?,
            prior_power: PriorPower::new(cfg),
            mirror_average: cfg.mirror_average,
        })
    }

    /// x (B, N, F); mask (B, N), 1 for a turbine and 0 for padding. Returns (B, N) and, when
    /// asked, the last block's attention weights (B, H, N, N).
    ///
    /// With `mirror_average`, the prediction is the mean of the farm's and its mirror
    /// image's: the cross-wind coordinate (feature 1, centred on the farm) and the yaw
    /// (feature 2) negated. The wake model gives a mirrored farm exactly the same powers,
    /// so the average is exactly as symmetric as the physics, and its error is smaller than
    /// either pass's. The attention weights are the unmirrored pass's.
    pub fn forward_with_attention(
        &self,
        x: &Tensor,
        mask: Option<&Tensor>,
    ) -> Result<(Tensor, Option<Tensor>)> {
        if !self.mirror_average {
            return self.forward_once(x, mask);
        }
        let (b, _, f) = x.dims3()?;
        let flip: Vec<f32> = (0..f)
            .map(|i| if i == 1 || i == 2 { -1.0 } else { 1.0 })
            .collect();
        let flip = Tensor::new(flip, x.device())?.to_dtype(x.dtype())?;
        // (2B, N, F): the farm, then its mirror image.
        let both = Tensor::cat(&[x, &x.broadcast_mul(&flip)?], 0)?;
        let mask = mask.map(|m| Tensor::cat(&[m, m], 0)).transpose()?;
        let (y, weights) = self.forward_once(&both, mask.as_ref())?;
        let y = ((y.narrow(0, 0, b)? + y.narrow(0, b, b)?)? * 0.5)?;
        Ok((y, weights.map(|w| w.narrow(0, 0, b)).transpose()?))
    }

    /// One pass of [`Self::forward_with_attention`], without the mirror average.
    fn forward_once(&self, x: &Tensor, mask: Option<&Tensor>) -> Result<(Tensor, Option<Tensor>)> {
        let key_mask = match mask {
            // (B, N) → (B, 1, 1, N): 0 where a turbine stands, −1e9 on padding.
            Some(m) => Some(((m - 1.0)? * 1e9)?.unsqueeze(1)?.unsqueeze(1)?),
            None => None,
        };
        let (pair_bias, pair_hidden, deficits) = match &self.pair_bias {
            Some(p) => {
                let (pairs, deficits) = self.pairs.forward(x, mask)?;
                let (bias, hidden) = p.forward(&pairs)?;
                (Some(bias), Some(hidden), deficits)
            }
            None => (None, None, None),
        };
        let mut h = self.encoder.forward(x)?;
        if let (Some(message), Some(hidden)) = (&self.message, &pair_hidden) {
            h = (h + message.forward(hidden, mask)?)?;
        }
        // The squared-sum deficits (B, N, channels), shared by the prior's map and its power.
        let deficits = deficits
            .map(|d| WakePrior::deficits(&d, mask))
            .transpose()?;
        if let (Some(prior), Some(deficits)) = (&self.wake_prior, &deficits) {
            h = (h + prior.forward(deficits)?)?;
        }
        let mut last = None;
        for (l, block) in self.blocks.iter().enumerate() {
            let bias = match (&pair_bias, &key_mask) {
                (Some(p), Some(m)) => Some(p[l].broadcast_add(m)?),
                (Some(p), None) => Some(p[l].clone()),
                (None, m) => m.clone(),
            };
            let (next, weights) = block.forward(&h, bias.as_ref())?;
            h = next;
            last = Some(weights);
        }
        let mut y = self
            .decoder
            .forward(&self.ln_out.forward(&h)?)?
            .squeeze(D::Minus1)?;
        if let (Some(power), Some(deficits)) = (&self.prior_power, &deficits) {
            // The last channel is the one the thrust's passes read (WakeCone::forward).
            let last = deficits.narrow(2, deficits.dim(2)? - 1, 1)?.squeeze(2)?;
            y = (y + power.forward(x, &last)?)?;
        }
        Ok((y, last))
    }

    pub fn forward(&self, x: &Tensor, mask: Option<&Tensor>) -> Result<Tensor> {
        Ok(self.forward_with_attention(x, mask)?.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A preset's tensor shapes, once the preset has validated.
    fn preset_shapes(name: &str) -> std::collections::HashMap<String, Vec<usize>> {
        let cfg = ModelConfig::preset(name).unwrap();
        assert!(cfg.validate().is_ok(), "{name}");
        let config = crate::surrogate::SurrogateConfig::v80(
            None,
            crate::surrogate::Architecture::Graph(cfg),
        );
        crate::surrogate::expected_shapes(&config).unwrap()
    }

    /// So that `--grow` turns a `cpu` model into a `cpu-deflected` one, and a
    /// `cpu-prior-rotor` one into a `cpu-prior-thrust` one, by a plain copy.
    #[test]
    fn presets_grown_by_a_plain_copy_share_every_tensor() {
        for (from, to) in [
            ("cpu", "cpu-deflected"),
            ("cpu-prior-rotor", "cpu-prior-thrust"),
            ("cpu-prior-thrust", "cpu-prior-power"),
        ] {
            assert_ne!(
                ModelConfig::preset(from).unwrap(),
                ModelConfig::preset(to).unwrap()
            );
            assert_eq!(preset_shapes(from), preset_shapes(to), "{from} -> {to}");
        }
    }

    /// So that `--grow` turns a `cpu-deflected` model into each prior preset: the same
    /// tensors plus the prior's map, from its 2 spreads, the Niayifar channel (3), and
    /// those three rotor-averaged too (6).
    #[test]
    fn prior_presets_add_only_the_prior_map() {
        let deflected = preset_shapes("cpu-deflected");
        for (name, channels) in [
            ("cpu-prior", 2),
            ("cpu-prior-ti", 3),
            ("cpu-prior-rotor", 6),
        ] {
            let mut shapes = preset_shapes(name);
            let map = shapes.remove("wake_prior.weight");
            assert_eq!(map, Some(vec![64, channels]), "{name}");
            assert_eq!(shapes.remove("wake_prior.bias"), Some(vec![64]), "{name}");
            assert_eq!(shapes, deflected, "{name}");
        }
    }

    /// A ct curve out of order, or a thrust prior without the TI channel it reads, is named.
    #[test]
    fn prior_thrust_names_a_bad_curve() {
        let thrust = ModelConfig::preset("cpu-prior-thrust").unwrap();
        let mut bad = thrust.clone();
        let deflection = bad.wake_cone.as_mut().unwrap().deflection.as_mut().unwrap();
        let channel = deflection
            .prior
            .as_mut()
            .unwrap()
            .niayifar
            .as_mut()
            .unwrap();
        channel.thrust.as_mut().unwrap().curve_ws.swap(3, 4);
        assert!(bad.validate().unwrap_err().to_string().contains("curve_ws"));
        // Without its channel the thrust cannot be built: config.json says which is missing.
        let mut json = serde_json::to_value(&thrust).unwrap();
        json["wake_cone"]
            .as_object_mut()
            .unwrap()
            .remove("prior_ti");
        let e = serde_json::from_value::<ModelConfig>(json).unwrap_err();
        assert!(e.to_string().contains("prior_thrust needs prior_ti"), "{e}");
    }
}
