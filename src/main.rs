//! The `wakesteer` command line: a thin layer over the library, errors reported with anyhow.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use rayon::prelude::*;

use wakesteer::cases::{CaseFile, CaseOutput};
use wakesteer::layout::playgen::{self, Limits, Style, TurbineCount, PLAYGEN_SPACING};
use wakesteer::layout::Layout;
use wakesteer::optimise::{
    optimise_farm, AnytimeSettings, Budget, GaSettings, GeometricSettings, Optimiser,
    SerialRefineSettings,
};
use wakesteer::surrogate::evaluate::YawQualitySettings;
use wakesteer::surrogate::train::TrainSettings;
use wakesteer::turbine::Turbine;
use wakesteer::{FarmModel, RotorAverage, Variant, WakeModel, WindCondition};

#[derive(Parser)]
#[command(
    name = "wakesteer",
    version,
    about = "Wind-farm wake steering: simulate, optimise, control"
)]
struct Cli {
    /// Log filter (tracing's env-filter syntax), e.g. `debug` or `wakesteer=trace`. rustdds
    /// warns on every send to a peer that is still being discovered, and on loopback it
    /// cannot leave the multicast groups it never joined; hence the default.
    #[arg(
        long,
        global = true,
        default_value = "info,rustdds=error,rustdds::network::udp_listener=off,ros2_client::distributions=error",
        env = "WAKESTEER_LOG"
    )]
    log: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Farm power for flow cases in PyWake's golden-case JSON schema, or for a built-in
    /// Horns Rev 1 example when no cases are given.
    FarmPower(FarmPowerArgs),
    /// Optimise yaw for one wind condition and print the result.
    Optimise(OptimiseArgs),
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
    /// The closed loop on loopback DDS in sim time: the plant steered by the controller,
    /// then the same wind with steering off; energy, gain and a plot.
    Demo(DemoArgs),
    /// Re-run the control core on recordings (files of one session, in order): check every
    /// decision and setpoint byte for byte and score the decisions with the wake simulator.
    /// Exits with status 3 when something was not reproduced.
    Replay(ReplayArgs),
    /// Train (or resume) the graph-transformer surrogate on wakesteer datasets.
    Train(TrainArgs),
    /// The paper's metrics of a trained surrogate: test-split accuracy, direction sweeps,
    /// attention maps (JSON and PNG).
    Evaluate(EvaluateArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum DeviceKind {
    Cpu,
    /// Needs a build with `--features cuda`.
    Cuda,
}

fn device(kind: DeviceKind) -> Result<candle_core::Device> {
    Ok(match kind {
        DeviceKind::Cpu => candle_core::Device::Cpu,
        DeviceKind::Cuda => candle_core::Device::new_cuda(0)
            .context("no CUDA device (is this a --features cuda build on a GPU machine?)")?,
    })
}

#[derive(Args)]
struct TrainArgs {
    /// Dataset directories (train and validation splits are used).
    #[arg(long, required = true, num_args = 1..)]
    data: Vec<PathBuf>,
    /// Architecture: paper-small, paper-final, cpu, cpu-deflected, cpu-prior, cpu-prior-ti,
    /// cpu-prior-rotor, cpu-prior-thrust or tiny (ignored when resuming).
    #[arg(long, default_value = "cpu")]
    preset: String,
    /// Total optimiser steps of the run (a resumed run continues to this).
    #[arg(long, default_value_t = TrainSettings::default().steps)]
    steps: u64,
    /// Farms per batch.
    #[arg(long, default_value_t = TrainSettings::default().batch)]
    batch: usize,
    /// Peak learning rate, reached after the warm-up; a cosine then takes it to 1e-5.
    #[arg(long, default_value_t = TrainSettings::default().lr)]
    lr: f64,
    /// Steps of the linear warm-up.
    #[arg(long, default_value_t = TrainSettings::default().warmup)]
    warmup: u64,
    /// Validate and checkpoint every this many steps.
    #[arg(long, default_value_t = TrainSettings::default().validate_every)]
    validate_every: u64,
    /// Adds this weight times the mean squared relative error of farm power to the
    /// per-turbine MSE (the accuracy metric is a farm sum); 0: MSE only.
    #[arg(long, default_value_t = TrainSettings::default().farm_weight)]
    farm_loss_weight: f64,
    #[arg(long, value_enum, default_value = "cpu")]
    device: DeviceKind,
    /// Seeds the initial weights, the validation subset and the batch order: on the CPU the
    /// same data, settings and seed give the same weights, to the bit.
    #[arg(long, default_value_t = TrainSettings::default().seed)]
    seed: u64,
    /// Start a new run from this model's weights and config (fine-tuning) instead of
    /// fresh ones; `--preset` is then ignored, unless `--grow`.
    #[arg(long)]
    init: Option<PathBuf>,
    /// With `--init`: take `--preset`'s architecture, a superset of the model's (more pair
    /// inputs, a message path, deflected wake cones), starting from the model's outputs.
    #[arg(long, requires = "init")]
    grow: bool,
    /// Model directory; an existing checkpoint there is resumed.
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Args)]
struct EvaluateArgs {
    #[arg(long, default_value = wakesteer::surrogate::Surrogate::DEFAULT_DIR)]
    model: PathBuf,
    /// Dataset directories (their test splits are used).
    #[arg(long, required = true, num_args = 1..)]
    data: Vec<PathBuf>,
    /// Directory for the JSON report and the PNG figures.
    #[arg(long, default_value = "evaluation")]
    plots: PathBuf,
    #[arg(long, value_enum, default_value = "cpu")]
    device: DeviceKind,
    /// The yaw-quality GA's population and generations (the paper's 100 and 50).
    #[arg(long, default_value_t = YawQualitySettings::default().population)]
    yaw_population: usize,
    #[arg(long, default_value_t = YawQualitySettings::default().generations)]
    yaw_generations: usize,
    /// The yaw-quality GA's seeds; the report gives their mean and each one's ratio.
    #[arg(long, num_args = 1.., default_values_t = YawQualitySettings::default().seeds)]
    yaw_seeds: Vec<u64>,
}

#[derive(Args)]
struct ReplayArgs {
    #[arg(required = true)]
    recordings: Vec<PathBuf>,
    /// Write the report as JSON to this file (`-` or no value: standard output, no table).
    #[arg(long, num_args = 0..=1, default_missing_value = "-")]
    json: Option<PathBuf>,
    /// Farm power per decision (decided, zero yaw, upper bound) to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Evaluations of the strong optimiser behind the upper bound; 0 skips scoring.
    #[arg(long, default_value_t = 20_000)]
    bound_evaluations: u64,
}

#[derive(Args)]
struct DemoArgs {
    /// Sim minutes to run.
    #[arg(long, default_value_t = 60.0)]
    minutes: f64,
    /// Sim seconds per wall second.
    #[arg(long, default_value_t = 60.0)]
    speed: f64,
    #[arg(long, default_value = "config/controller.yaml")]
    config: PathBuf,
    #[arg(long, default_value = "config/plant.yaml")]
    plant_config: PathBuf,
    /// Recording directory (default: the controller configuration's).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Farm power and yaw offsets over time (default: demo.png in the recording directory).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Also write the summary as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(Args)]
struct DryRunArgs {
    #[arg(long, default_value = "config/controller.yaml")]
    config: PathBuf,
    /// Wind time series, CSV with the columns t (s), speed (m/s), direction (deg), ti.
    #[arg(long)]
    wind: PathBuf,
    /// Turbine ids unavailable throughout.
    #[arg(long, value_delimiter = ',')]
    unavailable: Vec<String>,
    /// Recording directory (default: the configuration's).
    #[arg(short, long)]
    output: Option<PathBuf>,
}

#[derive(Args)]
struct DatagenArgs {
    #[arg(long, value_enum)]
    kind: DataKind,
    /// Number of scenarios (one layout and wind condition each).
    #[arg(long)]
    scenarios: u64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[arg(long, value_enum, default_value = "niayifar")]
    variant: Variant,
    #[arg(long, value_enum, default_value = "gq4x4")]
    rotor_average: RotorAverage,
    #[arg(long, default_value_t = 2)]
    min_turbines: usize,
    #[arg(long, default_value_t = 100)]
    max_turbines: usize,
    /// Standard: yaw vectors per scenario (1). Enhanced: GA configurations sampled (100).
    #[arg(long)]
    samples_per_scenario: Option<usize>,
    /// Enhanced: GA population and generations (100, 50).
    #[arg(long)]
    population: Option<usize>,
    #[arg(long)]
    generations: Option<usize>,
    /// Scenarios per part file (5000 standard, 50 enhanced).
    #[arg(long)]
    scenarios_per_file: Option<u64>,
    /// Write only part files I, I+N, ... (`I/N`), for a cluster's job array.
    #[arg(long, default_value = "0/1")]
    shard: wakesteer::dataset::Shard,
    /// Layout styles, drawn uniformly (PLayGen's four when absent).
    #[arg(long, value_enum, num_args = 1..)]
    styles: Vec<Style>,
    #[command(flatten)]
    spacing: SpacingArg,
    /// How wind directions and (standard) yaws are drawn: the paper's, or rich in deep wakes.
    #[arg(long, value_enum, default_value = "paper")]
    sampling: wakesteer::dataset::Sampling,
    /// Free-stream wind speeds [m/s] drawn uniformly from LO..HI (the paper's 8 15).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"], default_values_t = [8.0, 15.0])]
    ws_range: Vec<f64>,
    /// Turbulence intensities drawn uniformly from LO..HI (the paper's 0.05 0.15).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"], default_values_t = [0.05, 0.15])]
    ti_range: Vec<f64>,
    /// Enhanced: the model the GA optimises. With `surrogate`, the GA searches the
    /// surrogate's optima and the wake model labels them: data where the surrogate is wrong.
    #[arg(long, value_enum, default_value = "wake")]
    ga_backend: Backend,
    /// Surrogate model directory (with `--ga-backend surrogate`).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Worker threads (default: all cores). The output does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Clone, Copy, ValueEnum)]
enum DataKind {
    Standard,
    Enhanced,
}

#[derive(Subcommand)]
enum DatasetCommand {
    /// Check checksums, shapes, counts and splits of a dataset directory.
    Verify { dir: PathBuf },
    /// Combine shard directories into one dataset.
    Merge {
        #[arg(short, long)]
        output: PathBuf,
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
    },
}

#[derive(Args)]
struct LayoutArgs {
    /// Layout style; one of PLayGen's four, drawn at random, when absent.
    #[arg(long, value_enum)]
    style: Option<Style>,
    /// Number of turbines; drawn from --min-turbines..=--max-turbines when absent.
    #[arg(long)]
    turbines: Option<usize>,
    #[arg(long, default_value_t = 2)]
    min_turbines: usize,
    #[arg(long, default_value_t = 100)]
    max_turbines: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    spacing: SpacingArg,
    /// Turbine type whose rotor diameter scales the spacings; the V80 when absent.
    #[arg(long)]
    turbine: Option<PathBuf>,
    /// Output layout file (YAML, the config/layouts format).
    #[arg(short, long)]
    output: PathBuf,
    /// Also draw the layout to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
}

#[derive(Args)]
struct SpacingArg {
    /// A layout's spacing [D], drawn uniformly from LO..HI (PLayGen's 2.5 7).
    #[arg(long = "spacing-range", num_args = 2, value_names = ["LO", "HI"], default_values_t = PLAYGEN_SPACING)]
    range: Vec<f64>,
}

impl SpacingArg {
    fn get(&self) -> [f64; 2] {
        [self.range[0], self.range[1]]
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum Backend {
    /// The PyWake-exact wake simulator.
    Wake,
    /// The graph-transformer surrogate (`--model`, default the shipped one). It predicts
    /// power only: ws_eff and ct come out null, and the case's variant is the model's.
    Surrogate,
}

fn load_surrogate(model: &Option<PathBuf>) -> Result<wakesteer::surrogate::Surrogate> {
    let dir = model
        .clone()
        .unwrap_or_else(|| PathBuf::from(wakesteer::surrogate::Surrogate::DEFAULT_DIR));
    wakesteer::surrogate::Surrogate::load(&dir, &candle_core::Device::Cpu)
        .with_context(|| format!("loading the surrogate from {}", dir.display()))
}

#[derive(Args)]
struct FarmPowerArgs {
    /// Case file (WAKE_MODEL.md §0 schema); `-` reads stdin.
    #[arg(long)]
    cases: Option<PathBuf>,
    /// Output file; stdout when absent.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Turbine type file; the built-in V80 when absent.
    #[arg(long)]
    turbine: Option<PathBuf>,
    #[arg(long, value_enum, default_value = "wake")]
    backend: Backend,
    /// Surrogate model directory (with `--backend surrogate`).
    #[arg(long)]
    model: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
enum OptimiserKind {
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
struct OptimiseArgs {
    /// Layout file (YAML or CSV).
    #[arg(long, default_value = "config/layouts/hornsrev1.yaml")]
    layout: PathBuf,
    /// Free-stream wind speed [m/s].
    #[arg(long)]
    ws: f64,
    /// Wind direction, where the wind comes from [deg].
    #[arg(long)]
    wd: f64,
    /// Ambient turbulence intensity [-].
    #[arg(long)]
    ti: f64,
    #[arg(long, value_enum, default_value = "niayifar")]
    variant: Variant,
    #[arg(long, value_enum, default_value = "gq4x4")]
    rotor_average: RotorAverage,
    #[arg(long, value_enum, default_value = "wake")]
    backend: Backend,
    /// Surrogate model directory (with `--backend surrogate`).
    #[arg(long)]
    model: Option<PathBuf>,
    #[arg(long, value_enum, default_value = "ga")]
    optimiser: OptimiserKind,
    /// GA population.
    #[arg(long, default_value_t = 200)]
    population: usize,
    /// GA generations.
    #[arg(long, default_value_t = 500)]
    generations: usize,
    /// GA crossover probability.
    #[arg(long, default_value_t = 0.7)]
    crossover: f64,
    /// GA mutation probability.
    #[arg(long, default_value_t = 0.1)]
    mutation: f64,
    /// Serial-Refine points per pass.
    #[arg(long, value_delimiter = ',', default_value = "5,4")]
    passes: Vec<usize>,
    /// Stop after this many seconds (returns the best so far).
    #[arg(long)]
    budget_seconds: Option<f64>,
    /// Stop after this many farm-power evaluations.
    #[arg(long)]
    budget_evaluations: Option<u64>,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Yaw bounds [deg].
    #[arg(long, default_value_t = -30.0, allow_hyphen_values = true)]
    yaw_min: f64,
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    yaw_max: f64,
    /// Turbine ids to treat as unavailable (removed from the farm, commanded 0).
    #[arg(long, value_delimiter = ',')]
    unavailable: Vec<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Draw the farm with its yawed rotors and the convergence curve to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
}

fn main() {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::new(&cli.log))
        .with_writer(std::io::stderr)
        .init();
    let result = match cli.command {
        Command::FarmPower(args) => farm_power(args),
        Command::Optimise(args) => optimise(args),
        Command::Layout(args) => layout(args),
        Command::Datagen(args) => datagen(args),
        Command::DryRun(args) => dry_run(args),
        Command::Run { config } => run_node(&config),
        Command::Plant { config } => run_plant(&config),
        Command::Demo(args) => demo(args),
        Command::Replay(args) => replay(args),
        Command::Train(args) => train(args),
        Command::Evaluate(args) => evaluate(args),
        Command::Dataset(DatasetCommand::Verify { dir }) => dataset_verify(&dir),
        Command::Dataset(DatasetCommand::Merge { output, inputs }) => {
            dataset_merge(&inputs, &output)
        }
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn load_turbine(path: &Option<PathBuf>) -> Result<Turbine> {
    Ok(match path {
        Some(p) => Turbine::load(p)?,
        None => Turbine::v80(),
    })
}

fn farm_power(args: FarmPowerArgs) -> Result<()> {
    let turbine = load_turbine(&args.turbine)?;
    let surrogate = match args.backend {
        Backend::Wake => None,
        Backend::Surrogate => Some(load_surrogate(&args.model)?),
    };
    let Some(cases_path) = &args.cases else {
        if surrogate.is_some() {
            bail!("--backend surrogate needs --cases");
        }
        return hornsrev1_example(turbine);
    };
    let text = if cases_path == Path::new("-") {
        let mut s = String::new();
        std::io::stdin()
            .read_to_string(&mut s)
            .context("reading cases from stdin")?;
        s
    } else {
        std::fs::read_to_string(cases_path)
            .with_context(|| format!("reading {}", cases_path.display()))?
    };
    let file = CaseFile::parse(&text).with_context(|| format!("in {}", cases_path.display()))?;
    let outputs: Vec<CaseOutput> = file
        .cases
        .par_iter()
        .map(|case| {
            if let Some(s) = &surrogate {
                let mut power = vec![0.0; case.yaw.len()];
                s.prepare(&case.xy, case.wind)?
                    .turbine_power_batch(&case.yaw, &mut power)?;
                return Ok(CaseOutput {
                    ws_eff: vec![f64::NAN; power.len()],
                    ct: vec![f64::NAN; power.len()],
                    farm_power: power.iter().sum(),
                    power,
                });
            }
            let model = WakeModel::new(turbine.clone(), case.variant, case.rotor_average);
            let flow = model.prepare(&case.xy, case.wind)?;
            let r = flow.evaluate(&case.yaw)?;
            Ok(CaseOutput {
                ws_eff: r.ws_eff,
                power: r.power,
                ct: r.ct,
                farm_power: r.farm_power[0],
            })
        })
        .collect::<wakesteer::Result<_>>()?;
    let engine = match args.backend {
        Backend::Wake => "wakesteer wake",
        Backend::Surrogate => "wakesteer surrogate",
    };
    let json = file.to_json(&outputs, engine);
    match &args.output {
        Some(path) => {
            std::fs::write(path, json).with_context(|| format!("writing {}", path.display()))?
        }
        None => std::io::stdout().write_all(json.as_bytes())?,
    }
    Ok(())
}

/// The main job until the closed-loop demo lands: Horns Rev 1 at 8 m/s from the west.
fn hornsrev1_example(turbine: Turbine) -> Result<()> {
    let layout: Layout = serde_norway::from_str(include_str!("../config/layouts/hornsrev1.yaml"))?;
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    println!(
        "Horns Rev 1, {} x {}, ws {} m/s, wd {} deg, TI {}",
        layout.len(),
        turbine.name,
        wind.ws,
        wind.wd,
        wind.ti
    );
    println!(
        "{:<11} {:<7} {:>14} {:>14} {:>8}",
        "variant", "rotor", "farm power MW", "free MW", "eff %"
    );
    for variant in [Variant::Niayifar, Variant::Bastankhah] {
        for ra in [RotorAverage::Gq4x4, RotorAverage::Centre] {
            let model = WakeModel::new(turbine.clone(), variant, ra);
            let flow = model.prepare(&layout.positions(), wind)?;
            let r = flow.evaluate(&vec![0.0; layout.len()])?;
            let free = turbine.operating_point(wind.ws, 1.0).power * layout.len() as f64;
            if !r.farm_power[0].is_finite() {
                bail!("non-finite farm power");
            }
            println!(
                "{:<11} {:<7} {:>14.4} {:>14.4} {:>8.2}",
                variant.as_str(),
                ra.as_str(),
                r.farm_power[0] / 1e6,
                free / 1e6,
                100.0 * r.farm_power[0] / free
            );
        }
    }
    Ok(())
}

fn optimise(args: OptimiseArgs) -> Result<()> {
    let (layout, turbine) = Layout::load_with_turbine(&args.layout)?;
    let wind = WindCondition::new(args.ws, args.wd, args.ti);
    wind.validate().context("wind condition")?;
    let ids = layout.ids();
    let mut available = vec![true; layout.len()];
    for id in &args.unavailable {
        let i = ids
            .iter()
            .position(|t| t == id)
            .with_context(|| format!("--unavailable: unknown turbine id {id:?}"))?;
        available[i] = false;
    }
    let optimiser = match args.optimiser {
        OptimiserKind::Ga => Optimiser::Ga(GaSettings {
            population: args.population,
            generations: args.generations,
            crossover: args.crossover,
            mutation: args.mutation,
            seed: args.seed,
            ..GaSettings::default()
        }),
        OptimiserKind::SerialRefine => Optimiser::SerialRefine(SerialRefineSettings {
            passes: args.passes.clone(),
        }),
        OptimiserKind::Geometric => Optimiser::Geometric(GeometricSettings::default()),
        OptimiserKind::Anytime => Optimiser::Anytime(AnytimeSettings::default()),
    };
    let budget = Budget {
        evaluations: args.budget_evaluations,
        seconds: args.budget_seconds,
    };
    let model: Box<dyn FarmModel> = match args.backend {
        Backend::Wake => Box::new(WakeModel::new(turbine, args.variant, args.rotor_average)),
        Backend::Surrogate => Box::new(load_surrogate(&args.model)?),
    };
    let xy = layout.positions();
    let result = optimise_farm(
        model.as_ref(),
        &xy,
        &available,
        wind,
        (args.yaw_min, args.yaw_max),
        &optimiser,
        budget,
        None,
    )?;
    let o = &result.outcome;
    if let Some(path) = &args.plot {
        let shown: Vec<f64> = result
            .yaw
            .iter()
            .zip(&available)
            .map(|(y, a)| if *a { *y } else { f64::NAN })
            .collect();
        let title = format!(
            "{}: {} at {} m/s, gain {:+.2} %",
            layout.name,
            optimiser.name(),
            wind.ws,
            100.0 * o.gain()
        );
        wakesteer::plot::FarmFigure {
            title: &title,
            xy: &xy,
            yaw: &shown,
            wd: Some(wind.wd),
            rotor_diameter: model.rotor_diameter(),
            history: &o.history,
        }
        .save(path)?;
    }
    if args.json {
        let report = serde_json::json!({
            "turbine_ids": ids,
            "yaw": result.yaw,
            "available": available,
            "farm_power": o.farm_power,
            "baseline_farm_power": o.baseline_farm_power,
            "gain": o.gain(),
            "evaluations": o.evaluations,
            "seconds": o.seconds,
            "history": o.history,
            "optimiser": optimiser.name(),
            "backend": model.name(),
            "variant": args.variant.as_str(),
            "rotor_average": args.rotor_average.as_str(),
            "wind": wind,
        });
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    println!(
        "{}: {} turbines ({} available), ws {} m/s, wd {} deg, TI {}; {} / {} / {}",
        layout.name,
        layout.len(),
        available.iter().filter(|a| **a).count(),
        wind.ws,
        wind.wd,
        wind.ti,
        model.name(),
        args.variant.as_str(),
        args.rotor_average.as_str()
    );
    println!("{:<8} {:>9}", "turbine", "yaw deg");
    for ((id, y), a) in ids.iter().zip(&result.yaw).zip(&available) {
        if *y != 0.0 || !a {
            println!(
                "{:<8} {:>9.2}{}",
                id,
                y,
                if *a { "" } else { "  (unavailable)" }
            );
        }
    }
    println!("(turbines not listed stay at 0)");
    println!(
        "{}: farm power {:.4} MW, baseline {:.4} MW, gain {:+.3} %, {} evaluations in {:.2} s",
        optimiser.name(),
        o.farm_power / 1e6,
        o.baseline_farm_power / 1e6,
        100.0 * o.gain(),
        o.evaluations,
        o.seconds
    );
    Ok(())
}

fn layout(args: LayoutArgs) -> Result<()> {
    use rand::{Rng, SeedableRng};
    let turbine = load_turbine(&args.turbine)?;
    if args.min_turbines < 2 || args.min_turbines > args.max_turbines {
        bail!(
            "--min-turbines {} / --max-turbines {}: need 2 <= min <= max",
            args.min_turbines,
            args.max_turbines
        );
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
    let style = match args.style {
        Some(s) => s,
        None => Style::PLAYGEN[rng.gen_range(0..Style::PLAYGEN.len())],
    };
    let count = match args.turbines {
        Some(n) if n >= 2 => TurbineCount::Exactly(n),
        Some(n) => bail!("--turbines {n}: a farm needs at least 2 turbines"),
        None => TurbineCount::Uniform(args.min_turbines, args.max_turbines),
    };
    let xy = playgen::generate(
        &mut rng,
        style,
        count,
        turbine.diameter,
        args.spacing.get(),
        &Limits::default(),
    )?;
    let mut out = Layout::from_positions(&format!("{} seed {}", style.as_str(), args.seed), &xy);
    out.turbine = args.turbine.clone();
    std::fs::write(&args.output, out.to_yaml())
        .with_context(|| format!("writing {}", args.output.display()))?;
    let stats = playgen::LayoutStats::of(&xy, turbine.diameter);
    println!(
        "{}: {} turbines, nearest-neighbour spacing {:.2}..{:.2} D (median {:.2}), extent {:.1} D -> {}",
        style.as_str(),
        xy.len(),
        stats.min_spacing,
        stats.max_spacing,
        stats.median_spacing,
        stats.extent,
        args.output.display()
    );
    if let Some(path) = &args.plot {
        wakesteer::plot::FarmFigure {
            title: &out.name,
            xy: &xy,
            yaw: &vec![0.0; xy.len()],
            wd: None,
            rotor_diameter: turbine.diameter,
            history: &[],
        }
        .save(path)?;
    }
    Ok(())
}

fn datagen(args: DatagenArgs) -> Result<()> {
    use wakesteer::dataset::{self, Kind, Spec};
    let kind = match args.kind {
        DataKind::Standard => Kind::Standard,
        DataKind::Enhanced => Kind::Enhanced,
    };
    let mut spec = Spec::new(kind, args.scenarios, args.seed);
    spec.variant = args.variant;
    spec.rotor_average = args.rotor_average;
    spec.min_turbines = args.min_turbines;
    spec.max_turbines = args.max_turbines;
    spec.sampling = args.sampling;
    if !args.styles.is_empty() {
        spec.styles = args.styles.clone();
    }
    spec.spacing = args.spacing.get();
    spec.wind = wakesteer::dataset::WindRanges {
        ws: [args.ws_range[0], args.ws_range[1]],
        ti: [args.ti_range[0], args.ti_range[1]],
    };
    if let Some(k) = args.samples_per_scenario {
        spec.samples_per_scenario = k;
    }
    if let Some(p) = args.population {
        spec.ga.population = p;
    }
    if let Some(g) = args.generations {
        spec.ga.generations = g;
    }
    if let Some(f) = args.scenarios_per_file {
        spec.scenarios_per_file = f;
    }
    let ga_model = match args.ga_backend {
        Backend::Wake => None,
        Backend::Surrogate => Some(load_surrogate(&args.model)?),
    };
    spec.ga_objective = ga_model.as_ref().map(|m| m.identity.clone());
    let files = spec.n_files();
    let mine = (args.shard.index..files)
        .step_by(args.shard.count as usize)
        .count() as u64;
    let todo: u64 = (args.shard.index..files)
        .step_by(args.shard.count as usize)
        .map(|f| (spec.scenarios_per_file).min(spec.scenarios - f * spec.scenarios_per_file))
        .sum();
    let bar = indicatif::ProgressBar::new(todo).with_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} scenarios ({per_sec}, eta {eta})",
        )?
        .progress_chars("=> "),
    );
    let run = || {
        let ga_model = ga_model.as_ref().map(|m| m as &dyn FarmModel);
        dataset::generate(&spec, args.shard, &args.output, ga_model, &|n| {
            bar.set_position(n)
        })
    };
    let report = match args.threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()?
            .install(run),
        None => run(),
    }?;
    bar.finish_and_clear();
    println!(
        "{} dataset: {} scenarios, {} samples in {} of {} files -> {} ({:.1} s, {:.1} scenarios/s)",
        args.kind_name(),
        report.scenarios,
        report.manifest.totals.samples,
        mine,
        files,
        args.output.display(),
        report.seconds,
        report.scenarios as f64 / report.seconds.max(1e-9)
    );
    Ok(())
}

impl DatagenArgs {
    fn kind_name(&self) -> &'static str {
        match self.kind {
            DataKind::Standard => "standard",
            DataKind::Enhanced => "enhanced",
        }
    }
}

fn dataset_verify(dir: &Path) -> Result<()> {
    let m =
        wakesteer::dataset::verify(dir).with_context(|| format!("verifying {}", dir.display()))?;
    let splits: Vec<String> = m
        .totals
        .split_samples
        .iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect();
    println!(
        "{}: OK, {} files, {} scenarios, {} samples ({}), {}",
        dir.display(),
        m.files.len(),
        m.totals.scenarios,
        m.totals.samples,
        splits.join(", "),
        if m.complete {
            "complete"
        } else {
            "partial (a shard)"
        }
    );
    Ok(())
}

fn dataset_merge(inputs: &[PathBuf], output: &Path) -> Result<()> {
    let m = wakesteer::dataset::merge(inputs, output)?;
    println!(
        "merged {} files ({} scenarios, {} samples) into {}{}",
        m.files.len(),
        m.totals.scenarios,
        m.totals.samples,
        output.display(),
        if m.complete {
            ""
        } else {
            "; some parts are still missing"
        }
    );
    Ok(())
}

fn dry_run(args: DryRunArgs) -> Result<()> {
    use wakesteer::config::NodeConfig;
    use wakesteer::control::Controller;
    use wakesteer::msgs::{self, Header, Time};
    use wakesteer::record::Recorder;

    let config = NodeConfig::load(&args.config)?;
    let (layout, turbine, model) = config.load_farm()?;
    let rows = wakesteer::plant::WindSeries::load(&args.wind)?.0;
    let (first, last) = (rows[0].0, rows[rows.len() - 1].0);
    let ids = layout.ids();
    for id in &args.unavailable {
        if !ids.contains(id) {
            bail!("--unavailable: unknown turbine id {id:?}");
        }
    }
    let mut controller = Controller::new(
        config.control.clone(),
        ids.clone(),
        layout.positions(),
        model.as_ref(),
    )
    .map_err(|e| anyhow::anyhow!("controller: {e}"))?;
    let session = config.session_metadata(&layout, &turbine, "dry-run");
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| config.recording.dir.clone());
    let mut rec = Recorder::create(
        &dir,
        "dry_run",
        config.recorded_topics(),
        session,
        config.rotation(),
    )?;
    let topics = config.topics.clone();
    let ns = |t: f64| (t * 1e9).round() as i64;
    let states = |now: i64| msgs::TurbineStates {
        header: Header {
            stamp: Time::from_nanos(now),
            frame_id: String::new(),
        },
        turbines: ids
            .iter()
            .map(|id| msgs::TurbineState {
                turbine_id: id.clone(),
                available: !args.unavailable.contains(id),
                yaw_offset: 0.0,
                power: 0.0,
                wind_speed: f64::NAN,
            })
            .collect(),
    };
    let start = ns(first);
    let (step, every) = (
        ns(config.setpoint_period),
        (config.control_period / config.setpoint_period)
            .round()
            .max(1.0) as u64,
    );
    let mut next_row = 0;
    let mut stdout = std::io::stdout().lock();
    let mut tick = 0u64;
    let mut gains = Vec::new();
    loop {
        let now = start + tick as i64 * step;
        if now > ns(last) {
            break;
        }
        while next_row < rows.len() && ns(rows[next_row].0) <= now {
            let (t, w) = rows[next_row];
            let at = ns(t);
            let msg = msgs::WindCondition {
                header: Header {
                    stamp: Time::from_nanos(at),
                    frame_id: String::new(),
                },
                speed: w.ws,
                direction: w.wd,
                turbulence_intensity: w.ti,
            };
            rec.write(&topics.wind_condition, at as u64, at as u64, &msg)?;
            if let Err(e) = controller.on_wind(at, &msg) {
                tracing::warn!("t = {t} s: {e}");
            }
            next_row += 1;
        }
        let s = states(now);
        rec.write(&topics.turbine_states, now as u64, now as u64, &s)?;
        if let Err(e) = controller.on_turbines(now, &s) {
            tracing::warn!("{e}");
        }
        if tick.is_multiple_of(every) && tick > 0 {
            let out = controller.decide(now);
            rec.write(&topics.decision, now as u64, now as u64, &out.decision)?;
            rec.write(
                &topics.yaw_setpoints,
                now as u64,
                now as u64,
                &out.setpoints,
            )?;
            rec.flush()?;
            let d = &out.decision;
            let gain = if d.baseline_farm_power > 0.0 {
                d.predicted_farm_power / d.baseline_farm_power - 1.0
            } else {
                0.0
            };
            if d.fallback.is_empty() {
                gains.push(gain);
            }
            writeln!(
                stdout,
                "decision {} t={:.0}s wd={:.1} ws={:.2} gain={:+.2}% evaluations={}{}",
                d.sequence,
                (now - start) as f64 / 1e9,
                d.wind.direction,
                d.wind.speed,
                100.0 * gain,
                d.evaluations,
                if d.fallback.is_empty() {
                    String::new()
                } else {
                    format!(" fallback: {}", d.fallback)
                }
            )?;
            stdout.flush()?;
        } else {
            rec.write(
                &topics.yaw_setpoints,
                now as u64,
                now as u64,
                &controller.setpoints(now),
            )?;
        }
        tick += 1;
    }
    let files = rec.finish()?;
    let c = controller.counters;
    writeln!(
        stdout,
        "{} decisions ({} fallbacks), mean predicted gain {:+.2} %, invalid messages: {} wind, {} turbine states; recorded {}",
        controller.decisions(),
        c.fallbacks,
        100.0 * gains.iter().sum::<f64>() / gains.len().max(1) as f64,
        c.invalid_wind,
        c.invalid_turbines,
        files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", ")
    )?;
    Ok(())
}

fn runtime() -> Result<tokio::runtime::Runtime> {
    Ok(tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?)
}

async fn ctrl_c() {
    let _ = tokio::signal::ctrl_c().await;
}

fn run_node(path: &Path) -> Result<()> {
    let config = wakesteer::config::NodeConfig::load(path)?;
    let report = runtime()?.block_on(wakesteer::ros::run(config, ctrl_c()))?;
    let c = report.counters;
    println!(
        "{} decisions ({} fallbacks), invalid messages: {} wind, {} turbine states",
        report.decisions, c.fallbacks, c.invalid_wind, c.invalid_turbines
    );
    Ok(())
}

fn run_plant(path: &Path) -> Result<()> {
    let config = wakesteer::plant::PlantConfig::load(path)?;
    let trace = runtime()?.block_on(wakesteer::ros::run_plant(config, ctrl_c()))?;
    println!(
        "{:.0} s of sim time, energy {:.3} MWh",
        trace.t.last().map_or(0.0, |t| t + 1.0),
        trace.energy / 3.6e9
    );
    Ok(())
}

fn demo(args: DemoArgs) -> Result<()> {
    use wakesteer::plot::{Panel, RGBColor, Series, TimeSeriesFigure};

    let mut node = wakesteer::config::NodeConfig::load(&args.config)?;
    if let Some(dir) = &args.output {
        node.recording.dir = dir.clone();
    }
    let mut plant = wakesteer::plant::PlantConfig::load(&args.plant_config)?;
    plant.duration = args.minutes * 60.0;
    plant.speed = args.speed;
    plant
        .validate()
        .context("--minutes and --speed must be > 0")?;
    // The demo stays on this machine: loopback DDS unless the environment says otherwise.
    if std::env::var_os("ROS_LOCALHOST_ONLY").is_none()
        && std::env::var_os("ROS_AUTOMATIC_DISCOVERY_RANGE").is_none()
    {
        std::env::set_var("ROS_LOCALHOST_ONLY", "1");
    }
    let dir = node.recording.dir.clone();
    let r = runtime()?.block_on(wakesteer::ros::run_demo(node, plant.clone()))?;
    // Compare over the sim time both runs covered (a Ctrl-C ends the steered one early).
    let n = r.steered.t.len().min(r.greedy.t.len());
    let energy = |tr: &wakesteer::plant::Trace| {
        tr.farm_power[..n].iter().sum::<f64>() * plant.publish_period / 3.6e9
    };
    let (steered, greedy) = (energy(&r.steered), energy(&r.greedy));
    let gain = if greedy > 0.0 {
        steered / greedy - 1.0
    } else {
        0.0
    };
    let sim_seconds = n as f64 * plant.publish_period;
    let c = r.node.counters;
    println!(
        "{:.1} sim-minutes in {:.1} s of wall time ({:.0}x)",
        sim_seconds / 60.0,
        r.wall_seconds,
        sim_seconds / r.wall_seconds
    );
    println!(
        "energy with steering {steered:.4} MWh, without {greedy:.4} MWh: gain {:+.2} %",
        100.0 * gain
    );
    println!(
        "{} decisions, {} fallbacks; invalid messages: {} wind, {} turbine states",
        r.node.decisions, c.fallbacks, c.invalid_wind, c.invalid_turbines
    );
    for f in &r.node.files {
        println!("recorded {}", f.display());
    }
    let minutes =
        |tr: &wakesteer::plant::Trace| -> Vec<f64> { tr.t[..n].iter().map(|t| t / 60.0).collect() };
    let t = minutes(&r.steered);
    let power = |tr: &wakesteer::plant::Trace| {
        t.iter()
            .zip(&tr.farm_power)
            .map(|(t, p)| (*t, p / 1e6))
            .collect()
    };
    let turbines = r.steered.yaw_offset.first().map_or(0, |y| y.len());
    let yaw_series = (0..turbines)
        .map(|i| Series {
            label: String::new(),
            colour: RGBColor(
                40 + (150 * i / turbines.max(1)) as u8,
                90,
                200 - (150 * i / turbines.max(1)) as u8,
            ),
            points: t
                .iter()
                .zip(&r.steered.yaw_offset)
                .map(|(t, y)| (*t, y[i]))
                .collect(),
        })
        .collect();
    let figure = TimeSeriesFigure {
        title: format!(
            "wakesteer demo: steering {:+.2} % energy over {:.0} min",
            100.0 * gain,
            sim_seconds / 60.0
        ),
        x_desc: "sim time [min]".into(),
        panels: vec![
            Panel {
                y_desc: "farm power [MW]".into(),
                series: vec![
                    Series {
                        label: "steering".into(),
                        colour: RGBColor(200, 40, 40),
                        points: power(&r.steered),
                    },
                    Series {
                        label: "greedy (zero offsets)".into(),
                        colour: RGBColor(60, 60, 60),
                        points: power(&r.greedy),
                    },
                ],
            },
            Panel {
                y_desc: "actual yaw offset [deg]".into(),
                series: yaw_series,
            },
            Panel {
                y_desc: "true wind direction [deg]".into(),
                series: vec![Series {
                    label: String::new(),
                    colour: RGBColor(30, 120, 60),
                    points: t
                        .iter()
                        .zip(&r.steered.wind)
                        .map(|(t, w)| (*t, w.wd))
                        .collect(),
                }],
            },
        ],
    };
    let plot = args.plot.clone().unwrap_or_else(|| dir.join("demo.png"));
    if let Some(parent) = plot.parent() {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    figure.save(&plot)?;
    println!("plot {}", plot.display());
    if let Some(path) = &args.json {
        let summary = serde_json::json!({
            "sim_seconds": sim_seconds,
            "wall_seconds": r.wall_seconds,
            "energy_steering_mwh": steered,
            "energy_greedy_mwh": greedy,
            "gain": gain,
            "decisions": r.node.decisions,
            "fallbacks": c.fallbacks,
            "invalid_wind": c.invalid_wind,
            "invalid_turbine_states": c.invalid_turbines,
            "recordings": r.node.files,
        });
        std::fs::write(path, serde_json::to_string_pretty(&summary)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

fn replay(args: ReplayArgs) -> Result<()> {
    use wakesteer::plot::{Panel, RGBColor, Series, TimeSeriesFigure};
    use wakesteer::replay::{replay, Recording, ScoreOptions};

    let recordings = args
        .recordings
        .iter()
        .map(|p| Recording::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    let started = std::time::Instant::now();
    let report = replay(
        &recordings,
        ScoreOptions {
            bound_evaluations: args.bound_evaluations,
        },
    )?;
    let seconds = started.elapsed().as_secs_f64();
    for t in &report.truncated {
        eprintln!("warning: truncated recording, replayed as far as it goes: {t}");
    }
    let to_stdout = args.json.as_deref() == Some(Path::new("-"));
    if !to_stdout {
        let mw = |p: Option<f64>| p.map_or("-".to_string(), |p| format!("{:.3}", p / 1e6));
        println!(
            "{:>5} {:>8} {:>6} {:>5} {:>11} {:>9} {:>9}  {:<10} fallback",
            "seq", "t [s]", "wd", "ws", "decided MW", "zero MW", "bound MW", "reproduced"
        );
        for d in &report.per_decision {
            println!(
                "{:>5} {:>8.1} {:>6} {:>5} {:>11} {:>9} {:>9}  {:<10} {}",
                d.sequence,
                d.t,
                d.wind.map_or("-".into(), |w| format!("{:.1}", w.wd)),
                d.wind.map_or("-".into(), |w| format!("{:.2}", w.ws)),
                mw(d.power_decided),
                mw(d.power_zero),
                mw(d.power_bound),
                if d.reproduced { "yes" } else { "NO" },
                d.fallback
            );
        }
        let pct = |g: Option<f64>| g.map_or("-".to_string(), |g| format!("{:+.2} %", 100.0 * g));
        println!(
            "{} messages ({} undecodable); decisions reproduced {}/{}, setpoints {}/{}; {} fallbacks",
            report.messages,
            report.undecodable,
            report.decisions_reproduced,
            report.decisions,
            report.setpoints_reproduced,
            report.setpoints,
            report.fallbacks
        );
        println!(
            "scored by {}: mean gain over zero yaw {} decided, {} bound ({} evaluations); captured {}",
            report.scoring_model,
            pct(report.mean_gain_decided),
            pct(report.mean_gain_bound),
            report.bound_evaluations,
            report
                .captured
                .map_or("-".to_string(), |c| format!("{:.1} %", 100.0 * c))
        );
        println!(
            "replayed in {seconds:.2} s ({:.1} decisions/s{})",
            report.decisions as f64 / seconds,
            if report.bound_evaluations > 0 {
                ", scoring included"
            } else {
                ""
            }
        );
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)? + "\n";
        if to_stdout {
            print!("{text}");
        } else {
            std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        }
    }
    if let Some(path) = &args.plot {
        let line =
            |label: &str, colour, f: fn(&wakesteer::replay::DecisionReport) -> Option<f64>| {
                Series {
                    label: label.into(),
                    colour,
                    points: report
                        .per_decision
                        .iter()
                        .filter_map(|d| Some((d.t / 60.0, f(d)? / 1e6)))
                        .collect(),
                }
            };
        TimeSeriesFigure {
            title: format!("replay of {}", args.recordings[0].display()),
            x_desc: "time since the first message [min]".into(),
            panels: vec![Panel {
                y_desc: "farm power by the wake simulator [MW]".into(),
                series: vec![
                    line("upper bound", RGBColor(40, 120, 40), |d| d.power_bound),
                    line("decided", RGBColor(200, 40, 40), |d| d.power_decided),
                    line("zero yaw", RGBColor(60, 60, 60), |d| d.power_zero),
                ],
            }],
        }
        .save(path)?;
    }
    if !report.reproduced() {
        eprintln!(
            "not reproduced: {} of {} decisions and {} of {} setpoints differ",
            report.decisions - report.decisions_reproduced,
            report.decisions,
            report.setpoints - report.setpoints_reproduced,
            report.setpoints
        );
        std::process::exit(3);
    }
    Ok(())
}

/// candle allocates a fresh buffer for every op's output, and glibc serves the large ones
/// with mmap and unmaps them on free, so every training step page-faulted its tensors in
/// anew: 25 s of 83 s CPU time over 40 steps went to the kernel. Serving everything from the
/// heap, and keeping what is freed, cut that to 5 s.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; any value is valid to pass.
    unsafe {
        libc::mallopt(libc::M_MMAP_MAX, 0);
        libc::mallopt(libc::M_TRIM_THRESHOLD, libc::c_int::MAX);
    }
}

fn train(args: TrainArgs) -> Result<()> {
    keep_freed_memory();
    use wakesteer::surrogate::train::InitFrom;
    use wakesteer::surrogate::{ModelConfig, Normalisation, SurrogateConfig};
    let model = ModelConfig::preset(&args.preset).with_context(|| {
        format!(
            "unknown preset {:?}; presets: {}",
            args.preset,
            ModelConfig::PRESETS.join(", ")
        )
    })?;
    let settings = TrainSettings {
        steps: args.steps,
        batch: args.batch,
        lr: args.lr,
        warmup: args.warmup,
        validate_every: args.validate_every,
        farm_weight: args.farm_loss_weight,
        seed: args.seed,
        ..TrainSettings::default()
    };
    let config = SurrogateConfig {
        preset: Some(args.preset.clone()),
        model,
        normalisation: Normalisation::v80(),
        turbine: Turbine::v80(),
        trained_on: "niayifar gq4x4".into(),
    };
    let m = wakesteer::surrogate::train::train(
        &args.data,
        &args.output,
        config,
        args.init.as_deref().map(|model| InitFrom {
            model,
            grow: args.grow,
        }),
        settings,
        &device(args.device)?,
    )?;
    if let Some(v) = m.history.last() {
        println!(
            "step {}: validation accuracy mean {:.4} %, min {:.3} %, mse {:.3e}; {:.0} s in all; {}",
            m.step,
            100.0 * v.validation.mean,
            100.0 * v.validation.min,
            v.validation.mse,
            m.wall_seconds,
            args.output.display()
        );
    }
    Ok(())
}

fn evaluate(args: EvaluateArgs) -> Result<()> {
    keep_freed_memory();
    let surrogate = wakesteer::surrogate::Surrogate::load(&args.model, &device(args.device)?)?;
    let yaw = YawQualitySettings {
        population: args.yaw_population,
        generations: args.yaw_generations,
        seeds: args.yaw_seeds,
    };
    let report =
        wakesteer::surrogate::evaluate::evaluate(&surrogate, &args.data, &yaw, &args.plots)?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
