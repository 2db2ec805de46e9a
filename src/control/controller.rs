//! The control core: (inputs, clock) → decisions and setpoints, deterministic and free of DDS.
//!
//! The ROS layer feeds it messages with their receive times and asks for a decision every
//! control period and for setpoints every setpoint period; tests drive it directly. It
//! follows the operational practice of docs/ros.md:
//! - wind is filtered over a window (circular mean of direction, means of speed and TI);
//! - it re-optimises only when the filtered wind moves past thresholds or the set of
//!   available turbines changes, otherwise it holds;
//! - the optimiser may be charged for yaw travel, and may average over the direction's
//!   uncertainty;
//! - offsets come from a search of the objective on line, or from a yaw table looked up at
//!   the filtered wind ([`Steering`]);
//! - offsets ramp in with wind speed, may be held near sign flips (hysteresis), change by a
//!   bounded step per decision and always stay within the yaw bounds;
//! - unavailable turbines are removed from the optimised farm and commanded 0;
//! - stale or invalid wind data, stale turbine states, and optimiser or model failures fall
//!   back to zero offsets, with the reason in `Decision.fallback`.

use std::collections::{HashMap, VecDeque};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::io::msgs::{self, Header, Time};
use crate::limits;
use crate::objective::travel::{Travel, TravelPenalty};
use crate::objective::uncertainty::{Uncertain, Uncertainty, WdStd};
use crate::objective::{
    angle_diff, available_power_batch, circular_mean_std, FarmModel, WindCondition,
};
use crate::optimise::{optimise_farm, AnytimeSettings, Budget, Optimiser};
use crate::table::YawTable;

/// Wind-speed ramp of the offsets: none at or below `start`, full from `full` to `fade`,
/// none again from `stop` (above rated there is nothing to gain). Linear in between.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedRamp {
    pub start: f64,
    pub full: f64,
    pub fade: f64,
    pub stop: f64,
}

impl Default for SpeedRamp {
    fn default() -> Self {
        SpeedRamp {
            start: 3.0,
            full: 5.0,
            fade: 10.0,
            stop: 13.0,
        }
    }
}

impl SpeedRamp {
    /// The fraction of the optimised offsets applied at wind speed `ws`.
    pub fn factor(&self, ws: f64) -> f64 {
        if !(ws > self.start && ws < self.stop) {
            0.0
        } else if ws < self.full {
            (ws - self.start) / (self.full - self.start)
        } else if ws <= self.fade {
            1.0
        } else {
            (self.stop - ws) / (self.stop - self.fade)
        }
    }
}

/// How the controller finds offsets: by searching the objective at each optimisation, or
/// by looking them up in a yaw table made beforehand (`wakesteer yaw-table`), the way most
/// field deployments steer.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Steering {
    /// `kind: ga | serial-refine | geometric | anytime` with the optimiser's settings.
    Search(Optimiser),
    /// `kind: table, path: FILE`.
    Table(TableFile),
}

/// A yaw table named by a configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableFile {
    kind: TableKind,
    /// The table's JSON file, relative to the configuration.
    pub path: std::path::PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum TableKind {
    Table,
}

impl TableFile {
    pub fn new(path: impl Into<std::path::PathBuf>) -> Self {
        TableFile {
            kind: TableKind::Table,
            path: path.into(),
        }
    }
}

// By hand: an untagged enum's error would only say that no variant matched, where this one
// names the kind, or the field of the kind's settings, that is wrong.
impl<'de> Deserialize<'de> for Steering {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error as _;
        let value = serde_norway::Value::deserialize(d)?;
        let kind = value
            .get("kind")
            .and_then(|k| k.as_str())
            .map(str::to_owned);
        if kind.as_deref() == Some("table") {
            serde_norway::from_value(value)
                .map(Steering::Table)
                .map_err(D::Error::custom)
        } else {
            serde_norway::from_value(value)
                .map(Steering::Search)
                .map_err(|e| match kind.as_deref() {
                    Some(k) if !Steering::KINDS.contains(&k) => D::Error::custom(format!(
                        "unknown optimiser kind `{k}`, expected one of {}",
                        Steering::KINDS.join(", ")
                    )),
                    _ => D::Error::custom(e),
                })
        }
    }
}

impl From<Optimiser> for Steering {
    fn from(optimiser: Optimiser) -> Self {
        Steering::Search(optimiser)
    }
}

impl Steering {
    const KINDS: [&'static str; 5] = ["ga", "serial-refine", "geometric", "anytime", "table"];

    pub fn name(&self) -> &'static str {
        match self {
            Steering::Search(o) => o.name(),
            Steering::Table(_) => "table",
        }
    }

    pub fn validate(&self) -> crate::Result<()> {
        match self {
            Steering::Search(o) => o.validate(),
            Steering::Table(_) => Ok(()),
        }
    }
}

/// The control core's settings; `config/controller.yaml` documents each key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControlConfig {
    /// Yaw offset bounds [deg].
    pub yaw_min: f64,
    pub yaw_max: f64,
    /// Largest change of a turbine's offset per decision [deg].
    pub max_step: f64,
    /// Width of the wind-direction zone around a sign flip inside which the previous
    /// offset is held [deg]; 0, the default, flips at once (holding the old sign past the
    /// flip lost energy in the demo's wind, docs/benchmarks.md).
    pub hysteresis: f64,
    pub ramp: SpeedRamp,
    /// Length of the wind filter window [s].
    pub filter_seconds: f64,
    /// Re-optimise when the filtered wind moves by more than these since the last optimisation.
    pub reoptimise_direction: f64,
    pub reoptimise_speed: f64,
    pub reoptimise_ti: f64,
    /// Seconds after an optimisation before the wind may trigger another (a change of the
    /// available turbines always does): fewer re-optimisations, fewer drive starts.
    pub min_dwell: f64,
    /// Charge the objective for the change of offsets it asks for (none: travel is free).
    pub travel_penalty: Option<TravelPenalty>,
    /// Wind and turbine-state data older than this falls back to zero offsets [s].
    pub wind_timeout: f64,
    pub turbine_timeout: f64,
    /// How offsets are found (the `optimiser` key).
    pub optimiser: Steering,
    /// Evaluation budget per optimisation. Evaluations, not seconds, so that decisions are
    /// reproducible; `budget_seconds` adds a wall-clock cap for slow objectives. Under
    /// direction uncertainty a candidate costs one evaluation per direction, so the budget
    /// bounds the work whatever σ.
    pub budget_evaluations: u64,
    pub budget_seconds: Option<f64>,
    /// A campaign (none: steer all the time). Left out of recordings when none, so that
    /// their configuration reads as before.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exploration: Option<Exploration>,
}

/// A campaign: steering varied on purpose, to measure its gain or to learn from. It stays
/// inside the bounds, the ramp and the step limit like any other offsets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Exploration {
    /// Steering on and off in alternating blocks of sim time counted from t = 0, the first
    /// on: the gain is then measured as field campaigns do, by comparing paired blocks.
    Toggle { block_seconds: f64 },
    /// Seeded random offsets, each turbine's uniform within ±amplitude (and the bounds), new
    /// every dwell_seconds of sim time and held in between so that the drives settle.
    Random(Draws),
    /// Steering plus seeded random offsets: at the start of every dwell the optimiser steers
    /// for the wind of that moment and each turbine's offset is moved by its draw (then kept
    /// in the bounds); held through the dwell, whatever the wind does, so that the drives
    /// settle. Data around the operating point, where a steering model is used.
    Dither(Draws),
}

/// The seeded draws of a random or dither campaign.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Draws {
    pub seed: u64,
    pub dwell_seconds: f64,
    /// deg: each turbine's draw is uniform within ±amplitude.
    pub amplitude: f64,
}

/// What an exploration asks of the decision at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// Steer as configured.
    Steer,
    /// Zero offsets: the off block of a toggle.
    Greedy,
    /// The random offsets of one dwell period.
    Random(Draw),
    /// Steering at the start of one dwell period, moved by its draw.
    Dither(Draw),
}

/// One dwell period's draw of a random or dither campaign.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Draw {
    period: u64,
    seed: u64,
    amplitude: f64,
}

impl Exploration {
    fn validate(&self) -> crate::Result<()> {
        match self {
            Exploration::Toggle { block_seconds } => {
                limits::PERIOD.check("exploration.block_seconds", *block_seconds)
            }
            Exploration::Random(d) | Exploration::Dither(d) => {
                limits::PERIOD.check("exploration.dwell_seconds", d.dwell_seconds)?;
                limits::YAW_RANGE.check("exploration.amplitude", d.amplitude)
            }
        }
    }

    /// The mode at `now` [ns]: a pure function of time, so replay decides the same.
    fn mode(&self, now: i64) -> Mode {
        let period = |seconds: f64| (now as f64 / NS / seconds).floor().max(0.0) as u64;
        let draw = |d: &Draws| Draw {
            period: period(d.dwell_seconds),
            seed: d.seed,
            amplitude: d.amplitude,
        };
        match self {
            Exploration::Toggle { block_seconds } if period(*block_seconds) % 2 == 1 => {
                Mode::Greedy
            }
            Exploration::Toggle { .. } => Mode::Steer,
            Exploration::Random(d) => Mode::Random(draw(d)),
            Exploration::Dither(d) => Mode::Dither(draw(d)),
        }
    }

    /// The seed of a random or dither campaign's draws (none for a toggle).
    pub fn seed_mut(&mut self) -> Option<&mut u64> {
        match self {
            Exploration::Toggle { .. } => None,
            Exploration::Random(d) | Exploration::Dither(d) => Some(&mut d.seed),
        }
    }
}

impl Default for ControlConfig {
    fn default() -> Self {
        ControlConfig {
            yaw_min: -25.0,
            yaw_max: 25.0,
            max_step: 10.0,
            hysteresis: 0.0,
            ramp: SpeedRamp::default(),
            filter_seconds: 60.0,
            reoptimise_direction: 2.0,
            reoptimise_speed: 0.5,
            reoptimise_ti: 0.01,
            min_dwell: 30.0,
            travel_penalty: None,
            wind_timeout: 30.0,
            turbine_timeout: 30.0,
            optimiser: Steering::Search(Optimiser::Anytime(AnytimeSettings::default())),
            budget_evaluations: 8_000,
            budget_seconds: None,
            exploration: None,
        }
    }
}

impl ControlConfig {
    /// Checks every key against its range ([`limits`]), naming the first one that is wrong.
    pub fn validate(&self) -> crate::Result<()> {
        crate::optimise::check_bounds(self.yaw_min, self.yaw_max)?;
        if !(self.yaw_min <= 0.0 && 0.0 <= self.yaw_max) {
            return Err(Error::invalid(
                "yaw_min, yaw_max",
                format!(
                    "yaw bounds [{}, {}] must contain 0",
                    self.yaw_min, self.yaw_max
                ),
            ));
        }
        limits::POSITIVE.check("max_step", self.max_step)?;
        for (name, v) in [
            ("hysteresis", self.hysteresis),
            ("filter_seconds", self.filter_seconds),
            ("reoptimise_direction", self.reoptimise_direction),
            ("reoptimise_speed", self.reoptimise_speed),
            ("reoptimise_ti", self.reoptimise_ti),
            ("min_dwell", self.min_dwell),
        ] {
            limits::NON_NEGATIVE.check(name, v)?;
        }
        if let Some(p) = &self.travel_penalty {
            p.validate()?;
        }
        limits::POSITIVE.check("wind_timeout", self.wind_timeout)?;
        limits::POSITIVE.check("turbine_timeout", self.turbine_timeout)?;
        let r = &self.ramp;
        for (name, v) in [
            ("ramp.start", r.start),
            ("ramp.full", r.full),
            ("ramp.fade", r.fade),
            ("ramp.stop", r.stop),
        ] {
            limits::NON_NEGATIVE.check(name, v)?;
        }
        if !(r.start < r.full && r.full <= r.fade && r.fade < r.stop) {
            return Err(Error::invalid(
                "ramp",
                format!(
                    "need start < full <= fade < stop, got {}, {}, {}, {}",
                    r.start, r.full, r.fade, r.stop
                ),
            ));
        }
        self.optimiser
            .validate()
            .map_err(|e| e.within("optimiser"))?;
        if matches!(self.optimiser, Steering::Table(_)) && self.travel_penalty.is_some() {
            return Err(Error::invalid(
                "travel_penalty",
                "charges a search for travel; a yaw table's offsets are fixed (set it null)",
            ));
        }
        if let Some(e) = &self.exploration {
            e.validate()?;
        }
        crate::optimise::Budget {
            evaluations: Some(self.budget_evaluations),
            seconds: self.budget_seconds,
        }
        .validate()
    }

    /// Refuses a yaw table unless it is whole and was made for turbines `ids`, in this
    /// order, within these bounds, saying which does not hold.
    pub fn check_table(&self, ids: &[String], table: &YawTable) -> crate::Result<()> {
        table.validate()?;
        table.check_farm(ids)?;
        let (lo, hi) = table.spec.bounds;
        if lo < self.yaw_min || hi > self.yaw_max {
            return Err(Error::invalid(
                "yaw table",
                format!(
                    "made within [{lo}, {hi}]°, outside the controller's bounds [{}, {}]° \
                     (make it with `yaw-table --yaw-min/--yaw-max` inside them)",
                    self.yaw_min, self.yaw_max
                ),
            ));
        }
        Ok(())
    }
}

/// Why an input message was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct Rejected(pub String);

/// The state kept from the last optimisation, to decide whether to re-optimise.
#[derive(Debug, Clone, PartialEq)]
struct Optimised {
    /// When [ns].
    at: i64,
    wind: WindCondition,
    available: Vec<bool>,
    mode: Mode,
    /// The optimiser's offsets before ramp, hysteresis and step limits.
    raw: Vec<f64>,
}

/// What the controller tells the plant, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    pub decision: msgs::Decision,
    pub setpoints: msgs::YawSetpoints,
}

/// Counters of what the controller refused or fell back on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    pub invalid_wind: u64,
    pub invalid_turbines: u64,
    pub fallbacks: u64,
    /// Times the clock went back (see [`Controller::restart_clock`]).
    pub clock_restarts: u64,
    /// Samples dropped as repeats or out of order (see [`Controller::on_wind`]).
    pub dropped_wind: u64,
    pub dropped_turbines: u64,
}

/// The control core for one farm.
pub struct Controller<'m> {
    config: ControlConfig,
    ids: Vec<String>,
    index: HashMap<String, usize>,
    xy: Vec<[f64; 2]>,
    model: &'m dyn FarmModel,
    /// The offsets to look up, for `optimiser: {kind: table}`.
    table: Option<YawTable>,
    /// Optimise the expected power over this direction uncertainty (none: the filtered
    /// direction exactly).
    uncertainty: Option<Uncertainty>,
    /// (receive time [ns], wind), oldest first, within the filter and spread windows.
    wind: VecDeque<(i64, WindCondition)>,
    /// The newest wind message was invalid: the reason, until a valid one arrives.
    wind_invalid: Option<String>,
    turbines: Option<(i64, Vec<bool>)>,
    turbines_invalid: Option<String>,
    /// The newest stamps taken of wind and turbine states [ns] (0: none yet).
    newest_wind: i64,
    newest_turbines: i64,
    optimised: Option<Optimised>,
    /// Offsets now commanded, and the filtered direction they were decided for.
    commanded: Vec<f64>,
    commanded_wd: f64,
    /// The yaw offsets the turbines last reported (0 until they do).
    measured: Vec<f64>,
    /// Whether the last decision steered: the next one ramps from its offsets, otherwise
    /// (the first decision, one after a fallback) from the measured ones.
    steered: bool,
    /// Whether the commanded offsets are known: the turbines have reported or a decision was
    /// made. Until then there are no setpoints to send.
    known: bool,
    /// Per turbine, the sign-flip hysteresis state.
    flip: Vec<Hysteresis>,
    /// Why the next decision falls back: the clock went back.
    restarted: Option<String>,
    sequence: u64,
    pub counters: Counters,
}

const NS: f64 = 1e9;

impl<'m> Controller<'m> {
    pub fn new(
        config: ControlConfig,
        ids: Vec<String>,
        xy: Vec<[f64; 2]>,
        model: &'m dyn FarmModel,
    ) -> crate::Result<Self> {
        config.validate()?;
        if ids.len() != xy.len() || ids.is_empty() {
            return Err(Error::invalid(
                "turbine ids",
                format!("{} ids for {} positions", ids.len(), xy.len()),
            ));
        }
        let index: HashMap<String, usize> = ids
            .iter()
            .cloned()
            .enumerate()
            .map(|(i, id)| (id, i))
            .collect();
        if index.len() != ids.len() {
            return Err(Error::invalid("turbine ids", "not unique"));
        }
        let n = ids.len();
        Ok(Controller {
            config,
            ids,
            index,
            xy,
            model,
            table: None,
            uncertainty: None,
            wind: VecDeque::new(),
            wind_invalid: None,
            turbines: None,
            turbines_invalid: None,
            newest_wind: 0,
            newest_turbines: 0,
            optimised: None,
            commanded: vec![0.0; n],
            commanded_wd: 0.0,
            measured: vec![0.0; n],
            steered: false,
            known: false,
            flip: vec![Hysteresis::default(); n],
            restarted: None,
            sequence: 0,
            counters: Counters::default(),
        })
    }

    /// Optimises the expected power over `uncertainty` from now on.
    pub fn with_uncertainty(mut self, uncertainty: Option<Uncertainty>) -> crate::Result<Self> {
        if let Some(u) = &uncertainty {
            u.validate()?;
        }
        self.uncertainty = uncertainty;
        Ok(self)
    }

    /// Looks offsets up in `table` (which `optimiser: {kind: table}` needs) instead of
    /// searching. Refused unless it was made for these turbines, in this order, within the
    /// controller's yaw bounds.
    pub fn with_table(mut self, table: YawTable) -> crate::Result<Self> {
        if !matches!(self.config.optimiser, Steering::Table(_)) {
            return Err(Error::invalid(
                "yaw table",
                format!(
                    "given, but the optimiser is {}",
                    self.config.optimiser.name()
                ),
            ));
        }
        self.config.check_table(&self.ids, &table)?;
        self.table = Some(table);
        Ok(self)
    }

    pub fn turbine_ids(&self) -> &[String] {
        &self.ids
    }

    /// Decisions made so far.
    pub fn decisions(&self) -> u64 {
        self.sequence
    }

    /// Takes a wind message received at `now` [ns]. An invalid one is refused and counted,
    /// and makes decisions fall back until a valid one arrives. A sample stamped no later
    /// than the newest one taken (DDS delivering a repeat, a publisher replaying old data) is
    /// dropped and counted; an unstamped one (zero) is always taken.
    pub fn on_wind(&mut self, now: i64, msg: &msgs::WindCondition) -> Result<(), Rejected> {
        let stamp = msg.header.stamp.as_nanos();
        if stamp != 0 && stamp <= self.newest_wind {
            self.counters.dropped_wind += 1;
            return Ok(());
        }
        let wind = WindCondition::new(msg.speed, msg.direction, msg.turbulence_intensity);
        // The message's own field names, the ranges of every other input.
        let checked = limits::WIND_SPEED
            .check("speed", msg.speed)
            .and_then(|()| limits::WIND_DIRECTION.check("direction", msg.direction))
            .and_then(|()| limits::TURBULENCE.check("turbulence_intensity", wind.ti));
        if let Err(reason) = checked {
            self.counters.invalid_wind += 1;
            let reason = format!("invalid wind message: {reason}");
            self.wind_invalid = Some(reason.clone());
            return Err(Rejected(reason));
        }
        self.wind_invalid = None;
        self.newest_wind = self.newest_wind.max(stamp);
        self.wind.push_back((now, wind));
        Ok(())
    }

    /// Takes a turbine-states message received at `now` [ns]. Unknown or repeated ids and
    /// non-finite measurements refuse the whole message; turbines it does not mention count
    /// as unavailable. Until the first decision the controller commands the offsets the
    /// turbines first report (within the bounds), so a restarted controller does not turn
    /// them. Repeats and samples out of order are dropped as for wind.
    pub fn on_turbines(&mut self, now: i64, msg: &msgs::TurbineStates) -> Result<(), Rejected> {
        let stamp = msg.header.stamp.as_nanos();
        if stamp != 0 && stamp <= self.newest_turbines {
            self.counters.dropped_turbines += 1;
            return Ok(());
        }
        let mut available = vec![false; self.ids.len()];
        let mut measured = self.measured.clone();
        let mut seen = vec![false; self.ids.len()];
        let mut problem = None;
        for t in &msg.turbines {
            match self.index.get(&t.turbine_id) {
                None => problem = Some(format!("unknown turbine id {:?}", t.turbine_id)),
                Some(&i) if seen[i] => {
                    problem = Some(format!("turbine {:?} listed twice", t.turbine_id))
                }
                Some(&i) => {
                    seen[i] = true;
                    available[i] = t.available;
                    measured[i] = t.yaw_offset;
                    if !t.yaw_offset.is_finite() || !t.power.is_finite() {
                        problem = Some(format!(
                            "turbine {:?}: non-finite yaw_offset or power",
                            t.turbine_id
                        ));
                    }
                }
            }
            if problem.is_some() {
                break;
            }
        }
        if let Some(reason) = problem {
            self.counters.invalid_turbines += 1;
            let reason = format!("invalid turbine states: {reason}");
            self.turbines_invalid = Some(reason.clone());
            return Err(Rejected(reason));
        }
        self.turbines_invalid = None;
        self.newest_turbines = self.newest_turbines.max(stamp);
        self.turbines = Some((now, available));
        self.measured = measured;
        if !self.known {
            self.commanded = self.ramp_base();
            self.known = true;
        }
        Ok(())
    }

    /// Where the next steering decision ramps from: the commanded offsets after a steering
    /// decision, the measured ones (within the bounds) otherwise.
    fn ramp_base(&self) -> Vec<f64> {
        if self.steered {
            return self.commanded.clone();
        }
        let c = &self.config;
        self.measured
            .iter()
            .map(|y| y.clamp(c.yaw_min, c.yaw_max))
            .collect()
    }

    /// The filtered wind at `now`: circular mean of direction and means of speed and TI over
    /// the filter window, with the direction's circular standard deviation [deg] over the
    /// spread window (the filter window's unless the uncertainty is estimated); or why there
    /// is none.
    fn filtered_wind(&mut self, now: i64) -> Result<Filtered, String> {
        let nanos = |seconds: f64| (seconds * NS) as i64;
        let filter = nanos(self.config.filter_seconds);
        let spread_window = match &self.uncertainty {
            Some(u) if matches!(u.wd_std, WdStd::Estimate(_)) => nanos(u.spread_seconds),
            _ => filter,
        };
        let kept = filter.max(spread_window);
        // Keep the newest message even when older than the windows: staleness decides.
        while self.wind.len() > 1 && self.wind.front().is_some_and(|(t, _)| now - t > kept) {
            self.wind.pop_front();
        }
        let Some(&(last, newest)) = self.wind.back() else {
            return Err("no wind data yet".into());
        };
        let age = (now - last) as f64 / NS;
        if age > self.config.wind_timeout {
            return Err(format!("stale wind data: last message {age:.1} s ago"));
        }
        if let Some(reason) = &self.wind_invalid {
            return Err(reason.clone());
        }
        // The messages inside a window, or the newest alone when none is.
        let within = |window: i64| -> Vec<WindCondition> {
            let w: Vec<WindCondition> = self
                .wind
                .iter()
                .filter(|(t, _)| now - t <= window)
                .map(|(_, w)| *w)
                .collect();
            if w.is_empty() {
                vec![newest]
            } else {
                w
            }
        };
        let filtered = within(filter);
        let n = filtered.len() as f64;
        let ws = filtered.iter().map(|w| w.ws).sum::<f64>() / n;
        let ti = filtered.iter().map(|w| w.ti).sum::<f64>() / n;
        let (wd, mut spread) =
            circular_mean_std(filtered.iter().map(|w| w.wd)).ok_or("no wind data yet")?;
        if spread_window != filter {
            (_, spread) = circular_mean_std(within(spread_window).iter().map(|w| w.wd))
                .ok_or("no wind data yet")?;
        }
        Ok(Filtered {
            wind: WindCondition::new(ws, wd, ti),
            spread,
        })
    }

    fn availability(&self, now: i64) -> Result<Vec<bool>, String> {
        if let Some(reason) = &self.turbines_invalid {
            return Err(reason.clone());
        }
        let Some((t, available)) = &self.turbines else {
            return Err("no turbine states yet".into());
        };
        let age = (now - t) as f64 / NS;
        if age > self.config.turbine_timeout {
            return Err(format!("stale turbine states: last message {age:.1} s ago"));
        }
        if !available.iter().any(|a| *a) {
            return Err("no turbine is available".into());
        }
        Ok(available.clone())
    }

    /// Whether to optimise anew: at the first decision, when the mode or the available turbines
    /// changed, and when the wind moved (except within a dither's dwell, which holds).
    fn needs_optimising(
        &self,
        now: i64,
        wind: &WindCondition,
        available: &[bool],
        mode: Mode,
    ) -> bool {
        let Some(prev) = &self.optimised else {
            return true;
        };
        let c = &self.config;
        if prev.available != available || prev.mode != mode {
            return true;
        }
        !matches!(mode, Mode::Dither(_))
            && ((now - prev.at) as f64 / NS >= c.min_dwell)
            && (angle_diff(prev.wind.wd, wind.wd).abs() > c.reoptimise_direction
                || (prev.wind.ws - wind.ws).abs() > c.reoptimise_speed
                || (prev.wind.ti - wind.ti).abs() > c.reoptimise_ti)
    }

    /// The clock went back `back` seconds (a restarted simulation): the inputs so far are
    /// on the old timeline and are forgotten with the steering state, the offsets return to
    /// zero (a restarted plant's turbines face the wind) and the next decision falls back,
    /// saying why.
    pub fn restart_clock(&mut self, back: f64) {
        let n = self.ids.len();
        self.wind.clear();
        self.wind_invalid = None;
        self.turbines = None;
        self.turbines_invalid = None;
        (self.newest_wind, self.newest_turbines) = (0, 0);
        self.optimised = None;
        self.commanded = vec![0.0; n];
        self.measured = vec![0.0; n];
        self.steered = false;
        self.flip = vec![Hysteresis::default(); n];
        self.counters.clock_restarts += 1;
        self.restarted = Some(format!(
            "the clock went back {back:.1} s: wind filter, steering and schedule restarted"
        ));
    }

    /// Makes one decision at `now` [ns]: a Decision record and the setpoints to publish.
    pub fn decide(&mut self, now: i64) -> Output {
        let started = Instant::now();
        self.sequence += 1;
        let inputs = match self.restarted.take() {
            Some(reason) => Err(reason),
            None => self
                .filtered_wind(now)
                .and_then(|w| Ok((w, self.availability(now)?))),
        };
        let (wind, available, result) = match inputs {
            Err(reason) => (None, vec![false; self.ids.len()], Err(reason)),
            Ok((filtered, available)) => {
                let r = self.steer(now, &filtered, &available);
                (Some(filtered.wind), available, r)
            }
        };
        let n = self.ids.len();
        let steered = result.is_ok();
        let (yaw, predicted, evaluations, objective, optimiser, fallback) = match result {
            Ok(s) => (
                s.yaw,
                Some(s.predicted),
                s.evaluations,
                s.objective,
                s.optimiser,
                String::new(),
            ),
            Err(reason) => {
                self.counters.fallbacks += 1;
                self.optimised = None;
                let optimiser = self.config.optimiser.name().to_owned();
                (
                    vec![0.0; n],
                    None,
                    0,
                    self.model.name().to_owned(),
                    optimiser,
                    reason,
                )
            }
        };
        // The last guard: whatever happened above, nothing outside the bounds leaves here.
        let yaw: Vec<f64> = yaw
            .iter()
            .map(|y| {
                if y.is_finite() {
                    y.clamp(self.config.yaw_min, self.config.yaw_max)
                } else {
                    0.0
                }
            })
            .collect();
        self.commanded = yaw.clone();
        self.steered = steered;
        self.known = true;
        let wd = wind.map_or(self.commanded_wd, |w| w.wd);
        self.commanded_wd = wd;
        let stamp = Time::from_nanos(now);
        let header = Header {
            stamp,
            frame_id: String::new(),
        };
        let (predicted_power, predicted_farm_power, baseline_farm_power) =
            predicted.unwrap_or((vec![0.0; n], 0.0, 0.0));
        let decision = msgs::Decision {
            header: header.clone(),
            sequence: self.sequence,
            wind: msgs::WindCondition {
                header: header.clone(),
                speed: wind.map_or(0.0, |w| w.ws),
                direction: wd,
                turbulence_intensity: wind.map_or(0.0, |w| w.ti),
            },
            objective,
            optimiser,
            turbine_ids: self.ids.clone(),
            available,
            yaw_offset: yaw,
            predicted_power,
            predicted_farm_power,
            baseline_farm_power,
            evaluations: evaluations.min(u32::MAX as u64) as u32,
            compute_seconds: started.elapsed().as_secs_f64(),
            fallback,
            recording: String::new(),
        };
        Output {
            setpoints: self.commanded_setpoints(now),
            decision,
        }
    }

    /// The setpoints currently commanded, stamped `now` (published every setpoint period);
    /// none before the turbines have reported or a decision was made, since a controller that
    /// does not know where they are has nothing safe to command (zero would turn a farm that
    /// a crashed controller had steered).
    pub fn setpoints(&self, now: i64) -> Option<msgs::YawSetpoints> {
        self.known.then(|| self.commanded_setpoints(now))
    }

    fn commanded_setpoints(&self, now: i64) -> msgs::YawSetpoints {
        let wd = self.commanded_wd;
        msgs::YawSetpoints {
            header: Header {
                stamp: Time::from_nanos(now),
                frame_id: String::new(),
            },
            wind_direction: wd,
            turbine_ids: self.ids.clone(),
            yaw_offset: self.commanded.clone(),
            nacelle_heading: self
                .commanded
                .iter()
                .map(|y| (wd - y).rem_euclid(360.0))
                .collect(),
        }
    }

    /// Optimises (or holds), then applies ramp, hysteresis and step limits.
    fn steer(
        &mut self,
        now: i64,
        filtered: &Filtered,
        available: &[bool],
    ) -> Result<Steered, String> {
        let c = self.config.clone();
        let n = self.ids.len();
        let wind = &filtered.wind;
        let uncertain = match &self.uncertainty {
            Some(u) => Some(
                Uncertain::new(self.model, u.std(filtered.spread), u.spacing)
                    .map_err(|e| format!("objective: {e}"))?,
            ),
            None => None,
        };
        let model: &dyn FarmModel = match &uncertain {
            Some(u) => u,
            None => self.model,
        };
        let mut evaluations = 0;
        let from = self.ramp_base();
        let factor = c.ramp.factor(wind.ws);
        let mode = c.exploration.map_or(Mode::Steer, |e| e.mode(now));
        if self.needs_optimising(now, wind, available, mode) {
            let bounds = (c.yaw_min, c.yaw_max);
            let raw = match mode {
                _ if factor == 0.0 => vec![0.0; n],
                Mode::Greedy => vec![0.0; n],
                Mode::Random(d) => d.offsets(bounds, available),
                Mode::Steer => {
                    self.optimum(model, wind, available, &from, factor, &mut evaluations)?
                }
                Mode::Dither(d) => {
                    let optimum =
                        self.optimum(model, wind, available, &from, factor, &mut evaluations)?;
                    let draw = d.offsets((-d.amplitude, d.amplitude), available);
                    optimum
                        .iter()
                        .zip(draw)
                        .map(|(y, dy)| (y + dy).clamp(bounds.0, bounds.1))
                        .collect()
                }
            };
            self.optimised = Some(Optimised {
                at: now,
                wind: *wind,
                available: available.to_vec(),
                mode,
                raw,
            });
        }
        let raw = self.optimised.as_ref().expect("set above").raw.clone();
        let mut yaw = vec![0.0; n];
        for i in (0..n).filter(|&i| available[i]) {
            let prev = from[i];
            let target = self.flip[i].apply(prev, raw[i] * factor, wind.wd, c.hysteresis);
            yaw[i] =
                (prev + (target - prev).clamp(-c.max_step, c.max_step)).clamp(c.yaw_min, c.yaw_max);
        }
        let predicted = self.predict(model, wind, available, &yaw)?;
        let name = c.optimiser.name();
        let optimiser = match (c.exploration, mode) {
            (None, _) => name.to_owned(),
            (Some(_), Mode::Steer) => format!("toggle on: {name}"),
            (Some(_), Mode::Greedy) => "toggle off".to_owned(),
            (Some(_), Mode::Random(_)) => "random".to_owned(),
            (Some(_), Mode::Dither(_)) => format!("dither: {name}"),
        };
        Ok(Steered {
            yaw,
            predicted,
            evaluations: evaluations + 2,
            objective: model.name().to_owned(),
            optimiser,
        })
    }

    /// The steering offsets for `wind`: the yaw table's, or the search's (adding its
    /// evaluations to `evaluations`, its travel counted `from` the offsets it ramps from),
    /// before the ramp `factor` is applied.
    fn optimum(
        &self,
        model: &dyn FarmModel,
        wind: &WindCondition,
        available: &[bool],
        from: &[f64],
        factor: f64,
        evaluations: &mut u64,
    ) -> Result<Vec<f64>, String> {
        let c = &self.config;
        let n = self.ids.len();
        match &c.optimiser {
            Steering::Table(_) => {
                let table = self.table.as_ref().ok_or("no yaw table loaded")?;
                let offsets = table.offsets(wind.wd, wind.ws);
                Ok((0..n)
                    .map(|i| if available[i] { offsets[i] } else { 0.0 })
                    .collect())
            }
            Steering::Search(optimiser) => {
                // The optimiser's offsets are ramped by `factor` before they are commanded,
                // so the travel it asks for is `factor` times its own.
                let from: Vec<f64> = from.iter().map(|y| y / factor).collect();
                let travel = c.travel_penalty.map(|p| Travel {
                    from: &from,
                    watts_per_degree: p.watts_per_degree() * factor,
                });
                let warm: Vec<f64> = self
                    .optimised
                    .as_ref()
                    .map_or(vec![0.0; n], |o| o.raw.clone());
                let budget = Budget {
                    evaluations: Some(c.budget_evaluations),
                    seconds: c.budget_seconds,
                };
                let r = optimise_farm(
                    model,
                    &self.xy,
                    available,
                    *wind,
                    (c.yaw_min, c.yaw_max),
                    optimiser,
                    budget,
                    Some(&warm),
                    travel,
                )
                .map_err(|e| format!("optimiser failed: {e}"))?;
                *evaluations += r.outcome.evaluations;
                Ok(r.yaw)
            }
        }
    }

    /// Per-turbine power at `yaw` and the zero-yaw farm power, by the objective `model`, over
    /// the available turbines (the others produce nothing).
    fn predict(
        &self,
        model: &dyn FarmModel,
        wind: &WindCondition,
        available: &[bool],
        yaw: &[f64],
    ) -> Result<(Vec<f64>, f64, f64), String> {
        let n = self.ids.len();
        let mut batch = yaw.to_vec();
        batch.extend(std::iter::repeat_n(0.0, n));
        let power = available_power_batch(model, &self.xy, available, *wind, &batch)
            .map_err(|e| format!("model failed: {e}"))?;
        let (per_turbine, zero) = power.split_at(n);
        let farm: f64 = per_turbine.iter().sum();
        let baseline: f64 = zero.iter().sum();
        let per_turbine = per_turbine.to_vec();
        if !farm.is_finite() || !baseline.is_finite() {
            return Err("model failed: non-finite power".into());
        }
        Ok((per_turbine, farm, baseline))
    }
}

/// Hysteresis around sign flips of one turbine's offset.
///
/// A flip is held until the wind has moved half the zone's width past the direction where the
/// old sign was last optimal, which approximates leaving a zone centred on the flip; once
/// released it stays released while the bounded steps carry the offset across zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hysteresis {
    /// The filtered direction at the last decision where the optimum kept the commanded sign.
    agreed_at: f64,
    released: bool,
}

impl Default for Hysteresis {
    fn default() -> Self {
        Hysteresis {
            agreed_at: f64::NAN,
            released: false,
        }
    }
}

impl Hysteresis {
    /// The offset to steer towards: `target`, or `prev` while a flip is held.
    pub fn apply(&mut self, prev: f64, target: f64, wd: f64, width: f64) -> f64 {
        if prev * target >= 0.0 {
            *self = Hysteresis {
                agreed_at: wd,
                released: false,
            };
            return target;
        }
        let moved = angle_diff(self.agreed_at, wd).abs();
        // No agreement seen yet (NaN): nothing to hold on to, the flip is released.
        if self.released || moved.is_nan() || moved >= width / 2.0 {
            self.released = true;
            target
        } else {
            prev
        }
    }
}

struct Steered {
    yaw: Vec<f64>,
    /// Per-turbine power at `yaw`, farm power, zero-yaw farm power [W].
    predicted: (Vec<f64>, f64, f64),
    evaluations: u64,
    /// The objective's name (with its uncertainty).
    objective: String,
    /// What produced the offsets: the optimiser, or the exploration's mode.
    optimiser: String,
}

impl Draw {
    /// Each available turbine's draw, uniform within ±amplitude and `bounds`, from a stream
    /// of its own per period, so that it depends on the seed and the time alone.
    fn offsets(&self, bounds: (f64, f64), available: &[bool]) -> Vec<f64> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(self.period);
        let (lo, hi) = (
            (-self.amplitude).max(bounds.0),
            self.amplitude.min(bounds.1),
        );
        available
            .iter()
            .map(|&a| {
                let y = rng.gen_range(lo..=hi);
                if a {
                    y
                } else {
                    0.0
                }
            })
            .collect()
    }
}

/// The filtered wind and the direction's spread over the spread window [deg].
struct Filtered {
    wind: WindCondition,
    spread: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hysteresis_holds_a_flip_inside_the_zone_then_releases_it() {
        let mut h = Hysteresis::default();
        assert_eq!(h.apply(0.0, 10.0, 268.0, 4.0), 10.0);
        assert_eq!(h.apply(10.0, 12.0, 269.0, 4.0), 12.0, "same sign: follows");
        assert_eq!(
            h.apply(12.0, -12.0, 270.0, 4.0),
            12.0,
            "1 deg past 269: held"
        );
        assert_eq!(h.apply(12.0, -12.0, 270.9, 4.0), 12.0, "1.9 deg: held");
        assert_eq!(
            h.apply(12.0, -12.0, 271.0, 4.0),
            -12.0,
            "2 deg = half the zone: released"
        );
        assert_eq!(
            h.apply(2.0, -12.0, 270.5, 4.0),
            -12.0,
            "stays released on the way across zero"
        );
        assert_eq!(h.apply(-2.0, -12.0, 270.5, 4.0), -12.0);
        assert_eq!(
            h.apply(-12.0, 12.0, 270.0, 4.0),
            -12.0,
            "a new flip is held again"
        );
        let mut h = Hysteresis::default();
        h.apply(5.0, 5.0, 359.5, 4.0);
        assert_eq!(
            h.apply(5.0, -5.0, 1.0, 4.0),
            5.0,
            "1.5 deg across north: held"
        );
        assert_eq!(h.apply(5.0, -5.0, 2.0, 4.0), -5.0);
    }
}
