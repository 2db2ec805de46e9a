//! The dry run: a recorded wind time series through a [`Session`] offline, with the node's
//! schedule and recording, and no DDS. The clock ticks once per setpoint period from the
//! series' first time to its last, skipping the rest of a gap once the wind has been stale
//! for ten decision periods; turbine states arrive every tick, all available but those named
//! unavailable.

use std::path::Path;

use crate::control::config::NodeConfig;
use crate::control::session::{Session, SessionReport, Tick};
use crate::error::{Error, Result};
use crate::io::msgs::{self, Header, Time};
use crate::io::record::Recorder;
use crate::objective::WindCondition;

/// A dry run's outcome: the session's report and the mean predicted gain of its decisions
/// that did not fall back.
#[derive(Debug, Clone)]
pub struct DryRunReport {
    pub session: SessionReport,
    pub mean_gain: f64,
}

fn ns(t: f64) -> i64 {
    (t * 1e9).round() as i64
}

fn header(now: i64) -> Header {
    Header {
        stamp: Time::from_nanos(now),
        frame_id: String::new(),
    }
}

/// The predicted gain of a decision over zero yaw (0 when there is no baseline).
pub fn predicted_gain(d: &msgs::Decision) -> f64 {
    if d.baseline_farm_power > 0.0 {
        d.predicted_farm_power / d.baseline_farm_power - 1.0
    } else {
        0.0
    }
}

/// Runs `wind` (times [s], in order) through the control core as `config` sets it up,
/// recording to `dir`; `on_decision` sees each decision with its time since the start [s].
pub fn dry_run(
    config: &NodeConfig,
    wind: &[(f64, WindCondition)],
    unavailable: &[String],
    dir: &Path,
    mut on_decision: impl FnMut(&msgs::Decision, f64) -> Result<()>,
) -> Result<DryRunReport> {
    let (Some(first), Some(last)) = (wind.first(), wind.last()) else {
        return Err(Error::invalid("wind", "the series has no rows"));
    };
    let (farm, model) = config.load_farm()?;
    let ids = farm.layout.ids();
    if let Some(id) = unavailable.iter().find(|id| !ids.contains(id)) {
        return Err(Error::invalid(
            "unavailable",
            format!("unknown turbine id {id:?}"),
        ));
    }
    let recorder = Recorder::create(
        dir,
        "dry_run",
        config.recorded_topics(),
        config.session_metadata(&farm, "dry-run"),
        config.rotation(),
    )?;
    let mut session = Session::new(config, &farm, model.as_ref(), Some(recorder))?;
    let states = |now: i64| msgs::TurbineStates {
        header: header(now),
        turbines: ids
            .iter()
            .map(|id| msgs::TurbineState {
                turbine_id: id.clone(),
                available: !unavailable.contains(id),
                yaw_offset: 0.0,
                power: 0.0,
                wind_speed: f64::NAN,
            })
            .collect(),
    };
    let (start, end, step) = (ns(first.0), ns(last.0), ns(config.setpoint_period).max(1));
    // A gap costs the fallback decisions of this stretch, then the clock jumps.
    let stale = ns(config.control.wind_timeout) + 10 * ns(config.control_period);
    let mut rows = wind.iter().peekable();
    let mut gains = Vec::new();
    let (mut now, mut last_wind) = (start, start);
    while now <= end {
        while let Some((t, w)) = rows.next_if(|(t, _)| ns(*t) <= now) {
            last_wind = ns(*t);
            let msg = msgs::WindCondition {
                header: header(ns(*t)),
                speed: w.ws,
                direction: w.wd,
                turbulence_intensity: w.ti,
            };
            if let Err(e) = session.on_wind(ns(*t), &msg)? {
                tracing::warn!("t = {t} s: {e}");
            }
        }
        if let Err(e) = session.on_turbines(now, &states(now))? {
            tracing::warn!("{e}");
        }
        if session.tick(now)? == Tick::Decide {
            let out = session.decide(now)?;
            let d = &out.decision;
            if d.fallback.is_empty() {
                gains.push(predicted_gain(d));
            }
            on_decision(d, (now - start) as f64 / 1e9)?;
        }
        now += step;
        // A gap in the series well past the wind timeout: after ten decision periods of
        // stale wind, jump (on the tick grid) to the next row, so that a gap costs a few
        // decisions, not one per period of the gap.
        if let Some((t, _)) = rows.peek() {
            let next = ns(*t);
            if now > last_wind + stale && next > now {
                now += (next - now) / step * step;
            }
        }
    }
    Ok(DryRunReport {
        session: session.finish(),
        // An empty sum is −0.0, which would print as "-0.00 %".
        mean_gain: if gains.is_empty() {
            0.0
        } else {
            gains.iter().sum::<f64>() / gains.len() as f64
        },
    })
}
