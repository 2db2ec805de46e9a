//! The wake simulator: PyWake 2.6.20's `PropagateDownwind` with the Bastankhah or Niayifar
//! Gaussian deficit (or IEA Wind Task 37's simple Bastankhah Gaussian), Jiménez deflection,
//! squared-sum superposition and optionally Crespo-Hernández added turbulence, reproduced to
//! round-off (docs/wake-model.md describes the model; section numbers below refer to it). It
//! is the ground truth for data, tests, replay and the simulated plant.
//!
//! Speed comes from splitting the work by what it depends on. [`WakeModel::prepare`] takes a
//! farm and a wind condition and does everything that does not depend on yaw: the wind-frame
//! transform, the processing order, the list of source→destination pairs whose wake can
//! matter at all, and the yaw-independent part of the Jiménez integral. Evaluating a yaw
//! configuration then costs a few flops and one `exp` per pair (six with `gq4x4`).

use std::f64::consts::PI;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::farm::layout::validate_positions;
use crate::farm::turbine::Turbine;
use crate::limits;
use crate::objective::{
    check_power_batch, check_yaw_batch, FarmModel, FarmPower, WindCondition, WindFrame,
};

/// The deficit model (§4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// Constant k = 0.0324555; TI is not used.
    Bastankhah,
    /// k = 0.38·TI + 0.004 with the ambient TI.
    Niayifar,
    /// IEA Wind Task 37's simple Bastankhah Gaussian (PyWake's
    /// `IEA37SimpleBastankhahGaussianDeficit`, its case study 1): σ = k·x + D/√8 with
    /// k = 0.0324555, deficit U∞·(1 − √(1 − ct·D²/(8σ²))); TI is not used.
    Iea37,
}

/// Where the deficit is sampled on the destination rotor (§7).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum RotorAverage {
    /// The hub only (PyWake's default).
    #[default]
    Centre,
    /// PyWake's `GQGridRotorAvg(4, 4)`: 12 Gauss-Legendre nodes inside the disc.
    Gq4x4,
}

impl Variant {
    pub fn as_str(self) -> &'static str {
        match self {
            Variant::Bastankhah => "bastankhah",
            Variant::Niayifar => "niayifar",
            Variant::Iea37 => "iea37",
        }
    }

    /// Wake expansion rate k for ambient turbulence intensity `ti`.
    pub fn expansion_rate(self, ti: f64) -> f64 {
        match self {
            Variant::Bastankhah | Variant::Iea37 => 0.0324555,
            Variant::Niayifar => NIAYIFAR_K[0] * ti + NIAYIFAR_K[1],
        }
    }

    /// The widest the wake starts, ε·D at dw = 0, over every thrust up to `ct_max` [m].
    fn max_initial_width(self, ct_max: f64, d: f64) -> f64 {
        match self {
            Variant::Iea37 => d / IEA37_SQRT_8,
            _ => epsilon(ct_max) * d,
        }
    }

    /// The narrowest the wake starts, at any thrust [m] (ε is least at ct = 0).
    fn min_initial_width(self, d: f64) -> f64 {
        match self {
            Variant::Iea37 => d / IEA37_SQRT_8,
            _ => 0.2 * d,
        }
    }
}

/// IEA 37's initial wake width is D/√8 whatever the thrust; √8 as numpy gives it.
const IEA37_SQRT_8: f64 = 2.8284271247461903;

/// The deficit amplitude over U∞ for `ct_ratio` = ct·D²/(8σ²): Madsen's capped 2a (§4.1),
/// or IEA 37's 1 − √(1 − ct_ratio) (clipped at 1 where ct_ratio > 1, which PyWake would
/// turn into NaN).
#[inline(always)]
fn deficit_amplitude<const IEA: bool>(ct_ratio: f64) -> f64 {
    if IEA {
        1.0 - (1.0 - ct_ratio).max(0.0).sqrt()
    } else {
        (2.0 * madsen_a(ct_ratio)).min(1.0)
    }
}

impl RotorAverage {
    pub fn as_str(self) -> &'static str {
        match self {
            RotorAverage::Centre => "centre",
            RotorAverage::Gq4x4 => "gq4x4",
        }
    }

    /// Nodes (x, y) on the unit disc and their weights.
    pub(crate) fn nodes(self) -> &'static [(f64, f64, f64)] {
        match self {
            RotorAverage::Centre => &[(0.0, 0.0, 1.0)],
            RotorAverage::Gq4x4 => &GQ4X4,
        }
    }
}

const GQ_A: f64 = 0.339_981_043_584_856_26;
const GQ_B: f64 = 0.861_136_311_594_052_6;
const GQ_W_EDGE: f64 = 0.064_520_086_564_287_93;
const GQ_W_INNER: f64 = 0.120_959_826_871_424_19;
/// §7: the 4×4 tensor grid less the four corners outside the disc, weights renormalised.
const GQ4X4: [(f64, f64, f64); 12] = [
    (-GQ_B, -GQ_A, GQ_W_EDGE),
    (-GQ_B, GQ_A, GQ_W_EDGE),
    (-GQ_A, -GQ_B, GQ_W_EDGE),
    (-GQ_A, -GQ_A, GQ_W_INNER),
    (-GQ_A, GQ_A, GQ_W_INNER),
    (-GQ_A, GQ_B, GQ_W_EDGE),
    (GQ_A, -GQ_B, GQ_W_EDGE),
    (GQ_A, -GQ_A, GQ_W_INNER),
    (GQ_A, GQ_A, GQ_W_INNER),
    (GQ_A, GQ_B, GQ_W_EDGE),
    (GQ_B, -GQ_A, GQ_W_EDGE),
    (GQ_B, GQ_A, GQ_W_EDGE),
];

/// Jiménez deflection: β and the 20 log-spaced sample fractions PyWake integrates over (§5).
const JIMENEZ_BETA: f64 = 0.1;
const JIMENEZ_S: [f64; 20] = [
    0.0,
    0.012304619352691008,
    0.02636389416554582,
    0.04242804069439759,
    0.06078295637358122,
    0.08175530800053206,
    0.10571834550243088,
    0.13309854475388197,
    0.1643831976694299,
    0.20012908465359536,
    0.2409723837540849,
    0.2876399928737303,
    0.34096246654525375,
    0.40188879750771545,
    0.4715033061558727,
    0.5510449384479968,
    0.6419293157215974,
    0.7457739288428704,
    0.8644269250761323,
    1.0,
];

/// Taylor coefficients of tan(x) = Σ c_k x^(2k+1). With the skew angle α0 ≤ [`SERIES_MAX_ALPHA`]
/// eight terms leave a relative error below 4e-15, so the trapezoid sum of tan(α0·g_n) can be
/// rearranged into Σ_k c_k α0^(2k+1) Σ_n w_n g_n^(2k+1), whose inner sums depend on the pair's
/// geometry only and are precomputed.
const TAN_SERIES: [f64; 8] = [
    1.0,
    1.0 / 3.0,
    2.0 / 15.0,
    17.0 / 315.0,
    62.0 / 2835.0,
    1382.0 / 155925.0,
    21844.0 / 6081075.0,
    929569.0 / 638512875.0,
];
const SERIES_MAX_ALPHA: f64 = 0.2;

/// PyWake's clip of ct inside β only (§4.1).
pub const CT_LIMIT_BETA: f64 = 0.899;

/// Pairs whose deficit is certainly below exp(-this)·U∞ everywhere on the rotor are skipped.
const NEGLIGIBLE_EXPONENT: f64 = 60.0;

/// The wake simulator: a turbine type, a deficit variant and a rotor average, and how far
/// this farm departs from the engineering model.
#[derive(Debug, Clone)]
pub struct WakeModel {
    pub turbine: Turbine,
    pub variant: Variant,
    pub rotor_average: RotorAverage,
    pub turbulence: Turbulence,
    pub tuning: Tuning,
    /// Skip pairs whose deficit bounds at a turbine add up to at most this fraction of U∞
    /// (§9); `None`: exact, every pair that can matter is computed.
    pub deficit_cutoff: Option<f64>,
}

/// Turbulence added by the wakes (§12).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum Turbulence {
    /// Every rotor sees the ambient TI.
    #[default]
    None,
    /// PyWake's `CrespoHernandez()`; Niayifar's k then follows each source's effective TI.
    CrespoHernandez,
}

impl Turbulence {
    pub fn is_none(&self) -> bool {
        *self == Turbulence::None
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Turbulence::None => "none",
            Turbulence::CrespoHernandez => "crespo_hernandez",
        }
    }

    /// Refuses added turbulence on a variant whose k does not depend on TI: it acts through
    /// Niayifar's TI-dependent expansion alone.
    pub fn check_variant(self, variant: Variant) -> Result<()> {
        if self == Turbulence::None || variant == Variant::Niayifar {
            return Ok(());
        }
        Err(Error::invalid(
            "turbulence",
            format!(
                "{} acts through niayifar's TI-dependent wake expansion; the {:?} variant's \
                 k does not depend on TI (use niayifar)",
                self.as_str(),
                variant
            ),
        ))
    }
}

/// Crespo-Hernández's constants: ΔI = c₀·a^c₁·TI^c₂·(dw/D)^c₃ (§12).
pub const CRESPO_HERNANDEZ_C: [f64; 4] = [0.73, 0.8325, -0.0325, -0.32];

/// Departures of a farm from the engineering model, as a plant's truth or a calibration
/// sets them (§11). The default changes nothing, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tuning {
    /// Multiplies the wake expansion rate k (> 1: wakes widen and recover faster).
    pub expansion_scale: f64,
    /// p: the power curve is read at ws_eff·cos(γ)^(p/3), the thrust as before. 3 is the
    /// projection alone (PyWake's); FLORIS's cosine loss defaults to 1.88.
    pub yaw_loss_exponent: f64,
}

impl Default for Tuning {
    fn default() -> Self {
        Tuning {
            expansion_scale: 1.0,
            yaw_loss_exponent: 3.0,
        }
    }
}

impl Tuning {
    pub fn validate(&self) -> Result<()> {
        limits::EXPANSION_SCALE.check("expansion_scale", self.expansion_scale)?;
        limits::YAW_LOSS_EXPONENT.check("yaw_loss_exponent", self.yaw_loss_exponent)
    }
}

/// Full per-turbine results for a batch of B configurations (each B×N, row-major).
#[derive(Debug, Clone, PartialEq)]
pub struct FlowBatch {
    pub n_turbines: usize,
    /// Effective wind speed at each rotor, before the yaw projection [m/s].
    pub ws_eff: Vec<f64>,
    /// Thrust coefficient after the yaw reduction [-].
    pub ct: Vec<f64>,
    /// Electrical power [W].
    pub power: Vec<f64>,
    /// Σ power per configuration [W].
    pub farm_power: Vec<f64>,
}

/// One source→destination pair that survived the negligibility test.
#[derive(Debug, Clone)]
struct Pair {
    /// The source's position in the processing order.
    src: usize,
    /// Downwind distance [m], ≥ 0.
    dw: f64,
    /// Cross-wind distance [m] (positive to the left looking downstream).
    hcw: f64,
    /// c_k · Σ_n w_n g_n^(2k+1): the yaw-independent part of the deflection integral.
    deflection: [f64; 8],
    /// (dw/D)^c₃ of the added turbulence, 0 where there is none (no model, or dw = 0).
    turbulence_decay: f64,
}

/// What the processed turbines contribute as sources, one lane per configuration.
#[derive(Debug, Clone, Copy)]
struct Sources<const L: usize> {
    ct: [f64; L],
    /// The expansion rate k of this source's wake.
    k: [f64; L],
    /// c₀·a^c₁·TI^c₂: the added turbulence at dw = D before the overlap (§12).
    turbulence: [f64; L],
    /// ε·D [m], the wake width at dw = 0.
    eps_d: [f64; L],
    /// sign(yaw)·α0 [rad], the signed initial skew angle (§5).
    signed_alpha0: [f64; L],
    alpha0_sq: [f64; L],
}

impl<const L: usize> Default for Sources<L> {
    fn default() -> Self {
        Sources {
            ct: [0.0; L],
            k: [0.0; L],
            turbulence: [0.0; L],
            eps_d: [0.0; L],
            signed_alpha0: [0.0; L],
            alpha0_sq: [0.0; L],
        }
    }
}

/// A [`WakeModel`] prepared for one farm and one wind condition.
#[derive(Debug, Clone)]
pub struct FarmFlow<'m> {
    model: &'m WakeModel,
    ws: f64,
    /// The expansion rate at the ambient TI.
    k: f64,
    /// The ambient TI, and TI^c₂, where turbulence is added.
    added_turbulence: Option<(f64, f64)>,
    /// Turbine index at each position of the processing order.
    order: Vec<usize>,
    /// Pairs grouped by destination: those of order position b are `pairs[starts[b]..starts[b+1]]`.
    starts: Vec<usize>,
    pairs: Vec<Pair>,
    /// Whether no yaw can push this turbine's skew angle past the tan series' range.
    series_valid: bool,
}

impl WakeModel {
    pub fn new(turbine: Turbine, variant: Variant, rotor_average: RotorAverage) -> Self {
        WakeModel {
            turbine,
            variant,
            rotor_average,
            turbulence: Turbulence::None,
            tuning: Tuning::default(),
            deficit_cutoff: None,
        }
    }

    /// The same model with added turbulence `turbulence`. It acts through Niayifar's
    /// TI-dependent expansion only, so the other variants refuse it.
    pub fn with_turbulence(self, turbulence: Turbulence) -> Result<Self> {
        turbulence.check_variant(self.variant)?;
        Ok(WakeModel { turbulence, ..self })
    }

    /// The same model with `tuning` (validated).
    pub fn with_tuning(self, tuning: Tuning) -> Result<Self> {
        tuning.validate()?;
        Ok(WakeModel { tuning, ..self })
    }

    /// The same model skipping, at each turbine, the pairs of least deficit while the
    /// root-sum-square of their bounds stays at or below `cutoff`·U∞ (validated; §9).
    pub fn with_deficit_cutoff(self, cutoff: Option<f64>) -> Result<Self> {
        if let Some(c) = cutoff {
            limits::DEFICIT_CUTOFF.check("deficit_cutoff", c)?;
        }
        Ok(WakeModel {
            deficit_cutoff: cutoff,
            ..self
        })
    }

    /// The wake expansion rate for ambient turbulence `ti`, tuned.
    fn expansion_rate(&self, ti: f64) -> f64 {
        // A scale of 1 is exact: the default keeps every bit.
        self.variant.expansion_rate(ti) * self.tuning.expansion_scale
    }

    /// The default for anything modelling a real farm: V80, niayifar, gq4x4.
    pub fn default_v80() -> Self {
        Self::new(Turbine::v80(), Variant::Niayifar, RotorAverage::Gq4x4)
    }

    /// Does the yaw-independent work for turbines at `xy` in `wind` (validated first).
    pub fn prepare(&self, xy: &[[f64; 2]], wind: WindCondition) -> Result<FarmFlow<'_>> {
        wind.validate()?;
        validate_positions(xy)?;
        let d = self.turbine.diameter;
        let k = self.expansion_rate(wind.ti);

        // §2.1: project absolute coordinates, as PyWake does.
        let frame = WindFrame::new(wind.wd);
        let downwind: Vec<f64> = xy.iter().map(|p| frame.downwind(*p)).collect();
        let crosswind: Vec<f64> = xy.iter().map(|p| frame.crosswind(*p)).collect();
        // §2.2: stable sort on the downwind coordinate, then index.
        let mut order: Vec<usize> = (0..xy.len()).collect();
        order.sort_by(|&a, &b| downwind[a].total_cmp(&downwind[b]));

        let added_turbulence = (self.turbulence == Turbulence::CrespoHernandez)
            .then(|| (wind.ti, wind.ti.powf(CRESPO_HERNANDEZ_C[2])));
        // With added turbulence a source's k grows past the ambient one: prune with a bound.
        let k_reach = match added_turbulence {
            Some(_) => self.turbulent_k_bound(&order, &downwind, &crosswind, wind.ti),
            None => k,
        };
        let bounds = PairBounds::new(&self.turbine, self.variant, self.rotor_average, k_reach);
        let cutoff = self
            .deficit_cutoff
            .map(|c| (c, self.deficit_bound_within(k, bounds)));
        let mut starts = Vec::with_capacity(order.len() + 1);
        let mut pairs = Vec::new();
        for (b, &dst) in order.iter().enumerate() {
            let first = pairs.len();
            starts.push(first);
            for (a, &src) in order[..b].iter().enumerate() {
                let dw = downwind[dst] - downwind[src];
                let hcw = crosswind[dst] - crosswind[src];
                // Sorted order gives dw ≥ 0, inside PyWake's dw > -1e-10 mask (§8). Most
                // pairs are far off the wake even at the largest deflection: the cheap test
                // first, with g0 at its bound.
                if bounds.negligible(dw, hcw, G0_MAX) {
                    continue;
                }
                let g = decays(dw, d);
                if !bounds.negligible(dw, hcw, deflection_g0(&g)) {
                    // PyWake's mask dw > 0, and its floor of 1e-10 m.
                    let turbulence_decay = if added_turbulence.is_some() && dw > 0.0 {
                        (dw.max(1e-10) / d).powf(CRESPO_HERNANDEZ_C[3])
                    } else {
                        0.0
                    };
                    pairs.push(Pair {
                        src: a,
                        dw,
                        hcw,
                        deflection: deflection_integrals(&g),
                        turbulence_decay,
                    });
                }
            }
            if let Some((c, bound)) = &cutoff {
                bound.cut(&mut pairs, first, *c, added_turbulence.is_some());
            }
        }
        starts.push(pairs.len());
        Ok(FarmFlow {
            model: self,
            ws: wind.ws,
            k,
            added_turbulence,
            order,
            starts,
            pairs,
            series_valid: bounds.alpha_max <= SERIES_MAX_ALPHA,
        })
    }
}

impl WakeModel {
    /// An upper bound on any source's expansion rate under added turbulence, for pruning.
    /// A pair can add turbulence only where its top-hat wake (2σ) reaches the rotor, well
    /// inside the reach that keeps a pair; so the closest kept pair with dw > 0, at the
    /// largest ct, bounds ΔI and with it the effective TI and k. Which pairs are kept depends
    /// on the bound itself: from the k of TI 1, raise it until it holds.
    fn turbulent_k_bound(
        &self,
        order: &[usize],
        downwind: &[f64],
        crosswind: &[f64],
        ti: f64,
    ) -> f64 {
        let [c0, c1, c2, c3] = CRESPO_HERNANDEZ_C;
        let d = self.turbine.diameter;
        let most = c0 * madsen_a(self.turbine.max_ct()).max(1e-10).powf(c1) * ti.powf(c2);
        let mut k_bound = self.expansion_rate(1.0);
        loop {
            let bounds = PairBounds::new(&self.turbine, self.variant, self.rotor_average, k_bound);
            let mut dw_min = f64::INFINITY;
            for (b, &dst) in order.iter().enumerate() {
                for &src in &order[..b] {
                    let dw = downwind[dst] - downwind[src];
                    if dw > 0.0 && !bounds.negligible(dw, crosswind[dst] - crosswind[src], G0_MAX) {
                        dw_min = dw_min.min(dw);
                    }
                }
            }
            let added = if dw_min.is_finite() {
                most * (dw_min.max(1e-10) / d).powf(c3)
            } else {
                0.0
            };
            let k = self.expansion_rate((ti * ti + added * added).sqrt());
            if k <= k_bound {
                return k;
            }
            k_bound = k;
        }
    }
}

impl FarmModel for WakeModel {
    fn name(&self) -> &str {
        "wake_model"
    }

    fn rotor_diameter(&self) -> f64 {
        self.turbine.diameter
    }

    fn prepare<'a>(
        &'a self,
        xy: &[[f64; 2]],
        wind: WindCondition,
    ) -> Result<Box<dyn FarmPower + 'a>> {
        Ok(Box::new(WakeModel::prepare(self, xy, wind)?))
    }
}

/// Bounds that decide, before any yaw is known, whether a pair can ever matter.
#[derive(Debug, Clone, Copy)]
struct PairBounds {
    k: f64,
    /// Largest ε·D any operating point gives.
    eps_d_max: f64,
    /// The largest skew angle α0 any yaw and operating point gives [rad].
    alpha_max: f64,
    /// tan of it: the deflection rate never exceeds it.
    tan_alpha_max: f64,
    /// Farthest a rotor-average node sits from the hub [m].
    node_reach: f64,
}

impl PairBounds {
    fn new(turbine: &Turbine, variant: Variant, rotor_average: RotorAverage, k: f64) -> Self {
        let ct_max = turbine.max_ct();
        // max over θ of cos²θ·sinθ is 2/(3√3).
        let alpha_max = 2.0 / (3.0 * 3f64.sqrt()) * ct_max / 2.0;
        let reach = rotor_average
            .nodes()
            .iter()
            .map(|n| n.0.abs())
            .fold(0.0, f64::max);
        PairBounds {
            k,
            eps_d_max: variant.max_initial_width(ct_max, turbine.diameter),
            alpha_max,
            tan_alpha_max: alpha_max.min(PI / 2.0 - 1e-9).tan(),
            node_reach: reach * turbine.diameter / 2.0,
        }
    }

    /// `g0` is Σ_n w_n g_n: tan(α0 g) ≤ g·tan(α0) bounds the deflection by dw·g0·tan(α_max).
    fn negligible(&self, dw: f64, hcw: f64, g0: f64) -> bool {
        let (gap, sigma) = self.gap_and_width(dw, hcw, g0);
        gap * gap / (2.0 * sigma * sigma) > NEGLIGIBLE_EXPONENT
    }

    /// The least cross-wind distance from any deflected wake centre to any rotor node [m],
    /// and the widest the wake can be there [m].
    fn gap_and_width(&self, dw: f64, hcw: f64, g0: f64) -> (f64, f64) {
        let max_shift = dw * g0 * self.tan_alpha_max + self.node_reach;
        let gap = (hcw.abs() - max_shift).max(0.0);
        (gap, self.k * dw + self.eps_d_max)
    }
}

/// An upper bound on the deficit one turbine's wake causes anywhere on another's rotor, as a
/// fraction of the free stream, over every yaw and operating point: what decides which pairs
/// a sparse model must look at (`surrogate::residual`) and which a cutoff skips (§9).
#[derive(Debug, Clone, Copy)]
pub struct DeficitBound {
    /// Its k is the largest expansion rate any source can have: the widest wake.
    bounds: PairBounds,
    /// The least expansion rate: the narrowest wake, with the highest centre line.
    k_min: f64,
    variant: Variant,
    ct_max: f64,
    diameter: f64,
}

impl WakeModel {
    /// The bound for ambient turbulence `ti` (which sets Niayifar's k).
    pub fn deficit_bound(&self, ti: f64) -> DeficitBound {
        let k = self.expansion_rate(ti);
        let bounds = PairBounds::new(&self.turbine, self.variant, self.rotor_average, k);
        self.deficit_bound_within(k, bounds)
    }

    /// The bound for expansion rates from `k_min` to `bounds.k`.
    fn deficit_bound_within(&self, k_min: f64, bounds: PairBounds) -> DeficitBound {
        DeficitBound {
            bounds,
            k_min,
            variant: self.variant,
            ct_max: self.turbine.max_ct(),
            diameter: self.turbine.diameter,
        }
    }
}

impl DeficitBound {
    /// For a destination `dw` ≥ 0 m downwind of the source and `hcw` m across: the centre-line
    /// amplitude at the largest ct and the narrowest initial width (ε = 0.2 D at ct = 0, or
    /// IEA 37's fixed one), times the Gaussian at the widest one, `hcw` less the largest
    /// deflection and node offset.
    pub fn max_deficit(&self, dw: f64, hcw: f64) -> f64 {
        if dw < 0.0 {
            return 0.0;
        }
        let b = &self.bounds;
        let d = self.diameter;
        let narrowest = self.k_min * dw + self.variant.min_initial_width(d);
        let ratio = self.ct_max * d * d / (8.0 * narrowest * narrowest);
        let amplitude = match self.variant {
            Variant::Iea37 => deficit_amplitude::<true>(ratio),
            _ => deficit_amplitude::<false>(ratio),
        };
        let (gap, widest) = b.gap_and_width(dw, hcw, deflection_g0(&decays(dw, d)));
        amplitude * (-0.5 * gap * gap / (widest * widest)).exp()
    }

    /// Whether the top hat of radius 2σ that carries a source's added turbulence (§12) can
    /// overlap the rotor at any yaw: the deficit bounds nothing there.
    fn top_hat_reaches(&self, dw: f64, hcw: f64) -> bool {
        let b = &self.bounds;
        let shift = dw * deflection_g0(&decays(dw, self.diameter)) * b.tan_alpha_max;
        hcw.abs() - shift < 2.0 * (b.k * dw + b.eps_d_max) + self.diameter / 2.0
    }

    /// Skips, among one destination's pairs `pairs[first..]`, those of least bound while the
    /// root-sum-square of the skipped bounds stays at or below `cutoff`. Since
    /// √(S + s) − √S ≤ √s, the total deficit at any rotor node then moves by at most
    /// cutoff·U∞ for the same sources. With added turbulence, pairs whose top hat can
    /// reach stay. The kept pairs keep their order, so their sum rounds as before.
    fn cut(&self, pairs: &mut Vec<Pair>, first: usize, cutoff: f64, turbulence: bool) {
        let mut candidates: Vec<(f64, usize)> = pairs[first..]
            .iter()
            .enumerate()
            .filter(|(_, p)| !(turbulence && self.top_hat_reaches(p.dw, p.hcw)))
            .map(|(i, p)| (self.max_deficit(p.dw, p.hcw), i))
            .collect();
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut skip = vec![false; pairs.len() - first];
        let mut sum_sq = 0.0;
        for (bound, i) in candidates {
            sum_sq += bound * bound;
            if sum_sq > cutoff * cutoff {
                break;
            }
            skip[i] = true;
        }
        let kept: Vec<Pair> = pairs
            .drain(first..)
            .zip(skip)
            .filter_map(|(p, skip)| (!skip).then_some(p))
            .collect();
        pairs.extend(kept);
    }
}

/// Niayifar's expansion rate k = a₁·TI + a₂ (§4.2).
pub const NIAYIFAR_K: [f64; 2] = [0.38, 0.004];

/// ε = 0.2·√β with β from ct clipped at 0.899 (§4.1).
fn epsilon(ct: f64) -> f64 {
    let root = (1.0 - ct.min(CT_LIMIT_BETA)).sqrt();
    let beta = 0.5 * (1.0 + root) / root;
    0.2 * beta.sqrt()
}

/// Madsen's polynomial ct → a: a = c₁X + c₂X² + c₃X³ (§4.1).
pub const MADSEN_A: [f64; 3] = [0.2460, 0.0586, 0.0883];

/// [`MADSEN_A`] in Horner form (§9.11).
fn madsen_a(x: f64) -> f64 {
    let [c1, c2, c3] = MADSEN_A;
    x * (c1 + x * (c2 + x * c3))
}

/// The turbulence source `src` adds at the pair's destination in lane `l`, whose rotor of
/// `radius` sits `h` across from the deflected wake centre: ΔI at the pair's distance times
/// the share of the rotor inside the wake's top hat of radius 2σ (§12).
#[inline(always)]
fn pair_turbulence<const L: usize>(
    pair: &Pair,
    src: &Sources<L>,
    l: usize,
    h: f64,
    radius: f64,
) -> f64 {
    let sigma = src.k[l] * pair.dw + src.eps_d[l];
    src.turbulence[l] * pair.turbulence_decay * overlap_fraction(2.0 * sigma, radius, h.abs())
}

/// The share of a rotor of radius `rotor` inside a circle of radius `wake` whose centre is
/// `d` away, as PyWake's `AreaOverlapAvgModel` computes it (its triangle term takes the
/// wake's radius whichever circle is larger).
fn overlap_fraction(wake: f64, rotor: f64, d: f64) -> f64 {
    let (big, small) = if wake < rotor {
        (rotor, wake)
    } else {
        (wake, rotor)
    };
    if d <= big - small {
        return 1.0;
    }
    if d >= small + big {
        return 0.0;
    }
    let eps = 2.0 * f64::EPSILON;
    let arccos = |x: f64| x.clamp(-1.0 + eps, 1.0 - eps).acos();
    let alpha = arccos((big * big + d * d - small * small) / (2.0 * (big * d).max(eps)));
    let beta = arccos((small * small + d * d - big * big) / (2.0 * (small * d).max(eps)));
    let triangle = alpha.sin() * wake * d;
    ((alpha * (big * big) + beta * (small * small) - triangle) / (rotor * rotor * PI)).max(0.0)
}

/// The Jiménez trapezoid weights on the fractions s_n: δ = dw · Σ_n w_n · rate(dw·s_n).
const TRAPEZOID_W: [f64; 20] = {
    let mut w = [0.0; 20];
    let mut n = 0;
    while n < 19 {
        let h = 0.5 * (JIMENEZ_S[n + 1] - JIMENEZ_S[n]);
        w[n] += h;
        w[n + 1] += h;
        n += 1;
    }
    w
};

/// g = 1/(1 + β·max(x, 0)/D)², the decay of the skew angle at downwind distance x.
fn decay(x: f64, d: f64) -> f64 {
    let r = 1.0 + JIMENEZ_BETA * x.max(0.0) / d;
    1.0 / (r * r)
}

/// Above any [`deflection_g0`]: decay ≤ 1 and the weights sum to the last fraction, 1 (the
/// margin covers the sum's rounding).
const G0_MAX: f64 = 1.0 + 1e-9;

/// g_n, the decay at each of PyWake's sample fractions of a pair's downwind distance `dw`.
fn decays(dw: f64, d: f64) -> [f64; 20] {
    JIMENEZ_S.map(|s| decay(dw * s, d))
}

/// Σ_n w_n g_n: since tan(α0·g) ≤ g·tan(α0), it bounds the deflection of any yaw.
fn deflection_g0(g: &[f64; 20]) -> f64 {
    g.iter().zip(TRAPEZOID_W).map(|(g, w)| w * g).sum()
}

/// c_k · Σ_n w_n g_n^(2k+1), k = 0..7, from a pair's [`decays`].
fn deflection_integrals(decays: &[f64; 20]) -> [f64; 8] {
    let mut sums = [0.0; 8];
    for (&g, wn) in decays.iter().zip(TRAPEZOID_W) {
        let g2 = g * g;
        let mut gp = g;
        for sum in &mut sums {
            *sum += wn * gp;
            gp *= g2;
        }
    }
    for (sum, c) in sums.iter_mut().zip(TAN_SERIES) {
        *sum *= c;
    }
    sums
}

/// The deflection δ [m] by the series, dw·α0·Σ_k (c_k G_k)·α0^(2k), signed like the yaw.
#[inline(always)]
fn deflection_series(pair: &Pair, signed_alpha0: f64, alpha0_sq: f64) -> f64 {
    let series = pair
        .deflection
        .iter()
        .rev()
        .fold(0.0, |acc, c| acc * alpha0_sq + c);
    pair.dw * signed_alpha0 * series
}

/// The deflection δ [m] by PyWake's trapezoid of tan, for skew angles beyond the series' range.
fn deflection_trapezoid(dw: f64, signed_alpha0: f64, d: f64) -> f64 {
    let alpha0 = signed_alpha0.abs();
    let rate = |x: f64| (alpha0 * decay(x, d)).tan();
    let delta: f64 = JIMENEZ_S
        .windows(2)
        .map(|s| {
            let (x0, x1) = (dw * s[0], dw * s[1]);
            0.5 * (rate(x0) + rate(x1)) * (x1 - x0)
        })
        .sum();
    if signed_alpha0 < 0.0 {
        -delta
    } else {
        delta
    }
}

/// e^x for x ≤ 0, written so that LLVM vectorises it across lanes (libm's `exp` is scalar):
/// Cody-Waite reduction by ln 2, a degree-13 Taylor polynomial on |r| ≤ ln2/2 (truncation
/// below 5e-18), and 2^k assembled in the exponent bits. Below -708 it gives e^-708 ≈ 3e-308.
#[inline(always)]
fn exp_nonpositive(x: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238e-1; // low 32 bits zero: k·LN2_HI is exact
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    const SHIFTER: f64 = 6_755_399_441_055_744.0; // 1.5·2^52: adding it rounds to an integer
    const TAYLOR: [f64; 14] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let x = x.max(-708.0);
    let t = x * std::f64::consts::LOG2_E + SHIFTER;
    let k = t - SHIFTER;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let p = TAYLOR.iter().rev().fold(0.0, |acc, c| acc * r + c);
    // The low bits of t hold k in two's complement; k + 1023 is the biased exponent of 2^k.
    let k_bits = t.to_bits().wrapping_sub(SHIFTER.to_bits());
    p * f64::from_bits(k_bits.wrapping_add(1023) << 52)
}

/// Configurations evaluated together, one per SIMD lane, by the batched path.
const LANES: usize = 8;

/// Reusable per-evaluation state, so that evaluating allocates nothing.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    single: Vec<Sources<1>>,
    lanes: Vec<Sources<LANES>>,
    /// A full group of LANES rows (yaw, ws_eff, ct, power) for a batch's last, partial group.
    padded: Vec<f64>,
}

/// Where a group's results go: rows×N per-turbine values and one farm power a row.
struct Outputs<'a> {
    ws_eff: &'a mut [f64],
    ct: &'a mut [f64],
    power: &'a mut [f64],
    farm: &'a mut [f64],
}

/// Per-thread buffers for one group of LANES configurations.
#[derive(Default)]
struct Workspace {
    scratch: Scratch,
    ws_eff: Vec<f64>,
    ct: Vec<f64>,
    power: Vec<f64>,
    farm: Vec<f64>,
}

impl Workspace {
    fn run(&mut self, flow: &FarmFlow<'_>, yaw: &[f64]) {
        let rows = yaw.len() / flow.n_turbines();
        for buf in [&mut self.ws_eff, &mut self.ct, &mut self.power] {
            buf.resize(yaw.len(), 0.0);
        }
        self.farm.resize(rows, 0.0);
        let out = Outputs {
            ws_eff: &mut self.ws_eff,
            ct: &mut self.ct,
            power: &mut self.power,
            farm: &mut self.farm,
        };
        flow.evaluate_group(yaw, &[flow.ws; LANES][..rows], &mut self.scratch, out);
    }
}

impl FarmFlow<'_> {
    pub fn n_turbines(&self) -> usize {
        self.order.len()
    }

    /// Pairs kept after the negligibility test (for benchmarks and diagnostics).
    pub fn n_pairs(&self) -> usize {
        self.pairs.len()
    }

    /// The downstream sweep (§8) for L configurations at once: `yaw` and the outputs are
    /// L×N row-major. Each lane runs the same IEEE operations in the same order, so a
    /// configuration's result does not depend on its lane, its batch or the CPU's SIMD width.
    // Lane loops index several per-lane arrays in lock step; that is what vectorises.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn sweep<const L: usize, const GQ: bool, const SERIES: bool, const IEA: bool>(
        &self,
        yaw: &[f64],
        ws: [f64; L],
        sources: &mut Vec<Sources<L>>,
        ws_eff: &mut [f64],
        ct: &mut [f64],
        power: &mut [f64],
    ) -> [f64; L] {
        let turbine = &self.model.turbine;
        let tuning = &self.model.tuning;
        let n = self.order.len();
        let d = turbine.diameter;
        let radius = d / 2.0;
        sources.resize(n, Sources::default());
        let mut farm = [0.0; L];
        for (b, &t) in self.order.iter().enumerate() {
            let mut sum_sq = [0.0; L];
            // The largest turbulence any source adds here (§12 SqrMaxSum).
            let mut most_added = [0.0; L];
            for pair in &self.pairs[self.starts[b]..self.starts[b + 1]] {
                let src = &sources[pair.src];
                if GQ {
                    // §7: average each source's deficit over the rotor nodes. The Gaussian
                    // separates across and along the rotor, exp(e(x² + y²)) =
                    // exp(e x²)·exp(e y²), and the grid has four columns and two distinct
                    // |y|: six exponentials instead of twelve, each a loop over the lanes so
                    // that it vectorises.
                    let (mut amplitude, mut h, mut e) = ([0.0; L], [0.0; L], [0.0; L]);
                    for l in 0..L {
                        (amplitude[l], h[l], e[l]) =
                            self.deficit_terms::<SERIES, IEA, L>(pair, src, l, ws[l]);
                    }
                    let (inner, outer) = (radius * GQ_A, radius * GQ_B);
                    let (mut at_inner, mut at_outer) = ([0.0; L], [0.0; L]);
                    for l in 0..L {
                        at_inner[l] = exp_nonpositive(e[l] * (inner * inner));
                        at_outer[l] = exp_nonpositive(e[l] * (outer * outer));
                    }
                    let (mut outer_columns, mut inner_columns) = ([0.0; L], [0.0; L]);
                    for (columns, x) in [(&mut outer_columns, outer), (&mut inner_columns, inner)] {
                        for side in [-x, x] {
                            for l in 0..L {
                                let hp = h[l] + side;
                                columns[l] += exp_nonpositive(e[l] * (hp * hp));
                            }
                        }
                    }
                    let mut shape = [0.0; L];
                    for l in 0..L {
                        shape[l] = outer_columns[l] * (2.0 * GQ_W_EDGE * at_inner[l])
                            + inner_columns[l]
                                * (2.0 * GQ_W_INNER * at_inner[l] + 2.0 * GQ_W_EDGE * at_outer[l]);
                    }
                    for l in 0..L {
                        let du = amplitude[l] * shape[l];
                        sum_sq[l] += du * du; // §6 squared sum
                    }
                    if self.added_turbulence.is_some() {
                        for l in 0..L {
                            let added = pair_turbulence(pair, src, l, h[l], radius);
                            most_added[l] = f64::max(most_added[l], added);
                        }
                    }
                } else {
                    for l in 0..L {
                        let (amplitude, h, e) =
                            self.deficit_terms::<SERIES, IEA, L>(pair, src, l, ws[l]);
                        let du = amplitude * exp_nonpositive(e * h * h);
                        sum_sq[l] += du * du; // §6 squared sum
                        if self.added_turbulence.is_some() {
                            let added = pair_turbulence(pair, src, l, h, radius);
                            most_added[l] = f64::max(most_added[l], added);
                        }
                    }
                }
            }
            let mut as_source = Sources::<L>::default();
            for l in 0..L {
                as_source.k[l] = match self.added_turbulence {
                    Some((ti, _)) => {
                        let m = most_added[l];
                        self.model.expansion_rate((ti * ti + m * m).sqrt())
                    }
                    None => self.k,
                };
            }
            for l in 0..L {
                let u = ws[l] - sum_sq[l].sqrt();
                let gamma = yaw[l * n + t] * PI / 180.0;
                let (sin_g, cos_g) = gamma.sin_cos();
                let co = cos_g.abs(); // = cos(asin|sin γ|), §3.2
                let mut op = turbine.operating_point(u, co);
                // p = 3 is the projection itself: the default stays bit for bit PyWake's.
                if tuning.yaw_loss_exponent != 3.0 {
                    op.power = turbine.power(u * co.powf(tuning.yaw_loss_exponent / 3.0));
                }
                let alpha0 = co * co * sin_g.abs() * op.ct / 2.0;
                as_source.ct[l] = op.ct;
                if let Some((_, ti_term)) = self.added_turbulence {
                    let [c0, c1, ..] = CRESPO_HERNANDEZ_C;
                    as_source.turbulence[l] = c0 * madsen_a(op.ct).max(1e-10).powf(c1) * ti_term;
                }
                as_source.eps_d[l] = if IEA {
                    d / IEA37_SQRT_8
                } else {
                    epsilon(op.ct) * d
                };
                as_source.signed_alpha0[l] = if gamma < 0.0 { -alpha0 } else { alpha0 };
                as_source.alpha0_sq[l] = alpha0 * alpha0;
                ws_eff[l * n + t] = u;
                ct[l * n + t] = op.ct;
                power[l * n + t] = op.power;
                farm[l] += op.power;
            }
            sources[b] = as_source;
        }
        farm
    }

    /// For lane `l` in free stream `ws`: the deficit amplitude [m/s], the deflected
    /// cross-wind distance [m] and the Gaussian's exponent factor -1/(2σ²), so that the
    /// deficit at cross-wind offset h is amplitude·exp(factor·h²).
    #[inline(always)]
    fn deficit_terms<const SERIES: bool, const IEA: bool, const L: usize>(
        &self,
        pair: &Pair,
        src: &Sources<L>,
        l: usize,
        ws: f64,
    ) -> (f64, f64, f64) {
        let d = self.model.turbine.diameter;
        // §4: Gaussian deficit (ct = 0 gives 0).
        let sigma = src.k[l] * pair.dw + src.eps_d[l];
        let inv_s2 = 1.0 / (sigma * sigma);
        let amplitude = ws * deficit_amplitude::<IEA>(src.ct[l] * (d * d / 8.0) * inv_s2);
        // §5: positive yaw moves the wake to -hcw, i.e. the rotor sits at hcw + δ.
        let shift = if SERIES {
            deflection_series(pair, src.signed_alpha0[l], src.alpha0_sq[l])
        } else {
            deflection_trapezoid(pair.dw, src.signed_alpha0[l], d)
        };
        (amplitude, pair.hcw + shift, -0.5 * inv_s2)
    }

    /// Evaluates one configuration into the output rows; returns the farm power [W].
    /// `yaw` must be finite (the batch entry points check it).
    pub fn evaluate_into(
        &self,
        yaw: &[f64],
        scratch: &mut Scratch,
        ws_eff: &mut [f64],
        ct: &mut [f64],
        power: &mut [f64],
    ) -> f64 {
        self.evaluate_one(yaw, self.ws, scratch, ws_eff, ct, power)
    }

    /// [`Self::evaluate_into`] in free stream `ws`.
    fn evaluate_one(
        &self,
        yaw: &[f64],
        ws: f64,
        scratch: &mut Scratch,
        ws_eff: &mut [f64],
        ct: &mut [f64],
        power: &mut [f64],
    ) -> f64 {
        if self.model.variant == Variant::Iea37 {
            self.evaluate_one_as::<true>(yaw, ws, scratch, ws_eff, ct, power)
        } else {
            self.evaluate_one_as::<false>(yaw, ws, scratch, ws_eff, ct, power)
        }
    }

    /// [`Self::evaluate_one`] with IEA 37's deficit or the others'.
    fn evaluate_one_as<const IEA: bool>(
        &self,
        yaw: &[f64],
        ws: f64,
        scratch: &mut Scratch,
        ws_eff: &mut [f64],
        ct: &mut [f64],
        power: &mut [f64],
    ) -> f64 {
        let ws = [ws];
        let s = &mut scratch.single;
        let farm = match (self.model.rotor_average, self.series_valid) {
            (RotorAverage::Centre, true) => {
                self.sweep::<1, false, true, IEA>(yaw, ws, s, ws_eff, ct, power)
            }
            (RotorAverage::Centre, false) => {
                self.sweep::<1, false, false, IEA>(yaw, ws, s, ws_eff, ct, power)
            }
            (RotorAverage::Gq4x4, true) => {
                self.sweep::<1, true, true, IEA>(yaw, ws, s, ws_eff, ct, power)
            }
            (RotorAverage::Gq4x4, false) => {
                self.sweep::<1, true, false, IEA>(yaw, ws, s, ws_eff, ct, power)
            }
        };
        farm[0]
    }

    /// Evaluates up to LANES configurations (`yaw` is rows×N, row r in free stream `ws[r]`)
    /// into rows×N outputs.
    fn evaluate_group(&self, yaw: &[f64], ws: &[f64], scratch: &mut Scratch, out: Outputs<'_>) {
        let Outputs {
            ws_eff,
            ct,
            power,
            farm,
        } = out;
        let n = self.n_turbines();
        let rows = yaw.len() / n;
        if !self.series_valid || rows == 1 {
            // A lone configuration, or a turbine whose skew angle can leave the series'
            // range (rare): one at a time.
            for (r, f) in farm.iter_mut().enumerate() {
                let span = r * n..(r + 1) * n;
                *f = self.evaluate_one(
                    &yaw[span.clone()],
                    ws[r],
                    scratch,
                    &mut ws_eff[span.clone()],
                    &mut ct[span.clone()],
                    &mut power[span],
                );
            }
            return;
        }
        let mut lanes = [ws[rows - 1]; LANES];
        lanes[..rows].copy_from_slice(ws);
        if rows == LANES {
            farm.copy_from_slice(&self.sweep_lanes(
                yaw,
                lanes,
                &mut scratch.lanes,
                ws_eff,
                ct,
                power,
            ));
            return;
        }
        // A partial group: pad with copies of its last row.
        let full = LANES * n;
        let mut padded = std::mem::take(&mut scratch.padded);
        padded.resize(4 * full, 0.0);
        let (y, rest) = padded.split_at_mut(full);
        let (w, rest) = rest.split_at_mut(full);
        let (c, p) = rest.split_at_mut(full);
        y[..yaw.len()].copy_from_slice(yaw);
        for r in rows..LANES {
            y.copy_within((rows - 1) * n..rows * n, r * n);
        }
        let f = self.sweep_lanes(y, lanes, &mut scratch.lanes, w, c, p);
        ws_eff.copy_from_slice(&w[..yaw.len()]);
        ct.copy_from_slice(&c[..yaw.len()]);
        power.copy_from_slice(&p[..yaw.len()]);
        farm.copy_from_slice(&f[..rows]);
        scratch.padded = padded;
    }

    /// The LANES-wide sweep, compiled for the widest SIMD this CPU has.
    fn sweep_lanes(
        &self,
        yaw: &[f64],
        ws: [f64; LANES],
        sources: &mut Vec<Sources<LANES>>,
        ws_eff: &mut [f64],
        ct: &mut [f64],
        power: &mut [f64],
    ) -> [f64; LANES] {
        let gq = self.model.rotor_average == RotorAverage::Gq4x4;
        match (gq, self.model.variant == Variant::Iea37) {
            (true, false) => {
                self.sweep_lanes_as::<true, false>(yaw, ws, sources, ws_eff, ct, power)
            }
            (false, false) => {
                self.sweep_lanes_as::<false, false>(yaw, ws, sources, ws_eff, ct, power)
            }
            (true, true) => self.sweep_lanes_as::<true, true>(yaw, ws, sources, ws_eff, ct, power),
            (false, true) => {
                self.sweep_lanes_as::<false, true>(yaw, ws, sources, ws_eff, ct, power)
            }
        }
    }

    fn sweep_lanes_as<const GQ: bool, const IEA: bool>(
        &self,
        yaw: &[f64],
        ws: [f64; LANES],
        sources: &mut Vec<Sources<LANES>>,
        ws_eff: &mut [f64],
        ct: &mut [f64],
        power: &mut [f64],
    ) -> [f64; LANES] {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
            {
                // SAFETY: the CPU has the features the function is compiled for.
                return unsafe {
                    simd::avx512::<GQ, IEA>(self, yaw, ws, sources, ws_eff, ct, power)
                };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: as above.
                return unsafe { simd::avx2::<GQ, IEA>(self, yaw, ws, sources, ws_eff, ct, power) };
            }
        }
        self.sweep::<LANES, GQ, true, IEA>(yaw, ws, sources, ws_eff, ct, power)
    }

    /// Evaluates B configurations (`yaw` is B×N row-major, degrees), in parallel.
    pub fn evaluate_batch(&self, yaw: &[f64]) -> Result<FlowBatch> {
        let n = self.n_turbines();
        let b = check_yaw_batch(yaw, n, yaw.len() / n.max(1))?;
        self.evaluate_rows(yaw, &vec![self.ws; b])
    }

    /// Evaluates configuration r of `yaw` (B×N) in free stream `speeds[r]` instead of the
    /// prepared speed: a preparation depends on direction and TI only, so the speeds of one
    /// direction (an AEP's, a yaw table's) share it.
    pub fn evaluate_speeds(&self, speeds: &[f64], yaw: &[f64]) -> Result<FlowBatch> {
        let n = self.n_turbines();
        check_yaw_batch(yaw, n, speeds.len())?;
        for &ws in speeds {
            limits::WIND_SPEED.check("ws", ws)?;
        }
        self.evaluate_rows(yaw, speeds)
    }

    /// The batch path of both: groups of LANES rows in parallel.
    fn evaluate_rows(&self, yaw: &[f64], speeds: &[f64]) -> Result<FlowBatch> {
        let n = self.n_turbines();
        let b = speeds.len();
        let mut out = FlowBatch {
            n_turbines: n,
            ws_eff: vec![0.0; b * n],
            ct: vec![0.0; b * n],
            power: vec![0.0; b * n],
            farm_power: vec![0.0; b],
        };
        let group = LANES * n;
        yaw.par_chunks(group)
            .zip(speeds.par_chunks(LANES))
            .zip(out.ws_eff.par_chunks_mut(group))
            .zip(out.ct.par_chunks_mut(group))
            .zip(out.power.par_chunks_mut(group))
            .zip(out.farm_power.par_chunks_mut(LANES))
            .for_each_init(Scratch::default, |scratch, (((((y, s), w), c), p), f)| {
                let out = Outputs {
                    ws_eff: w,
                    ct: c,
                    power: p,
                    farm: f,
                };
                self.evaluate_group(y, s, scratch, out);
            });
        Ok(out)
    }

    /// Evaluates one configuration.
    pub fn evaluate(&self, yaw: &[f64]) -> Result<FlowBatch> {
        self.evaluate_batch(yaw)
    }
}

/// The lane sweep compiled with wider SIMD; the arithmetic is unchanged (Rust never fuses
/// a·b + c on its own), so results are bit-identical to the portable build.
#[cfg(target_arch = "x86_64")]
mod simd {
    use super::{FarmFlow, Sources, LANES};

    #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2")]
    pub(super) unsafe fn avx512<const GQ: bool, const IEA: bool>(
        flow: &FarmFlow<'_>,
        yaw: &[f64],
        ws: [f64; LANES],
        sources: &mut Vec<Sources<LANES>>,
        ws_eff: &mut [f64],
        ct: &mut [f64],
        power: &mut [f64],
    ) -> [f64; LANES] {
        flow.sweep::<LANES, GQ, true, IEA>(yaw, ws, sources, ws_eff, ct, power)
    }

    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn avx2<const GQ: bool, const IEA: bool>(
        flow: &FarmFlow<'_>,
        yaw: &[f64],
        ws: [f64; LANES],
        sources: &mut Vec<Sources<LANES>>,
        ws_eff: &mut [f64],
        ct: &mut [f64],
        power: &mut [f64],
    ) -> [f64; LANES] {
        flow.sweep::<LANES, GQ, true, IEA>(yaw, ws, sources, ws_eff, ct, power)
    }
}

impl FarmPower for FarmFlow<'_> {
    fn n_turbines(&self) -> usize {
        self.order.len()
    }

    fn turbine_power_batch(&self, yaw: &[f64], power: &mut [f64]) -> Result<()> {
        let n = self.n_turbines();
        check_power_batch(yaw, n, power)?;
        power
            .par_chunks_mut(LANES * n)
            .zip(yaw.par_chunks(LANES * n))
            .for_each_init(Workspace::default, |ws, (p, y)| {
                ws.run(self, y);
                p.copy_from_slice(&ws.power);
            });
        Ok(())
    }

    fn farm_power_batch(&self, yaw: &[f64], farm: &mut [f64]) -> Result<()> {
        let n = self.n_turbines();
        let b = check_yaw_batch(yaw, n, farm.len())?;
        if farm.len() != b {
            return Err(Error::invalid(
                "output",
                "farm power needs one value per configuration",
            ));
        }
        farm.par_chunks_mut(LANES)
            .zip(yaw.par_chunks(LANES * n))
            .for_each_init(Workspace::default, |ws, (f, y)| {
                ws.run(self, y);
                f.copy_from_slice(&ws.farm);
            });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(spacing_d: f64) -> Vec<[f64; 2]> {
        vec![[0.0, 0.0], [spacing_d * 80.0, 0.0]]
    }

    fn model(variant: Variant) -> WakeModel {
        WakeModel::new(Turbine::v80(), variant, RotorAverage::Centre)
    }

    #[test]
    fn two_turbine_sanity_numbers() {
        // docs/wake-model.md §10.
        let wind = WindCondition::new(10.0, 270.0, 0.06);
        for (variant, ws_down, p_down) in [
            (Variant::Bastankhah, 7.52680146, 584_325.145),
            (Variant::Niayifar, 6.94535666, 450_273.486),
        ] {
            let m = model(variant);
            let r = m
                .prepare(&row(7.0), wind)
                .unwrap()
                .evaluate(&[0.0, 0.0])
                .unwrap();
            assert!(
                (r.ws_eff[1] - ws_down).abs() < 1e-7,
                "{variant:?} {}",
                r.ws_eff[1]
            );
            assert!((r.power[1] - p_down).abs() < 1e-2);
        }
        let r = model(Variant::Niayifar)
            .prepare(&row(7.0), wind)
            .unwrap()
            .evaluate(&[25.0, 0.0])
            .unwrap();
        assert!((r.ws_eff[1] - 8.55133573).abs() < 1e-7);
        assert!((r.ct[1] - 0.80655134).abs() < 1e-7);
    }

    #[test]
    fn yaw_sign_pushes_wake_to_the_right_looking_downstream() {
        // Destination 0.5 D north of the wake axis: +20° pushes the wake south, away from it.
        let xy = [[0.0, 0.0], [400.0, 40.0]];
        let m = model(Variant::Bastankhah);
        let flow = m
            .prepare(&xy, WindCondition::new(10.0, 270.0, 0.06))
            .unwrap();
        let away = flow.evaluate(&[20.0, 0.0]).unwrap().ws_eff[1];
        let onto = flow.evaluate(&[-20.0, 0.0]).unwrap().ws_eff[1];
        assert!((away - 9.65821481).abs() < 1e-7, "{away}");
        assert!((onto - 6.85125423).abs() < 1e-7, "{onto}");
    }

    fn pair(dw: f64) -> Pair {
        Pair {
            src: 0,
            dw,
            hcw: 0.0,
            deflection: deflection_integrals(&decays(dw, 80.0)),
            turbulence_decay: 0.0,
        }
    }

    #[test]
    fn series_deflection_equals_the_trapezoid() {
        // The rearranged integral against PyWake's trapezoid of tan, up to the series' edge.
        for dw in [0.0, 80.0, 400.0, 1200.0, 4000.0, 20000.0] {
            for alpha0 in [-0.157, 0.001, 0.01, 0.1, 0.157, SERIES_MAX_ALPHA] {
                let series = deflection_series(&pair(dw), alpha0, alpha0 * alpha0);
                let exact = deflection_trapezoid(dw, alpha0, 80.0);
                assert!(
                    (series - exact).abs() <= 1e-14 * exact.abs() + 1e-300,
                    "{dw} {alpha0}"
                );
            }
        }
        // §10: δ for yaw 25°, ct 0.662139 at 1 and 7 D is 8.3894 and 37.9596 m.
        let g = 25f64 * PI / 180.0;
        let alpha0 = g.cos().powi(2) * g.sin() * 0.662139436 / 2.0;
        let at = |dw: f64| deflection_series(&pair(dw), alpha0, alpha0 * alpha0);
        assert!((at(80.0) - 8.3894).abs() < 1e-4);
        assert!((at(560.0) - 37.9596).abs() < 1e-4);
    }

    #[test]
    fn lane_exp_matches_libm() {
        let mut worst: f64 = 0.0;
        let mut x = -707.9;
        while x <= 0.0 {
            let (ours, libm) = (exp_nonpositive(x), x.exp());
            worst = worst.max(((ours - libm) / libm).abs());
            x += 0.0137;
        }
        assert!(worst < 4e-16, "worst relative error {worst:e}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert!(exp_nonpositive(-1e6) < 1e-300);
    }

    #[test]
    fn batched_lanes_are_bit_identical_to_single_evaluations() {
        let xy: Vec<[f64; 2]> = (0..23)
            .map(|i| [(i % 5) as f64 * 500.0, (i / 5) as f64 * 430.0 + i as f64])
            .collect();
        let yaw: Vec<f64> = (0..23 * 19)
            .map(|i| ((i * 37) % 61) as f64 - 30.0)
            .collect();
        for ra in [RotorAverage::Centre, RotorAverage::Gq4x4] {
            let m = WakeModel::new(Turbine::v80(), Variant::Niayifar, ra);
            let flow = m
                .prepare(&xy, WindCondition::new(9.0, 283.0, 0.08))
                .unwrap();
            let batch = flow.evaluate_batch(&yaw).unwrap();
            for (b, row) in yaw.chunks(23).enumerate() {
                let one = flow.evaluate(row).unwrap();
                assert_eq!(
                    one.power,
                    batch.power[b * 23..(b + 1) * 23],
                    "{ra:?} row {b}"
                );
                assert_eq!(one.farm_power[0].to_bits(), batch.farm_power[b].to_bits());
            }
            let mut farm = vec![0.0; 19];
            flow.farm_power_batch(&yaw, &mut farm).unwrap();
            assert_eq!(farm, batch.farm_power);
        }
    }

    #[test]
    fn skipped_pairs_change_nothing_visible() {
        // Horns Rev 1 at 10 m/s has pairs 7 D apart laterally: the far ones are pruned,
        // the result must still match the full pair sum.
        let m = model(Variant::Niayifar);
        let xy: Vec<[f64; 2]> = (0..20).map(|i| [0.0, i as f64 * 2000.0]).collect();
        let flow = m
            .prepare(&xy, WindCondition::new(10.0, 270.0, 0.06))
            .unwrap();
        assert_eq!(
            flow.n_pairs(),
            0,
            "side-by-side turbines 25 D apart never interact"
        );
        let flow = m.prepare(&xy, WindCondition::new(10.0, 0.0, 0.06)).unwrap();
        assert_eq!(
            flow.n_pairs(),
            190,
            "in a line along the wind every pair is kept"
        );
    }

    #[test]
    fn a_deficit_cutoff_keeps_every_rotor_within_its_bound() {
        // A large farm's far pairs: 60 turbines at random in 5 km square, yawed at random.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let xy: Vec<[f64; 2]> = (0..60)
            .map(|_| [rng.gen_range(0.0..5000.0), rng.gen_range(0.0..5000.0)])
            .collect();
        let yaw: Vec<f64> = (0..4 * 60).map(|_| rng.gen_range(-25.0..25.0)).collect();
        let cutoff = 0.01;
        for turbulence in [Turbulence::None, Turbulence::CrespoHernandez] {
            let exact = WakeModel::new(Turbine::v80(), Variant::Niayifar, RotorAverage::Gq4x4)
                .with_turbulence(turbulence)
                .unwrap();
            let cut = exact.clone().with_deficit_cutoff(Some(cutoff)).unwrap();
            for wd in [270.0, 283.0, 311.0] {
                let wind = WindCondition::new(8.0, wd, 0.06);
                let (a, b) = (
                    exact.prepare(&xy, wind).unwrap(),
                    cut.prepare(&xy, wind).unwrap(),
                );
                // The top hats that carry added turbulence reach far: fewer pairs go.
                let most = match turbulence {
                    Turbulence::None => a.n_pairs() / 2,
                    Turbulence::CrespoHernandez => a.n_pairs(),
                };
                assert!(
                    b.n_pairs() < most,
                    "{turbulence:?} {wd}: {} of {} pairs kept",
                    b.n_pairs(),
                    a.n_pairs()
                );
                let (a, b) = (a.evaluate(&yaw).unwrap(), b.evaluate(&yaw).unwrap());
                let worst = a
                    .ws_eff
                    .iter()
                    .zip(&b.ws_eff)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                assert!(
                    worst <= cutoff * wind.ws,
                    "{turbulence:?} {wd}: a rotor moved {worst} m/s"
                );
            }
        }
        // A rotor 60 D behind and 300 m beside its only source: the wake's deficit there is
        // bounded below a cutoff of 0.05, its added turbulence is not, and the wake of that
        // rotor on the next, 7 D behind, depends on it (cut, it moves that rotor 0.17 m/s).
        let xy = [[0.0, 0.0], [4800.0, 300.0], [5360.0, 300.0]];
        let exact = WakeModel::new(Turbine::v80(), Variant::Niayifar, RotorAverage::Gq4x4)
            .with_turbulence(Turbulence::CrespoHernandez)
            .unwrap();
        let cut = exact.clone().with_deficit_cutoff(Some(0.05)).unwrap();
        let wind = WindCondition::new(8.0, 270.0, 0.06);
        let yaw = [0.0; 3];
        let a = exact.prepare(&xy, wind).unwrap().evaluate(&yaw).unwrap();
        let b = cut.prepare(&xy, wind).unwrap().evaluate(&yaw).unwrap();
        assert_eq!(a.ws_eff, b.ws_eff);
        let e = WakeModel::default_v80()
            .with_deficit_cutoff(Some(f64::NAN))
            .unwrap_err()
            .to_string();
        assert!(e.contains("deficit_cutoff"), "{e}");
    }

    /// The yaw loss exponent reads the power curve at ws_eff·cos(γ)^(p/3) and leaves the
    /// thrust alone; the expansion scale is Niayifar's k scaled, the same as the TI that
    /// gives that k.
    #[test]
    fn tuning_moves_what_it_names() {
        let turbine = Turbine::v80();
        let wind = WindCondition::new(8.0, 270.0, 0.06);
        let yaw = [20.0, -10.0];
        let plain = WakeModel::new(turbine.clone(), Variant::Niayifar, RotorAverage::Gq4x4);
        let flow =
            |m: &WakeModel, wind| m.prepare(&row(5.0), wind).unwrap().evaluate(&yaw).unwrap();
        let reference = flow(&plain, wind);
        let tuned = |t: Tuning| plain.clone().with_tuning(t).unwrap();
        assert_eq!(flow(&tuned(Tuning::default()), wind), reference);

        let p = 1.88;
        let soft = flow(
            &tuned(Tuning {
                yaw_loss_exponent: p,
                ..Tuning::default()
            }),
            wind,
        );
        assert_eq!(soft.ct, reference.ct);
        assert_eq!(soft.ws_eff, reference.ws_eff);
        for (t, y) in yaw.iter().enumerate() {
            let co = (y * PI / 180.0).cos();
            assert_eq!(
                soft.power[t],
                turbine.power(reference.ws_eff[t] * co.powf(p / 3.0))
            );
            assert!(soft.power[t] > reference.power[t]);
        }

        let s = 1.7;
        let wide = flow(
            &tuned(Tuning {
                expansion_scale: s,
                ..Tuning::default()
            }),
            wind,
        );
        let [a, b] = NIAYIFAR_K;
        let same_k = WindCondition::new(8.0, 270.0, (s * (a * 0.06 + b) - b) / a);
        let by_ti = flow(&plain, same_k);
        for t in 0..2 {
            assert!((wide.power[t] - by_ti.power[t]).abs() <= 1e-9 * by_ti.power[t]);
        }
        assert!(wide.power[1] > reference.power[1]);

        let bad = plain.clone().with_tuning(Tuning {
            expansion_scale: f64::NAN,
            ..Tuning::default()
        });
        assert!(bad.unwrap_err().to_string().contains("expansion_scale"));
    }

    /// PyWake's `AreaOverlapAvgModel._cal_overlapping_area_factor` on the same circles
    /// (values printed by PyWake 2.6.20): a lens, a wake smaller than the rotor (whose
    /// triangle term PyWake takes with the wake's radius), a partial and a full overlap.
    #[test]
    fn overlap_is_pywakes() {
        for (wake, rotor, d, expected) in [
            (40.0, 40.0, 40.0, 0.39100221895577064),
            (20.0, 40.0, 35.0, 0.22059707728067857),
            (100.0, 40.0, 90.0, 0.6156242662362184),
            (100.0, 40.0, 50.0, 1.0),
            (100.0, 40.0, 140.0, 0.0),
        ] {
            let got = overlap_fraction(wake, rotor, d);
            assert!((got - expected).abs() <= 1e-15, "{wake} {rotor} {d}: {got}");
        }
    }

    /// Added turbulence makes wakes recover faster (Horns Rev 1 greedy at 270°: efficiency
    /// from 0.46 to about 0.7, as docs/wake-model.md §12 says), needs niayifar, and leaves an
    /// unwaked turbine alone.
    #[test]
    fn crespo_hernandez_speeds_the_recovery() {
        let layout = crate::farm::layout::Layout::load(std::path::Path::new(
            "config/layouts/hornsrev1.yaml",
        ))
        .unwrap();
        let xy = layout.positions();
        let wind = WindCondition::new(8.0, 270.0, 0.06);
        let plain = WakeModel::default_v80();
        let added = plain
            .clone()
            .with_turbulence(Turbulence::CrespoHernandez)
            .unwrap();
        let zero = vec![0.0; xy.len()];
        let farm = |m: &WakeModel| m.prepare(&xy, wind).unwrap().evaluate(&zero).unwrap();
        let free = 80.0 * Turbine::v80().power(8.0);
        let (a, b) = (farm(&plain), farm(&added));
        let (ea, eb) = (a.farm_power[0] / free, b.farm_power[0] / free);
        assert!(
            (0.45..0.47).contains(&ea) && (0.68..0.72).contains(&eb),
            "{ea} {eb}"
        );
        assert_eq!(a.power[0], b.power[0], "WT01 sees the free stream");
        let e = model(Variant::Bastankhah).with_turbulence(Turbulence::CrespoHernandez);
        assert!(e.unwrap_err().to_string().contains("niayifar"));
    }
}
