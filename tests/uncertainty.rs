//! The objective under wind-direction uncertainty: its quadrature against a brute-force
//! average on Horns Rev 1, σ = 0 as the deterministic controller, the spread's own window,
//! and a closed loop with an estimated σ and a travel price that replays byte for byte.

mod common;

use std::path::Path;

use wakesteer::control::config::NodeConfig;
use wakesteer::control::{ControlConfig, Controller};
use wakesteer::farm::layout::Layout;
use wakesteer::io::msgs::{
    Decision, Header, TurbineState, TurbineStates, WindCondition as WindMsg,
};
use wakesteer::objective::travel::TravelPenalty;
use wakesteer::objective::uncertainty::{Uncertain, Uncertainty, WdStd, DEFAULT_SPACING};
use wakesteer::objective::wrap_direction;
use wakesteer::optimise::{optimise_farm, AnytimeSettings, Budget, Optimiser};
use wakesteer::plant::PlantConfig;
use wakesteer::{FarmModel, RotorAverage, Variant, WakeModel, WindCondition};

fn hornsrev1() -> (Layout, WakeModel) {
    let (layout, turbine) =
        Layout::load_with_turbine(Path::new("config/layouts/hornsrev1.yaml")).unwrap();
    (
        layout,
        WakeModel::new(turbine, Variant::Niayifar, RotorAverage::Gq4x4),
    )
}

/// E[P] over wd ~ N(wd, σ²) by 200 directions evenly over ±5σ, weighted by the density.
fn brute_force(
    model: &WakeModel,
    xy: &[[f64; 2]],
    wind: WindCondition,
    yaw: &[f64],
    std: f64,
) -> f64 {
    let (mut sum, mut weights) = (0.0, 0.0);
    for j in 0..200 {
        let delta = std * (-5.0 + 10.0 * (j as f64 + 0.5) / 200.0);
        let w = (-0.5 * (delta / std).powi(2)).exp();
        let at = WindCondition {
            wd: wrap_direction(wind.wd + delta),
            ..wind
        };
        let shifted: Vec<f64> = yaw.iter().map(|y| y + delta).collect();
        sum += w * FarmModel::prepare(model, xy, at)
            .unwrap()
            .farm_power(&shifted)
            .unwrap();
        weights += w;
    }
    sum / weights
}

#[test]
fn expected_power_matches_a_200_direction_average_on_horns_rev_1() {
    let (layout, model) = hornsrev1();
    let xy = layout.positions();
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    let steered = optimise_farm(
        &model,
        &xy,
        &vec![true; xy.len()],
        wind,
        (-25.0, 25.0),
        &Optimiser::Anytime(AnytimeSettings::default()),
        Budget {
            evaluations: Some(2_000),
            seconds: None,
        },
        None,
        None,
    )
    .unwrap()
    .yaw;
    for yaw in [vec![0.0; xy.len()], steered] {
        for std in [1.0, 2.0, 3.0, 4.0] {
            let want = brute_force(&model, &xy, wind, &yaw, std);
            let u = Uncertain::new(&model, std, DEFAULT_SPACING).unwrap();
            let got = u.prepare(&xy, wind).unwrap().farm_power(&yaw).unwrap();
            let error = (got / want - 1.0).abs();
            assert!(error < 1e-3, "σ {std}: {got} vs {want}, {error:.2e}");
        }
    }
}

fn states(ids: &[String]) -> TurbineStates {
    TurbineStates {
        header: Header::default(),
        turbines: ids
            .iter()
            .map(|id| TurbineState {
                turbine_id: id.clone(),
                available: true,
                yaw_offset: 0.0,
                power: 1e6,
                wind_speed: f64::NAN,
            })
            .collect(),
    }
}

/// One decision at `at` s by a Horns Rev 1 controller fed 8 m/s wind from these (time [s],
/// direction [deg]) and every turbine available a second before.
fn decide_after(
    (layout, model): &(Layout, WakeModel),
    config: ControlConfig,
    uncertainty: Option<Uncertainty>,
    wind: &[(i64, f64)],
    at: i64,
) -> Decision {
    let mut c = Controller::new(config, layout.ids(), layout.positions(), model)
        .unwrap()
        .with_uncertainty(uncertainty)
        .unwrap();
    let s = 1_000_000_000;
    for &(t, wd) in wind {
        let msg = WindMsg {
            header: Header::default(),
            speed: 8.0,
            direction: wd,
            turbulence_intensity: 0.06,
        };
        c.on_wind(t * s, &msg).unwrap();
    }
    c.on_turbines((at - 1) * s, &states(&layout.ids())).unwrap();
    c.decide(at * s).decision
}

#[test]
fn sigma_zero_is_the_deterministic_controller_and_a_small_sigma_is_close() {
    let farm = hornsrev1();
    // `cost` evaluations per candidate: the same candidates whatever the node count.
    let decide = |uncertainty: Option<Uncertainty>, cost: u64| {
        let config = ControlConfig {
            budget_evaluations: 1_500 * cost,
            max_step: 30.0,
            ..ControlConfig::default()
        };
        decide_after(&farm, config, uncertainty, &[(0, 269.0), (5, 271.0)], 10)
    };
    let fixed = |std: f64| Uncertainty {
        wd_std: WdStd::Fixed(std),
        sensor_std: 0.0,
        ..Uncertainty::default()
    };
    let mut deterministic = decide(None, 1);
    let mut zero = decide(Some(fixed(0.0)), 1);
    assert!(deterministic.fallback.is_empty() && deterministic.predicted_farm_power > 0.0);
    zero.compute_seconds = 0.0;
    deterministic.compute_seconds = 0.0;
    assert_eq!(zero, deterministic, "σ = 0 is the deterministic objective");
    // σ this small takes the fewest nodes, 3.
    let small = decide(Some(fixed(1e-3)), 3);
    let p = deterministic.predicted_farm_power;
    assert!((small.predicted_farm_power / p - 1.0).abs() < 1e-6);
    for (a, b) in small.yaw_offset.iter().zip(&deterministic.yaw_offset) {
        assert!(
            (a - b).abs() < 0.1,
            "{:?} vs {:?}",
            small.yaw_offset,
            deterministic.yaw_offset
        );
    }
    // An estimated σ over a window that spans 2° is about a degree.
    let estimated = decide(
        Some(Uncertainty {
            wd_std: WdStd::Estimate(wakesteer::objective::uncertainty::Estimate::Estimate),
            sensor_std: 0.0,
            ..Uncertainty::default()
        }),
        5,
    );
    assert!(
        estimated.objective.contains("wd σ 1.00°"),
        "{}",
        estimated.objective
    );
}

#[test]
fn the_spread_has_its_own_window_and_the_filter_keeps_its_own() {
    let farm = hornsrev1();
    let decide = |spread_seconds: f64| {
        let config = ControlConfig {
            budget_evaluations: 200,
            ..ControlConfig::default()
        };
        let uncertainty = Uncertainty {
            sensor_std: 0.0,
            spread_seconds,
            ..Uncertainty::default()
        };
        let wind = [(0, 262.0), (100, 269.0), (105, 271.0)];
        decide_after(&farm, config, Some(uncertainty), &wind, 110)
    };
    let (minute, ten) = (decide(60.0), decide(600.0));
    // The 60-s filter sees 269° and 271° either way.
    assert!((minute.wind.direction - 270.0).abs() < 1e-9);
    assert_eq!(ten.wind.direction, minute.wind.direction);
    assert!(
        minute.objective.contains("wd σ 1.00°"),
        "{}",
        minute.objective
    );
    // Ten minutes take in 262° too: the circular std of 262°, 269° and 271° is 3.86°.
    assert!(ten.objective.contains("wd σ 3.86°"), "{}", ten.objective);
}

#[test]
fn a_closed_loop_with_an_estimated_sigma_and_a_travel_price_replays_byte_for_byte() {
    let dir = common::temp_dir("uncertain-loop");
    let mut node = NodeConfig::load(Path::new("tests/closed_loop/controller.yaml")).unwrap();
    node.objective.uncertainty = Some(Uncertainty {
        wd_std: WdStd::Estimate(wakesteer::objective::uncertainty::Estimate::Estimate),
        sensor_std: 1.0,
        spacing: 3.0,
        ..Uncertainty::default()
    });
    node.control.travel_penalty = Some(TravelPenalty {
        energy_per_degree: 100.0,
        horizon: 600.0,
    });
    let mut plant = PlantConfig::load(Path::new("tests/closed_loop/plant.yaml")).unwrap();
    plant.duration = 120.0;
    let run = wakesteer::simulate::simulate(&node, &plant, Some(&dir)).unwrap();
    let s = run.summary();
    assert!(s.decisions >= 10 && s.fallbacks == 0, "{s:?}");
    let report = common::replay_unscored(&s.recordings);
    assert!(
        report.reproduced() && report.decisions == s.decisions,
        "{report:?}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}
