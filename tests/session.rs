//! The session driver with a scripted clock: its schedule, and that the dry run (like the
//! node) decides exactly where a session driven tick by tick does.

mod common;

use std::path::Path;

use wakesteer::control::config::NodeConfig;
use wakesteer::control::dry_run::dry_run;
use wakesteer::control::session::{Schedule, Session, Tick};
use wakesteer::io::msgs::{self, Header, Time};
use wakesteer::io::record::Recorder;
use wakesteer::optimise::{GeometricSettings, Optimiser};
use wakesteer::WindCondition;

const S: i64 = 1_000_000_000;

#[test]
fn the_schedule_decides_every_control_period_skips_missed_ones_and_restarts() {
    let mut s = Schedule::new(10.0, 1.0);
    let due: Vec<(i64, (bool, bool))> = (0..=31)
        .map(|t| (t, s.due(100 * S + t * S, true)))
        .collect();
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
    assert_eq!(s.due(155 * S, true), (true, true));
    assert_eq!(s.due(159 * S, true), (false, true));
    assert_eq!(s.due(160 * S, true), (true, true));
    // Restarted (the clock went back): setpoints at once, a decision within a period.
    s.restart();
    assert_eq!(s.due(5 * S, true), (false, true));
    assert_eq!(s.due(9 * S, true), (false, true));
    assert_eq!(s.due(10 * S, true), (true, true));
    // Setpoints that cannot go out yet (nothing known to command) stay due; a decision
    // does not wait for them.
    s.restart();
    assert_eq!(s.due(3 * S, false), (false, false));
    assert_eq!(s.due(3 * S + S / 10, false), (false, false));
    assert_eq!(s.due(3 * S + S / 5, true), (false, true));
    assert_eq!(s.due(4 * S, true), (false, false));
    assert_eq!(s.due(10 * S, false), (true, true));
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

/// Feeds `session` each wind of `series` [s] with all-available, aligned turbine states, then
/// ticks it; returns what each tick published: a decision or setpoints, with its time.
fn drive(
    session: &mut Session,
    ids: &[String],
    series: &[(f64, WindCondition)],
) -> Vec<(f64, Published)> {
    let header = |t: i64| Header {
        stamp: Time::from_nanos(t),
        frame_id: String::new(),
    };
    let mut published = Vec::new();
    for (t, w) in series {
        let now = (*t * S as f64) as i64;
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
        match session.tick(now).unwrap() {
            Tick::Decide => {
                let d = session.decide(now).unwrap().decision;
                published.push((*t, Published::Decision(Box::new(d))));
            }
            Tick::Setpoints(sp) => published.push((*t, Published::Setpoints(sp))),
            Tick::Idle => {}
        }
    }
    published
}

enum Published {
    Decision(Box<msgs::Decision>),
    Setpoints(msgs::YawSetpoints),
}

fn decisions(published: &[(f64, Published)]) -> Vec<(f64, msgs::Decision)> {
    published
        .iter()
        .filter_map(|(t, p)| match p {
            Published::Decision(d) => Some((*t, (**d).clone())),
            Published::Setpoints(_) => None,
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
    let mut session = Session::new(&config, &farm, model.as_ref(), None).unwrap();
    let scripted = decisions(&drive(&mut session, &farm.layout.ids(), &wind));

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

/// A restarted simulation: the clock goes back from 29 s to 5 s. The first tick after it
/// commands zero offsets, the schedule starts over, the next decision falls back saying how
/// far the clock went back, the one after steers again; the recording replays byte for byte.
#[test]
fn the_clock_going_back_restarts_the_schedule_and_the_core_and_says_so() {
    let dir = common::temp_dir("session-rewind");
    let config = config(&dir);
    let (farm, model) = config.load_farm().unwrap();
    let recorder = Recorder::create(
        &dir,
        "rewind",
        config.recorded_topics(),
        config.session_metadata(&farm, "test"),
        config.rotation(),
    )
    .unwrap();
    let mut session = Session::new(&config, &farm, model.as_ref(), Some(recorder)).unwrap();
    let aligned = |t: i64| (t as f64, WindCondition::new(8.0, 270.0, 0.06));
    let series: Vec<_> = (0..30).chain(5..20).map(aligned).collect();
    let published = drive(&mut session, &farm.layout.ids(), &series);

    // The tick at the second t = 5 s is the first after the jump.
    let jump = published.iter().rposition(|(t, _)| *t == 5.0).unwrap();
    let (before, after) = published.split_at(jump);
    let steering =
        |d: &msgs::Decision| d.fallback.is_empty() && d.yaw_offset.iter().any(|y| *y != 0.0);
    assert!(decisions(before).iter().all(|(_, d)| steering(d)));
    match &after[0].1 {
        Published::Setpoints(sp) => assert!(sp.yaw_offset.iter().all(|y| *y == 0.0)),
        Published::Decision(_) => panic!("a restarted schedule first publishes setpoints"),
    }
    let after = decisions(after);
    let times: Vec<f64> = after.iter().map(|(t, _)| *t).collect();
    assert_eq!(
        times,
        [8.0, 10.0, 13.0, 15.0, 18.0],
        "on the period grid from 5 s"
    );
    let reason = &after[0].1.fallback;
    assert!(reason.contains("clock went back 24.0 s"), "{reason}");
    assert!(after[0].1.yaw_offset.iter().all(|y| *y == 0.0));
    assert!(
        after[1..].iter().all(|(_, d)| steering(d)),
        "steering resumes"
    );

    let report = session.finish();
    assert_eq!(report.counters.clock_restarts, 1);
    assert_eq!(report.counters.fallbacks, 1);
    let replayed = common::replay_unscored(&report.files);
    assert!(replayed.reproduced(), "{replayed:?}");
    assert_eq!(replayed.decisions, 16);
    std::fs::remove_dir_all(dir).unwrap();
}

/// The disk fills as the recording rotates (the next file is `/dev/full`, which refuses
/// every write as a full disk does): control goes on, the decisions say the recording is
/// failing and why, and 10 s of log time later a new file takes the recording up again,
/// opening with the gap; every decision made while recording worked is in the files.
#[test]
fn a_full_disk_stops_the_recording_not_the_control_and_recording_resumes() {
    use wakesteer::io::record::{Rotation, RECORDING_GAP};
    let dir = common::temp_dir("session-full");
    let config = config(&dir);
    let (farm, model) = config.load_farm().unwrap();
    std::os::unix::fs::symlink("/dev/full", dir.join("full_001.mcap")).unwrap();
    let rotation = Rotation {
        max_bytes: u64::MAX,
        max_duration_ns: 30 * S as u64,
    };
    let recorder = Recorder::create(
        &dir,
        "full",
        config.recorded_topics(),
        config.session_metadata(&farm, "test"),
        rotation,
    )
    .unwrap();
    let mut session = Session::new(&config, &farm, model.as_ref(), Some(recorder)).unwrap();
    let aligned = |t: i64| (t as f64, WindCondition::new(8.0, 270.0, 0.06));
    let series: Vec<_> = (0..80).map(aligned).collect();
    let decided = decisions(&drive(&mut session, &farm.layout.ids(), &series));
    let report = session.finish();

    for (t, d) in &decided {
        assert_eq!(d.fallback, "", "control goes on at {t} s");
        if (30.0..40.0).contains(t) {
            assert!(
                d.recording.starts_with("recording failed: ")
                    && d.recording.contains("No space left on device"),
                "{t} s: {:?}",
                d.recording
            );
        } else {
            assert_eq!(d.recording, "", "{t} s");
        }
    }
    let names: Vec<_> = report
        .files
        .iter()
        .map(|f| f.file_name().unwrap())
        .collect();
    assert_eq!(names, ["full_000.mcap", "full_001.mcap", "full_002.mcap"]);
    let bytes = std::fs::read(&report.files[1]).unwrap();
    let gap = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .find_map(|r| match r.unwrap() {
            mcap::records::Record::Metadata(m) if m.name == RECORDING_GAP => Some(m.metadata),
            _ => None,
        })
        .expect("the resumed file opens with the gap");
    assert_eq!(gap["from"], (30 * S).to_string());
    assert_eq!(gap["to"], (40 * S).to_string());
    assert!(gap["reason"].contains("No space left on device"), "{gap:?}");
    assert!(gap["lost"].parse::<u64>().unwrap() >= 20, "{gap:?}");

    let recorded: Vec<f64> = report
        .files
        .iter()
        .flat_map(|f| {
            wakesteer::control::replay::Recording::read(f)
                .unwrap()
                .messages
        })
        .filter(|m| m.topic == config.topics.decision)
        .map(|m| m.log_time as f64 / S as f64)
        .collect();
    let expected: Vec<f64> = decided
        .iter()
        .map(|(t, _)| *t)
        .filter(|t| !(30.0..40.0).contains(t))
        .collect();
    assert_eq!(
        recorded, expected,
        "every decision made while recording worked"
    );
    std::fs::remove_dir_all(dir).unwrap();
}
