//! Injected faults on the DDS loop (docs/ros.md, "Faults"): the plant and the controller
//! nodes run as processes on loopback, in sim time, each test in a DDS domain of its own;
//! one of them crashes (SIGKILL) mid-run and a new one takes its place, or the link between
//! them drops. What the controller did is read back from its recordings.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use wakesteer::control::replay::Recording;
use wakesteer::io::msgs;
use wakesteer::io::record::{from_cdr, PREVIOUS_SESSION};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The controller's step limit and yaw bounds (config/controller.yaml's defaults).
const MAX_STEP: f64 = 10.0;
const YAW_BOUND: f64 = 25.0;

/// A controller in sim time deciding every 10 s (the plant's lockstep period), recording to
/// `dir/rec`; and a plant in aligned wind at up to 20 sim seconds per wall second.
fn configs(dir: &Path) -> (PathBuf, PathBuf) {
    let controller = dir.join("controller.yaml");
    std::fs::write(
        &controller,
        format!(
            "layout: {ROOT}/config/layouts/hornsrev1.yaml\nuse_sim_time: true\n\
             objective: {{rotor_average: centre}}\n\
             control: {{budget_evaluations: 3000, filter_seconds: 20.0}}\n\
             recording: {{dir: {}}}\n",
            dir.join("rec").display()
        ),
    )
    .unwrap();
    let plant = dir.join("plant.yaml");
    std::fs::write(
        &plant,
        format!(
            "layout: {ROOT}/config/layouts/hornsrev1.yaml\n\
             wind: {{kind: generator, direction: 270.0, veer: 0.0, direction_std: 0.5, speed: 8.0, speed_std: 0.2}}\n\
             outages: []\nduration: 3600.0\nspeed: 20.0\nwait_for_controller: 60.0\n"
        ),
    )
    .unwrap();
    (controller, plant)
}

/// A node (`wakesteer run` or `plant`) in DDS domain `domain`, its output in `dir/LOG`.
fn start(dir: &Path, domain: u32, args: &[&str], log: &str) -> Child {
    let log = std::fs::File::create(dir.join(log)).unwrap();
    Command::new(env!("CARGO_BIN_EXE_wakesteer"))
        .args(args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .stdout(log.try_clone().unwrap())
        .stderr(log)
        .stdin(Stdio::null())
        .spawn()
        .unwrap()
}

/// Stops a node with Ctrl-C and waits for it.
fn interrupt(mut node: Child) {
    Command::new("kill")
        .args(["-INT", &node.id().to_string()])
        .status()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while node.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            node.kill().unwrap();
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// A crash: SIGKILL, no chance to close anything.
fn crash(mut node: Child) {
    node.kill().unwrap();
    node.wait().unwrap();
}

/// One session's recording, its files in order, read as far as they are written.
struct Session {
    name: String,
    metadata: std::collections::BTreeMap<String, String>,
    /// (topic, log time [ns], CDR data), in file order.
    messages: Vec<(String, u64, Vec<u8>)>,
}

impl Session {
    fn decisions(&self) -> Vec<msgs::Decision> {
        self.of("/wakesteer/decision")
    }

    fn of<T: serde::de::DeserializeOwned>(&self, topic: &str) -> Vec<T> {
        self.messages
            .iter()
            .filter(|(t, _, _)| t == topic)
            .map(|(_, _, data)| from_cdr(data).unwrap())
            .collect()
    }

    /// The yaw offsets (within the bounds) of the last turbine states recorded before
    /// decision `sequence`.
    fn reported_before(&self, sequence: u64) -> Vec<f64> {
        let mut reported = Vec::new();
        for (topic, _, data) in &self.messages {
            match topic.as_str() {
                "/wind_farm/turbine_states" => reported = reported_yaw(data),
                "/wakesteer/decision" => {
                    let d: msgs::Decision = from_cdr(data).unwrap();
                    if d.sequence == sequence {
                        return reported;
                    }
                }
                _ => {}
            }
        }
        panic!("no decision {sequence}")
    }

    fn files(dir: &Path, name: &str) -> Vec<PathBuf> {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .and_then(|n| n.strip_prefix(name))
                    .is_some_and(|rest| rest.len() == 9 && rest.starts_with('_'))
            })
            .collect();
        files.sort();
        files
    }
}

/// The sessions recorded in `dir`, oldest first.
fn sessions(dir: &Path) -> Vec<Session> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().into_string().ok()?;
            Some(n.strip_suffix("_000.mcap")?.to_owned())
        })
        .collect();
    names.sort();
    names
        .into_iter()
        .map(|name| {
            let mut s = Session {
                metadata: Default::default(),
                messages: Vec::new(),
                name: name.clone(),
            };
            for f in Session::files(dir, &name) {
                let Ok(r) = Recording::read(&f) else { continue };
                s.metadata = r.session;
                s.messages.extend(
                    r.messages
                        .into_iter()
                        .map(|m| (m.topic, m.log_time, m.data)),
                );
            }
            s
        })
        .collect()
}

/// Waits (up to 4 minutes) until `done` holds for the sessions recorded in `dir`.
fn wait_for(dir: &Path, what: &str, done: impl Fn(&[Session]) -> bool) {
    let deadline = Instant::now() + Duration::from_secs(240);
    while !done(&sessions(dir)) {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(500));
    }
}

fn steering(d: &msgs::Decision) -> bool {
    d.fallback.is_empty() && d.yaw_offset.iter().any(|y| *y != 0.0)
}

/// The yaw offsets a recorded turbine-states message reports, within the bounds.
fn reported_yaw(data: &[u8]) -> Vec<f64> {
    let states: msgs::TurbineStates = from_cdr(data).unwrap();
    let yaw = states.turbines.iter().map(|t| t.yaw_offset);
    yaw.map(|y| y.clamp(-YAW_BOUND, YAW_BOUND)).collect()
}

/// Whether each offset of `yaw` is at most one step from `from`'s.
fn one_step(yaw: &[f64], from: &[f64]) -> bool {
    yaw.iter()
        .zip(from)
        .all(|(y, f)| (y - f).abs() <= MAX_STEP + 1e-9)
}

/// One session, with three steering decisions.
fn one_session_steered(s: &[Session]) -> bool {
    s.len() == 1 && s[0].decisions().iter().filter(|d| steering(d)).count() >= 3
}

fn within_bounds(s: &Session) -> bool {
    s.of::<msgs::YawSetpoints>("/wind_farm/yaw_setpoints")
        .iter()
        .flat_map(|sp| sp.yaw_offset.clone())
        .chain(s.decisions().iter().flat_map(|d| d.yaw_offset.clone()))
        .all(|y| y.abs() <= YAW_BOUND)
}

/// The plant crashes and a new one starts its sim time from 0: the controller restarts its
/// schedule and filters, says so in one fallback decision, then steers again, ramping from
/// the new plant's aligned turbines; its recording replays byte for byte.
#[test]
fn a_restarted_plant_restarts_the_controllers_clock_and_steering_resumes() {
    let dir = common::temp_dir("fault-plant");
    let (controller, plant) = configs(&dir);
    let rec = dir.join("rec");
    let domain = 60 + std::process::id() % 40;
    let (c, p) = (controller.to_str().unwrap(), plant.to_str().unwrap());
    let node = start(&dir, domain, &["run", "--config", c], "controller.log");
    let first = start(&dir, domain, &["plant", "--config", p], "plant1.log");
    wait_for(&rec, "three steering decisions", one_session_steered);
    crash(first);
    let second = start(&dir, domain, &["plant", "--config", p], "plant2.log");
    let restarted = |d: &msgs::Decision| d.fallback.contains("clock went back");
    wait_for(&rec, "three steering decisions after the restart", |s| {
        let d = s[0].decisions();
        d.iter()
            .position(restarted)
            .is_some_and(|i| d[i..].iter().filter(|d| steering(d)).count() >= 3)
    });
    interrupt(second);
    interrupt(node);

    let s = &sessions(&rec)[0];
    let d = s.decisions();
    let at = d.iter().position(restarted).unwrap();
    assert_eq!(d.iter().filter(|d| restarted(d)).count(), 1, "one restart");
    assert!(
        d[..at].iter().all(|d| d.fallback.is_empty()),
        "{:?}",
        d[..at].iter().map(|d| &d.fallback).collect::<Vec<_>>()
    );
    assert!(d[at].yaw_offset.iter().all(|y| *y == 0.0));
    assert!(
        d[at].header.stamp.as_nanos() <= 10_000_000_000,
        "the first decision on the new timeline, at its first control instant"
    );
    let resumed = d[at + 1..].iter().find(|d| steering(d)).unwrap();
    let from = s.reported_before(resumed.sequence);
    assert!(
        from.iter().all(|y| y.abs() < 4.0),
        "the new plant's turbines face the wind (within the deadband): {from:?}"
    );
    assert!(
        one_step(&resumed.yaw_offset, &from),
        "ramping from the new plant's turbines {from:?}: {:?}",
        resumed.yaw_offset
    );
    assert!(within_bounds(s));
    let report = common::replay_unscored(Session::files(&rec, &s.name));
    assert!(report.reproduced(), "{report:?}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// The controller crashes and a new one starts: its recording links to the crashed one's
/// (which keeps every decision it flushed); it commands nothing until the turbines report,
/// then the yaw they first reported until its first decision, which is one step from where
/// they are then (no jump to zero).
#[test]
fn a_restarted_controller_links_its_recording_and_starts_from_the_actual_yaw() {
    let dir = common::temp_dir("fault-controller");
    let (controller, plant) = configs(&dir);
    let rec = dir.join("rec");
    let domain = 100 + std::process::id() % 40;
    let (c, p) = (controller.to_str().unwrap(), plant.to_str().unwrap());
    let plant = start(&dir, domain, &["plant", "--config", p], "plant.log");
    let first = start(&dir, domain, &["run", "--config", c], "controller1.log");
    wait_for(&rec, "three steering decisions", one_session_steered);
    crash(first);
    // Session names are whole seconds: the next one must not take the crashed one's.
    let second = start(&dir, domain, &["run", "--config", c], "controller2.log");
    wait_for(&rec, "two steering decisions of the new controller", |s| {
        s.len() == 2 && s[1].decisions().iter().filter(|d| steering(d)).count() >= 2
    });
    interrupt(second);
    interrupt(plant);

    let s = sessions(&rec);
    assert_eq!(s.len(), 2);
    assert_eq!(s[1].metadata.get(PREVIOUS_SESSION), Some(&s[0].name));
    assert!(s[0].decisions().iter().filter(|d| steering(d)).count() >= 3);
    assert!(s.iter().all(within_bounds));

    // The new session commands nothing before the turbines report, then the yaw they first
    // reported until its first decision, which is one step from where they are then.
    let new = &s[1];
    let mut reported: Option<Vec<f64>> = None;
    for (topic, _, data) in &new.messages {
        match topic.as_str() {
            "/wind_farm/turbine_states" if reported.is_none() => {
                reported = Some(reported_yaw(data));
            }
            "/wind_farm/yaw_setpoints" => {
                let sp: msgs::YawSetpoints = from_cdr(data).unwrap();
                let held = reported
                    .as_ref()
                    .expect("no setpoints before the turbines report");
                assert_eq!(&sp.yaw_offset, held, "held where the turbines are");
            }
            "/wakesteer/decision" => {
                let d: msgs::Decision = from_cdr(data).unwrap();
                let from = new.reported_before(d.sequence);
                assert!(
                    one_step(&d.yaw_offset, &from),
                    "one step from {from:?}: {:?}",
                    d.yaw_offset
                );
                break;
            }
            _ => {}
        }
    }
    let reported = reported.expect("the turbines reported");
    assert!(
        reported.iter().any(|y| *y != 0.0),
        "the crashed controller had yawed the turbines"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// The link drops for 60 s and returns: `wakesteer demo` runs in a network namespace of the
/// test's own (so root) whose loopback goes down 12 s in. The plant goes on after each
/// lockstep timeout (overruns); the controller, hearing nothing for `rejoin_after`, joins
/// DDS again with a new participant (the peers' 50-s lease has expired by the time the link
/// is back, and they would not find each other again), counting the wind the plant published
/// meanwhile as lost; the loop then decides to the end,
/// every setpoint inside the bounds, its recording replaying byte for byte.
#[test]
fn the_loop_survives_the_link_dropping_for_60_s() {
    let dir = common::temp_dir("fault-link");
    let bin = env!("CARGO_BIN_EXE_wakesteer");
    let (out, summary, log) = (dir.join("demo"), dir.join("s.json"), dir.join("demo.log"));
    let script = format!(
        "set -e; ip link set lo up\n\
         ROS_LOCALHOST_ONLY=1 {bin} demo --minutes 10 --speed 20 \
           --config {ROOT}/tests/closed_loop/controller.yaml \
           --plant-config {ROOT}/tests/closed_loop/plant.yaml \
           -o {out} --json {summary} > {log} 2>&1 &\n\
         sleep 12; ip link set lo down; sleep 60; ip link set lo up\n\
         wait $!",
        out = out.display(),
        summary = summary.display(),
        log = log.display(),
    );
    let status = Command::new("unshare")
        .args(["--net", "sh", "-c", &script])
        .status()
        .expect("unshare (util-linux) runs");
    let log = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(
        status.success(),
        "{status} (a network namespace needs root): {}",
        &log[log.len().saturating_sub(3000)..]
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert!(
        s["sim_seconds"].as_f64().unwrap() >= 599.0,
        "ran to its end: {s}"
    );
    assert!(
        s["overruns"].as_u64().unwrap() >= 1,
        "the drop cost lockstep waits: {s}"
    );
    assert!(s["rejoins"].as_u64().unwrap() >= 1, "{s}");
    assert!(
        s["lost_wind"].as_u64().unwrap() >= 1,
        "the wind the plant published during the drop is counted lost: {s}"
    );
    let sessions = sessions(&out);
    assert_eq!(sessions.len(), 1);
    let decisions = sessions[0].decisions();
    let last = decisions.last().unwrap().header.stamp.as_nanos() as f64 / 1e9;
    assert!(
        last >= 580.0,
        "deciding again after the drop, to the end (last at {last} s)"
    );
    assert!(
        decisions.iter().rev().take(10).all(steering),
        "steering at the end"
    );
    assert!(within_bounds(&sessions[0]));
    let report = common::replay_unscored(Session::files(&out, &sessions[0].name));
    assert!(report.reproduced(), "{report:?}");
    std::fs::remove_dir_all(dir).unwrap();
}
