//! Datasets: byte-identical regardless of threads and sharding, verified, and physically right.

mod common;

use std::path::{Path, PathBuf};

use wakesteer::dataset::{self, Kind, Sampling, Shard, Spec, WindRanges};
use wakesteer::farm::playgen::{LayoutStats, Style, PLAYGEN_SPACING};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wakesteer-ds-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn small(kind: Kind) -> Spec {
    let mut spec = Spec::new(kind, 10, 42);
    spec.max_turbines = 12;
    spec.samples_per_scenario = if kind == Kind::Enhanced { 6 } else { 2 };
    spec.ga.population = 8;
    spec.ga.generations = 3;
    spec.scenarios_per_file = 3;
    spec
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

fn generate(spec: &Spec, shard: Shard, dir: &Path, threads: usize) {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| dataset::generate(spec, shard, dir, None, &|_| {}).unwrap());
}

#[test]
fn same_arguments_same_bytes_whatever_the_threads_and_shards() {
    for kind in [Kind::Standard, Kind::Enhanced] {
        let spec = small(kind);
        let (one, two) = (tmp("t1"), tmp("t2"));
        generate(&spec, Shard { index: 0, count: 1 }, &one, 1);
        generate(&spec, Shard { index: 0, count: 1 }, &two, 2);
        assert_eq!(
            files(&one),
            files(&two),
            "{kind:?}: thread count changed the output"
        );
        let shards: Vec<PathBuf> = (0..3)
            .map(|i| {
                let d = tmp(&format!("s{i}"));
                generate(&spec, Shard { index: i, count: 3 }, &d, 2);
                d
            })
            .collect();
        let merged = tmp("merged");
        let m = dataset::merge(&shards, &merged).unwrap();
        assert!(m.complete);
        assert_eq!(
            files(&merged),
            files(&one),
            "{kind:?}: merged shards differ from the unsharded run"
        );
        for d in shards.iter().chain([&one, &two, &merged]) {
            std::fs::remove_dir_all(d).unwrap();
        }
    }
}

#[test]
fn splits_are_by_scenario_and_exact() {
    let mut spec = small(Kind::Standard);
    spec.scenarios = 1000;
    let split = dataset::splits(&spec);
    let count = |s: u8| split.iter().filter(|v| **v == s).count();
    assert_eq!((count(0), count(1), count(2)), (800, 100, 100));
    assert_eq!(split, dataset::splits(&spec), "deterministic");
    spec.seed += 1;
    assert_ne!(split, dataset::splits(&spec));
}

#[test]
fn samples_are_what_the_wake_model_computes() {
    let spec = small(Kind::Enhanced);
    let model = spec.wake_model();
    for id in [0, 7] {
        let samples = dataset::scenario(&spec, &model, None, id).unwrap();
        assert_eq!(samples.len(), 6);
        for s in &samples {
            assert!(s.yaw.iter().all(|y| (-30.0..=30.0).contains(y)));
            assert!((8.0..15.0).contains(&s.wind.ws) && (0.05..0.15).contains(&s.wind.ti));
            let r = model
                .prepare(&s.xy, s.wind)
                .unwrap()
                .evaluate(&s.yaw)
                .unwrap();
            assert_eq!(r.power, s.power);
            assert_eq!(r.ws_eff, s.ws_eff);
            assert_eq!(r.farm_power[0], s.farm_power);
        }
        assert!(
            samples.windows(2).any(|w| w[0].yaw != w[1].yaw),
            "distinct GA individuals"
        );
    }
}

/// Mean over scenarios of the farm's mean ws_eff / ws, and the share of unyawed samples.
fn depth_and_unyawed(spec: &Spec) -> (f64, f64) {
    let model = spec.wake_model();
    let samples: Vec<_> = (0..spec.scenarios)
        .flat_map(|id| dataset::scenario(spec, &model, None, id).unwrap())
        .collect();
    for s in &samples {
        assert!(s.yaw.iter().all(|y| (-30.0..=30.0).contains(y)));
    }
    let depth = samples
        .iter()
        .map(|s| s.ws_eff.iter().sum::<f64>() / s.ws_eff.len() as f64 / s.wind.ws)
        .sum::<f64>()
        / samples.len() as f64;
    let unyawed = samples
        .iter()
        .filter(|s| s.yaw.iter().all(|y| *y == 0.0))
        .count() as f64
        / samples.len() as f64;
    (depth, unyawed)
}

#[test]
fn deep_wake_sampling_gives_deeper_wakes_and_unyawed_farms() {
    let mut spec = small(Kind::Standard);
    (spec.scenarios, spec.min_turbines, spec.max_turbines) = (200, 8, 20);
    let (paper_depth, paper_unyawed) = depth_and_unyawed(&spec);
    spec.sampling = Sampling::DeepWakes;
    let (deep_depth, deep_unyawed) = depth_and_unyawed(&spec);
    assert_eq!(paper_unyawed, 0.0);
    // A quarter of the scenarios, binomial over 200: well inside 0.15..0.35.
    assert!((0.15..0.35).contains(&deep_unyawed), "{deep_unyawed}");
    // Rows blown along and unyawed rotors take more of the wind.
    assert!(
        deep_depth < paper_depth - 0.02,
        "deep {deep_depth:.4} vs paper {paper_depth:.4}"
    );
}

/// The share of scenarios whose wind blows, within 3°, onto some turbine from its nearest
/// neighbour.
fn share_along_nearest_rows(spec: &Spec) -> f64 {
    let model = spec.wake_model();
    let along = (0..spec.scenarios)
        .filter(|&id| {
            let s = &dataset::scenario(spec, &model, None, id).unwrap()[0];
            s.xy.iter().any(|a| {
                let dist = |p: &[f64; 2]| (p[0] - a[0]).hypot(p[1] - a[1]);
                let b =
                    s.xy.iter()
                        .filter(|p| dist(p) > 0.0)
                        .min_by(|p, q| dist(p).total_cmp(&dist(q)))
                        .unwrap();
                let bearing = (b[0] - a[0]).atan2(b[1] - a[1]).to_degrees();
                let off = (s.wind.wd - bearing).rem_euclid(360.0);
                off.min(360.0 - off) <= 3.0 + 1e-9
            })
        })
        .count();
    along as f64 / spec.scenarios as f64
}

#[test]
fn alignment_sampling_blows_along_more_than_nearest_neighbour_rows() {
    let mut spec = small(Kind::Standard);
    (spec.scenarios, spec.min_turbines, spec.max_turbines) = (300, 6, 10);
    spec.sampling = Sampling::Paper;
    let paper = share_along_nearest_rows(&spec);
    spec.sampling = Sampling::DeepWakes;
    let deep = share_along_nearest_rows(&spec);
    spec.sampling = Sampling::Alignments;
    let aligned = share_along_nearest_rows(&spec);
    // Deep wakes: the aligned half always, plus the random half's chance hits (the paper's
    // share; 0.07, 0.57 and 0.31 at this seed). Alignments: the aligned half picks the
    // nearest neighbour only a twelfth of the time, though in a farm this small another
    // turbine's nearest row often runs the same way.
    assert!(deep > paper + 0.35, "deep {deep:.3} vs paper {paper:.3}");
    assert!(
        aligned < deep - 0.15,
        "alignments {aligned:.3} vs deep {deep:.3}"
    );
    let (paper_depth, _) = depth_and_unyawed(&Spec {
        sampling: Sampling::Paper,
        ..spec.clone()
    });
    let (aligned_depth, aligned_unyawed) = depth_and_unyawed(&spec);
    assert!((0.15..0.35).contains(&aligned_unyawed), "{aligned_unyawed}");
    assert!(
        aligned_depth < paper_depth - 0.01,
        "alignments {aligned_depth:.4} vs paper {paper_depth:.4}"
    );
}

#[test]
fn wind_ranges_bound_every_scenario_and_bad_ones_are_refused() {
    let mut spec = small(Kind::Standard);
    spec.scenarios = 40;
    spec.wind = WindRanges {
        ws: [8.0, 9.0],
        ti: [0.05, 0.06],
    };
    let m = spec.wake_model();
    for id in 0..spec.scenarios {
        let w = dataset::scenario(&spec, &m, None, id).unwrap()[0].wind;
        assert!(
            (8.0..9.0).contains(&w.ws) && (0.05..0.06).contains(&w.ti),
            "{w:?}"
        );
    }
    for (ws, ti, field) in [
        ([9.0, 8.0], [0.05, 0.15], "wind.ws"),
        ([2.0, 10.0], [0.05, 0.15], "wind.ws"),
        ([f64::NAN, 10.0], [0.05, 0.15], "wind.ws"),
        ([8.0, 15.0], [0.0, 0.15], "wind.ti"),
        ([8.0, 15.0], [0.1, 0.1], "wind.ti"),
    ] {
        spec.wind = WindRanges { ws, ti };
        let e = spec.validate().unwrap_err().to_string();
        assert!(e.contains(field), "{ws:?} {ti:?}: {e}");
    }
}

#[test]
fn the_papers_settings_are_not_written_so_older_manifests_read_the_same() {
    let dir = tmp("paper-settings");
    dataset::generate(
        &small(Kind::Standard),
        Shard { index: 0, count: 1 },
        &dir,
        None,
        &|_| {},
    )
    .unwrap();
    let text = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    for key in ["\"wind\"", "\"styles\"", "\"ga_objective\"", "\"spacing\""] {
        assert!(!text.contains(key), "{key} in {text}");
    }
    let m = dataset::verify(&dir).unwrap();
    let spec = m.spec.simulated().unwrap();
    assert_eq!(spec.wind, WindRanges::PAPER);
    assert_eq!(spec.styles, Style::PLAYGEN);
    assert_eq!(spec.spacing, PLAYGEN_SPACING);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn styles_choose_the_layouts_and_are_recorded() {
    let mut spec = small(Kind::Standard);
    spec.scenarios = 20;
    let drawn = |spec: &Spec| -> Vec<Style> {
        let m = spec.wake_model();
        (0..spec.scenarios)
            .map(|id| dataset::scenario(spec, &m, None, id).unwrap()[0].style)
            .collect()
    };
    // PLayGen's four by default: never a grid.
    assert!(!drawn(&spec).contains(&Style::Grid));
    spec.styles = vec![Style::Grid, Style::Cluster];
    let styles = drawn(&spec);
    assert!(styles.contains(&Style::Grid) && styles.contains(&Style::Cluster));
    assert!(styles.iter().all(|s| spec.styles.contains(s)), "{styles:?}");
    // A dataset records its styles (and style codes) and reads them back.
    let dir = tmp("styles");
    dataset::generate(&spec, Shard { index: 0, count: 1 }, &dir, None, &|_| {}).unwrap();
    let m = dataset::verify(&dir).unwrap();
    assert_eq!(m.spec.simulated().unwrap().styles, spec.styles);
    let samples = dataset::load_split(&dir, 0).unwrap();
    assert!(samples.iter().any(|s| s.style == Style::Grid));
    std::fs::remove_dir_all(&dir).unwrap();
    spec.styles.clear();
    let e = spec.validate().unwrap_err().to_string();
    assert!(e.contains("styles"), "{e}");
}

#[test]
fn the_spacing_range_sets_the_layouts_and_is_recorded() {
    let mut spec = small(Kind::Standard);
    spec.styles = vec![Style::Grid];
    spec.min_turbines = 10;
    spec.spacing = [9.0, 10.0];
    let dir = tmp("spacing");
    dataset::generate(&spec, Shard { index: 0, count: 1 }, &dir, None, &|_| {}).unwrap();
    let m = dataset::verify(&dir).unwrap();
    assert_eq!(m.spec.simulated().unwrap().spacing, [9.0, 10.0]);
    let samples = dataset::load_split(&dir, 0).unwrap();
    assert!(!samples.is_empty());
    for s in samples {
        // A grid's smallest spacing is its column spacing, drawn from the range.
        let d = LayoutStats::of(&s.xy, spec.turbine.diameter).min_spacing;
        assert!((9.0..16.0).contains(&d), "scenario {}: {d} D", s.scenario);
    }
    std::fs::remove_dir_all(&dir).unwrap();
    spec.spacing = [1.0, 3.0];
    let e = spec.validate().unwrap_err().to_string();
    assert!(e.contains("spacing"), "{e}");
}

#[test]
fn a_manifest_from_before_sampling_existed_reads_as_the_papers() {
    let dir = tmp("old-manifest");
    let spec = small(Kind::Standard);
    dataset::generate(&spec, Shard { index: 0, count: 1 }, &dir, None, &|_| {}).unwrap();
    let path = dir.join("manifest.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let old = text.replace(",\n    \"sampling\": \"paper\"", "");
    assert_ne!(old, text, "the manifest records its sampling");
    std::fs::write(&path, old).unwrap();
    let m = dataset::verify(&dir).unwrap();
    assert_eq!(m.spec.simulated().unwrap().sampling, Sampling::Paper);
    std::fs::remove_dir_all(dir).unwrap();
}

use common::wakesteer;

/// Counts of zero are refused by name before any work, not divided by (it panicked).
#[test]
fn datagen_refuses_zero_counts_by_name() {
    for (flag, field) in [
        ("--scenarios-per-file", "scenarios_per_file"),
        ("--samples-per-scenario", "samples_per_scenario"),
    ] {
        let dir = tmp(&format!("zero-{field}"));
        let d = dir.to_str().unwrap();
        let out = wakesteer([
            "datagen",
            "--kind",
            "standard",
            "--scenarios",
            "10",
            flag,
            "0",
            "-o",
            d,
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(
            stderr.contains(&format!("invalid {field}: 0 is outside 1..=")),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!dir.exists(), "nothing written");
    }
}

#[test]
fn verify_catches_corruption_and_missing_parts() {
    let dir = tmp("verify");
    let d = dir.to_str().unwrap();
    let out = wakesteer([
        "datagen",
        "--kind",
        "standard",
        "--scenarios",
        "9",
        "--seed",
        "4",
        "--max-turbines",
        "10",
        "--scenarios-per-file",
        "3",
        "-o",
        d,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("scenarios/s"));
    let ok = wakesteer(["dataset", "verify", d]);
    assert!(ok.status.success());
    assert!(String::from_utf8_lossy(&ok.stdout).contains("9 scenarios"));

    let part = dir.join("part-00001.safetensors");
    let original = std::fs::read(&part).unwrap();
    let mut bad = original.clone();
    let last = bad.len() - 1;
    bad[last] ^= 1;
    std::fs::write(&part, &bad).unwrap();
    let e = wakesteer(["dataset", "verify", d]);
    assert!(!e.status.success());
    assert!(String::from_utf8_lossy(&e.stderr).contains("part-00001.safetensors: checksum"));

    std::fs::remove_file(&part).unwrap();
    let e = wakesteer(["dataset", "verify", d]);
    assert!(String::from_utf8_lossy(&e.stderr).contains("part-00001.safetensors"));

    std::fs::write(&part, &original).unwrap();
    let manifest = dir.join("manifest.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(
        &manifest,
        text.replace("\"format_version\": 1", "\"format_version\": 99"),
    )
    .unwrap();
    let e = wakesteer(["dataset", "verify", d]);
    assert!(String::from_utf8_lossy(&e.stderr).contains("version 99"));
    std::fs::write(&manifest, &text[..text.len() / 2]).unwrap();
    let e = wakesteer(["dataset", "verify", d]);
    assert!(String::from_utf8_lossy(&e.stderr).contains("manifest.json"));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn merge_refuses_shards_of_different_datasets() {
    let (a, b, out) = (tmp("ma"), tmp("mb"), tmp("mo"));
    let mut spec = small(Kind::Standard);
    dataset::generate(&spec, Shard { index: 0, count: 2 }, &a, None, &|_| {}).unwrap();
    spec.seed += 1;
    dataset::generate(&spec, Shard { index: 1, count: 2 }, &b, None, &|_| {}).unwrap();
    let e = dataset::merge(&[a.clone(), b.clone()], &out).unwrap_err();
    assert!(e.to_string().contains("different arguments"), "{e}");
    for d in [a, b, out] {
        let _ = std::fs::remove_dir_all(d);
    }
}
