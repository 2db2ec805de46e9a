//! Golden-file tests: every PyWake 2.6.20 case (rotor centre and gq4x4) through the library
//! and through the `farm-power` command-line contract.

mod common;

use std::path::Path;
use std::process::Command;

use serde_json::Value;
use wakesteer::farm::turbine::Turbine;
use wakesteer::io::cases::{CaseFile, CaseModel};

const FILES: [&str; 2] = [
    "tests/golden/pywake_cases.json",
    "tests/golden/pywake_cases_rotoravg.json",
];

/// 1e-7 relative, or 1e-3 absolute where PyWake's value is zero (docs/wake-model.md §0).
fn close(ours: f64, pywake: f64) -> bool {
    if pywake == 0.0 {
        ours.abs() <= 1e-3
    } else {
        ((ours - pywake) / pywake).abs() <= 1e-7
    }
}

fn expected(case: &Value, key: &str) -> Vec<f64> {
    match &case[key] {
        Value::Array(a) => a.iter().map(|v| v.as_f64().unwrap()).collect(),
        v => vec![v.as_f64().unwrap()],
    }
}

fn compare(id: &str, key: &str, ours: &[f64], pywake: &[f64], worst: &mut f64) {
    assert_eq!(ours.len(), pywake.len(), "{id}: {key} length");
    for (i, (o, p)) in ours.iter().zip(pywake).enumerate() {
        assert!(close(*o, *p), "{id}: {key}[{i}] = {o}, PyWake {p}");
        if *p != 0.0 {
            *worst = worst.max(((o - p) / p).abs());
        }
    }
}

#[test]
fn library_matches_every_pywake_case() {
    let turbine = Turbine::v80();
    for file in FILES {
        let text = std::fs::read_to_string(file).unwrap();
        let raw: Value = serde_json::from_str(&text).unwrap();
        let parsed = CaseFile::parse(&text).unwrap();
        assert_eq!(parsed.cases.len(), 150);
        let mut worst: f64 = 0.0;
        // The same per-case evaluation as `farm-power` (CaseFile::evaluate).
        let outputs = parsed.evaluate(&CaseModel::Wake(turbine.clone())).unwrap();
        let cases = parsed.cases.iter().zip(&outputs);
        for ((case, r), raw) in cases.zip(raw["cases"].as_array().unwrap()) {
            compare(
                &case.id,
                "ws_eff",
                &r.ws_eff,
                &expected(raw, "ws_eff"),
                &mut worst,
            );
            compare(
                &case.id,
                "power",
                &r.power,
                &expected(raw, "power"),
                &mut worst,
            );
            compare(&case.id, "ct", &r.ct, &expected(raw, "ct"), &mut worst);
            compare(
                &case.id,
                "farm_power",
                &[r.farm_power],
                &expected(raw, "farm_power"),
                &mut worst,
            );
        }
        eprintln!("{file}: worst relative difference {worst:.2e}");
    }
}

#[test]
fn cli_contract_reproduces_the_golden_file() {
    for file in FILES {
        let ours: Value =
            serde_json::from_slice(&common::wakesteer_ok(["farm-power", "--cases", file])).unwrap();
        let golden: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
        let (ours, golden) = (
            ours["cases"].as_array().unwrap(),
            golden["cases"].as_array().unwrap(),
        );
        assert_eq!(ours.len(), golden.len());
        let mut worst = 0.0;
        for (o, g) in ours.iter().zip(golden) {
            assert_eq!(o["id"], g["id"]);
            assert_eq!(o["group"], g["group"], "unused keys survive the round trip");
            for key in ["ws_eff", "power", "ct", "farm_power"] {
                compare(
                    g["id"].as_str().unwrap(),
                    key,
                    &expected(o, key),
                    &expected(g, key),
                    &mut worst,
                );
            }
        }
    }
}

#[test]
fn cli_reads_stdin_and_writes_output_file() {
    let dir = std::env::temp_dir().join(format!("wakesteer-golden-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out_path = dir.join("out.json");
    let input = std::fs::File::open(FILES[0]).unwrap();
    let status = Command::new(env!("CARGO_BIN_EXE_wakesteer"))
        .args(["farm-power", "--cases", "-", "-o"])
        .arg(&out_path)
        .stdin(input)
        .status()
        .unwrap();
    assert!(status.success());
    let written: Value =
        serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    assert_eq!(written["n_cases"], 150);
    std::fs::remove_dir_all(dir).unwrap();
}

/// Bad inputs from `tests/golden/bad_cases/`: each file must fail with a message naming
/// the problem (the expected fragment is the file's `expect` key).
#[test]
fn cli_refuses_bad_cases_with_a_named_error() {
    let dir = Path::new("tests/golden/bad_cases");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let expect_path = path.with_extension("expect");
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let expect = std::fs::read_to_string(&expect_path)
            .unwrap_or_else(|_| panic!("{} has no .expect file", path.display()));
        let out = common::wakesteer(["farm-power", "--cases", path.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{} was accepted", path.display());
        assert!(out.stdout.is_empty(), "{} wrote output", path.display());
        for fragment in expect.lines().filter(|l| !l.is_empty()) {
            assert!(
                stderr.contains(fragment),
                "{}: {stderr:?} lacks {fragment:?}",
                path.display()
            );
        }
        n += 1;
    }
    assert!(n >= 8, "only {n} bad-case files");
}

/// A file that cannot be read is named with the system's reason, and the reason is said once
/// (the library's I/O error used to be both in the message and its source, so anyhow's chain
/// printed it twice).
#[test]
fn cli_names_an_unreadable_file_and_its_reason_once() {
    let missing =
        std::env::temp_dir().join(format!("wakesteer-missing-{}.yaml", std::process::id()));
    let layout = missing.to_str().unwrap();
    let out = common::wakesteer([
        "optimise", "--ws", "8", "--wd", "270", "--ti", "0.06", "--layout", layout,
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains(&missing.display().to_string()),
        "{stderr:?}"
    );
    let reason = std::fs::read(&missing).unwrap_err().to_string();
    assert_eq!(
        stderr.matches(&reason).count(),
        1,
        "{stderr:?} says {reason:?} not once"
    );
}

/// A log filter that does not parse is refused by name, its reason said once, rather than
/// ignored.
#[test]
fn cli_refuses_a_log_filter_that_does_not_parse() {
    let out = common::wakesteer(["--log", "wakesteer=loud", "farm-power"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("--log \"wakesteer=loud\""), "{stderr:?}");
    assert_eq!(
        stderr.matches("error parsing level filter").count(),
        1,
        "{stderr:?}"
    );
}
