//! Yaw tables and the AEP they steer: a table resumes to the same bins, reads back by
//! interpolation, refuses what does not fit, and never loses energy against greedy on its
//! own bins. (The unsteered AEP is checked against PyWake live: tests/python/test_aep_oracle.py.)

mod common;

use std::path::Path;

use wakesteer::aep::{aep, FlowCases, HOURS_PER_YEAR};
use wakesteer::farm::turbine::Turbine;
use wakesteer::objective::uncertainty::{Uncertain, DEFAULT_SPACING};
use wakesteer::site::{SectorSpeeds, Sectors, Site, SiteTi};
use wakesteer::table::{self, TableSpec, YawTable};
use wakesteer::FarmModel;
use wakesteer::{RotorAverage, Variant, WakeModel};

/// Four turbines 5 D apart in a west-east row, and a fifth off it.
fn farm() -> (Vec<String>, Vec<[f64; 2]>) {
    let xy = vec![
        [0.0, 0.0],
        [400.0, 0.0],
        [800.0, 0.0],
        [1200.0, 0.0],
        [400.0, 600.0],
    ];
    ((1..=5).map(|i| format!("T{i}")).collect(), xy)
}

fn model() -> WakeModel {
    WakeModel::new(Turbine::v80(), Variant::Niayifar, RotorAverage::Centre)
}

fn spec() -> TableSpec {
    TableSpec {
        wd_step: 30.0,
        speeds: vec![7.0, 9.0],
        ti: 0.06,
        bounds: (-25.0, 25.0),
        wd_std: None,
        evaluations: 200,
        variant: Variant::Niayifar,
        rotor_average: RotorAverage::Centre,
        turbulence: wakesteer::wake::Turbulence::None,
    }
}

fn make(spec: &TableSpec, progress: &Path) -> YawTable {
    make_from(spec, None, progress, &|_| {}).unwrap()
}

/// [`table::make`] for the test farm's V80s.
fn make_from(
    spec: &TableSpec,
    seed: Option<&YawTable>,
    progress: &Path,
    done: &(dyn Fn(usize) + Sync),
) -> wakesteer::Result<YawTable> {
    let (ids, xy) = farm();
    table::make(&Turbine::v80(), &ids, &xy, spec, seed, progress, done)
}

#[test]
fn an_interrupted_table_resumes_to_the_same_bins() {
    let dir = common::temp_dir("table-resume");
    let whole = make(&spec(), &dir.join("whole.progress"));
    assert_eq!(whole.bins.len(), 12 * 2);
    whole.validate().unwrap();
    // Steering pays along the row (wind from 270°), and never loses: zero yaw is tried.
    let west = whole
        .bins
        .iter()
        .find(|b| b.wd == 270.0 && b.ws == 7.0)
        .unwrap();
    assert!(west.gain > 0.01, "{west:?}");
    assert!(whole.bins.iter().all(|b| b.gain >= 0.0));

    // The progress file after the first five bins of the 7 m/s chain and two of 9 m/s, its
    // last line cut short by the interruption.
    let full = std::fs::read_to_string(dir.join("whole.progress")).unwrap();
    let header = full.lines().next().unwrap();
    let line = |wd: f64, ws: f64| {
        let b = whole
            .bins
            .iter()
            .find(|b| b.wd == wd && b.ws == ws)
            .unwrap();
        serde_json::to_string(b).unwrap()
    };
    let mut cut = format!("{header}\n");
    for wd in [0.0, 30.0, 60.0, 90.0, 120.0] {
        cut += &format!("{}\n", line(wd, 7.0));
    }
    cut += &format!("{}\n{}\n", line(0.0, 9.0), line(30.0, 9.0));
    cut += &line(60.0, 9.0)[..20];
    let resumed_at = dir.join("resumed.progress");
    std::fs::write(&resumed_at, cut).unwrap();
    let counted = std::sync::Mutex::new(Vec::new());
    let resumed = make_from(&spec(), None, &resumed_at, &|k| {
        counted.lock().unwrap().push(k)
    })
    .unwrap();
    assert_eq!(resumed, whole);
    // It counted from the seven bins already made, and cut the broken line off before
    // appending: the file now holds every bin, so a third run makes none.
    assert_eq!(counted.lock().unwrap()[0], 7);
    let again = std::sync::Mutex::new(Vec::new());
    let third = make_from(&spec(), None, &resumed_at, &|k| {
        again.lock().unwrap().push(k)
    })
    .unwrap();
    assert_eq!(third, whole);
    assert_eq!(*again.lock().unwrap(), vec![24]);

    // Stopped after its header alone: the header is not written twice.
    let header_only = dir.join("header.progress");
    std::fs::write(&header_only, format!("{header}\n")).unwrap();
    assert_eq!(make(&spec(), &header_only), whole);
    assert_eq!(make(&spec(), &header_only), whole);
    let lines = std::fs::read_to_string(&header_only)
        .unwrap()
        .lines()
        .count();
    assert_eq!(lines, 1 + 24, "one header and each bin once");
    // Stopped while writing its header: made afresh.
    let cut_header = dir.join("cut-header.progress");
    std::fs::write(&cut_header, &header[..30]).unwrap();
    assert_eq!(make(&spec(), &cut_header), whole);
}

#[test]
fn a_progress_file_of_another_spec_is_refused() {
    let dir = common::temp_dir("table-other");
    let progress = dir.join("t.progress");
    make(&spec(), &progress);
    let other = TableSpec { ti: 0.08, ..spec() };
    let err = make_from(&other, None, &progress, &|_| {}).unwrap_err();
    assert!(err.to_string().contains("another farm or spec"), "{err}");
}

#[test]
fn offsets_interpolate_between_bins_and_wrap_at_north() {
    let dir = common::temp_dir("table-offsets");
    let t = make(&spec(), &dir.join("t.progress"));
    let at = |wd: f64, ws: f64| t.bins.iter().find(|b| b.wd == wd && b.ws == ws).unwrap();
    assert_eq!(t.offsets(270.0, 9.0), at(270.0, 9.0).yaw);
    let between = t.offsets(285.0, 8.0);
    let corners = [
        at(270.0, 7.0),
        at(270.0, 9.0),
        at(300.0, 7.0),
        at(300.0, 9.0),
    ];
    for (i, y) in between.iter().enumerate() {
        let mean = corners.iter().map(|b| b.yaw[i]).sum::<f64>() / 4.0;
        assert!((y - mean).abs() < 1e-12, "turbine {i}: {y} vs {mean}");
    }
    let wrapped = t.offsets(345.0, 7.0);
    for (i, y) in wrapped.iter().enumerate() {
        let mean = (at(330.0, 7.0).yaw[i] + at(0.0, 7.0).yaw[i]) / 2.0;
        assert!((y - mean).abs() < 1e-12);
    }
    // No steering outside the speeds it was made for.
    assert!(t.offsets(270.0, 6.9).iter().all(|&y| y == 0.0));
    assert!(t.offsets(270.0, 9.1).iter().all(|&y| y == 0.0));
}

#[test]
fn a_table_that_does_not_fit_is_refused_with_the_reason() {
    let dir = common::temp_dir("table-refused");
    let t = make(&spec(), &dir.join("t.progress"));
    let (ids, _) = farm();
    t.check_farm(&ids).unwrap();
    let mut other = ids.clone();
    other.swap(1, 2);
    let err = t.check_farm(&other).unwrap_err().to_string();
    assert!(err.contains("turbine 1 is \"T2\""), "{err}");
    assert!(t
        .check_farm(&ids[..4])
        .unwrap_err()
        .to_string()
        .contains("5 turbines, the farm 4"));

    let mut out = t.clone();
    out.bins[3].yaw[0] = 40.0;
    assert!(out
        .validate()
        .unwrap_err()
        .to_string()
        .contains("bins[3].yaw[0]"));
    let mut missing = t.clone();
    missing.bins.pop();
    assert!(missing
        .validate()
        .unwrap_err()
        .to_string()
        .contains("23 bins for 12 directions"));
    let mut swapped = t.clone();
    swapped.bins.swap(0, 1);
    assert!(swapped
        .validate()
        .unwrap_err()
        .to_string()
        .contains("bins[0]"));
    assert!(table::check_output(&dir.join("t.csv")).is_err());

    // Saved and loaded back, it is the same table.
    let path = dir.join("t.json");
    t.save(&path).unwrap();
    assert_eq!(YawTable::load(&path).unwrap(), t);
    let csv = std::fs::read_to_string(path.with_extension("csv")).unwrap();
    assert!(csv.starts_with("wd,ws,gain_pct,T1,T2,T3,T4,T5\n"));
    assert_eq!(csv.lines().count(), 1 + 24);
}

/// A site of these sector frequencies, Weibull A 8 m/s and k 2 in each, TI 0.06.
fn site(frequency: Vec<f64>) -> Site {
    let count = frequency.len();
    Site {
        name: "west".into(),
        ti: SiteTi::Constant(0.06),
        sectors: Sectors {
            frequency,
            speeds: SectorSpeeds::Weibull {
                a: vec![8.0; count],
                k: vec![2.0; count],
            },
        },
    }
}

#[test]
fn the_table_never_loses_energy_against_greedy_on_its_own_bins() {
    let dir = common::temp_dir("table-aep");
    let t = make(&spec(), &dir.join("t.progress"));
    let site = site(vec![1.0, 1.0, 1.0, 4.0]);
    let cases = FlowCases {
        wd_step: 30.0,
        speeds: vec![7.0, 9.0],
        ti: None,
        wd_std: None,
    };
    let (_, xy) = farm();
    let steered = aep(&model(), &xy, &site, &cases, Some(&t)).unwrap();
    let plain = aep(&model(), &xy, &site, &cases, None).unwrap();
    assert_eq!(steered.total.aep_gwh, plain.total.aep_gwh);
    assert!(plain.total.aep_steered_gwh.is_none());
    for s in &steered.sectors {
        let e = s.energy;
        assert!(
            e.aep_steered_gwh.unwrap() >= e.aep_gwh,
            "sector {}",
            s.direction
        );
    }
    // The row's sector (west) gains.
    assert!(steered.sectors[3].energy.uplift_pct.unwrap() > 0.5);
}

/// Under direction uncertainty every case is the controller's expected power (its
/// `Uncertain` objective, headings held), greedy and steered alike.
#[test]
fn direction_uncertainty_takes_the_controllers_expected_power() {
    let dir = common::temp_dir("table-aep-uncertain");
    let t = make(&spec(), &dir.join("t.progress"));
    let site = site(vec![1.0]);
    let cases = FlowCases {
        wd_step: 90.0,
        speeds: vec![7.0, 9.0],
        ti: None,
        wd_std: Some(3.0),
    };
    let (_, xy) = farm();
    let m = model();
    let got = aep(&m, &xy, &site, &cases, Some(&t)).unwrap();
    let objective = Uncertain::new(&m, 3.0, DEFAULT_SPACING).unwrap();
    let (mut unyawed, mut steered) = (0.0, 0.0);
    for wd in [0.0, 90.0, 180.0, 270.0] {
        let p = site.probabilities(wd, 90.0, &cases.speeds);
        for (&ws, p) in cases.speeds.iter().zip(p) {
            let farm = objective
                .prepare(&xy, wakesteer::WindCondition::new(ws, wd, 0.06))
                .unwrap();
            let mut yaw = vec![0.0; xy.len()];
            yaw.extend(t.offsets(wd, ws));
            let mut power = [0.0; 2];
            farm.farm_power_batch(&yaw, &mut power).unwrap();
            unyawed += power[0] * p * HOURS_PER_YEAR * 1e-9;
            steered += power[1] * p * HOURS_PER_YEAR * 1e-9;
        }
    }
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
    assert!(
        close(got.total.aep_gwh, unyawed),
        "{} vs {unyawed}",
        got.total.aep_gwh
    );
    assert!(close(got.total.aep_steered_gwh.unwrap(), steered));
    let exact = aep(
        &m,
        &xy,
        &site,
        &FlowCases {
            wd_std: None,
            ..cases
        },
        Some(&t),
    )
    .unwrap();
    // Without wakes only the misalignment of the held headings is left, and it costs.
    assert!(got.total.aep_no_wake_gwh < exact.total.aep_no_wake_gwh);
    assert!(got.total.aep_gwh != exact.total.aep_gwh);
}

/// A robust table seeded from the deterministic one keeps, at every bin, at least the
/// seed's expected power (and zero yaw's), under the objective it was made for.
#[test]
fn a_robust_table_seeded_from_the_deterministic_one_never_does_worse() {
    let dir = common::temp_dir("table-robust-seed");
    let (_, xy) = farm();
    let det = make(&spec(), &dir.join("det.progress"));
    let robust_spec = TableSpec {
        wd_std: Some(3.0),
        ..spec()
    };
    let robust = make_from(
        &robust_spec,
        Some(&det),
        &dir.join("robust.progress"),
        &|_| {},
    )
    .unwrap();
    let m = model();
    let objective = Uncertain::new(&m, 3.0, DEFAULT_SPACING).unwrap();
    let mut better = 0;
    for (r, d) in robust.bins.iter().zip(&det.bins) {
        let farm = objective
            .prepare(&xy, wakesteer::WindCondition::new(r.ws, r.wd, 0.06))
            .unwrap();
        let mut yaw = r.yaw.clone();
        yaw.extend(&d.yaw);
        yaw.extend(vec![0.0; xy.len()]);
        let mut power = [0.0; 3];
        farm.farm_power_batch(&yaw, &mut power).unwrap();
        assert!(
            power[0] >= power[1] && power[0] >= power[2],
            "{}° {} m/s: {power:?}",
            r.wd,
            r.ws
        );
        better += (power[0] > power[1]) as usize;
    }
    assert!(better > 0, "the robust search moved some bin");
    // A seed of other bins is refused with the reason.
    let other = TableSpec {
        speeds: vec![7.0],
        ..robust_spec.clone()
    };
    let err = make_from(&other, Some(&det), &dir.join("x"), &|_| {})
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("seed table") && err.contains("are not this table's"),
        "{err}"
    );
}

#[test]
fn the_commands_draw_their_figures() {
    let dir = common::temp_dir("table-figures");
    let row = dir.join("row.yaml");
    std::fs::write(
        &row,
        format!(
            "turbine: {}/config/turbines/v80.yaml\nturbines:\n  - {{id: A, x: 0, y: 0}}\n  - {{id: B, x: 560, y: 0}}\n",
            env!("CARGO_MANIFEST_DIR")
        ),
    )
    .unwrap();
    let (table, map, rose) = (
        dir.join("t.json"),
        dir.join("map.png"),
        dir.join("rose.png"),
    );
    let layout = ["--layout", row.to_str().unwrap()];
    let mut args = vec![
        "yaw-table",
        "--ws",
        "8..9",
        "--wd-step",
        "90",
        "--ti",
        "0.06",
    ];
    args.extend(layout);
    args.extend([
        "--evaluations",
        "40",
        "-o",
        table.to_str().unwrap(),
        "--plot",
        map.to_str().unwrap(),
    ]);
    common::wakesteer_ok(&args);
    let site = format!("{}/config/sites/hornsrev1.yaml", env!("CARGO_MANIFEST_DIR"));
    let mut args = vec![
        "aep",
        "--site",
        &site,
        "--wd-step",
        "90",
        "--yaw-table",
        table.to_str().unwrap(),
    ];
    args.extend(layout);
    args.extend(["--plot", rose.to_str().unwrap()]);
    let out = String::from_utf8(common::wakesteer_ok(&args)).unwrap();
    assert!(out.contains("steered GWh"), "{out}");
    for png in [map, rose] {
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", png.display());
    }
}
