//! Replay: re-run the control core on a recording's inputs with its recorded clock, check that
//! every decision and setpoint comes out byte for byte as recorded (the copper-rs determinism
//! contract), and score each decision against the wake simulator at the recorded wind.
//!
//! A recording carries everything needed: the configuration, layout, turbine and seed in its
//! `wakesteer` metadata record. The one recorded field that cannot repeat is
//! `Decision.compute_seconds` (wall time); it is taken from the recording before comparing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::control::config::{Farm, NodeConfig, YAW_TABLE_METADATA};
use crate::control::session::Session;
use crate::error::{Error, Result};
use crate::farm::layout::Layout;
use crate::farm::turbine::Turbine;
use crate::io::msgs;
use crate::io::record::{from_cdr, to_cdr, RECORDING_FORMAT_VERSION, SESSION_METADATA};
use crate::objective::{available_power_batch, WindCondition};
use crate::optimise::{optimise_farm, Budget, Optimiser};
use crate::plot::{Mark, Panel, RGBColor, Series, TimeSeriesFigure};
use crate::table::YawTable;
use crate::wake::WakeModel;

/// One recorded message, in file order.
#[derive(Debug, Clone)]
pub struct Recorded {
    pub topic: String,
    pub log_time: u64,
    pub data: Vec<u8>,
}

/// A recording read back: its session and its messages.
#[derive(Debug, Clone)]
pub struct Recording {
    pub path: PathBuf,
    pub session: BTreeMap<String, String>,
    pub config: NodeConfig,
    /// The farm the session controlled, from the recording alone.
    pub farm: Farm,
    pub messages: Vec<Recorded>,
    /// Why reading stopped before the end of the file, if it did (a killed writer, a cut file).
    pub truncated: Option<String>,
}

impl Recording {
    /// Reads a recording. A file that is not a wakesteer recording, or one of another format
    /// version, is refused with the reason; a truncated one is read as far as it goes.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = crate::error::read_bytes(path)?;
        let bad = |reason: String| Error::Parse {
            path: path.to_owned(),
            reason,
        };
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(bad("not an MCAP file (no magic bytes)".into()));
        }
        // A cut file is read as far as it goes; a damaged chunk fails its CRC.
        let lenient = mcap::read::Options::IgnoreEndMagic | mcap::read::Options::ValidateChunkCrcs;
        let mut session = None;
        let records = mcap::read::LinearReader::new_with_options(&bytes, lenient)
            .map_err(|e| bad(e.to_string()))?;
        for record in records {
            match record {
                Ok(mcap::records::Record::Metadata(m)) if m.name == SESSION_METADATA => {
                    session = Some(m.metadata);
                    break;
                }
                Ok(_) => {}
                Err(e) if is_cut(&e) => break,
                Err(e) => return Err(bad(format!("damaged before its session metadata: {e}"))),
            }
        }
        let session = session.ok_or_else(|| {
            bad(format!(
                "no {SESSION_METADATA:?} metadata record: not a wakesteer recording, or cut before its start"
            ))
        })?;
        let field = |key: &str| {
            session
                .get(key)
                .ok_or_else(|| bad(format!("session metadata lacks {key:?}")))
        };
        let version = field("format_version")?;
        if version.trim() != RECORDING_FORMAT_VERSION.to_string() {
            return Err(bad(format!(
                "recording format version {version}; this build of wakesteer reads version {RECORDING_FORMAT_VERSION}"
            )));
        }
        let yaml = |key: &str| -> Result<String> { Ok(field(key)?.clone()) };
        let config: NodeConfig = serde_norway::from_str(&yaml("config")?)
            .map_err(|e| bad(format!("recorded config: {e}")))?;
        config
            .validate()
            .map_err(|e| bad(format!("recorded config: {e}")))?;
        let layout: Layout = serde_norway::from_str(&yaml("layout")?)
            .map_err(|e| bad(format!("recorded layout: {e}")))?;
        layout
            .validate()
            .map_err(|e| bad(format!("recorded layout: {e}")))?;
        let turbine: Turbine = serde_norway::from_str(&yaml("turbine")?)
            .map_err(|e| bad(format!("recorded turbine: {e}")))?;
        turbine
            .validate()
            .map_err(|e| bad(format!("recorded turbine: {e}")))?;
        let table = session
            .get(YAW_TABLE_METADATA)
            .map(|json| {
                let table: YawTable = serde_json::from_str(json)
                    .map_err(|e| bad(format!("recorded yaw table: {e}")))?;
                table
                    .validate()
                    .map_err(|e| bad(format!("recorded yaw table: {e}")))?;
                Ok(table)
            })
            .transpose()?;

        let mut messages = Vec::new();
        let mut truncated = None;
        let stream = mcap::MessageStream::new_with_options(&bytes, lenient)
            .map_err(|e| bad(e.to_string()))?;
        for m in stream {
            match m {
                Ok(m) => messages.push(Recorded {
                    topic: m.channel.topic.clone(),
                    log_time: m.log_time,
                    data: m.data.into_owned(),
                }),
                Err(e) if is_cut(&e) => {
                    truncated = Some(format!("after {} messages: {e}", messages.len()));
                    break;
                }
                Err(e) => {
                    return Err(bad(format!(
                        "damaged after {} messages (of {} bytes): {e}",
                        messages.len(),
                        bytes.len()
                    )))
                }
            }
        }
        Ok(Recording {
            path: path.to_owned(),
            session,
            config,
            farm: Farm {
                layout,
                turbine,
                table,
            },
            messages,
            truncated,
        })
    }
}

/// Whether a read error means the file was cut short (a recorder that stopped mid-write,
/// replayed as far as it goes) rather than damaged inside (refused).
fn is_cut(e: &mcap::McapError) -> bool {
    // A record longer than what is left of the file is one whose end was never written.
    matches!(
        e,
        mcap::McapError::UnexpectedEof
            | mcap::McapError::UnexpectedEoc
            | mcap::McapError::RecordTooLarge { .. }
    )
}

/// How to score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoreOptions {
    /// Evaluations of the strong optimiser that gives the upper bound (anytime, warm-started
    /// from the decision); 0 skips scoring.
    pub bound_evaluations: u64,
}

impl Default for ScoreOptions {
    fn default() -> Self {
        ScoreOptions {
            bound_evaluations: 20_000,
        }
    }
}

/// One decision, replayed and scored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecisionReport {
    pub sequence: u64,
    /// Seconds since the recording's first message.
    pub t: f64,
    pub reproduced: bool,
    pub fallback: String,
    pub wind: Option<WindCondition>,
    /// Farm power by the wake simulator at the recorded wind [W]: at the decided yaw, at zero
    /// yaw, and at the strong optimiser's yaw (the upper bound). None for fallbacks or when
    /// scoring is off.
    pub power_decided: Option<f64>,
    pub power_zero: Option<f64>,
    pub power_bound: Option<f64>,
}

/// What a replay found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub recordings: Vec<String>,
    pub source: String,
    pub messages: u64,
    /// Messages that did not decode (counted, skipped).
    pub undecodable: u64,
    pub truncated: Vec<String>,
    pub decisions: u64,
    pub decisions_reproduced: u64,
    pub setpoints: u64,
    pub setpoints_reproduced: u64,
    pub fallbacks: u64,
    pub scoring_model: String,
    pub bound_evaluations: u64,
    /// Over the scored decisions: mean gain over zero yaw at the decided yaw and at the
    /// bound, and the share of the bound's gain that the decisions captured.
    pub mean_gain_decided: Option<f64>,
    pub mean_gain_bound: Option<f64>,
    pub captured: Option<f64>,
    /// Steering travel [deg per turbine-hour]: the change of the recorded setpoints' offsets,
    /// what steering asks of the drives on top of following the wind (greedy: 0). The
    /// drives' own travel is the plant's to count: the recording holds the measured
    /// direction only, not the true one the nacelles' headings are measured against.
    pub steering_travel: Option<f64>,
    pub per_decision: Vec<DecisionReport>,
}

impl Report {
    pub fn reproduced(&self) -> bool {
        self.decisions_reproduced == self.decisions && self.setpoints_reproduced == self.setpoints
    }

    /// Farm power per decision by the wake simulator: decided, zero yaw and the upper bound.
    pub fn figure(&self) -> TimeSeriesFigure {
        let line = |label: &str, colour, f: fn(&DecisionReport) -> Option<f64>| Series {
            label: label.into(),
            colour,
            mark: Mark::Line,
            points: self
                .per_decision
                .iter()
                .filter_map(|d| Some((d.t / 60.0, f(d)? / 1e6)))
                .collect(),
        };
        TimeSeriesFigure {
            title: format!("replay of {}", self.recordings.first().map_or("", |r| r)),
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
    }
}

/// Replays recordings of one session, in order, through a fresh control core.
pub fn replay(recordings: &[Recording], score: ScoreOptions) -> Result<Report> {
    let first = recordings
        .first()
        .ok_or_else(|| Error::invalid("recordings", "none given"))?;
    let config = &first.config;
    crate::error::check_distinct_files("recordings", recordings.iter().map(|r| r.path.as_path()))?;
    if let Some(other) = recordings[1..]
        .iter()
        .find(|r| r.config != *config || r.farm != first.farm)
    {
        return Err(Error::invalid(
            "recordings",
            format!(
                "{} is from another session than {}",
                other.path.display(),
                first.path.display()
            ),
        ));
    }
    // The controller's own objective; decisions are scored by the wake simulator with the
    // recorded variant and rotor average whatever the objective was.
    let objective = config.objective.load(&first.farm.turbine)?;
    let model = WakeModel::new(
        first.farm.turbine.clone(),
        config.objective.variant,
        config.objective.rotor_average,
    );
    let xy = first.farm.layout.positions();
    // The recorded clock drives the session: it decides and publishes where the recording did.
    let mut session = Session::new(config, &first.farm, objective.as_ref(), None)
        .map_err(|e| e.within("recorded config"))?;
    let topics = &config.topics;
    let mut report = Report {
        recordings: recordings
            .iter()
            .map(|r| r.path.display().to_string())
            .collect(),
        source: first.session.get("source").cloned().unwrap_or_default(),
        messages: 0,
        undecodable: 0,
        truncated: recordings
            .iter()
            .filter_map(|r| {
                r.truncated
                    .as_ref()
                    .map(|t| format!("{}: {t}", r.path.display()))
            })
            .collect(),
        decisions: 0,
        decisions_reproduced: 0,
        setpoints: 0,
        setpoints_reproduced: 0,
        fallbacks: 0,
        scoring_model: format!(
            "wake_model ({}, {})",
            model.variant.as_str(),
            model.rotor_average.as_str()
        ),
        bound_evaluations: score.bound_evaluations,
        mean_gain_decided: None,
        mean_gain_bound: None,
        captured: None,
        steering_travel: None,
        per_decision: Vec::new(),
    };
    let mut steering = SteeringTravel::default();
    let start = recordings
        .iter()
        .flat_map(|r| r.messages.first())
        .map(|m| m.log_time)
        .next()
        .unwrap_or(0);
    let mut decided = Vec::new();
    for m in recordings.iter().flat_map(|r| &r.messages) {
        report.messages += 1;
        let now = m.log_time as i64;
        let topic = m.topic.as_str();
        // A refused input is the controller's business, counted in its decisions.
        let ok = if topic == topics.wind_condition {
            match from_cdr::<msgs::WindCondition>(&m.data) {
                Ok(w) => {
                    let _refused = session.on_wind(now, &w)?;
                    true
                }
                Err(_) => false,
            }
        } else if topic == topics.turbine_states {
            match from_cdr::<msgs::TurbineStates>(&m.data) {
                Ok(s) => {
                    let _refused = session.on_turbines(now, &s)?;
                    true
                }
                Err(_) => false,
            }
        } else if topic == topics.decision {
            // The node decided here whatever became of the record: so does the replay.
            let mut ours = session.decide(now)?.decision;
            let recorded = from_cdr::<msgs::Decision>(&m.data).ok();
            if let Some(r) = &recorded {
                ours.compute_seconds = r.compute_seconds;
            }
            let reproduced = recorded.is_some() && to_cdr(&ours)? == m.data;
            let shown = recorded.as_ref().unwrap_or(&ours);
            report.decisions += 1;
            report.decisions_reproduced += reproduced as u64;
            report.fallbacks += !shown.fallback.is_empty() as u64;
            report.per_decision.push(DecisionReport {
                sequence: shown.sequence,
                t: (m.log_time.saturating_sub(start)) as f64 / 1e9,
                reproduced,
                fallback: shown.fallback.clone(),
                wind: None,
                power_decided: None,
                power_zero: None,
                power_bound: None,
            });
            let ok = recorded.is_some();
            decided.push(recorded);
            ok
        } else if topic == topics.yaw_setpoints {
            report.setpoints += 1;
            let reproduced = match session.setpoints(now)? {
                Some(ours) => to_cdr(&ours)? == m.data,
                None => false,
            };
            report.setpoints_reproduced += reproduced as u64;
            match from_cdr::<msgs::YawSetpoints>(&m.data) {
                Ok(recorded) => {
                    steering.add(m.log_time, &recorded);
                    true
                }
                Err(_) => false,
            }
        } else {
            true // another topic: not the controller's business
        };
        report.undecodable += !ok as u64;
    }
    if report.decisions == 0 && report.setpoints == 0 {
        return Err(Error::Parse {
            path: first.path.clone(),
            reason: "holds no decision and no setpoint: nothing to replay".into(),
        });
    }
    report.steering_travel = steering.per_turbine_hour();
    if score.bound_evaluations > 0 {
        score_decisions(&mut report, &decided, config, &model, &xy, score)?;
    }
    Ok(report)
}

/// Sums the change of commanded offsets over consecutive setpoints.
#[derive(Default)]
struct SteeringTravel {
    /// Log time of the first setpoints [ns]; log time and offsets of the last.
    first: Option<u64>,
    last: Option<(u64, Vec<f64>)>,
    degrees: f64,
}

impl SteeringTravel {
    fn add(&mut self, t: u64, s: &msgs::YawSetpoints) {
        if let Some((_, before)) = &self.last {
            if before.len() == s.yaw_offset.len() {
                self.degrees += before
                    .iter()
                    .zip(&s.yaw_offset)
                    .map(|(a, b)| (b - a).abs())
                    .filter(|d| d.is_finite())
                    .sum::<f64>();
            }
        }
        self.first.get_or_insert(t);
        self.last = Some((t, s.yaw_offset.clone()));
    }

    fn per_turbine_hour(&self) -> Option<f64> {
        let (first, (last, offsets)) = (self.first?, self.last.as_ref()?);
        let hours = last.saturating_sub(first) as f64 / 3.6e12;
        (hours > 0.0 && !offsets.is_empty()).then(|| self.degrees / (offsets.len() as f64 * hours))
    }
}

/// What an upper bound depends on.
#[derive(PartialEq)]
struct BoundKey {
    wind: [u64; 3],
    available: Vec<bool>,
}

/// Fills in the wake simulator's view of each steering decision.
fn score_decisions(
    report: &mut Report,
    decided: &[Option<msgs::Decision>],
    config: &NodeConfig,
    model: &WakeModel,
    xy: &[[f64; 2]],
    score: ScoreOptions,
) -> Result<()> {
    let n = xy.len();
    let bounds = (config.control.yaw_min, config.control.yaw_max);
    let strong = Optimiser::Anytime(Default::default());
    let (mut gains, mut bound_gains) = (Vec::new(), Vec::new());
    // Held decisions repeat their wind and availability: bound those once.
    let mut last_bound: Option<(BoundKey, f64)> = None;
    for (row, d) in report.per_decision.iter_mut().zip(decided) {
        let Some(d) = d else { continue };
        if !d.fallback.is_empty() || d.yaw_offset.len() != n || d.available.len() != n {
            continue;
        }
        let wind = WindCondition::new(d.wind.speed, d.wind.direction, d.wind.turbulence_intensity);
        if wind.validate().is_err() {
            continue;
        }
        let mut batch = d.yaw_offset.clone();
        batch.extend(std::iter::repeat_n(0.0, n));
        let power = available_power_batch(model, xy, &d.available, wind, &batch)?;
        let decided_power: f64 = power[..n].iter().sum();
        let zero: f64 = power[n..].iter().sum();
        let key = BoundKey {
            wind: [wind.ws, wind.wd, wind.ti].map(f64::to_bits),
            available: d.available.clone(),
        };
        let bound = match &last_bound {
            Some((k, b)) if *k == key => *b,
            _ => {
                let r = optimise_farm(
                    model,
                    xy,
                    &d.available,
                    wind,
                    bounds,
                    &strong,
                    Budget {
                        evaluations: Some(score.bound_evaluations),
                        seconds: None,
                    },
                    Some(&d.yaw_offset),
                    None,
                )?;
                let b = r.outcome.farm_power.max(decided_power);
                last_bound = Some((key, b));
                b
            }
        };
        row.wind = Some(wind);
        row.power_decided = Some(decided_power);
        row.power_zero = Some(zero);
        row.power_bound = Some(bound);
        if zero > 0.0 {
            gains.push(decided_power / zero - 1.0);
            bound_gains.push(bound / zero - 1.0);
        }
    }
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    report.mean_gain_decided = mean(&gains);
    report.mean_gain_bound = mean(&bound_gains);
    report.captured = match (report.mean_gain_decided, report.mean_gain_bound) {
        (Some(g), Some(b)) if b > 0.0 => Some(g / b),
        _ => None,
    };
    Ok(())
}
