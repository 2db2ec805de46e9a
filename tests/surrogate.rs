//! The graph-transformer surrogate: gradients reach every parameter, permutation equivariance,
//! padding invariance, a tiny model learns, checkpoints round-trip, bad weights are named, and
//! the optimisers take it unchanged.

mod common;

use common::{randomise, temp_dir};

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wakesteer::dataset::{self, Kind, Shard, Spec};
use wakesteer::farm::turbine::Turbine;
use wakesteer::optimise::{optimise_farm, Budget, Optimiser};
use wakesteer::surrogate::evaluate::{evaluate, Report, YawQualitySettings};
use wakesteer::surrogate::model::{
    Deflection, FeatureScale, NiayifarChannel, PairInputs, Prior, PriorThrust, WakeCone, WakePrior,
};
use wakesteer::surrogate::train::{
    accuracy, batch, load_samples, loss, train, zero_output_layer, Accuracy, InitFrom, Metrics,
    TrainSettings, MIN_ACCURACY_TARGET,
};
use wakesteer::surrogate::{
    load_weights, Architecture, GraphTransformer, ModelConfig, Network, Normalisation, Surrogate,
    SurrogateConfig,
};
use wakesteer::{FarmModel, RotorAverage, Variant, WakeModel, WindCondition};

/// The prior's thrust of cones that have the Niayifar channel.
fn prior_thrust_mut(cone: &mut WakeCone) -> &mut Option<PriorThrust> {
    let prior = cone.deflection.as_mut().unwrap().prior.as_mut().unwrap();
    &mut prior.niayifar.as_mut().unwrap().thrust
}

/// A fresh model whose parameters all come from one seeded generator (candle's own
/// initialisation is unseeded on the CPU), away from their neat initial values (unit norms,
/// zero biases): weights uniform in ±1/√fan-in, the norms' gains 1 ± 0.3, biases ± 0.3.
fn fresh(cfg: &ModelConfig) -> (VarMap, GraphTransformer) {
    let vm = VarMap::new();
    let m = GraphTransformer::load(VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu), cfg)
        .unwrap();
    randomise(&vm, 7);
    (vm, m)
}

fn tiny() -> ModelConfig {
    ModelConfig {
        blocks: 2,
        ..ModelConfig::preset("tiny").unwrap()
    }
}

/// A small dataset of small farms (for the trained fixture).
fn tiny_data() -> PathBuf {
    let dir = temp_dir("surrogate-data");
    let spec = Spec {
        min_turbines: 2,
        max_turbines: 8,
        scenarios_per_file: 400,
        ..Spec::new(Kind::Standard, 800, 5)
    };
    dataset::generate(&spec, Shard { index: 0, count: 1 }, &dir, None, &|_| {}).unwrap();
    dir
}

fn features(n: usize, seed: u64) -> Tensor {
    let v: Vec<f32> = (0..n * 5)
        .map(|k| ((k as u64 * 2654435761 + seed) % 1000) as f32 / 500.0 - 1.0)
        .collect();
    Tensor::from_vec(v, (1, n, 5), &Device::Cpu).unwrap()
}

/// The V80's power table.
fn v80_power() -> Vec<f64> {
    Turbine::v80().tables().expect("tabulated").power.clone()
}

#[test]
fn every_parameter_receives_a_gradient() {
    // With edge features (the cpu preset's kind) and without (the paper's presets).
    let plain = ModelConfig {
        pair_hidden: 0,
        wake_cone: None,
        messages: false,
        mirror_average: false,
        ..tiny()
    };
    // encoder 4, per block 17 (three norms; query, key without bias, value; out;
    // feed-forward), final norm 2, decoder 4, the pair MLP 3 (no output bias), the messages 2,
    // the wake prior 2
    for (cfg, tensors) in [
        (tiny(), 4 + 17 * 2 + 2 + 4 + 3 + 2 + 2),
        (plain, 4 + 17 * 2 + 2 + 4),
    ] {
        all_parameters_learn(&cfg, tensors);
    }
}

/// Every parameter's gradient is more than rounding noise: a parameter the loss cannot see
/// (say a bias that the softmax cancels) gets a gradient of exactly zero or of rounding size,
/// measured at 2e-10 of the largest for a key bias. The smallest real one, the keys' weights
/// (attention is near uniform at initialisation), is about 1e-4 of it.
fn all_parameters_learn(cfg: &ModelConfig, tensors: usize) {
    let (vm, model) = fresh(cfg);
    let x = features(6, 1);
    let mask = Tensor::from_vec(vec![1f32, 1., 1., 1., 1., 0.], (1, 6), &Device::Cpu).unwrap();
    let y = model.forward(&x, Some(&mask)).unwrap();
    let grads = (y.sqr().unwrap().sum_all().unwrap()).backward().unwrap();
    let data = vm.data().lock().unwrap();
    let rms: Vec<(&String, f32)> = data
        .iter()
        .map(|(name, var)| {
            let g = grads
                .get(var.as_tensor())
                .unwrap_or_else(|| panic!("{name} has no gradient"));
            let mean_square = g.sqr().unwrap().mean_all().unwrap();
            (name, mean_square.to_scalar::<f32>().unwrap().sqrt())
        })
        .collect();
    let largest = rms.iter().map(|r| r.1).fold(0.0, f32::max);
    for (name, r) in &rms {
        assert!(
            *r > 1e-6 * largest,
            "{name}: gradient RMS {r:e} is rounding noise beside the largest, {largest:e}"
        );
    }
    assert_eq!(data.len(), tensors);
}

#[test]
fn permutation_equivariant_and_padding_free() {
    let (_, model) = fresh(&tiny());
    let n = 7;
    let x = features(n, 3);
    let y = model.forward(&x, None).unwrap().to_vec2::<f32>().unwrap()[0].clone();
    let perm = [3usize, 0, 6, 1, 5, 2, 4];
    let idx = Tensor::from_vec(perm.map(|p| p as u32).to_vec(), n, &Device::Cpu).unwrap();
    let xp = x.index_select(&idx, 1).unwrap();
    let yp = model.forward(&xp, None).unwrap().to_vec2::<f32>().unwrap()[0].clone();
    for (k, &p) in perm.iter().enumerate() {
        assert!(
            (yp[k] - y[p]).abs() < 1e-5,
            "turbine {p}: {} vs {}",
            yp[k],
            y[p]
        );
    }
    // The same farm padded to 11 beside a farm of 11: the padding changes nothing.
    let pad = Tensor::zeros((1, 4, 5), DType::F32, &Device::Cpu).unwrap();
    let padded = Tensor::cat(&[&x, &pad], 1).unwrap();
    let both = Tensor::cat(&[&padded, &features(11, 9)], 0).unwrap();
    let mut m = vec![1f32; 22];
    m[n..11].fill(0.0);
    let mask = Tensor::from_vec(m, (2, 11), &Device::Cpu).unwrap();
    let yb = model
        .forward(&both, Some(&mask))
        .unwrap()
        .to_vec2::<f32>()
        .unwrap();
    for t in 0..n {
        assert!((yb[0][t] - y[t]).abs() < 1e-5, "turbine {t}");
    }
}

/// The deflected wake cones peak where the wake simulator's wake does: 7 D behind a turbine
/// yawed 25°, on the side away from positive yaw, 0.47 D off the axis; the undeflected ones
/// peak on the axis. Both are read through the feature pipeline, so the frame's and the yaw's
/// signs are the ones the model sees.
#[test]
fn deflected_wake_cones_follow_the_wake_simulators_wake() {
    let norm = Normalisation::v80();
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    let wake = WakeModel::new(Turbine::v80(), Variant::Niayifar, RotorAverage::Centre);
    let d = 80.0;
    let yaw = 25.0;
    // Wind from the west; the second turbine 7 D east, `k` hundredths of a D north.
    let farm = |k: i32| [[0.0, 0.0], [7.0 * d, k as f64 * 0.01 * d]];
    let steps: Vec<i32> = (-150..=150).collect();
    let argmax = |score: &dyn Fn(i32) -> f64| {
        *steps
            .iter()
            .max_by(|a, b| score(**a).total_cmp(&score(**b)))
            .unwrap()
    };
    let deficit = |k: i32| {
        let flow = wake.prepare(&farm(k), wind).unwrap();
        wind.ws - flow.evaluate(&[yaw, 0.0]).unwrap().ws_eff[1]
    };
    let wake_centre = argmax(&deficit);
    assert!(
        (-50..=-44).contains(&wake_centre),
        "wake centre {wake_centre}"
    );
    for (deflection, centre) in [
        (None, 0),
        (
            Some(Deflection {
                thrust: 0.8,
                degrees_per_unit: norm.yaw_scale,
                prior: None,
            }),
            wake_centre,
        ),
    ] {
        let cfg = ModelConfig {
            wake_cone: Some(WakeCone {
                diameters_per_unit: norm.coordinate_scale / d,
                spreads: vec![0.04],
                deflection,
            }),
            ..tiny()
        };
        let pairs = PairInputs::new(&cfg);
        let cone = |k: i32| {
            let mut f = norm.farm_features(&farm(k), wind);
            f[2] = (yaw / norm.yaw_scale) as f32;
            let x = Tensor::from_vec(f, (1, 2, 5), &Device::Cpu).unwrap();
            // (1, N, N, P) → query 1 (downwind), key 0, the last input (the cone)
            let p = pairs.forward(&x, None).unwrap().0;
            let inputs = p.dim(3).unwrap();
            let p = p.flatten_all().unwrap().to_vec1::<f32>().unwrap();
            p[2 * inputs + inputs - 1] as f64
        };
        let peak = argmax(&cone);
        assert!(
            (peak - centre).abs() <= 2,
            "cone peak {peak}, wake at {centre}"
        );
    }
}

/// The wake prior is the wake simulator's own superposition: for a turbine of constant
/// thrust, √Σ of a channel's deficits is the simulator's deficit at every turbine of a farm
/// where the channel's k is Niayifar's, k = 0.38 TI + 0.004, at the rotor centre and, for
/// the rotor-averaged copies, with `gq4x4`: unyawed exactly (f32 rounding), and yawed up to
/// the closed-form deflection. The fixed spread's channel is at one TI; the `prior_ti`
/// channel follows the TI feature, at any.
#[test]
fn wake_prior_is_the_wake_simulators_squared_sum() {
    let ct = 0.75;
    let turbine = Turbine::tabulated(
        "constant thrust",
        80.0,
        70.0,
        vec![3.0, 25.0],
        vec![0.0, 2e6],
        vec![ct, ct],
    );
    let spread = 0.04;
    // Channels 0 and 1 at the rotor centre, 2 and 3 their rotor averages.
    let simulators = [
        (
            WakeModel::new(turbine.clone(), Variant::Niayifar, RotorAverage::Centre),
            0,
        ),
        (
            WakeModel::new(turbine, Variant::Niayifar, RotorAverage::Gq4x4),
            2,
        ),
    ];
    let norm = Normalisation::v80();
    let cfg = ModelConfig {
        wake_cone: Some(WakeCone {
            diameters_per_unit: norm.coordinate_scale / 80.0,
            spreads: vec![spread],
            deflection: Some(Deflection {
                thrust: ct,
                degrees_per_unit: norm.yaw_scale,
                prior: Some(Prior {
                    rotor_average: true,
                    niayifar: Some(NiayifarChannel {
                        ti: FeatureScale {
                            mean: norm.ti_mean,
                            scale: norm.ti_scale,
                        },
                        thrust: None,
                    }),
                }),
            }),
        }),
        ..tiny()
    };
    let pairs = PairInputs::new(&cfg);
    let xy = partial_wakes_grid();
    let n = xy.len();
    let yaws = [
        (vec![0.0; n], 2e-5),
        (vec![25.0; n], 0.01),
        (vec![-20.0; n], 0.01),
    ];
    // (TI, the channels whose k is Niayifar's there, of those at one rotor average)
    for (ti, channels) in [((spread - 0.004) / 0.38, 0..2), (0.13, 1..2)] {
        let wind = WindCondition::new(10.0, 265.0, ti);
        let flows: Vec<_> = simulators
            .iter()
            .map(|(wake, first)| (wake.prepare(&xy, wind).unwrap(), wake.rotor_average, *first))
            .collect();
        for (yaw, tolerance) in &yaws {
            let mut f = norm.farm_features(&xy, wind);
            for (i, g) in yaw.iter().enumerate() {
                f[5 * i + 2] = (g / norm.yaw_scale) as f32;
            }
            let x = Tensor::from_vec(f, (1, n, 5), &Device::Cpu).unwrap();
            let deficits = pairs
                .forward(&x, None)
                .unwrap()
                .1
                .expect("the prior's deficits");
            // (1, N, channels) → [turbine][channel]
            let prior = WakePrior::deficits(&deficits, None).unwrap();
            let prior = prior.squeeze(0).unwrap().to_vec2::<f32>().unwrap();
            for (flow, average, first) in &flows {
                let truth = flow.evaluate(yaw).unwrap().ws_eff;
                let mut waked = 0;
                for i in 0..n {
                    let want = 1.0 - truth[i] / wind.ws;
                    waked += usize::from(want > 0.05);
                    for c in channels.clone() {
                        let got = prior[i][first + c] as f64;
                        assert!(
                            (got - want).abs() < *tolerance,
                            "{:?}, TI {ti}, yaw {}°, turbine {i}, channel {}: prior {got}, \
                             simulator {want}",
                            average,
                            yaw[0],
                            first + c,
                        );
                    }
                }
                assert!(
                    waked >= 5,
                    "only {waked} turbines waked: the farm tests little"
                );
            }
        }
    }
}

/// A jittered 4 × 3 grid, 5 D by 4 D, four deep in a wind from 265°, 5° off its rows: most
/// turbines stand in partial wakes of several others.
fn partial_wakes_grid() -> Vec<[f64; 2]> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    (0..12)
        .map(|i| {
            let jitter = [rng.gen_range(-40.0..40.0), rng.gen_range(-40.0..40.0)];
            [
                (i % 4) as f64 * 400.0 + jitter[0],
                (i / 4) as f64 * 320.0 + jitter[1],
            ]
        })
        .collect()
}

/// With `prior_thrust`, the rotor-averaged Niayifar channel is the wake simulator's deficit
/// with the V80's real ct curve: three passes make four turbines deep exact, here near rated
/// (13 m/s), where a waked turbine's ct is twice the free stream's, and below it. Unyawed to
/// f32 rounding, yawed within 1e-3 (the closed-form deflection). With no passes (every key's
/// ct at the free stream) it is not.
#[test]
fn prior_thrust_passes_are_the_wake_simulators_cascade() {
    let norm = Normalisation::v80();
    let v80 = Turbine::v80();
    let ws_scale = FeatureScale {
        mean: norm.ws_mean,
        scale: norm.ws_scale,
    };
    let with_passes = |passes| {
        let cfg = ModelConfig::preset("cpu-prior-thrust").unwrap();
        let mut cone = cfg.wake_cone.unwrap();
        *prior_thrust_mut(&mut cone) = Some(PriorThrust::new(&v80, ws_scale, passes));
        PairInputs::new(&ModelConfig {
            wake_cone: Some(cone),
            ..tiny()
        })
    };
    // The preset's channels: 3 at the rotor centre, then 3 rotor-averaged; Niayifar's last.
    let channel = 5;
    let simulator = WakeModel::new(v80.clone(), Variant::Niayifar, RotorAverage::Gq4x4);
    let xy = partial_wakes_grid();
    let n = xy.len();
    let mut worst_without_passes: f64 = 0.0;
    for (ws, ti) in [(13.0, 0.06), (9.0, 0.12)] {
        let wind = WindCondition::new(ws, 265.0, ti);
        let flow = simulator.prepare(&xy, wind).unwrap();
        for (yaw, tolerance) in [(0.0, 5e-5), (25.0, 1e-3), (-20.0, 1e-3)] {
            let mut f = norm.farm_features(&xy, wind);
            for i in 0..n {
                f[5 * i + 2] = (yaw / norm.yaw_scale) as f32;
            }
            let x = Tensor::from_vec(f, (1, n, 5), &Device::Cpu).unwrap();
            let prior = |pairs: &PairInputs| {
                let deficits = pairs.forward(&x, None).unwrap().1.unwrap();
                let d = WakePrior::deficits(&deficits, None).unwrap();
                d.squeeze(0).unwrap().to_vec2::<f32>().unwrap()
            };
            let (cascaded, free) = (prior(&with_passes(3)), prior(&with_passes(0)));
            let truth = flow.evaluate(&vec![yaw; n]).unwrap().ws_eff;
            for i in 0..n {
                let want = 1.0 - truth[i] / ws;
                let got = cascaded[i][channel] as f64;
                assert!(
                    (got - want).abs() < tolerance,
                    "{ws} m/s, yaw {yaw}°, turbine {i}: prior {got}, simulator {want}"
                );
                worst_without_passes =
                    worst_without_passes.max((free[i][channel] as f64 - want).abs());
            }
        }
    }
    assert!(
        worst_without_passes > 0.02,
        "without passes the prior errs by only {worst_without_passes}: the farm tests little"
    );
}

/// With `curve_power`, the output is the prior's own power plus the decoder's: with the
/// decoder's output layer at zero, each turbine's power as a fraction of the free stream's
/// is the wake simulator's, near rated and below, unyawed to f32 rounding and yawed within
/// the closed-form deflection's error. The grid is four deep, so the preset's passes settle.
#[test]
fn prior_power_is_the_wake_simulators_power() {
    let v80 = Turbine::v80();
    let norm = Normalisation::v80();
    let cfg = ModelConfig {
        blocks: 1,
        ..ModelConfig::preset("cpu-prior-power").unwrap()
    };
    let (vm, model) = fresh(&cfg);
    zero_output_layer(&vm).unwrap();
    let simulator = WakeModel::new(v80.clone(), Variant::Niayifar, RotorAverage::Gq4x4);
    let xy = partial_wakes_grid();
    let n = xy.len();
    for (ws, ti) in [(13.0, 0.06), (9.0, 0.12)] {
        let wind = WindCondition::new(ws, 265.0, ti);
        let flow = simulator.prepare(&xy, wind).unwrap();
        let reference = v80.operating_point(ws, 1.0).power;
        for (yaw, tolerance) in [(0.0, 2e-4), (25.0, 4e-3), (-20.0, 4e-3)] {
            let mut f = norm.farm_features(&xy, wind);
            for i in 0..n {
                f[5 * i + 2] = (yaw / norm.yaw_scale) as f32;
            }
            let x = Tensor::from_vec(f, (1, n, 5), &Device::Cpu).unwrap();
            let got = model.forward(&x, None).unwrap().squeeze(0).unwrap();
            let got = got.to_vec1::<f32>().unwrap();
            let truth = flow.evaluate(&vec![yaw; n]).unwrap().power;
            let mut waked = 0;
            for i in 0..n {
                let want = truth[i] / reference;
                waked += usize::from(want < 0.9);
                assert!(
                    (got[i] as f64 - want).abs() < tolerance,
                    "{ws} m/s, yaw {yaw}°, turbine {i}: prior power {}, simulator {want}",
                    got[i]
                );
            }
            assert!(
                waked >= 4,
                "only {waked} turbines waked: the farm tests little"
            );
        }
    }
}

/// The farm mirrored in the wind axis: cross-wind coordinate and yaw negated.
fn mirrored(x: &Tensor) -> Tensor {
    let flip = Tensor::new(&[1f32, -1.0, -1.0, 1.0, 1.0], &Device::Cpu).unwrap();
    x.broadcast_mul(&flip).unwrap()
}

#[test]
fn mirror_average_is_symmetric_and_the_mean_of_both_passes() {
    let cfg = ModelConfig {
        mirror_average: true,
        ..tiny()
    };
    let (vm, model) = fresh(&cfg);
    let plain = GraphTransformer::load(
        VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu),
        &ModelConfig {
            mirror_average: false,
            ..cfg
        },
    )
    .unwrap();
    let run = |m: &GraphTransformer, x: &Tensor, mask: Option<&Tensor>| {
        m.forward(x, mask).unwrap().to_vec2::<f32>().unwrap()
    };
    // A farm of 6 padded to 9 beside a farm of 9.
    let pad = Tensor::zeros((1, 3, 5), DType::F32, &Device::Cpu).unwrap();
    let x = Tensor::cat(
        &[
            &Tensor::cat(&[&features(6, 5), &pad], 1).unwrap(),
            &features(9, 8),
        ],
        0,
    )
    .unwrap();
    let mut m = vec![1f32; 18];
    m[6..9].fill(0.0);
    let mask = Tensor::from_vec(m, (2, 9), &Device::Cpu).unwrap();
    let (y, ym) = (
        run(&model, &x, Some(&mask)),
        run(&model, &mirrored(&x), Some(&mask)),
    );
    let (p, pm) = (
        run(&plain, &x, Some(&mask)),
        run(&plain, &mirrored(&x), Some(&mask)),
    );
    let mut asymmetry = 0f32;
    for (f, n) in [(0, 6), (1, 9)] {
        for t in 0..n {
            assert!((y[f][t] - ym[f][t]).abs() < 1e-5, "farm {f} turbine {t}");
            let mean = 0.5 * (p[f][t] + pm[f][t]);
            assert!((y[f][t] - mean).abs() < 1e-5, "farm {f} turbine {t}");
            asymmetry = asymmetry.max((p[f][t] - pm[f][t]).abs());
        }
    }
    // Without the average the perturbed model is not symmetric: the check above can fail.
    assert!(asymmetry > 1e-3, "{asymmetry}");
}

/// The tiny model with the shipped model's normalisation, turbine and training data.
fn tiny_config() -> SurrogateConfig {
    SurrogateConfig {
        preset: None,
        architecture: Architecture::Graph(tiny()),
        normalisation: Normalisation::v80(),
        turbine: Turbine::v80(),
        trained_on: "niayifar gq4x4".into(),
    }
}

#[test]
fn training_settings_that_no_run_can_use_are_refused() {
    let config = tiny_config();
    type Spoil = fn(&mut TrainSettings);
    let spoilt: [(Spoil, &str); 5] = [
        (|s| s.lr = f64::NAN, "lr"),
        (|s| s.farm_weight = -1.0, "farm_loss_weight"),
        (|s| s.lr = 0.0, "lr"),
        (|s| s.batch = 0, "batch"),
        (|s| s.validate_every = 0, "validate_every"),
    ];
    for (spoil, field) in spoilt {
        let mut settings = TrainSettings::default();
        spoil(&mut settings);
        // Refused before anything is made: the model directory is never created.
        let out = temp_dir("surrogate-bad-settings").join("model");
        let e = train(
            &[out.join("no-data")],
            &out,
            config.clone(),
            None,
            settings,
            &Device::Cpu,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(field), "{e}");
        assert!(!out.exists(), "nothing written: {e}");
    }
    // The command line's flags reach the same check.
    let out = temp_dir("surrogate-bad-flag").join("model");
    let no_data = out.join("no-data");
    let run = common::wakesteer([
        "train",
        "--preset",
        "tiny",
        "--validate-every",
        "0",
        "--data",
        no_data.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        !run.status.success() && stderr.contains("validate_every"),
        "{stderr}"
    );
    assert!(!out.exists(), "nothing written: {stderr}");
}

/// The tiny model, trained once for every test that uses it: 60 steps, then resumed to 120.
struct Trained {
    data: PathBuf,
    dir: PathBuf,
    config: SurrogateConfig,
    settings: TrainSettings,
    /// The weights after the first 60 steps.
    half_weights: Vec<u8>,
    metrics: Metrics,
    model: Surrogate,
}

fn settings() -> TrainSettings {
    TrainSettings {
        steps: 120,
        batch: 32,
        lr: 3e-3,
        warmup: 10,
        validate_every: 60,
        validation_samples: 0,
        ..TrainSettings::default()
    }
}

/// Trains `steps` of `settings` into `dir`; the weights written.
fn train_tiny(data: &Path, dir: &Path, settings: TrainSettings) -> (Metrics, Vec<u8>) {
    let m = train(
        std::slice::from_ref(&data.to_owned()),
        dir,
        tiny_config(),
        None,
        settings,
        &Device::Cpu,
    )
    .unwrap();
    (m, std::fs::read(dir.join("model.safetensors")).unwrap())
}

fn trained() -> &'static Trained {
    static TRAINED: OnceLock<Trained> = OnceLock::new();
    TRAINED.get_or_init(|| {
        let data = tiny_data();
        let dir = temp_dir("surrogate-model");
        let half = TrainSettings {
            steps: 60,
            ..settings()
        };
        let (_, half_weights) = train_tiny(&data, &dir, half);
        let (metrics, _) = train_tiny(&data, &dir, settings());
        Trained {
            model: Surrogate::load(&dir, &Device::Cpu).unwrap(),
            data,
            dir,
            config: tiny_config(),
            settings: settings(),
            half_weights,
            metrics,
        }
    })
}

/// The seed fixes the run: the same settings give the same weights to the bit, another
/// seed other weights.
#[test]
fn training_is_fixed_by_its_seed() {
    let t = trained();
    let half = TrainSettings {
        steps: 60,
        ..settings()
    };
    let other = TrainSettings {
        seed: 2,
        ..half.clone()
    };
    assert!(t.half_weights == train_tiny(&t.data, &temp_dir("surrogate-twin"), half).1);
    assert!(t.half_weights != train_tiny(&t.data, &temp_dir("surrogate-other-seed"), other).1);
}

/// The second call resumed from the checkpoint at step 60, and validation loss fell.
#[test]
fn training_resumes_and_learns() {
    let m = &trained().metrics;
    assert_eq!(m.history.len(), 2);
    assert_eq!(m.step, 120);
    let (first, last) = (&m.history[0], &m.history[1]);
    assert!(
        last.validation.mse < first.validation.mse,
        "validation loss falls: {:?}",
        m.history
    );
}

/// Loading gives the model that was validated, to the last bit, and the loss's farm term
/// is the mean squared relative error of farm power.
#[test]
fn loading_gives_the_validated_model() {
    let t = trained();
    let (s, last) = (&t.model, &t.metrics.history[1]);
    let validation = load_samples(std::slice::from_ref(&t.data), 1).unwrap();
    let again = accuracy(s.network(), &s.config, &validation, &Device::Cpu).unwrap();
    // Training batched the validation samples in another order, so f32 sums may differ in
    // the last bits; loading twice (below) gives identical outputs.
    assert_eq!(again.samples, last.validation.samples);
    assert!(
        (again.mse / last.validation.mse - 1.0).abs() < 1e-6,
        "{again:?}"
    );
    assert!(
        (again.mean - last.validation.mean).abs() < 1e-6,
        "{again:?}"
    );
    let b = batch(
        s.network(),
        &validation,
        &[0, 1, 2],
        &s.config,
        &Device::Cpu,
    )
    .unwrap();
    let l1 = loss(s.network(), &b, 0.0)
        .unwrap()
        .to_scalar::<f32>()
        .unwrap();
    let s2 = Surrogate::load(&t.dir, &Device::Cpu).unwrap();
    assert_eq!(
        l1,
        loss(s2.network(), &b, 0.0)
            .unwrap()
            .to_scalar::<f32>()
            .unwrap()
    );
    // The farm term, here from the model's outputs by hand.
    let rows = |t: &Tensor| t.to_vec2::<f32>().unwrap();
    let (y, target, mask) = (
        rows(&s.network().forward(&b).unwrap()),
        rows(&b.target),
        rows(&b.mask),
    );
    let farm = (0..3)
        .map(|k| {
            let sum =
                |v: &[f32]| -> f64 { v.iter().zip(&mask[k]).map(|(a, m)| (a * m) as f64).sum() };
            (sum(&y[k]) / sum(&target[k]) - 1.0).powi(2)
        })
        .sum::<f64>()
        / 3.0;
    assert!(farm > 0.0);
    let with_farm = loss(s.network(), &b, 2.0)
        .unwrap()
        .to_scalar::<f32>()
        .unwrap();
    assert!(
        ((with_farm - l1) as f64 / (2.0 * farm) - 1.0).abs() < 1e-3,
        "{with_farm} - {l1} against 2 x {farm}"
    );
}

/// The optimisers take it through the same trait, and a NaN yaw is refused.
#[test]
fn the_optimisers_take_it_through_the_same_trait() {
    let s = &trained().model;
    let xy = [[0.0, 0.0], [560.0, 0.0], [1120.0, 0.0], [0.0, 560.0]];
    let r = optimise_farm(
        s,
        &xy,
        &[true; 4],
        WindCondition::new(9.0, 270.0, 0.07),
        (-30.0, 30.0),
        &Optimiser::Anytime(Default::default()),
        Budget {
            evaluations: Some(400),
            seconds: None,
        },
        None,
        None,
    )
    .unwrap();
    assert!(r.outcome.farm_power >= r.outcome.baseline_farm_power);
    assert!(r.yaw.iter().all(|y| (-30.0..=30.0).contains(y)));
    let p = s
        .prepare(&xy, WindCondition::new(9.0, 270.0, 0.07))
        .unwrap();
    assert!(
        p.farm_power(&[f64::NAN, 0.0, 0.0, 0.0]).is_err(),
        "NaN yaw is refused"
    );
}

#[test]
fn fine_tuning_starts_from_the_given_model() {
    let t = trained();
    fine_tuning(
        &t.data,
        &t.dir,
        &t.metrics.history[1].validation,
        t.settings.clone(),
    );
}

#[test]
fn growing_starts_from_the_models_outputs() {
    let t = trained();
    growing(&t.data, &t.config, t.settings.clone());
}

#[test]
fn same_json_contract_as_the_wake_backend() {
    json_contract(&trained().dir);
}

#[test]
fn enhanced_data_can_search_its_optima() {
    enhanced_data(&trained().model);
}

#[test]
fn evaluate_reports_the_papers_metrics() {
    let t = trained();
    evaluation(&t.model, &t.data);
}

#[test]
fn the_controller_decides_and_replays_with_it() {
    controller_and_replay(&trained().dir);
}

#[test]
fn bad_weights_are_named() {
    bad_weights(&trained().dir);
}

/// `evaluate` end to end, with a small GA: the test figures over several datasets (one
/// listed twice) are those of scoring all their samples together, each dataset's are its
/// own, and the report on disk is the one returned, with its figures.
fn evaluation(s: &Surrogate, data: &Path) {
    let other = temp_dir("surrogate-data-other");
    let spec = Spec {
        min_turbines: 2,
        max_turbines: 8,
        ..Spec::new(Kind::Standard, 200, 6)
    };
    dataset::generate(&spec, Shard { index: 0, count: 1 }, &other, None, &|_| {}).unwrap();
    let dirs = [data.to_owned(), other.clone(), data.to_owned()];
    let yaw = YawQualitySettings {
        population: 6,
        generations: 2,
        seeds: vec![4, 5],
    };
    let out = temp_dir("surrogate-evaluation");
    let report = evaluate(s, &dirs, &yaw, &out).unwrap();

    let together = accuracy(
        s.network(),
        &s.config,
        &load_samples(&dirs, 2).unwrap(),
        &Device::Cpu,
    )
    .unwrap();
    // Batched with other samples, f32 sums may differ in the last bits.
    let close = |a: &Accuracy, b: &Accuracy| {
        a.samples == b.samples
            && (a.mse / b.mse - 1.0).abs() < 1e-6
            && (a.mean - b.mean).abs() < 1e-6
            && (a.min - b.min).abs() < 1e-6
    };
    assert!(
        close(&report.test, &together),
        "{:?} vs {together:?}",
        report.test
    );
    // The minimum names its sample: a test sample whose accuracy, alone, is the minimum.
    let worst = report.test.worst.expect("the worst sample");
    let test = load_samples(&dirs, 2).unwrap();
    let sample = test
        .iter()
        .find(|t| t.scenario == worst.scenario && t.farm_power == worst.farm_power)
        .expect("the worst sample is a test sample");
    assert_eq!(
        (sample.power.len(), sample.wind, sample.style),
        (worst.turbines, worst.wind, worst.style)
    );
    let alone = accuracy(
        s.network(),
        &s.config,
        std::slice::from_ref(sample),
        &Device::Cpu,
    );
    assert!((alone.unwrap().min - report.test.min).abs() < 1e-6);
    let recorded = 1.0 - (worst.predicted - worst.farm_power).abs() / worst.farm_power;
    assert_eq!(recorded, report.test.min);
    assert_eq!(
        report.test_by_data.len(),
        2,
        "one entry per distinct dataset"
    );
    for (entry, dir) in report.test_by_data.iter().zip([data, other.as_path()]) {
        assert_eq!(entry.data, dir);
        let own = accuracy(
            s.network(),
            &s.config,
            &load_samples(std::slice::from_ref(&entry.data), 2).unwrap(),
            &Device::Cpu,
        )
        .unwrap();
        assert!(close(&entry.test, &own), "{entry:?} vs {own:?}");
    }
    // The tail count is the samples' own: each scored alone, those below the target.
    let below = load_samples(std::slice::from_ref(&other), 2)
        .unwrap()
        .iter()
        .filter(|t| {
            let alone = accuracy(
                s.network(),
                &s.config,
                std::slice::from_ref(*t),
                &Device::Cpu,
            );
            alone.unwrap().min < MIN_ACCURACY_TARGET
        })
        .count();
    assert_eq!(report.test_by_data[1].test.below_target, below);
    assert_eq!(
        report.test.below_target,
        2 * report.test_by_data[0].test.below_target + below,
        "a dataset listed twice counts twice"
    );

    assert_eq!(report.sweeps.len(), 3);
    assert_eq!(report.sweeps[0].turbines, 80, "Horns Rev 1 first");
    for sweep in &report.sweeps {
        assert!(sweep.min_accuracy <= sweep.mean_accuracy && sweep.mean_accuracy <= 1.0);
        for png in [&sweep.plot, &sweep.attention_plot] {
            let bytes = std::fs::read(png).unwrap();
            assert_eq!(&bytes[1..4], b"PNG", "{}", png.display());
        }
    }
    assert_eq!(report.yaw_quality.len(), 3);
    for q in &report.yaw_quality {
        assert_eq!(q.ga, "6 x 2");
        assert_eq!(q.seeds, [4, 5]);
        assert_eq!(q.ratio, q.surrogate_ga / q.wake_ga);
        assert_eq!(q.ratio_by_seed.len(), 2);
        assert!(
            q.zero > 0.0 && q.wake_ga > 0.0 && q.surrogate_ga > 0.0,
            "{q:?}"
        );
    }
    let on_disk = std::fs::read_to_string(out.join("evaluation.json")).unwrap();
    assert_eq!(
        on_disk,
        serde_json::to_string_pretty(&report).unwrap() + "\n"
    );
    let parsed: Report = serde_json::from_str(&on_disk).unwrap();
    assert_eq!(parsed.sweeps.len(), 3);
    assert!(
        evaluate(
            s,
            &dirs,
            &YawQualitySettings {
                seeds: vec![],
                ..yaw
            },
            &out
        )
        .is_err(),
        "no seeds is refused"
    );
    // A GA too small to run is refused before the test splits and sweeps are computed.
    let early = temp_dir("surrogate-evaluation-refused");
    let refused = evaluate(
        s,
        &dirs,
        &YawQualitySettings {
            population: 1,
            ..yaw
        },
        &early,
    )
    .unwrap_err()
    .to_string();
    assert!(refused.contains("population"), "{refused}");
    assert!(
        !early.join("sweep_0.png").exists(),
        "refused before the sweeps"
    );
}

/// `datagen --kind enhanced --ga-backend surrogate`: the GA runs on the surrogate, the wake
/// model labels what it found, and the manifest names the surrogate.
fn enhanced_data(s: &Surrogate) {
    let spec = Spec {
        min_turbines: 3,
        max_turbines: 6,
        // Every individual (8 + 3 × (8 − 2 elites)): the first generation is random, the
        // same for either objective.
        samples_per_scenario: 26,
        scenarios_per_file: 2,
        ga: wakesteer::optimise::GaSettings {
            population: 8,
            generations: 3,
            ..Spec::new(Kind::Enhanced, 2, 9).ga
        },
        ga_objective: Some(s.identity.clone()),
        ..Spec::new(Kind::Enhanced, 2, 9)
    };
    let truth = spec.wake_model();
    for id in 0..spec.scenarios {
        let on_surrogate = dataset::scenario(&spec, &truth, Some(s), id).unwrap();
        let on_truth = dataset::scenario(&spec, &truth, None, id).unwrap();
        // Same farm, wind and GA seed: only the objective differs.
        assert_eq!(on_surrogate[0].xy, on_truth[0].xy);
        assert_eq!(on_surrogate[0].wind, on_truth[0].wind);
        let yaws = |v: &[dataset::Sample]| v.iter().map(|x| x.yaw.clone()).collect::<Vec<_>>();
        assert_ne!(yaws(&on_surrogate), yaws(&on_truth), "scenario {id}");
        for x in &on_surrogate {
            let r = truth
                .prepare(&x.xy, x.wind)
                .unwrap()
                .evaluate(&x.yaw)
                .unwrap();
            assert_eq!(r.power, x.power, "labelled by the wake model");
        }
    }
    let dir = temp_dir("surrogate-enhanced");
    let all = Shard { index: 0, count: 1 };
    dataset::generate(&spec, all, &dir, Some(s), &|_| {}).unwrap();
    let named = dataset::verify(&dir)
        .unwrap()
        .spec
        .simulated()
        .unwrap()
        .ga_objective
        .clone()
        .unwrap();
    assert!(named.starts_with("surrogate sha256:"), "{named}");
    let e = dataset::generate(&spec, all, &dir, None, &|_| {}).unwrap_err();
    assert!(e.to_string().contains("ga_objective"), "{e}");
    let mut larger = spec.clone();
    larger.turbine.diameter = 120.0;
    let e = dataset::generate(&larger, all, &dir, Some(s), &|_| {}).unwrap_err();
    assert!(e.to_string().contains("80 m rotor"), "{e}");
    let standard = Spec {
        kind: Kind::Standard,
        ..spec
    };
    let e = dataset::generate(&standard, all, &dir, Some(s), &|_| {}).unwrap_err();
    assert!(e.to_string().contains("only the enhanced kind"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

fn fine_tuning(data: &Path, init: &Path, at_init: &Accuracy, settings: TrainSettings) {
    let out = temp_dir("surrogate-fine-tuned");
    // One step at a learning rate too small to move the weights: the validation it reports
    // is the starting model's, which fresh weights would be far from.
    let one = TrainSettings {
        steps: 1,
        lr: 1e-12,
        min_lr: 1e-12,
        warmup: 0,
        ..settings
    };
    let unused = SurrogateConfig::load(init).unwrap();
    let m = train(
        &[data.to_owned()],
        &out,
        SurrogateConfig {
            architecture: Architecture::preset("tiny").unwrap(),
            ..unused.clone()
        },
        Some(InitFrom {
            model: init,
            grow: false,
            prior: None,
        }),
        one,
        &Device::Cpu,
    )
    .unwrap();
    let v = m.history[0].validation;
    assert!(
        (v.mse / at_init.mse - 1.0).abs() < 1e-3,
        "{v:?} vs {at_init:?}"
    );
    let from = m
        .init
        .as_ref()
        .expect("the metrics name the starting model");
    assert_eq!((from.model.as_path(), from.step), (init, 120));
    assert_eq!(
        SurrogateConfig::load(&out).unwrap(),
        unused,
        "its config, not the preset"
    );
    std::fs::remove_dir_all(out).unwrap();
}

fn growing(data: &Path, config: &SurrogateConfig, settings: TrainSettings) {
    let data = [data.to_owned()];
    let with = |model: ModelConfig| SurrogateConfig {
        architecture: Architecture::Graph(model),
        ..config.clone()
    };
    // A model without wake cones or messages, one step trained.
    let before = temp_dir("surrogate-before-growth");
    let plain = ModelConfig {
        wake_cone: None,
        messages: false,
        mirror_average: false,
        ..tiny()
    };
    let one = TrainSettings {
        steps: 1,
        ..settings
    };
    let m0 = train(
        &data,
        &before,
        with(plain.clone()),
        None,
        one.clone(),
        &Device::Cpu,
    )
    .unwrap();
    // Grown into the tiny preset (new pair inputs, a message path, the wake prior): a step too
    // small to move the weights validates as the model it grew from.
    let still = TrainSettings {
        lr: 1e-12,
        min_lr: 1e-12,
        warmup: 0,
        ..one
    };
    let from = Some(InitFrom {
        model: &before,
        grow: true,
        prior: None,
    });
    let grown = temp_dir("surrogate-grown");
    let m1 = train(
        &data,
        &grown,
        with(tiny()),
        from,
        still.clone(),
        &Device::Cpu,
    )
    .unwrap();
    assert!(m1.parameters > m0.parameters);
    // The network's raw outputs. A one-step model predicts 0 W, which `Surrogate::load`
    // refuses (its reference case), so the network is built from the files directly.
    let predict = |dir: &Path| {
        let config = SurrogateConfig::load(dir).unwrap();
        let w = dir.join("model.safetensors");
        let bytes = std::fs::read(&w).unwrap();
        let tensors = load_weights(&w, &bytes, &config, &Device::Cpu).unwrap();
        let vb = VarBuilder::from_tensors(tensors, DType::F32, &Device::Cpu);
        let network = Network::load(vb, &config).unwrap();
        let validation = load_samples(&data, 1).unwrap();
        let b = batch(&network, &validation, &[0, 1, 2, 3], &config, &Device::Cpu).unwrap();
        let y = network.forward(&b).unwrap();
        y.flatten_all().unwrap().to_vec1::<f32>().unwrap()
    };
    for (a, b) in predict(&before).iter().zip(predict(&grown)) {
        assert!((a - b).abs() < 1e-6, "{a} grew into {b}");
    }
    assert_eq!(
        SurrogateConfig::load(&grown).unwrap().architecture,
        Architecture::Graph(tiny())
    );
    // Grown into adding the prior's power, which the old output already approximates: the
    // decoder's output layer starts at zero, so the model starts from the prior alone.
    let mut with_power = tiny();
    let cone = with_power.wake_cone.as_mut().unwrap();
    prior_thrust_mut(cone).as_mut().unwrap().curve_power = Some(v80_power());
    let powered = temp_dir("surrogate-grown-power");
    train(
        &data,
        &powered,
        with(with_power),
        Some(InitFrom {
            model: &grown,
            grow: true,
            prior: None,
        }),
        still.clone(),
        &Device::Cpu,
    )
    .unwrap();
    let output_layer =
        candle_core::safetensors::load(powered.join("model.safetensors"), &Device::Cpu)
            .unwrap()
            .into_iter()
            .filter(|(name, _)| name.starts_with("decoder.fc2"))
            .map(|(_, t)| {
                t.abs()
                    .unwrap()
                    .max_all()
                    .unwrap()
                    .to_scalar::<f32>()
                    .unwrap()
            })
            .fold(0f32, f32::max);
    assert!(output_layer < 1e-9, "decoder.fc2 grew in at {output_layer}");
    let (old, new) = (predict(&grown), predict(&powered));
    assert!(
        old.iter().zip(&new).any(|(a, b)| (a - b).abs() > 1e-3),
        "the prior alone predicts what the grown model did"
    );
    // Narrowing is not growth, and the tensor is named.
    let narrow = temp_dir("surrogate-narrowed");
    let err = train(
        &data,
        &narrow,
        with(ModelConfig {
            pair_hidden: 4,
            ..plain
        }),
        from,
        still,
        &Device::Cpu,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("tensor pair_bias.fc1"), "{err}");
    for dir in [before, grown, powered, narrow] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

fn controller_and_replay(model: &Path) {
    let dir = temp_dir("surrogate-controller");
    let root = env!("CARGO_MANIFEST_DIR");
    std::fs::write(
        dir.join("controller.yaml"),
        format!(
            "layout: {root}/config/layouts/grid45.yaml\n\
             objective: {{kind: surrogate, model: {}}}\n\
             control: {{budget_evaluations: 300, filter_seconds: 10.0}}\n",
            model.display()
        ),
    )
    .unwrap();
    let mut wind = String::from("t,speed,direction,ti\n");
    for k in 0..60 {
        wind += &format!("{k},9.0,{},0.07\n", 265 + k / 10);
    }
    std::fs::write(dir.join("wind.csv"), wind).unwrap();
    let (config, wind) = (dir.join("controller.yaml"), dir.join("wind.csv"));
    let path = |p: &Path| p.to_str().unwrap().to_owned();
    common::wakesteer_ok([
        "dry-run",
        "--config",
        &path(&config),
        "--wind",
        &path(&wind),
        "-o",
        &path(&dir),
    ]);
    let rec = wakesteer::control::replay::Recording::read(&dir.join("dry_run_000.mcap")).unwrap();
    let decision: wakesteer::io::msgs::Decision = rec
        .messages
        .iter()
        .find(|m| m.topic == rec.config.topics.decision)
        .map(|m| wakesteer::io::record::from_cdr(&m.data).unwrap())
        .unwrap();
    assert!(
        decision.objective.starts_with("surrogate over wd σ"),
        "the default objective averages the surrogate over the direction: {}",
        decision.objective
    );
    assert!(decision.fallback.is_empty(), "{}", decision.fallback);
    let report = wakesteer::control::replay::replay(
        &[rec],
        wakesteer::control::replay::ScoreOptions {
            bound_evaluations: 0,
        },
    )
    .unwrap();
    assert!(report.decisions == 5 && report.reproduced(), "{report:?}");
    std::fs::remove_dir_all(dir).unwrap();
}

fn json_contract(model: &Path) {
    let run = |extra: &[&str]| -> serde_json::Value {
        let args = [
            "optimise",
            "--layout",
            "config/layouts/grid45.yaml",
            "--ws",
            "9",
            "--wd",
            "270",
            "--ti",
            "0.07",
            "--optimiser",
            "anytime",
            "--budget-evaluations",
            "300",
            "--json",
        ];
        serde_json::from_slice(&common::wakesteer_ok(args.iter().chain(extra))).unwrap()
    };
    let wake = run(&[]);
    let surrogate = run(&["--backend", "surrogate", "--model", model.to_str().unwrap()]);
    let keys = |v: &serde_json::Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
    assert_eq!(keys(&wake), keys(&surrogate));
    assert_eq!(surrogate["backend"], "surrogate");
    assert_eq!(wake["turbine_ids"], surrogate["turbine_ids"]);

    let cases = "tests/golden/pywake_cases_rotoravg.json";
    let model = model.to_str().unwrap();
    let out = common::wakesteer_ok([
        "farm-power",
        "--cases",
        cases,
        "--backend",
        "surrogate",
        "--model",
        model,
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let case = &v["cases"][0];
    assert!(case["farm_power"].as_f64().unwrap() > 0.0);
    assert!(case["ct"][0].is_null(), "the surrogate predicts power only");
}

fn bad_weights(model: &Path) {
    let dir = temp_dir("surrogate-bad");
    let copy = |to: &Path| {
        std::fs::create_dir_all(to).unwrap();
        for f in ["config.json", "model.safetensors"] {
            std::fs::copy(model.join(f), to.join(f)).unwrap();
        }
    };
    let err = |d: &Path| Surrogate::load(d, &Device::Cpu).err().unwrap().to_string();

    let corrupt = dir.join("corrupt");
    copy(&corrupt);
    std::fs::write(
        corrupt.join("model.safetensors"),
        b"\x10\x00\x00\x00garbage",
    )
    .unwrap();
    assert!(
        err(&corrupt).contains("not readable as safetensors"),
        "{}",
        err(&corrupt)
    );

    let reshaped = dir.join("reshaped");
    copy(&reshaped);
    let mut tensors =
        candle_core::safetensors::load(reshaped.join("model.safetensors"), &Device::Cpu).unwrap();
    tensors.insert(
        "encoder.fc1.weight".into(),
        Tensor::zeros((3, 3), DType::F32, &Device::Cpu).unwrap(),
    );
    candle_core::safetensors::save(&tensors, reshaped.join("model.safetensors")).unwrap();
    let e = err(&reshaped);
    assert!(
        e.contains("tensor encoder.fc1.weight has shape [3, 3]"),
        "{e}"
    );

    let damaged = dir.join("damaged");
    copy(&damaged);
    let mut tensors =
        candle_core::safetensors::load(damaged.join("model.safetensors"), &Device::Cpu).unwrap();
    let shape = tensors["encoder.fc1.weight"].dims().to_vec();
    tensors.insert(
        "encoder.fc1.weight".into(),
        Tensor::full(f32::NAN, shape, &Device::Cpu).unwrap(),
    );
    candle_core::safetensors::save(&tensors, damaged.join("model.safetensors")).unwrap();
    let e = err(&damaged);
    assert!(
        e.contains("tensor encoder.fc1.weight holds NaN, not finite"),
        "{e}"
    );

    // Each config edit is refused at load, naming what is wrong.
    type Edit = fn(&mut serde_json::Value);
    let refusals: [(Edit, &[&str]); 9] = [
        // One block more than the weights hold.
        (
            |c| c["model"]["blocks"] = 3.into(),
            &["blocks.2", "missing"],
        ),
        // Wake cones and messages are read by the pair MLP.
        (
            |c| c["model"]["pair_hidden"] = 0.into(),
            &["need the pair MLP"],
        ),
        // A deflection at a thrust no rotor has.
        (
            |c| c["model"]["wake_cone"]["deflection"]["thrust"] = 1.5.into(),
            &["wake_cone.deflection: thrust 1.5"],
        ),
        // The wake prior takes its thrust from the deflection.
        (
            |c| {
                drop(
                    c["model"]["wake_cone"]
                        .as_object_mut()
                        .unwrap()
                        .remove("deflection"),
                )
            },
            &["wake_cone.prior needs wake_cone.deflection"],
        ),
        // The rotor-averaged channels are copies of the prior's.
        (
            |c| c["model"]["wake_cone"]["prior"] = false.into(),
            &["wake_cone.prior_rotor_average needs the prior"],
        ),
        // Niayifar's channel reads TI as the normalisation scales it.
        (
            |c| c["model"]["wake_cone"]["prior_ti"]["scale"] = 0.06.into(),
            &["wake_cone.prior_ti.scale 0.06 does not match"],
        ),
        // The prior's ct curve must be the turbine's own (tiny's is the V80's).
        (
            |c| c["model"]["wake_cone"]["prior_thrust"]["curve_ct"][12] = 0.7.into(),
            &["prior_thrust's ct curve does not match turbine V80"],
        ),
        // And so must the power curve the prior's power reads.
        (
            |c| {
                let mut power = v80_power();
                power[10] *= 1.01;
                c["model"]["wake_cone"]["prior_thrust"]["curve_power"] = power.into();
            },
            &["prior_thrust's curve_power does not match turbine V80"],
        ),
        // Heads that do not divide the width.
        (
            |c| c["model"]["heads"] = 3.into(),
            &["not a multiple of heads"],
        ),
    ];
    let mismatched = dir.join("mismatched");
    copy(&mismatched);
    let text = std::fs::read_to_string(mismatched.join("config.json")).unwrap();
    for (edit, fragments) in refusals {
        let mut config: serde_json::Value = serde_json::from_str(&text).unwrap();
        edit(&mut config);
        std::fs::write(mismatched.join("config.json"), config.to_string()).unwrap();
        let e = err(&mismatched);
        for fragment in fragments {
            assert!(e.contains(fragment), "{fragment:?} not in {e:?}");
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// The graph transformer shipped before the residual model, `models/wakesteer-cpu`.
const GRAPH_MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/wakesteer-cpu");

/// The graph transformer against the wake simulator it learned, on the evaluation's three
/// farms (none in any dataset): every 10° at zero yaw, and at the yaw the wake simulator's
/// own optimiser picks at 270°. The bounds sit below what `wakesteer evaluate` measured
/// (docs/surrogate.md), so this catches a broken or badly regressed model, not noise.
#[test]
fn the_graph_model_loads_and_keeps_its_measured_accuracy() {
    let s = Surrogate::load(Path::new(GRAPH_MODEL), &Device::Cpu).unwrap();
    let truth = WakeModel::new(Turbine::v80(), Variant::Niayifar, RotorAverage::Gq4x4);
    let accuracy = |xy: &[[f64; 2]], wind: WindCondition, yaw: &[f64]| {
        let p = s.prepare(xy, wind).unwrap().farm_power(yaw).unwrap();
        let t = FarmModel::prepare(&truth, xy, wind)
            .unwrap()
            .farm_power(yaw)
            .unwrap();
        1.0 - (p - t).abs() / t
    };
    for (name, xy) in wakesteer::surrogate::evaluate::sweep_farms().unwrap() {
        let n = xy.len();
        let sweep: Vec<f64> = (0..360)
            .step_by(10)
            .map(|wd| {
                accuracy(
                    &xy,
                    WindCondition::new(10.0, wd as f64, 0.05),
                    &vec![0.0; n],
                )
            })
            .collect();
        let mean = sweep.iter().sum::<f64>() / sweep.len() as f64;
        let min = sweep.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            mean >= SHIPPED_MEAN && min >= SHIPPED_MIN,
            "{name}: sweep accuracy mean {mean}, min {min}"
        );
        let wind = WindCondition::new(8.0, 270.0, 0.06);
        let steered = optimise_farm(
            &truth,
            &xy,
            &vec![true; n],
            wind,
            (-30.0, 30.0),
            &Optimiser::Anytime(Default::default()),
            Budget {
                evaluations: Some(2000),
                seconds: None,
            },
            None,
            None,
        )
        .unwrap()
        .yaw;
        let a = accuracy(&xy, wind, &steered);
        assert!(a >= SHIPPED_MIN, "{name}: steered accuracy {a}");
    }
}

/// Wakes only slow the wind, so every turbine's power lies between nothing and what it
/// would make unwaked at its yaw. The graph transformer's raw output overshoots that cap in
/// free stream, so some turbines must sit on it exactly.
#[test]
fn no_turbine_makes_more_than_it_would_unwaked() {
    let s = Surrogate::load(Path::new(GRAPH_MODEL), &Device::Cpu).unwrap();
    let (_, xy) = wakesteer::surrogate::evaluate::sweep_farms()
        .unwrap()
        .remove(0);
    let n = xy.len();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut on_cap, mut turbines) = (0, 0);
    for (ws, wd) in [(6.0, 0.0), (10.0, 45.0), (12.5, 100.0), (16.0, 270.0)] {
        let wind = WindCondition::new(ws, wd, 0.06);
        let yaw: Vec<f64> = (0..4 * n).map(|_| rng.gen_range(-30.0..30.0)).collect();
        let mut power = vec![0.0; yaw.len()];
        s.prepare(&xy, wind)
            .unwrap()
            .turbine_power_batch(&yaw, &mut power)
            .unwrap();
        for (p, y) in power.iter().zip(&yaw) {
            let cap = s.config.turbine.max_power_up_to(ws, y.to_radians().cos());
            assert!(
                (0.0..=cap).contains(p),
                "{p} W outside 0..{cap} W at {ws} m/s"
            );
            on_cap += usize::from(*p == cap);
            turbines += 1;
        }
    }
    assert!(
        on_cap > 0,
        "none of {turbines} turbines on the cap: is it applied?"
    );
}

/// Accuracy bounds for the shipped model, below its measured sweeps (README: mean 99.996 %,
/// 99.992 % and 99.997 %, minimum 99.99 %, 99.99 % and 99.98 %). They are well below the
/// issue's accuracy targets, so that they do not pin one model's figures; they guard against
/// a model that no longer loads or has lost what it learned (the first model, blind to deep
/// wakes, fails them).
const SHIPPED_MEAN: f64 = 0.95;
const SHIPPED_MIN: f64 = 0.8;
