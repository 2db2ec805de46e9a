//! The `wakesteer` command line: a thin layer over the library, errors reported with anyhow.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use rayon::prelude::*;

use wakesteer::cases::{CaseFile, CaseOutput};
use wakesteer::layout::Layout;
use wakesteer::turbine::Turbine;
use wakesteer::{RotorAverage, Variant, WakeModel, WindCondition};

#[derive(Parser)]
#[command(
    name = "wakesteer",
    version,
    about = "Wind-farm wake steering: simulate, optimise, control"
)]
struct Cli {
    /// Log filter (tracing's env-filter syntax), e.g. `debug` or `wakesteer=trace`.
    #[arg(long, global = true, default_value = "info", env = "WAKESTEER_LOG")]
    log: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Farm power for flow cases in PyWake's golden-case JSON schema, or for a built-in
    /// Horns Rev 1 example when no cases are given.
    FarmPower(FarmPowerArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum Backend {
    /// The PyWake-exact wake simulator.
    Wake,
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
}

fn main() {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::new(&cli.log))
        .with_writer(std::io::stderr)
        .init();
    let result = match cli.command {
        Command::FarmPower(args) => farm_power(args),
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
    let Backend::Wake = args.backend;
    let Some(cases_path) = &args.cases else {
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
    let json = file.to_json(&outputs, "wakesteer wake");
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
