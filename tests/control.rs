//! The control core driven directly: steering, removal of unavailable turbines, fallbacks,
//! ramps, holds, hysteresis, the travel penalty and determinism; then a million random input sequences.

mod common;

use proptest::prelude::*;
use wakesteer::control::{ControlConfig, Controller, Draws, Exploration, Steering, TableFile};
use wakesteer::io::msgs::{Header, TurbineState, TurbineStates, WindCondition};
use wakesteer::objective::travel::TravelPenalty;
use wakesteer::optimise::{GeometricSettings, Optimiser};
use wakesteer::table::{Bin, TableSpec, YawTable};
use wakesteer::{FarmPower, WakeModel};

const S: i64 = 1_000_000_000;

fn model() -> WakeModel {
    WakeModel::default_v80()
}

fn row() -> (Vec<String>, Vec<[f64; 2]>) {
    let ids = ["A", "B", "C"].map(String::from).to_vec();
    (ids, vec![[0.0, 0.0], [560.0, 0.0], [1120.0, 0.0]])
}

fn wind(speed: f64, direction: f64) -> WindCondition {
    WindCondition {
        header: Header::default(),
        speed,
        direction,
        turbulence_intensity: 0.06,
    }
}

fn states(available: &[bool]) -> TurbineStates {
    let turbines = ["A", "B", "C"]
        .iter()
        .zip(available)
        .map(|(id, a)| TurbineState {
            turbine_id: id.to_string(),
            available: *a,
            yaw_offset: 0.0,
            power: 1e5,
            wind_speed: f64::NAN,
        })
        .collect();
    TurbineStates {
        header: Header::default(),
        turbines,
    }
}

fn controller(m: &WakeModel, config: ControlConfig) -> Controller<'_> {
    let (ids, xy) = row();
    Controller::new(config, ids, xy, m).unwrap()
}

/// A controller free to steer in one decision (a 30° step), fed aligned wind at 8 m/s and
/// turbine states with `available` at t = 0.
fn fed<'m>(m: &'m WakeModel, available: &[bool]) -> Controller<'m> {
    let config = ControlConfig {
        max_step: 30.0,
        ..Default::default()
    };
    let mut c = controller(m, config);
    c.on_wind(0, &wind(8.0, 270.0)).unwrap();
    c.on_turbines(0, &states(available)).unwrap();
    c
}

#[test]
fn aligned_wind_steers_with_a_predicted_gain_within_bounds() {
    let m = model();
    let mut c = fed(&m, &[true; 3]);
    let out = c.decide(S);
    let d = &out.decision;
    assert_eq!(d.fallback, "");
    assert!(
        d.predicted_farm_power > d.baseline_farm_power,
        "{} vs {}",
        d.predicted_farm_power,
        d.baseline_farm_power
    );
    assert_eq!(out.setpoints.turbine_ids, ["A", "B", "C"]);
    assert!(out
        .setpoints
        .yaw_offset
        .iter()
        .all(|y| (-25.0..=25.0).contains(y)));
    assert_eq!(
        out.setpoints.yaw_offset[2], 0.0,
        "the last turbine's wake reaches nobody"
    );
    for (h, y) in out
        .setpoints
        .nacelle_heading
        .iter()
        .zip(&out.setpoints.yaw_offset)
    {
        assert!((h - (270.0 - y).rem_euclid(360.0)).abs() < 1e-12);
    }
    // The prediction is the wake model's, at the published offsets.
    let flow = m
        .prepare(&row().1, wakesteer::WindCondition::new(8.0, 270.0, 0.06))
        .unwrap();
    assert_eq!(
        d.predicted_farm_power,
        flow.farm_power(&d.yaw_offset).unwrap()
    );
}

#[test]
fn unavailable_turbines_are_commanded_zero_and_absent_from_the_farm() {
    let m = model();
    let mut c = fed(&m, &[false, true, true]);
    let d = c.decide(S).decision;
    assert_eq!(d.available, [false, true, true]);
    assert_eq!(d.yaw_offset[0], 0.0);
    assert_eq!(d.predicted_power[0], 0.0);
    let two = m
        .prepare(
            &row().1[1..],
            wakesteer::WindCondition::new(8.0, 270.0, 0.06),
        )
        .unwrap();
    assert_eq!(
        d.baseline_farm_power,
        two.farm_power(&[0.0, 0.0]).unwrap(),
        "A's wake is gone"
    );
    assert!(d.yaw_offset[1] != 0.0, "B now leads and steers");
}

/// A table for the row: four directions (every 90°) × 6 and 8 m/s, within ±20°, each bin's
/// offsets different so that interpolation shows.
fn row_table() -> YawTable {
    let spec = TableSpec {
        wd_step: 90.0,
        speeds: vec![6.0, 8.0],
        ti: 0.06,
        bounds: (-20.0, 20.0),
        wd_std: None,
        evaluations: 1,
        variant: wakesteer::Variant::Niayifar,
        rotor_average: wakesteer::RotorAverage::Gq4x4,
        turbulence: wakesteer::wake::Turbulence::None,
    };
    let bins = (0..4)
        .flat_map(|d| {
            [6.0, 8.0].map(|ws| Bin {
                wd: 90.0 * d as f64,
                ws,
                gain: 0.0,
                yaw: vec![d as f64 + ws, -2.0 * d as f64, 19.5 - ws],
            })
        })
        .collect();
    YawTable {
        turbine_ids: row().0,
        spec,
        bins,
    }
}

fn table_config() -> ControlConfig {
    ControlConfig {
        optimiser: Steering::Table(TableFile::new("unused.json")),
        max_step: 30.0,
        ..Default::default()
    }
}

#[test]
fn a_table_steers_by_bilinear_lookup_with_unavailable_turbines_at_zero() {
    let m = model();
    let (ids, xy) = row();
    let table = row_table();
    let mut c = Controller::new(table_config(), ids, xy, &m)
        .unwrap()
        .with_table(table.clone())
        .unwrap();
    // 315° lies between the last direction bin (270°) and 0°, 7 m/s between the speeds.
    c.on_wind(0, &wind(7.0, 315.0)).unwrap();
    c.on_turbines(0, &states(&[true, false, true])).unwrap();
    let d = c.decide(S).decision;
    assert_eq!(d.fallback, "");
    assert_eq!(d.optimiser, "table");
    let want = table.offsets(315.0, 7.0);
    assert_eq!(want, [0.5 * (3.0 + 7.0) + 0.5 * 7.0, -3.0, 12.5]);
    assert_eq!(d.yaw_offset, [want[0], 0.0, want[2]]);
    assert_eq!(
        d.evaluations, 2,
        "the prediction's two evaluations, no search"
    );
    // Past the table's speeds (the filter's window now holds 7 and 11 m/s: 9 m/s) nothing
    // steers, whatever the ramp allows.
    c.on_wind(39 * S, &wind(11.0, 315.0)).unwrap();
    c.on_turbines(39 * S, &states(&[true, true, true])).unwrap();
    let d = c.decide(40 * S).decision;
    assert_eq!((d.fallback.as_str(), d.wind.speed), ("", 9.0));
    assert_eq!(d.yaw_offset, [0.0; 3]);
}

#[test]
fn a_table_for_another_farm_or_wider_bounds_is_refused_with_the_reason() {
    let m = model();
    let (ids, xy) = row();
    let refused = |config: ControlConfig, table: YawTable| {
        Controller::new(config, ids.clone(), xy.clone(), &m)
            .unwrap()
            .with_table(table)
            .err()
            .expect("refused")
            .to_string()
    };
    let mut other = row_table();
    other.turbine_ids[1] = "Q".into();
    let e = refused(table_config(), other);
    assert!(e.contains("turbine 1 is \"Q\""), "{e}");
    let narrow = ControlConfig {
        yaw_min: -15.0,
        ..table_config()
    };
    let e = refused(narrow, row_table());
    assert!(e.contains("[-20, 20]") && e.contains("[-15, 25]"), "{e}");
    let mut short = row_table();
    short.bins.pop();
    let e = refused(table_config(), short);
    assert!(e.contains("7 bins for 4 directions × 2 speeds"), "{e}");
    let e = refused(ControlConfig::default(), row_table());
    assert!(e.contains("the optimiser is anytime"), "{e}");
    // Without its table, a table controller falls back rather than steer blind.
    let mut c = Controller::new(table_config(), ids.clone(), xy.clone(), &m).unwrap();
    c.on_wind(0, &wind(7.0, 270.0)).unwrap();
    c.on_turbines(0, &states(&[true; 3])).unwrap();
    falls_back(&mut c, S, "no yaw table loaded");
}

/// Decides at `now`: a fallback whose reason says `why`, every offset 0.
fn falls_back(c: &mut Controller, now: i64, why: &str) {
    let out = c.decide(now);
    let reason = &out.decision.fallback;
    assert!(reason.contains(why), "{reason:?} lacks {why:?}");
    assert_eq!(out.setpoints.yaw_offset, [0.0; 3]);
}

#[test]
fn a_model_that_returns_nan_falls_back_on_every_decision() {
    let (ids, xy) = row();
    let mut c = Controller::new(ControlConfig::default(), ids, xy, &common::NanModel).unwrap();
    for k in 0..5 {
        let now = k * 10 * S;
        c.on_wind(now, &wind(8.0, 270.0 + k as f64 * 3.0)).unwrap();
        c.on_turbines(now, &states(&[true; 3])).unwrap();
        falls_back(&mut c, now, "failed");
        let reason = c.decide(now).decision.fallback;
        assert!(reason.contains("NaN"), "{reason:?} names the bad power");
    }
    assert_eq!(c.counters.fallbacks, 10);
}

#[test]
fn stale_or_invalid_wind_falls_back_to_zero_with_a_reason() {
    let m = model();
    let mut c = controller(&m, ControlConfig::default());
    c.on_turbines(0, &states(&[true; 3])).unwrap();
    assert!(c.decide(S).decision.fallback.contains("no wind data"));
    c.on_wind(0, &wind(8.0, 270.0)).unwrap();
    assert!(c.decide(S).setpoints.yaw_offset.iter().any(|y| *y != 0.0));
    c.on_turbines(40 * S, &states(&[true; 3])).unwrap();
    falls_back(&mut c, 40 * S, "stale wind data");

    for (bad, field) in [
        (wind(f64::NAN, 270.0), "speed"),
        (wind(1e6, 270.0), "speed"),
        (wind(8.0, 360.0), "direction"),
        (wind(8.0, -1.0), "direction"),
    ] {
        c.on_wind(41 * S, &wind(8.0, 270.0)).unwrap();
        let e = c.on_wind(41 * S, &bad).unwrap_err();
        assert!(e.0.contains(field), "{e}");
        falls_back(&mut c, 41 * S, "invalid wind message");
    }
    assert_eq!(c.counters.invalid_wind, 4);
    c.on_wind(42 * S, &wind(8.0, 270.0)).unwrap();
    assert_eq!(
        c.decide(42 * S).decision.fallback,
        "",
        "a valid message recovers"
    );
}

/// Turbine states of the row, all available, reporting `yaw` offsets.
fn states_at(yaw: [f64; 3]) -> TurbineStates {
    let mut s = states(&[true; 3]);
    for (t, y) in s.turbines.iter_mut().zip(yaw) {
        t.yaw_offset = y;
    }
    s
}

/// A restarted controller meets turbines already yawed: it commands nothing before they
/// report, then until its first decision what they first report (within the bounds), then
/// ramps from where they are; after a fallback it ramps from what they report again, not
/// from the zero it fell back to.
#[test]
fn steering_ramps_from_the_measured_yaw_at_start_and_after_a_fallback() {
    let m = model();
    let step = 4.0;
    let mut c = controller(
        &m,
        ControlConfig {
            max_step: step,
            ..Default::default()
        },
    );
    assert_eq!(c.setpoints(0), None, "nothing reported yet");
    c.on_turbines(0, &states_at([12.0, -40.0, 3.0])).unwrap();
    let held = [12.0, -25.0, 3.0];
    assert_eq!(
        c.setpoints(0).unwrap().yaw_offset,
        held,
        "held, within the bounds"
    );
    // Later reports (the wind moves about the rotors) do not move the hold...
    c.on_turbines(0, &states_at([13.0, -24.0, 2.0])).unwrap();
    assert_eq!(c.setpoints(0).unwrap().yaw_offset, held);
    let within_a_step = |yaw: &[f64], from: [f64; 3]| {
        yaw.iter()
            .zip(from)
            .all(|(y, f)| (y - f).abs() <= step + 1e-12)
    };
    // ...but the first decision ramps from the latest.
    c.on_wind(0, &wind(8.0, 270.0)).unwrap();
    let first = c.decide(S).decision;
    assert_eq!(first.fallback, "");
    let latest = [13.0, -24.0, 2.0];
    assert!(
        within_a_step(&first.yaw_offset, latest),
        "{:?}",
        first.yaw_offset
    );
    assert_ne!(first.yaw_offset, latest, "it steers");
    c.on_turbines(2 * S, &states_at([0.0; 3])).unwrap();
    assert_eq!(
        c.setpoints(2 * S).unwrap().yaw_offset,
        first.yaw_offset,
        "once deciding, reports do not move the command"
    );

    c.on_wind(40 * S, &wind(8.0, 270.0)).unwrap();
    falls_back(&mut c, 40 * S, "stale turbine states");
    c.on_turbines(41 * S, &states_at([7.0; 3])).unwrap();
    let resumed = c.decide(41 * S).decision;
    assert_eq!(resumed.fallback, "");
    assert!(
        within_a_step(&resumed.yaw_offset, [7.0; 3]),
        "{:?}",
        resumed.yaw_offset
    );
}

/// DDS may deliver a sample twice, a publisher may replay old data: a sample stamped no
/// later than the newest taken on its topic is dropped and counted, so a repeat of old wind
/// neither enters the filter nor refreshes its age. Unstamped samples are always taken.
#[test]
fn repeated_or_reordered_samples_are_dropped_and_counted() {
    let m = model();
    let mut c = controller(&m, ControlConfig::default());
    let stamped = |mut w: WindCondition, t: i64| {
        w.header.stamp = wakesteer::io::msgs::Time::from_nanos(t);
        w
    };
    let mut s = states(&[true; 3]);
    s.header.stamp = wakesteer::io::msgs::Time::from_nanos(S);
    c.on_turbines(S, &s).unwrap();
    c.on_wind(S, &stamped(wind(8.0, 270.0), S)).unwrap();
    // The repeat and an older sample, each from another direction: neither is taken.
    c.on_wind(2 * S, &stamped(wind(8.0, 250.0), S)).unwrap();
    c.on_wind(2 * S, &stamped(wind(8.0, 250.0), S / 2)).unwrap();
    c.on_turbines(2 * S, &s).unwrap();
    assert_eq!(
        (c.counters.dropped_wind, c.counters.dropped_turbines),
        (2, 1)
    );
    let d = c.decide(2 * S).decision;
    assert_eq!(
        d.wind.direction, 270.0,
        "the filter holds the first sample alone"
    );
    // A repeat does not refresh the age: 35 s after the one sample taken, wind is stale.
    c.on_wind(36 * S, &stamped(wind(8.0, 270.0), S)).unwrap();
    falls_back(&mut c, 36 * S, "stale wind data");
    // Unstamped samples are taken, repeats or not.
    for _ in 0..2 {
        c.on_wind(37 * S, &wind(8.0, 270.0)).unwrap();
    }
    assert_eq!(c.counters.dropped_wind, 3);
    c.on_turbines(37 * S, &states(&[true; 3])).unwrap();
    assert_eq!(c.decide(37 * S).decision.fallback, "");
}

#[test]
fn bad_turbine_states_are_refused_by_name() {
    let m = model();
    let mut c = controller(&m, ControlConfig::default());
    let mut s = states(&[true; 3]);
    s.turbines[1].turbine_id = "Z9".into();
    assert!(c.on_turbines(0, &s).unwrap_err().0.contains("\"Z9\""));
    let mut s = states(&[true; 3]);
    s.turbines[2].turbine_id = "A".into();
    assert!(c.on_turbines(0, &s).unwrap_err().0.contains("twice"));
    let mut s = states(&[true; 3]);
    s.turbines[0].power = f64::INFINITY;
    assert!(c.on_turbines(0, &s).unwrap_err().0.contains("non-finite"));
    assert_eq!(c.counters.invalid_turbines, 3);
    // A turbine that is not mentioned counts as unavailable.
    let mut s = states(&[true; 3]);
    s.turbines.pop();
    c.on_turbines(0, &s).unwrap();
    c.on_wind(0, &wind(8.0, 270.0)).unwrap();
    assert_eq!(c.decide(S).decision.available, [true, true, false]);
}

#[test]
fn steps_are_bounded_ramps_apply_and_steady_wind_holds() {
    let m = model();
    let mut c = controller(
        &m,
        ControlConfig {
            max_step: 4.0,
            ..Default::default()
        },
    );
    c.on_turbines(0, &states(&[true; 3])).unwrap();
    c.on_wind(0, &wind(8.0, 270.0)).unwrap();
    let first = c.decide(S).decision;
    assert!(first.yaw_offset.iter().all(|y| y.abs() <= 4.0));
    assert!(first.evaluations > 2, "optimised");
    let second = c.decide(2 * S).decision;
    assert_eq!(
        second.evaluations, 2,
        "same wind: held, only the prediction evaluated"
    );
    for (a, b) in first.yaw_offset.iter().zip(&second.yaw_offset) {
        assert!((b - a).abs() <= 4.0 + 1e-12);
    }
    for ws in [2.5, 13.5, 25.0] {
        let m = model();
        let mut c = controller(&m, ControlConfig::default());
        c.on_turbines(0, &states(&[true; 3])).unwrap();
        c.on_wind(0, &wind(ws, 270.0)).unwrap();
        let d = c.decide(S).decision;
        assert_eq!(d.yaw_offset, [0.0; 3], "{ws} m/s");
        assert_eq!(d.fallback, "", "ramps are normal operation, not a fallback");
    }
}

/// Offsets of the first turbine, decided every second, while the wind blows `steps` seconds
/// from 266° and as long again from 275° (a sign flip), re-optimising at every move of it.
fn offsets_across_a_flip(config: ControlConfig, steps: usize) -> Vec<f64> {
    let m = model();
    let config = ControlConfig {
        reoptimise_direction: 0.1,
        min_dwell: 0.0,
        filter_seconds: 0.0,
        ..config
    };
    let mut c = controller(&m, config);
    (0..2 * steps)
        .map(|k| {
            let t = (k as i64 + 1) * S;
            c.on_wind(t, &wind(8.0, if k < steps { 266.0 } else { 275.0 }))
                .unwrap();
            c.on_turbines(t, &states(&[true; 3])).unwrap();
            c.decide(t).decision.yaw_offset[0]
        })
        .collect()
}

#[test]
fn a_released_flip_completes_in_bounded_steps() {
    let config = ControlConfig {
        max_step: 5.0,
        hysteresis: 4.0,
        ..Default::default()
    };
    let yaw = offsets_across_a_flip(config, 8);
    let (before, after) = (yaw[7], yaw[15]);
    assert!(before.abs() > 10.0 && after.abs() > 10.0, "{yaw:?}");
    assert_eq!(
        before.signum(),
        -after.signum(),
        "flipped across zero: {yaw:?}"
    );
    assert!(
        yaw.windows(2).all(|w| (w[1] - w[0]).abs() <= 5.0 + 1e-12),
        "bounded steps: {yaw:?}"
    );
}

/// Two decisions either side of the flip, in one step each, with a travel penalty of
/// `energy` Wh per degree over 600 s (none for `None`).
fn priced_flip(energy: Option<f64>) -> Vec<f64> {
    let config = ControlConfig {
        max_step: 30.0,
        travel_penalty: energy.map(|energy_per_degree| TravelPenalty {
            energy_per_degree,
            horizon: 600.0,
        }),
        ..Default::default()
    };
    offsets_across_a_flip(config, 2)
}

#[test]
fn a_travel_penalty_trades_offset_for_travel() {
    let free = priced_flip(None);
    assert_eq!(priced_flip(Some(0.0)), free, "a zero price changes nothing");
    // 1 kWh per degree over 600 s is 6 kW per degree: against this row's ~0.2 MW gain, the
    // first move shrinks; holding the wrong sign past the flip costs more than turning.
    let priced = priced_flip(Some(1000.0));
    let travel = |y: &[f64]| y.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>() + y[0].abs();
    assert!(
        priced[0] < 0.0 && priced[0].abs() < free[0].abs() - 2.0,
        "{priced:?} vs {free:?}"
    );
    assert!(priced[3] > 0.0, "still flips: {priced:?}");
    assert!(
        travel(&priced) < travel(&free) - 4.0,
        "{priced:?} vs {free:?}"
    );
    // At 18 kW per degree no move pays for itself.
    assert_eq!(priced_flip(Some(3000.0)), [0.0; 4]);
}

#[test]
fn same_inputs_same_decisions() {
    let run = || {
        let m = model();
        let mut c = controller(&m, ControlConfig::default());
        let mut out = Vec::new();
        for k in 0..6 {
            c.on_wind(k * S, &wind(8.0 + 0.3 * k as f64, 265.0 + 2.0 * k as f64))
                .unwrap();
            c.on_turbines(k * S, &states(&[true, k != 3, true]))
                .unwrap();
            let mut d = c.decide(k * S + S / 2).decision;
            d.compute_seconds = 0.0; // wall-clock time is measured, not decided
            out.push(d);
        }
        out
    };
    assert_eq!(run(), run());
}

/// Decisions of a controller with `exploration`, fed steady aligned wind at 8 m/s before
/// each one, at the given seconds.
fn exploring(exploration: Exploration, at: &[i64]) -> Vec<wakesteer::io::msgs::Decision> {
    let at: Vec<_> = at.iter().map(|&t| (t, 270.0)).collect();
    exploring_in(Some(exploration), &at)
}

/// Decisions of a controller with `exploration` (none: steering), fed wind at 8 m/s from
/// the given direction before each one, at the given seconds.
fn exploring_in(
    exploration: Option<Exploration>,
    at: &[(i64, f64)],
) -> Vec<wakesteer::io::msgs::Decision> {
    let m = model();
    let config = ControlConfig {
        max_step: 30.0,
        exploration,
        ..Default::default()
    };
    let mut c = controller(&m, config);
    at.iter()
        .map(|&(t, wd)| {
            c.on_wind(t * S, &wind(8.0, wd)).unwrap();
            c.on_turbines(t * S, &states(&[true, true, true])).unwrap();
            let mut d = c.decide(t * S + S / 2).decision;
            d.compute_seconds = 0.0; // wall-clock time is measured, not decided
            d
        })
        .collect()
}

#[test]
fn a_toggle_steers_in_alternate_blocks_and_says_which() {
    let d = exploring(
        Exploration::Toggle {
            block_seconds: 60.0,
        },
        &[1, 30, 61, 90, 121],
    );
    let labels: Vec<&str> = d.iter().map(|d| d.optimiser.as_str()).collect();
    assert_eq!(
        labels,
        [
            "toggle on: anytime",
            "toggle on: anytime",
            "toggle off",
            "toggle off",
            "toggle on: anytime"
        ]
    );
    assert!(
        d[0].yaw_offset.iter().any(|y| y.abs() > 1.0),
        "{:?}",
        d[0].yaw_offset
    );
    assert_eq!(
        d[2].yaw_offset, [0.0; 3],
        "an off block is greedy (within the 30° step)"
    );
    assert_eq!(
        d[4].yaw_offset, d[0].yaw_offset,
        "the same wind, the same steering"
    );
    assert!(d.iter().all(|d| d.fallback.is_empty()));
}

#[test]
fn random_offsets_hold_for_a_dwell_stay_in_bounds_and_repeat_for_a_seed() {
    let random = |seed| {
        Exploration::Random(Draws {
            seed,
            dwell_seconds: 60.0,
            amplitude: 10.0,
        })
    };
    let d = exploring(random(3), &[1, 30, 61]);
    assert!(d
        .iter()
        .all(|d| d.optimiser == "random" && d.fallback.is_empty()));
    assert_eq!(
        d[0].yaw_offset, d[1].yaw_offset,
        "held within a dwell period"
    );
    assert_ne!(d[1].yaw_offset, d[2].yaw_offset, "new offsets in the next");
    assert!(d
        .iter()
        .flat_map(|d| &d.yaw_offset)
        .all(|y| y.abs() <= 10.0));
    assert_eq!(exploring(random(3), &[1, 30, 61]), d);
    assert_ne!(exploring(random(4), &[1])[0].yaw_offset, d[0].yaw_offset);
    let bad = ControlConfig {
        exploration: Some(Exploration::Random(Draws {
            seed: 1,
            dwell_seconds: 60.0,
            amplitude: 120.0,
        })),
        ..Default::default()
    };
    let e = bad.validate().unwrap_err().to_string();
    assert!(
        e.contains("exploration.amplitude") && e.contains("120"),
        "{e}"
    );
}

#[test]
fn a_dither_moves_steering_by_its_draws_and_holds_through_the_dwell() {
    let dither = |seed, amplitude| {
        Exploration::Dither(Draws {
            seed,
            dwell_seconds: 60.0,
            amplitude,
        })
    };
    // The wind veers 15° within the first dwell: steering re-optimises, a dither holds.
    let at = [(1, 270.0), (40, 285.0), (41, 285.0), (61, 285.0)];
    let steer = exploring_in(None, &at);
    assert_ne!(
        steer[0].yaw_offset, steer[2].yaw_offset,
        "steering follows the wind"
    );
    let d = exploring_in(Some(dither(3, 4.0)), &at);
    assert!(d.iter().all(|d| d.optimiser == "dither: anytime"));
    assert_eq!(d[0].yaw_offset, d[2].yaw_offset, "held through the dwell");
    assert_ne!(d[2].yaw_offset, d[3].yaw_offset, "a new draw in the next");
    assert_ne!(d[0].yaw_offset, steer[0].yaw_offset);
    let moved = d[0].yaw_offset.iter().zip(&steer[0].yaw_offset);
    assert!(moved.map(|(y, s)| (y - s).abs()).all(|dy| dy <= 4.0 + 1e-9));
    assert!(d
        .iter()
        .flat_map(|d| &d.yaw_offset)
        .all(|y| y.abs() <= 25.0));
    assert_eq!(exploring_in(Some(dither(3, 4.0)), &at), d);
    assert_ne!(exploring_in(Some(dither(4, 4.0)), &at)[0], d[0]);
}

/// One random input: a wind message, a turbine-states message or a decision, at a time step.
#[derive(Debug, Clone)]
enum Input {
    Wind(f64, f64, f64),
    Turbines(Vec<(u8, bool, f64)>),
    Decide,
}

fn garbage_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -50.0..400.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => any::<f64>(),
    ]
}

fn input() -> impl Strategy<Value = (u8, Input)> {
    let msg = prop_oneof![
        (
            garbage_f64(),
            garbage_f64(),
            prop_oneof![0.0..0.3f64, garbage_f64()]
        )
            .prop_map(|(a, b, c)| Input::Wind(a, b, c)),
        prop::collection::vec((0u8..5, any::<bool>(), garbage_f64()), 0..5)
            .prop_map(Input::Turbines),
        Just(Input::Decide),
    ];
    (0u8..40, msg)
}

proptest! {
    // At least 10^6 sequences (WAKESTEER_CONTROL_CASES overrides, e.g. for a quick local run).
    #![proptest_config(ProptestConfig {
        cases: std::env::var("WAKESTEER_CONTROL_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(1_000_000),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_inputs_never_panic_or_leave_the_bounds(seq in prop::collection::vec(input(), 1..12)) {
        let m = MODEL.with(|m| m.clone());
        let config = ControlConfig {
            optimiser: Optimiser::Geometric(GeometricSettings::default()).into(),
            budget_evaluations: 8,
            yaw_min: -20.0,
            yaw_max: 15.0,
            ..ControlConfig::default()
        };
        let mut c = controller(&m, config);
        let ids = ["A", "B", "C", "Z", ""];
        let mut now = 0i64;
        for (dt, inp) in seq {
            now += dt as i64 * S;
            match inp {
                Input::Wind(a, b, t) => { let _ = c.on_wind(now, &WindCondition { header: Header::default(), speed: a, direction: b, turbulence_intensity: t }); }
                Input::Turbines(ts) => {
                    let turbines = ts.iter().map(|(i, a, p)| TurbineState { turbine_id: ids[*i as usize].into(), available: *a, yaw_offset: *p, power: *p, wind_speed: *p }).collect();
                    let _ = c.on_turbines(now, &TurbineStates { header: Header::default(), turbines });
                }
                Input::Decide => {
                    let out = c.decide(now);
                    for y in out.setpoints.yaw_offset.iter().chain(&out.decision.yaw_offset) {
                        prop_assert!(y.is_finite() && (-20.0..=15.0).contains(y), "setpoint {}", y);
                    }
                    prop_assert!(out.setpoints.nacelle_heading.iter().all(|h| (0.0..360.0).contains(h)));
                    if !out.decision.fallback.is_empty() {
                        prop_assert!(out.setpoints.yaw_offset.iter().all(|y| *y == 0.0));
                    }
                }
            }
        }
    }
}

thread_local! {
    static MODEL: WakeModel = WakeModel::new(wakesteer::farm::turbine::Turbine::v80(), wakesteer::Variant::Niayifar, wakesteer::RotorAverage::Centre);
}
