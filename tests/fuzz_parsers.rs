//! A fuzz target for the parsers of what users hand the commands: case files, controller and
//! plant configs, turbine and layout files, wind series. Valid files are mutated at random
//! (bytes flipped, inserted, deleted, cut); each parser must refuse or accept without
//! panicking, and whatever it accepts must be within the ranges of `src/limits.rs`. proptest
//! drives it, 256 mutations per parser in CI; `PROPTEST_CASES=100000 cargo test --release
//! --test fuzz_parsers` runs it longer.

mod common;

use std::path::Path;

use proptest::prelude::*;
use wakesteer::control::config::NodeConfig;
use wakesteer::farm::layout::Layout;
use wakesteer::farm::turbine::Turbine;
use wakesteer::io::cases::CaseFile;
use wakesteer::limits;
use wakesteer::plant::PlantConfig;
use wakesteer::site::WindSeries;

const CASES: &str = r#"{"format": "pywake-golden-v1", "cases": [{"id": "a", "variant": "niayifar", "rotor_average": "gq4x4", "ws": 8.0, "wd": 270.0, "ti": 0.06, "x": [0, 560, 1120], "y": [0, 0, 0], "yaw": [10, -5, 0]}]}"#;
const CONTROLLER: &str = "layout: row.yaml\ncontrol_period: 10.0\nsetpoint_period: 1.0\ncontrol: {yaw_min: -25, yaw_max: 25, max_step: 10, filter_seconds: 60, optimiser: {kind: anytime, passes: [9, 4, 4]}, budget_evaluations: 8000}\ntopics: {decision: /wakesteer/decision, depth: 10}\nrecording: {dir: rec, rotate_megabytes: 256}\n";
const PLANT: &str = "layout: row.yaml\nwind: {kind: generator, direction: 262.0, speed: 8.0, ti: 0.06}\nstep: 0.2\npublish_period: 1.0\nyaw_rate: 0.3\noutages: [{turbine: B, start: 10.0, end: 20.0}]\nduration: 60.0\n";
const TURBINE: &str = "name: T\ndiameter: 80.0\nhub_height: 70.0\nws: [3, 10, 25]\npower: [0, 1000000, 2000000]\nct: [0.8, 0.8, 0.1]\n";
const LAYOUT: &str = "name: row\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n  - {id: C, x: 1120, y: 0}\n";
const WIND: &str = "t,speed,direction,ti\n0,8,270,0.06\n10,8.5,271,0.07\n20,nan,272,0.06\n";

/// Bytes a mutation likes to put in: those that change numbers, signs and structure.
const INTERESTING: &[u8] = b"0123456789-+.eEnaNIf{}[]:,\"' \n\t#&*!|>";

#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Cut(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let byte = prop_oneof![
        3 => prop::sample::select(INTERESTING),
        1 => any::<u8>(),
    ];
    prop_oneof![
        4 => (any::<usize>(), byte.clone()).prop_map(|(i, b)| Edit::Replace(i, b)),
        2 => (any::<usize>(), byte).prop_map(|(i, b)| Edit::Insert(i, b)),
        2 => any::<usize>().prop_map(Edit::Delete),
        1 => any::<usize>().prop_map(Edit::Cut),
    ]
}

fn mutate(seed: &str, edits: &[Edit]) -> String {
    let mut b = seed.as_bytes().to_vec();
    for e in edits {
        let at = |i: usize, len: usize| if len == 0 { 0 } else { i % len };
        match *e {
            Edit::Replace(i, x) if !b.is_empty() => {
                let i = at(i, b.len());
                b[i] = x;
            }
            Edit::Insert(i, x) => b.insert(at(i, b.len() + 1), x),
            Edit::Delete(i) if !b.is_empty() => {
                b.remove(at(i, b.len()));
            }
            Edit::Cut(i) => b.truncate(at(i, b.len() + 1)),
            _ => {}
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec(edit(), 1..6)
}

/// Writes `text` as `name` beside a valid three-turbine layout, for the parsers that read
/// files (and resolve the layout relative to them).
fn file(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    std::fs::write(dir.join("row.yaml"), LAYOUT).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn case_files(e in edits()) {
        if let Ok(file) = CaseFile::parse(&mutate(CASES, &e)) {
            for c in &file.cases {
                prop_assert!(c.wind.validate().is_ok(), "{c:?}");
                prop_assert!(c.yaw.iter().all(|y| limits::YAW.contains(*y)), "{c:?}");
            }
        }
    }

    #[test]
    fn controller_configs(e in edits()) {
        let dir = common::temp_dir("fuzz-controller");
        if let Ok(c) = NodeConfig::load(&file(&dir, "c.yaml", &mutate(CONTROLLER, &e))) {
            prop_assert!(limits::YAW.contains(c.control.yaw_min), "{c:?}");
            prop_assert!(limits::YAW.contains(c.control.yaw_max), "{c:?}");
            prop_assert!(limits::PERIOD.contains(c.setpoint_period), "{c:?}");
            prop_assert!(c.control.budget_evaluations >= 1, "{c:?}");
            prop_assert!(c.control.optimiser.validate().is_ok(), "{c:?}");
        }
    }

    #[test]
    fn plant_configs(e in edits()) {
        let dir = common::temp_dir("fuzz-plant");
        if let Ok(p) = PlantConfig::load(&file(&dir, "p.yaml", &mutate(PLANT, &e))) {
            prop_assert!(limits::SIM_SECONDS.contains(p.duration), "{p:?}");
            prop_assert!(limits::PERIOD.contains(p.step), "{p:?}");
        }
    }

    #[test]
    fn turbines(e in edits()) {
        let dir = common::temp_dir("fuzz-turbine");
        if let Ok(t) = Turbine::load(&file(&dir, "t.yaml", &mutate(TURBINE, &e))) {
            let tables = t.tables().expect("the V80's file mutated into a cubic curve");
            prop_assert!(tables.ct.iter().all(|c| limits::THRUST.contains(*c)), "{t:?}");
            prop_assert!(tables.ws.windows(2).all(|w| w[0] < w[1]), "{t:?}");
        }
    }

    #[test]
    fn layouts(e in edits()) {
        let dir = common::temp_dir("fuzz-layout");
        if let Ok(l) = Layout::load(&file(&dir, "l.yaml", &mutate(LAYOUT, &e))) {
            prop_assert!(l.positions().iter().flatten().all(|v| v.is_finite()), "{l:?}");
        }
    }

    #[test]
    fn wind_series(e in edits()) {
        let dir = common::temp_dir("fuzz-wind");
        if let Ok(w) = WindSeries::load(&file(&dir, "w.csv", &mutate(WIND, &e))) {
            prop_assert!(w.0.windows(2).all(|r| r[0].0 <= r[1].0), "{w:?}");
            prop_assert!(w.0.iter().all(|r| limits::SERIES_TIME.contains(r.0)), "{w:?}");
        }
    }
}
