//! Learning from operation: `simulate` records the plant's truth apart and deterministically,
//! datasets from recordings drop windows with moving drives or turbines down and split by
//! time block, SCADA tables are read or refused by name, and `calibrate` recovers a plant's
//! knobs.

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use wakesteer::calibrate::{fit, Calibration, FitOptions};
use wakesteer::control::config::NodeConfig;
use wakesteer::control::replay::{Recorded, Recording};
use wakesteer::dataset::operation::{self, Windowing};
use wakesteer::dataset::{self, Sample};
use wakesteer::farm::playgen::Style;
use wakesteer::io::msgs;
use wakesteer::io::record::{from_cdr, to_cdr, SIMULATION_ONLY};
use wakesteer::objective::angle_diff;
use wakesteer::plant::PlantConfig;
use wakesteer::simulate::{simulate, Summary, TRUE_WIND_TOPIC};
use wakesteer::wake::{RotorAverage, Turbulence, Variant};

/// Four V80s in a row 5 D apart, a plant blowing along it (veering 262° → 278° over the
/// hour) with a vane bias and an outage of B, and a random campaign; files in `dir`.
fn campaign_configs(dir: &Path, truth: &str) -> (NodeConfig, PlantConfig) {
    let root = env!("CARGO_MANIFEST_DIR");
    std::fs::write(
        dir.join("row.yaml"),
        format!(
            "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {{id: A, x: 0, y: 0}}\n  - {{id: B, x: 400, y: 0}}\n  - {{id: C, x: 800, y: 0}}\n  - {{id: D, x: 1200, y: 0}}\n"
        ),
    )
    .unwrap();
    std::fs::write(
        dir.join("plant.yaml"),
        format!(
            "layout: row.yaml\nrotor_average: centre\n{truth}\nwind: {{kind: generator, direction: 262.0, veer: 16.0, direction_std: 0.0, speed: 8.0, speed_std: 0.0, ti_std: 0.0}}\noutages: [{{turbine: B, start: 600.0, end: 900.0}}]\nnoise: {{speed_bias: 0.0, speed_std: 0.0, direction_bias: 2.0, direction_std: 0.0, ti_std: 0.0}}\nduration: 1800.0\n"
        ),
    )
    .unwrap();
    std::fs::write(
        dir.join("controller.yaml"),
        "layout: row.yaml\nobjective: {rotor_average: centre}\ncontrol: {exploration: {kind: random, seed: 3, dwell_seconds: 300, amplitude: 10}}\n",
    )
    .unwrap();
    (
        NodeConfig::load(&dir.join("controller.yaml")).unwrap(),
        PlantConfig::load(&dir.join("plant.yaml")).unwrap(),
    )
}

/// The campaign of [`campaign_configs`] simulated and recorded in `dir/rec`, and its dataset
/// in `dir/data`, windows of 30 s in blocks of `block_seconds`.
fn campaign_dataset(
    dir: &Path,
    truth: &str,
    block_seconds: f64,
) -> (NodeConfig, Summary, Windowing, operation::Built) {
    let (node, plant) = campaign_configs(dir, truth);
    let run = simulate(&node, &plant, Some(&dir.join("rec")))
        .unwrap()
        .summary();
    let w = Windowing {
        average_seconds: 30.0,
        block_seconds,
        ..Windowing::default()
    };
    let built = operation::from_recordings(&run.recordings, &w, &dir.join("data")).unwrap();
    (node, run, w, built)
}

/// A message's bytes, a decision's with its one wall-clock field, compute_seconds, zeroed.
fn without_wall_time(m: &Recorded, node: &NodeConfig) -> Vec<u8> {
    if m.topic != node.topics.decision {
        return m.data.clone();
    }
    let mut d: msgs::Decision = from_cdr(&m.data).unwrap();
    d.compute_seconds = 0.0;
    to_cdr(&d).unwrap()
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut f: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    f.sort();
    f
}

#[test]
fn simulate_records_the_truth_apart_deterministically_and_replays() {
    let dir = common::temp_dir("learn-sim");
    let (node, plant) = campaign_configs(&dir, "");
    let a = simulate(&node, &plant, Some(&dir.join("a")))
        .unwrap()
        .summary();
    let b = simulate(&node, &plant, Some(&dir.join("b")))
        .unwrap()
        .summary();
    let (fa, fb) = (files(&dir.join("a")), files(&dir.join("b")));
    assert_eq!(fa.len(), 1);
    let (ra, rb) = (
        Recording::read(&fa[0]).unwrap(),
        Recording::read(&fb[0]).unwrap(),
    );
    assert_eq!(ra.session, rb.session);
    assert_eq!(ra.messages.len(), rb.messages.len());
    for (x, y) in ra.messages.iter().zip(&rb.messages) {
        assert_eq!((&x.topic, x.log_time), (&y.topic, y.log_time));
        assert!(
            without_wall_time(x, &node) == without_wall_time(y, &node),
            "two runs differ on {} at {}",
            x.topic,
            x.log_time
        );
    }
    assert_eq!(a.energy_steering_mwh, b.energy_steering_mwh);

    let report = common::replay_unscored(&a.recordings);
    assert!(
        report.reproduced() && report.decisions == a.decisions,
        "{report:?}"
    );

    // The truth is on a channel of its own, marked simulation-only, and differs from what
    // the controller measured by the vane's bias.
    let bytes = std::fs::read(&fa[0]).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let truth = summary
        .channels
        .values()
        .find(|c| c.topic == TRUE_WIND_TOPIC)
        .expect("a truth channel");
    assert_eq!(
        truth.metadata.get(SIMULATION_ONLY).map(String::as_str),
        Some("true")
    );
    for c in summary
        .channels
        .values()
        .filter(|c| c.topic != TRUE_WIND_TOPIC)
    {
        assert!(!c.metadata.contains_key(SIMULATION_ONLY), "{}", c.topic);
    }
    let rec = Recording::read(&fa[0]).unwrap();
    let winds = |topic: &str| -> Vec<msgs::WindCondition> {
        rec.messages
            .iter()
            .filter(|m| m.topic == topic)
            .map(|m| from_cdr(&m.data).unwrap())
            .collect()
    };
    let (measured, true_wind) = (winds(&node.topics.wind_condition), winds(TRUE_WIND_TOPIC));
    assert_eq!(measured.len(), true_wind.len());
    assert!(measured.len() >= 1800);
    for (m, t) in measured.iter().zip(&true_wind) {
        assert_eq!(m.header.stamp, t.header.stamp);
        assert!((angle_diff(t.direction, m.direction) - 2.0).abs() < 1e-9);
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// Each turbine's nacelle heading over time, from the recording's truth (the true direction
/// less the measured offset), by log time [s].
fn headings(rec: &Recording, node: &NodeConfig) -> Vec<(f64, Vec<f64>)> {
    let mut wd = None;
    let mut out = Vec::new();
    for m in &rec.messages {
        if m.topic == TRUE_WIND_TOPIC {
            wd = Some(from_cdr::<msgs::WindCondition>(&m.data).unwrap().direction);
        } else if m.topic == node.topics.turbine_states {
            let s: msgs::TurbineStates = from_cdr(&m.data).unwrap();
            let wd = wd.expect("the truth comes first");
            out.push((
                m.log_time as f64 / 1e9,
                s.turbines.iter().map(|t| wd - t.yaw_offset).collect(),
            ));
        }
    }
    out
}

#[test]
fn recordings_make_a_dataset_without_moving_drives_or_outages_split_by_time_block() {
    let dir = common::temp_dir("learn-dataset");
    let (node, run, w, built) = campaign_dataset(&dir, "", 120.0);
    let c = built.spec.windows;
    assert_eq!(c.total, 60);
    assert_eq!(c.down, 10, "B's outage covers 600-900 s: {c:?}");
    assert!(c.moving >= 10 && c.kept >= 20, "{c:?}");
    assert_eq!(c.kept + c.down + c.moving + c.gaps + c.flagged, c.total);
    let m = dataset::verify(&dir.join("data")).unwrap();
    assert!(m.spec.simulated().is_none());

    let splits: Vec<Vec<Sample>> = (0..3)
        .map(|s| dataset::load_split(&dir.join("data"), s).unwrap())
        .collect();
    assert_eq!(splits.iter().map(Vec::len).sum::<usize>() as u64, c.kept);
    assert!(
        splits.iter().all(|s| !s.is_empty()),
        "every split has windows"
    );
    let blocks: Vec<BTreeSet<u64>> = splits
        .iter()
        .map(|s| s.iter().map(|x| x.scenario).collect())
        .collect();
    for i in 0..3 {
        for j in i + 1..3 {
            assert!(
                blocks[i].is_disjoint(&blocks[j]),
                "a block in splits {i} and {j}"
            );
        }
    }

    // The truth shows every kept window with all turbines up and no drive moving by more
    // than the deadband step of following the veer (4°, the plant's deadband).
    let rec = Recording::read(&run.recordings[0]).unwrap();
    let op = operation::windows_from_recordings(std::slice::from_ref(&rec), &w).unwrap();
    assert_eq!(op.windows.len() as u64, c.kept);
    let heads = headings(&rec, &node);
    for win in &op.windows {
        let start = win.start;
        assert!(
            !(600.0..900.0).contains(&start),
            "a window with B down: {start}"
        );
        let inside: Vec<&Vec<f64>> = heads
            .iter()
            .filter(|(t, _)| *t >= start && *t < start + 30.0)
            .map(|(_, h)| h)
            .collect();
        assert_eq!(inside.len(), 30);
        let mean = |h: &Vec<f64>| h.iter().sum::<f64>() / h.len() as f64;
        for (i, id) in ["A", "B", "C", "D"].iter().enumerate() {
            let (mut alone, mut with_all) = (0.0f64, 0.0f64);
            for h in &inside {
                let moved = angle_diff(inside[0][i], h[i]);
                let farm = mean(h) - mean(inside[0]);
                alone = alone.max((moved - farm).abs());
                with_all = with_all.max(moved.abs());
            }
            assert!(
                alone < 4.5,
                "{id} moved {alone}° against the farm at {start} s"
            );
            assert!(with_all < 4.5, "{id} moved {with_all}° at {start} s");
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn calibrate_recovers_the_plants_knobs() {
    let dir = common::temp_dir("learn-calibrate");
    let truth = "truth: {yaw_loss_exponent: 2.0, expansion_scale: 1.4}";
    let (.., built) = campaign_dataset(&dir, truth, 60.0);
    assert!(built.spec.windows.kept >= 20);
    let (train, test) = (
        dataset::load_split(&dir.join("data"), 0).unwrap(),
        dataset::load_split(&dir.join("data"), 2).unwrap(),
    );
    let opts = FitOptions {
        variant: Variant::Niayifar,
        rotor_average: RotorAverage::Centre,
        turbulence: Turbulence::None,
    };
    let f = fit(&built.spec.turbine, &train, &test, opts, &|_| {}).unwrap();
    let c: Calibration = f.calibration;
    assert!((c.expansion_scale - 1.4).abs() < 0.05, "{c:?}");
    assert!((c.yaw_loss_exponent - 2.0).abs() < 0.1, "{c:?}");
    assert!((c.direction_bias - 2.0).abs() < 0.2, "{c:?}");
    assert!(
        f.train_after.farm_rmse_pct < 0.1 * f.train_before.farm_rmse_pct,
        "{f:?}"
    );
    assert!(
        f.test_after.farm_rmse_pct < f.test_before.farm_rmse_pct,
        "{f:?}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// A SCADA table of the row: three 10-minute windows of normal operation, then one with each
/// of a turbine down, flagged and yawing, then one missing a turbine's row.
fn scada_table() -> String {
    let mut t = String::from("time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\n");
    for (k, status) in [0, 0, 0, 1, 2, 3, 0].iter().enumerate() {
        let time = format!("2024-03-01T{:02}:{:02}:00Z", k / 6, 10 * (k % 6));
        for (i, id) in ["A", "B", "C", "D"].iter().enumerate() {
            if k == 6 && i == 3 {
                continue;
            }
            let s = if i == 1 { *status } else { 0 };
            let power = [1200.0, 500.0, 450.0, 440.0][i];
            t += &format!(
                "{time},{id},{power},{},{},{},{s}\n",
                8.0 - i as f64,
                270.5,
                5.0 * (i == 0) as u8 as f64
            );
        }
    }
    t
}

fn from_scada(dir: &Path, table: &str) -> wakesteer::Result<operation::Built> {
    std::fs::write(dir.join("scada.csv"), table).unwrap();
    let _ = dataset::remove(&dir.join("data"));
    operation::from_scada(
        &dir.join("scada.csv"),
        &dir.join("row.yaml"),
        Some(0.06),
        &Windowing {
            block_seconds: 600.0,
            style: Style::SingleString,
            ..Windowing::default()
        },
        &dir.join("data"),
    )
}

#[test]
fn scada_tables_are_read_with_their_flags_or_refused_by_name() {
    let dir = common::temp_dir("learn-scada");
    campaign_configs(&dir, "");
    let built = from_scada(&dir, &scada_table()).unwrap();
    let c = built.spec.windows;
    assert_eq!(
        (c.total, c.kept, c.down, c.flagged, c.moving, c.gaps),
        (7, 3, 1, 1, 1, 1)
    );
    assert_eq!(built.spec.windowing.average_seconds, 600.0);
    let samples = dataset::load_split(&dir.join("data"), 0).unwrap();
    let s = &samples[0];
    assert_eq!(s.power, vec![1.2e6, 5e5, 4.5e5, 4.4e5]);
    assert_eq!(s.yaw, vec![5.0, 0.0, 0.0, 0.0]);
    // From 270.5° only A is free: the free stream is its anemometer.
    assert!((s.wind.ws - 8.0).abs() < 1e-12 && (s.wind.wd - 270.5).abs() < 1e-9);

    let refused = |table: String, needle: &str| {
        let e = from_scada(&dir, &table).unwrap_err().to_string();
        assert!(e.contains(needle), "{needle:?} not in {e}");
    };
    let t = scada_table();
    refused(
        t.replace(",status\n", "\n").replace(",0\n", "\n"),
        "no column \"status\"",
    );
    refused(t.replace("power_kw", "power"), "names no unit");
    refused(
        t.replace("1200,", "1.2,")
            .replace("500,", "0.5,")
            .replace("450,", "0.45,")
            .replace("440,", "0.44,"),
        "larger unit",
    );
    refused(
        t.replace(",C,", ",WT99,"),
        "\"WT99\" is not a turbine of the layout",
    );
    refused(t.replace(",0\n", ",7\n"), "column status");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn an_objective_reads_the_measured_direction_less_its_bias() {
    use wakesteer::control::config::{ObjectiveConfig, ObjectiveKind};
    use wakesteer::farm::turbine::Turbine;
    use wakesteer::wake::{Tuning, WakeModel};
    use wakesteer::WindCondition;

    let tuning = Calibration {
        expansion_scale: 1.3,
        yaw_loss_exponent: 2.0,
        direction_bias: 3.0,
    };
    let tuned = ObjectiveConfig {
        tuning,
        ..ObjectiveConfig::default()
    };
    let model = tuned.load(&Turbine::v80()).unwrap();
    let wake = WakeModel::default_v80()
        .with_tuning(Tuning {
            expansion_scale: 1.3,
            yaw_loss_exponent: 2.0,
        })
        .unwrap();
    let xy = [[0.0, 0.0], [560.0, 0.0], [1120.0, 0.0]];
    let yaw = [20.0, 10.0, 0.0];
    let measured = WindCondition::new(8.0, 273.0, 0.06);
    let truth = WindCondition::new(8.0, 270.0, 0.06);
    let got = model
        .prepare(&xy, measured)
        .unwrap()
        .farm_power(&yaw)
        .unwrap();
    let want = wakesteer::FarmModel::prepare(&wake, &xy, truth)
        .unwrap()
        .farm_power(&yaw)
        .unwrap();
    assert_eq!(got, want);

    // The default stays out of recorded configurations; a surrogate takes only the bias.
    let text = serde_norway::to_string(&ObjectiveConfig::default()).unwrap();
    assert!(!text.contains("tuning"), "{text}");
    let surrogate = ObjectiveConfig {
        kind: ObjectiveKind::Surrogate,
        tuning,
        ..ObjectiveConfig::default()
    };
    let e = surrogate.load(&Turbine::v80()).err().unwrap().to_string();
    assert!(e.contains("objective.tuning"), "{e}");
}

#[test]
fn fine_tuning_takes_a_calibrated_prior_into_a_residual_model_only() {
    let dir = common::temp_dir("learn-prior");
    campaign_dataset(&dir, "truth: {yaw_loss_exponent: 2.0}", 60.0);
    std::fs::write(
        dir.join("calibrated.yaml"),
        "kind: wake_model\nrotor_average: centre\ntuning: {yaw_loss_exponent: 2.0, direction_bias: 2.0}\n",
    )
    .unwrap();
    let at = |p: &str| dir.join(p).to_str().unwrap().to_owned();
    let train = |init: &str, out: &str| {
        common::wakesteer([
            "train",
            "--init",
            init,
            "--prior",
            &at("calibrated.yaml"),
            "--data",
            &at("data"),
            "--steps",
            "2",
            "--validate-every",
            "2",
            "-o",
            &at(out),
        ])
    };
    let out = train("models/wakesteer-residual", "model");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("model/config.json")).unwrap())
            .unwrap();
    let prior = &config["residual"]["prior"];
    assert_eq!(prior["rotor_average"], "centre");
    assert_eq!(prior["calibration"]["direction_bias"], 2.0);
    assert_eq!(prior["calibration"]["yaw_loss_exponent"], 2.0);
    assert!(
        config["trained_on"]
            .as_str()
            .unwrap()
            .contains("calibrated"),
        "{config}"
    );
    // The model answers from the calibrated prior: its own objective loads and predicts.
    std::fs::write(
        dir.join("surrogate.yaml"),
        "kind: surrogate\nrotor_average: centre\nmodel: model\n",
    )
    .unwrap();
    let text = common::wakesteer_ok([
        "predict",
        "--data",
        &at("data"),
        "--all",
        "--objective",
        &at("surrogate.yaml"),
    ]);
    assert!(String::from_utf8_lossy(&text).contains("farm RMSE"));

    let refused = train("models/wakesteer-cpu", "graph");
    let e = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && e.contains("only a residual model"),
        "{e}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}
