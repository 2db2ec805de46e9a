//! The layout generator against PLayGen's measured distributions (PLAYGEN.md's table, 300
//! farms per style, 150 for multiple string), and the project's acceptance limits.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use wakesteer::farm::playgen::{
    generate, generate_unfiltered, median, nearest_neighbour, LayoutStats, Limits, Style,
    TurbineCount, PLAYGEN_SPACING,
};

fn quantile(sorted: &[f64], q: f64) -> f64 {
    // numpy's default (linear) percentile.
    let pos = q * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos.fract());
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

struct Measured {
    n_median: f64,
    nn_median: [f64; 3],
    nn_min: [f64; 2],
    extent_median: f64,
}

fn measure(style: Style, farms: usize, seed: u64) -> Measured {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut n, mut med, mut min, mut ext) = (vec![], vec![], vec![], vec![]);
    for _ in 0..farms {
        // PLayGen's own D = 130 m: spacings are in D, so the figures must not depend on it.
        let xy = generate_unfiltered(
            &mut rng,
            style,
            TurbineCount::PlayGen,
            130.0,
            PLAYGEN_SPACING,
        );
        let s = LayoutStats::of(&xy, 130.0);
        n.push(xy.len() as f64);
        med.push(s.median_spacing);
        min.push(s.min_spacing);
        ext.push(s.extent);
    }
    for v in [&mut n, &mut med, &mut min, &mut ext] {
        v.sort_by(f64::total_cmp);
    }
    Measured {
        n_median: median(&n),
        nn_median: [
            quantile(&med, 0.05),
            quantile(&med, 0.5),
            quantile(&med, 0.95),
        ],
        nn_min: [quantile(&min, 0.05), quantile(&min, 0.5)],
        extent_median: median(&ext),
    }
}

/// PLAYGEN.md: N median, median-NN p5/p50/p95, min-NN p5/p50, median extent (all in D).
/// (style, farms, N median, median-NN p5/p50/p95, min-NN p5/p50, median extent).
type Row = (Style, usize, f64, [f64; 3], [f64; 2], f64);

const TABLE: [Row; 4] = [
    (
        Style::Cluster,
        300,
        109.0,
        [2.68, 4.55, 6.58],
        [2.59, 4.40],
        74.0,
    ),
    (
        Style::SingleString,
        300,
        47.0,
        [2.63, 4.72, 6.65],
        [2.63, 4.67],
        206.0,
    ),
    (
        Style::MultipleString,
        150,
        110.0,
        [2.95, 4.91, 6.64],
        [2.87, 4.76],
        302.0,
    ),
    (
        Style::ParallelString,
        300,
        106.0,
        [2.66, 4.63, 6.72],
        [2.63, 4.55],
        165.0,
    ),
];

#[test]
fn distributions_match_playgen() {
    let measured: Vec<Measured> = TABLE.iter().map(|t| measure(t.0, t.1, 2024)).collect();
    for ((style, _, n_med, nn_med, nn_min, extent), m) in TABLE.into_iter().zip(measured) {
        eprintln!(
            "{:<16} N {:>5.0}  NN p5/50/95 {:.2}/{:.2}/{:.2}  min NN p5/50 {:.2}/{:.2}  extent {:.0}",
            style.as_str(), m.n_median, m.nn_median[0], m.nn_median[1], m.nn_median[2],
            m.nn_min[0], m.nn_min[1], m.extent_median
        );
        let name = style.as_str();
        assert!(
            (m.n_median - n_med).abs() <= 0.1 * n_med,
            "{name}: N median {}",
            m.n_median
        );
        for (ours, theirs) in m.nn_median.iter().zip(nn_med) {
            assert!(
                (ours - theirs).abs() <= 0.3,
                "{name}: median NN {ours:.2} vs {theirs}"
            );
        }
        for (ours, theirs) in m.nn_min.iter().zip(nn_min) {
            assert!(
                (ours - theirs).abs() <= 0.3,
                "{name}: min NN {ours:.2} vs {theirs}"
            );
        }
        // PLAYGEN.md does not define extent; ours is the largest turbine-to-turbine distance,
        // which runs 5-15 % above the table for every style.
        assert!(
            (m.extent_median - extent).abs() <= 0.2 * extent,
            "{name}: extent {}",
            m.extent_median
        );
    }
}

#[test]
fn accepted_layouts_keep_the_limits_and_the_count() {
    let limits = Limits::default();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for style in Style::ALL {
        for k in 0..66 {
            // Every tiny farm, then counts spread over the rest of 2..=100.
            let n = if k < 6 { 2 + k } else { 2 + (k * 37) % 99 };
            let xy = match generate(
                &mut rng,
                style,
                TurbineCount::Exactly(n),
                80.0,
                PLAYGEN_SPACING,
                &limits,
            ) {
                Ok(xy) => xy,
                // A single string of more than ~62 turbines cannot fit 150 D even at the
                // smallest spacing, and multiple strings near 100 rarely do: the error must
                // say so, not loop. Everything else must succeed.
                Err(e) => {
                    let infeasible = match style {
                        Style::SingleString | Style::MultipleString => n > 60,
                        _ => false,
                    };
                    assert!(infeasible, "{}: {n}: {e}", style.as_str());
                    assert!(e.to_string().contains("met the limits"), "{e}");
                    continue;
                }
            };
            assert_eq!(xy.len(), n);
            let s = LayoutStats::of(&xy, 80.0);
            assert!(
                s.min_spacing >= 2.0,
                "{}: two turbines {} D apart",
                style.as_str(),
                s.min_spacing
            );
            assert!(s.max_spacing <= 15.0 && s.extent <= 150.0);
            let (mx, my) = xy.iter().fold((0.0, 0.0), |a, p| (a.0 + p[0], a.1 + p[1]));
            assert!(
                mx.abs() < 1e-6 * n as f64 && my.abs() < 1e-6 * n as f64,
                "centred"
            );
        }
    }
}

#[test]
fn a_seed_gives_the_same_layout() {
    for style in Style::ALL {
        let draw = |seed| {
            generate(
                &mut ChaCha8Rng::seed_from_u64(seed),
                style,
                TurbineCount::Uniform(2, 60),
                80.0,
                PLAYGEN_SPACING,
                &Limits::default(),
            )
            .unwrap()
        };
        assert_eq!(draw(9), draw(9));
        assert_ne!(draw(9), draw(10));
    }
}

#[test]
fn grids_are_rows_at_one_spacing_drawn_from_the_range() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for [lo, hi] in [PLAYGEN_SPACING, [8.0, 10.0]] {
        for n in [2, 5, 17, 48, 80, 100] {
            for _ in 0..10 {
                let xy = generate(
                    &mut rng,
                    Style::Grid,
                    TurbineCount::Exactly(n),
                    80.0,
                    [lo, hi],
                    &Limits::default(),
                )
                .unwrap();
                assert_eq!(xy.len(), n);
                // Every turbine's nearest neighbour is one spacing away, but for a lone
                // turbine in the last row: the drawn spacing, or with a single column the
                // rows' 1–1.6 times that.
                let nn = nearest_neighbour(&xy);
                let d = nn.iter().copied().fold(f64::INFINITY, f64::min) / 80.0;
                assert!((lo..1.6 * hi).contains(&d), "{n}: spacing {d} D");
                let off = nn
                    .iter()
                    .filter(|&&v| (v / 80.0 - d).abs() > 1e-6 * d)
                    .count();
                assert!(off <= 1, "{n}: {off} turbines off the grid's spacing");
            }
        }
    }
}

#[test]
fn a_spacing_range_outside_the_limits_is_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    // Below the 2 D minimum, reversed, above the 15 D maximum, NaN.
    for range in [[1.0, 5.0], [6.0, 5.0], [5.0, 20.0], [f64::NAN, 5.0]] {
        let e = generate(
            &mut rng,
            Style::Grid,
            TurbineCount::Exactly(10),
            80.0,
            range,
            &Limits::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("spacing"), "{range:?}: {e}");
    }
}
