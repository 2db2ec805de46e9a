//! What the commands print: each result as the text (or JSON) a person reads, built here so
//! that `main.rs` only parses arguments and calls the library.

use std::fmt::Write as _;
use std::path::Path;

use crate::aep::{Aep, Energy};
use crate::control::dry_run::{predicted_gain, DryRunReport};
use crate::control::replay::Report as ReplayReport;
use crate::dataset::{Manifest, RunReport, Spec};
use crate::error::Result;
use crate::farm::layout::Layout;
use crate::farm::playgen::{LayoutStats, Style};
use crate::farm::turbine::Turbine;
use crate::io::msgs;
use crate::objective::{FarmModel, WindCondition};
use crate::optimise::{FarmOutcome, Optimiser};
use crate::simulate::seeds::{Evaluation, SeedsReport};
use crate::simulate::Summary;
use crate::table::YawTable;
use crate::wake::{RotorAverage, Variant, WakeModel};

/// `farm-power` with no cases: Horns Rev 1 at 8 m/s from the west, each variant and rotor
/// average, unyawed.
pub fn hornsrev1_example(turbine: &Turbine) -> Result<String> {
    let layout: Layout =
        serde_norway::from_str(include_str!("../config/layouts/hornsrev1.yaml"))
            .map_err(|e| crate::Error::invalid("built-in Horns Rev 1 layout", e.to_string()))?;
    let wind = WindCondition::new(8.0, 270.0, 0.06);
    let mut s = format!(
        "Horns Rev 1, {} x {}, ws {} m/s, wd {} deg, TI {}\n",
        layout.len(),
        turbine.name,
        wind.ws,
        wind.wd,
        wind.ti
    );
    let _ = writeln!(
        s,
        "{:<11} {:<7} {:>14} {:>14} {:>8}",
        "variant", "rotor", "farm power MW", "free MW", "eff %"
    );
    for variant in [Variant::Niayifar, Variant::Bastankhah] {
        for ra in [RotorAverage::Gq4x4, RotorAverage::Centre] {
            let model = WakeModel::new(turbine.clone(), variant, ra);
            let r = model
                .prepare(&layout.positions(), wind)?
                .evaluate(&vec![0.0; layout.len()])?;
            let free = turbine.operating_point(wind.ws, 1.0).power * layout.len() as f64;
            crate::error::ensure_finite("farm power", &r.farm_power)?;
            let _ = writeln!(
                s,
                "{:<11} {:<7} {:>14.4} {:>14.4} {:>8.2}",
                variant.as_str(),
                ra.as_str(),
                r.farm_power[0] / 1e6,
                free / 1e6,
                100.0 * r.farm_power[0] / free
            );
        }
    }
    Ok(s)
}

/// One `optimise` run, for its table, its JSON and its figure.
pub struct OptimiseRun<'a> {
    pub layout: &'a Layout,
    pub available: &'a [bool],
    pub wind: WindCondition,
    pub optimiser: &'a Optimiser,
    pub model: &'a dyn FarmModel,
    pub variant: Variant,
    pub rotor_average: RotorAverage,
    pub result: &'a FarmOutcome,
}

impl OptimiseRun<'_> {
    pub fn json(&self) -> serde_json::Value {
        let o = &self.result.outcome;
        serde_json::json!({
            "turbine_ids": self.layout.ids(),
            "yaw": self.result.yaw,
            "available": self.available,
            "farm_power": o.farm_power,
            "baseline_farm_power": o.baseline_farm_power,
            "gain": o.gain(),
            "evaluations": o.evaluations,
            "seconds": o.seconds,
            "history": o.history,
            "optimiser": self.optimiser.name(),
            "backend": self.model.name(),
            "variant": self.variant.as_str(),
            "rotor_average": self.rotor_average.as_str(),
            "wind": self.wind,
        })
    }

    /// The yawed turbines (the others stay at 0) and the totals.
    pub fn table(&self) -> String {
        let (o, w) = (&self.result.outcome, &self.wind);
        let mut s = format!(
            "{}: {} turbines ({} available), ws {} m/s, wd {} deg, TI {}; {} / {} / {}\n",
            self.layout.name,
            self.layout.len(),
            self.available.iter().filter(|a| **a).count(),
            w.ws,
            w.wd,
            w.ti,
            self.model.name(),
            self.variant.as_str(),
            self.rotor_average.as_str()
        );
        let _ = writeln!(s, "{:<8} {:>9}", "turbine", "yaw deg");
        let ids = self.layout.ids();
        for ((id, y), a) in ids.iter().zip(&self.result.yaw).zip(self.available) {
            if *y != 0.0 || !a {
                let note = if *a { "" } else { "  (unavailable)" };
                let _ = writeln!(s, "{id:<8} {y:>9.2}{note}");
            }
        }
        let _ = writeln!(s, "(turbines not listed stay at 0)");
        let _ = writeln!(
            s,
            "{}: farm power {:.4} MW, baseline {:.4} MW, gain {:+.3} %, {} evaluations in {:.2} s",
            self.optimiser.name(),
            o.farm_power / 1e6,
            o.baseline_farm_power / 1e6,
            100.0 * o.gain(),
            o.evaluations,
            o.seconds
        );
        s
    }

    /// The farm with its yawed rotors and the convergence curve, as PNG.
    pub fn save_figure(&self, xy: &[[f64; 2]], path: &Path) -> Result<()> {
        let shown: Vec<f64> = self
            .result
            .yaw
            .iter()
            .zip(self.available)
            .map(|(y, a)| if *a { *y } else { f64::NAN })
            .collect();
        let title = format!(
            "{}: {} at {} m/s, gain {:+.2} %",
            self.layout.name,
            self.optimiser.name(),
            self.wind.ws,
            100.0 * self.result.outcome.gain()
        );
        crate::plot::FarmFigure {
            title: &title,
            xy,
            yaw: &shown,
            wd: Some(self.wind.wd),
            rotor_diameter: self.model.rotor_diameter(),
            history: &self.result.outcome.history,
        }
        .save(path)
    }
}

pub fn layout_made(style: Style, stats: &LayoutStats, turbines: usize, output: &Path) -> String {
    format!(
        "{}: {} turbines, nearest-neighbour spacing {:.2}..{:.2} D (median {:.2}), extent {:.1} D -> {}",
        style.as_str(),
        turbines,
        stats.min_spacing,
        stats.max_spacing,
        stats.median_spacing,
        stats.extent,
        output.display()
    )
}

/// `datagen`'s closing line: `mine` of the dataset's `files` were this shard's.
pub fn dataset_made(spec: &Spec, r: &RunReport, mine: u64, files: u64, output: &Path) -> String {
    format!(
        "{} dataset: {} scenarios, {} samples in {} of {} files -> {} ({:.1} s, {:.1} scenarios/s)",
        spec.kind.as_str(),
        r.scenarios,
        r.manifest.totals.samples,
        mine,
        files,
        output.display(),
        r.seconds,
        r.scenarios as f64 / r.seconds.max(1e-9)
    )
}

pub fn dataset_verified(dir: &Path, m: &Manifest) -> String {
    let splits: Vec<String> = m
        .totals
        .split_samples
        .iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect();
    format!(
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
    )
}

/// `dataset from-recordings` and `from-scada`'s closing lines.
pub fn operation_dataset(output: &Path, b: &crate::dataset::operation::Built) -> String {
    let spec = &b.spec;
    let c = spec.windows;
    let splits: Vec<String> = b
        .split_samples
        .iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect();
    format!(
        "{} windows of {} s kept of {} ({:.1} h of operation): dropped {} with gaps, {} with a turbine down, {} flagged, {} with drives moving\n{} time blocks ({}) -> {}",
        c.kept,
        spec.windowing.average_seconds,
        c.total,
        b.hours,
        c.gaps,
        c.down,
        c.flagged,
        c.moving,
        spec.blocks,
        splits.join(", "),
        output.display()
    )
}

/// `calibrate`'s summary.
pub fn calibration(f: &crate::calibrate::Fit) -> String {
    let c = &f.calibration;
    let held_out = if f.test_after.windows == 0 {
        "no held-out windows: the dataset's test split is empty".to_owned()
    } else {
        format!(
            "held-out windows ({}): farm RMSE {:.2} % uncalibrated -> {:.2} % calibrated \
             (turbine RMSE {:.2} -> {:.2} % of rated)",
            f.test_after.windows,
            f.test_before.farm_rmse_pct,
            f.test_after.farm_rmse_pct,
            f.test_before.turbine_rmse_pct,
            f.test_after.turbine_rmse_pct,
        )
    };
    format!(
        "fitted on {} windows ({} evaluations): turbulence {}, expansion_scale {:.3}, yaw_loss_exponent {:.2}, direction_bias {:+.2} deg\n{held_out}\n",
        f.train_after.windows,
        f.evaluations,
        f.turbulence.as_str(),
        c.expansion_scale,
        c.yaw_loss_exponent,
        c.direction_bias,
    )
}

/// The calibrated objective as a file: what was fitted, then the `objective:` section.
pub fn calibration_yaml(
    f: &crate::calibrate::Fit,
    data: &[std::path::PathBuf],
) -> crate::Result<String> {
    let body = serde_norway::to_string(&f.objective())
        .map_err(|e| crate::Error::invalid("objective", e.to_string()))?;
    let data: Vec<String> = data.iter().map(|d| d.display().to_string()).collect();
    let held_out = if f.test_after.windows == 0 {
        "no held-out windows".to_owned()
    } else {
        format!(
            "held-out farm RMSE {:.2} % -> {:.2} %",
            f.test_before.farm_rmse_pct, f.test_after.farm_rmse_pct
        )
    };
    Ok(format!(
        "# wakesteer calibrate on {}: {} training windows; {held_out}.\n\
         # An `objective:` section of controller.yaml (or `--objective` of simulate and demo).\n{body}",
        data.join(", "),
        f.train_after.windows,
    ))
}

/// `keystore enclave`'s lines: where, and what it may do.
pub fn enclave(name: &str, policy: &crate::ros::keystore::Policy, dir: &Path) -> String {
    let list = |v: &[String]| {
        if v.is_empty() {
            "nothing".to_owned()
        } else {
            v.join(", ")
        }
    };
    format!(
        "enclave {name} in {}\npublishes {}\nsubscribes to {}",
        dir.display(),
        list(&policy.publish),
        list(&policy.subscribe)
    )
}

/// `predict`'s line.
pub fn prediction(s: &crate::calibrate::Score) -> String {
    format!(
        "{} held-out windows: farm RMSE {:.2} % of mean farm power (bias {:+.2} %), turbine RMSE {:.2} % of rated",
        s.windows, s.farm_rmse_pct, s.farm_bias_pct, s.turbine_rmse_pct
    )
}

pub fn dataset_merged(output: &Path, m: &Manifest) -> String {
    format!(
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
    )
}

/// One dry-run decision, `t` seconds after the start.
pub fn decision_line(d: &msgs::Decision, t: f64) -> String {
    format!(
        "decision {} t={:.0}s wd={:.1} ws={:.2} gain={:+.2}% evaluations={}{}",
        d.sequence,
        t,
        d.wind.direction,
        d.wind.speed,
        100.0 * predicted_gain(d),
        d.evaluations,
        if d.fallback.is_empty() {
            String::new()
        } else {
            format!(" fallback: {}", d.fallback)
        }
    )
}

pub fn dry_run_summary(r: &DryRunReport) -> String {
    let (s, c) = (&r.session, &r.session.counters);
    format!(
        "{} decisions ({} fallbacks), mean predicted gain {:+.2} %, invalid messages: {} wind, {} turbine states; recorded {}",
        s.decisions,
        c.fallbacks,
        100.0 * r.mean_gain,
        c.invalid_wind,
        c.invalid_turbines,
        s.files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", ")
    )
}

/// What `demo` and `simulate` print: what was measured, and on what assumption.
pub fn closed_loop_summary(s: &Summary) -> String {
    let mut out = format!(
        "{:.1} sim-minutes in {:.1} s of wall time ({:.0}x real time), {}\n",
        s.sim_seconds / 60.0,
        s.wall_seconds,
        s.speed_up,
        if s.lockstep {
            format!("in lockstep ({} overruns)", s.overruns)
        } else {
            "not in lockstep: the result depends on this machine's speed".to_string()
        }
    );
    let _ = writeln!(
        out,
        "energy with steering {:.4} MWh, without {:.4} MWh: gain {:+.2} %; {:.0} % of 10-minute windows lost over 0.5 %",
        s.energy_steering_mwh,
        s.energy_greedy_mwh,
        100.0 * s.gain,
        100.0 * s.losing_window_share
    );
    let _ = writeln!(
        out,
        "yaw travel {:.1} deg per turbine-hour, {} drive starts (greedy: {:.1}, {})",
        s.yaw_travel_deg_per_turbine_hour,
        s.drive_starts,
        s.greedy_yaw_travel_deg_per_turbine_hour,
        s.greedy_drive_starts
    );
    let _ = writeln!(
        out,
        "{} decisions, {} fallbacks, latency p50 {:.3} s, p99 {:.3} s; invalid messages: {} wind, {} turbine states",
        s.decisions,
        s.fallbacks,
        s.latency_p50_s,
        s.latency_p99_s,
        s.invalid_wind,
        s.invalid_turbine_states
    );
    if let (Some(growth), [first, .., last]) = (s.resident_growth, s.memory.as_slice()) {
        let _ = writeln!(
            out,
            "resident memory after decisions: {:.1}-{:.1} MB in the first hour, {:.1}-{:.1} MB in the last: {:+.1} %",
            first.resident_mb.min,
            first.resident_mb.max,
            last.resident_mb.min,
            last.resident_mb.max,
            100.0 * growth
        );
    }
    if s.rejoins > 0 {
        let _ = writeln!(
            out,
            "the controller heard nothing for a while and joined DDS again {} times",
            s.rejoins
        );
    }
    if s.lost_wind + s.lost_turbine_states > 0 {
        let _ = writeln!(
            out,
            "DDS lost {} wind and {} turbine-state samples before the controller read them",
            s.lost_wind, s.lost_turbine_states
        );
    }
    for f in &s.recordings {
        let _ = writeln!(out, "recorded {}", f.display());
    }
    out
}

/// What `demo --seeds` prints: a line per seed and controller, then the means.
pub fn seeds_summary(r: &SeedsReport) -> String {
    let mut out = format!(
        "{} seeds of {:.0} sim-minutes, direction_std {}°, offline in lockstep\n",
        r.configured.seeds.len(),
        r.minutes,
        r.direction_std
    );
    let w = [&r.configured, &r.compared]
        .iter()
        .map(|e| e.objective.chars().count())
        .max()
        .unwrap_or(0);
    let _ = writeln!(
        out,
        "{:<w$} {:>5} {:>8} {:>8} {:>8} {:>7} {:>9} {:>9}",
        "objective", "seed", "gain %", "travel", "losing", "starts", "decisions", "fallbacks"
    );
    let line = |out: &mut String, e: &Evaluation| {
        for s in &e.seeds {
            let _ = writeln!(
                out,
                "{:<w$} {:>5} {:>+8.2} {:>8.1} {:>7.0}% {:>7} {:>9} {:>9}",
                e.objective,
                s.seed,
                s.mean_gain_pct,
                s.yaw_travel_deg_per_turbine_hour,
                100.0 * s.losing_window_share,
                s.drive_starts,
                s.decisions,
                s.fallbacks
            );
        }
    };
    line(&mut out, &r.configured);
    line(&mut out, &r.compared);
    for e in [&r.configured, &r.compared] {
        let _ = writeln!(
            out,
            "{}: mean gain {:+.2} %, yaw travel {:.1} deg per turbine-hour (greedy {:.1}), {:.1} % of windows losing, {} fallbacks",
            e.objective,
            e.mean_gain_pct,
            e.yaw_travel_deg_per_turbine_hour,
            e.greedy_yaw_travel_deg_per_turbine_hour,
            100.0 * e.losing_window_share,
            e.fallbacks
        );
    }
    out
}

/// The replay's table, one row a decision, and its totals; `seconds` is the replay's wall time.
pub fn replay_table(r: &ReplayReport, seconds: f64) -> String {
    let mw = |p: Option<f64>| p.map_or("-".to_string(), |p| format!("{:.3}", p / 1e6));
    let mut s = format!(
        "{:>5} {:>8} {:>6} {:>5} {:>11} {:>9} {:>9}  {:<10} fallback\n",
        "seq", "t [s]", "wd", "ws", "decided MW", "zero MW", "bound MW", "reproduced"
    );
    for d in &r.per_decision {
        let _ = writeln!(
            s,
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
    let _ = writeln!(
        s,
        "{} messages ({} undecodable); decisions reproduced {}/{}, setpoints {}/{}; {} fallbacks",
        r.messages,
        r.undecodable,
        r.decisions_reproduced,
        r.decisions,
        r.setpoints_reproduced,
        r.setpoints,
        r.fallbacks
    );
    let _ = writeln!(
        s,
        "scored by {}: mean gain over zero yaw {} decided, {} bound ({} evaluations); captured {}",
        r.scoring_model,
        pct(r.mean_gain_decided),
        pct(r.mean_gain_bound),
        r.bound_evaluations,
        r.captured
            .map_or("-".to_string(), |c| format!("{:.1} %", 100.0 * c))
    );
    if let Some(t) = r.steering_travel {
        let _ = writeln!(
            s,
            "steering travel {t:.1} deg per turbine-hour (the setpoints' change of offsets)"
        );
    }
    let _ = writeln!(
        s,
        "replayed in {seconds:.2} s ({:.1} decisions/s{})",
        r.decisions as f64 / seconds,
        if r.bound_evaluations > 0 {
            ", scoring included"
        } else {
            ""
        }
    );
    s
}

/// `aep`: each site sector's energy and the total.
pub fn aep_table(name: &str, a: &Aep, seconds: f64) -> String {
    let steered = a.total.aep_steered_gwh.is_some();
    let uncertainty = a
        .wd_std
        .map_or(String::new(), |s| format!(", each over wd σ {s}°"));
    let mut s = format!(
        "{} ({} sectors): {} flow cases{uncertainty} in {seconds:.2} s\n{:>9} {:>10} {:>13} {:>10}",
        name,
        a.sectors.len(),
        a.flow_cases,
        "sector",
        "AEP GWh",
        "no wakes GWh",
        "wake loss"
    );
    if steered {
        let _ = write!(s, " {:>12} {:>9}", "steered GWh", "uplift");
    }
    s.push('\n');
    let row = |s: &mut String, label: String, e: &Energy| {
        let _ = write!(
            s,
            "{label:>9} {:>10.3} {:>13.3} {:>8.2} %",
            e.aep_gwh,
            e.aep_no_wake_gwh,
            e.wake_loss_pct()
        );
        if let (Some(gwh), Some(pct)) = (e.aep_steered_gwh, e.uplift_pct) {
            let _ = write!(s, " {gwh:>12.3} {pct:>+7.2} %");
        }
        s.push('\n');
    };
    for sector in &a.sectors {
        row(&mut s, format!("{}°", sector.direction), &sector.energy);
    }
    row(&mut s, "total".into(), &a.total);
    s
}

/// `yaw-table`: what was made and where it went.
pub fn table_made(t: &YawTable, output: &Path, seconds: f64) -> String {
    let gains: Vec<f64> = t.bins.iter().map(|b| 100.0 * b.gain).collect();
    let mean = gains.iter().sum::<f64>() / gains.len() as f64;
    let best = t
        .bins
        .iter()
        .max_by(|a, b| a.gain.total_cmp(&b.gain))
        .expect("a validated spec has bins");
    format!(
        "{} bins ({} directions × {} speeds, TI {}{}) in {seconds:.1} s; predicted gain over \
         zero yaw: mean {mean:+.2} %, largest {:+.2} % at {}° {} m/s\nwrote {} and {}\n",
        t.bins.len(),
        t.spec.directions().len(),
        t.spec.speeds.len(),
        t.spec.ti,
        t.spec
            .wd_std
            .map_or(String::new(), |s| format!(", robust over wd σ {s}°")),
        100.0 * best.gain,
        best.wd,
        best.ws,
        output.display(),
        output.with_extension("csv").display()
    )
}
