//! Random farm layouts in PLayGen's four styles (NREL's Plant Layout Generator, as described in
//! `shared/reference/PLAYGEN.md`): cluster, single string, multiple string, parallel string;
//! and regular grids, which are not PLayGen's but how most offshore farms are built.
//!
//! The behaviour and the distributions are PLayGen's; the random stream is ours. Every draw
//! comes from one `ChaCha8Rng` in a fixed order, so a seed gives the same layout on every
//! machine. Distances are in metres, spacings are drawn in rotor diameters D.
//!
//! Two deliberate choices:
//! - The cluster style keeps PLayGen's "parent at the origin" quirk: for i % 3 ≠ 1 the
//!   candidate ring is centred on point i itself, which is still (0, 0), not on point i − 1.
//!   It shapes the blobs, and the measured distributions we check against include it.
//! - [`generate`] applies the project's acceptance limits (nearest-neighbour spacing 2–15 D,
//!   extent at most 150 D) and redraws a layout that misses them; [`generate_unfiltered`] is
//!   PLayGen's raw behaviour.

use std::f64::consts::PI;

use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::limits;

/// The four PLayGen layout styles, and regular grids.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Style {
    Cluster,
    SingleString,
    MultipleString,
    ParallelString,
    /// Not PLayGen's: rows and columns at fixed spacings, as Horns Rev 1 (8 × 10 at 7 D).
    Grid,
}

impl Style {
    pub const ALL: [Style; 5] = [
        Style::Cluster,
        Style::SingleString,
        Style::MultipleString,
        Style::ParallelString,
        Style::Grid,
    ];

    /// The paper's training farms are drawn from these.
    pub const PLAYGEN: [Style; 4] = [
        Style::Cluster,
        Style::SingleString,
        Style::MultipleString,
        Style::ParallelString,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Style::Cluster => "cluster",
            Style::SingleString => "single-string",
            Style::MultipleString => "multiple-string",
            Style::ParallelString => "parallel-string",
            Style::Grid => "grid",
        }
    }

    /// A stable code for datasets (0..=4, in [`Style::ALL`] order).
    pub fn code(self) -> u8 {
        Style::ALL.iter().position(|s| *s == self).expect("listed") as u8
    }

    /// PLayGen's own turbine-count distribution for the style: (min, max, mean, sd); a grid
    /// takes the cluster's.
    fn playgen_count(self) -> (f64, f64, f64, f64) {
        match self {
            Style::SingleString => (25.0, 100.0, 50.0, 20.0),
            _ => (25.0, 200.0, 125.0, 50.0),
        }
    }
}

/// How many turbines a generated farm has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TurbineCount {
    Exactly(usize),
    /// Uniform in [min, max] (the project's default is 2..=100, as in the paper).
    Uniform(usize, usize),
    /// PLayGen's truncated lognormal for the style.
    PlayGen,
}

impl TurbineCount {
    /// Refuses counts outside 2..=[`limits::MAX_GENERATED_TURBINES`], naming the option.
    pub fn validate(&self) -> Result<()> {
        self.validate_up_to(limits::MAX_GENERATED_TURBINES)
    }

    /// Refuses counts outside 2..=`max`, naming the option.
    fn validate_up_to(&self, max: u64) -> Result<()> {
        match *self {
            TurbineCount::Exactly(n) => limits::check_count("turbines", n as u64, 2, max),
            TurbineCount::Uniform(lo, hi) => {
                limits::check_count("min_turbines", lo as u64, 2, max)?;
                limits::check_count("max_turbines", hi as u64, 2, max)?;
                if lo > hi {
                    return Err(Error::invalid(
                        "min_turbines",
                        format!("{lo} is above max_turbines {hi}"),
                    ));
                }
                Ok(())
            }
            TurbineCount::PlayGen => Ok(()),
        }
    }
}

impl std::fmt::Display for TurbineCount {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TurbineCount::Exactly(n) => write!(f, "{n}"),
            TurbineCount::Uniform(lo, hi) => write!(f, "{lo} to {hi}"),
            TurbineCount::PlayGen => write!(f, "PLayGen's number of"),
        }
    }
}

/// The acceptance limits for generated farms (PLAYGEN.md, "Choices for this project").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Smallest allowed nearest-neighbour distance [D].
    pub min_spacing: f64,
    /// Largest allowed nearest-neighbour distance of any turbine [D].
    pub max_spacing: f64,
    /// Largest allowed distance between any two turbines [D].
    pub max_extent: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            min_spacing: 2.0,
            max_spacing: 15.0,
            max_extent: 150.0,
        }
    }
}

/// Layouts drawn before [`generate`] gives up on a style and turbine count.
pub const MAX_ATTEMPTS: usize = 500;

/// PLayGen's range for a layout's spacing [D], drawn uniformly once per layout.
pub const PLAYGEN_SPACING: [f64; 2] = [2.5, 7.0];

/// Checks that a spacing range [D] is LO < HI and within the acceptance limits' spacings, so
/// the layouts drawn from it can pass them.
pub fn check_spacing(spacing: [f64; 2], limits: &Limits) -> Result<()> {
    let [lo, hi] = spacing;
    if !(limits.min_spacing <= lo && lo < hi && hi <= limits.max_spacing) {
        return Err(Error::invalid(
            "spacing",
            format!(
                "[{lo}, {hi}] D must be LO < HI within the accepted {}–{} D",
                limits.min_spacing, limits.max_spacing
            ),
        ));
    }
    Ok(())
}

/// Draws a layout (positions in metres, centred on the turbine mean) that meets `limits`, its
/// spacing drawn from `spacing` [D] ([`PLAYGEN_SPACING`] for PLayGen's layouts).
pub fn generate(
    rng: &mut ChaCha8Rng,
    style: Style,
    count: TurbineCount,
    diameter: f64,
    spacing: [f64; 2],
    limits: &Limits,
) -> Result<Vec<[f64; 2]>> {
    check_spacing(spacing, limits)?;
    limits::POSITIVE.check("max_extent", limits.max_extent)?;
    // A grid is drawn in one pass, however large: it may have as many turbines as any farm.
    match style {
        Style::Grid => count.validate_up_to(limits::MAX_TURBINES)?,
        _ => count.validate()?,
    }
    for _ in 0..MAX_ATTEMPTS {
        let xy = generate_unfiltered(rng, style, count, diameter, spacing);
        let stats = LayoutStats::of(&xy, diameter);
        if stats.min_spacing >= limits.min_spacing
            && stats.max_spacing <= limits.max_spacing
            && stats.extent <= limits.max_extent
        {
            return Ok(xy);
        }
    }
    Err(Error::invalid(
        "layout",
        format!(
            "no {} layout of {count} turbines met the limits (spacing {}–{} D, extent ≤ {} D) in {MAX_ATTEMPTS} draws",
            style.as_str(),
            limits.min_spacing,
            limits.max_spacing,
            limits.max_extent
        ),
    ))
}

/// PLayGen's behaviour with no acceptance filter.
pub fn generate_unfiltered(
    rng: &mut ChaCha8Rng,
    style: Style,
    count: TurbineCount,
    diameter: f64,
    spacing: [f64; 2],
) -> Vec<[f64; 2]> {
    let n = match count {
        TurbineCount::Exactly(n) => n,
        TurbineCount::Uniform(lo, hi) => rng.gen_range(lo..=hi),
        TurbineCount::PlayGen => {
            let (a, b, mu, sd) = style.playgen_count();
            truncated_lognormal(rng, a, b, mu, sd)
        }
    };
    let spacing = diameter * rng.gen_range(spacing[0]..spacing[1]);
    let mut xy = match n {
        0 => Vec::new(),
        1 => vec![[0.0, 0.0]],
        _ => match style {
            Style::Cluster => cluster(rng, n, spacing),
            Style::SingleString => single_string(rng, n, spacing),
            Style::MultipleString => multiple_string(rng, n, spacing, diameter),
            Style::ParallelString => parallel_string(rng, n, spacing),
            Style::Grid => grid(rng, n, spacing),
        },
    };
    centre(&mut xy);
    xy
}

/// Nearest-neighbour and extent figures of a layout, in rotor diameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayoutStats {
    pub min_spacing: f64,
    pub median_spacing: f64,
    pub max_spacing: f64,
    /// The largest distance between two turbines.
    pub extent: f64,
}

impl LayoutStats {
    pub fn of(xy: &[[f64; 2]], diameter: f64) -> Self {
        let mut nn = nearest_neighbour(xy);
        nn.sort_by(f64::total_cmp);
        let extent = xy
            .iter()
            .enumerate()
            .flat_map(|(i, a)| xy[i + 1..].iter().map(move |b| dist(*a, *b)))
            .fold(0.0, f64::max);
        let d = diameter;
        match nn.len() {
            0 => LayoutStats {
                min_spacing: f64::INFINITY,
                median_spacing: f64::INFINITY,
                max_spacing: 0.0,
                extent: 0.0,
            },
            k => LayoutStats {
                min_spacing: nn[0] / d,
                median_spacing: median(&nn) / d,
                max_spacing: nn[k - 1] / d,
                extent: extent / d,
            },
        }
    }
}

/// The median of sorted values (mean of the middle two for an even count, as numpy does).
pub fn median(sorted: &[f64]) -> f64 {
    let k = sorted.len();
    if k % 2 == 1 {
        sorted[k / 2]
    } else {
        0.5 * (sorted[k / 2 - 1] + sorted[k / 2])
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Each turbine's distance to its nearest neighbour [m] (empty for fewer than two).
pub fn nearest_neighbour(xy: &[[f64; 2]]) -> Vec<f64> {
    if xy.len() < 2 {
        return Vec::new();
    }
    xy.iter()
        .enumerate()
        .map(|(i, a)| {
            xy.iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, b)| dist(*a, *b))
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

pub(crate) fn centre(xy: &mut [[f64; 2]]) {
    if xy.is_empty() {
        return;
    }
    let n = xy.len() as f64;
    let mx = xy.iter().map(|p| p[0]).sum::<f64>() / n;
    let my = xy.iter().map(|p| p[1]).sum::<f64>() / n;
    for p in xy {
        p[0] -= mx;
        p[1] -= my;
    }
}

/// numpy's `uniform(low, high)`: also defined when low > high.
fn uniform(rng: &mut ChaCha8Rng, low: f64, high: f64) -> f64 {
    low + (high - low) * rng.gen::<f64>()
}

/// A normal draw truncated to [lo, hi] (same law as PLayGen's inverse-CDF sampling).
fn truncated_normal(rng: &mut ChaCha8Rng, mean: f64, sd: f64, lo: f64, hi: f64) -> f64 {
    let normal = Normal::new(mean, sd).expect("finite sd");
    loop {
        let v = normal.sample(rng);
        if (lo..=hi).contains(&v) {
            return v;
        }
    }
}

/// PLayGen's turbine count: a lognormal with arithmetic mean `mu` and sd `sigma`, truncated
/// to [a, b] in log space, rounded.
fn truncated_lognormal(rng: &mut ChaCha8Rng, a: f64, b: f64, mu: f64, sigma: f64) -> usize {
    let mu_n = (mu * mu / (mu * mu + sigma * sigma).sqrt()).ln();
    let sigma_n = (1.0 + sigma * sigma / (mu * mu)).ln().sqrt();
    truncated_normal(rng, mu_n, sigma_n, a.ln(), b.ln())
        .exp()
        .round() as usize
}

/// Break sizes along a string of n turbines.
fn random_breaks(rng: &mut ChaCha8Rng, n: usize) -> Vec<usize> {
    if n < 5 {
        return Vec::new();
    }
    let root = (n as f64).sqrt().floor() as usize;
    let count = rng.gen_range(0..root);
    (0..count).map(|_| rng.gen_range(1..root)).collect()
}

/// One string of n turbines along x in [−1, 1], rotated by theta and scaled by r.
fn string(
    rng: &mut ChaCha8Rng,
    n: usize,
    r: f64,
    theta: f64,
    breaks: &[usize],
    noise: f64,
) -> Vec<[f64; 2]> {
    let mut occupied = vec![true; n];
    for &b in breaks {
        let at = rng.gen_range(0..occupied.len());
        occupied.splice(at..at, std::iter::repeat_n(false, b));
    }
    let m = occupied.len();
    // A random-walk bridge: cumulative steps of {−0.01, 0, +0.01}·noise, every tenth kept,
    // pinned to zero at both ends.
    let mut walk = Vec::with_capacity(m);
    let mut sum = 0.0;
    for k in 0..10 * m {
        sum += [-0.01 * noise, 0.0, 0.01 * noise][rng.gen_range(0..3)];
        if k % 10 == 0 {
            walk.push(sum);
        }
    }
    let first = walk[0];
    let last = walk[m - 1] - first;
    let (c, s) = (theta.cos(), theta.sin());
    (0..m)
        .filter(|&k| occupied[k])
        .map(|k| {
            let t = if m > 1 {
                k as f64 / (m - 1) as f64
            } else {
                0.5
            };
            let x = -1.0 + 2.0 * t;
            let y = walk[k] - first - last * t;
            [r * (c * x - s * y), r * (s * x + c * y)]
        })
        .collect()
}

/// Every string starts with 2 turbines; the rest go to random strings below the cap of
/// 0.75·n (a lone string, possible for tiny farms, takes them all).
fn distribute(rng: &mut ChaCha8Rng, n: usize, strings: usize) -> Vec<usize> {
    let cap = if strings == 1 {
        n
    } else {
        ((0.75 * n as f64) as usize).max(2)
    };
    let mut counts = vec![2; strings];
    let mut total = 2 * strings;
    while total < n {
        let i = rng.gen_range(0..strings);
        if counts[i] < cap {
            counts[i] += 1;
            total += 1;
        }
    }
    counts.sort_unstable_by(|a, b| b.cmp(a));
    counts
}

/// String count for n turbines: `int(Normal(mean, 1))`, at least 2, at most n/2.
fn string_count(rng: &mut ChaCha8Rng, n: usize, mean: f64) -> usize {
    let s = Normal::new(mean, 1.0).expect("sd 1").sample(rng) as i64;
    (s.max(2) as usize).min(n / 2).max(1)
}

fn cluster(rng: &mut ChaCha8Rng, n: usize, d: f64) -> Vec<[f64; 2]> {
    let root = (n as f64).sqrt();
    let extra =
        (Normal::new(root, root).expect("sd > 0").sample(rng) as i64).unsigned_abs() as usize;
    let total = n + extra;
    let mut pts = vec![[0.0, 0.0]; total];
    for i in 1..total {
        // The quirk kept on purpose: for i % 3 ≠ 1 the "parent" is point i, still at the origin.
        let mut parent = if i % 3 == 1 { rng.gen_range(0..i) } else { i };
        let mut rejections = 0;
        loop {
            let alpha = rng.gen_range(0.0..2.0 * PI);
            let r = rng.gen_range(0.95 * d..1.05 * d);
            let base = pts[parent];
            let cand = [base[0] + r * alpha.cos(), base[1] + r * alpha.sin()];
            if pts[..i].iter().all(|p| dist(*p, cand) >= 0.95 * d) {
                pts[i] = cand;
                break;
            }
            rejections += 1;
            if rejections > 10 {
                parent = rng.gen_range(0..i);
            }
        }
    }
    pts.shuffle(rng);
    pts.truncate(n);
    pts
}

fn single_string(rng: &mut ChaCha8Rng, n: usize, d: f64) -> Vec<[f64; 2]> {
    let theta = rng.gen_range(0.0..2.0 * PI);
    let breaks = random_breaks(rng, n);
    let noise = rng.gen_range(0.25..0.5);
    let r = 0.48 * d * (n + breaks.iter().sum::<usize>()) as f64;
    string(rng, n, r, theta, &breaks, noise)
}

fn multiple_string(rng: &mut ChaCha8Rng, n: usize, d: f64, diameter: f64) -> Vec<[f64; 2]> {
    let theta = rng.gen_range(0.0..2.0 * PI);
    let strings = string_count(rng, n, (n as f64).sqrt());
    let counts = distribute(rng, n, strings);
    let mut half_x = rng.gen_range(d..8.0 * diameter);
    let mut half_y = rng.gen_range(d..8.0 * diameter);
    let scale = 0.8 * (n as f64).sqrt() * (strings as f64).sqrt();
    let mut farm: Vec<[f64; 2]> = Vec::with_capacity(n);
    let mut min_internal = f64::INFINITY;
    for &k in &counts {
        let breaks = random_breaks(rng, k);
        let noise = rng.gen_range(0.25..0.75);
        let r = 0.46 * d * (k + breaks.iter().sum::<usize>()) as f64;
        let angle = theta + truncated_normal(rng, 0.0, 0.5, -0.56, 0.56);
        let s = string(rng, k, r, angle, &breaks, noise);
        min_internal = min_internal.min(
            nearest_neighbour(&s)
                .into_iter()
                .fold(f64::INFINITY, f64::min),
        );
        let mut failures = 0;
        loop {
            let (dx, dy) = (scale * half_x, scale * half_y);
            let cx = uniform(rng, -dx + r, dx - r);
            let cy = uniform(rng, -dy + r, dy - r);
            let placed: Vec<[f64; 2]> = s.iter().map(|p| [p[0] + cx, p[1] + cy]).collect();
            let clear = farm.is_empty()
                || placed
                    .iter()
                    .all(|p| farm.iter().all(|q| dist(*p, *q) >= min_internal - 1e-6));
            if clear {
                farm.extend(placed);
                break;
            }
            failures += 1;
            if failures % 100 == 0 {
                half_x += diameter;
                half_y += diameter;
            }
        }
    }
    farm
}

fn parallel_string(rng: &mut ChaCha8Rng, n: usize, d: f64) -> Vec<[f64; 2]> {
    let theta = rng.gen_range(0.0..2.0 * PI);
    let strings = string_count(rng, n, (n as f64).sqrt() / 2.0);
    let mut counts = distribute(rng, n, strings);
    counts.shuffle(rng);
    let breaks: Vec<Vec<usize>> = counts.iter().map(|&k| random_breaks(rng, k)).collect();
    let slots: Vec<usize> = counts
        .iter()
        .zip(&breaks)
        .map(|(k, b)| k + b.iter().sum::<usize>())
        .collect();
    let r_max = 0.48 * d * *slots.iter().max().expect("≥ 1 string") as f64;
    let offset_step: f64 = rng.gen_range(1.0..3.5);
    let half_normal = Normal::new(0.0f64, 0.5).expect("sd > 0");
    let mut farm: Vec<[f64; 2]> = Vec::with_capacity(n);
    for ((&k, b), &m) in counts.iter().zip(&breaks).zip(&slots) {
        let noise = rng.gen_range(0.25..0.75);
        let r = 0.48 * d * m as f64;
        let mut s = string(rng, k, r, 0.0, b, noise);
        let shift = uniform(rng, r / 2.0 - r_max, r_max - r / 2.0);
        for p in &mut s {
            p[0] += shift;
        }
        if !farm.is_empty() {
            let gap = d * (offset_step + half_normal.sample(rng).abs());
            let top = s.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
            let floor = farm.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
            for p in &mut s {
                p[1] += floor - gap - top;
            }
        }
        farm.extend(s);
        let floor = farm.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        for p in &mut farm {
            p[1] -= floor;
        }
    }
    let (c, s) = (theta.cos(), theta.sin());
    farm.iter()
        .map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]])
        .collect()
}

/// Rows of columns `d` apart, the rows d·U(1, 1.6) apart and shifted along each other by a
/// skew of up to ±20° (Horns Rev 1's is about 7°), the last row part-filled; the columns per
/// row set by an aspect ratio U(0.5, 2), the whole turned at random.
fn grid(rng: &mut ChaCha8Rng, n: usize, d: f64) -> Vec<[f64; 2]> {
    let aspect: f64 = rng.gen_range(0.5..2.0);
    let columns = ((n as f64 * aspect).sqrt().round() as usize).clamp(1, n);
    let row_gap = d * rng.gen_range(1.0..1.6);
    let shear = rng.gen_range(-20f64..20.0).to_radians().tan();
    let theta = rng.gen_range(0.0..2.0 * PI);
    let (c, s) = (theta.cos(), theta.sin());
    (0..n)
        .map(|k| {
            let (row, column) = ((k / columns) as f64, (k % columns) as f64);
            let (x, y) = (column * d + row * row_gap * shear, row * row_gap);
            [c * x - s * y, s * x + c * y]
        })
        .collect()
}
