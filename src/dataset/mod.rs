//! Training datasets: random farms simulated with the wake model, written as safetensors
//! shards with a manifest, reproducible byte for byte and split across a cluster.
//!
//! A dataset is a directory of `part-NNNNN.safetensors` files plus `manifest.json`. Part b
//! holds scenarios [b·F, (b+1)·F) for F = `scenarios_per_file`; a run with `--shard I/N`
//! writes the parts b ≡ I (mod N), so merging the shards' directories gives exactly the
//! files of an unsharded run. Each scenario draws from its own ChaCha8 stream (the seed,
//! stream = scenario id), so results depend neither on sharding nor on thread count.
//!
//! Layout of a part (ragged farms stored flat, with offsets):
//!
//! | tensor | dtype | shape | meaning |
//! |---|---|---|---|
//! | `offsets` | I64 | [S+1] | sample s owns turbines `offsets[s]..offsets[s+1]` |
//! | `x`, `y` | F64 | [T] | positions [m], east and north, centred on the farm |
//! | `yaw` | F64 | [T] | yaw [deg], PyWake's sign |
//! | `power`, `ws_eff` | F64 | [T] | per-turbine power [W] and effective wind speed [m/s] |
//! | `ws`, `wd`, `ti` | F64 | [S] | wind speed [m/s], direction [deg], turbulence intensity |
//! | `farm_power` | F64 | [S] | Σ power [W] |
//! | `scenario` | I64 | [S] | scenario id (one layout and wind per scenario) |
//! | `style` | U8 | [S] | 0 cluster, 1 single string, 2 multiple string, 3 parallel string, 4 grid |
//! | `split` | U8 | [S] | 0 train, 1 validation, 2 test |
//!
//! The safetensors metadata key `wakesteer` holds a JSON object with the format version,
//! the variant and rotor average. Splits are by scenario, exactly 80/10/10 of the scenario
//! ids in a seeded permutation, so no layout is in two splits.
//!
//! [`operation`] builds datasets of the same format from a farm's own operation (recordings
//! and SCADA tables): one layout, its scenarios contiguous time blocks.

pub mod operation;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rand::seq::{index, SliceRandom};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::{write_file, Error, Result};
use crate::farm::playgen::{self, Limits, Style, TurbineCount, PLAYGEN_SPACING};
use crate::farm::turbine::Turbine;
use crate::io::staged::StagedDir;
use crate::limits;
use crate::objective::{FarmModel, WindCondition};
use crate::optimise::{Budget, GaSettings, Optimiser, Problem};
use crate::wake::{RotorAverage, Variant, WakeModel};

pub const FORMAT: &str = "wakesteer-dataset";
pub const FORMAT_VERSION: u32 = 1;
pub const SPLITS: [&str; 3] = ["train", "validation", "test"];

/// Standard: random yaws. Enhanced: configurations sampled from GA runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    Standard,
    Enhanced,
}

impl Kind {
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Standard => "standard",
            Kind::Enhanced => "enhanced",
        }
    }
}

/// How a scenario draws its wind direction and (standard kind) its yaws.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Sampling {
    /// The paper's: wd uniform, every yaw uniform in ±30°. Random directions over PLayGen
    /// farms are mostly unwaked (median farm ws_eff/ws 0.987), and no configuration is
    /// near zero yaw, where sweeps and the optimiser's search start.
    #[default]
    Paper,
    /// Deep wakes: half the scenarios blow along a row (from a random turbine's nearest
    /// neighbour to it, ±3°), and the yaws of a standard scenario spread uniformly in ±a,
    /// with a = 0 (all unyawed) for a quarter of them and a uniform in (0, 30]° otherwise.
    DeepWakes,
    /// As deep wakes, but the row is from a random turbine to any of its 12 nearest
    /// neighbours: diagonals and longer lines of a grid too, whose narrow distant wakes
    /// nearest-neighbour rows never show (Horns Rev 1's dips at 40°, 130°, 220°, 310°).
    Alignments,
}

impl Sampling {
    /// How many of a turbine's nearest neighbours a scenario's wind may blow from; 0: wd
    /// uniform.
    fn row_neighbours(self) -> usize {
        match self {
            Sampling::Paper => 0,
            Sampling::DeepWakes => 1,
            Sampling::Alignments => 12,
        }
    }
}

/// The ranges a scenario's free-stream wind speed [m/s] and TI are drawn from, uniformly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindRanges {
    pub ws: [f64; 2],
    pub ti: [f64; 2],
}

impl WindRanges {
    /// The paper's: 8–15 m/s, TI 5–15 %.
    pub const PAPER: WindRanges = WindRanges {
        ws: [8.0, 15.0],
        ti: [0.05, 0.15],
    };

    fn is_paper(&self) -> bool {
        *self == Self::PAPER
    }
}

impl Default for WindRanges {
    fn default() -> Self {
        Self::PAPER
    }
}

/// Everything that determines a dataset's contents (and nothing that does not: shard,
/// thread count and output directory are not part of it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    pub kind: Kind,
    pub scenarios: u64,
    pub seed: u64,
    pub variant: Variant,
    pub rotor_average: RotorAverage,
    pub min_turbines: usize,
    pub max_turbines: usize,
    /// Standard: yaw vectors per scenario. Enhanced: configurations sampled from the GA.
    pub samples_per_scenario: usize,
    /// The enhanced kind's GA (paper: population 100, 50 generations, 0.7, 0.5).
    pub ga: GaSettings,
    pub scenarios_per_file: u64,
    pub turbine: Turbine,
    /// Absent in datasets made before it existed, which used the paper's.
    #[serde(default)]
    pub sampling: Sampling,
    /// Enhanced: the model the GA optimised, when it is not the wake model that labels every
    /// sample, e.g. `surrogate sha256:…`. A surrogate's own optima are where it is most
    /// wrong (it promises gains the wake model does not give), so its GA runs, labelled by
    /// the wake model, are the data that teach it there. Absent: the wake model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ga_objective: Option<String>,
    /// Absent: the paper's. Narrower ranges (low TI: narrow, deep wakes) make a set that
    /// teaches where the model is least accurate.
    #[serde(default, skip_serializing_if = "WindRanges::is_paper")]
    pub wind: WindRanges,
    /// The layout styles a scenario draws from, uniformly. Absent: PLayGen's four, the
    /// paper's. Regular grids, which PLayGen never makes, are how most real farms are built.
    #[serde(default = "playgen_styles", skip_serializing_if = "is_playgen")]
    pub styles: Vec<Style>,
    /// The range a layout's spacing is drawn from [D]. Absent: PLayGen's 2.5–7 D. Real
    /// farms reach 10 D, and Horns Rev 1's 7 D is PLayGen's edge.
    #[serde(
        default = "playgen_spacing",
        skip_serializing_if = "is_playgen_spacing"
    )]
    pub spacing: [f64; 2],
}

fn playgen_spacing() -> [f64; 2] {
    PLAYGEN_SPACING
}

fn is_playgen_spacing(spacing: &[f64; 2]) -> bool {
    *spacing == PLAYGEN_SPACING
}

fn playgen_styles() -> Vec<Style> {
    Style::PLAYGEN.to_vec()
}

fn is_playgen(styles: &[Style]) -> bool {
    styles == Style::PLAYGEN
}

impl Spec {
    /// The paper's settings for `kind`, with the project's default model.
    pub fn new(kind: Kind, scenarios: u64, seed: u64) -> Self {
        Spec {
            kind,
            scenarios,
            seed,
            variant: Variant::Niayifar,
            rotor_average: RotorAverage::Gq4x4,
            min_turbines: 2,
            max_turbines: 100,
            samples_per_scenario: match kind {
                Kind::Standard => 1,
                Kind::Enhanced => 100,
            },
            ga: GaSettings {
                population: 100,
                generations: 50,
                crossover: 0.7,
                mutation: 0.5,
                ..GaSettings::default()
            },
            scenarios_per_file: match kind {
                Kind::Standard => 5000,
                Kind::Enhanced => 50,
            },
            turbine: Turbine::v80(),
            sampling: Sampling::Paper,
            ga_objective: None,
            wind: WindRanges::PAPER,
            styles: playgen_styles(),
            spacing: PLAYGEN_SPACING,
        }
    }

    pub fn validate(&self) -> Result<()> {
        limits::check_count("scenarios", self.scenarios, 1, limits::MAX_SCENARIOS)?;
        TurbineCount::Uniform(self.min_turbines, self.max_turbines).validate()?;
        self.ga.validate()?;
        // An enhanced scenario's samples are drawn from the configurations its GA evaluates:
        // the first generation, then all but the elite of each.
        let (p, g, e) = (self.ga.population, self.ga.generations, self.ga.elite);
        let most_samples = match self.kind {
            Kind::Standard => limits::MAX_SAMPLES_PER_SCENARIO,
            Kind::Enhanced => ((p + g * (p - e)) as u64).min(limits::MAX_SAMPLES_PER_SCENARIO),
        };
        limits::check_count(
            "samples_per_scenario",
            self.samples_per_scenario as u64,
            1,
            most_samples,
        )?;
        limits::check_count(
            "scenarios_per_file",
            self.scenarios_per_file,
            1,
            limits::MAX_SCENARIOS,
        )?;
        if self.kind == Kind::Standard && self.ga_objective.is_some() {
            return Err(Error::invalid(
                "ga_objective",
                "only the enhanced kind runs a GA",
            ));
        }
        if self.styles.is_empty() {
            return Err(Error::invalid("styles", "name at least one layout style"));
        }
        playgen::check_spacing(self.spacing, &Limits::default())?;
        self.turbine.validate()?;
        let [ws0, ws1] = self.wind.ws;
        let (cut_in, cut_out) = self.turbine.speed_range();
        if !(cut_in <= ws0 && ws0 < ws1 && ws1 <= cut_out) {
            return Err(Error::invalid(
                "wind.ws",
                format!("[{ws0}, {ws1}] must be LO < HI within the power curve's {cut_in}–{cut_out} m/s"),
            ));
        }
        let [ti0, ti1] = self.wind.ti;
        if !(0.0 < ti0 && ti0 < ti1 && ti1 <= 1.0) {
            return Err(Error::invalid(
                "wind.ti",
                format!("[{ti0}, {ti1}] must be LO < HI within (0, 1]"),
            ));
        }
        Ok(())
    }

    /// The wake model that labels every sample.
    pub fn wake_model(&self) -> WakeModel {
        WakeModel::new(self.turbine.clone(), self.variant, self.rotor_average)
    }

    /// This shard's part files and the scenarios in them.
    pub fn shard_share(&self, shard: Shard) -> (u64, u64) {
        let mine = (shard.index..self.n_files()).step_by(shard.count as usize);
        let scenarios = mine
            .clone()
            .map(|f| {
                self.scenarios_per_file
                    .min(self.scenarios - f * self.scenarios_per_file)
            })
            .sum();
        (mine.count() as u64, scenarios)
    }

    pub fn n_files(&self) -> u64 {
        self.scenarios.div_ceil(self.scenarios_per_file)
    }

    fn file_scenarios(&self, file: u64) -> std::ops::Range<u64> {
        file_range(self.scenarios, self.scenarios_per_file, file)
    }
}

/// Which part of the files a run writes: `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let (i, n) = s.split_once('/').ok_or("expected I/N, e.g. 0/4")?;
        let index: u64 = i
            .trim()
            .parse()
            .map_err(|_| format!("bad shard index {i:?}"))?;
        let count: u64 = n
            .trim()
            .parse()
            .map_err(|_| format!("bad shard count {n:?}"))?;
        if count == 0 || index >= count {
            return Err(format!("shard {index}/{count}: need 0 <= I < N"));
        }
        Ok(Shard { index, count })
    }
}

/// Split of every scenario id: 80/10/10 of a seeded permutation.
pub fn splits(spec: &Spec) -> Vec<u8> {
    let n = spec.scenarios as usize;
    let mut perm: Vec<usize> = (0..n).collect();
    perm.shuffle(&mut ChaCha8Rng::seed_from_u64(
        spec.seed ^ 0x5917_5917_5917_5917,
    ));
    let (train, val) = (n * 8 / 10, n * 9 / 10);
    let mut split = vec![0u8; n];
    for (pos, &id) in perm.iter().enumerate() {
        split[id] = if pos < train {
            0
        } else if pos < val {
            1
        } else {
            2
        };
    }
    split
}

/// One simulated configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub scenario: u64,
    pub style: Style,
    pub wind: WindCondition,
    pub xy: Vec<[f64; 2]>,
    pub yaw: Vec<f64>,
    pub power: Vec<f64>,
    pub ws_eff: Vec<f64>,
    pub farm_power: f64,
}

/// Simulates one scenario: a random style, farm and wind, then its yaw configurations.
/// `ga_model` is the enhanced kind's GA objective when not `model` (see [`Spec::ga_objective`]).
pub fn scenario(
    spec: &Spec,
    model: &WakeModel,
    ga_model: Option<&dyn FarmModel>,
    id: u64,
) -> Result<Vec<Sample>> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    rng.set_stream(id);
    let style = spec.styles[rng.gen_range(0..spec.styles.len())];
    let count = TurbineCount::Uniform(spec.min_turbines, spec.max_turbines);
    let xy = playgen::generate(
        &mut rng,
        style,
        count,
        spec.turbine.diameter,
        spec.spacing,
        &Limits::default(),
    )
    .map_err(|e| e.within(format!("scenario {id}")))?;
    let [ws0, ws1] = spec.wind.ws;
    let [ti0, ti1] = spec.wind.ti;
    let mut wind = WindCondition::new(
        rng.gen_range(ws0..ws1),
        rng.gen_range(0.0..360.0),
        rng.gen_range(ti0..ti1),
    );
    let neighbours = spec.sampling.row_neighbours();
    let deep = neighbours > 0;
    if deep && rng.gen_bool(0.5) {
        wind.wd = along_a_row(&xy, neighbours, &mut rng);
    }
    let n = xy.len();
    let flow = model.prepare(&xy, wind)?;
    let yaw: Vec<f64> = match spec.kind {
        Kind::Standard => (0..spec.samples_per_scenario)
            .flat_map(|_| {
                let spread = match deep {
                    false => 30.0,
                    true if rng.gen_bool(0.25) => 0.0,
                    true => 30.0 * (1.0 - rng.gen::<f64>()),
                };
                (0..n)
                    .map(|_| {
                        if spread > 0.0 {
                            rng.gen_range(-spread..spread)
                        } else {
                            0.0
                        }
                    })
                    .collect::<Vec<_>>()
            })
            .collect(),
        Kind::Enhanced => {
            let all = vec![true; n];
            let ga_flow = ga_model.map(|m| m.prepare(&xy, wind)).transpose()?;
            let problem = Problem {
                objective: ga_flow.as_deref().unwrap_or(&flow),
                xy: &xy,
                wd: wind.wd,
                rotor_diameter: spec.turbine.diameter,
                bounds: (-30.0, 30.0),
                free: Some(&all),
            };
            let ga = Optimiser::Ga(GaSettings {
                seed: rng.gen(),
                ..spec.ga.clone()
            });
            let run = ga.run(&problem, Budget::default(), None, true)?;
            // The first record is the zero-yaw baseline, not a GA individual.
            let pool = &run.evaluated[1..];
            let k = spec.samples_per_scenario.min(pool.len());
            let mut picks = index::sample(&mut rng, pool.len(), k).into_vec();
            picks.sort_unstable();
            picks
                .iter()
                .flat_map(|&i| pool[i].yaw.iter().copied())
                .collect()
        }
    };
    let r = flow.evaluate_batch(&yaw)?;
    Ok((0..yaw.len() / n)
        .map(|s| {
            let span = s * n..(s + 1) * n;
            Sample {
                scenario: id,
                style,
                wind,
                xy: xy.clone(),
                yaw: yaw[span.clone()].to_vec(),
                power: r.power[span.clone()].to_vec(),
                ws_eff: r.ws_eff[span].to_vec(),
                farm_power: r.farm_power[s],
            }
        })
        .collect())
}

/// A wind direction [deg] blowing onto a random turbine from one of its `neighbours` nearest
/// (drawn uniformly), ±3°.
fn along_a_row(xy: &[[f64; 2]], neighbours: usize, rng: &mut ChaCha8Rng) -> f64 {
    let a = xy[rng.gen_range(0..xy.len())];
    let dist = |p: &[f64; 2]| (p[0] - a[0]).hypot(p[1] - a[1]);
    let mut others: Vec<_> = xy.iter().filter(|p| dist(p) > 0.0).collect();
    assert!(!others.is_empty(), "a farm has at least two turbines");
    // Stable, so that ties keep the layout's order (and DeepWakes its datasets).
    others.sort_by(|p, q| dist(p).total_cmp(&dist(q)));
    let k = match neighbours.min(others.len()) {
        1 => 0,
        n => rng.gen_range(0..n),
    };
    let b = others[k];
    // The wind comes from b: its bearing seen from a, clockwise from north.
    let bearing = (b[0] - a[0]).atan2(b[1] - a[1]).to_degrees();
    (bearing + rng.gen_range(-3.0..3.0)).rem_euclid(360.0)
}

/// What made a dataset: a simulation's spec, or a farm's operation.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Source {
    Simulated(Spec),
    Operation(operation::OperationSpec),
}

impl Source {
    pub fn validate(&self) -> Result<()> {
        match self {
            Source::Simulated(s) => s.validate(),
            Source::Operation(o) => o.validate(),
        }
    }

    /// The turbine of every farm in the dataset.
    pub fn turbine(&self) -> &Turbine {
        match self {
            Source::Simulated(s) => &s.turbine,
            Source::Operation(o) => &o.turbine,
        }
    }

    /// The simulation's spec, if a simulation made it.
    pub fn simulated(&self) -> Option<&Spec> {
        match self {
            Source::Simulated(s) => Some(s),
            Source::Operation(_) => None,
        }
    }

    fn scenarios(&self) -> u64 {
        match self {
            Source::Simulated(s) => s.scenarios,
            Source::Operation(o) => o.blocks,
        }
    }

    fn scenarios_per_file(&self) -> u64 {
        match self {
            Source::Simulated(s) => s.scenarios_per_file,
            Source::Operation(_) => operation::BLOCKS_PER_FILE,
        }
    }

    fn n_files(&self) -> u64 {
        self.scenarios().div_ceil(self.scenarios_per_file())
    }

    fn file_scenarios(&self, file: u64) -> std::ops::Range<u64> {
        file_range(self.scenarios(), self.scenarios_per_file(), file)
    }

    /// The split of every scenario id.
    fn splits(&self) -> Vec<u8> {
        match self {
            Source::Simulated(s) => splits(s),
            Source::Operation(o) => (0..o.blocks).map(operation::block_split).collect(),
        }
    }

    /// The metadata every part file carries.
    fn part_metadata(&self) -> serde_json::Value {
        let mut meta = serde_json::json!({
            "format": FORMAT, "format_version": FORMAT_VERSION,
            "styles": Style::ALL.iter().map(|s| s.as_str()).collect::<Vec<_>>(), "splits": SPLITS,
        });
        let extra = match self {
            Source::Simulated(s) => serde_json::json!({
                "variant": s.variant, "rotor_average": s.rotor_average, "kind": s.kind,
            }),
            Source::Operation(o) => serde_json::json!({ "source": o.source }),
        };
        if let (Some(m), serde_json::Value::Object(e)) = (meta.as_object_mut(), extra) {
            m.extend(e);
        }
        meta
    }
}

/// The scenarios of part `file` when each holds `per` of `scenarios`.
fn file_range(scenarios: u64, per: u64, file: u64) -> std::ops::Range<u64> {
    file * per..((file + 1) * per).min(scenarios)
}

/// One part file as listed in the manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileEntry {
    pub name: String,
    pub first_scenario: u64,
    pub scenarios: u64,
    pub samples: u64,
    pub turbine_rows: u64,
    /// Samples per split (train, validation, test).
    pub split_samples: [u64; 3],
    pub sha256: String,
}

/// `manifest.json`, its spec a simulation's ([`Spec`]), an operation's, or either
/// ([`Source`], as [`Manifest`] holds it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestOf<S> {
    pub format: String,
    pub format_version: u32,
    pub spec: S,
    pub git_revision: String,
    /// Whether every part of the spec is present.
    pub complete: bool,
    pub totals: Totals,
    pub files: Vec<FileEntry>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Totals {
    pub scenarios: u64,
    pub samples: u64,
    pub turbine_rows: u64,
    pub split_samples: BTreeMap<String, u64>,
}

pub type Manifest = ManifestOf<Source>;

impl<S> ManifestOf<S> {
    fn with_spec<T>(self, f: impl FnOnce(S) -> T) -> ManifestOf<T> {
        ManifestOf {
            format: self.format,
            format_version: self.format_version,
            spec: f(self.spec),
            git_revision: self.git_revision,
            complete: self.complete,
            totals: self.totals,
            files: self.files,
        }
    }
}

impl Manifest {
    fn new(spec: Source, mut files: Vec<FileEntry>) -> Self {
        files.sort_by_key(|f| f.first_scenario);
        let mut totals = Totals::default();
        for f in &files {
            totals.scenarios += f.scenarios;
            totals.samples += f.samples;
            totals.turbine_rows += f.turbine_rows;
            for (name, n) in SPLITS.iter().zip(f.split_samples) {
                *totals.split_samples.entry((*name).into()).or_default() += n;
            }
        }
        Manifest {
            format: FORMAT.into(),
            format_version: FORMAT_VERSION,
            complete: files.len() as u64 == spec.n_files(),
            spec,
            git_revision: env!("WAKESTEER_GIT_REV").into(),
            totals,
            files,
        }
    }

    pub fn load(dir: &Path) -> Result<Self> {
        let path = dir.join("manifest.json");
        // Which spec it holds, then the whole file as that one, so that an error names the
        // field and quotes its line.
        #[derive(Deserialize)]
        struct Probe {
            spec: ProbeSpec,
        }
        #[derive(Deserialize)]
        struct ProbeSpec {
            source: Option<serde::de::IgnoredAny>,
        }
        let probe: Probe = crate::error::read_json(&path)?;
        let m = match probe.spec.source {
            Some(_) => crate::error::read_json::<ManifestOf<operation::OperationSpec>>(&path)?
                .with_spec(Source::Operation),
            None => {
                crate::error::read_json::<ManifestOf<Spec>>(&path)?.with_spec(Source::Simulated)
            }
        };
        if m.format != FORMAT || m.format_version != FORMAT_VERSION {
            return Err(Error::Parse {
                path,
                reason: format!(
                    "format {} version {}; this build reads {FORMAT} version {FORMAT_VERSION}",
                    m.format, m.format_version
                ),
            });
        }
        Ok(m)
    }

    fn save(&self, dir: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).expect("manifest serialises") + "\n";
        write_file(&dir.join("manifest.json"), text.as_bytes())
    }
}

fn part_name(file: u64) -> String {
    format!("part-{file:05}.safetensors")
}

pub(crate) fn sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Serialises samples into one part file's bytes, and its manifest entry.
fn encode(
    spec: &Source,
    file: u64,
    samples: &[Sample],
    split: &[u8],
) -> Result<(Vec<u8>, FileEntry)> {
    fn bytes_f64(v: impl Iterator<Item = f64>) -> Vec<u8> {
        v.flat_map(f64::to_le_bytes).collect()
    }
    fn bytes_i64(v: impl Iterator<Item = i64>) -> Vec<u8> {
        v.flat_map(i64::to_le_bytes).collect()
    }
    let rows: usize = samples.iter().map(|s| s.xy.len()).sum();
    let mut offsets = vec![0i64];
    for s in samples {
        offsets.push(offsets.last().expect("non-empty") + s.xy.len() as i64);
    }
    let per_turbine = |f: &dyn Fn(&Sample) -> Vec<f64>| bytes_f64(samples.iter().flat_map(f));
    let per_sample = |f: &dyn Fn(&Sample) -> f64| bytes_f64(samples.iter().map(f));
    let sample_split: Vec<u8> = samples.iter().map(|s| split[s.scenario as usize]).collect();
    let tensors: Vec<(&str, Dtype, Vec<u8>, usize)> = vec![
        (
            "offsets",
            Dtype::I64,
            bytes_i64(offsets.iter().copied()),
            samples.len() + 1,
        ),
        (
            "x",
            Dtype::F64,
            per_turbine(&|s| s.xy.iter().map(|p| p[0]).collect()),
            rows,
        ),
        (
            "y",
            Dtype::F64,
            per_turbine(&|s| s.xy.iter().map(|p| p[1]).collect()),
            rows,
        ),
        ("yaw", Dtype::F64, per_turbine(&|s| s.yaw.clone()), rows),
        ("power", Dtype::F64, per_turbine(&|s| s.power.clone()), rows),
        (
            "ws_eff",
            Dtype::F64,
            per_turbine(&|s| s.ws_eff.clone()),
            rows,
        ),
        ("ws", Dtype::F64, per_sample(&|s| s.wind.ws), samples.len()),
        ("wd", Dtype::F64, per_sample(&|s| s.wind.wd), samples.len()),
        ("ti", Dtype::F64, per_sample(&|s| s.wind.ti), samples.len()),
        (
            "farm_power",
            Dtype::F64,
            per_sample(&|s| s.farm_power),
            samples.len(),
        ),
        (
            "scenario",
            Dtype::I64,
            bytes_i64(samples.iter().map(|s| s.scenario as i64)),
            samples.len(),
        ),
        (
            "style",
            Dtype::U8,
            samples.iter().map(|s| s.style.code()).collect(),
            samples.len(),
        ),
        ("split", Dtype::U8, sample_split.clone(), samples.len()),
    ];
    let views = tensors
        .iter()
        .map(|(name, dtype, data, len)| {
            TensorView::new(*dtype, vec![*len], data)
                .map(|v| (*name, v))
                .map_err(|e| Error::invalid(*name, format!("{e:?}")))
        })
        .collect::<Result<Vec<_>>>()?;
    // One metadata key only: safetensors keeps metadata in a HashMap, whose order would
    // otherwise make the header (and the checksum) vary between runs.
    let meta = spec.part_metadata();
    let metadata = Some(
        [("wakesteer".to_string(), meta.to_string())]
            .into_iter()
            .collect(),
    );
    let bytes = safetensors::serialize(views, &metadata)
        .map_err(|e| Error::invalid("safetensors", format!("{e:?}")))?;
    let mut split_samples = [0u64; 3];
    for s in sample_split {
        split_samples[s as usize] += 1;
    }
    let range = spec.file_scenarios(file);
    let entry = FileEntry {
        name: part_name(file),
        first_scenario: range.start,
        scenarios: range.end - range.start,
        samples: samples.len() as u64,
        turbine_rows: rows as u64,
        split_samples,
        sha256: sha256(&bytes),
    };
    Ok((bytes, entry))
}

/// What a generation run reports.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    pub manifest: Manifest,
    pub seconds: f64,
    pub scenarios: u64,
}

/// Generates this shard's part files into `dir` and writes the manifest. `progress` is
/// called with the number of scenarios finished so far.
pub fn generate(
    spec: &Spec,
    shard: Shard,
    dir: &Path,
    ga_model: Option<&dyn FarmModel>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<RunReport> {
    spec.validate()?;
    if spec.ga_objective.is_some() != ga_model.is_some() {
        return Err(Error::invalid(
            "ga_objective",
            "give the GA's model exactly when the spec names one",
        ));
    }
    if let Some(m) = ga_model.filter(|m| m.rotor_diameter() != spec.turbine.diameter) {
        return Err(Error::invalid(
            "ga_objective",
            format!(
                "the {} describes a {} m rotor, the dataset's turbine has {} m",
                m.name(),
                m.rotor_diameter(),
                spec.turbine.diameter
            ),
        ));
    }
    let staged = StagedDir::new(dir)?;
    let model = spec.wake_model();
    let split = splits(spec);
    let source = Source::Simulated(spec.clone());
    let start = Instant::now();
    let done = std::sync::atomic::AtomicU64::new(0);
    let mut entries = Vec::new();
    let mut scenarios = 0;
    for file in (shard.index..spec.n_files()).step_by(shard.count as usize) {
        let range = spec.file_scenarios(file);
        let samples: Vec<Sample> = range
            .clone()
            .into_par_iter()
            .map(|id| {
                let s = scenario(spec, &model, ga_model, id);
                progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                s
            })
            .collect::<Result<Vec<_>>>()?
            .into_iter()
            .flatten()
            .collect();
        let (bytes, entry) = encode(&source, file, &samples, &split)?;
        write_file(&staged.path().join(&entry.name), &bytes)?;
        scenarios += range.end - range.start;
        entries.push(entry);
    }
    let manifest = Manifest::new(source, entries);
    manifest.save(staged.path())?;
    staged.commit()?;
    Ok(RunReport {
        manifest,
        seconds: start.elapsed().as_secs_f64(),
        scenarios,
    })
}

/// Combines shard directories into `out`: copies their parts (checking checksums) and
/// writes the manifest an unsharded run would have written.
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<Manifest> {
    let mut spec: Option<Source> = None;
    let mut entries: BTreeMap<String, FileEntry> = BTreeMap::new();
    let staged = StagedDir::new(out)?;
    for dir in inputs {
        let m = Manifest::load(dir)?;
        match &spec {
            None => spec = Some(m.spec.clone()),
            Some(s) if *s != m.spec => {
                return Err(Error::invalid(
                    format!("{}", dir.display()),
                    "was generated with different arguments than the other inputs",
                ))
            }
            Some(_) => {}
        }
        // Each part is checked whole (checksum, shapes, finite values) as it is copied.
        verify_each(dir, &mut |part| {
            let (entry, bytes) = (part.entry, part.bytes);
            if let Some(prev) = entries.get(&entry.name) {
                if prev.sha256 != entry.sha256 {
                    return Err(Error::invalid(
                        &entry.name,
                        "appears twice with different contents",
                    ));
                }
                return Ok(());
            }
            write_file(&staged.path().join(&entry.name), bytes)?;
            entries.insert(entry.name.clone(), entry.clone());
            Ok(())
        })?;
    }
    let spec = spec.ok_or_else(|| Error::invalid("inputs", "no dataset directory given"))?;
    let manifest = Manifest::new(spec, entries.into_values().collect());
    manifest.save(staged.path())?;
    staged.commit()?;
    Ok(manifest)
}

/// Removes the dataset in a folder, if it holds one (for `--force`): its manifest, the part
/// files it lists, then the folder if nothing else is left in it. Anything else stays.
pub fn remove(dir: &Path) -> Result<()> {
    if !dir.join("manifest.json").exists() {
        return Ok(());
    }
    let manifest = Manifest::load(dir)?;
    for entry in &manifest.files {
        let path = dir.join(&entry.name);
        if path.exists() {
            std::fs::remove_file(&path).map_err(Error::io(&path))?;
        }
    }
    let path = dir.join("manifest.json");
    std::fs::remove_file(&path).map_err(Error::io(&path))?;
    // Left in place when the user kept other files there.
    let _ = std::fs::remove_dir(dir);
    Ok(())
}

fn read_part(dir: &Path, entry: &FileEntry) -> Result<Vec<u8>> {
    let path = dir.join(&entry.name);
    let bytes = crate::error::read_bytes(&path)?;
    if sha256(&bytes) != entry.sha256 {
        return Err(Error::Parse {
            path,
            reason: "checksum does not match the manifest (corrupt or replaced file)".into(),
        });
    }
    Ok(bytes)
}

fn parse_part<'a>(path: &Path, bytes: &'a [u8]) -> Result<SafeTensors<'a>> {
    SafeTensors::deserialize(bytes).map_err(|e| Error::Parse {
        path: path.to_owned(),
        reason: format!("not a safetensors file: {e:?}"),
    })
}

/// A tensor of a part, checked for dtype and length.
fn tensor<'a>(
    st: &'a SafeTensors<'a>,
    path: &Path,
    name: &str,
    dtype: Dtype,
    len: usize,
) -> Result<&'a [u8]> {
    let bad = |reason: String| Error::Parse {
        path: path.to_owned(),
        reason: format!("tensor {name}: {reason}"),
    };
    let t = st.tensor(name).map_err(|_| bad("missing".into()))?;
    if t.dtype() != dtype || t.shape() != [len] {
        return Err(bad(format!(
            "{:?} {:?}, expected {dtype:?} [{len}]",
            t.dtype(),
            t.shape()
        )));
    }
    // Data views from a file are not aligned for casting: copy through from_le_bytes.
    Ok(t.data())
}

fn as_i64(bytes: &[u8]) -> Vec<i64> {
    bytes
        .chunks_exact(8)
        .map(|c| i64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect()
}

/// Checks a dataset: checksums, shapes and counts against the manifest, every scenario in
/// its file's range, and the split of every sample. Returns the manifest.
pub fn verify(dir: &Path) -> Result<Manifest> {
    verify_each(dir, &mut |_| Ok(()))
}

/// One part file that [`verify_each`] has checked.
struct Part<'a> {
    entry: &'a FileEntry,
    path: &'a Path,
    tensors: &'a SafeTensors<'a>,
    bytes: &'a [u8],
}

/// [`verify`], handing each checked part to `visit`, so that a reader reads and hashes every
/// file once.
fn verify_each(dir: &Path, visit: &mut dyn FnMut(&Part) -> Result<()>) -> Result<Manifest> {
    let m = Manifest::load(dir)?;
    m.spec.validate()?;
    let split = m.spec.splits();
    let rebuilt = Manifest::new(m.spec.clone(), m.files.clone());
    if rebuilt.totals != m.totals || rebuilt.complete != m.complete {
        return Err(Error::invalid(
            "manifest",
            "totals do not add up over its files",
        ));
    }
    for entry in &m.files {
        let path = dir.join(&entry.name);
        let bytes = read_part(dir, entry)?;
        let st = parse_part(&path, &bytes)?;
        let (s, t) = (entry.samples as usize, entry.turbine_rows as usize);
        let offsets = as_i64(tensor(&st, &path, "offsets", Dtype::I64, s + 1)?);
        if offsets[0] != 0 || offsets[s] as usize != t || offsets.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::Parse {
                path,
                reason: "offsets are not increasing from 0 to the turbine rows".into(),
            });
        }
        // Every value finite: a NaN label would train and score as if it were data.
        for name in ["x", "y", "yaw", "power", "ws_eff"] {
            let values = as_f64(tensor(&st, &path, name, Dtype::F64, t)?);
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                let k = offsets.partition_point(|&o| o as usize <= i) - 1;
                return Err(Error::Parse {
                    path,
                    reason: format!(
                        "{name} of sample {k} (its turbine {}) is {}, not finite",
                        i - offsets[k] as usize,
                        values[i]
                    ),
                });
            }
        }
        for name in ["ws", "wd", "ti", "farm_power"] {
            let values = as_f64(tensor(&st, &path, name, Dtype::F64, s)?);
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                return Err(Error::Parse {
                    path,
                    reason: format!("{name} of sample {k} is {}, not finite", values[k]),
                });
            }
        }
        let ids = as_i64(tensor(&st, &path, "scenario", Dtype::I64, s)?);
        let splits_here = tensor(&st, &path, "split", Dtype::U8, s)?;
        tensor(&st, &path, "style", Dtype::U8, s)?;
        let range = m
            .spec
            .file_scenarios(entry.first_scenario / m.spec.scenarios_per_file());
        let mut seen = std::collections::BTreeSet::new();
        for (id, sp) in ids.iter().zip(splits_here) {
            let id = *id as u64;
            if !range.contains(&id) {
                return Err(Error::Parse {
                    path,
                    reason: format!("scenario {id} outside the file's range {range:?}"),
                });
            }
            if split[id as usize] != *sp {
                return Err(Error::Parse {
                    path,
                    reason: format!(
                        "scenario {id} is in split {sp}, expected {}",
                        split[id as usize]
                    ),
                });
            }
            seen.insert(id);
        }
        if seen.len() as u64 != entry.scenarios {
            return Err(Error::Parse {
                path,
                reason: format!(
                    "{} scenarios present, the manifest says {}",
                    seen.len(),
                    entry.scenarios
                ),
            });
        }
        visit(&Part {
            entry,
            path: &path,
            tensors: &st,
            bytes: &bytes,
        })?;
    }
    Ok(m)
}

fn as_f64(bytes: &[u8]) -> Vec<f64> {
    bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect()
}

/// Reads the samples of one split (0 train, 1 validation, 2 test) from a dataset, after
/// [`verify`] has checked every file.
pub fn load_split(dir: &Path, split: u8) -> Result<Vec<Sample>> {
    let mut out = Vec::new();
    load_each(dir, &|s| s == split, &mut |_, sample| out.push(sample))?;
    Ok(out)
}

/// The train and test windows of operation datasets (with `all`, every window is a test
/// window too: a dataset held out whole), and the turbine they share; each dataset is read
/// and checked once.
pub fn load_train_test(dirs: &[PathBuf], all: bool) -> Result<TrainTest> {
    let mut turbine: Option<Turbine> = None;
    let (mut train, mut test) = (Vec::new(), Vec::new());
    for dir in dirs {
        let m = load_each(dir, &|s| s == 0 || s == 2 || all, &mut |split, sample| {
            if split == 2 || all {
                test.push(sample.clone());
            }
            if split == 0 {
                train.push(sample);
            }
        })
        .map_err(|e| e.within(format!("dataset {}", dir.display())))?;
        let t = m.spec.turbine();
        match &turbine {
            Some(first) if first != t => {
                return Err(Error::invalid(
                    "data",
                    format!(
                        "{} is of another turbine than the first dataset",
                        dir.display()
                    ),
                ))
            }
            _ => turbine = Some(t.clone()),
        }
    }
    let turbine = turbine.ok_or_else(|| Error::invalid("data", "no dataset given"))?;
    Ok(TrainTest {
        turbine,
        train,
        test,
    })
}

/// What [`load_train_test`] reads.
#[derive(Debug, Clone)]
pub struct TrainTest {
    pub turbine: Turbine,
    pub train: Vec<Sample>,
    pub test: Vec<Sample>,
}

/// [`verify`], handing each sample of the splits `keep` accepts, with its split, to `visit`.
fn load_each(
    dir: &Path,
    keep: &dyn Fn(u8) -> bool,
    visit: &mut dyn FnMut(u8, Sample),
) -> Result<Manifest> {
    verify_each(dir, &mut |part| {
        let Part {
            entry,
            path,
            tensors: st,
            ..
        } = *part;
        let (s, t) = (entry.samples as usize, entry.turbine_rows as usize);
        let offsets = as_i64(tensor(st, path, "offsets", Dtype::I64, s + 1)?);
        let rows =
            |name| -> Result<Vec<f64>> { Ok(as_f64(tensor(st, path, name, Dtype::F64, t)?)) };
        let per = |name| -> Result<Vec<f64>> { Ok(as_f64(tensor(st, path, name, Dtype::F64, s)?)) };
        let (x, y, yaw, power, ws_eff) = (
            rows("x")?,
            rows("y")?,
            rows("yaw")?,
            rows("power")?,
            rows("ws_eff")?,
        );
        let (ws, wd, ti, farm) = (per("ws")?, per("wd")?, per("ti")?, per("farm_power")?);
        let ids = as_i64(tensor(st, path, "scenario", Dtype::I64, s)?);
        let styles = tensor(st, path, "style", Dtype::U8, s)?;
        let splits_here = tensor(st, path, "split", Dtype::U8, s)?;
        for k in (0..s).filter(|&k| keep(splits_here[k])) {
            let span = offsets[k] as usize..offsets[k + 1] as usize;
            visit(
                splits_here[k],
                Sample {
                    scenario: ids[k] as u64,
                    style: *Style::ALL
                        .get(styles[k] as usize)
                        .ok_or_else(|| Error::Parse {
                            path: path.to_owned(),
                            reason: format!("sample {k}: style {} unknown", styles[k]),
                        })?,
                    wind: WindCondition::new(ws[k], wd[k], ti[k]),
                    xy: span.clone().map(|i| [x[i], y[i]]).collect(),
                    yaw: yaw[span.clone()].to_vec(),
                    power: power[span.clone()].to_vec(),
                    ws_eff: ws_eff[span].to_vec(),
                    farm_power: farm[k],
                },
            );
        }
        Ok(())
    })
}
