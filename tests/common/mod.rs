//! Helpers shared by the integration tests: scratch directories, the `wakesteer` binary and a
//! model that fails.
#![allow(dead_code)] // each test binary uses its own subset

use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::{Command, Output};

/// Draws every parameter in `vm` at random from `seed`, around 0 (weights of a layer within
/// 1/√fan-in, biases within 0.3) and 1 for vectors named `.weight` (layer norms): weights
/// that no layer starts from, so that each output depends on every parameter.
pub fn randomise(vm: &candle_nn::VarMap, seed: u64) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let data = vm.data().lock().unwrap();
    let mut names: Vec<&String> = data.keys().collect();
    names.sort();
    for name in names {
        let v = &data[name];
        let (centre, spread) = match v.dims() {
            [_, fan_in] => (0.0, 1.0 / (*fan_in as f32).sqrt()),
            _ if name.ends_with(".weight") => (1.0, 0.3),
            _ => (0.0, 0.3),
        };
        let values: Vec<f32> = (0..v.elem_count())
            .map(|_| centre + rng.gen_range(-spread..spread))
            .collect();
        v.set(
            &candle_core::Tensor::from_vec(values, v.shape(), &candle_core::Device::Cpu).unwrap(),
        )
        .unwrap();
    }
}

/// A fresh, empty directory for one test, unique to this process.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wakesteer-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the `wakesteer` binary built for these tests.
pub fn wakesteer<S: AsRef<OsStr>>(args: impl IntoIterator<Item = S>) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wakesteer"))
        .args(args)
        .output()
        .expect("the wakesteer binary runs")
}

/// Runs `wakesteer` and returns its standard output, failing the test (with its standard
/// error) if it did not succeed.
pub fn wakesteer_ok<S: AsRef<OsStr>>(args: impl IntoIterator<Item = S>) -> Vec<u8> {
    let out = wakesteer(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// A model that answers every question with NaN: damaged in a way no load check saw.
pub struct NanModel;

impl wakesteer::FarmModel for NanModel {
    fn name(&self) -> &str {
        "nan"
    }

    fn rotor_diameter(&self) -> f64 {
        80.0
    }

    fn prepare<'a>(
        &'a self,
        xy: &[[f64; 2]],
        _: wakesteer::WindCondition,
    ) -> wakesteer::Result<Box<dyn wakesteer::FarmPower + 'a>> {
        Ok(Box::new(NanFarm(xy.len())))
    }
}

struct NanFarm(usize);

impl wakesteer::FarmPower for NanFarm {
    fn n_turbines(&self) -> usize {
        self.0
    }

    fn turbine_power_batch(&self, _: &[f64], power: &mut [f64]) -> wakesteer::Result<()> {
        power.fill(f64::NAN);
        Ok(())
    }
}

/// Reads one session's recording files and replays them without scoring.
pub fn replay_unscored<P: AsRef<std::path::Path>>(
    files: impl IntoIterator<Item = P>,
) -> wakesteer::control::replay::Report {
    use wakesteer::control::replay::{replay, Recording, ScoreOptions};
    let recordings: Vec<Recording> = files
        .into_iter()
        .map(|f| Recording::read(f.as_ref()).unwrap())
        .collect();
    replay(
        &recordings,
        ScoreOptions {
            bound_evaluations: 0,
        },
    )
    .unwrap()
}
