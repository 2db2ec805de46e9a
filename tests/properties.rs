//! Physical invariants of the wake simulator, checked over random farms with proptest.

use proptest::prelude::*;
use wakesteer::farm::turbine::Turbine;
use wakesteer::wake::FlowBatch;
use wakesteer::{RotorAverage, Variant, WakeModel, WindCondition};

fn models() -> Vec<WakeModel> {
    let mut out = Vec::new();
    for v in [Variant::Bastankhah, Variant::Niayifar] {
        for ra in [RotorAverage::Centre, RotorAverage::Gq4x4] {
            out.push(WakeModel::new(Turbine::v80(), v, ra));
        }
    }
    out
}

/// 2-10 turbines in a 3 km square, at least 2 D apart, with yaws and a wind condition.
fn farm() -> impl Strategy<Value = (Vec<[f64; 2]>, Vec<f64>, WindCondition)> {
    (2usize..=10)
        .prop_flat_map(|n| {
            (
                prop::collection::vec((0.0..3000.0f64, 0.0..3000.0f64), n),
                prop::collection::vec(-30.0..30.0f64, n),
                (4.0..16.0f64, 0.0..360.0f64, 0.04..0.2f64),
            )
        })
        .prop_filter("turbines at least 2 D apart", |(xy, _, _)| {
            xy.iter().enumerate().all(|(i, a)| {
                xy[i + 1..]
                    .iter()
                    .all(|b| (a.0 - b.0).hypot(a.1 - b.1) >= 160.0)
            })
        })
        .prop_map(|(xy, yaw, (ws, wd, ti))| {
            (
                xy.into_iter().map(|(x, y)| [x, y]).collect(),
                yaw,
                WindCondition::new(ws, wd, ti),
            )
        })
}

/// Effective wind speeds and powers of every turbine.
fn flow(model: &WakeModel, xy: &[[f64; 2]], yaw: &[f64], wind: WindCondition) -> FlowBatch {
    model.prepare(xy, wind).unwrap().evaluate(yaw).unwrap()
}

/// The invariances hold to rounding. Wind speeds are compared relatively. Powers are
/// compared against the model's rated power (the largest in its table), not their own
/// size: just above cut-in (773 W at 3.1 m/s in one case proptest found, a farm moved
/// 6,900 km) the power curve's slope turns a 3e-11 relative wind-speed difference into a
/// 7e-9 relative power difference.
fn assert_close(model: &WakeModel, a: &FlowBatch, b: &FlowBatch, what: &str) {
    let rated = model.turbine.rated_power();
    for (i, (x, y)) in a.ws_eff.iter().zip(&b.ws_eff).enumerate() {
        assert!(
            (x - y).abs() <= 1e-9 * x.abs().max(y.abs()),
            "{what}: turbine {i}: wind speed {x} vs {y} m/s"
        );
    }
    for (i, (x, y)) in a.power.iter().zip(&b.power).enumerate() {
        assert!(
            (x - y).abs() <= 1e-9 * rated,
            "{what}: turbine {i}: power {x} vs {y} W"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn one_preparation_at_other_speeds_is_a_preparation_at_each((xy, yaw, wind) in farm(),
            speeds in prop::collection::vec(0.5..30.0f64, 1..20)) {
        // Bit for bit: the speeds are lanes of the same sweep, whatever their number.
        for model in models() {
            let prepared = model.prepare(&xy, wind).unwrap();
            let rows: Vec<f64> = speeds.iter().flat_map(|_| yaw.iter().copied()).collect();
            let batch = prepared.evaluate_speeds(&speeds, &rows).unwrap();
            for (r, &ws) in speeds.iter().enumerate() {
                let alone = flow(&model, &xy, &yaw, WindCondition { ws, ..wind });
                let n = xy.len();
                prop_assert_eq!(&batch.power[r * n..(r + 1) * n], &alone.power[..]);
                prop_assert_eq!(&batch.ws_eff[r * n..(r + 1) * n], &alone.ws_eff[..]);
                prop_assert_eq!(batch.farm_power[r], alone.farm_power[0]);
            }
        }
    }

    #[test]
    fn permuting_turbines_permutes_powers((xy, yaw, wind) in farm(), seed in any::<u64>()) {
        let n = xy.len();
        let mut perm: Vec<usize> = (0..n).collect();
        // A seeded Fisher-Yates shuffle.
        let mut s = seed | 1;
        for i in (1..n).rev() {
            s ^= s << 13; s ^= s >> 7; s ^= s << 17;
            perm.swap(i, (s % (i as u64 + 1)) as usize);
        }
        let xy_p: Vec<_> = perm.iter().map(|&i| xy[i]).collect();
        let yaw_p: Vec<_> = perm.iter().map(|&i| yaw[i]).collect();
        for m in models() {
            let base = flow(&m, &xy, &yaw, wind);
            let expect = FlowBatch {
                ws_eff: perm.iter().map(|&i| base.ws_eff[i]).collect(),
                power: perm.iter().map(|&i| base.power[i]).collect(),
                ..base.clone()
            };
            assert_close(&m, &flow(&m, &xy_p, &yaw_p, wind), &expect, "permutation");
        }
    }

    #[test]
    fn translating_the_layout_changes_nothing((xy, yaw, wind) in farm(),
                                              dx in -5e5..5e5f64, dy in -7e6..7e6f64) {
        let moved: Vec<_> = xy.iter().map(|p| [p[0] + dx, p[1] + dy]).collect();
        for m in models() {
            assert_close(&m, &flow(&m, &moved, &yaw, wind), &flow(&m, &xy, &yaw, wind), "translation");
        }
    }

    #[test]
    fn mirroring_across_the_wind_axis_with_flipped_yaw_changes_nothing((xy, yaw, wind) in farm()) {
        let wd = wind.wd.to_radians();
        let u = [-wd.sin(), -wd.cos()]; // downstream unit vector
        let mirrored: Vec<_> = xy.iter().map(|p| {
            let along = p[0] * u[0] + p[1] * u[1];
            [2.0 * along * u[0] - p[0], 2.0 * along * u[1] - p[1]]
        }).collect();
        let flipped: Vec<f64> = yaw.iter().map(|y| -y).collect();
        for m in models() {
            assert_close(&m, &flow(&m, &mirrored, &flipped, wind), &flow(&m, &xy, &yaw, wind), "mirror");
        }
    }

    #[test]
    fn a_lone_turbine_follows_the_power_curve(ws in 0.5..30.0f64, wd in 0.0..360.0f64,
                                              ti in 0.01..0.5f64, yaw in -40.0..40.0f64) {
        let turbine = Turbine::v80();
        let expect = turbine.operating_point(ws, (yaw * std::f64::consts::PI / 180.0).cos());
        for m in models() {
            let r = m.prepare(&[[123.0, 456.0]], WindCondition::new(ws, wd, ti)).unwrap()
                .evaluate(&[yaw]).unwrap();
            prop_assert_eq!(r.ws_eff[0], ws);
            prop_assert!((r.power[0] - expect.power).abs() <= 1e-9 * expect.power.max(1.0));
            prop_assert!((r.ct[0] - expect.ct).abs() <= 1e-12);
        }
    }

    #[test]
    fn more_spacing_never_lowers_downstream_power(ws in 4.0..16.0f64, ti in 0.04..0.2f64,
                                                  wd in 0.0..360.0f64,
                                                  s1 in 2.0..20.0f64, extra in 0.0..10.0f64) {
        // The second turbine stands s diameters straight downstream of the first.
        let wind = WindCondition::new(ws, wd, ti);
        let down = [-wd.to_radians().sin(), -wd.to_radians().cos()];
        for m in models() {
            let at = |s: f64| {
                let xy = [[0.0, 0.0], [s * 80.0 * down[0], s * 80.0 * down[1]]];
                flow(&m, &xy, &[0.0, 0.0], wind).power[1]
            };
            let (near, far) = (at(s1), at(s1 + extra));
            prop_assert!(far >= near - 1e-9, "{} D: {} W, {} D: {} W", s1, near, s1 + extra, far);
        }
    }
}

/// The case proptest found in CI: a farm moved 6,900 km north, its turbine 1 just above
/// cut-in (773 W), where the power's relative difference outgrows the wind speed's.
#[test]
fn a_farm_moved_to_utm_northings_keeps_its_powers_near_cut_in() {
    let xy = [
        [0.0, 0.0],
        [738.3957225281905, 1606.0945442321847],
        [0.0, 328.4743990668979],
        [0.0, 2209.727297073829],
        [635.4401241841505, 1756.6362860664788],
    ];
    let yaw = [0.0, 13.795275729909319, 0.0, 0.0, -2.2390115729705524];
    let wind = WindCondition::new(7.850104054191194, 330.82037077935735, 0.04);
    let moved: Vec<_> = xy
        .iter()
        .map(|p| [p[0], p[1] + 6932601.518070414])
        .collect();
    for m in models() {
        let (at_origin, moved) = (flow(&m, &xy, &yaw, wind), flow(&m, &moved, &yaw, wind));
        assert_close(&m, &moved, &at_origin, "translation");
    }
}
