//! The residual surrogate: the wake simulator's prior plus a learned correction over sparse
//! upstream neighbourhoods.

mod common;
use common::{randomise, temp_dir};

use std::path::{Path, PathBuf};

use candle_core::{DType, Device};
use candle_nn::{VarBuilder, VarMap};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wakesteer::calibrate::Calibration;
use wakesteer::farm::layout::Layout;
use wakesteer::farm::playgen::{self, Limits, Style, TurbineCount, PLAYGEN_SPACING};
use wakesteer::surrogate::residual::{self, FarmRows, Rows};
use wakesteer::surrogate::{Architecture, FarmGraph, Network, Surrogate, SurrogateConfig};
use wakesteer::{FarmModel, WakeModel, WindCondition};

fn config() -> SurrogateConfig {
    SurrogateConfig::v80(
        Some("residual".into()),
        Architecture::preset("residual").unwrap(),
    )
}

/// A residual model directory: fresh weights (the decoder's output layer at zero), or every
/// weight random, the output layer scaled down so that corrections stay near 1 %.
fn model_dir(name: &str, random: bool) -> PathBuf {
    model_dir_with(name, &config(), random)
}

fn model_dir_with(name: &str, config: &SurrogateConfig, random: bool) -> PathBuf {
    let dir = temp_dir(name);
    config.save(&dir).unwrap();
    let vm = VarMap::new();
    Network::load(
        VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu),
        config,
    )
    .unwrap();
    if random {
        randomise(&vm, 11);
        for name in ["decoder.fc2.weight", "decoder.fc2.bias"] {
            let var = &vm.data().lock().unwrap()[name];
            var.set(&(var.as_tensor() * 0.05).unwrap()).unwrap();
        }
    }
    vm.save(dir.join("model.safetensors")).unwrap();
    dir
}

fn hornsrev1() -> Vec<[f64; 2]> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/config/layouts/hornsrev1.yaml");
    Layout::load_with_turbine(Path::new(path))
        .unwrap()
        .0
        .positions()
}

fn random_yaw(rng: &mut ChaCha8Rng, values: usize) -> Vec<f64> {
    (0..values).map(|_| rng.gen_range(-30.0..30.0)).collect()
}

fn turbine_power(
    model: &dyn FarmModel,
    xy: &[[f64; 2]],
    wind: WindCondition,
    yaw: &[f64],
) -> Vec<f64> {
    let mut power = vec![0.0; yaw.len()];
    model
        .prepare(xy, wind)
        .unwrap()
        .turbine_power_batch(yaw, &mut power)
        .unwrap();
    power
}

/// An untrained model is its prior: with the correction at zero, every turbine's power is
/// the wake simulator's (niayifar, gq4x4), to f32 rounding or better.
#[test]
fn a_zero_correction_is_the_wake_simulator() {
    let dir = model_dir("residual-zero", false);
    let surrogate = Surrogate::load(&dir, &Device::Cpu).unwrap();
    let truth = WakeModel::default_v80();
    let xy = hornsrev1();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // 150 configurations: a full forward pass and a partial one.
    let yaw = random_yaw(&mut rng, 150 * xy.len());
    for wind in [
        WindCondition::new(8.0, 270.0, 0.06),
        WindCondition::new(11.5, 222.0, 0.12),
    ] {
        let got = turbine_power(&surrogate, &xy, wind, &yaw);
        let want = turbine_power(&truth, &xy, wind, &yaw);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() <= 1e-7 * w.max(1.0), "{g} W against {w} W");
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// Over a calibrated prior whose yawed turbines lose less than the cosine projection says
/// (p = 1.88, as FLORIS), an untrained model is still its prior: the bound it is held to
/// must not cut a yawed turbine's power back to the projection's.
#[test]
fn a_zero_correction_is_its_calibrated_prior_with_a_mild_yaw_loss() {
    let calibration = Calibration {
        expansion_scale: 1.6,
        yaw_loss_exponent: 1.88,
        direction_bias: 0.0,
    };
    let mut config = config();
    let Architecture::Residual(r) = &mut config.architecture else {
        panic!("a residual preset");
    };
    r.prior.calibration = calibration;
    let dir = model_dir_with("residual-zero-calibrated", &config, false);
    let surrogate = Surrogate::load(&dir, &Device::Cpu).unwrap();
    let truth = WakeModel::default_v80()
        .with_tuning(calibration.tuning())
        .unwrap();
    let xy = hornsrev1();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let yaw = random_yaw(&mut rng, 20 * xy.len());
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    let got = turbine_power(&surrogate, &xy, wind, &yaw);
    let want = turbine_power(&truth, &xy, wind, &yaw);
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() <= 1e-6 * w.max(1.0), "{g} W against {w} W");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// Renumbering the turbines renumbers the powers, and nothing else.
#[test]
fn the_residual_model_is_permutation_equivariant() {
    let dir = model_dir("residual-permutation", true);
    let surrogate = Surrogate::load(&dir, &Device::Cpu).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let xy = playgen::generate(
        &mut rng,
        Style::Cluster,
        TurbineCount::Exactly(30),
        80.0,
        PLAYGEN_SPACING,
        &Limits::default(),
    )
    .unwrap();
    let n = xy.len();
    let yaw = random_yaw(&mut rng, 3 * n);
    let wind = WindCondition::new(9.0, 301.0, 0.07);
    let power = turbine_power(&surrogate, &xy, wind, &yaw);
    let mut order: Vec<usize> = (0..n).collect();
    order.reverse();
    order.swap(3, 17);
    let xy_p: Vec<[f64; 2]> = order.iter().map(|&i| xy[i]).collect();
    let yaw_p: Vec<f64> = yaw
        .chunks(n)
        .flat_map(|row| order.iter().map(|&i| row[i]).collect::<Vec<_>>())
        .collect();
    let power_p = turbine_power(&surrogate, &xy_p, wind, &yaw_p);
    let prior = turbine_power(&WakeModel::default_v80(), &xy, wind, &yaw);
    let mut corrected = 0.0f64;
    for c in 0..3 {
        for (k, &i) in order.iter().enumerate() {
            let (a, b) = (power[c * n + i], power_p[c * n + k]);
            assert!(
                (a - b).abs() <= 1e-5 * a.max(1e3),
                "turbine {i}: {a} W against {b} W"
            );
            corrected = corrected.max((a - prior[c * n + i]).abs());
        }
    }
    // The random weights correct the prior, so equality is not the prior's alone.
    assert!(corrected > 1e3, "largest correction {corrected} W");
    std::fs::remove_dir_all(dir).unwrap();
}

/// A farm's outputs do not depend on the farms it shares a batch with, nor on their larger
/// neighbourhoods (more slots, padded), nor on the configurations beside it.
#[test]
fn the_residual_model_is_padding_invariant() {
    let dir = model_dir("residual-padding", true);
    let surrogate = Surrogate::load(&dir, &Device::Cpu).unwrap();
    let Network::Residual(transformer, prior) = surrogate.network() else {
        unreachable!("a residual model")
    };
    let config = &surrogate.config;
    let neighbourhood = &transformer.neighbourhood;
    let small = [[0.0, 0.0], [560.0, 30.0], [1120.0, -20.0]];
    let big = hornsrev1();
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let rows_of = |xy: &[[f64; 2]], yaw: &[f64], graph| {
        FarmRows::new(graph, config, prior, xy, wind, yaw).unwrap()
    };
    let (g_small, g_big) = (
        FarmGraph::new(&small, wind, prior, neighbourhood),
        FarmGraph::new(&big, wind, prior, neighbourhood),
    );
    assert!(g_big.slots > g_small.slots);
    let (y_small, y_big) = (random_yaw(&mut rng, 3), random_yaw(&mut rng, big.len()));
    let forward = |farms: &[FarmRows]| {
        let rows = Rows::new(farms, &Device::Cpu).unwrap();
        transformer
            .forward_rows(&rows)
            .unwrap()
            .to_vec1::<f32>()
            .unwrap()
    };
    let alone = forward(&[rows_of(&small, &y_small, &g_small)]);
    let together = forward(&[
        rows_of(&big, &y_big, &g_big),
        rows_of(&small, &y_small, &g_small),
    ]);
    let tail = &together[big.len()..];
    for (a, b) in alone.iter().zip(tail) {
        assert!((a - b).abs() <= 1e-6, "{a} alone, {b} batched");
    }
    assert!(
        alone.iter().any(|c| c.abs() > 1e-3),
        "the correction is not zero: {alone:?}"
    );
    // Through the FarmPower trait: one configuration alone and among 200.
    let many = random_yaw(&mut rng, 200 * big.len());
    let all = turbine_power(&surrogate, &big, wind, &many);
    let last = &many[199 * big.len()..];
    let one = turbine_power(&surrogate, &big, wind, last);
    for (a, b) in one.iter().zip(&all[199 * big.len()..]) {
        assert!(
            (a - b).abs() <= 1e-5 * a.max(1e3),
            "{a} W alone, {b} W among 200"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// Every upstream turbine whose wake alone takes more than `min_deficit` of the free stream
/// from a turbine's rotor, at any yaw of its own and any wind speed (its thrust), is in that
/// turbine's neighbourhood; and the neighbourhoods leave most pairs out.
#[test]
fn neighbourhoods_hold_every_wake_over_the_threshold() {
    let neighbourhood = residual::preset().neighbourhood;
    let prior = WakeModel::default_v80();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let (mut over, mut kept, mut pairs) = (0, 0, 0);
    for (k, style) in Style::ALL.iter().enumerate() {
        let xy = playgen::generate(
            &mut rng,
            *style,
            TurbineCount::Exactly(12 + 6 * k),
            80.0,
            PLAYGEN_SPACING,
            &Limits::default(),
        )
        .unwrap();
        let wind = WindCondition::new(8.0, rng.gen_range(0.0..360.0), [0.05, 0.15][k % 2]);
        let graph = FarmGraph::new(&xy, wind, &prior, &neighbourhood);
        for i in 0..xy.len() {
            for j in (0..xy.len()).filter(|&j| j != i) {
                pairs += 1;
                kept += usize::from(graph.contains(i, j));
                let mut deepest: f64 = 0.0;
                for ws in [5.0, 8.0, 11.0, 14.0] {
                    let alone = WindCondition { ws, ..wind };
                    let flow = prior.prepare(&[xy[j], xy[i]], alone).unwrap();
                    for yaw in [-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0] {
                        let u = flow.evaluate(&[yaw, 0.0]).unwrap().ws_eff[1];
                        deepest = deepest.max(1.0 - u / ws);
                    }
                }
                if deepest > neighbourhood.min_deficit {
                    over += 1;
                    assert!(
                        graph.contains(i, j),
                        "{style:?}: turbine {j}'s wake takes {deepest} of the free stream \
                         from turbine {i}, which does not attend to it"
                    );
                }
            }
        }
    }
    assert!(
        over > 50,
        "only {over} pairs over the threshold: the check is weak"
    );
    assert!(
        kept < pairs / 2,
        "{kept} of {pairs} pairs kept: hardly sparse"
    );
    // Horns Rev 1 at 270°: a turbine attends to at most 9 others (its row upstream).
    let hr1 = FarmGraph::new(
        &hornsrev1(),
        WindCondition::new(8.0, 270.0, 0.06),
        &prior,
        &neighbourhood,
    );
    assert_eq!(hr1.slots, 10);
}

/// A residual config over graph-transformer weights, a config naming both architectures, and
/// weights of another width are each refused, by name.
#[test]
fn mismatched_weights_and_configs_are_named() {
    let dir = model_dir("residual-mismatch", false);
    let graph_weights = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/wakesteer-cpu/model.safetensors"
    );
    std::fs::copy(graph_weights, dir.join("model.safetensors")).unwrap();
    // The graph transformer's blocks share the names, not the shapes.
    let e = Surrogate::load(&dir, &Device::Cpu)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("tensor blocks.0.attn.key.weight has shape"),
        "{e}"
    );

    let dir = model_dir("residual-mismatch", false);
    let mut wider = config();
    let Architecture::Residual(r) = &mut wider.architecture else {
        unreachable!()
    };
    r.hidden = 24;
    r.heads = 3;
    wider.save(&dir).unwrap();
    let e = Surrogate::load(&dir, &Device::Cpu)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("has shape"), "{e}");

    let path = dir.join("config.json");
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let shipped: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/wakesteer-cpu/config.json"
        ))
        .unwrap(),
    )
    .unwrap();
    json["model"] = shipped["model"].clone();
    std::fs::write(&path, json.to_string()).unwrap();
    let e = Surrogate::load(&dir, &Device::Cpu)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("both `model` and `residual`"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// With every weight away from its start, each parameter gets a gradient: none is cut off
/// from the loss (the sparse gather, the slot softmax and the pair biases all pass it back).
#[test]
fn every_residual_parameter_receives_a_gradient() {
    let config = config();
    let vm = VarMap::new();
    let network = Network::load(
        VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu),
        &config,
    )
    .unwrap();
    randomise(&vm, 12);
    let Network::Residual(transformer, prior) = &network else {
        unreachable!()
    };
    let xy = [[0.0, 0.0], [560.0, 30.0], [1120.0, -20.0], [0.0, 600.0]];
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    let yaw = [20.0, -10.0, 5.0, 0.0];
    let graph = FarmGraph::new(&xy, wind, prior, &transformer.neighbourhood);
    let farm = FarmRows::new(&graph, &config, prior, &xy, wind, &yaw).unwrap();
    let rows = Rows::new(&[farm], &Device::Cpu).unwrap();
    let loss = transformer
        .forward_rows(&rows)
        .unwrap()
        .sqr()
        .unwrap()
        .sum_all()
        .unwrap();
    let grads = loss.backward().unwrap();
    let data = vm.data().lock().unwrap();
    let mut names: Vec<&String> = data.keys().collect();
    names.sort();
    for name in names {
        let g = grads
            .get(data[name].as_tensor())
            .unwrap_or_else(|| panic!("{name} has no gradient"));
        let size = g
            .abs()
            .unwrap()
            .sum_all()
            .unwrap()
            .to_scalar::<f32>()
            .unwrap();
        assert!(size > 0.0, "{name}'s gradient is zero");
    }
}

/// The shipped model is a residual one over niayifar/gq4x4, and on farms no dataset holds
/// (the evaluation's, every 10° at zero yaw, and steered at 270°) it is never further than
/// 0.01 points from its prior, which is the wake simulator itself.
#[test]
fn the_shipped_model_is_its_prior_to_within_a_hundredth_of_a_point() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(Surrogate::DEFAULT_DIR);
    let s = Surrogate::load(&dir, &Device::Cpu).unwrap();
    assert!(matches!(s.network(), Network::Residual(..)));
    s.check_prior(wakesteer::Variant::Niayifar, wakesteer::RotorAverage::Gq4x4)
        .unwrap();
    let truth = WakeModel::default_v80();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for (name, xy) in wakesteer::surrogate::evaluate::sweep_farms().unwrap() {
        let n = xy.len();
        for wd in (0..360).step_by(10) {
            let wind = WindCondition::new(10.0, wd as f64, 0.05);
            let yaw = match wd {
                270 => random_yaw(&mut rng, n),
                _ => vec![0.0; n],
            };
            let p: f64 = turbine_power(&s, &xy, wind, &yaw).iter().sum();
            let t: f64 = turbine_power(&truth, &xy, wind, &yaw).iter().sum();
            let accuracy = 1.0 - (p - t).abs() / t;
            assert!(accuracy >= 0.9999, "{name} at {wd}°: accuracy {accuracy}");
        }
    }
}

/// The controller deciding on a residual surrogate whose correction is not zero: two dry runs
/// of the same wind give byte-identical decisions (but for their wall-clock seconds), and
/// replay reproduces them, surrogate and all.
#[test]
fn decisions_on_the_residual_surrogate_replay_byte_for_byte() {
    use wakesteer::control::replay::{replay, Recording, ScoreOptions};
    use wakesteer::io::msgs::Decision;
    use wakesteer::io::record::{from_cdr, to_cdr};
    let model = model_dir("residual-replay-model", true);
    let dir = temp_dir("residual-replay");
    let config = dir.join("controller.yaml");
    std::fs::write(
        &config,
        format!(
            "layout: {}/config/layouts/hornsrev1.yaml\nobjective: {{kind: surrogate, model: {}}}\n\
             control: {{reoptimise_direction: 0.0, filter_seconds: 10.0, budget_evaluations: 2000}}\n",
            env!("CARGO_MANIFEST_DIR"),
            model.display()
        ),
    )
    .unwrap();
    let wind = dir.join("wind.csv");
    let mut text = String::from("t,speed,direction,ti\n");
    for k in 0..40 {
        text += &format!("{k},8,{:.2},0.06\n", 266.0 + 0.2 * k as f64);
    }
    std::fs::write(&wind, text).unwrap();
    let run = |out: &str| {
        let out = dir.join(out);
        common::wakesteer_ok([
            "dry-run".as_ref(),
            "--config".as_ref(),
            config.as_os_str(),
            "--wind".as_ref(),
            wind.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ]);
        Recording::read(&out.join("dry_run_000.mcap")).unwrap()
    };
    let (a, b) = (run("a"), run("b"));
    let decisions = |rec: &Recording| -> Vec<Vec<u8>> {
        rec.messages
            .iter()
            .filter(|m| m.topic == rec.config.topics.decision)
            .map(|m| {
                let mut d: Decision = from_cdr(&m.data).unwrap();
                assert!(d.fallback.is_empty(), "{}", d.fallback);
                // The default objective: the surrogate averaged over the direction's spread.
                assert!(
                    d.objective.starts_with("surrogate over wd σ"),
                    "{}",
                    d.objective
                );
                d.compute_seconds = 0.0;
                to_cdr(&d).unwrap()
            })
            .collect()
    };
    let (da, db) = (decisions(&a), decisions(&b));
    assert!(da.len() >= 3, "{} decisions", da.len());
    assert!(da == db, "the two runs decided alike");
    let report = replay(
        &[a],
        ScoreOptions {
            bound_evaluations: 0,
        },
    )
    .unwrap();
    assert!(report.reproduced(), "{report:?}");
    std::fs::remove_dir_all(dir).unwrap();
    std::fs::remove_dir_all(model).unwrap();
}
