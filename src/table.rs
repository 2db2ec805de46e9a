//! Yaw tables: a farm's best offsets for each direction × speed bin, as wake steering is
//! deployed in the field (FLORIS's examples, the hycon controllers). [`make`] runs the
//! anytime optimiser on every bin, each warm-started from the bin before it in direction at
//! the same speed; speeds run in parallel, each around the circle from 0°. Finished bins are
//! appended to a progress file as they come, so that an interrupted run resumes where it
//! stopped and ends with the same table.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{read_json, write_file, Error, Result};
use crate::farm::turbine::Turbine;
use crate::limits;
use crate::objective::uncertainty::Uncertain;
use crate::objective::{FarmModel, WindCondition};
use crate::optimise::{self, AnytimeSettings, Budget, Optimiser, Problem};
use crate::wake::{RotorAverage, Turbulence, Variant, WakeModel};

/// The first search window's half-width from the neighbouring bin's offsets [deg]. On Horns
/// Rev 1 at 12 m/s (2,000 evaluations a bin, every degree), the worst of 36 bins reached
/// 93.5 % of a 16,000-evaluation search's gain from the full ±30° window, 99.4 % from ±8° and
/// 99.9 % from ±4°: a degree of wind moves the optimum little, and rounds that gain repeat.
const WARM_WINDOW: f64 = 4.0;

/// What a table is made of: its bins, the wind and the model, and the search per bin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    /// Directions 0, step, … below 360 [deg].
    pub wd_step: f64,
    /// Free-stream speeds [m/s], increasing.
    pub speeds: Vec<f64>,
    /// Ambient turbulence intensity of every bin [-].
    pub ti: f64,
    /// Yaw bounds [deg].
    pub bounds: (f64, f64),
    /// A robust table: each bin maximises the expected power over wd ~ N(bin, σ²) [deg].
    pub wd_std: Option<f64>,
    /// Farm-power evaluations per bin (a robust candidate costs one per direction).
    pub evaluations: u64,
    /// The wake model the bins are optimised on.
    pub variant: Variant,
    pub rotor_average: RotorAverage,
    /// Left out when none, so that tables made before it read and write as they did.
    #[serde(default, skip_serializing_if = "Turbulence::is_none")]
    pub turbulence: Turbulence,
}

/// One bin's offsets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bin {
    pub wd: f64,
    pub ws: f64,
    /// Predicted gain over zero yaw [-] (expected, in a robust table).
    pub gain: f64,
    /// Offset per turbine [deg], in the layout's order.
    pub yaw: Vec<f64>,
}

/// A finished table: bins direction-major (all speeds of 0°, then of the next direction).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct YawTable {
    pub turbine_ids: Vec<String>,
    pub spec: TableSpec,
    pub bins: Vec<Bin>,
}

impl TableSpec {
    pub fn validate(&self) -> Result<()> {
        crate::aep::FlowCases {
            wd_step: self.wd_step,
            speeds: self.speeds.clone(),
            ti: Some(self.ti),
            wd_std: None,
        }
        .validate()?;
        optimise::check_bounds(self.bounds.0, self.bounds.1)?;
        if let Some(std) = self.wd_std {
            limits::DIRECTION_STD.check("wd_std", std)?;
        }
        limits::check_count("evaluations", self.evaluations, 1, limits::MAX_EVALUATIONS)
    }

    pub fn directions(&self) -> Vec<f64> {
        crate::aep::directions(self.wd_step)
    }

    /// The number of bins: directions × speeds.
    pub fn bin_count(&self) -> usize {
        crate::aep::direction_count(self.wd_step) * self.speeds.len()
    }
}

/// Refuses, before any work, a table output that cannot be written: it must be a `.json`
/// file (its CSV goes beside it) in an existing folder.
pub fn check_output(path: &Path) -> Result<()> {
    if path.extension().and_then(|e| e.to_str()) != Some("json") {
        return Err(Error::Parse {
            path: path.to_owned(),
            reason: "a yaw table is written as .json (its .csv beside it)".into(),
        });
    }
    crate::error::check_output(path)?;
    crate::error::check_output(&path.with_extension("csv"))
}

/// Where the bins finished so far are kept: beside the table, `.NAME.progress`, its first
/// line the spec and turbine ids (JSON), then one bin a line.
pub fn progress_path(output: &Path) -> PathBuf {
    let name = output
        .file_name()
        .map_or("table".into(), |n| n.to_string_lossy());
    output.with_file_name(format!(".{name}.progress"))
}

#[derive(Serialize, Deserialize, PartialEq)]
struct ProgressHeader {
    turbine_ids: Vec<String>,
    spec: TableSpec,
}

/// Makes the table of `turbine`s `ids` at `xy`, resuming from `progress` when it holds
/// bins of the same spec and farm. Each bin starts from the bin before it in direction, or
/// from `seed`'s offsets at the same bin when one is given (a robust table from the
/// deterministic one: the search keeps the best of what it tries, the seed and zero yaw
/// among them). `done(k)` is told the number of bins finished.
pub fn make(
    turbine: &Turbine,
    ids: &[String],
    xy: &[[f64; 2]],
    spec: &TableSpec,
    seed: Option<&YawTable>,
    progress: &Path,
    done: &(dyn Fn(usize) + Sync),
) -> Result<YawTable> {
    spec.validate()?;
    if let Some(seed) = seed {
        seed.check_seed_for(spec, ids)?;
    }
    let model = &WakeModel::new(turbine.clone(), spec.variant, spec.rotor_average)
        .with_turbulence(spec.turbulence)?;
    let header = ProgressHeader {
        turbine_ids: ids.to_vec(),
        spec: spec.clone(),
    };
    let Progress {
        bins: finished,
        kept,
    } = read_progress(progress, &header)?;
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(progress)
        .map_err(Error::io(progress))?;
    // A cut-off line would run into the next one appended.
    file.set_len(kept).map_err(Error::io(progress))?;
    let log = Mutex::new(std::io::BufWriter::new(file));
    if kept == 0 {
        let line = serde_json::to_string(&header).expect("serialisable");
        append(&log, &line, progress)?;
    }
    let directions = spec.directions();
    let optimiser = Optimiser::Anytime(AnytimeSettings {
        warm_window: Some(WARM_WINDOW),
        ..AnytimeSettings::default()
    });
    let count = std::sync::atomic::AtomicUsize::new(finished.len());
    done(finished.len());
    let chains: Vec<Vec<Bin>> = spec
        .speeds
        .par_iter()
        .enumerate()
        .map(|(s, &ws)| {
            let mut chain: Vec<Bin> = Vec::with_capacity(directions.len());
            for (d, &wd) in directions.iter().enumerate() {
                if let Some(bin) = finished.get(&key(wd, ws)) {
                    chain.push(bin.clone());
                    continue;
                }
                let warm = match seed {
                    Some(seed) => Some(seed.bin(d, s).yaw.as_slice()),
                    None => chain.last().map(|b| b.yaw.as_slice()),
                };
                let bin = optimise_bin(model, xy, spec, &optimiser, wd, ws, warm)?;
                append(
                    &log,
                    &serde_json::to_string(&bin).expect("serialisable"),
                    progress,
                )?;
                done(count.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                chain.push(bin);
            }
            Ok(chain)
        })
        .collect::<Result<_>>()?;
    // Direction-major, whichever chain finished first.
    let bins = (0..directions.len())
        .flat_map(|d| chains.iter().map(move |c| c[d].clone()))
        .collect();
    Ok(YawTable {
        turbine_ids: ids.to_vec(),
        spec: spec.clone(),
        bins,
    })
}

/// One bin: the anytime optimiser within the spec's budget, from `warm`.
fn optimise_bin(
    model: &WakeModel,
    xy: &[[f64; 2]],
    spec: &TableSpec,
    optimiser: &Optimiser,
    wd: f64,
    ws: f64,
    warm: Option<&[f64]>,
) -> Result<Bin> {
    let wind = WindCondition::new(ws, wd, spec.ti);
    let robust;
    let objective: &dyn FarmModel = match spec.wd_std {
        Some(std) => {
            robust = Uncertain::new(model, std, crate::objective::uncertainty::DEFAULT_SPACING)?;
            &robust
        }
        None => model,
    };
    let prepared = objective.prepare(xy, wind)?;
    let problem = Problem {
        objective: prepared.as_ref(),
        xy,
        wd,
        rotor_diameter: objective.rotor_diameter(),
        bounds: spec.bounds,
        free: None,
    };
    let budget = Budget {
        evaluations: Some(spec.evaluations),
        seconds: None,
    };
    let outcome = optimiser.run(&problem, budget, warm, false)?;
    Ok(Bin {
        wd,
        ws,
        gain: outcome.gain(),
        yaw: outcome.yaw,
    })
}

/// A bin's identity in the progress file: its direction and speed, to the bit.
fn key(wd: f64, ws: f64) -> (u64, u64) {
    (wd.to_bits(), ws.to_bits())
}

fn append(log: &Mutex<std::io::BufWriter<std::fs::File>>, line: &str, path: &Path) -> Result<()> {
    let mut w = log.lock().expect("a writer never panics holding it");
    writeln!(w, "{line}")
        .and_then(|()| w.flush())
        .map_err(Error::io(path))
}

/// What a progress file holds for `header`: its bins, and how many of its bytes are whole
/// lines worth keeping (0 when there is no file, or not even its header survived). A file
/// for another farm or spec is refused rather than overwritten: it is someone's hours of
/// work. A line cut short by an interruption, and anything after it, is dropped (those bins
/// are made again).
fn read_progress(path: &Path, header: &ProgressHeader) -> Result<Progress> {
    let mut bins = HashMap::new();
    if !path.exists() {
        return Ok(Progress { bins, kept: 0 });
    }
    let text = std::fs::read_to_string(path).map_err(Error::io(path))?;
    // Only lines ended by a newline are whole.
    let mut lines = text.split_inclusive('\n').filter(|l| l.ends_with('\n'));
    let Some(first) = lines.next() else {
        // Nothing whole: the start of this header, cut off, or somebody else's file.
        let ours = serde_json::to_string(header).expect("serialisable");
        if !ours.starts_with(&text) {
            return Err(Error::Parse {
                path: path.to_owned(),
                reason: "not a yaw-table progress file for this table: remove it".into(),
            });
        }
        return Ok(Progress { bins, kept: 0 });
    };
    let theirs: ProgressHeader = serde_json::from_str(first).map_err(|e| Error::Parse {
        path: path.to_owned(),
        reason: format!("not a yaw-table progress file: {e}"),
    })?;
    if &theirs != header {
        return Err(Error::Parse {
            path: path.to_owned(),
            reason: "holds bins of another farm or spec: remove it to start afresh".into(),
        });
    }
    let mut kept = first.len();
    for line in lines {
        match serde_json::from_str::<Bin>(line) {
            Ok(bin) if bin.yaw.len() == header.turbine_ids.len() => {
                bins.insert(key(bin.wd, bin.ws), bin);
                kept += line.len();
            }
            _ => break,
        }
    }
    Ok(Progress {
        bins,
        kept: kept as u64,
    })
}

/// The bins read back, by [`key`], and the bytes of whole lines they came from.
struct Progress {
    bins: HashMap<(u64, u64), Bin>,
    kept: u64,
}

impl YawTable {
    /// The table as CSV: `wd,ws,gain_pct`, then one column per turbine id, a row per bin.
    pub fn to_csv(&self) -> String {
        let mut s = format!("wd,ws,gain_pct,{}\n", self.turbine_ids.join(","));
        for b in &self.bins {
            let yaw: Vec<String> = b.yaw.iter().map(f64::to_string).collect();
            s += &format!("{},{},{},{}\n", b.wd, b.ws, 100.0 * b.gain, yaw.join(","));
        }
        s
    }

    /// Writes the table as JSON to `path` ([`check_output`]) and as CSV beside it (the
    /// same name, `.csv`).
    pub fn save(&self, path: &Path) -> Result<()> {
        check_output(path)?;
        write_file(
            path,
            serde_json::to_string_pretty(self).expect("serialisable"),
        )?;
        write_file(&path.with_extension("csv"), self.to_csv())
    }

    pub fn load(path: &Path) -> Result<Self> {
        let table: YawTable = read_json(path)?;
        table.validate().map_err(|e| e.within(path.display()))?;
        Ok(table)
    }

    /// The spec, and one bin for each of its directions × speeds, in order, each with a
    /// yaw per turbine within the bounds.
    pub fn validate(&self) -> Result<()> {
        self.spec.validate()?;
        let directions = self.spec.directions();
        let speeds = &self.spec.speeds;
        if self.bins.len() != directions.len() * speeds.len() {
            return Err(Error::invalid(
                "bins",
                format!(
                    "{} bins for {} directions × {} speeds",
                    self.bins.len(),
                    directions.len(),
                    speeds.len()
                ),
            ));
        }
        let (lo, hi) = self.spec.bounds;
        for (k, b) in self.bins.iter().enumerate() {
            let (wd, ws) = (directions[k / speeds.len()], speeds[k % speeds.len()]);
            if b.wd != wd || b.ws != ws {
                return Err(Error::invalid(
                    format!("bins[{k}]"),
                    format!("is {}° {} m/s where {wd}° {ws} m/s belongs", b.wd, b.ws),
                ));
            }
            if b.yaw.len() != self.turbine_ids.len() {
                return Err(Error::invalid(
                    format!("bins[{k}].yaw"),
                    format!(
                        "{} offsets for {} turbines",
                        b.yaw.len(),
                        self.turbine_ids.len()
                    ),
                ));
            }
            for (i, &y) in b.yaw.iter().enumerate() {
                limits::Interval::closed(lo, hi).check(format!("bins[{k}].yaw[{i}]"), y)?;
            }
        }
        Ok(())
    }

    /// Each bin's predicted gain over direction × speed, to the PNG at `path`.
    pub fn plot(&self, path: &Path) -> Result<()> {
        let gains: Vec<f64> = self.bins.iter().map(|b| 100.0 * b.gain).collect();
        crate::plot::BinMapFigure {
            title: "predicted gain over zero yaw",
            directions: &self.spec.directions(),
            speeds: &self.spec.speeds,
            values: &gains,
            unit: "%",
        }
        .save(path)
    }

    /// The offsets of bin (direction `d`, speed `s`).
    pub fn bin(&self, d: usize, s: usize) -> &Bin {
        &self.bins[d * self.spec.speeds.len() + s]
    }

    /// The offsets for wind `ws` from `wd`: bilinear between the four bins around it,
    /// direction wrapping at 360°; zero outside the table's speeds, where it was not made
    /// to steer.
    pub fn offsets(&self, wd: f64, ws: f64) -> Vec<f64> {
        let n = self.turbine_ids.len();
        let speeds = &self.spec.speeds;
        let (s0, s1, fs) = match speeds.iter().position(|&s| s >= ws) {
            Some(0) if speeds[0] == ws => (0, 0, 0.0),
            Some(0) | None => return vec![0.0; n],
            Some(j) => (j - 1, j, (ws - speeds[j - 1]) / (speeds[j] - speeds[j - 1])),
        };
        let count = crate::aep::direction_count(self.spec.wd_step);
        let x = wd.rem_euclid(360.0) / self.spec.wd_step;
        let d0 = x.floor() as usize % count;
        let (d1, fd) = ((d0 + 1) % count, x - x.floor());
        let corners = [
            (d0, s0, (1.0 - fd) * (1.0 - fs)),
            (d0, s1, (1.0 - fd) * fs),
            (d1, s0, fd * (1.0 - fs)),
            (d1, s1, fd * fs),
        ];
        (0..n)
            .map(|i| {
                corners
                    .iter()
                    .map(|&(d, s, w)| w * self.bin(d, s).yaw[i])
                    .sum()
            })
            .collect()
    }

    /// Refuses a table as the seed of one of `spec` for turbines `ids` unless it has the same
    /// bins and turbines and its offsets lie within `spec`'s bounds.
    pub fn check_seed_for(&self, spec: &TableSpec, ids: &[String]) -> Result<()> {
        self.check_farm(ids)?;
        let s = &self.spec;
        if s.wd_step != spec.wd_step || s.speeds != spec.speeds {
            return Err(Error::invalid(
                "seed table",
                format!(
                    "its bins (every {}°, speeds {:?}) are not this table's (every {}°, {:?})",
                    s.wd_step, s.speeds, spec.wd_step, spec.speeds
                ),
            ));
        }
        let (lo, hi) = spec.bounds;
        if s.bounds.0 < lo || s.bounds.1 > hi {
            return Err(Error::invalid(
                "seed table",
                format!(
                    "made within [{}, {}]°, outside this table's bounds [{lo}, {hi}]°",
                    s.bounds.0, s.bounds.1
                ),
            ));
        }
        Ok(())
    }

    /// Refuses a table made for other turbines than `ids` (in that order), saying which.
    pub fn check_farm(&self, ids: &[String]) -> Result<()> {
        if self.turbine_ids.len() != ids.len() {
            return Err(Error::invalid(
                "yaw table",
                format!(
                    "{} turbines, the farm {}",
                    self.turbine_ids.len(),
                    ids.len()
                ),
            ));
        }
        match self.turbine_ids.iter().zip(ids).position(|(a, b)| a != b) {
            Some(i) => Err(Error::invalid(
                "yaw table",
                format!(
                    "turbine {} is {:?}, the farm's is {:?}",
                    i, self.turbine_ids[i], ids[i]
                ),
            )),
            None => Ok(()),
        }
    }
}
