//! Farm-power throughput on Horns Rev 1: the wake simulator (one evaluation, and one GA
//! generation of 200; with added turbulence too) and the surrogates (one GA generation of 200): the shipped residual
//! model, the graph transformer shipped before it (`models/wakesteer-cpu`, mirror average
//! and all), the `residual` and `residual-dense` presets (what the sparse neighbourhoods
//! save), and the graph transformer's `cpu` family without the mirror average, for what each
//! addition costs (speed does not depend on the weights, so a freshly initialised model
//! stands in for a trained one).

use std::path::Path;

use candle_core::{DType, Device};
use candle_nn::{VarBuilder, VarMap};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wakesteer::farm::layout::Layout;
use wakesteer::farm::turbine::Turbine;
use wakesteer::surrogate::{Architecture, Network, Normalisation, Surrogate, SurrogateConfig};
use wakesteer::{FarmModel, FarmPower, RotorAverage, Variant, WakeModel, WindCondition};

fn bench(c: &mut Criterion) {
    // As `main` does: candle's per-product core count is not what is measured.
    wakesteer::surrogate::pin_thread_count();
    let (layout, turbine) =
        Layout::load_with_turbine(Path::new("config/layouts/hornsrev1.yaml")).unwrap();
    let xy = layout.positions();
    let n = xy.len();
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let niayifar = |ra| WakeModel::new(turbine.clone(), Variant::Niayifar, ra);
    let models = [
        ("hornsrev1_centre", niayifar(RotorAverage::Centre)),
        ("hornsrev1_gq4x4", niayifar(RotorAverage::Gq4x4)),
        // Added turbulence: a wider set of pairs, and an overlap for each.
        (
            "hornsrev1_gq4x4_crespo_hernandez",
            niayifar(RotorAverage::Gq4x4)
                .with_turbulence(wakesteer::wake::Turbulence::CrespoHernandez)
                .unwrap(),
        ),
    ];
    for (name, model) in &models {
        let flow = model.prepare(&xy, wind).unwrap();
        let mut group = c.benchmark_group(*name);
        group.bench_function("prepare", |b| b.iter(|| model.prepare(&xy, wind).unwrap()));
        group.throughput(Throughput::Elements(1));
        group.bench_function("evaluate_1_random_yaw", |b| {
            let mut scratch = wakesteer::wake::Scratch::default();
            let (mut w, mut ct, mut p) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            b.iter_batched(
                || {
                    (0..n)
                        .map(|_| rng.gen_range(-30.0..30.0))
                        .collect::<Vec<f64>>()
                },
                |yaw| flow.evaluate_into(&yaw, &mut scratch, &mut w, &mut ct, &mut p),
                BatchSize::SmallInput,
            )
        });
        group.throughput(Throughput::Elements(200));
        let yaw: Vec<f64> = (0..200 * n).map(|_| rng.gen_range(-30.0..30.0)).collect();
        let mut farm = vec![0.0; 200];
        group.bench_function("batch_200", |b| {
            b.iter(|| flow.farm_power_batch(&yaw, &mut farm).unwrap())
        });
        group.finish();
    }

    let yaw: Vec<f64> = (0..200 * n).map(|_| rng.gen_range(-30.0..30.0)).collect();
    let mut farm = vec![0.0; 200];
    let mut group = c.benchmark_group("hornsrev1_surrogate_batch_200");
    group.sample_size(10);
    group.throughput(Throughput::Elements(200));
    // The shipped model, and the graph transformer shipped before it.
    for (name, dir) in [
        ("shipped", Surrogate::DEFAULT_DIR),
        ("wakesteer-cpu", "models/wakesteer-cpu"),
    ] {
        let model = Surrogate::load(Path::new(dir), &Device::Cpu).unwrap();
        let farm_model = FarmModel::prepare(&model, &xy, wind).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| farm_model.farm_power_batch(&yaw, &mut farm).unwrap())
        });
    }
    // The presets a CPU can run in a benchmark's time: the residual ones and the `cpu` family.
    for preset in
        Architecture::preset_names().filter(|p| p.starts_with("residual") || p.starts_with("cpu"))
    {
        let dir = std::env::temp_dir().join(format!("wakesteer-bench-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let config = SurrogateConfig {
            preset: Some(preset.into()),
            architecture: Architecture::preset(preset).unwrap(),
            normalisation: Normalisation::v80(),
            turbine: Turbine::v80(),
            trained_on: "nothing (benchmark)".into(),
        };
        config.save(&dir).unwrap();
        let vm = VarMap::new();
        Network::load(
            VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu),
            &config,
        )
        .unwrap();
        // Every turbine at half the free stream's power, so that the model passes its
        // reference case on loading; the speed does not depend on the weights.
        for (name, value) in [("decoder.fc2.weight", 0.0), ("decoder.fc2.bias", 0.5)] {
            let var = &vm.data().lock().unwrap()[name];
            var.set(&(var.zeros_like().unwrap() + value).unwrap())
                .unwrap();
        }
        vm.save(dir.join("model.safetensors")).unwrap();
        let surrogate = Surrogate::load(&dir, &Device::Cpu).unwrap();
        let farm_model = FarmModel::prepare(&surrogate, &xy, wind).unwrap();
        group.bench_function(preset, |b| {
            b.iter(|| farm_model.farm_power_batch(&yaw, &mut farm).unwrap())
        });
        std::fs::remove_dir_all(dir).unwrap();
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
