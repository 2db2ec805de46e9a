//! The architecture as data: [`ModelConfig`], its optional parts as types, and the named
//! presets in one table.
//!
//! The wake cones' options form a chain: the prior needs the deflection (its thrust), the
//! prior's Niayifar channel needs the prior, the thrust from the ct curve needs that channel,
//! and the prior's own power needs that thrust. Each is therefore an optional field of the
//! one it needs ([`Deflection::prior`], [`Prior::niayifar`], [`NiayifarChannel::thrust`],
//! [`PriorThrust::curve_power`]), so no combination that cannot run can be built. On disk
//! (`config.json`) the cone keeps its flat form, read and written through [`WakeConeFile`].

use serde::{Deserialize, Serialize};

use crate::farm::turbine::Turbine;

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
    /// Add messages (the pair MLP's hidden layer summed over the keys) to the encoding
    /// (needs the pair MLP).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub messages: bool,
    /// Average every prediction with that for the farm mirrored in the wind axis, yaws
    /// negated; twice the compute.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub mirror_average: bool,
}

/// Wake-cone pair inputs: for each spread rate k, exp(−½ (dy/σ)²) with σ = 0.25 D + k·dx,
/// where dx > 0 is how far the query stands downwind of the key and dy across (0 when the
/// query is not downwind). 0.25 D is Bastankhah's initial width at the V80's thrust; the
/// learned layers correct for the true spread, and for yaw unless the cones follow the
/// deflected wake ([`Deflection`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "WakeConeFile", into = "WakeConeFile")]
pub struct WakeCone {
    /// Rotor diameters per unit of the coordinate features (`coordinate_scale` / diameter).
    pub diameters_per_unit: f64,
    pub spreads: Vec<f64>,
    /// Centre the cones on the key's deflected wake instead of its rotor axis.
    pub deflection: Option<Deflection>,
}

/// Jiménez's deflection (docs/wake-model.md §5) at a nominal thrust, in closed form: with the
/// skew angle's decay α0 / (1 + β x)² integrated without the tan, the wake centre stands
/// δ = α0 · x / (1 + β x) across from the rotor axis (x and δ in D, β = 0.1), with
/// α0 = ½ ct cos⁴γ sin γ (ct reduced by cos²γ) on the side away from positive yaw. At the
/// V80's 25° and 10 D that is within 0.3 % of the trapezoid of tan. Zero yaw gives the
/// undeflected cones exactly, so a model trained without this computes the same at zero yaw.
/// Steering is what an optimiser exploits, and the undeflected cones tell the model the
/// opposite of the truth there: that a steered wake still hits.
#[derive(Debug, Clone, PartialEq)]
pub struct Deflection {
    /// The thrust coefficient of an unyawed rotor, e.g. 0.8, the V80's below rated: the
    /// learned layers see ws and correct for the rest.
    pub thrust: f64,
    /// Degrees of yaw per unit of the yaw feature (`yaw_scale`).
    pub degrees_per_unit: f64,
    /// The wake prior, on this deflection's thrust and yaw scale.
    pub prior: Option<Prior>,
}

/// The wake prior: each query gets the squared-sum deficit of the cones' wakes, one channel
/// per spread (`model::WakePrior`).
#[derive(Debug, Clone, PartialEq)]
pub struct Prior {
    /// Give every channel a second copy, its deficit averaged over PyWake's `gq4x4` nodes on
    /// the query's rotor before the squared sum, as the wake simulator's rotor average does
    /// (docs/wake-model.md §7). In the near wake (2.5–3 D) the rotor-centre deficit is far
    /// deeper than the rotor's mean, and that is where the models erred most.
    pub rotor_average: bool,
    /// One channel more, at Niayifar's spread for the key's TI.
    pub niayifar: Option<NiayifarChannel>,
}

/// The prior's channel at Niayifar's k = 0.38 TI + 0.004 (docs/wake-model.md §4.2), from the
/// key's TI feature, so that it is the wake simulator's k at every TI rather than an
/// interpolation between the fixed spreads. Needs the TI feature (features ≥ 5).
#[derive(Debug, Clone, PartialEq)]
pub struct NiayifarChannel {
    /// How the TI feature was normalised.
    pub ti: FeatureScale,
    /// Read each key's thrust from the ct curve, as the wake simulator does.
    pub thrust: Option<PriorThrust>,
}

/// The prior's thrust from the ct curve (docs/wake-model.md §3.2), instead of the
/// deflection's constant. Near rated the V80's ct falls from 0.71 to 0.25 between 12 and
/// 15 m/s, while a turbine in a wake sees 9–11 m/s and sheds a wake of 0.8: a constant thrust
/// made the prior too deep there. A key's wind speed is the free stream's less its own prior
/// deficit, so it is found by passes: each re-reads every key's ct at the speed the last pass
/// gave it, from the Niayifar channel (the rotor-averaged one with [`Prior::rotor_average`]).
/// Pass p is exact for the first p + 1 turbines along a string, as the wake simulator's own
/// sweep is.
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
    /// power plus the decoder's correction: the decoder then learns only where the prior
    /// errs (its passes, its closed-form deflection), instead of re-deriving the power
    /// curve's steep knee from the deficit, where the models without it erred most.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve_power: Option<Vec<f64>>,
}

/// How a feature was normalised: value = mean + scale · feature (restating the
/// [`Normalisation`](super::Normalisation), which `SurrogateConfig::load` checks).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureScale {
    pub mean: f64,
    pub scale: f64,
}

/// A wake cone as `config.json` holds it: flat, each option a field.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WakeConeFile {
    diameters_per_unit: f64,
    spreads: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    deflection: Option<DeflectionFile>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    prior: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    prior_ti: Option<FeatureScale>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    prior_rotor_average: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    prior_thrust: Option<PriorThrust>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DeflectionFile {
    thrust: f64,
    degrees_per_unit: f64,
}

impl TryFrom<WakeConeFile> for WakeCone {
    type Error = String;

    fn try_from(f: WakeConeFile) -> Result<Self, String> {
        let needs = |what: &str, need: &str| Err(format!("wake_cone.{what} needs {need}"));
        let niayifar = match (f.prior_ti, f.prior_thrust) {
            (Some(ti), thrust) => Some(NiayifarChannel { ti, thrust }),
            (None, Some(_)) => return needs("prior_thrust", "prior_ti (its Niayifar channel)"),
            (None, None) => None,
        };
        let prior = match (f.prior, niayifar) {
            (true, niayifar) => Some(Prior {
                rotor_average: f.prior_rotor_average,
                niayifar,
            }),
            (false, _) if f.prior_rotor_average => {
                return needs("prior_rotor_average", "the prior")
            }
            (false, Some(_)) => return needs("prior_ti", "the prior"),
            (false, None) => None,
        };
        let deflection = match (f.deflection, prior) {
            (Some(d), prior) => Some(Deflection {
                thrust: d.thrust,
                degrees_per_unit: d.degrees_per_unit,
                prior,
            }),
            (None, Some(_)) => return needs("prior", "wake_cone.deflection (its thrust)"),
            (None, None) => None,
        };
        Ok(WakeCone {
            diameters_per_unit: f.diameters_per_unit,
            spreads: f.spreads,
            deflection,
        })
    }
}

impl From<WakeCone> for WakeConeFile {
    fn from(c: WakeCone) -> Self {
        let prior = c.deflection.as_ref().and_then(|d| d.prior.clone());
        let niayifar = prior.as_ref().and_then(|p| p.niayifar.clone());
        WakeConeFile {
            diameters_per_unit: c.diameters_per_unit,
            spreads: c.spreads,
            deflection: c.deflection.as_ref().map(|d| DeflectionFile {
                thrust: d.thrust,
                degrees_per_unit: d.degrees_per_unit,
            }),
            prior: prior.is_some(),
            prior_ti: niayifar.as_ref().map(|n| n.ti),
            prior_rotor_average: prior.is_some_and(|p| p.rotor_average),
            prior_thrust: niayifar.and_then(|n| n.thrust),
        }
    }
}

impl WakeCone {
    /// The wake prior, if the cones have one.
    pub fn prior(&self) -> Option<&Prior> {
        self.deflection.as_ref()?.prior.as_ref()
    }

    /// The prior's Niayifar channel, if it has one.
    pub fn niayifar(&self) -> Option<&NiayifarChannel> {
        self.prior()?.niayifar.as_ref()
    }

    /// The prior's thrust from the ct curve, if it reads one.
    pub fn prior_thrust(&self) -> Option<&PriorThrust> {
        self.niayifar()?.thrust.as_ref()
    }

    /// The prior's channels: one per spread, and Niayifar's, at the rotor centre; with the
    /// rotor average the same again, rotor-averaged.
    pub fn prior_channels(&self) -> usize {
        let Some(prior) = self.prior() else {
            return 0;
        };
        let at_one_point = self.spreads.len() + usize::from(prior.niayifar.is_some());
        at_one_point * (1 + usize::from(prior.rotor_average))
    }
}

impl PriorThrust {
    /// The turbine's ct curve at these passes, for a ws feature normalised as `ws`.
    pub fn new(turbine: &Turbine, ws: FeatureScale, passes: usize) -> Self {
        let (curve_ws, curve_ct) = turbine.ct_table();
        PriorThrust {
            ws,
            curve_ws,
            curve_ct,
            passes,
            curve_power: None,
        }
    }

    fn validate(&self) -> Result<(), String> {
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

/// Passes of `cpu-prior-thrust`'s prior: the first four turbines of a string exactly.
const PRIOR_THRUST_PASSES: usize = 3;

/// Passes of `cpu-prior-power`'s prior: its power is the output's bulk, and near rated the
/// deep turbines of a long string need more than three to settle (docs/surrogate.md).
const PRIOR_POWER_PASSES: usize = 8;

/// The V80's ct curve for a ws feature normalised as Normalisation::v80 does.
pub(super) fn v80_thrust(passes: usize) -> PriorThrust {
    let ws = FeatureScale {
        mean: 11.5,
        scale: 3.5,
    };
    PriorThrust::new(&Turbine::v80(), ws, passes)
}

/// TI as Normalisation::v80 scales it.
const V80_TI: FeatureScale = FeatureScale {
    mean: 0.1,
    scale: 0.05,
};

/// A named architecture: the CLI's `--preset`, and what `--grow` widens a model to.
pub struct Preset {
    pub name: &'static str,
    pub build: fn() -> ModelConfig,
}

/// Every preset, in the order `train --help` lists them. Each `cpu-*` preset is the one
/// before it with one option more, so a model of one grows into the next.
pub const PRESETS: [Preset; 10] = [
    Preset {
        name: "paper-small",
        build: || paper(5),
    },
    Preset {
        name: "paper-final",
        build: || paper(8),
    },
    Preset {
        name: "cpu",
        build: cpu,
    },
    Preset {
        name: "cpu-deflected",
        build: cpu_deflected,
    },
    Preset {
        name: "cpu-prior",
        build: cpu_prior,
    },
    Preset {
        name: "cpu-prior-ti",
        build: cpu_prior_ti,
    },
    Preset {
        name: "cpu-prior-rotor",
        build: cpu_prior_rotor,
    },
    Preset {
        name: "cpu-prior-thrust",
        build: cpu_prior_thrust,
    },
    Preset {
        name: "cpu-prior-power",
        build: cpu_prior_power,
    },
    Preset {
        name: "tiny",
        build: tiny,
    },
];

/// The paper's model with `blocks` blocks.
fn paper(blocks: usize) -> ModelConfig {
    ModelConfig {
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
    }
}

/// 221 k parameters with edge features, wake cones and messages: trainable on a 2-core CPU.
fn cpu() -> ModelConfig {
    ModelConfig {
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
        }),
        messages: true,
        mirror_average: false,
    }
}

/// A preset's deflection, which every `cpu-*` preset after `cpu` has.
fn deflection_of(cfg: &mut ModelConfig) -> &mut Deflection {
    let cone = cfg.wake_cone.as_mut().expect("the cpu presets have cones");
    cone.deflection
        .as_mut()
        .expect("cpu-deflected has a deflection")
}

/// `cpu` with its cones on the deflected wakes: the same tensors, so a `cpu` model grows
/// into it by a plain copy.
fn cpu_deflected() -> ModelConfig {
    let mut cfg = cpu();
    cfg.wake_cone.as_mut().expect("cpu has cones").deflection = Some(Deflection {
        // The V80's thrust below rated (0.79–0.82 over 4–10 m/s).
        thrust: 0.8,
        // Normalisation::v80's yaw_scale.
        degrees_per_unit: 30.0,
        prior: None,
    });
    cfg
}

/// `cpu-deflected` with the wake prior: one tensor more, which starts at zero, so a
/// `cpu-deflected` model grows into it computing what it did.
fn cpu_prior() -> ModelConfig {
    let mut cfg = cpu_deflected();
    deflection_of(&mut cfg).prior = Some(Prior {
        rotor_average: false,
        niayifar: None,
    });
    cfg
}

/// The prior of a preset from `cpu-prior` on.
fn prior_of(cfg: &mut ModelConfig) -> &mut Prior {
    deflection_of(cfg)
        .prior
        .as_mut()
        .expect("cpu-prior has a prior")
}

/// `cpu-prior` with the prior's Niayifar channel: one weight column more, which starts at
/// zero.
fn cpu_prior_ti() -> ModelConfig {
    let mut cfg = cpu_prior();
    prior_of(&mut cfg).niayifar = Some(NiayifarChannel {
        ti: V80_TI,
        thrust: None,
    });
    cfg
}

/// `cpu-prior-ti` with rotor-averaged copies of the prior's channels: three weight columns
/// more, which start at zero.
fn cpu_prior_rotor() -> ModelConfig {
    let mut cfg = cpu_prior_ti();
    prior_of(&mut cfg).rotor_average = true;
    cfg
}

/// The Niayifar channel of a preset from `cpu-prior-ti` on.
fn niayifar_of(cfg: &mut ModelConfig) -> &mut NiayifarChannel {
    let prior = prior_of(cfg);
    prior
        .niayifar
        .as_mut()
        .expect("cpu-prior-ti has the channel")
}

/// `cpu-prior-rotor` with the prior's thrust read from the V80's ct curve: the same tensors,
/// so a `cpu-prior-rotor` model grows into it by a plain copy.
fn cpu_prior_thrust() -> ModelConfig {
    let mut cfg = cpu_prior_rotor();
    niayifar_of(&mut cfg).thrust = Some(v80_thrust(PRIOR_THRUST_PASSES));
    cfg
}

/// `cpu-prior-thrust` with its output the prior's own power plus the decoder's: the same
/// tensors, so a `cpu-prior-thrust` model grows into it by a plain copy, but for the
/// decoder's output layer, which starts at zero (train::train).
fn cpu_prior_power() -> ModelConfig {
    let mut cfg = cpu_prior_thrust();
    let thrust = niayifar_of(&mut cfg)
        .thrust
        .as_mut()
        .expect("cpu-prior-thrust has the thrust");
    thrust.curve_power = Turbine::v80().tables().map(|t| t.power.clone());
    thrust.passes = PRIOR_POWER_PASSES;
    cfg
}

/// Every option at its smallest, for tests.
fn tiny() -> ModelConfig {
    ModelConfig {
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
                prior: Some(Prior {
                    rotor_average: true,
                    niayifar: Some(NiayifarChannel {
                        ti: V80_TI,
                        thrust: Some(v80_thrust(1)),
                    }),
                }),
            }),
        }),
        messages: true,
        mirror_average: false,
    }
}

impl ModelConfig {
    /// The preset named `name` (see [`PRESETS`]).
    pub fn preset(name: &str) -> crate::Result<Self> {
        match PRESETS.iter().find(|p| p.name == name) {
            Some(p) => Ok((p.build)()),
            None => Err(crate::Error::invalid(
                "preset",
                format!(
                    "unknown preset {name:?}; presets: {}",
                    Self::preset_names().collect::<Vec<_>>().join(", ")
                ),
            )),
        }
    }

    /// The presets' names, in [`PRESETS`]' order.
    pub fn preset_names() -> impl Iterator<Item = &'static str> {
        PRESETS.iter().map(|p| p.name)
    }

    /// Inputs per ordered pair: the 2 offsets, the key's features after its coordinates,
    /// the wake cones.
    pub fn pair_inputs(&self) -> usize {
        self.features + self.wake_cone.as_ref().map_or(0, |c| c.spreads.len())
    }

    /// Whether the output adds the prior's own power (`prior_thrust.curve_power`).
    pub fn adds_prior_power(&self) -> bool {
        let thrust = self.wake_cone.as_ref().and_then(|c| c.prior_thrust());
        thrust.is_some_and(|t| t.curve_power.is_some())
    }

    /// Checks that the architecture can run, naming what is wrong.
    pub fn validate(&self) -> crate::Result<()> {
        self.problem()
            .map_err(|reason| crate::Error::invalid("model", reason))
    }

    fn problem(&self) -> Result<(), String> {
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
            if let Some(channel) = cone.niayifar() {
                if self.features < 5 {
                    return Err("wake_cone.prior_ti needs the TI feature (5)".into());
                }
                let ti = channel.ti;
                if !(ti.mean.is_finite() && ti.scale.is_finite() && ti.scale > 0.0) {
                    return Err(format!(
                        "wake_cone.prior_ti: mean {} and scale {} must be finite, scale > 0",
                        ti.mean, ti.scale
                    ));
                }
            }
            if let Some(thrust) = cone.prior_thrust() {
                thrust.validate()?;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The typed options read and write `config.json`'s flat form unchanged: every preset
    /// round-trips, and so does the shipped model's file, key for key.
    #[test]
    fn wake_cones_keep_their_file_form() {
        for p in &PRESETS {
            let cfg = (p.build)();
            let text = serde_json::to_string(&cfg).unwrap();
            assert_eq!(
                serde_json::from_str::<ModelConfig>(&text).unwrap(),
                cfg,
                "{}",
                p.name
            );
        }
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/wakesteer-cpu/config.json"
        );
        let file: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let model: ModelConfig = serde_json::from_value(file["model"].clone()).unwrap();
        assert_eq!(serde_json::to_value(&model).unwrap(), file["model"]);
        assert_eq!(
            Some(model),
            ModelConfig::preset("cpu-prior-power").ok().map(|mut m| {
                m.mirror_average = true;
                m
            })
        );
    }

    /// A cone option without the one it needs is refused by name.
    #[test]
    fn an_option_without_what_it_needs_is_named() {
        let cone = |extra: serde_json::Value| {
            let mut v = serde_json::json!({"diameters_per_unit": 20.0, "spreads": [0.04]});
            v.as_object_mut()
                .unwrap()
                .extend(extra.as_object().unwrap().clone());
            serde_json::from_value::<WakeCone>(v)
                .unwrap_err()
                .to_string()
        };
        let ti = serde_json::json!({"mean": 0.1, "scale": 0.05});
        let deflection = serde_json::json!({"thrust": 0.8, "degrees_per_unit": 30.0});
        for (extra, message) in [
            (
                serde_json::json!({"prior": true}),
                "wake_cone.prior needs wake_cone.deflection",
            ),
            (
                serde_json::json!({"deflection": deflection, "prior_rotor_average": true}),
                "wake_cone.prior_rotor_average needs the prior",
            ),
            (
                serde_json::json!({"deflection": deflection, "prior_ti": ti}),
                "wake_cone.prior_ti needs the prior",
            ),
        ] {
            let e = cone(extra);
            assert!(e.contains(message), "{e}");
        }
    }
}
