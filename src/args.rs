//! The `wakesteer` command line's arguments (clap), one struct per command, and their
//! conversion to the library's settings. The library's enums are the value types, so the
//! CLI has no copies of them.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use wakesteer::control::config::ObjectiveKind;
use wakesteer::dataset::{Kind, Spec, WindRanges};
use wakesteer::farm::playgen::{Limits, Style, PLAYGEN_SPACING};
use wakesteer::optimise::{
    AnytimeSettings, GaSettings, GeometricSettings, Optimiser, SerialRefineSettings,
};
use wakesteer::surrogate::evaluate::YawQualitySettings;
use wakesteer::surrogate::train::TrainSettings;
use wakesteer::surrogate::DeviceKind;
use wakesteer::wake::Turbulence;
use wakesteer::{RotorAverage, Variant};

/// The default log filter. rustdds warns on every send to a peer that is still being
/// discovered, and on loopback it cannot leave the multicast groups it never joined; hence
/// its own levels.
pub const DEFAULT_LOG: &str =
    "warn,wakesteer=info,rustdds=error,rustdds::network::udp_listener=off,ros2_client::distributions=error";

/// The closed-loop commands print their summary and nothing else unless something is wrong.
/// With DDS Security, rustdds logs an error for each message to a matched peer whose crypto
/// tokens have not arrived yet (a race of the handshake, a dozen at the start); the summary
/// counts what really fails (overruns, fallbacks, invalid messages).
pub const QUIET_LOG: &str =
    "warn,rustdds=error,rustdds::network::udp_listener=off,ros2_client::distributions=error,\
     rustdds::security::security_plugins=off,rustdds::rtps::writer=off,rustdds::rtps::reader=off";

impl Command {
    /// The log filter when none is given.
    pub fn default_log(&self) -> &'static str {
        match self {
            Command::Demo(_) | Command::Simulate(_) => QUIET_LOG,
            _ => DEFAULT_LOG,
        }
    }
}

// Every command with numeric options allows negative numbers: `--ws -8` is a (bad) wind
// speed to refuse by name, not an unknown flag `-8`.
#[derive(Parser)]
#[command(
    name = "wakesteer",
    version,
    about = "Wind-farm wake steering: simulate, optimise, control"
)]
pub struct Cli {
    /// Log filter (tracing's env-filter syntax), e.g. `debug` or `wakesteer=trace`; else
    /// `RUST_LOG`; else wakesteer's INFO lines and its dependencies' warnings (see
    /// [`DEFAULT_LOG`]), warnings only for `demo` and `simulate`.
    #[arg(long, global = true, env = "WAKESTEER_LOG")]
    pub log: Option<String>,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Farm power for flow cases in PyWake's golden-case JSON schema, or for a built-in
    /// Horns Rev 1 example when no cases are given.
    FarmPower(FarmPowerArgs),
    /// Optimise yaw for one wind condition and print the result.
    Optimise(OptimiseArgs),
    /// Annual energy production over a site's wind rose, per sector and in total.
    Aep(AepArgs),
    /// The best offsets for each direction × speed bin, for steering from a table.
    YawTable(YawTableArgs),
    /// Generate a random farm layout in one of PLayGen's styles, or a regular grid.
    Layout(LayoutArgs),
    /// Generate a training dataset (or one shard of it).
    Datagen(DatagenArgs),
    /// Check or combine datasets.
    #[command(subcommand)]
    Dataset(DatasetCommand),
    /// Run the control core on a recorded wind time series, offline, recording every input
    /// and decision to MCAP as the node would.
    DryRun(DryRunArgs),
    /// Start the ROS 2 controller node `wakesteer_controller` (until Ctrl-C).
    Run {
        #[arg(long, default_value = "config/controller.yaml")]
        config: PathBuf,
    },
    /// Start the simulated wind farm, the ROS 2 node `wakesteer_plant`, for its configured
    /// duration (or until Ctrl-C).
    Plant {
        #[arg(long, default_value = "config/plant.yaml")]
        config: PathBuf,
    },
    /// The closed loop on loopback DDS in lockstep sim time: the plant steered by the
    /// controller, then the same wind with steering off; energy, gain, yaw travel and a plot.
    /// With --seeds, many seeds offline, two controllers side by side.
    Demo(DemoArgs),
    /// The closed loop offline, in one process: the plant under the control core (the
    /// node's session driver), then the same wind with steering off.
    Simulate(SimulateArgs),
    /// Re-run the control core on recordings (files of one session, in order): check every
    /// decision and setpoint byte for byte and score the decisions with the wake simulator.
    /// Exits with status 3 when something was not reproduced.
    Replay(ReplayArgs),
    /// Train (or resume) the graph-transformer surrogate on wakesteer datasets.
    Train(TrainArgs),
    /// The paper's metrics of a trained surrogate: test-split accuracy, direction sweeps,
    /// attention maps (JSON and PNG).
    Evaluate(EvaluateArgs),
    /// Fit the wake model's expansion scale, yaw loss exponent and the wind direction's bias
    /// to operation datasets by least squares; write the calibrated objective.
    Calibrate(CalibrateArgs),
    /// How well an objective predicts the held-out (test) windows of operation datasets.
    Predict(PredictArgs),
    /// Make SROS2 keystores and enclaves for DDS Security (docs/ros.md).
    #[command(subcommand)]
    Keystore(KeystoreCommand),
}

#[derive(Subcommand)]
pub enum KeystoreCommand {
    /// Make a keystore in a new (or empty) folder: its CA, which issues identities and signs
    /// permissions, and the domain governance (everything encrypted, no unauthenticated
    /// participants).
    Create { dir: PathBuf },
    /// Make (or replace) an enclave in a keystore: its key, its identity and the permissions
    /// it is granted. wakesteer's own (/wakesteer/controller, /wakesteer/plant) are granted
    /// their node's default topics; any other enclave only the topics named.
    Enclave {
        dir: PathBuf,
        /// The enclave, e.g. /wakesteer/controller.
        name: String,
        /// A topic the enclave may publish (ROS 2 name; repeat for more). Replaces an own
        /// enclave's topics.
        #[arg(long)]
        publish: Vec<String>,
        /// A topic the enclave may subscribe to (repeat for more).
        #[arg(long)]
        subscribe: Vec<String>,
        /// A node in the enclave whose parameter services it may serve (repeat for more).
        #[arg(long)]
        node: Vec<String>,
    },
}

#[derive(Args)]
pub struct CalibrateArgs {
    /// Datasets (`dataset from-recordings` or `from-scada`): fitted on their train splits,
    /// scored on their test splits.
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    #[arg(long, value_enum, default_value = "niayifar")]
    pub variant: Variant,
    #[arg(long, value_enum, default_value = "gq4x4")]
    pub rotor_average: RotorAverage,
    /// The model's added turbulence: none, the engineering model's own, or crespo-hernandez.
    #[arg(long, value_enum, default_value = "none")]
    pub turbulence: Turbulence,
    /// The calibrated objective, an `objective:` section of controller.yaml (YAML).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write the fit and its scores as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

#[derive(Args)]
pub struct PredictArgs {
    /// Operation datasets; their test splits are scored.
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Score every window, not only the test split's (data held out whole, e.g. another
    /// campaign).
    #[arg(long)]
    pub all: bool,
    /// An `objective:` section as `calibrate` writes it (default: the uncalibrated wake
    /// model).
    #[arg(long)]
    pub objective: Option<PathBuf>,
    /// Also write the score as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct TrainArgs {
    /// Dataset directories (train and validation splits are used).
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Architecture: one of the presets (docs/surrogate.md): `residual` (the shipped
    /// model's), `residual-dense`, the paper's `paper-small` and `paper-final`, or the graph
    /// transformer's `cpu` family; ignored when resuming.
    #[arg(long, default_value = "residual")]
    pub preset: String,
    /// Total optimiser steps of the run (a resumed run continues to this).
    #[arg(long, default_value_t = TrainSettings::default().steps)]
    pub steps: u64,
    /// Farms per batch.
    #[arg(long, default_value_t = TrainSettings::default().batch)]
    pub batch: usize,
    /// Peak learning rate, reached after the warm-up; a cosine then takes it to 1e-5.
    #[arg(long, default_value_t = TrainSettings::default().lr)]
    pub lr: f64,
    /// Steps of the linear warm-up.
    #[arg(long, default_value_t = TrainSettings::default().warmup)]
    pub warmup: u64,
    /// Validate and checkpoint every this many steps.
    #[arg(long, default_value_t = TrainSettings::default().validate_every)]
    pub validate_every: u64,
    /// Adds this weight times the mean squared relative error of farm power to the
    /// per-turbine MSE (the accuracy metric is a farm sum); 0: MSE only.
    #[arg(long, default_value_t = TrainSettings::default().farm_weight)]
    pub farm_loss_weight: f64,
    #[arg(long, value_enum, default_value = "cpu")]
    pub device: DeviceKind,
    /// Seeds the initial weights, the validation subset and the batch order: on the CPU the
    /// same data, settings and seed give the same weights, to the bit.
    #[arg(long, default_value_t = TrainSettings::default().seed)]
    pub seed: u64,
    /// Start a new run from this model's weights and config (fine-tuning) instead of
    /// fresh ones; `--preset` is then ignored, unless `--grow`.
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// With `--init`: take `--preset`'s architecture, a superset of the model's (more pair
    /// inputs, a message path, deflected wake cones), starting from the model's outputs.
    #[arg(long, requires = "init")]
    pub grow: bool,
    /// A residual model's prior from a calibrated objective (`calibrate`'s file): its
    /// variant, rotor average, turbulence and tuning, direction bias included, so that the
    /// network learns what the calibration misses.
    #[arg(long, requires = "init")]
    pub prior: Option<PathBuf>,
    /// Model directory; an existing checkpoint there is resumed.
    #[arg(short, long)]
    pub output: PathBuf,
}

impl TrainArgs {
    pub fn settings(&self) -> TrainSettings {
        TrainSettings {
            steps: self.steps,
            batch: self.batch,
            lr: self.lr,
            warmup: self.warmup,
            validate_every: self.validate_every,
            farm_weight: self.farm_loss_weight,
            seed: self.seed,
            ..TrainSettings::default()
        }
    }
}

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct EvaluateArgs {
    #[arg(long, default_value = wakesteer::surrogate::Surrogate::DEFAULT_DIR)]
    pub model: PathBuf,
    /// Dataset directories (their test splits are used).
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Directory for the JSON report and the PNG figures.
    #[arg(long, default_value = "evaluation")]
    pub plots: PathBuf,
    #[arg(long, value_enum, default_value = "cpu")]
    pub device: DeviceKind,
    /// The yaw-quality GA's population and generations (the paper's 100 and 50).
    #[arg(long, default_value_t = YawQualitySettings::default().population)]
    pub yaw_population: usize,
    #[arg(long, default_value_t = YawQualitySettings::default().generations)]
    pub yaw_generations: usize,
    /// The yaw-quality GA's seeds; the report gives their mean and each one's ratio.
    #[arg(long, num_args = 1.., default_values_t = YawQualitySettings::default().seeds)]
    pub yaw_seeds: Vec<u64>,
}

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct ReplayArgs {
    #[arg(required = true)]
    pub recordings: Vec<PathBuf>,
    /// Write the report as JSON to this file (`-` or no value: standard output, no table).
    #[arg(long, num_args = 0..=1, default_missing_value = "-")]
    pub json: Option<PathBuf>,
    /// Farm power per decision (decided, zero yaw, upper bound) to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Evaluations of the strong optimiser behind the upper bound; 0 skips scoring.
    #[arg(long, default_value_t = 20_000)]
    pub bound_evaluations: u64,
}

/// What the closed-loop commands (`demo`, `simulate`) share.
#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct LoopArgs {
    /// Sim minutes to run (default: the plant configuration's duration; the demo's: 60).
    #[arg(long)]
    pub minutes: Option<f64>,
    #[arg(long, default_value = "config/controller.yaml")]
    pub config: PathBuf,
    #[arg(long, default_value = "config/plant.yaml")]
    pub plant_config: PathBuf,
    /// Replace the controller's `objective:` section with this file's (as `calibrate`
    /// writes it).
    #[arg(long)]
    pub objective: Option<PathBuf>,
    /// Steer with the plant's own truth (its variant, rotor average, turbulence, expansion
    /// scale and yaw loss exponent), reading the measured direction less the vane's bias:
    /// the oracle a learned model is measured against. Simulation only.
    #[arg(long, conflicts_with = "objective")]
    pub oracle: bool,
    /// The wind generator's direction fluctuation [deg] (default: the plant configuration's).
    #[arg(long)]
    pub direction_std: Option<f64>,
    /// The figure (default: demo.png, or seeds.png with --seeds, in the recording directory;
    /// `simulate` draws one only when asked).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Also write the summary as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

#[derive(Args)]
pub struct DemoArgs {
    #[command(flatten)]
    pub run: LoopArgs,
    /// At most this many sim seconds per wall second (lockstep holds it back while the
    /// controller decides).
    #[arg(long, default_value_t = 60.0)]
    pub speed: f64,
    /// Recording directory (default: the controller configuration's).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Evaluate these seeds of the plant's wind offline instead (`1..8`, `3,5` or `4`): the
    /// controller as configured and its twin (robust if it is deterministic, and the reverse).
    #[arg(long, value_parser = parse_seeds)]
    pub seeds: Option<Seeds>,
    /// Run both nodes with DDS Security, from a throw-away keystore (its CA and enclaves
    /// made for this run, removed after it).
    #[arg(long, conflicts_with = "seeds")]
    pub secure: bool,
}

/// The seeds `--seeds` names, in order.
#[derive(Debug, Clone)]
pub struct Seeds(pub Vec<u64>);

#[derive(Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub run: LoopArgs,
    /// The plant's seed (default: the plant configuration's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The campaign's seed for its draws (default: the controller configuration's
    /// `control.exploration.seed`; needs `kind: random` or `dither`).
    #[arg(long)]
    pub exploration_seed: Option<u64>,
    /// Record the controller's inputs and decisions to MCAP files here (default: none).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// `A..B` (inclusive), `A,B,C` or `A`: at most 1,000 seeds.
fn parse_seeds(text: &str) -> Result<Seeds, String> {
    let number = |t: &str| {
        t.trim()
            .parse::<u64>()
            .map_err(|e| format!("{t:?} is not a seed: {e}"))
    };
    let seeds: Vec<u64> = match text.split_once("..") {
        Some((a, b)) => {
            let (a, b) = (number(a)?, number(b)?);
            if a > b {
                return Err(format!("{text:?}: the range runs backwards"));
            }
            if b - a >= 1_000 {
                return Err(format!("{text:?}: more than 1000 seeds"));
            }
            (a..=b).collect()
        }
        None => text.split(',').map(number).collect::<Result<_, _>>()?,
    };
    if seeds.len() > 1_000 {
        return Err(format!("{} seeds: at most 1000", seeds.len()));
    }
    Ok(Seeds(seeds))
}

#[derive(Args)]
pub struct DryRunArgs {
    #[arg(long, default_value = "config/controller.yaml")]
    pub config: PathBuf,
    /// Wind time series, CSV with the columns t (s), speed (m/s), direction (deg), ti.
    #[arg(long)]
    pub wind: PathBuf,
    /// Turbine ids unavailable throughout.
    #[arg(long, value_delimiter = ',')]
    pub unavailable: Vec<String>,
    /// Recording directory (default: the configuration's).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct DatagenArgs {
    #[arg(long, value_enum)]
    pub kind: Kind,
    /// Number of scenarios (one layout and wind condition each).
    #[arg(long)]
    pub scenarios: u64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long, value_enum, default_value = "niayifar")]
    pub variant: Variant,
    #[arg(long, value_enum, default_value = "gq4x4")]
    pub rotor_average: RotorAverage,
    #[arg(long, default_value_t = 2)]
    pub min_turbines: usize,
    #[arg(long, default_value_t = 100)]
    pub max_turbines: usize,
    /// Standard: yaw vectors per scenario (1). Enhanced: GA configurations sampled (100).
    #[arg(long)]
    pub samples_per_scenario: Option<usize>,
    /// Enhanced: GA population and generations (100, 50).
    #[arg(long)]
    pub population: Option<usize>,
    #[arg(long)]
    pub generations: Option<usize>,
    /// Scenarios per part file (5000 standard, 50 enhanced).
    #[arg(long)]
    pub scenarios_per_file: Option<u64>,
    /// Write only part files I, I+N, ... (`I/N`), for a cluster's job array.
    #[arg(long, default_value = "0/1")]
    pub shard: wakesteer::dataset::Shard,
    /// Layout styles, drawn uniformly (PLayGen's four when absent).
    #[arg(long, value_enum, num_args = 1..)]
    pub styles: Vec<Style>,
    #[command(flatten)]
    pub spacing: SpacingArg,
    /// How wind directions and (standard) yaws are drawn: the paper's, or rich in deep wakes.
    #[arg(long, value_enum, default_value = "paper")]
    pub sampling: wakesteer::dataset::Sampling,
    /// Free-stream wind speeds [m/s] drawn uniformly from LO..HI (the paper's 8 15).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"], default_values_t = [8.0, 15.0])]
    pub ws_range: Vec<f64>,
    /// Turbulence intensities drawn uniformly from LO..HI (the paper's 0.05 0.15).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"], default_values_t = [0.05, 0.15])]
    pub ti_range: Vec<f64>,
    /// Enhanced: the model the GA optimises. With `surrogate`, the GA searches the
    /// surrogate's optima and the wake model labels them: data where the surrogate is wrong.
    #[arg(long, value_enum, default_value = "wake")]
    pub ga_backend: ObjectiveKind,
    /// Surrogate model directory (with `--ga-backend surrogate`).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Worker threads (default: all cores). The output does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    #[arg(short, long)]
    pub output: PathBuf,
    /// Replace the dataset already in `--output`.
    #[arg(long)]
    pub force: bool,
}

impl DatagenArgs {
    /// The dataset's spec: the kind's defaults with the options given.
    pub fn spec(&self) -> Spec {
        let mut spec = Spec::new(self.kind, self.scenarios, self.seed);
        spec.variant = self.variant;
        spec.rotor_average = self.rotor_average;
        spec.min_turbines = self.min_turbines;
        spec.max_turbines = self.max_turbines;
        spec.sampling = self.sampling;
        if !self.styles.is_empty() {
            spec.styles = self.styles.clone();
        }
        spec.spacing = self.spacing.get();
        spec.wind = WindRanges {
            ws: [self.ws_range[0], self.ws_range[1]],
            ti: [self.ti_range[0], self.ti_range[1]],
        };
        let s = &mut spec;
        s.samples_per_scenario = self.samples_per_scenario.unwrap_or(s.samples_per_scenario);
        s.ga.population = self.population.unwrap_or(s.ga.population);
        s.ga.generations = self.generations.unwrap_or(s.ga.generations);
        s.scenarios_per_file = self.scenarios_per_file.unwrap_or(s.scenarios_per_file);
        spec
    }
}

#[derive(Subcommand)]
pub enum DatasetCommand {
    /// Check checksums, shapes, counts and splits of a dataset directory.
    Verify { dir: PathBuf },
    /// Combine shard directories into one dataset.
    Merge {
        #[arg(short, long)]
        output: PathBuf,
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Replace the dataset already in `--output`.
        #[arg(long)]
        force: bool,
    },
    /// A dataset from the controller's recordings (MCAP files of its sessions on one farm):
    /// averaged windows of what it measured, dropped while drives move or turbines are down.
    #[command(allow_negative_numbers = true)]
    FromRecordings {
        #[arg(required = true)]
        recordings: Vec<PathBuf>,
        #[command(flatten)]
        windows: WindowArgs,
        #[arg(short, long)]
        output: PathBuf,
        /// Replace the dataset already in `--output`.
        #[arg(long)]
        force: bool,
    },
    /// A dataset from an operator's SCADA export: one row per turbine and time (usually
    /// 10-minute means), columns in docs/datasets.md; rows flagged down, curtailed or yawing
    /// drop their window.
    #[command(allow_negative_numbers = true)]
    FromScada {
        table: PathBuf,
        /// The farm's layout (YAML or CSV); its turbine ids are the table's.
        #[arg(long)]
        layout: PathBuf,
        /// Ambient turbulence intensity of every window, when the table has no `ti` column.
        #[arg(long)]
        ti: Option<f64>,
        #[command(flatten)]
        windows: WindowArgs,
        #[arg(short, long)]
        output: PathBuf,
        /// Replace the dataset already in `--output`.
        #[arg(long)]
        force: bool,
    },
}

/// How operation is cut into samples and splits.
#[derive(Args)]
pub struct WindowArgs {
    /// Length of an averaging window of a recording [s] (a SCADA table's rows are its own).
    #[arg(long, default_value_t = 60.0)]
    pub average_seconds: f64,
    /// Length of a time block [min]: blocks, not windows, are split into train, validation
    /// and test (8, 1, 1 of every 10).
    #[arg(long, default_value_t = 30.0)]
    pub block_minutes: f64,
    /// The yaw drives' rate [deg/s]: with the commanded offsets, it tells when drives move.
    #[arg(long, default_value_t = 0.3)]
    pub yaw_rate: f64,
    /// Drop a window unless the drives stood still from this long before it [s].
    #[arg(long, default_value_t = 30.0)]
    pub settle_seconds: f64,
    /// The layout's style, for reports by style.
    #[arg(long, value_enum, default_value = "grid")]
    pub style: Style,
}

impl WindowArgs {
    pub fn windowing(&self) -> wakesteer::dataset::operation::Windowing {
        wakesteer::dataset::operation::Windowing {
            average_seconds: self.average_seconds,
            block_seconds: self.block_minutes * 60.0,
            yaw_rate: self.yaw_rate,
            settle_seconds: self.settle_seconds,
            style: self.style,
        }
    }
}

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct LayoutArgs {
    /// Layout style; one of PLayGen's four, drawn at random, when absent.
    #[arg(long, value_enum)]
    pub style: Option<Style>,
    /// Number of turbines; drawn from --min-turbines..=--max-turbines when absent.
    #[arg(long)]
    pub turbines: Option<usize>,
    #[arg(long, default_value_t = 2)]
    pub min_turbines: usize,
    #[arg(long, default_value_t = 100)]
    pub max_turbines: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub spacing: SpacingArg,
    /// Largest distance between any two turbines [D]: the paper's filter for its training
    /// farms; a farm of several hundred turbines at 7 D spacing needs more.
    #[arg(long, default_value_t = Limits::default().max_extent)]
    pub max_extent: f64,
    /// Turbine type whose rotor diameter scales the spacings; the V80 when absent.
    #[arg(long)]
    pub turbine: Option<PathBuf>,
    /// Output layout file (YAML, the config/layouts format).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also draw the layout to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

#[derive(Args)]
pub struct SpacingArg {
    /// A layout's spacing [D], drawn uniformly from LO..HI (PLayGen's 2.5 7).
    #[arg(long = "spacing-range", num_args = 2, value_names = ["LO", "HI"], default_values_t = PLAYGEN_SPACING)]
    pub range: Vec<f64>,
}

impl SpacingArg {
    pub fn get(&self) -> [f64; 2] {
        [self.range[0], self.range[1]]
    }
}

#[derive(Args)]
pub struct FarmPowerArgs {
    /// Case file (docs/wake-model.md §0 schema); `-` reads stdin.
    #[arg(long)]
    pub cases: Option<PathBuf>,
    /// Cases as a CSV table on one layout, PyWake's time-series mode: columns ws, wd, ti,
    /// one per turbine id (its yaw) and optionally id; `-` reads stdin. Writes a CSV with
    /// each row's farm power.
    #[arg(long, conflicts_with = "cases", requires = "layout")]
    pub series: Option<PathBuf>,
    /// The layout of --series (with its turbine type).
    #[arg(long, requires = "series", conflicts_with = "turbine")]
    pub layout: Option<PathBuf>,
    /// The wake model of --series (a case file names each case's).
    #[arg(long, value_enum, default_value = "niayifar", requires = "series")]
    pub variant: Variant,
    #[arg(long, value_enum, default_value = "gq4x4", requires = "series")]
    pub rotor_average: RotorAverage,
    /// Added turbulence of --series (a case file names each case's).
    #[arg(long, value_enum, default_value = "none", requires = "series")]
    pub turbulence: Turbulence,
    /// Write each turbine's power, effective speed and thrust coefficient too, not only the
    /// farm power (with --series; a case file always has them).
    #[arg(long, requires = "series")]
    pub per_turbine: bool,
    /// Output file; stdout when absent.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Turbine type file; the built-in V80 when absent.
    #[arg(long)]
    pub turbine: Option<PathBuf>,
    #[arg(long, value_enum, default_value = "wake")]
    pub backend: ObjectiveKind,
    /// Surrogate model directory (with `--backend surrogate`).
    #[arg(long)]
    pub model: Option<PathBuf>,
}

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct AepArgs {
    /// Layout file (YAML or CSV).
    #[arg(long, default_value = "config/layouts/hornsrev1.yaml")]
    pub layout: PathBuf,
    /// Site file: a wind rose (YAML), or a wind time series (CSV: t,speed,direction,ti, each
    /// row an equal share of the year) (docs/aep.md).
    #[arg(long, default_value = "config/sites/hornsrev1.yaml")]
    pub site: PathBuf,
    /// Directions every this many degrees from 0, each standing for a bin as wide [default:
    /// 1, or a one-speed site's sector width].
    #[arg(long)]
    pub wd_step: Option<f64>,
    /// Free-stream speeds `A..B` [m/s], every 1 m/s [default: 3..25, or a one-speed site's
    /// speed].
    #[arg(long, value_parser = parse_speeds)]
    pub ws: Option<Speeds>,
    /// Ambient turbulence intensity of every case, instead of the site's.
    #[arg(long)]
    pub ti: Option<f64>,
    /// Under direction uncertainty: each case's power averaged over a true direction
    /// ~ N(the case's, σ²) [deg], headings held as the case's direction sets them.
    #[arg(long)]
    pub wd_std: Option<f64>,
    #[arg(long, value_enum, default_value = "niayifar")]
    pub variant: Variant,
    #[arg(long, value_enum, default_value = "gq4x4")]
    pub rotor_average: RotorAverage,
    /// Added turbulence in the wakes (crespo-hernandez: with niayifar).
    #[arg(long, value_enum, default_value = "none")]
    pub turbulence: Turbulence,
    /// Also the AEP steered by this yaw table (`wakesteer yaw-table`), and the uplift.
    #[arg(long)]
    pub yaw_table: Option<PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Draw each sector's AEP as a rose to this PNG (steered in red, with a table).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct YawTableArgs {
    /// Layout file (YAML or CSV).
    #[arg(long, default_value = "config/layouts/hornsrev1.yaml")]
    pub layout: PathBuf,
    /// Free-stream speeds `A..B` [m/s], every 1 m/s.
    #[arg(long, default_value = "4..12", value_parser = parse_speeds)]
    pub ws: Speeds,
    /// Directions every this many degrees from 0.
    #[arg(long, default_value_t = 1.0)]
    pub wd_step: f64,
    /// Ambient turbulence intensity of every bin [-].
    #[arg(long)]
    pub ti: f64,
    /// A robust table: maximise each bin's expected power over wd ~ N(bin, σ²) [deg].
    #[arg(long)]
    pub wd_std: Option<f64>,
    /// Farm-power evaluations per bin.
    #[arg(long, default_value_t = 2000)]
    pub evaluations: u64,
    /// Yaw bounds [deg].
    #[arg(long, default_value_t = -30.0)]
    pub yaw_min: f64,
    #[arg(long, default_value_t = 30.0)]
    pub yaw_max: f64,
    #[arg(long, value_enum, default_value = "niayifar")]
    pub variant: Variant,
    #[arg(long, value_enum, default_value = "gq4x4")]
    pub rotor_average: RotorAverage,
    /// Added turbulence in the wakes (crespo-hernandez: with niayifar).
    #[arg(long, value_enum, default_value = "none")]
    pub turbulence: Turbulence,
    /// Start each bin's search from this table's offsets at the same bin (e.g. a robust
    /// table from the deterministic one) instead of from the bin before it.
    #[arg(long)]
    pub seed: Option<PathBuf>,
    /// The table as JSON; its CSV goes beside it (the same name, `.csv`).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Draw each bin's predicted gain over direction × speed to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// The speeds `--ws` names, in order [m/s].
#[derive(Debug, Clone)]
pub struct Speeds(pub Vec<f64>);

/// `A..B` (inclusive, every 1 m/s from A) or `A`.
fn parse_speeds(text: &str) -> Result<Speeds, String> {
    let number = |t: &str| match t.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{t:?} is not a wind speed")),
    };
    let (a, b) = match text.split_once("..") {
        Some((a, b)) => (number(a)?, number(b)?),
        None => (number(text)?, number(text)?),
    };
    if a > b {
        return Err(format!("{text:?}: the range runs backwards"));
    }
    if b - a >= 1_000.0 {
        return Err(format!("{text:?}: more than 1000 speeds"));
    }
    // Whole steps from A, and B itself when the span is whole: no drift from adding 1s.
    let steps = (b - a + 1e-9).floor() as usize;
    Ok(Speeds((0..=steps).map(|i| a + i as f64).collect()))
}

#[derive(Clone, Copy, ValueEnum)]
pub enum OptimiserKind {
    /// The paper's genetic algorithm.
    Ga,
    /// FLORIS-style Serial-Refine.
    SerialRefine,
    /// Geometric yaw: no power model.
    Geometric,
    /// Seeded Serial-Refine rounds until the budget ends (the controller's default).
    Anytime,
}

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct OptimiseArgs {
    /// Layout file (YAML or CSV).
    #[arg(long, default_value = "config/layouts/hornsrev1.yaml")]
    pub layout: PathBuf,
    /// Free-stream wind speed [m/s].
    #[arg(long)]
    pub ws: f64,
    /// Wind direction, where the wind comes from [deg].
    #[arg(long)]
    pub wd: f64,
    /// Ambient turbulence intensity [-].
    #[arg(long)]
    pub ti: f64,
    #[arg(long, value_enum, default_value = "niayifar")]
    pub variant: Variant,
    #[arg(long, value_enum, default_value = "gq4x4")]
    pub rotor_average: RotorAverage,
    /// Added turbulence in the wakes (crespo-hernandez: with niayifar and the wake backend).
    #[arg(long, value_enum, default_value = "none")]
    pub turbulence: Turbulence,
    #[arg(long, value_enum, default_value = "wake")]
    pub backend: ObjectiveKind,
    /// Surrogate model directory (with `--backend surrogate`).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Skip the wake pairs whose deficit bounds at a turbine add up to at most this fraction
    /// of the free stream (large farms; docs/wake-model.md §9). Exact when absent.
    #[arg(long)]
    pub deficit_cutoff: Option<f64>,
    #[arg(long, value_enum, default_value = "ga")]
    pub optimiser: OptimiserKind,
    /// GA population.
    #[arg(long, default_value_t = 200)]
    pub population: usize,
    /// GA generations.
    #[arg(long, default_value_t = 500)]
    pub generations: usize,
    /// GA crossover probability.
    #[arg(long, default_value_t = 0.7)]
    pub crossover: f64,
    /// GA mutation probability.
    #[arg(long, default_value_t = 0.1)]
    pub mutation: f64,
    /// Serial-Refine points per pass.
    #[arg(long, value_delimiter = ',', default_value = "5,4")]
    pub passes: Vec<usize>,
    /// Stop after this many seconds (returns the best so far).
    #[arg(long)]
    pub budget_seconds: Option<f64>,
    /// Stop after this many farm-power evaluations.
    #[arg(long)]
    pub budget_evaluations: Option<u64>,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Yaw bounds [deg].
    #[arg(long, default_value_t = -30.0)]
    pub yaw_min: f64,
    #[arg(long, default_value_t = 30.0)]
    pub yaw_max: f64,
    /// Turbine ids to treat as unavailable (removed from the farm, commanded 0).
    #[arg(long, value_delimiter = ',')]
    pub unavailable: Vec<String>,
    /// Maximise the expected power over wd ~ N(--wd, σ²) with this σ [deg] (offsets held
    /// relative to --wd); farm_power and gain are then expected values, and each candidate
    /// costs one evaluation per direction.
    #[arg(long)]
    pub wd_std: Option<f64>,
    /// Largest angle between the directions of that expectation [deg].
    #[arg(long, default_value_t = wakesteer::objective::uncertainty::DEFAULT_SPACING)]
    pub wd_spacing: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Draw the farm with its yawed rotors and the convergence curve to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

impl OptimiseArgs {
    /// The optimiser chosen, with the options given.
    pub fn optimiser(&self) -> Optimiser {
        match self.optimiser {
            OptimiserKind::Ga => Optimiser::Ga(GaSettings {
                population: self.population,
                generations: self.generations,
                crossover: self.crossover,
                mutation: self.mutation,
                seed: self.seed,
                ..GaSettings::default()
            }),
            OptimiserKind::SerialRefine => Optimiser::SerialRefine(SerialRefineSettings {
                passes: self.passes.clone(),
            }),
            OptimiserKind::Geometric => Optimiser::Geometric(GeometricSettings::default()),
            OptimiserKind::Anytime => Optimiser::Anytime(AnytimeSettings::default()),
        }
    }
}
