//! Yaw optimisers against the wake simulator: determinism, bounds, a brute-force check,
//! removal of unavailable turbines and budgets.

mod common;

use proptest::prelude::*;
use wakesteer::farm::turbine::Turbine;
use wakesteer::optimise::{
    optimise_farm, wake_reaches, AnytimeSettings, Budget, GaSettings, GeometricSettings, Optimiser,
    Outcome, Problem, SerialRefineSettings,
};
use wakesteer::{FarmPower, RotorAverage, Variant, WakeModel, WindCondition};

fn model() -> WakeModel {
    WakeModel::new(Turbine::v80(), Variant::Niayifar, RotorAverage::Gq4x4)
}

fn small_ga(seed: u64) -> Optimiser {
    Optimiser::Ga(GaSettings {
        population: 24,
        generations: 15,
        seed,
        ..GaSettings::default()
    })
}

fn all_optimisers() -> Vec<Optimiser> {
    vec![
        small_ga(3),
        Optimiser::SerialRefine(SerialRefineSettings::default()),
        Optimiser::Geometric(GeometricSettings::default()),
        Optimiser::Anytime(AnytimeSettings::default()),
    ]
}

/// A 3×3 grid, 5 D apart, slightly skewed so that the wind at 270° sees wakes.
fn grid() -> Vec<[f64; 2]> {
    (0..9)
        .map(|i| {
            [
                (i / 3) as f64 * 400.0,
                (i % 3) as f64 * 400.0 + (i / 3) as f64 * 30.0,
            ]
        })
        .collect()
}

fn run(
    xy: &[[f64; 2]],
    wind: WindCondition,
    opt: &Optimiser,
    bounds: (f64, f64),
    budget: Budget,
) -> Outcome {
    let m = model();
    let flow = m.prepare(xy, wind).unwrap();
    let problem = Problem {
        objective: &flow,
        xy,
        wd: wind.wd,
        rotor_diameter: 80.0,
        bounds,
        free: None,
    };
    opt.run(&problem, budget, None, false).unwrap()
}

#[test]
fn same_seed_same_result_whatever_the_thread_count() {
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    let in_pool = |threads: usize, seed: u64| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                run(
                    &grid(),
                    wind,
                    &small_ga(seed),
                    (-30.0, 30.0),
                    Budget::default(),
                )
            })
    };
    let a = in_pool(1, 7);
    let b = in_pool(2, 7);
    assert_eq!(a.yaw, b.yaw);
    assert_eq!(a.history, b.history);
    assert_eq!(a.farm_power.to_bits(), b.farm_power.to_bits());
    let c = in_pool(2, 8);
    assert_ne!(
        a.history, c.history,
        "a different seed explores differently"
    );
}

#[test]
fn two_turbine_row_matches_a_brute_force_sweep_of_the_upstream_yaw() {
    let xy = [[0.0, 0.0], [560.0, 0.0]];
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    let m = model();
    let flow = m.prepare(&xy, wind).unwrap();
    let sweep: Vec<f64> = (0..=6000)
        .flat_map(|k| [-30.0 + k as f64 * 0.01, 0.0])
        .collect();
    let mut powers = vec![0.0; 6001];
    flow.farm_power_batch(&sweep, &mut powers).unwrap();
    let brute = powers.iter().copied().fold(f64::MIN, f64::max);
    let baseline = flow.farm_power(&[0.0, 0.0]).unwrap();
    let brute_gain = brute - baseline;
    assert!(brute_gain > 0.0);
    for opt in [small_ga(1), Optimiser::Anytime(AnytimeSettings::default())] {
        let o = run(&xy, wind, &opt, (-30.0, 30.0), Budget::default());
        assert_eq!(
            o.yaw[1],
            0.0,
            "{}: the last turbine's wake reaches nobody",
            opt.name()
        );
        let gain = o.farm_power - o.baseline_farm_power;
        assert!(
            gain >= 0.995 * brute_gain,
            "{}: {gain} W vs brute force {brute_gain} W",
            opt.name()
        );
        assert!(o.farm_power <= brute + 1e-6 * brute);
    }
}

#[test]
fn unavailable_turbines_are_removed_not_just_zeroed() {
    // A row of three: with the front turbine out, its wake must vanish.
    let xy = [[0.0, 0.0], [480.0, 0.0], [960.0, 0.0]];
    let wind = WindCondition::new(9.0, 270.0, 0.07);
    let m = model();
    let opt = Optimiser::Anytime(AnytimeSettings::default());
    let r = optimise_farm(
        &m,
        &xy,
        &[false, true, true],
        wind,
        (-30.0, 30.0),
        &opt,
        Budget::default(),
        None,
        None,
    )
    .unwrap();
    assert_eq!(r.yaw[0], 0.0);
    assert_eq!(
        r.outcome.yaw.len(),
        2,
        "the optimised farm has two turbines"
    );
    let two = m.prepare(&xy[1..], wind).unwrap();
    assert_eq!(
        r.outcome.baseline_farm_power,
        two.farm_power(&[0.0, 0.0]).unwrap()
    );
    assert_eq!(r.outcome.farm_power, two.farm_power(&r.yaw[1..]).unwrap());
    let three = m.prepare(&xy, wind).unwrap();
    let with_stopped_front =
        three.farm_power(&[0.0, 0.0, 0.0]).unwrap() - three.evaluate(&[0.0; 3]).unwrap().power[0];
    assert!(
        r.outcome.baseline_farm_power > with_stopped_front,
        "a zeroed turbine would still shed a wake"
    );
    assert!(r.yaw[1] != 0.0, "the new front turbine steers");
}

#[test]
fn zero_budget_returns_the_zero_yaw_baseline() {
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    for opt in all_optimisers() {
        for budget in [
            Budget {
                evaluations: Some(0),
                seconds: None,
            },
            Budget {
                evaluations: None,
                seconds: Some(0.0),
            },
        ] {
            let o = run(&grid(), wind, &opt, (-30.0, 30.0), budget);
            assert_eq!(o.yaw, vec![0.0; 9], "{}", opt.name());
            assert_eq!(o.farm_power, o.baseline_farm_power);
            assert_eq!(o.evaluations, 1, "only the baseline");
        }
    }
}

#[test]
fn evaluation_budget_is_respected_and_best_so_far_returned() {
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    for opt in all_optimisers() {
        let o = run(
            &grid(),
            wind,
            &opt,
            (-30.0, 30.0),
            Budget {
                evaluations: Some(37),
                seconds: None,
            },
        );
        assert!(o.evaluations <= 38, "{}: {}", opt.name(), o.evaluations);
        assert!(o.farm_power >= o.baseline_farm_power);
    }
}

#[test]
fn ga_records_every_evaluated_individual() {
    let wind = WindCondition::new(10.0, 265.0, 0.08);
    let m = model();
    let xy = grid();
    let flow = m.prepare(&xy, wind).unwrap();
    let problem = Problem {
        objective: &flow,
        xy: &xy,
        wd: wind.wd,
        rotor_diameter: 80.0,
        bounds: (-30.0, 30.0),
        free: None,
    };
    let o = small_ga(2)
        .run(&problem, Budget::default(), None, true)
        .unwrap();
    assert_eq!(o.evaluated.len() as u64, o.evaluations);
    assert_eq!(o.history.len(), 16);
    assert!(
        o.history.windows(2).all(|w| w[1] >= w[0]),
        "elitism keeps the best"
    );
    for e in o.evaluated.iter().step_by(17) {
        assert_eq!(e.farm_power, flow.farm_power(&e.yaw).unwrap());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn every_optimiser_respects_the_bounds(lo in -40.0..5.0f64, width in 0.0..45.0f64,
                                           wd in 0.0..360.0f64, seed in 0u64..100) {
        let hi = lo + width;
        let wind = WindCondition::new(8.5, wd, 0.07);
        let mut opts = all_optimisers();
        opts[0] = small_ga(seed);
        let reaches = wake_reaches(&grid(), wd, 80.0);
        let rest = 0f64.clamp(lo, hi);
        let m = model();
        let rest_power = m.prepare(&grid(), wind).unwrap().farm_power(&[rest; 9]).unwrap();
        for opt in &opts {
            let o = run(&grid(), wind, opt, (lo, hi), Budget { evaluations: Some(400), seconds: None });
            for (i, y) in o.yaw.iter().enumerate() {
                prop_assert!(*y >= lo && *y <= hi, "{}: yaw[{}] = {} outside [{}, {}]", opt.name(), i, y, lo, hi);
                if !reaches[i] {
                    prop_assert_eq!(*y, rest, "{}: turbine {} waking nobody moved", opt.name(), i);
                }
            }
            prop_assert!(o.farm_power >= rest_power, "{}: worse than holding still", opt.name());
        }
    }
}

use common::wakesteer;

/// A negative number after a flag is its value: a negative wind speed is refused by name,
/// and negative yaw bounds are read.
#[test]
fn cli_reads_negative_numbers_as_values() {
    let out = wakesteer(["optimise", "--ws", "-8", "--wd", "270", "--ti", "0.06"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("invalid ws: -8"), "{stderr}");
    let out = wakesteer([
        "optimise",
        "--ws",
        "8",
        "--wd",
        "270",
        "--ti",
        "0.06",
        "--optimiser",
        "geometric",
        "--yaw-min",
        "-20",
        "--yaw-max",
        "20",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let yaw: Vec<f64> = serde_json::from_value(v["yaw"].clone()).unwrap();
    assert!(yaw.iter().all(|y| (-20.0..=20.0).contains(y)), "{yaw:?}");
    assert!(yaw.iter().any(|y| *y != 0.0), "{yaw:?}");
}

#[test]
fn cli_json_contract_and_plot() {
    let png = std::env::temp_dir().join(format!("wakesteer-opt-{}.png", std::process::id()));
    let out = wakesteer([
        "optimise",
        "--layout",
        "config/layouts/grid45.yaml",
        "--ws",
        "8",
        "--wd",
        "255",
        "--ti",
        "0.06",
        "--optimiser",
        "ga",
        "--population",
        "10",
        "--generations",
        "3",
        "--unavailable",
        "G05",
        "--json",
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["turbine_ids"].as_array().unwrap().len(), 45);
    assert_eq!(v["turbine_ids"][4], "G05");
    let yaw: Vec<f64> = v["yaw"]
        .as_array()
        .unwrap()
        .iter()
        .map(|y| y.as_f64().unwrap())
        .collect();
    assert_eq!(yaw.len(), 45);
    assert_eq!(yaw[4], 0.0, "unavailable turbine commanded 0");
    assert!(yaw.iter().all(|y| (-30.0..=30.0).contains(y)));
    let (p, p0) = (
        v["farm_power"].as_f64().unwrap(),
        v["baseline_farm_power"].as_f64().unwrap(),
    );
    assert!((v["gain"].as_f64().unwrap() - (p / p0 - 1.0)).abs() < 1e-15);
    assert_eq!(
        v["evaluations"],
        10 + 3 * 8 + 1,
        "initial generation, 3 × (P − elites), baseline"
    );
    assert_eq!(v["history"].as_array().unwrap().len(), 4);
    assert!(v["seconds"].as_f64().unwrap() >= 0.0);
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    std::fs::remove_file(png).unwrap();
}

#[test]
fn cli_names_bad_optimise_inputs() {
    let base = [
        "optimise",
        "--layout",
        "config/layouts/grid45.yaml",
        "--wd",
        "270",
        "--ti",
        "0.06",
    ];
    for (extra, fragment) in [
        (
            &["--ws", "8", "--unavailable", "X99"][..],
            "unknown turbine id \"X99\"",
        ),
        (&["--ws", "-1"][..], "ws"),
        (&["--ws", "NaN"][..], "ws"),
        (
            &["--ws", "8", "--yaw-min", "10", "--yaw-max", "-10"][..],
            "bounds",
        ),
        (
            &[
                "--ws",
                "8",
                "--optimiser",
                "serial-refine",
                "--passes",
                "5,3",
            ][..],
            "must be even",
        ),
        (&["--ws", "8", "--population", "1"][..], "population"),
    ] {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        let out = wakesteer(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{extra:?} accepted");
        assert!(err.contains(fragment), "{extra:?}: {err}");
    }
    let out = wakesteer([
        "optimise",
        "--layout",
        "no/such.yaml",
        "--ws",
        "8",
        "--wd",
        "270",
        "--ti",
        "0.06",
    ]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such.yaml"));
}
