//! The closed loop over DDS: `wakesteer demo` runs the plant and the controller on loopback in
//! sim time; steering must make more energy than the greedy run in aligned wind, and the
//! controller's recording must replay byte for byte.

use std::process::Command;

use wakesteer::control::replay::{replay, Recording, ScoreOptions};

#[test]
fn steering_beats_greedy_in_aligned_wind_and_the_recording_replays() {
    let dir = std::env::temp_dir().join(format!("wakesteer-loop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let summary = dir.join("summary.json");
    let out = Command::new(env!("CARGO_BIN_EXE_wakesteer"))
        .args(["demo", "--minutes", "4", "--speed", "20"])
        .args(["--config", "tests/closed_loop/controller.yaml"])
        .args(["--plant-config", "tests/closed_loop/plant.yaml"])
        .arg("-o")
        .arg(&dir)
        .arg("--json")
        .arg(&summary)
        // A domain of its own, on loopback only.
        .env(
            "ROS_DOMAIN_ID",
            (101 + std::process::id() % 100).to_string(),
        )
        .env("ROS_LOCALHOST_ONLY", "1")
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert!(s["sim_seconds"].as_f64().unwrap() >= 239.0, "{s}\n{log}");
    assert!(s["decisions"].as_u64().unwrap() >= 10, "{s}\n{log}");
    assert_eq!(s["fallbacks"].as_u64(), Some(0), "{s}\n{log}");
    let gain = s["gain"].as_f64().unwrap();
    assert!(gain > 0.0, "energy gain over greedy {gain}: {s}");
    assert!(dir.join("demo.png").exists());

    let files: Vec<_> = s["recordings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| Recording::read(std::path::Path::new(f.as_str().unwrap())).unwrap())
        .collect();
    let report = replay(
        &files,
        ScoreOptions {
            bound_evaluations: 0,
        },
    )
    .unwrap();
    assert!(report.decisions >= 10 && report.reproduced(), "{report:?}");
    std::fs::remove_dir_all(dir).unwrap();
}
