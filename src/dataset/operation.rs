//! Datasets from a farm's own operation: the controller's recordings (`dataset
//! from-recordings`) or an operator's SCADA export (`dataset from-scada`), in the format of
//! [`super`] so that `dataset verify` and `train` take them unchanged (docs/datasets.md).
//!
//! A sample is one averaging window: the wind as the controller measured it (never a
//! simulation's truth), each turbine's mean measured yaw offset and power. A window is
//! dropped when a yaw drive may be moving (recordings: the commanded offsets followed at the
//! drives' nominal rate, plus a settling time, or a turbine's measured offset moving against
//! the farm's median; SCADA: a row flagged as yawing), when a turbine is down or flagged, or
//! when messages are missing. A scenario is a contiguous time block; blocks are split by
//! [`block_split`], so neighbouring windows share a split and no block is in two.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::control::replay::Recording;
use crate::error::{Error, Result};
use crate::farm::layout::Layout;
use crate::farm::playgen::Style;
use crate::farm::turbine::Turbine;
use crate::io::msgs;
use crate::io::record::from_cdr;
use crate::io::staged::StagedDir;
use crate::limits::{self, Interval};
use crate::objective::{circular_mean_std, WindCondition};
use crate::optimise::wake_cone_distance;

use super::{encode, write_file, Manifest, Sample, Source};

/// Time blocks per part file.
pub const BLOCKS_PER_FILE: u64 = 1000;

/// Where an operation dataset came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    /// The controller's MCAP recordings.
    Recordings,
    /// An operator's SCADA table.
    Scada,
}

/// Everything that determines an operation dataset's contents, and what its making dropped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperationSpec {
    pub source: Origin,
    /// The input files, as given, with their SHA-256.
    pub inputs: Vec<(String, String)>,
    /// The farm's turbine ids, in layout order (every sample lists them in this order).
    pub turbine_ids: Vec<String>,
    pub turbine: Turbine,
    pub windowing: Windowing,
    /// Time blocks with at least one window kept: the scenarios.
    pub blocks: u64,
    pub windows: WindowCounts,
}

/// The windows seen, kept and dropped (a window dropped for several reasons counts under the
/// first of: gaps, down, flagged, moving).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowCounts {
    pub total: u64,
    pub kept: u64,
    pub gaps: u64,
    pub down: u64,
    pub flagged: u64,
    pub moving: u64,
}

impl OperationSpec {
    pub fn validate(&self) -> Result<()> {
        self.turbine.validate()?;
        self.windowing.validate()?;
        limits::check_count(
            "turbine_ids",
            self.turbine_ids.len() as u64,
            1,
            limits::MAX_TURBINES,
        )?;
        limits::check_count("blocks", self.blocks, 1, limits::MAX_SCENARIOS)
    }
}

/// Averaging windows: a second to a day.
pub const AVERAGE_SECONDS: Interval = Interval::closed(1.0, 86_400.0);
/// Time blocks: a minute to a year.
pub const BLOCK_SECONDS: Interval = Interval::closed(60.0, 366.0 * 86_400.0);

/// The split of time block `b`: of every ten consecutive blocks, the first eight train, the
/// ninth validates and the tenth tests, so every split samples the whole campaign.
pub fn block_split(b: u64) -> u8 {
    match b % 10 {
        0..=7 => 0,
        8 => 1,
        _ => 2,
    }
}

/// How windows are made.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Windowing {
    pub average_seconds: f64,
    pub block_seconds: f64,
    /// Recordings: the yaw drives' rate [deg/s], to tell from the commanded offsets how long
    /// the drives move.
    pub yaw_rate: f64,
    /// Recordings: a window is dropped unless the drives stood still from this long before it.
    pub settle_seconds: f64,
    pub style: Style,
}

impl Windowing {
    pub fn validate(&self) -> Result<()> {
        AVERAGE_SECONDS.check("average_seconds", self.average_seconds)?;
        BLOCK_SECONDS.check("block_seconds", self.block_seconds)?;
        limits::NON_NEGATIVE.check("settle_seconds", self.settle_seconds)?;
        limits::POSITIVE.check("yaw_rate", self.yaw_rate)?;
        if self.block_seconds < self.average_seconds {
            return Err(Error::invalid(
                "block_seconds",
                format!(
                    "{} s is shorter than one averaging window, {} s",
                    self.block_seconds, self.average_seconds
                ),
            ));
        }
        Ok(())
    }
}

impl Default for Windowing {
    fn default() -> Self {
        Windowing {
            average_seconds: 60.0,
            block_seconds: 1800.0,
            yaw_rate: 0.3,
            settle_seconds: 30.0,
            style: Style::Grid,
        }
    }
}

/// When the yaw drives move, as the commanded offsets and a nominal yaw rate tell: each drive
/// follows its command at `rate`, from rest at zero offset.
#[derive(Debug, Clone, Default)]
struct Drives {
    position: Vec<f64>,
    command: Vec<f64>,
    /// Time of the last command [s].
    since: Option<f64>,
    /// [start, end) of each move [s].
    moves: Vec<(f64, f64)>,
}

impl Drives {
    /// The drives at `t` take `command`.
    fn command(&mut self, t: f64, command: Vec<f64>, rate: f64) {
        if let Some(since) = self.since {
            let reach = rate * (t - since).max(0.0);
            let mut longest: f64 = 0.0;
            for (p, c) in self.position.iter_mut().zip(&self.command) {
                let gap = c - *p;
                longest = longest.max(gap.abs());
                *p += gap.clamp(-reach, reach);
            }
            if longest > OFFSET_CHANGE {
                self.moves.push((since, since + longest / rate));
            }
        } else {
            self.position = vec![0.0; command.len()];
        }
        self.command = command;
        self.since = Some(t);
    }

    /// Ends the record at `t`.
    fn finish(&mut self, t: f64, rate: f64) {
        let command = self.command.clone();
        self.command(t, command, rate);
    }

    /// Whether a drive moved in [start − settle, end).
    fn moved(&self, start: f64, end: f64, settle: f64) -> bool {
        self.moves
            .iter()
            .any(|&(a, b)| a < end && b > start - settle)
    }
}

/// One kept window: its start [s], measured wind, and per turbine the mean measured yaw
/// offset [deg] and power [W].
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    /// Which input session (recordings of one session, or one SCADA table).
    pub session: usize,
    pub start: f64,
    pub wind: WindCondition,
    pub yaw: Vec<f64>,
    pub power: Vec<f64>,
}

/// Running sums of one window.
#[derive(Debug, Clone, Default)]
struct Sums {
    wind: u64,
    ws: f64,
    wd: Vec<f64>,
    ti: f64,
    states: u64,
    yaw: Vec<f64>,
    power: Vec<f64>,
    down: bool,
    /// A message lacked a turbine, or carried a non-finite value.
    incomplete: bool,
    /// Per turbine, the least and most of its offset less the farm's median offset [deg]:
    /// the wind's swing is common to all, so this moves only when the turbine's drive does.
    relative: Vec<(f64, f64)>,
}

impl Sums {
    /// Whether a drive moved against the others by more than [`RELATIVE_MOVE`].
    fn moved(&self) -> bool {
        self.relative.iter().any(|(lo, hi)| hi - lo > RELATIVE_MOVE)
    }
}

/// A farm's operation as windows, in time order within each session.
#[derive(Debug, Clone, PartialEq)]
pub struct Operation {
    pub layout: Layout,
    pub turbine: Turbine,
    pub windows: Vec<Window>,
    pub counts: WindowCounts,
}

/// Recordings of one session, in order.
struct Session<'a> {
    recordings: Vec<&'a Recording>,
}

/// Reads recordings (files of one or more sessions of one farm) into windows.
pub fn windows_from_recordings(recordings: &[Recording], w: &Windowing) -> Result<Operation> {
    let first = recordings
        .first()
        .ok_or_else(|| Error::invalid("recordings", "none given"))?;
    let farm = &first.farm;
    let mut sessions: Vec<Session> = Vec::new();
    for r in recordings {
        if r.farm.layout != farm.layout || r.farm.turbine != farm.turbine {
            return Err(Error::invalid(
                "recordings",
                format!(
                    "{} is of another farm than {}",
                    r.path.display(),
                    first.path.display()
                ),
            ));
        }
        // Files of one session follow one another in time; anything else starts a new one.
        let follows = |s: &Session| {
            let last = s.recordings.last().expect("a session has a file");
            s.recordings[0].session == r.session
                && r.messages.first().map(|m| m.log_time)
                    >= last.messages.last().map(|m| m.log_time)
        };
        match sessions.last_mut() {
            Some(s) if follows(s) => s.recordings.push(r),
            _ => sessions.push(Session {
                recordings: vec![r],
            }),
        }
    }
    let index = farm.layout.index();
    let n = farm.layout.len();
    let a = w.average_seconds;
    let mut out = Vec::new();
    let mut counts = WindowCounts::default();
    for (k, s) in sessions.iter().enumerate() {
        let topics = &s.recordings[0].config.topics;
        let mut sums: BTreeMap<i64, Sums> = BTreeMap::new();
        let mut drives = Drives::default();
        let mut last = 0.0;
        let (mut wind_times, mut state_times) = (Vec::new(), Vec::new());
        for m in s.recordings.iter().flat_map(|r| &r.messages) {
            let t = m.log_time as f64 / 1e9;
            last = t;
            let slot = (t / a).floor() as i64;
            if m.topic == topics.wind_condition {
                let Ok(msg) = from_cdr::<msgs::WindCondition>(&m.data) else {
                    continue;
                };
                let wind = WindCondition::new(msg.speed, msg.direction, msg.turbulence_intensity);
                if wind.validate().is_err() {
                    continue;
                }
                wind_times.push(t);
                let e = sums.entry(slot).or_default();
                e.wind += 1;
                e.ws += wind.ws;
                e.wd.push(wind.wd);
                e.ti += wind.ti;
            } else if m.topic == topics.turbine_states {
                let Ok(msg) = from_cdr::<msgs::TurbineStates>(&m.data) else {
                    continue;
                };
                state_times.push(t);
                let e = sums.entry(slot).or_default();
                if e.yaw.is_empty() {
                    (e.yaw, e.power) = (vec![0.0; n], vec![0.0; n]);
                }
                e.states += 1;
                let mut seen = vec![false; n];
                let mut offsets = vec![f64::NAN; n];
                for ts in &msg.turbines {
                    let Some(&i) = index.get(ts.turbine_id.as_str()) else {
                        e.incomplete = true;
                        continue;
                    };
                    seen[i] = true;
                    e.down |= !ts.available;
                    if !(ts.yaw_offset.is_finite() && ts.power.is_finite()) {
                        e.incomplete = true;
                        continue;
                    }
                    e.yaw[i] += ts.yaw_offset;
                    e.power[i] += ts.power;
                    offsets[i] = ts.yaw_offset;
                }
                e.incomplete |= seen.contains(&false);
                if !e.incomplete {
                    let mut sorted = offsets.clone();
                    sorted.sort_by(f64::total_cmp);
                    let m = crate::farm::playgen::median(&sorted);
                    if e.relative.is_empty() {
                        e.relative = vec![(f64::INFINITY, f64::NEG_INFINITY); n];
                    }
                    for (r, y) in e.relative.iter_mut().zip(&offsets) {
                        *r = (r.0.min(y - m), r.1.max(y - m));
                    }
                }
            } else if m.topic == topics.yaw_setpoints {
                let Ok(sp) = from_cdr::<msgs::YawSetpoints>(&m.data) else {
                    continue;
                };
                let mut command = if drives.command.is_empty() {
                    vec![0.0; n]
                } else {
                    drives.command.clone()
                };
                for (id, y) in sp.turbine_ids.iter().zip(&sp.yaw_offset) {
                    if let Some(&i) = index.get(id.as_str()) {
                        command[i] = *y;
                    }
                }
                drives.command(t, command, w.yaw_rate);
            }
        }
        drives.finish(last, w.yaw_rate);
        let expected = |times: &[f64]| a / median_interval(times).unwrap_or(a);
        let (wind_expected, states_expected) = (expected(&wind_times), expected(&state_times));
        for (&slot, e) in &sums {
            let start = slot as f64 * a;
            counts.total += 1;
            let moving = drives.moved(start, start + a, w.settle_seconds) || e.moved();
            let reason = if (e.wind as f64) < COVERAGE * wind_expected
                || (e.states as f64) < COVERAGE * states_expected
                || e.incomplete
            {
                &mut counts.gaps
            } else if e.down {
                &mut counts.down
            } else if moving {
                &mut counts.moving
            } else {
                counts.kept += 1;
                let Some((wd, _)) = circular_mean_std(e.wd.iter().copied()) else {
                    continue;
                };
                let (nw, ns) = (e.wind as f64, e.states as f64);
                out.push(Window {
                    session: k,
                    start,
                    wind: WindCondition::new(e.ws / nw, wd, e.ti / nw),
                    yaw: e.yaw.iter().map(|y| y / ns).collect(),
                    power: e.power.iter().map(|p| p / ns).collect(),
                });
                continue;
            };
            *reason += 1;
        }
    }
    Ok(Operation {
        layout: farm.layout.clone(),
        turbine: farm.turbine.clone(),
        windows: out,
        counts,
    })
}

/// A drive this close to its command [deg] stands.
const OFFSET_CHANGE: f64 = 0.1;
/// A drive that moved this much more than the farm's median in a window [deg] moved more
/// than a yaw controller's deadband step of following the wind (a few degrees, which the
/// window's means absorb; a whole farm of drives makes such steps every minute).
const RELATIVE_MOVE: f64 = 5.0;
/// A window needs this share of the messages its session's cadence gives.
const COVERAGE: f64 = 0.9;

/// The median time between consecutive messages [s].
fn median_interval(times: &[f64]) -> Option<f64> {
    let mut d: Vec<f64> = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).copied()
}

/// The wind speed at which `turbine` makes a power [m/s] by its power curve: the speed a
/// SCADA analysis infers from power (the rated speed at or above rated power). Operation
/// datasets store it as `ws_eff`; nothing trains on it. The rated speed is found once.
pub fn power_equivalent_speed(turbine: &Turbine) -> impl Fn(f64) -> f64 + '_ {
    let (lo, hi) = turbine.speed_range();
    let rated = turbine.rated_power();
    // The lowest speed reaching rated power bounds the monotone part of the curve.
    let (_, rated_speed) = bisect(lo, hi, |u| turbine.power(u) >= rated * (1.0 - 1e-9));
    move |power| {
        if power >= rated {
            return rated_speed;
        }
        let (a, b) = bisect(lo, rated_speed, |u| turbine.power(u) >= power);
        0.5 * (a + b)
    }
}

/// [a, b] narrowed 60 times around where `reached` starts to hold (it holds at b).
fn bisect(mut a: f64, mut b: f64, reached: impl Fn(f64) -> bool) -> (f64, f64) {
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if reached(m) {
            b = m;
        } else {
            a = m;
        }
    }
    (a, b)
}

/// What `from-recordings` and `from-scada` report.
#[derive(Debug, Clone, PartialEq)]
pub struct Built {
    pub spec: OperationSpec,
    /// Samples per split, by name.
    pub split_samples: BTreeMap<String, u64>,
    pub hours: f64,
}

/// Writes `windows` of one farm as a dataset in `dir`: one scenario per time block with a
/// window kept, numbered in time order.
pub fn write(
    dir: &Path,
    origin: Origin,
    inputs: &[PathBuf],
    op: &Operation,
    w: &Windowing,
) -> Result<Built> {
    let Operation {
        layout,
        turbine,
        windows,
        counts,
    } = op;
    let counts = *counts;
    if windows.is_empty() {
        return Err(Error::invalid(
            "windows",
            format!(
                "none of the {} windows was kept ({} with gaps, {} with a turbine down, {} flagged, {} with drives moving)",
                counts.total, counts.gaps, counts.down, counts.flagged, counts.moving
            ),
        ));
    }
    let inputs = inputs
        .iter()
        .map(|p| {
            let bytes = crate::error::read_bytes(p)?;
            Ok((p.display().to_string(), super::sha256(&bytes)))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut xy = layout.positions();
    crate::farm::playgen::centre(&mut xy);
    let ws_eff = power_equivalent_speed(turbine);
    let mut samples = Vec::with_capacity(windows.len());
    let mut block: Option<(usize, i64)> = None;
    let mut scenario = 0u64;
    for win in windows {
        let b = (win.session, (win.start / w.block_seconds).floor() as i64);
        match block {
            None => {}
            Some(prev) if prev == b => {}
            Some(_) => scenario += 1,
        }
        block = Some(b);
        samples.push(Sample {
            scenario,
            style: w.style,
            wind: win.wind,
            xy: xy.clone(),
            yaw: win.yaw.clone(),
            power: win.power.clone(),
            ws_eff: win.power.iter().map(|p| ws_eff(*p)).collect(),
            farm_power: win.power.iter().sum(),
        });
    }
    let spec = OperationSpec {
        source: origin,
        inputs,
        turbine_ids: layout.ids(),
        turbine: turbine.clone(),
        windowing: *w,
        blocks: scenario + 1,
        windows: counts,
    };
    spec.validate()?;
    let source = Source::Operation(spec.clone());
    let split = source.splits();
    let staged = StagedDir::new(dir)?;
    let mut entries = Vec::new();
    for file in 0..source.n_files() {
        let range = source.file_scenarios(file);
        let part: Vec<Sample> = samples
            .iter()
            .filter(|s| range.contains(&s.scenario))
            .cloned()
            .collect();
        let (bytes, entry) = encode(&source, file, &part, &split)?;
        write_file(&staged.path().join(&entry.name), &bytes)?;
        entries.push(entry);
    }
    let manifest = Manifest::new(source, entries);
    manifest.save(staged.path())?;
    staged.commit()?;
    Ok(Built {
        spec,
        split_samples: manifest.totals.split_samples,
        hours: windows.len() as f64 * w.average_seconds / 3600.0,
    })
}

/// `dataset from-recordings`: the windows of `paths` (MCAP files of the controller's
/// sessions on one farm) as a dataset in `dir`.
pub fn from_recordings(paths: &[PathBuf], w: &Windowing, dir: &Path) -> Result<Built> {
    w.validate()?;
    crate::error::check_distinct_files("recordings", paths.iter().map(PathBuf::as_path))?;
    let recordings = paths
        .iter()
        .map(|p| Recording::read(p))
        .collect::<Result<Vec<_>>>()?;
    let op = windows_from_recordings(&recordings, w)?;
    write(dir, Origin::Recordings, paths, &op, w)
}

/// The columns of a SCADA table (docs/datasets.md): one row per turbine and window.
const SCADA_COLUMNS: [&str; 5] = ["time", "turbine", "wind_speed", "wind_direction", "status"];

/// SCADA status codes: what a row says of its turbine over the window.
const STATUS_NORMAL: u8 = 0;
const STATUS_DOWN: u8 = 1;
const STATUS_FLAGGED: u8 = 2;
const STATUS_YAWING: u8 = 3;

/// Where each column of a SCADA table is.
struct ScadaColumns {
    time: usize,
    turbine: usize,
    /// The power column and its factor to W.
    power: (usize, f64, &'static str),
    wind_speed: usize,
    wind_direction: usize,
    /// The yaw offset column, or the nacelle position's (offset = direction − position).
    yaw: (usize, bool),
    status: usize,
    ti: Option<usize>,
}

impl ScadaColumns {
    fn of(header: &csv::StringRecord) -> std::result::Result<Self, String> {
        let find = |name: &str| header.iter().position(|h| h == name);
        let need = |name: &str| find(name).ok_or_else(|| format!("line 1: no column {name:?}"));
        let power = match (find("power_kw"), find("power_mw")) {
            (Some(i), None) => (i, 1e3, "power_kw"),
            (None, Some(i)) => (i, 1e6, "power_mw"),
            (Some(_), Some(_)) => return Err("line 1: both power_kw and power_mw".into()),
            (None, None) if find("power").is_some() => {
                return Err(
                    "line 1: column \"power\" names no unit: call it power_kw or power_mw".into(),
                )
            }
            (None, None) => return Err("line 1: no column \"power_kw\" (or \"power_mw\")".into()),
        };
        let yaw = match (find("yaw_offset"), find("nacelle_position")) {
            (Some(i), None) => (i, false),
            (None, Some(i)) => (i, true),
            (Some(_), Some(_)) => {
                return Err("line 1: give yaw_offset or nacelle_position, not both".into())
            }
            (None, None) => {
                return Err("line 1: no column \"yaw_offset\" (or \"nacelle_position\")".into())
            }
        };
        let [time, turbine, wind_speed, wind_direction, status] = SCADA_COLUMNS.map(need);
        Ok(ScadaColumns {
            time: time?,
            turbine: turbine?,
            power,
            wind_speed: wind_speed?,
            wind_direction: wind_direction?,
            yaw,
            status: status?,
            ti: find("ti"),
        })
    }
}

/// A time as seconds since the epoch: a number of seconds, or ISO 8601 / RFC 3339 in UTC
/// (`2024-01-01T00:10:00Z`, `2024-01-01 00:10:00`).
fn parse_time(text: &str) -> std::result::Result<f64, String> {
    if let Ok(t) = text.parse::<f64>() {
        return limits::SERIES_TIME
            .contains(t)
            .then_some(t)
            .ok_or_else(|| format!("time {t} is outside {}", limits::SERIES_TIME));
    }
    if let Ok(t) = chrono::DateTime::parse_from_rfc3339(text) {
        return Ok(t.timestamp_millis() as f64 / 1e3);
    }
    for format in ["%Y-%m-%dT%H:%M:%S", "%Y-%m-%d %H:%M:%S", "%Y-%m-%d %H:%M"] {
        if let Ok(t) = chrono::NaiveDateTime::parse_from_str(text, format) {
            return Ok(t.and_utc().timestamp_millis() as f64 / 1e3);
        }
    }
    Err(format!(
        "time {text:?} is neither seconds nor a date and time like 2024-01-01T00:10:00Z"
    ))
}

/// One turbine's row of a window.
#[derive(Debug, Clone, Copy)]
struct ScadaRow {
    power: f64,
    wind_speed: f64,
    wind_direction: f64,
    yaw: f64,
    status: u8,
    ti: Option<f64>,
}

/// Reads a SCADA table of `layout`'s turbines into windows: each time a window, its
/// free-stream wind from the turbines no other turbine waked (their mean anemometer speed;
/// every turbine's direction, circular mean; `ti` or `default_ti`).
pub fn windows_from_scada(
    path: &Path,
    layout: &Layout,
    turbine: &Turbine,
    default_ti: Option<f64>,
) -> Result<Operation> {
    let bad = |reason: String| Error::Parse {
        path: path.to_owned(),
        reason,
    };
    let bytes = crate::error::read_bytes(path)?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(bytes.as_slice());
    let header = reader
        .headers()
        .map_err(|e| bad(format!("line 1: {e}")))?
        .clone();
    let cols = ScadaColumns::of(&header).map_err(bad)?;
    if cols.ti.is_none() && default_ti.is_none() {
        return Err(bad(
            "line 1: no column \"ti\": give the ambient turbulence intensity with --ti".into(),
        ));
    }
    let index = layout.index();
    let n = layout.len();
    let mut windows: BTreeMap<i64, Vec<Option<ScadaRow>>> = BTreeMap::new();
    let mut record = csv::StringRecord::new();
    let mut line = 1;
    while reader
        .read_record(&mut record)
        .map_err(|e| bad(format!("line {}: {e}", line + 1)))?
    {
        line += 1;
        let at = |column: usize, name: &str| -> Result<f64> {
            let text = record.get(column).unwrap_or("");
            text.parse::<f64>().map_err(|_| {
                bad(format!(
                    "line {line}: column {name}: {text:?} is not a number"
                ))
            })
        };
        let time = parse_time(record.get(cols.time).unwrap_or(""))
            .map_err(|e| bad(format!("line {line}: column time: {e}")))?;
        let id = record.get(cols.turbine).unwrap_or("");
        let &i = index.get(id).ok_or_else(|| {
            bad(format!(
                "line {line}: column turbine: {id:?} is not a turbine of the layout"
            ))
        })?;
        let status_text = record.get(cols.status).unwrap_or("");
        let status = status_text
            .parse::<u8>()
            .ok()
            .filter(|s| *s <= STATUS_YAWING)
            .ok_or_else(|| {
                bad(format!(
                    "line {line}: column status: {status_text:?} is not 0 (normal), 1 (down), 2 (flagged) or 3 (yawing)"
                ))
            })?;
        let (power_col, factor, power_name) = cols.power;
        let wind_direction = at(cols.wind_direction, "wind_direction")?;
        let yaw_value = at(
            cols.yaw.0,
            if cols.yaw.1 {
                "nacelle_position"
            } else {
                "yaw_offset"
            },
        )?;
        let row = ScadaRow {
            power: at(power_col, power_name)? * factor,
            wind_speed: at(cols.wind_speed, "wind_speed")?,
            wind_direction,
            yaw: if cols.yaw.1 {
                crate::objective::angle_diff(yaw_value, wind_direction)
            } else {
                yaw_value
            },
            status,
            ti: cols.ti.map(|c| at(c, "ti")).transpose()?,
        };
        // Values are checked where the row is used: a flagged row may hold anything.
        let slot = windows
            .entry((time * 1e3).round() as i64)
            .or_insert_with(|| vec![None; n]);
        if slot[i].replace(row).is_some() {
            return Err(bad(format!(
                "line {line}: a second row for turbine {id:?} at time {}",
                record.get(cols.time).unwrap_or("")
            )));
        }
    }
    if windows.is_empty() {
        return Err(bad("no rows".into()));
    }
    check_power_unit(&windows, turbine, cols.power).map_err(bad)?;
    let xy = layout.positions();
    let d = turbine.diameter;
    let mut out = Vec::new();
    let mut counts = WindowCounts::default();
    for (&t, rows) in &windows {
        counts.total += 1;
        let Some(rows) = rows.iter().copied().collect::<Option<Vec<ScadaRow>>>() else {
            counts.gaps += 1;
            continue;
        };
        let worst = rows.iter().map(|r| r.status).max().unwrap_or(STATUS_NORMAL);
        let valid = |r: &ScadaRow| {
            [r.power, r.wind_speed, r.wind_direction, r.yaw]
                .iter()
                .all(|v| v.is_finite())
                && limits::YAW.contains(r.yaw)
        };
        match worst {
            STATUS_DOWN => counts.down += 1,
            STATUS_FLAGGED => counts.flagged += 1,
            STATUS_YAWING => counts.moving += 1,
            _ if !rows.iter().all(valid) => counts.gaps += 1,
            _ => {
                let Some((wd, _)) = circular_mean_std(rows.iter().map(|r| r.wind_direction)) else {
                    continue;
                };
                let free = free_stream(&xy, wd, d);
                let ws = free.iter().map(|&i| rows[i].wind_speed).sum::<f64>() / free.len() as f64;
                let ti = match cols.ti {
                    Some(_) => {
                        free.iter().map(|&i| rows[i].ti.unwrap_or(0.0)).sum::<f64>()
                            / free.len() as f64
                    }
                    None => default_ti.unwrap_or(0.0),
                };
                let wind = WindCondition::new(ws, wd, ti);
                if wind.validate().is_err() {
                    counts.gaps += 1;
                    continue;
                }
                counts.kept += 1;
                out.push(Window {
                    session: 0,
                    start: t as f64 / 1e3,
                    wind,
                    yaw: rows.iter().map(|r| r.yaw).collect(),
                    power: rows.iter().map(|r| r.power.max(0.0)).collect(),
                });
            }
        }
    }
    Ok(Operation {
        layout: layout.clone(),
        turbine: turbine.clone(),
        windows: out,
        counts,
    })
}

/// Refuses a power column whose values cannot be in its unit for this turbine: a table in
/// MW under `power_kw` peaks a thousand times below the rated power, one in W far above it.
fn check_power_unit(
    windows: &BTreeMap<i64, Vec<Option<ScadaRow>>>,
    turbine: &Turbine,
    (_, unit, column): (usize, f64, &str),
) -> std::result::Result<(), String> {
    let peak = windows
        .values()
        .flatten()
        .flatten()
        .filter(|r| r.status == STATUS_NORMAL && r.power.is_finite())
        .map(|r| r.power)
        .fold(0.0, f64::max);
    let rated = turbine.rated_power();
    if peak > 1.5 * rated {
        return Err(format!(
            "column {column}: power peaks at {} {}, over 1.5 times the {}'s rated {} {}: is it in a smaller unit?",
            peak / unit, &column[6..], turbine.name, rated / unit, &column[6..]
        ));
    }
    if peak > 0.0 && peak < 0.02 * rated {
        return Err(format!(
            "column {column}: power peaks at {} {}, under 2 % of the {}'s rated {} {}: is it in a larger unit?",
            peak / unit, &column[6..], turbine.name, rated / unit, &column[6..]
        ));
    }
    Ok(())
}

/// The turbines no other turbine wakes in direction `wd`: none in the wake cone the
/// optimisers use ([`wake_cone_distance`]) of a turbine up to 20 D upstream.
fn free_stream(xy: &[[f64; 2]], wd: f64, d: f64) -> Vec<usize> {
    let frame = crate::objective::WindFrame::new(wd);
    let free: Vec<usize> = (0..xy.len())
        .filter(|&i| {
            !(0..xy.len()).any(|j| {
                j != i
                    && wake_cone_distance(&frame, xy[j], xy[i], d)
                        .is_some_and(|down| down < 20.0 * d)
            })
        })
        .collect();
    if free.is_empty() {
        (0..xy.len()).collect()
    } else {
        free
    }
}

/// The averaging window of a SCADA table with one time only: the 10 minutes of the IEC
/// 61400-12 means that SCADA systems export.
const SCADA_SECONDS: f64 = 600.0;

/// `dataset from-scada`: a SCADA table of `layout`'s farm as a dataset in `dir`, its rows'
/// cadence the averaging window.
pub fn from_scada(
    path: &Path,
    layout_path: &Path,
    default_ti: Option<f64>,
    w: &Windowing,
    dir: &Path,
) -> Result<Built> {
    let (layout, turbine) = Layout::load_with_turbine(layout_path)?;
    if let Some(ti) = default_ti {
        limits::TURBULENCE.check("ti", ti)?;
    }
    let op = windows_from_scada(path, &layout, &turbine, default_ti)?;
    let times: Vec<f64> = op.windows.iter().map(|w| w.start).collect();
    let w = Windowing {
        average_seconds: median_interval(&times).unwrap_or(SCADA_SECONDS),
        ..*w
    };
    w.validate()?;
    write(dir, Origin::Scada, &[path.to_owned()], &op, &w)
}
