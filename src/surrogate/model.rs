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
//!   With [`Deflection`] the cones follow the key's yawed wake, and with `prior` each
//!   turbine is also given the wake model's own estimate of its deficit ([`WakePrior`]).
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
//! and would silently leave most parameters without a gradient (CANDLE_NOTES.md).

use candle_core::{Module, Result, Tensor, D};
use candle_nn::{Init, Linear, VarBuilder};
use serde::{Deserialize, Serialize};

use crate::wake::RotorAverage;

/// The architecture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// Input features per turbine.
    pub features: usize,
    /// Width of the attention blocks.
    pub hidden: usize,
    pub heads: usize,
    pub blocks: usize,
    /// Width of the encoder and decoder MLPs' hidden layer.
    pub mlp: usize,
    /// Width of each block's feed-forward layer.
    pub ffn: usize,
    pub layer_norm_eps: f64,
    /// Width of the pair MLP's hidden layer; 0: no edge features (the paper's model).
    pub pair_hidden: usize,
    /// Pair offsets are multiplied by this before the pair MLP, so that a rotor diameter is
    /// a step its first layer resolves.
    pub pair_offset_scale: f64,
    /// Engineered pair inputs; `None`: only offsets and the key's features.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wake_cone: Option<WakeCone>,
    /// Add [`Message`]s to the encoding (needs the pair MLP).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub messages: bool,
    /// Average every prediction with that for the farm mirrored in the wind axis, yaws
    /// negated (see [`GraphTransformer::forward_with_attention`]); twice the compute.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub mirror_average: bool,
}

/// Wake-cone pair inputs: for each spread rate k, exp(−½ (dy/σ)²) with σ = 0.25 D + k·dx,
/// where dx > 0 is how far the query stands downwind of the key and dy across (0 when the
/// query is not downwind). 0.25 D is Bastankhah's initial width at the V80's thrust; the
/// learned layers correct for the true spread, and for yaw unless the cones follow the
/// deflected wake ([`Deflection`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WakeCone {
    /// Rotor diameters per unit of the coordinate features (`coordinate_scale` / diameter).
    pub diameters_per_unit: f64,
    pub spreads: Vec<f64>,
    /// Centre the cones on the key's deflected wake instead of its rotor axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deflection: Option<Deflection>,
    /// Give each query the squared-sum deficit of the cones' wakes ([`WakePrior`]); needs
    /// the deflection, whose thrust and yaw scale it uses.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub prior: bool,
    /// Give the prior one more spread: Niayifar's k = 0.38 TI + 0.004 (docs/wake-model.md §4.2),
    /// from the key's TI feature, so that it is the wake simulator's k at every TI rather
    /// than an interpolation between the fixed spreads. Needs `prior`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior_ti: Option<FeatureScale>,
    /// Give every prior channel a second copy, its deficit averaged over PyWake's `gq4x4`
    /// nodes on the query's rotor before the squared sum, as the wake simulator's rotor
    /// average does (docs/wake-model.md §7). In the near wake (2.5–3 D) the rotor-centre deficit
    /// is far deeper than the rotor's mean, and that is where the models erred most. Needs
    /// `prior`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub prior_rotor_average: bool,
    /// Read each key's thrust from the turbine's ct curve at its own wind speed, as the wake
    /// simulator does (docs/wake-model.md §3.2), instead of the deflection's constant. Needs
    /// `prior_ti`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior_thrust: Option<PriorThrust>,
}

/// The prior's thrust from the ct curve. Near rated the V80's ct falls from 0.71 to 0.25
/// between 12 and 15 m/s, while a turbine in a wake sees 9–11 m/s and sheds a wake of 0.8:
/// a constant thrust made the prior too deep there, and the models rated strings near rated
/// too low. A key's wind speed is the free stream's less its own prior deficit, so it is
/// found by passes: each re-reads every key's ct at the speed the last pass gave it, from
/// the Niayifar channel (the rotor-averaged one with `prior_rotor_average`). Pass p is exact
/// for the first p + 1 turbines along a string, as the wake simulator's own sweep is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PriorThrust {
    /// How the ws feature was normalised.
    pub ws: FeatureScale,
    /// The curve's wind speeds (m/s, ascending) and ct, interpolated linearly and clamped
    /// at both ends (the turbine's own tables, which `SurrogateConfig::load` checks).
    pub curve_ws: Vec<f64>,
    pub curve_ct: Vec<f64>,
    /// Passes after the first, which reads every key's ct at the free stream.
    pub passes: usize,
    /// The turbine's power at `curve_ws` (W). Given, the model's output is the prior's own
    /// power plus the decoder's correction ([`PriorPower`]): the decoder
    /// then learns only where the prior errs (its passes, its closed-form deflection),
    /// instead of re-deriving the power curve's steep knee from the deficit, which is
    /// where the models without it erred most (strings near rated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve_power: Option<Vec<f64>>,
}

impl PriorThrust {
    /// The turbine's ct curve at these passes, for a ws feature normalised as `ws`.
    pub fn new(turbine: &crate::farm::turbine::Turbine, ws: FeatureScale, passes: usize) -> Self {
        PriorThrust {
            ws,
            curve_ws: turbine.ws.clone(),
            curve_ct: turbine.ct.clone(),
            passes,
            curve_power: None,
        }
    }

    /// Wind speeds (m/s; any shape) → the curve's ct there.
    fn ct(&self, ws: &Tensor) -> Result<Tensor> {
        interp(ws, &self.curve_ws, &self.curve_ct)
    }

    fn validate(&self) -> std::result::Result<(), String> {
        if let Some(power) = &self.curve_power {
            if power.len() != self.curve_ws.len() || power.iter().any(|p| !p.is_finite()) {
                return Err(format!(
                    "wake_cone.prior_thrust: curve_power has {} finite points, curve_ws {}",
                    power.len(),
                    self.curve_ws.len()
                ));
            }
        }
        let (xs, ys) = (&self.curve_ws, &self.curve_ct);
        let ascending = xs.windows(2).all(|w| w[0] < w[1]);
        if xs.len() < 2 || xs.len() != ys.len() || !ascending || xs.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "wake_cone.prior_thrust: curve_ws ({} points) must ascend, finite, with one ct \
                 each ({} given), two points or more",
                xs.len(),
                ys.len()
            ));
        }
        if let Some(ct) = ys.iter().find(|c| !(0.0..=1.0).contains(*c)) {
            return Err(format!("wake_cone.prior_thrust: ct {ct} must be in 0..1"));
        }
        if !(self.ws.mean.is_finite() && self.ws.scale.is_finite() && self.ws.scale > 0.0) {
            return Err(format!(
                "wake_cone.prior_thrust: ws mean {} and scale {} must be finite, scale > 0",
                self.ws.mean, self.ws.scale
            ));
        }
        Ok(())
    }
}

/// The prior's own power ([`PriorThrust::curve_power`]), as the wake simulator computes
/// power from the same deficit (docs/wake-model.md §3.2).
#[derive(Debug, Clone)]
struct PriorPower {
    ws: FeatureScale,
    curve_ws: Vec<f64>,
    /// The power curve in units of its highest point, so that f32 keeps the hinges' sums
    /// exact.
    curve_power: Vec<f64>,
    /// The yaw feature's scale.
    degrees_per_unit: f64,
}

impl PriorPower {
    /// From a config whose prior has `curve_power`; `None` otherwise.
    fn new(cfg: &ModelConfig) -> Option<Self> {
        let cone = cfg.wake_cone.as_ref()?;
        let thrust = cone.prior_thrust.as_ref()?;
        let power = thrust.curve_power.as_ref()?;
        let top = power.iter().fold(f64::MIN_POSITIVE, |a, p| a.max(*p));
        Some(PriorPower {
            ws: thrust.ws,
            curve_ws: thrust.curve_ws.clone(),
            curve_power: power.iter().map(|p| p / top).collect(),
            // Validate: prior_thrust needs the prior, which needs the deflection.
            degrees_per_unit: cone.deflection.as_ref()?.degrees_per_unit,
        })
    }

    /// The features x (B, N, F) and each turbine's rotor-averaged Niayifar deficit (B, N)
    /// → its power as a fraction of the free stream's (B, N): P(ws (1 − d) cos γ) / P(ws).
    fn forward(&self, x: &Tensor, deficit: &Tensor) -> Result<Tensor> {
        let yaw = x.narrow(2, 2, 1)?.squeeze(2)?;
        let cos_yaw = (yaw * self.degrees_per_unit.to_radians())?.cos()?;
        let ws = ((x.narrow(2, 3, 1)?.squeeze(2)? * self.ws.scale)? + self.ws.mean)?;
        let speed = ws.mul(&(deficit.neg()? + 1.0)?)?.mul(&cos_yaw)?;
        let (xs, ys) = (&self.curve_ws, &self.curve_power);
        // The free stream's power is > 0 above cut-in, and every dataset is well above it.
        let reference = interp(&ws, xs, ys)?.maximum(1e-6)?;
        interp(&speed, xs, ys)?.div(&reference)
    }
}

/// Values t (any shape) → the curve (xs ascending, ys) at t, as `numpy.interp`: a sum of
/// one hinge per point, so a few elementwise ops on the tensor.
fn interp(t: &Tensor, xs: &[f64], ys: &[f64]) -> Result<Tensor> {
    let mut y = (t.zeros_like()? + ys[0])?;
    let mut slope_before = 0.0;
    for k in 0..xs.len() {
        let slope = match k + 1 < xs.len() {
            true => (ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k]),
            false => 0.0, // clamped after the last point
        };
        if slope != slope_before {
            y = (y + ((t - xs[k])?.relu()? * (slope - slope_before))?)?;
        }
        slope_before = slope;
    }
    Ok(y)
}

/// How a feature was normalised: value = mean + scale · feature (restating the
/// [`Normalisation`](super::Normalisation), which `SurrogateConfig::load` checks).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureScale {
    pub mean: f64,
    pub scale: f64,
}

/// Jiménez's deflection (docs/wake-model.md §5) at a nominal thrust, in closed form: with the
/// skew angle's decay α0 / (1 + β x)² integrated without the tan, the wake centre stands
/// δ = α0 · x / (1 + β x) across from the rotor axis (x and δ in D, β = 0.1), with
/// α0 = ½ ct cos⁴γ sin γ (ct reduced by cos²γ) on the side away from positive yaw. At the
/// V80's 25° and 10 D that is within 0.3 % of the trapezoid of tan. Zero yaw gives the
/// undeflected cones exactly, so a model trained without this computes the same at zero yaw.
/// Steering is what an optimiser exploits, and the undeflected cones tell the model the
/// opposite of the truth there: that a steered wake still hits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Deflection {
    /// The thrust coefficient of an unyawed rotor, e.g. 0.8, the V80's below rated: the
    /// learned layers see ws and correct for the rest.
    pub thrust: f64,
    /// Degrees of yaw per unit of the yaw feature (`yaw_scale`).
    pub degrees_per_unit: f64,
}

/// Jiménez's β (docs/wake-model.md §5).
const JIMENEZ_BETA: f64 = 0.1;

impl Deflection {
    /// key yaw feature (B, N, N, 1) → the yaw in radians (B, N, N, 1).
    fn gamma(&self, yaw: &Tensor) -> Result<Tensor> {
        yaw * self.degrees_per_unit.to_radians()
    }

    /// The yaw γ (B, N, N, 1), dx ≥ 0 in D (B, N, N, 1) → the wake centre's crosswind
    /// offset in D (B, N, N, 1).
    fn centre(&self, gamma: &Tensor, dx: &Tensor) -> Result<Tensor> {
        jimenez_centre(gamma, dx, &(gamma.ones_like()? * self.thrust)?)
    }
}

/// [`Deflection::centre`] at each key's own unyawed thrust (broadcast to γ's shape).
fn jimenez_centre(gamma: &Tensor, dx: &Tensor, thrust: &Tensor) -> Result<Tensor> {
    let cos2 = gamma.cos()?.sqr()?;
    let alpha0 = ((cos2.sqr()? * gamma.sin()?)? * 0.5)?.broadcast_mul(thrust)?;
    let decay = ((dx * JIMENEZ_BETA)? + 1.0)?;
    // Positive yaw moves the wake to −crosswind (§5).
    alpha0.mul(dx)?.div(&decay)? * -1.0
}

/// The yawed rotor's thrust and Bastankhah's initial width for it (docs/wake-model.md §4.1).
struct YawedThrust {
    /// ct cos²γ (B, N, N, 1).
    ct: Tensor,
    /// ε = 0.2 √β in D, β from ct clipped at 0.899 (B, N, N, 1).
    epsilon: Tensor,
}

impl YawedThrust {
    /// The unyawed thrust (broadcast to γ's shape) and the yaw γ (B, N, N, 1).
    fn new(thrust: &Tensor, gamma: &Tensor) -> Result<Self> {
        let ct = gamma.cos()?.sqr()?.broadcast_mul(thrust)?;
        let root = (ct.minimum(crate::wake::CT_LIMIT_BETA)?.neg()? + 1.0)?.sqrt()?;
        let beta = (((&root + 1.0)? / &root)? * 0.5)?;
        Ok(YawedThrust {
            epsilon: (beta.sqrt()? * 0.2)?,
            ct,
        })
    }

    /// The wake's deficit as a fraction of the free stream, from its growth k·dx (D), the
    /// squared distances from the wake's centre to the query's rotor nodes cw² (D²; B, N, N,
    /// nodes), the nodes' weights (nodes) and the downwind mask:
    /// min(1, 2a(X)) Σ_p w_p exp(−½ cw_p²/σ²), σ = ε + k dx, X = ct / (8 σ²), a Madsen's
    /// polynomial. With k Niayifar's and a constant thrust, the wake simulator's with the
    /// same rotor average.
    fn deficit(
        &self,
        growth: &Tensor,
        cw2: &Tensor,
        weights: &Tensor,
        downwind: &Tensor,
    ) -> Result<Tensor> {
        let [c1, c2, c3] = crate::wake::MADSEN_A;
        let sigma2 = (growth + &self.epsilon)?.sqr()?;
        let x = (&self.ct / (&sigma2 * 8.0)?)?;
        let a = ((((&x * c3)? + c2)?.mul(&x)? + c1)?.mul(&x))?;
        let centre_line = (a * 2.0)?.minimum(1.0)?;
        let profile = (cw2.broadcast_div(&sigma2)? * -0.5)?
            .exp()?
            .broadcast_mul(weights)?
            .sum_keepdim(3)?;
        centre_line.mul(&profile)?.mul(downwind)
    }
}

/// The crosswind offset from the wake's centre (D; B, N, N, 1) → the squared distances from
/// it to each of the rotor average's nodes on the query's rotor (D²; B, N, N, nodes), and the
/// nodes' weights (nodes). The wakes and rotors share a hub height, so a node's vertical
/// offset is its own.
fn rotor_nodes(cross: &Tensor, average: RotorAverage) -> Result<(Tensor, Tensor)> {
    let nodes = average.nodes();
    let radius = 0.5; // in D
    let node = |f: fn(&(f64, f64, f64)) -> f64| {
        let v: Vec<f32> = nodes.iter().map(|n| f(n) as f32).collect();
        Tensor::from_vec(v, nodes.len(), cross.device())?.to_dtype(cross.dtype())
    };
    let across = (node(|n| n.0)? * radius)?;
    let up2 = (node(|n| n.1)? * radius)?.sqr()?;
    let cw2 = cross.broadcast_add(&across)?.sqr()?.broadcast_add(&up2)?;
    Ok((cw2, node(|n| n.2)?))
}

impl WakeCone {
    /// The prior's channels: one per spread, and Niayifar's with `prior_ti`, at the rotor
    /// centre; with `prior_rotor_average` the same again, rotor-averaged.
    pub fn prior_channels(&self) -> usize {
        let at_one_point = self.spreads.len() + usize::from(self.prior_ti.is_some());
        at_one_point * (1 + usize::from(self.prior_rotor_average))
    }

    /// offset (B, N, N, 2), coordinate units, (downwind, crosswind), the key's features
    /// after its coordinates (B, N, N, F − 2: yaw, ws, TI) and the key mask (B, N) → the
    /// cones (B, N, N, spreads) and, with `prior`, each channel's wake deficit (B, N, N,
    /// prior channels).
    fn forward(
        &self,
        offset: &Tensor,
        key: &Tensor,
        mask: Option<&Tensor>,
    ) -> Result<(Tensor, Option<Tensor>)> {
        let key_yaw = key.narrow(3, 0, 1)?;
        let d = (offset * self.diameters_per_unit)?;
        let dx = d.narrow(3, 0, 1)?;
        let downwind = dx.gt(0.0)?.to_dtype(dx.dtype())?;
        let dx = dx.relu()?;
        let dy = d.narrow(3, 1, 1)?;
        // The deflection and the key's yaw in radians.
        let deflected = match &self.deflection {
            Some(deflection) => Some((deflection, deflection.gamma(&key_yaw)?)),
            None => None,
        };
        let cross = match &deflected {
            Some((deflection, gamma)) => (&dy - deflection.centre(gamma, &dx)?)?,
            None => dy.clone(),
        };
        let dy2 = cross.sqr()?;
        // Each spread's growth k·dx, shared by its cone and its prior channel.
        let mut growths = self
            .spreads
            .iter()
            .map(|k| &dx * *k)
            .collect::<Result<Vec<_>>>()?;
        let cones = growths
            .iter()
            .map(|growth| {
                let sigma2 = (growth + 0.25)?.sqr()?;
                (dy2.div(&sigma2)? * -0.5)?.exp()?.mul(&downwind)
            })
            .collect::<Result<Vec<_>>>()?;
        // The prior needs the deflection (validate), for its thrust.
        let deficits = match &deflected {
            Some((deflection, gamma)) if self.prior => {
                if let Some(ti) = &self.prior_ti {
                    // Validate: features ≥ 5, so the key's TI is its third after the coordinates.
                    let [a1, a2] = crate::wake::NIAYIFAR_K;
                    let ti = ((key.narrow(3, 2, 1)? * ti.scale)? + ti.mean)?;
                    growths.push(((ti * a1)? + a2)?.mul(&dx)?);
                }
                let mut averages = vec![RotorAverage::Centre];
                if self.prior_rotor_average {
                    averages.push(RotorAverage::Gq4x4);
                }
                let deficits_at = |thrust: &YawedThrust, cross: &Tensor, average, growth| {
                    let (cw2, weights) = rotor_nodes(cross, average)?;
                    thrust.deficit(growth, &cw2, &weights, &downwind)
                };
                let (thrust, cross) = match &self.prior_thrust {
                    None => (
                        YawedThrust::new(&(gamma.ones_like()? * deflection.thrust)?, gamma)?,
                        cross,
                    ),
                    Some(curve) => {
                        // Validate: prior_ti, so the Niayifar channel is the last growth.
                        let (average, growth) =
                            (averages[averages.len() - 1], &growths[growths.len() - 1]);
                        // Each key's free stream and yaw (B, 1, N, 1): rows are alike.
                        let ws = ((key.narrow(1, 0, 1)?.narrow(3, 1, 1)? * curve.ws.scale)?
                            + curve.ws.mean)?;
                        let cos_yaw = gamma.narrow(1, 0, 1)?.cos()?;
                        let mut speed = ws.clone();
                        for _ in 0..curve.passes {
                            let thrust = curve.ct(&(&speed * &cos_yaw)?)?;
                            let cross = (&dy - jimenez_centre(gamma, &dx, &thrust)?)?;
                            let pairs = deficits_at(
                                &YawedThrust::new(&thrust, gamma)?,
                                &cross,
                                average,
                                growth,
                            )?;
                            // (B, N, 1), squared-sum over keys → each turbine as a key (B, 1, N, 1)
                            let deficit = WakePrior::deficits(&pairs, mask)?;
                            speed = ws.mul(&(deficit.neg()? + 1.0)?.unsqueeze(1)?)?;
                        }
                        let thrust = curve.ct(&(&speed * &cos_yaw)?)?;
                        let cross = (&dy - jimenez_centre(gamma, &dx, &thrust)?)?;
                        (YawedThrust::new(&thrust, gamma)?, cross)
                    }
                };
                let mut deficits = Vec::new();
                for average in averages {
                    for growth in &growths {
                        deficits.push(deficits_at(&thrust, &cross, average, growth)?);
                    }
                }
                Some(Tensor::cat(&deficits, 3)?)
            }
            _ => None,
        };
        Ok((Tensor::cat(&cones, 3)?, deficits))
    }
}

/// Passes of `cpu-prior-thrust`'s prior: the first four turbines of a string exactly.
const PRIOR_THRUST_PASSES: usize = 3;

/// Passes of `cpu-prior-power`'s prior: its power is the output's bulk, and near rated the
/// deep turbines of a long string need more than three to settle (see the README).
const PRIOR_POWER_PASSES: usize = 8;

/// The V80's ct curve for a ws feature normalised as Normalisation::v80 does.
fn v80_thrust(passes: usize) -> PriorThrust {
    let ws = FeatureScale {
        mean: 11.5,
        scale: 3.5,
    };
    PriorThrust::new(&crate::farm::turbine::Turbine::v80(), ws, passes)
}

impl ModelConfig {
    /// The named presets: the paper's two sizes, and one that trains on a 2-core CPU.
    pub fn preset(name: &str) -> Option<Self> {
        let paper = |blocks| ModelConfig {
            features: 5,
            hidden: 512, // 4 heads of 128
            heads: 4,
            blocks,
            mlp: 512,
            ffn: 2048,
            layer_norm_eps: 1e-5,
            pair_hidden: 0,
            pair_offset_scale: 1.0,
            wake_cone: None,
            messages: false,
            mirror_average: false,
        };
        // Another preset with its wake cones changed.
        let with_cone = |base: &str, change: fn(&mut WakeCone)| {
            let mut cfg = Self::preset(base)?;
            change(cfg.wake_cone.as_mut()?);
            Some(cfg)
        };
        Some(match name {
            "paper-small" => paper(5),
            "paper-final" => paper(8),
            "cpu" => ModelConfig {
                features: 5,
                hidden: 64,
                heads: 4,
                blocks: 4,
                mlp: 128,
                ffn: 256,
                layer_norm_eps: 1e-5,
                pair_hidden: 32,
                // Features are in units of 20 D (Normalisation::v80): pairs in units of 4 D.
                pair_offset_scale: 5.0,
                // Niayifar's k = 0.38 TI + 0.004 spans 0.023–0.061 over TI 0.05–0.15.
                wake_cone: Some(WakeCone {
                    diameters_per_unit: 20.0,
                    spreads: vec![0.025, 0.06],
                    deflection: None,
                    prior: false,
                    prior_ti: None,
                    prior_rotor_average: false,
                    prior_thrust: None,
                }),
                messages: true,
                mirror_average: false,
            },
            // `cpu` with its cones on the deflected wakes: the same tensors, so a `cpu` model
            // grows into it by a plain copy.
            "cpu-deflected" => with_cone("cpu", |cone| {
                cone.deflection = Some(Deflection {
                    // The V80's thrust below rated (0.79–0.82 over 4–10 m/s).
                    thrust: 0.8,
                    // Normalisation::v80's yaw_scale.
                    degrees_per_unit: 30.0,
                })
            })?,
            // `cpu-deflected` with the wake prior: one tensor more, which starts at zero, so
            // a `cpu-deflected` model grows into it computing what it did.
            "cpu-prior" => with_cone("cpu-deflected", |cone| cone.prior = true)?,
            // `cpu-prior` with the prior's Niayifar channel: one weight column more, which
            // starts at zero. TI as Normalisation::v80 scales it.
            "cpu-prior-ti" => with_cone("cpu-prior", |cone| {
                cone.prior_ti = Some(FeatureScale {
                    mean: 0.1,
                    scale: 0.05,
                })
            })?,
            // `cpu-prior-ti` with rotor-averaged copies of the prior's channels: three weight
            // columns more, which start at zero.
            "cpu-prior-rotor" => with_cone("cpu-prior-ti", |cone| cone.prior_rotor_average = true)?,
            // `cpu-prior-rotor` with the prior's thrust read from the V80's ct curve: the same
            // tensors, so a `cpu-prior-rotor` model grows into it by a plain copy.
            "cpu-prior-thrust" => with_cone("cpu-prior-rotor", |cone| {
                cone.prior_thrust = Some(v80_thrust(PRIOR_THRUST_PASSES))
            })?,
            // `cpu-prior-thrust` with its output the prior's own power plus the decoder's:
            // the same tensors, so a `cpu-prior-thrust` model grows into it by a plain copy,
            // but for the decoder's output layer, which starts at zero (train::train).
            "cpu-prior-power" => with_cone("cpu-prior-thrust", |cone| {
                let thrust = cone.prior_thrust.as_mut().expect("cpu-prior-thrust's");
                thrust.curve_power = Some(crate::farm::turbine::Turbine::v80().power);
                thrust.passes = PRIOR_POWER_PASSES;
            })?,
            "tiny" => ModelConfig {
                features: 5,
                hidden: 16,
                heads: 2,
                blocks: 1,
                mlp: 16,
                ffn: 32,
                layer_norm_eps: 1e-5,
                pair_hidden: 8,
                pair_offset_scale: 5.0,
                wake_cone: Some(WakeCone {
                    diameters_per_unit: 20.0,
                    spreads: vec![0.04],
                    deflection: Some(Deflection {
                        thrust: 0.8,
                        degrees_per_unit: 30.0,
                    }),
                    prior: true,
                    prior_ti: Some(FeatureScale {
                        mean: 0.1,
                        scale: 0.05,
                    }),
                    prior_rotor_average: true,
                    prior_thrust: Some(v80_thrust(1)),
                }),
                messages: true,
                mirror_average: false,
            },
            _ => return None,
        })
    }

    /// Inputs per ordered pair: the 2 offsets, the key's features after its coordinates,
    /// the wake cones.
    pub fn pair_inputs(&self) -> usize {
        self.features + self.wake_cone.as_ref().map_or(0, |c| c.spreads.len())
    }

    pub const PRESETS: [&'static str; 10] = [
        "paper-small",
        "paper-final",
        "cpu",
        "cpu-deflected",
        "cpu-prior",
        "cpu-prior-ti",
        "cpu-prior-rotor",
        "cpu-prior-thrust",
        "cpu-prior-power",
        "tiny",
    ];

    /// Whether the output adds the prior's own power (`prior_thrust.curve_power`).
    pub fn adds_prior_power(&self) -> bool {
        let thrust = self
            .wake_cone
            .as_ref()
            .and_then(|c| c.prior_thrust.as_ref());
        thrust.is_some_and(|t| t.curve_power.is_some())
    }

    pub fn validate(&self) -> std::result::Result<(), String> {
        if self.features == 0
            || self.hidden == 0
            || self.heads == 0
            || self.mlp == 0
            || self.ffn == 0
        {
            return Err("every width must be > 0".into());
        }
        if self.features < 3 {
            return Err(format!(
                "features {} < 3: the model reads coordinates and yaw from the first three",
                self.features
            ));
        }
        if !(self.pair_offset_scale.is_finite() && self.pair_offset_scale > 0.0) {
            return Err(format!(
                "pair_offset_scale {} must be > 0",
                self.pair_offset_scale
            ));
        }
        if let Some(cone) = &self.wake_cone {
            if !(cone.diameters_per_unit.is_finite() && cone.diameters_per_unit > 0.0) {
                return Err(format!(
                    "wake_cone.diameters_per_unit {} must be > 0",
                    cone.diameters_per_unit
                ));
            }
            if cone.spreads.is_empty() || cone.spreads.iter().any(|k| !(k.is_finite() && *k >= 0.0))
            {
                return Err(format!(
                    "wake_cone.spreads {:?} must be one or more rates ≥ 0",
                    cone.spreads
                ));
            }
            if let Some(d) = &cone.deflection {
                let valid = (0.0..=1.0).contains(&d.thrust)
                    && d.degrees_per_unit.is_finite()
                    && d.degrees_per_unit > 0.0;
                if !valid {
                    return Err(format!(
                        "wake_cone.deflection: thrust {} must be in 0..1 and degrees_per_unit {} > 0",
                        d.thrust, d.degrees_per_unit
                    ));
                }
            }
            if cone.prior && cone.deflection.is_none() {
                return Err("wake_cone.prior needs wake_cone.deflection (its thrust)".into());
            }
            if cone.prior_rotor_average && !cone.prior {
                return Err("wake_cone.prior_rotor_average needs the prior".into());
            }
            if let Some(thrust) = &cone.prior_thrust {
                if cone.prior_ti.is_none() {
                    return Err(
                        "wake_cone.prior_thrust needs prior_ti (its Niayifar channel)".into(),
                    );
                }
                thrust.validate()?;
            }
            if let Some(ti) = &cone.prior_ti {
                if !cone.prior || self.features < 5 {
                    return Err("wake_cone.prior_ti needs the prior and the TI feature (5)".into());
                }
                if !(ti.mean.is_finite() && ti.scale.is_finite() && ti.scale > 0.0) {
                    return Err(format!(
                        "wake_cone.prior_ti: mean {} and scale {} must be finite, scale > 0",
                        ti.mean, ti.scale
                    ));
                }
            }
        }
        if self.pair_hidden == 0 && (self.wake_cone.is_some() || self.messages) {
            return Err("wake_cone and messages need the pair MLP (pair_hidden > 0)".into());
        }
        if !self.hidden.is_multiple_of(self.heads) {
            return Err(format!(
                "hidden {} is not a multiple of heads {}",
                self.hidden, self.heads
            ));
        }
        Ok(())
    }
}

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

/// Linear → GELU → Linear.
#[derive(Debug, Clone)]
pub struct Mlp {
    fc1: Linear,
    fc2: Linear,
}

impl Mlp {
    pub fn load(vb: VarBuilder, input: usize, hidden: usize, output: usize) -> Result<Self> {
        Ok(Mlp {
            fc1: candle_nn::linear(input, hidden, vb.pp("fc1"))?,
            fc2: candle_nn::linear(hidden, output, vb.pp("fc2"))?,
        })
    }

    /// As [`Mlp::load`], with no bias on the output layer.
    pub fn load_without_output_bias(
        vb: VarBuilder,
        input: usize,
        hidden: usize,
        output: usize,
    ) -> Result<Self> {
        Ok(Mlp {
            fc1: candle_nn::linear(input, hidden, vb.pp("fc1"))?,
            fc2: candle_nn::linear_no_bias(hidden, output, vb.pp("fc2"))?,
        })
    }

    /// (.., input) → (.., output)
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        Ok(self.forward_with_hidden(x)?.0)
    }

    /// (.., input) → (.., output) and the hidden layer after its GELU (.., hidden).
    pub fn forward_with_hidden(&self, x: &Tensor) -> Result<(Tensor, Tensor)> {
        let hidden = self.fc1.forward(x)?.gelu_erf()?;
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
            mlp: Mlp::load_without_output_bias(
                vb,
                cfg.pair_inputs(),
                cfg.pair_hidden,
                cfg.heads * cfg.blocks,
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
            wake_prior: match cfg.wake_cone.as_ref().is_some_and(|c| c.prior) {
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
    use candle_core::Device;

    /// docs/wake-model.md §10's Jiménez δ for yaw 25° and ct 0.662139 (the V80's, reduced by
    /// cos²γ), at 1, 3, 5, 7 and 10 D: the closed form is within 0.5 % of PyWake's trapezoid.
    #[test]
    fn deflected_centre_follows_jimenez() -> Result<()> {
        let ct = 0.662139 / 25f64.to_radians().cos().powi(2);
        let deflection = Deflection {
            thrust: ct,
            degrees_per_unit: 30.0,
        };
        let dx = [1.0, 3.0, 5.0, 7.0, 10.0];
        let pywake_m = [8.3894, 21.2810, 30.7311, 37.9596, 46.0970];
        let dev = Device::Cpu;
        let dx_t = Tensor::new(&dx.map(|v| v as f32), &dev)?.reshape((1, 1, 5, 1))?;
        let yaw = Tensor::full(25.0f32 / 30.0, (1, 1, 5, 1), &dev)?;
        let centre = deflection
            .centre(&deflection.gamma(&yaw)?, &dx_t)?
            .flatten_all()?
            .to_vec1::<f32>()?;
        for (c, want) in centre.iter().zip(pywake_m) {
            // Positive yaw: the wake moves to −crosswind.
            let got = -(*c as f64) * 80.0;
            assert!((got / want - 1.0).abs() < 5e-3, "{got} m against {want} m");
        }
        let unyawed = deflection.centre(&yaw.zeros_like()?, &dx_t)?;
        assert_eq!(unyawed.abs()?.max_all()?.to_scalar::<f32>()?, 0.0);
        Ok(())
    }

    /// The prior's ct curve reads the V80's tables as the wake simulator does, inside them
    /// and clamped outside.
    #[test]
    fn prior_thrust_reads_the_ct_curve_like_the_turbine() -> Result<()> {
        let v80 = crate::farm::turbine::Turbine::v80();
        let curve = v80_thrust(0);
        let ws: Vec<f32> = (0..600).map(|i| i as f32 * 0.05).collect();
        let t = Tensor::new(ws.as_slice(), &Device::Cpu)?;
        let ct = curve.ct(&t)?.to_vec1::<f32>()?;
        for (u, got) in ws.iter().zip(ct) {
            let want = crate::farm::turbine::interp(*u as f64, &v80.ws, &v80.ct);
            assert!(
                (got as f64 - want).abs() < 1e-5,
                "{u} m/s: {got} against {want}"
            );
        }
        Ok(())
    }

    /// A preset's tensor shapes, once the preset has validated.
    fn preset_shapes(name: &str) -> std::collections::HashMap<String, Vec<usize>> {
        let cfg = ModelConfig::preset(name).unwrap();
        assert!(cfg.validate().is_ok(), "{name}");
        crate::surrogate::expected_shapes(&cfg).unwrap()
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
            assert_ne!(ModelConfig::preset(from), ModelConfig::preset(to));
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
        let cone = bad.wake_cone.as_mut().unwrap();
        cone.prior_thrust.as_mut().unwrap().curve_ws.swap(3, 4);
        assert!(bad.validate().unwrap_err().contains("curve_ws"));
        let mut bad = thrust;
        bad.wake_cone.as_mut().unwrap().prior_ti = None;
        assert!(bad
            .validate()
            .unwrap_err()
            .contains("prior_thrust needs prior_ti"));
    }
}
