//! The closed loop over DDS: `wakesteer demo` runs the plant and the controller on loopback in
//! lockstep sim time; steering must make more energy than the greedy run in aligned wind, the
//! controller's recording must replay byte for byte, and two runs (one of them with DDS
//! Security) and the offline loop must agree exactly.

mod common;

use std::path::Path;
use std::process::Command;

use wakesteer::control::replay::Recording;

/// Runs `wakesteer demo` for 4 sim-minutes on the test's configurations in a DDS domain of
/// its own, on loopback only, with the `extra` arguments; returns its JSON summary.
fn demo(dir: &Path, domain: u32, extra: &[&str]) -> serde_json::Value {
    std::fs::create_dir_all(dir).unwrap();
    let summary = dir.join("summary.json");
    let out = Command::new(env!("CARGO_BIN_EXE_wakesteer"))
        .args(["demo", "--minutes", "4", "--speed", "20"])
        .args(["--config", CONTROLLER, "--plant-config", PLANT])
        .args(extra)
        .arg("-o")
        .arg(dir)
        .arg("--json")
        .arg(&summary)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap()
}

const CONTROLLER: &str = "tests/closed_loop/controller.yaml";
const PLANT: &str = "tests/closed_loop/plant.yaml";

#[test]
fn steering_beats_greedy_in_aligned_wind_and_the_recording_replays() {
    let dir = std::env::temp_dir().join(format!("wakesteer-loop-{}", std::process::id()));
    let s = demo(&dir, 101 + std::process::id() % 100, &[]);
    assert!(s["sim_seconds"].as_f64().unwrap() >= 239.0, "{s}");
    assert!(s["decisions"].as_u64().unwrap() >= 10, "{s}");
    assert_eq!(s["fallbacks"].as_u64(), Some(0), "{s}");
    assert_eq!(s["lockstep"].as_bool(), Some(true), "{s}");
    assert_eq!(s["overruns"].as_u64(), Some(0), "{s}");
    let gain = s["gain"].as_f64().unwrap();
    assert!(gain > 0.0, "energy gain over greedy {gain}: {s}");
    assert!(
        s["yaw_travel_deg_per_turbine_hour"].as_f64().unwrap() > 0.0,
        "{s}"
    );
    assert!(dir.join("demo.png").exists());

    let files = s["recordings"].as_array().unwrap().iter();
    let report = common::replay_unscored(files.map(|f| f.as_str().unwrap()));
    assert!(report.decisions >= 10 && report.reproduced(), "{report:?}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// Lockstep: a second demo with the same seed, secured (authenticated, access-controlled and
/// encrypted DDS, with the slower discovery that brings), and the offline loop give the same
/// energies, decisions and fallbacks, however the machine's load delays DDS or the optimiser.
#[test]
fn the_demo_is_the_same_whatever_the_machine_or_security_and_equals_the_offline_loop() {
    let base = std::env::temp_dir().join(format!("wakesteer-lockstep-{}", std::process::id()));
    // Above the other test's domains, and the secured one within its keystore's 0-230.
    let domain = 202 + std::process::id() % 28;
    let (a, b) = (
        demo(&base.join("a"), domain, &[]),
        demo(&base.join("b"), domain + 1, &["--secure"]),
    );
    // Through the same JSON text as the demo's (serde_json parses floats to within an ulp).
    let offline_json = base.join("offline.json");
    common::wakesteer_ok([
        "simulate",
        "--minutes",
        "4",
        "--config",
        CONTROLLER,
        "--plant-config",
        PLANT,
        "--json",
        offline_json.to_str().unwrap(),
    ]);
    let offline: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&offline_json).unwrap()).unwrap();
    for key in [
        "energy_steering_mwh",
        "energy_greedy_mwh",
        "decisions",
        "fallbacks",
        "yaw_travel_deg_per_turbine_hour",
        "drive_starts",
    ] {
        assert_eq!(a[key], b[key], "{key}: {a}\n{b}");
        assert_eq!(a[key], offline[key], "{key}: {a}\n{offline}");
    }
    // The secured node's recording replays byte for byte, as the unsecured one's does.
    let files = b["recordings"].as_array().unwrap().iter();
    let report = common::replay_unscored(files.map(|f| f.as_str().unwrap()));
    assert!(report.decisions >= 10 && report.reproduced(), "{report:?}");
    std::fs::remove_dir_all(base).unwrap();
}

/// The node over DDS with a model that fails in the loop: every decision falls back to zero
/// offsets, with the reason on the decision topic (read back from the node's recording).
#[test]
fn a_node_whose_model_returns_nan_falls_back_on_every_decision() {
    use wakesteer::control::config::NodeConfig;
    use wakesteer::io::{msgs, record::from_cdr};
    use wakesteer::plant::PlantConfig;

    let dir = std::env::temp_dir().join(format!("wakesteer-nan-node-{}", std::process::id()));
    let mut node = NodeConfig::load(Path::new("tests/closed_loop/controller.yaml")).unwrap();
    node.use_sim_time = true;
    node.recording.dir = dir.clone();
    let mut plant = PlantConfig::load(Path::new("tests/closed_loop/plant.yaml")).unwrap();
    plant.duration = 90.0;
    plant.speed = 20.0;
    let (farm, _) = node.load_farm().unwrap();
    // A domain of its own (not the other test's), on loopback only.
    std::env::set_var("ROS_DOMAIN_ID", (1 + std::process::id() % 100).to_string());
    std::env::set_var("ROS_LOCALHOST_ONLY", "1");
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap();
    let topic = node.topics.decision.clone();
    let report = runtime.block_on(async {
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let farm: &'static _ = Box::leak(Box::new(farm));
        let controller = tokio::spawn(wakesteer::ros::run_with_model(
            node,
            farm,
            &common::NanModel,
            async {
                let _ = stop_rx.await;
            },
        ));
        wakesteer::ros::run_plant(plant, std::future::pending())
            .await
            .unwrap();
        let _ = stop_tx.send(());
        controller.await.unwrap().unwrap()
    });
    assert!(report.decisions >= 5, "{report:?}");
    assert_eq!(report.counters.fallbacks, report.decisions, "{report:?}");
    let mut decisions = 0;
    for file in &report.files {
        for m in Recording::read(file).unwrap().messages {
            if m.topic == topic {
                let d: msgs::Decision = from_cdr(&m.data).unwrap();
                assert!(d.fallback.contains("NaN"), "{:?}", d.fallback);
                assert!(d.yaw_offset.iter().all(|y| *y == 0.0), "{:?}", d.yaw_offset);
                decisions += 1;
            }
        }
    }
    assert_eq!(decisions, report.decisions);
    std::fs::remove_dir_all(dir).unwrap();
}
