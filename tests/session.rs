//! The session driver with a scripted clock: its schedule, and that the dry run (like the
//! node) decides exactly where a session driven tick by tick does.

mod common;

use std::path::Path;

use wakesteer::control::config::NodeConfig;
use wakesteer::control::dry_run::dry_run;
use wakesteer::control::session::{Schedule, Session, Tick};
use wakesteer::io::msgs::{self, Header, Time};
use wakesteer::optimise::{GeometricSettings, Optimiser};
use wakesteer::WindCondition;

const S: i64 = 1_000_000_000;

#[test]
fn the_schedule_decides_every_control_period_skips_missed_ones_and_restarts_on_rewind() {
    let mut s = Schedule::new(10.0, 1.0);
    let due: Vec<(i64, (bool, bool))> = (0..=31).map(|t| (t, s.due(100 * S + t * S))).collect();
    let decided: Vec<i64> = due.iter().filter(|(_, d)| d.0).map(|(t, _)| *t).collect();
    assert_eq!(
        decided,
        [10, 20, 30],
        "one decision each control period after the first call"
    );
    assert!(
        due.iter().all(|(_, d)| d.1),
        "setpoints every setpoint period"
    );
    // A clock that stalls, then jumps: one decision, then back on the period grid.
    assert_eq!(s.due(155 * S), (true, true));
    assert_eq!(s.due(159 * S), (false, true));
    assert_eq!(s.due(160 * S), (true, true));
    // Time running backwards (a restarted simulation) starts over.
    assert_eq!(s.due(5 * S), (false, true));
    assert_eq!(s.due(15 * S), (true, true));
}

fn config(dir: &Path) -> NodeConfig {
    let mut config = NodeConfig::load(Path::new("config/controller.yaml")).unwrap();
    // A control period that is not a whole number of setpoint periods tells the schedule
    // apart from counting ticks; geometric yaw keeps the test fast.
    config.control_period = 2.5;
    config.setpoint_period = 1.0;
    config.control.optimiser = Optimiser::Geometric(GeometricSettings::default()).into();
    config.recording.dir = dir.to_owned();
    config
}

fn wind_series() -> Vec<(f64, WindCondition)> {
    (0..20)
        .map(|k| {
            (
                k as f64,
                WindCondition::new(8.0, 268.0 + 0.2 * k as f64, 0.06),
            )
        })
        .collect()
}

#[test]
fn the_dry_run_decides_where_a_session_on_a_scripted_clock_does() {
    let dir = common::temp_dir("session");
    let config = config(&dir);
    let wind = wind_series();

    let mut dry = Vec::new();
    dry_run(&config, &wind, &[], &dir, |d, t| {
        dry.push((t, d.clone()));
        Ok(())
    })
    .unwrap();

    let (farm, model) = config.load_farm().unwrap();
    let ids = farm.layout.ids();
    let mut session = Session::new(&config, &farm, model.as_ref(), None).unwrap();
    let header = |t: i64| Header {
        stamp: Time::from_nanos(t),
        frame_id: String::new(),
    };
    let mut scripted = Vec::new();
    for (t, w) in &wind {
        let now = (*t as i64) * S;
        let msg = msgs::WindCondition {
            header: header(now),
            speed: w.ws,
            direction: w.wd,
            turbulence_intensity: w.ti,
        };
        session.on_wind(now, &msg).unwrap().unwrap();
        let states = msgs::TurbineStates {
            header: header(now),
            turbines: ids
                .iter()
                .map(|id| msgs::TurbineState {
                    turbine_id: id.clone(),
                    available: true,
                    yaw_offset: 0.0,
                    power: 0.0,
                    wind_speed: f64::NAN,
                })
                .collect(),
        };
        session.on_turbines(now, &states).unwrap().unwrap();
        if session.tick(now).unwrap() == Tick::Decide {
            scripted.push((*t, session.decide(now).unwrap().decision));
        }
    }

    let times = |v: &[(f64, msgs::Decision)]| v.iter().map(|(t, _)| *t).collect::<Vec<_>>();
    assert_eq!(times(&scripted), [3.0, 5.0, 8.0, 10.0, 13.0, 15.0, 18.0]);
    assert_eq!(times(&dry), times(&scripted));
    for ((_, a), (_, b)) in dry.iter().zip(&scripted) {
        let (mut a, b) = (a.clone(), b);
        a.compute_seconds = b.compute_seconds;
        assert_eq!(&a, b, "the same decision from the same inputs");
        assert_eq!(a.fallback, "");
    }
}
