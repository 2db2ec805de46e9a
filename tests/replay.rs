//! Replay and determinism: the committed recordings replay to their golden summaries, the
//! same inputs and seed give the same decision records, replay(A) reproduces A, and damaged
//! or foreign files get a clear message.

mod common;

use common::temp_dir;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::Value;
use wakesteer::control::replay::{replay, Recording, ScoreOptions};
use wakesteer::io::msgs::{Decision, YawSetpoints};
use wakesteer::io::record::{from_cdr, to_cdr, Recorder, Rotation, RECORDING_FORMAT_VERSION};

/// Equal JSON, numbers within a relative 1e-9 (the golden files were written by a release
/// build; the arithmetic is the same, but the margin costs nothing).
fn assert_json_close(got: &Value, want: &Value, at: &str) {
    match (got, want) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{at}: {a} != {b}");
        }
        (Value::Array(a), Value::Array(b)) => {
            assert_eq!(a.len(), b.len(), "{at}: length");
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                assert_json_close(x, y, &format!("{at}[{i}]"));
            }
        }
        (Value::Object(a), Value::Object(b)) => {
            assert_eq!(
                a.keys().collect::<Vec<_>>(),
                b.keys().collect::<Vec<_>>(),
                "{at}: keys"
            );
            for (k, x) in a {
                assert_json_close(x, &b[k], &format!("{at}.{k}"));
            }
        }
        _ => assert_eq!(got, want, "{at}"),
    }
}

#[test]
fn committed_recordings_replay_to_their_golden_summaries() {
    let mut goldens: Vec<PathBuf> = std::fs::read_dir("recordings")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".replay.json"))
        .collect();
    goldens.sort();
    assert!(goldens.len() >= 2, "{goldens:?}");
    // One thread per recording: each replay is single-threaded.
    std::thread::scope(|scope| {
        for golden in &goldens {
            scope.spawn(move || replays_to(golden));
        }
    });
}

fn replays_to(golden: &Path) {
    let want: Value = serde_json::from_str(&std::fs::read_to_string(golden).unwrap()).unwrap();
    let mcap = golden.to_string_lossy().replace(".replay.json", ".mcap");
    let recording = Recording::read(Path::new(&mcap)).unwrap();
    assert!(recording.truncated.is_none(), "{mcap}");
    let report = replay(
        &[recording],
        ScoreOptions {
            bound_evaluations: want["bound_evaluations"].as_u64().unwrap(),
        },
    )
    .unwrap();
    assert!(report.reproduced(), "{mcap}: {report:?}");
    assert!(report.decisions > 20, "{mcap}");
    assert_json_close(
        &serde_json::to_value(&report).unwrap(),
        &want,
        &golden.display().to_string(),
    );
}

fn wind_csv(path: &Path) {
    let mut text = String::from("t,speed,direction,ti\n");
    for k in 0..240 {
        let speed = if k == 100 {
            "nan".to_string()
        } else {
            format!("{:.3}", 8.0 + (k as f64 / 50.0).sin())
        };
        text += &format!("{k},{speed},{:.3},0.06\n", 262.0 + 16.0 * k as f64 / 240.0);
    }
    std::fs::write(path, text).unwrap();
}

fn dry_run(wind: &Path, out: &Path) -> PathBuf {
    let (wind, dir) = (wind.to_str().unwrap(), out.to_str().unwrap());
    common::wakesteer_ok([
        "dry-run",
        "--unavailable",
        "WT07",
        "--wind",
        wind,
        "-o",
        dir,
    ]);
    out.join("dry_run_000.mcap")
}

/// Three V80s in a row, as `dir/row.yaml`.
fn row_layout(dir: &Path) {
    let root = env!("CARGO_MANIFEST_DIR");
    std::fs::write(
        dir.join("row.yaml"),
        format!(
            "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {{id: A, x: 0, y: 0}}\n  - {{id: B, x: 560, y: 0}}\n  - {{id: C, x: 1120, y: 0}}\n"
        ),
    )
    .unwrap();
}

/// A dry run of `dir/c.yaml` on `dir/wind.csv`, recorded in `dir/out`.
fn dry_run_in(dir: &Path, out: &str) -> Recording {
    let at = |name: &str| dir.join(name).to_str().unwrap().to_owned();
    common::wakesteer_ok([
        "dry-run",
        "--config",
        &at("c.yaml"),
        "--wind",
        &at("wind.csv"),
        "-o",
        &at(out),
    ]);
    Recording::read(&dir.join(out).join("dry_run_000.mcap")).unwrap()
}

/// The decision records with the one wall-clock field, compute_seconds, zeroed.
fn decision_records(rec: &Recording) -> Vec<(u64, Vec<u8>)> {
    rec.messages
        .iter()
        .filter(|m| m.topic == rec.config.topics.decision)
        .map(|m| {
            let mut d: Decision = from_cdr(&m.data).unwrap();
            d.compute_seconds = 0.0;
            (m.log_time, to_cdr(&d).unwrap())
        })
        .collect()
}

#[test]
fn same_inputs_and_seed_give_identical_records_and_replay_reproduces_them() {
    let dir = temp_dir("determinism");
    wind_csv(&dir.join("wind.csv"));
    let a = Recording::read(&dry_run(&dir.join("wind.csv"), &dir.join("a"))).unwrap();
    let b = Recording::read(&dry_run(&dir.join("wind.csv"), &dir.join("b"))).unwrap();
    let (da, db) = (decision_records(&a), decision_records(&b));
    assert_eq!(da.len(), 23);
    assert!(da == db, "record A equals record B");
    let others = |r: &Recording| -> Vec<(String, u64, Vec<u8>)> {
        r.messages
            .iter()
            .filter(|m| m.topic != r.config.topics.decision)
            .map(|m| (m.topic.clone(), m.log_time, m.data.clone()))
            .collect()
    };
    assert!(others(&a) == others(&b), "inputs and setpoints identical");

    let report = replay(
        &[a],
        ScoreOptions {
            bound_evaluations: 0,
        },
    )
    .unwrap();
    assert!(report.reproduced(), "replay(A) equals A: {report:?}");
    assert_eq!(report.decisions, 23);
    assert_eq!(report.fallbacks, 1, "the NaN message");
    // Steering travel: the setpoints' change of offsets, per turbine and hour.
    let setpoints: Vec<(u64, YawSetpoints)> = b
        .messages
        .iter()
        .filter(|m| m.topic == b.config.topics.yaw_setpoints)
        .map(|m| (m.log_time, from_cdr(&m.data).unwrap()))
        .collect();
    let degrees: f64 = setpoints
        .windows(2)
        .flat_map(|w| {
            let (a, b) = (&w[0].1.yaw_offset, &w[1].1.yaw_offset);
            a.iter()
                .zip(b)
                .map(|(x, y)| (y - x).abs())
                .collect::<Vec<_>>()
        })
        .sum();
    let hours = (setpoints.last().unwrap().0 - setpoints[0].0) as f64 / 3.6e12;
    let want = degrees / (setpoints[0].1.yaw_offset.len() as f64 * hours);
    let got = report.steering_travel.unwrap();
    assert!(
        degrees > 100.0 && (got - want).abs() < 1e-9 * want,
        "{got} vs {want}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn table_decisions_repeat_byte_for_byte_and_replay_from_the_recording_alone() {
    let dir = temp_dir("table");
    row_layout(&dir);
    let at = |name: &str| dir.join(name).to_str().unwrap().to_owned();
    common::wakesteer_ok([
        "yaw-table",
        "--layout",
        &at("row.yaml"),
        "--ti",
        "0.06",
        "--ws",
        "6..10",
        "--wd-step",
        "5",
        "--evaluations",
        "100",
        "--yaw-min",
        "-25",
        "--yaw-max",
        "25",
        "-o",
        &at("table.json"),
    ]);
    std::fs::write(
        dir.join("c.yaml"),
        "layout: row.yaml\nobjective: {uncertainty: null}\ncontrol: {optimiser: {kind: table, path: table.json}}\n",
    )
    .unwrap();
    wind_csv(&dir.join("wind.csv"));
    let (a, b) = (dry_run_in(&dir, "a"), dry_run_in(&dir, "b"));
    assert!(
        decision_records(&a) == decision_records(&b),
        "record A equals record B"
    );
    let table = wakesteer::table::YawTable::load(&dir.join("table.json")).unwrap();
    assert_eq!(
        a.farm.table.as_ref(),
        Some(&table),
        "the recording carries the table"
    );
    let decisions: Vec<Decision> = a
        .messages
        .iter()
        .filter(|m| m.topic == a.config.topics.decision)
        .map(|m| from_cdr(&m.data).unwrap())
        .collect();
    let steered = decisions
        .iter()
        .filter(|d| d.optimiser == "table" && d.yaw_offset[0] != 0.0)
        .count();
    assert!(steered > 10, "{steered} steered decisions");

    // The table file may change or go: the replay needs only the recording.
    std::fs::remove_file(dir.join("table.json")).unwrap();
    let report = replay(
        &[a],
        ScoreOptions {
            bound_evaluations: 500,
        },
    )
    .unwrap();
    assert!(report.reproduced(), "replay(A) equals A: {report:?}");
    // Scored like any decision: by the wake model at the recorded wind, beside the anytime
    // optimiser's bound there (a table steering the filtered wind from bins 5° apart
    // captures less of it than a search at the filtered wind: 75 % against 81 % here).
    let (decided, bound) = (
        report.mean_gain_decided.unwrap(),
        report.mean_gain_bound.unwrap(),
    );
    assert!(decided > 0.05 && bound > decided, "{decided} of {bound}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// Campaigns decide from the time and the seed alone: a toggle and a random exploration
/// repeat byte for byte, replay from the recording, and every decision names its mode.
#[test]
fn exploration_decisions_repeat_and_replay_byte_for_byte() {
    let dir = temp_dir("exploration");
    row_layout(&dir);
    wind_csv(&dir.join("wind.csv"));
    for (name, exploration, modes) in [
        (
            "toggle",
            "{kind: toggle, block_seconds: 60}",
            &["toggle on: anytime", "toggle off"][..],
        ),
        (
            "random",
            "{kind: random, seed: 5, dwell_seconds: 60, amplitude: 15}",
            &["random"][..],
        ),
    ] {
        std::fs::write(
            dir.join("c.yaml"),
            format!(
                "layout: row.yaml\nobjective: {{uncertainty: null}}\ncontrol: {{exploration: {exploration}}}\n"
            ),
        )
        .unwrap();
        let (a, b) = (
            dry_run_in(&dir, &format!("{name}_a")),
            dry_run_in(&dir, &format!("{name}_b")),
        );
        assert!(
            decision_records(&a) == decision_records(&b),
            "{name}: A equals B"
        );
        let seen: std::collections::BTreeSet<String> = a
            .messages
            .iter()
            .filter(|m| m.topic == a.config.topics.decision)
            .map(|m| from_cdr::<Decision>(&m.data).unwrap())
            .filter(|d| d.fallback.is_empty())
            .map(|d| d.optimiser)
            .collect();
        assert_eq!(
            seen,
            modes.iter().map(|m| m.to_string()).collect(),
            "{name}"
        );
        let report = replay(
            &[a],
            ScoreOptions {
                bound_evaluations: 0,
            },
        )
        .unwrap();
        assert!(
            report.reproduced(),
            "{name}: replay(A) equals A: {report:?}"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_truncated_recording_replays_as_far_as_it_goes() {
    let bytes = std::fs::read("recordings/hornsrev1_veer_outage.mcap").unwrap();
    let dir = temp_dir("truncated");
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 5]).unwrap();
    let rec = Recording::read(&cut).unwrap();
    assert!(rec.truncated.is_some());
    let report = replay(
        &[rec],
        ScoreOptions {
            bound_evaluations: 0,
        },
    )
    .unwrap();
    assert!(report.decisions > 10 && report.reproduced(), "{report:?}");
    assert_eq!(report.truncated.len(), 1);

    let out = common::wakesteer(["replay", "--bound-evaluations", "0", cut.to_str().unwrap()]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("truncated recording"));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn foreign_files_and_other_versions_are_refused_by_name() {
    let dir = temp_dir("foreign");
    let text = dir.join("notes.mcap");
    std::fs::write(&text, "not a recording").unwrap();
    let e = Recording::read(&text).unwrap_err().to_string();
    assert!(e.contains("not an MCAP file"), "{e}");

    let write = |prefix: &str, session: BTreeMap<String, String>| {
        Recorder::create(
            &dir,
            prefix,
            vec![],
            session,
            Rotation {
                max_bytes: 1 << 20,
                max_duration_ns: u64::MAX,
            },
        )
        .unwrap()
        .finish()
        .remove(0)
    };
    let head = dir.join("head.mcap");
    let bytes = std::fs::read("recordings/hornsrev1_stale_wind.mcap").unwrap();
    std::fs::write(&head, &bytes[..64]).unwrap();
    let e = Recording::read(&head).unwrap_err().to_string();
    assert!(e.contains("not a wakesteer recording"), "{e}");

    let empty = write("empty", BTreeMap::new());
    let e = Recording::read(&empty).unwrap_err().to_string();
    assert!(e.contains("lacks \"format_version\""), "{e}");

    let future = write(
        "future",
        BTreeMap::from([("format_version".to_string(), "99".to_string())]),
    );
    let e = Recording::read(&future).unwrap_err().to_string();
    assert!(
        e.contains("format version 99")
            && e.contains(&format!("reads version {RECORDING_FORMAT_VERSION}")),
        "{e}"
    );

    let out = common::wakesteer(["replay", future.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("format version 99"));
    std::fs::remove_dir_all(dir).unwrap();
}
