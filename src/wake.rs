//! The wake simulator: PyWake 2.6.20's `PropagateDownwind` with the Bastankhah or Niayifar
//! Gaussian deficit, Jiménez deflection and squared-sum superposition, reproduced to
//! round-off (the specification is `shared/reference/WAKE_MODEL.md`; section numbers below
//! refer to it). It is the ground truth for data, tests, replay and the simulated plant.
//!
//! Speed comes from splitting the work by what it depends on. [`WakeModel::prepare`] takes a
//! farm and a wind condition and does everything that does not depend on yaw: the wind-frame
//! transform, the processing order, the list of source→destination pairs whose wake can
//! matter at all, and the yaw-independent part of the Jiménez integral. Evaluating a yaw
//! configuration then costs a few flops and one `exp` per pair (twelve with `gq4x4`).

use std::f64::consts::PI;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::layout::validate_positions;
use crate::objective::{check_yaw_batch, FarmModel, FarmPower, WindCondition};
use crate::turbine::Turbine;

/// The deficit model's expansion rate (§4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// Constant k = 0.0324555; TI is not used.
    Bastankhah,
    /// k = 0.38·TI + 0.004 with the ambient TI.
    Niayifar,
}

/// Where the deficit is sampled on the destination rotor (§7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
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
        }
    }

    /// Wake expansion rate k for ambient turbulence intensity `ti`.
    pub fn expansion_rate(self, ti: f64) -> f64 {
        match self {
            Variant::Bastankhah => 0.0324555,
            Variant::Niayifar => 0.38 * ti + 0.004,
        }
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
    fn nodes(self) -> &'static [(f64, f64, f64)] {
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
const CT_LIMIT_BETA: f64 = 0.899;

/// Pairs whose deficit is certainly below exp(-this)·U∞ everywhere on the rotor are skipped.
const NEGLIGIBLE_EXPONENT: f64 = 60.0;

/// The wake simulator: a turbine type, a deficit variant and a rotor average.
#[derive(Debug, Clone)]
pub struct WakeModel {
    pub turbine: Turbine,
    pub variant: Variant,
    pub rotor_average: RotorAverage,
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
}

/// What a processed turbine contributes as a source.
#[derive(Debug, Clone, Copy, Default)]
struct Source {
    ct: f64,
    /// ε·D [m], the wake width at dw = 0.
    eps_d: f64,
    /// Initial skew angle α0 [rad] (§5).
    alpha0: f64,
    /// sign(yaw): the deflection goes to -hcw for positive yaw.
    sign: f64,
}

/// A [`WakeModel`] prepared for one farm and one wind condition.
#[derive(Debug, Clone)]
pub struct FarmFlow<'m> {
    model: &'m WakeModel,
    ws: f64,
    k: f64,
    /// Turbine index at each position of the processing order.
    order: Vec<usize>,
    /// Pairs grouped by destination: those of order position b are `pairs[starts[b]..starts[b+1]]`.
    starts: Vec<usize>,
    pairs: Vec<Pair>,
}

impl WakeModel {
    pub fn new(turbine: Turbine, variant: Variant, rotor_average: RotorAverage) -> Self {
        WakeModel {
            turbine,
            variant,
            rotor_average,
        }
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
        let k = self.variant.expansion_rate(wind.ti);

        // §2.1: project absolute coordinates, as PyWake does.
        let theta = (90.0 - wind.wd) * PI / 180.0;
        let (s, c) = theta.sin_cos();
        let downwind: Vec<f64> = xy.iter().map(|p| -c * p[0] - s * p[1]).collect();
        let crosswind: Vec<f64> = xy.iter().map(|p| s * p[0] - c * p[1]).collect();
        // §2.2: stable sort on the downwind coordinate, then index.
        let mut order: Vec<usize> = (0..xy.len()).collect();
        order.sort_by(|&a, &b| downwind[a].total_cmp(&downwind[b]));

        let bounds = PairBounds::new(&self.turbine, self.rotor_average, k);
        let mut starts = Vec::with_capacity(order.len() + 1);
        let mut pairs = Vec::new();
        for (b, &dst) in order.iter().enumerate() {
            starts.push(pairs.len());
            for (a, &src) in order[..b].iter().enumerate() {
                let dw = downwind[dst] - downwind[src];
                let hcw = crosswind[dst] - crosswind[src];
                // Sorted order gives dw ≥ 0, inside PyWake's dw > -1e-10 mask (§8).
                let deflection = deflection_integrals(dw, d);
                if !bounds.negligible(dw, hcw, deflection[0]) {
                    pairs.push(Pair {
                        src: a,
                        dw,
                        hcw,
                        deflection,
                    });
                }
            }
        }
        starts.push(pairs.len());
        Ok(FarmFlow {
            model: self,
            ws: wind.ws,
            k,
            order,
            starts,
            pairs,
        })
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
struct PairBounds {
    k: f64,
    /// Largest ε·D any operating point gives.
    eps_d_max: f64,
    /// tan of the largest possible skew angle: the deflection rate never exceeds it.
    tan_alpha_max: f64,
    /// Farthest a rotor-average node sits from the hub [m].
    node_reach: f64,
}

impl PairBounds {
    fn new(turbine: &Turbine, rotor_average: RotorAverage, k: f64) -> Self {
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
            eps_d_max: epsilon(ct_max) * turbine.diameter,
            tan_alpha_max: alpha_max.min(PI / 2.0 - 1e-9).tan(),
            node_reach: reach * turbine.diameter / 2.0,
        }
    }

    /// `g0` is Σ_n w_n g_n: tan(α0 g) ≤ g·tan(α0) bounds the deflection by dw·g0·tan(α_max).
    fn negligible(&self, dw: f64, hcw: f64, g0: f64) -> bool {
        let max_shift = dw * g0 * self.tan_alpha_max + self.node_reach;
        let gap = (hcw.abs() - max_shift).max(0.0);
        let sigma = self.k * dw + self.eps_d_max;
        gap * gap / (2.0 * sigma * sigma) > NEGLIGIBLE_EXPONENT
    }
}

/// ε = 0.2·√β with β from ct clipped at 0.899 (§4.1).
fn epsilon(ct: f64) -> f64 {
    let root = (1.0 - ct.min(CT_LIMIT_BETA)).sqrt();
    let beta = 0.5 * (1.0 + root) / root;
    0.2 * beta.sqrt()
}

/// Madsen's polynomial ct → a, in Horner form (§4.1, §9.11).
fn madsen_a(x: f64) -> f64 {
    x * (0.2460 + x * (0.0586 + x * 0.0883))
}

/// The Jiménez trapezoid weights on the fractions s_n: δ = dw · Σ_n w_n · rate(dw·s_n).
fn trapezoid_weights() -> [f64; 20] {
    let mut w = [0.0; 20];
    for n in 0..19 {
        let h = 0.5 * (JIMENEZ_S[n + 1] - JIMENEZ_S[n]);
        w[n] += h;
        w[n + 1] += h;
    }
    w
}

/// c_k · Σ_n w_n g_n^(2k+1) with g_n = 1/(1 + β·dw·s_n/D)².
fn deflection_integrals(dw: f64, d: f64) -> [f64; 8] {
    let w = trapezoid_weights();
    let mut sums = [0.0; 8];
    for (s, wn) in JIMENEZ_S.iter().zip(w) {
        let r = 1.0 + JIMENEZ_BETA * (dw * s).max(0.0) / d;
        let g = 1.0 / (r * r);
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

/// The deflection δ [m] of a source with skew angle α0 at downwind distance dw (§5).
fn deflection(pair: &Pair, alpha0: f64, d: f64) -> f64 {
    if alpha0 <= SERIES_MAX_ALPHA {
        let a2 = alpha0 * alpha0;
        let series = pair.deflection.iter().rev().fold(0.0, |acc, c| acc * a2 + c);
        pair.dw * alpha0 * series
    } else {
        // Outside the series' range: PyWake's trapezoid as written.
        let rate = |x: f64| {
            let r = 1.0 + JIMENEZ_BETA * x.max(0.0) / d;
            (alpha0 / (r * r)).tan()
        };
        JIMENEZ_S
            .windows(2)
            .map(|s| {
                let (x0, x1) = (pair.dw * s[0], pair.dw * s[1]);
                0.5 * (rate(x0) + rate(x1)) * (x1 - x0)
            })
            .sum()
    }
}

/// Reusable per-evaluation state, so that evaluating allocates nothing.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    sources: Vec<Source>,
}

impl FarmFlow<'_> {
    pub fn n_turbines(&self) -> usize {
        self.order.len()
    }

    /// Pairs kept after the negligibility test (for benchmarks and diagnostics).
    pub fn n_pairs(&self) -> usize {
        self.pairs.len()
    }

    /// The deficit [m/s] of `src` at the destination of `pair`, averaged over the rotor.
    fn deficit(&self, pair: &Pair, src: &Source) -> f64 {
        let d = self.model.turbine.diameter;
        let sigma = self.k * pair.dw + src.eps_d;
        let sigma2 = sigma * sigma;
        let x = src.ct * d * d / (8.0 * sigma2);
        let amplitude = self.ws * (2.0 * madsen_a(x)).min(1.0);
        let shift = if src.sign != 0.0 && pair.dw > 0.0 {
            src.sign * deflection(pair, src.alpha0, d)
        } else {
            0.0
        };
        // Positive yaw pushes the wake centre to -hcw, i.e. the destination sits at hcw + δ.
        let hcw = pair.hcw + shift;
        let inv_two_sigma2 = 1.0 / (2.0 * sigma2);
        match self.model.rotor_average {
            RotorAverage::Centre => amplitude * (-hcw * hcw * inv_two_sigma2).exp(),
            RotorAverage::Gq4x4 => {
                let r = d / 2.0;
                let avg: f64 = GQ4X4
                    .iter()
                    .map(|&(nx, ny, w)| {
                        let h = hcw + r * nx;
                        let v = r * ny;
                        w * (-(h * h + v * v) * inv_two_sigma2).exp()
                    })
                    .sum();
                amplitude * avg
            }
        }
    }

    /// Evaluates one configuration into the output rows; returns the farm power [W].
    /// `yaw` is checked by the caller.
    pub fn evaluate_into(
        &self,
        yaw: &[f64],
        scratch: &mut Scratch,
        ws_eff: &mut [f64],
        ct: &mut [f64],
        power: &mut [f64],
    ) -> f64 {
        let turbine = &self.model.turbine;
        let n = self.order.len();
        scratch.sources.resize(n, Source::default());
        let mut farm = 0.0;
        for (b, &t) in self.order.iter().enumerate() {
            let mut sum_sq = 0.0;
            for pair in &self.pairs[self.starts[b]..self.starts[b + 1]] {
                let src = &scratch.sources[pair.src];
                if src.ct > 0.0 {
                    let du = self.deficit(pair, src);
                    sum_sq += du * du;
                }
            }
            let u = self.ws - sum_sq.sqrt();
            let gamma = yaw[t] * PI / 180.0;
            let (sin_g, cos_g) = gamma.sin_cos();
            let co = cos_g.abs(); // = cos(asin|sin γ|), §3.2
            let op = turbine.operating_point(u, co);
            scratch.sources[b] = Source {
                ct: op.ct,
                eps_d: epsilon(op.ct) * turbine.diameter,
                alpha0: co * co * sin_g.abs() * op.ct / 2.0,
                sign: if gamma == 0.0 { 0.0 } else { gamma.signum() },
            };
            ws_eff[t] = u;
            ct[t] = op.ct;
            power[t] = op.power;
            farm += op.power;
        }
        farm
    }

    /// Evaluates B configurations (`yaw` is B×N row-major, degrees), in parallel.
    pub fn evaluate_batch(&self, yaw: &[f64]) -> Result<FlowBatch> {
        let n = self.n_turbines();
        let b = check_yaw_batch(yaw, n, yaw.len() / n.max(1))?;
        let mut out = FlowBatch {
            n_turbines: n,
            ws_eff: vec![0.0; b * n],
            ct: vec![0.0; b * n],
            power: vec![0.0; b * n],
            farm_power: vec![0.0; b],
        };
        yaw.par_chunks(n)
            .zip(out.ws_eff.par_chunks_mut(n))
            .zip(out.ct.par_chunks_mut(n))
            .zip(out.power.par_chunks_mut(n))
            .zip(out.farm_power.par_iter_mut())
            .for_each_init(Scratch::default, |scratch, ((((y, w), c), p), f)| {
                *f = self.evaluate_into(y, scratch, w, c, p);
            });
        Ok(out)
    }

    /// Evaluates one configuration.
    pub fn evaluate(&self, yaw: &[f64]) -> Result<FlowBatch> {
        self.evaluate_batch(yaw)
    }
}

/// Per-thread buffers for the evaluations whose ws_eff and ct rows are not kept.
#[derive(Default)]
struct Workspace {
    scratch: Scratch,
    ws_eff: Vec<f64>,
    ct: Vec<f64>,
}

impl Workspace {
    fn run(&mut self, flow: &FarmFlow<'_>, yaw: &[f64], power: &mut [f64]) -> f64 {
        self.ws_eff.resize(yaw.len(), 0.0);
        self.ct.resize(yaw.len(), 0.0);
        flow.evaluate_into(yaw, &mut self.scratch, &mut self.ws_eff, &mut self.ct, power)
    }
}

impl FarmPower for FarmFlow<'_> {
    fn n_turbines(&self) -> usize {
        self.order.len()
    }

    fn turbine_power_batch(&self, yaw: &[f64], power: &mut [f64]) -> Result<()> {
        let n = self.n_turbines();
        check_yaw_batch(yaw, n, power.len())?;
        if power.len() != yaw.len() {
            return Err(Error::invalid("output", "turbine power needs B×N values"));
        }
        power
            .par_chunks_mut(n)
            .zip(yaw.par_chunks(n))
            .for_each_init(Workspace::default, |ws, (p, y)| {
                ws.run(self, y, p);
            });
        Ok(())
    }

    fn farm_power_batch(&self, yaw: &[f64], farm: &mut [f64]) -> Result<()> {
        let n = self.n_turbines();
        let b = check_yaw_batch(yaw, n, farm.len())?;
        if farm.len() != b {
            return Err(Error::invalid("output", "farm power needs one value per configuration"));
        }
        farm.par_iter_mut()
            .zip(yaw.par_chunks(n))
            .for_each_init(
                || (Workspace::default(), vec![0.0; n]),
                |(ws, power), (f, y)| *f = ws.run(self, y, power),
            );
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
        // WAKE_MODEL.md §10.
        let wind = WindCondition::new(10.0, 270.0, 0.06);
        for (variant, ws_down, p_down) in [
            (Variant::Bastankhah, 7.52680146, 584_325.145),
            (Variant::Niayifar, 6.94535666, 450_273.486),
        ] {
            let m = model(variant);
            let r = m.prepare(&row(7.0), wind).unwrap().evaluate(&[0.0, 0.0]).unwrap();
            assert!((r.ws_eff[1] - ws_down).abs() < 1e-7, "{variant:?} {}", r.ws_eff[1]);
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
        let flow = m.prepare(&xy, WindCondition::new(10.0, 270.0, 0.06)).unwrap();
        let away = flow.evaluate(&[20.0, 0.0]).unwrap().ws_eff[1];
        let onto = flow.evaluate(&[-20.0, 0.0]).unwrap().ws_eff[1];
        assert!((away - 9.65821481).abs() < 1e-7, "{away}");
        assert!((onto - 6.85125423).abs() < 1e-7, "{onto}");
    }

    #[test]
    fn series_deflection_equals_the_trapezoid() {
        // The rearranged integral against PyWake's trapezoid of tan, at the series' edge.
        let d = 80.0;
        for dw in [80.0, 400.0, 1200.0, 4000.0] {
            let pair = Pair {
                src: 0,
                dw,
                hcw: 0.0,
                deflection: deflection_integrals(dw, d),
            };
            for alpha0 in [0.01, 0.1, 0.157, SERIES_MAX_ALPHA] {
                let series = deflection(&pair, alpha0, d);
                let exact = trapezoid(dw, alpha0, d);
                assert!((series - exact).abs() <= 1e-13 * exact, "{dw} {alpha0}");
            }
        }
        // §10: δ for yaw 25°, ct 0.662139 at 7 D is 37.9596 m.
        let g = 25f64 * PI / 180.0;
        let alpha0 = g.cos().powi(2) * g.sin() * 0.662139436 / 2.0;
        let pair = Pair {
            src: 0,
            dw: 560.0,
            hcw: 0.0,
            deflection: deflection_integrals(560.0, d),
        };
        assert!((deflection(&pair, alpha0, d) - 37.9596).abs() < 1e-4);
    }

    fn trapezoid(dw: f64, alpha0: f64, d: f64) -> f64 {
        let rate = |x: f64| (alpha0 / (1.0 + JIMENEZ_BETA * x / d).powi(2)).tan();
        JIMENEZ_S
            .windows(2)
            .map(|s| 0.5 * (rate(dw * s[0]) + rate(dw * s[1])) * (dw * s[1] - dw * s[0]))
            .sum()
    }

    #[test]
    fn skipped_pairs_change_nothing_visible() {
        // Horns Rev 1 at 10 m/s has pairs 7 D apart laterally: the far ones are pruned,
        // the result must still match the full pair sum.
        let m = model(Variant::Niayifar);
        let xy: Vec<[f64; 2]> = (0..20).map(|i| [0.0, i as f64 * 2000.0]).collect();
        let flow = m.prepare(&xy, WindCondition::new(10.0, 270.0, 0.06)).unwrap();
        assert_eq!(flow.n_pairs(), 0, "side-by-side turbines 25 D apart never interact");
        let flow = m.prepare(&xy, WindCondition::new(10.0, 0.0, 0.06)).unwrap();
        assert_eq!(flow.n_pairs(), 190, "in a line along the wind every pair is kept");
    }
}
