//! The `wakesteer` command line: parses arguments (see `args.rs`), calls the library, prints
//! what it returns. Errors are reported with anyhow.

mod args;

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Parser;

use args::*;
use wakesteer::aep::{self, FlowCases};
use wakesteer::control::config::{NodeConfig, ObjectiveConfig, ObjectiveKind};
use wakesteer::dataset;
use wakesteer::farm::layout::Layout;
use wakesteer::farm::playgen::{self, Limits, Style, TurbineCount};
use wakesteer::farm::turbine::Turbine;
use wakesteer::io::case_series::CaseSeries;
use wakesteer::io::cases::{CaseFile, CaseModel, ModelChoice};
use wakesteer::objective::uncertainty::Uncertain;
use wakesteer::optimise::{optimise_farm, Budget};
use wakesteer::plant::PlantConfig;
use wakesteer::site::{Site, WindSeries};
use wakesteer::surrogate::evaluate::YawQualitySettings;
use wakesteer::surrogate::Surrogate;
use wakesteer::table::{self, TableSpec, YawTable};
use wakesteer::wake::WakeModel;
use wakesteer::{report, WindCondition};

fn main() {
    wakesteer::surrogate::pin_thread_count();
    let cli = Cli::parse();
    let default_log = cli.command.default_log();
    if let Err(e) = init_logging(cli.log.as_deref(), default_log).and_then(|()| run(cli.command)) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn init_logging(log: Option<&str>, default: &str) -> Result<()> {
    let rust_log = std::env::var("RUST_LOG").ok();
    let filter = log.or(rust_log.as_deref()).unwrap_or(default);
    // env-filter takes "not a level" as a target name; no directive holds a space.
    if filter
        .split(',')
        .any(|d| d.trim().contains(char::is_whitespace))
    {
        bail!("--log {filter:?} is not a log filter: a directive holds a space");
    }
    // The parse error already names its cause; as context its chain would print it twice.
    let filter = tracing_subscriber::EnvFilter::try_new(filter)
        .map_err(|e| anyhow::anyhow!("--log {filter:?} is not a log filter: {e}"))?;
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    Ok(())
}

fn run(command: Command) -> Result<()> {
    match command {
        Command::FarmPower(args) => farm_power(args),
        Command::Optimise(args) => optimise(args),
        Command::Aep(args) => aep(args),
        Command::YawTable(args) => yaw_table(args),
        Command::Layout(args) => layout(args),
        Command::Datagen(args) => datagen(args),
        Command::DryRun(args) => dry_run(args),
        Command::Run { config } => run_node(&config),
        Command::Plant { config } => run_plant(&config),
        Command::Demo(args) => demo(args),
        Command::Simulate(args) => simulate(args),
        Command::Replay(args) => replay(args),
        Command::Train(args) => train(args),
        Command::Evaluate(args) => evaluate(args),
        Command::Calibrate(args) => calibrate(args),
        Command::Predict(args) => predict(args),
        Command::Keystore(command) => keystore(command),
        Command::Dataset(DatasetCommand::Verify { dir }) => {
            let m =
                dataset::verify(&dir).with_context(|| format!("verifying {}", dir.display()))?;
            println!("{}", report::dataset_verified(&dir, &m));
            Ok(())
        }
        Command::Dataset(DatasetCommand::Merge {
            output,
            inputs,
            force,
        }) => {
            if force {
                dataset::remove(&output)?;
            }
            let m = dataset::merge(&inputs, &output)?;
            println!("{}", report::dataset_merged(&output, &m));
            Ok(())
        }
        Command::Dataset(DatasetCommand::FromRecordings {
            recordings,
            windows,
            output,
            force,
        }) => operation_dataset(&output, force, || {
            dataset::operation::from_recordings(&recordings, &windows.windowing(), &output)
        }),
        Command::Dataset(DatasetCommand::FromScada {
            table,
            layout,
            ti,
            windows,
            output,
            force,
        }) => operation_dataset(&output, force, || {
            dataset::operation::from_scada(&table, &layout, ti, &windows.windowing(), &output)
        }),
    }
}

/// Builds an operation dataset in `output` (replacing the one there with `force`) and prints
/// what was kept.
fn operation_dataset(
    output: &Path,
    force: bool,
    build: impl FnOnce() -> wakesteer::Result<dataset::operation::Built>,
) -> Result<()> {
    if force {
        dataset::remove(output)?;
    }
    println!("{}", report::operation_dataset(output, &build()?));
    Ok(())
}

fn load_turbine(path: &Option<PathBuf>) -> Result<Turbine> {
    Ok(match path {
        Some(p) => Turbine::load(p)?,
        None => Turbine::v80(),
    })
}

fn load_surrogate(model: &Option<PathBuf>) -> Result<Surrogate> {
    let dir = model
        .as_deref()
        .unwrap_or(Path::new(Surrogate::DEFAULT_DIR));
    Surrogate::load_or_shipped(Some(dir))
        .with_context(|| format!("loading the surrogate from {}", dir.display()))
}

/// Refuses, before any work, output files that could not be written.
fn check_outputs<'a>(paths: impl IntoIterator<Item = &'a Option<PathBuf>>) -> Result<()> {
    for path in paths.into_iter().flatten().filter(|p| *p != Path::new("-")) {
        wakesteer::error::check_output(path)?;
    }
    Ok(())
}

fn farm_power(args: FarmPowerArgs) -> Result<()> {
    check_outputs([&args.output])?;
    let (layout, turbine) = match &args.layout {
        Some(path) => {
            let (layout, turbine) = Layout::load_with_turbine(path)?;
            (Some(layout), turbine)
        }
        None => (None, load_turbine(&args.turbine)?),
    };
    if args.cases.is_none() && args.series.is_none() {
        if args.backend == ObjectiveKind::Surrogate {
            bail!("--backend surrogate needs --cases or --series");
        }
        print!("{}", report::hornsrev1_example(&turbine)?);
        return Ok(());
    }
    let surrogate = match args.backend {
        ObjectiveKind::WakeModel => None,
        ObjectiveKind::Surrogate => Some(load_surrogate(&args.model)?),
    };
    let model = match &surrogate {
        Some(s) => CaseModel::Surrogate(s),
        None => CaseModel::Wake(turbine),
    };
    let write = |write: &dyn Fn(&mut dyn Write, &Path) -> wakesteer::error::Result<()>| match &args
        .output
    {
        Some(path) => wakesteer::error::write_file_with(path, |out| write(out, path)),
        None => {
            let mut out = std::io::BufWriter::new(std::io::stdout().lock());
            write(&mut out, Path::new("standard output"))?;
            out.flush()
                .map_err(wakesteer::error::Error::io("standard output"))
        }
    };
    match (&args.cases, &args.series, &layout) {
        (_, Some(path), Some(layout)) => {
            let series = CaseSeries::parse(&read_input(path)?, layout)
                .with_context(|| format!("in {}", path.display()))?;
            let choice = ModelChoice {
                variant: args.variant,
                rotor_average: args.rotor_average,
                turbulence: args.turbulence,
            };
            write(&|out, dest| series.write(&model, choice, args.per_turbine, out, dest))?
        }
        (Some(path), ..) => {
            let text = String::from_utf8(read_input(path)?)
                .with_context(|| format!("{} is not UTF-8 text", path.display()))?;
            let file = CaseFile::parse(&text).with_context(|| format!("in {}", path.display()))?;
            write(&|out, dest| file.write(&model, out, dest))?
        }
        _ => unreachable!("clap makes --series require --layout"),
    }
    Ok(())
}

/// The bytes of `path`, or of standard input for `-`.
fn read_input(path: &Path) -> Result<Vec<u8>> {
    if path == Path::new("-") {
        let mut bytes = Vec::new();
        std::io::stdin()
            .read_to_end(&mut bytes)
            .context("reading standard input")?;
        Ok(bytes)
    } else {
        Ok(wakesteer::error::read_bytes(path)?)
    }
}

fn aep(args: AepArgs) -> Result<()> {
    check_outputs([&args.plot])?;
    let (layout, turbine) = Layout::load_with_turbine(&args.layout)?;
    let series = args.site.extension().is_some_and(|e| e == "csv");
    if series && (args.wd_step.is_some() || args.ws.is_some()) {
        bail!("--wd-step and --ws do not apply to a wind time series: its rows are the flow cases");
    }
    let table = match &args.yaw_table {
        Some(path) => {
            let table = YawTable::load(path)?;
            table
                .check_farm(&layout.ids())
                .with_context(|| format!("{} against {}", path.display(), args.layout.display()))?;
            Some(table)
        }
        None => None,
    };
    let model = WakeModel::new(turbine, args.variant, args.rotor_average)
        .with_turbulence(args.turbulence)?;
    let xy = layout.positions();
    let started = std::time::Instant::now();
    let (name, result) = if series {
        let wind = WindSeries::load(&args.site)?;
        let name = format!("{} (time series)", args.site.display());
        let result = aep::aep_series(&model, &xy, &wind, args.ti, args.wd_std, table.as_ref())
            .with_context(|| format!("in {}", args.site.display()))?;
        (name, result)
    } else {
        let site = Site::load(&args.site)?;
        let defaults = FlowCases::of(&site);
        let cases = FlowCases {
            wd_step: args.wd_step.unwrap_or(defaults.wd_step),
            speeds: args.ws.map_or(defaults.speeds, |s| s.0),
            ti: args.ti,
            wd_std: args.wd_std,
        };
        let result = aep::aep(&model, &xy, &site, &cases, table.as_ref())?;
        (site.name, result)
    };
    let seconds = started.elapsed().as_secs_f64();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        print!("{}", report::aep_table(&name, &result, seconds));
    }
    if let Some(path) = &args.plot {
        result.plot(&name, path)?;
    }
    Ok(())
}

fn yaw_table(args: YawTableArgs) -> Result<()> {
    table::check_output(&args.output)?;
    check_outputs([&args.plot])?;
    let (layout, turbine) = Layout::load_with_turbine(&args.layout)?;
    let spec = TableSpec {
        wd_step: args.wd_step,
        speeds: args.ws.0,
        ti: args.ti,
        bounds: (args.yaw_min, args.yaw_max),
        wd_std: args.wd_std,
        evaluations: args.evaluations,
        variant: args.variant,
        rotor_average: args.rotor_average,
        turbulence: args.turbulence,
    };
    spec.validate()?;
    let seed = args.seed.as_deref().map(YawTable::load).transpose()?;
    let progress = table::progress_path(&args.output);
    let bar = indicatif::ProgressBar::new(spec.bin_count() as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} bins ({per_sec}, eta {eta})",
        )?
        .progress_chars("=> "),
    );
    let started = std::time::Instant::now();
    let made = table::make(
        &turbine,
        &layout.ids(),
        &layout.positions(),
        &spec,
        seed.as_ref(),
        &progress,
        &|k| bar.set_position(k as u64),
    )?;
    bar.finish_and_clear();
    made.save(&args.output)?;
    std::fs::remove_file(&progress).with_context(|| format!("removing {}", progress.display()))?;
    print!(
        "{}",
        report::table_made(&made, &args.output, started.elapsed().as_secs_f64())
    );
    if let Some(path) = &args.plot {
        made.plot(path)?;
    }
    Ok(())
}

fn optimise(args: OptimiseArgs) -> Result<()> {
    check_outputs([&args.plot])?;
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
    let optimiser = args.optimiser();
    let budget = Budget {
        evaluations: args.budget_evaluations,
        seconds: args.budget_seconds,
    };
    budget.validate()?;
    optimiser.validate()?;
    let objective = ObjectiveConfig {
        kind: args.backend,
        model: args.model.clone(),
        variant: args.variant,
        rotor_average: args.rotor_average,
        turbulence: args.turbulence,
        tuning: Default::default(),
        deficit_cutoff: args.deficit_cutoff,
        uncertainty: None,
    };
    let base = objective.load(&turbine)?;
    let uncertain = args
        .wd_std
        .map(|std| Uncertain::new(base.as_ref(), std, args.wd_spacing))
        .transpose()?;
    let model: &dyn wakesteer::FarmModel = match &uncertain {
        Some(u) => u,
        None => base.as_ref(),
    };
    let xy = layout.positions();
    let bounds = (args.yaw_min, args.yaw_max);
    let result = optimise_farm(
        model, &xy, &available, wind, bounds, &optimiser, budget, None, None,
    )?;
    let run = report::OptimiseRun {
        layout: &layout,
        available: &available,
        wind,
        optimiser: &optimiser,
        model,
        variant: args.variant,
        rotor_average: args.rotor_average,
        result: &result,
    };
    if let Some(path) = &args.plot {
        run.save_figure(&xy, path)?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&run.json())?);
    } else {
        print!("{}", run.table());
    }
    Ok(())
}

fn layout(args: LayoutArgs) -> Result<()> {
    use rand::{Rng, SeedableRng};
    check_outputs([&Some(args.output.clone()), &args.plot])?;
    let turbine = load_turbine(&args.turbine)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
    let style = match args.style {
        Some(s) => s,
        None => Style::PLAYGEN[rng.gen_range(0..Style::PLAYGEN.len())],
    };
    let count = match args.turbines {
        Some(n) => TurbineCount::Exactly(n),
        None => TurbineCount::Uniform(args.min_turbines, args.max_turbines),
    };
    let limits = Limits {
        max_extent: args.max_extent,
        ..Limits::default()
    };
    let spacing = args.spacing.get();
    let xy = playgen::generate(&mut rng, style, count, turbine.diameter, spacing, &limits)?;
    let mut out = Layout::from_positions(&format!("{} seed {}", style.as_str(), args.seed), &xy);
    out.turbine = args.turbine.clone();
    wakesteer::error::write_file(&args.output, out.to_yaml())?;
    let stats = playgen::LayoutStats::of(&xy, turbine.diameter);
    println!(
        "{}",
        report::layout_made(style, &stats, xy.len(), &args.output)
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
    let mut spec = args.spec();
    let ga_model = match args.ga_backend {
        ObjectiveKind::WakeModel => None,
        ObjectiveKind::Surrogate => Some(load_surrogate(&args.model)?),
    };
    spec.ga_objective = ga_model.as_ref().map(|m| m.identity.clone());
    // Before the shard's share is counted, which divides by the scenarios per file.
    spec.validate()?;
    if let Some(t) = args.threads {
        wakesteer::limits::check_count("threads", t as u64, 1, 1024)?;
    }
    if args.force {
        dataset::remove(&args.output)?;
    }
    let files = spec.n_files();
    let (mine, todo) = spec.shard_share(args.shard);
    let bar = indicatif::ProgressBar::new(todo).with_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} scenarios ({per_sec}, eta {eta})",
        )?
        .progress_chars("=> "),
    );
    let run = || {
        let ga_model = ga_model.as_ref().map(|m| m as &dyn wakesteer::FarmModel);
        dataset::generate(&spec, args.shard, &args.output, ga_model, &|n| {
            bar.set_position(n)
        })
    };
    let made = match args.threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()?
            .install(run),
        None => run(),
    }?;
    bar.finish_and_clear();
    println!(
        "{}",
        report::dataset_made(&spec, &made, mine, files, &args.output)
    );
    Ok(())
}

fn dry_run(args: DryRunArgs) -> Result<()> {
    let config = NodeConfig::load(&args.config)?;
    let wind = WindSeries::load(&args.wind)?;
    let dir = args.output.unwrap_or_else(|| config.recording.dir.clone());
    let mut stdout = std::io::stdout().lock();
    let r =
        wakesteer::control::dry_run::dry_run(&config, &wind.0, &args.unavailable, &dir, |d, t| {
            writeln!(stdout, "{}", report::decision_line(d, t))
                .and_then(|()| stdout.flush())
                .map_err(wakesteer::Error::io("standard output"))
        })?;
    println!("{}", report::dry_run_summary(&r));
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
    let config = NodeConfig::load(path)?;
    let r = runtime()?.block_on(wakesteer::ros::run(config, ctrl_c()))?;
    let (c, t) = (r.counters, r.transport);
    println!(
        "{} decisions ({} fallbacks, {} clock restarts, {} DDS rejoins), invalid messages: {} wind, {} turbine states; dropped as repeats or out of order: {} wind, {} turbine states; lost in DDS before read: {} wind, {} turbine states",
        r.decisions,
        c.fallbacks,
        c.clock_restarts,
        t.rejoins,
        c.invalid_wind,
        c.invalid_turbines,
        c.dropped_wind,
        c.dropped_turbines,
        t.lost_wind,
        t.lost_turbines
    );
    Ok(())
}

fn run_plant(path: &Path) -> Result<()> {
    let config = PlantConfig::load(path)?;
    let trace = runtime()?.block_on(wakesteer::ros::run_plant(config, ctrl_c()))?;
    println!(
        "{:.0} s of sim time, energy {:.3} MWh, yaw travel {:.1} deg in {} drive starts",
        trace.sim_seconds(),
        trace.energy_mwh(),
        trace.yaw_travel,
        trace.drive_starts
    );
    Ok(())
}

/// The two configurations of a closed loop, with the command line's overrides.
fn loop_configs(
    args: &LoopArgs,
    default_minutes: Option<f64>,
) -> Result<(NodeConfig, PlantConfig)> {
    use wakesteer::limits::{Interval, SIM_SECONDS};
    check_outputs([&args.plot, &args.json])?;
    let mut node = NodeConfig::load(&args.config)?;
    if let Some(path) = &args.objective {
        node.objective = ObjectiveConfig::load_file(path)?;
        node.validate()
            .with_context(|| format!("{} with --objective", args.config.display()))?;
    }
    let mut plant = PlantConfig::load(&args.plant_config)?;
    if args.oracle {
        node.objective = ObjectiveConfig {
            uncertainty: node.objective.uncertainty,
            ..plant.oracle()
        };
    }
    if let Some(minutes) = args.minutes.or(default_minutes) {
        Interval::open_closed(0.0, SIM_SECONDS.hi / 60.0).check("minutes", minutes)?;
        plant.duration = minutes * 60.0;
    }
    if let Some(std) = args.direction_std {
        let wakesteer::plant::WindSource::Generator(g) = &mut plant.wind else {
            bail!("--direction-std needs the plant's wind generator, not a CSV series");
        };
        g.direction_std = std;
        plant.validate()?;
    }
    Ok((node, plant))
}

fn demo(args: DemoArgs) -> Result<()> {
    let (mut node, mut plant) = loop_configs(&args.run, Some(60.0))?;
    wakesteer::limits::SIM_SPEED.check("speed", args.speed)?;
    if let Some(dir) = &args.output {
        node.recording.dir = dir.clone();
    }
    let dir = node.recording.dir.clone();
    if let Some(Seeds(seeds)) = &args.seeds {
        let bar = indicatif::ProgressBar::new(2 * seeds.len() as u64);
        let r = wakesteer::simulate::seeds::evaluate(&node, &plant, seeds, || bar.inc(1))?;
        bar.finish_and_clear();
        print!("{}", report::seeds_summary(&r));
        let plot = args
            .run
            .plot
            .clone()
            .unwrap_or_else(|| dir.join("seeds.png"));
        r.figure().save(&plot)?;
        println!("plot {}", plot.display());
        return write_json(&args.run.json, &r);
    }
    plant.speed = args.speed;
    // The demo stays on this machine: loopback DDS unless the environment says otherwise.
    if std::env::var_os("ROS_LOCALHOST_ONLY").is_none()
        && std::env::var_os("ROS_AUTOMATIC_DISCOVERY_RANGE").is_none()
    {
        std::env::set_var("ROS_LOCALHOST_ONLY", "1");
    }
    // Held until the run ends: dropping it removes the keys.
    let _keystore = if args.secure {
        Some(wakesteer::ros::keystore::Throwaway::secure(
            &mut node.security,
            &node.topics,
            &mut plant.security,
            &plant.topics,
        )?)
    } else {
        None
    };
    let r = runtime()?.block_on(wakesteer::ros::run_demo(node, plant))?;
    closed_loop_outputs(&r, &args.run, Some(dir.join("demo.png")))
}

fn simulate(args: SimulateArgs) -> Result<()> {
    let (mut node, mut plant) = loop_configs(&args.run, None)?;
    if let Some(seed) = args.seed {
        plant.seed = seed;
    }
    if let Some(new) = args.exploration_seed {
        let Some(seed) = node.control.exploration.as_mut().and_then(|e| e.seed_mut()) else {
            bail!(
                "--exploration-seed needs a campaign with draws \
                 (control.exploration kind: random or dither)"
            );
        };
        *seed = new;
    }
    let r = wakesteer::simulate::simulate(&node, &plant, args.output.as_deref())?;
    closed_loop_outputs(&r, &args.run, None)
}

/// Prints a closed loop's summary, draws its figure and writes its JSON.
fn closed_loop_outputs(
    r: &wakesteer::simulate::ClosedLoop,
    args: &LoopArgs,
    default_plot: Option<PathBuf>,
) -> Result<()> {
    let summary = r.summary();
    print!("{}", report::closed_loop_summary(&summary));
    if let Some(plot) = args.plot.clone().or(default_plot) {
        r.figure(&summary).save(&plot)?;
        println!("plot {}", plot.display());
    }
    write_json(&args.json, &summary)
}

fn write_json(path: &Option<PathBuf>, value: &impl serde::Serialize) -> Result<()> {
    if let Some(path) = path {
        let text = serde_json::to_string_pretty(value)? + "\n";
        wakesteer::error::write_file(path, text)?;
    }
    Ok(())
}

fn replay(args: ReplayArgs) -> Result<()> {
    use wakesteer::control::replay::{replay, Recording, ScoreOptions};
    check_outputs([&args.json, &args.plot])?;
    let max = wakesteer::limits::MAX_EVALUATIONS;
    wakesteer::limits::check_count("bound_evaluations", args.bound_evaluations, 0, max)?;
    let recordings = args
        .recordings
        .iter()
        .map(|p| Recording::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    let started = std::time::Instant::now();
    let score = ScoreOptions {
        bound_evaluations: args.bound_evaluations,
    };
    let r = replay(&recordings, score)?;
    let seconds = started.elapsed().as_secs_f64();
    for t in &r.truncated {
        eprintln!("warning: truncated recording, replayed as far as it goes: {t}");
    }
    let to_stdout = args.json.as_deref() == Some(Path::new("-"));
    if !to_stdout {
        print!("{}", report::replay_table(&r, seconds));
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&r)? + "\n";
        if to_stdout {
            print!("{text}");
        } else {
            wakesteer::error::write_file(path, text)?;
        }
    }
    if let Some(path) = &args.plot {
        r.figure().save(path)?;
    }
    if !r.reproduced() {
        eprintln!(
            "not reproduced: {} of {} decisions and {} of {} setpoints differ",
            r.decisions - r.decisions_reproduced,
            r.decisions,
            r.setpoints - r.setpoints_reproduced,
            r.setpoints
        );
        std::process::exit(3);
    }
    Ok(())
}

fn train(args: TrainArgs) -> Result<()> {
    wakesteer::surrogate::train::keep_freed_memory();
    use wakesteer::surrogate::train::InitFrom;
    use wakesteer::surrogate::{Architecture, SurrogateConfig};
    let architecture = Architecture::preset(&args.preset)?;
    let settings = args.settings();
    let config = SurrogateConfig::v80(Some(args.preset.clone()), architecture);
    let prior = args
        .prior
        .as_deref()
        .map(|path| -> Result<_> {
            let o = ObjectiveConfig::load_file(path)?;
            if o.kind != ObjectiveKind::WakeModel {
                bail!("--prior {}: not a wake-model objective", path.display());
            }
            Ok(wakesteer::surrogate::residual::PriorModel {
                variant: o.variant,
                rotor_average: o.rotor_average,
                turbulence: o.turbulence,
                calibration: o.tuning,
            })
        })
        .transpose()?;
    let init = args.init.as_deref().map(|model| InitFrom {
        model,
        grow: args.grow,
        prior,
    });
    let device = args.device.device()?;
    let m = wakesteer::surrogate::train::train(
        &args.data,
        &args.output,
        config,
        init,
        settings,
        &device,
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
    let surrogate = Surrogate::load(&args.model, &args.device.device()?)?;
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

fn calibrate(args: CalibrateArgs) -> Result<()> {
    use wakesteer::calibrate::{fit, FitOptions};
    check_outputs([&Some(args.output.clone()), &args.json])?;
    let dataset::TrainTest {
        turbine,
        train,
        test,
    } = dataset::load_train_test(&args.data, false)?;
    let opts = FitOptions {
        variant: args.variant,
        rotor_average: args.rotor_average,
        turbulence: args.turbulence,
    };
    let bar = indicatif::ProgressBar::new_spinner().with_message("calibrating");
    let f = fit(&turbine, &train, &test, opts, &|n| {
        bar.set_message(format!("{n} evaluations of {} windows", train.len()))
    })?;
    bar.finish_and_clear();
    let text = report::calibration_yaml(&f, &args.data)?;
    wakesteer::error::write_file(&args.output, text)?;
    print!("{}", report::calibration(&f));
    println!("objective {}", args.output.display());
    write_json(&args.json, &f)
}

fn keystore(command: KeystoreCommand) -> Result<()> {
    use wakesteer::ros::keystore::{Keystore, Policy};
    match command {
        KeystoreCommand::Create { dir } => {
            Keystore::create(&dir)?;
            println!("keystore {}", dir.display());
        }
        KeystoreCommand::Enclave {
            dir,
            name,
            publish,
            subscribe,
            node,
        } => {
            let policy = Policy::for_enclave(&name, publish, subscribe, node)?;
            let enclave = Keystore::open(&dir)?.create_enclave(&name, &policy)?;
            println!("{}", report::enclave(&name, &policy, &enclave));
        }
    }
    Ok(())
}

fn predict(args: PredictArgs) -> Result<()> {
    check_outputs([&args.json])?;
    let dataset::TrainTest { turbine, test, .. } = dataset::load_train_test(&args.data, args.all)?;
    let objective = match &args.objective {
        Some(path) => ObjectiveConfig::load_file(path)?,
        None => ObjectiveConfig::default(),
    };
    let model = objective.load(&turbine)?;
    let score = wakesteer::calibrate::score(model.as_ref(), &test, turbine.rated_power())?;
    println!("{}", report::prediction(&score));
    write_json(&args.json, &score)
}
