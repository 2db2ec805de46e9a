//! The session driver: one control core, its schedule and its recorder, clocked by the caller.
//!
//! The node (wall or `/clock` time), the dry run (a wind series, tick by tick) and replay (the
//! recorded log times) all drive a [`Session`], so they share one schedule, one way of
//! recording and one way of feeding the core. The clock is the `now` each call passes [ns].

use std::path::PathBuf;

use crate::control::config::{Farm, NodeConfig, Topics};
use crate::control::{Controller, Counters, Output, Rejected, Steering};
use crate::error::{Error, Result};
use crate::io::msgs;
use crate::io::record::Recorder;
use crate::memory::{self, HourlyMemory};
use crate::objective::FarmModel;

/// When setpoints and decisions fall due [ns].
#[derive(Debug, Clone)]
pub struct Schedule {
    control_ns: i64,
    setpoint_ns: i64,
    next_decision: Option<i64>,
    next_setpoint: i64,
}

impl Schedule {
    pub fn new(control_period: f64, setpoint_period: f64) -> Self {
        Schedule {
            control_ns: ((control_period * 1e9).round() as i64).max(1),
            setpoint_ns: ((setpoint_period * 1e9).round() as i64).max(1),
            next_decision: None,
            next_setpoint: 0,
        }
    }

    /// The control period [ns].
    pub fn control_ns(&self) -> i64 {
        self.control_ns
    }

    /// Starts over, as at the first call (the clock went back).
    pub fn restart(&mut self) {
        self.next_decision = None;
    }

    /// (decide, publish setpoints) at `now`. Decisions fall on whole multiples of the control
    /// period of the clock (so a sim-time plant knows the instants), the first at most one
    /// period after the first call (or restart), when setpoints are published too; a late
    /// call decides once and skips the periods it missed. Setpoints that `can_publish` says
    /// cannot go out yet stay due.
    pub fn due(&mut self, now: i64, can_publish: bool) -> (bool, bool) {
        let control = self.control_ns;
        let next = *self.next_decision.get_or_insert_with(|| {
            self.next_setpoint = now;
            (now.div_euclid(control) + 1) * control
        });
        let decide = now >= next;
        if decide {
            let behind = (now - next) / self.control_ns;
            self.next_decision = Some(next + (behind + 1) * self.control_ns);
        }
        let publish = decide || (can_publish && now >= self.next_setpoint);
        if publish {
            self.next_setpoint = now + self.setpoint_ns;
        }
        (decide, publish)
    }
}

/// What a [`Session::tick`] found due, for the caller to publish.
#[derive(Debug, Clone, PartialEq)]
pub enum Tick {
    /// Nothing fell due.
    Idle,
    /// The setpoints fell due (no decision); they are recorded. None fall due before the
    /// core knows what to command (see [`Controller::setpoints`]).
    Setpoints(msgs::YawSetpoints),
    /// A decision fell due: the caller makes it with [`Session::decide`] at the same time,
    /// where it may block (optimising takes up to the budget).
    Decide,
}

/// What a session did, once finished.
#[derive(Debug, Clone, Default)]
pub struct SessionReport {
    pub decisions: u64,
    pub counters: Counters,
    /// Wall time of each decision [s], in order.
    pub compute_seconds: Vec<f64>,
    /// The recording's files, in order (none when not recording).
    pub files: Vec<PathBuf>,
    /// What the node's transport did (all zero outside the node).
    pub transport: Transport,
    /// The process's memory right after each decision, by hour.
    pub memory: HourlyMemory,
}

/// What the node's transport did, which the core and its recording do not see.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Transport {
    /// Times the node joined DDS again after hearing nothing.
    pub rejoins: u64,
    /// Samples lost before the node read them, by the gaps in each publisher's sequence
    /// numbers: a keep-last queue overwritten while the node optimised or under a flood, a
    /// link that dropped them.
    pub lost_wind: u64,
    pub lost_turbines: u64,
}

/// One control session: the core, its schedule, and (optionally) the recording of every input
/// and output.
pub struct Session<'m> {
    controller: Controller<'m>,
    schedule: Schedule,
    recorder: Option<Recorder>,
    topics: Topics,
    compute_seconds: Vec<f64>,
    memory: HourlyMemory,
    /// The latest instant of a decision or setpoints [ns], which replay sees as the node did.
    clock: Option<i64>,
}

/// Log and publish times in a recording are unsigned; a clock before 1970 records as 0.
fn log_time(ns: i64) -> u64 {
    ns.max(0) as u64
}

impl<'m> Session<'m> {
    /// A session for `layout`'s farm with `config`'s control core, periods and topics,
    /// optimising `model`, recording to `recorder` if given.
    pub fn new(
        config: &NodeConfig,
        farm: &Farm,
        model: &'m dyn FarmModel,
        recorder: Option<Recorder>,
    ) -> Result<Self> {
        let mut controller = Controller::new(
            config.control.clone(),
            farm.layout.ids(),
            farm.layout.positions(),
            model,
        )?
        .with_uncertainty(config.objective.uncertainty)?;
        match (&config.control.optimiser, &farm.table) {
            (_, Some(table)) => controller = controller.with_table(table.clone())?,
            (Steering::Table(t), None) => {
                return Err(Error::invalid(
                    "control.optimiser",
                    format!("the yaw table {} is not loaded", t.path.display()),
                ))
            }
            (Steering::Search(_), None) => {}
        }
        Ok(Session {
            controller,
            schedule: Schedule::new(config.control_period, config.setpoint_period),
            recorder,
            topics: config.topics.clone(),
            compute_seconds: Vec::new(),
            memory: HourlyMemory::default(),
            clock: None,
        })
    }

    /// Looks at the clock at `now`. Time running backwards by more than a control period
    /// from the latest decision or setpoints (a restarted simulation, a clock stepped back)
    /// restarts the schedule and the core (which says so in its next decision); a smaller
    /// step back (a wall clock corrected) only delays what falls due. Only ticks, decisions
    /// and setpoints look (inputs may arrive out of order across topics), against recorded
    /// instants only; and a restarted schedule publishes setpoints at its first tick: so
    /// replay meets the jump where the node did, at their record, and decides the same.
    fn observe(&mut self, now: i64) {
        if let Some(last) = self
            .clock
            .filter(|&last| last - now > self.schedule.control_ns())
        {
            let back = (last - now) as f64 / 1e9;
            tracing::warn!("the clock went back {back} s: schedule and filters restarted");
            self.schedule.restart();
            self.controller.restart_clock(back);
            self.clock = None;
        }
    }

    /// Notes the instant `now` of a decision or setpoints.
    fn recorded_at(&mut self, now: i64) {
        self.clock = Some(self.clock.map_or(now, |last| last.max(now)));
    }

    pub fn controller(&self) -> &Controller<'m> {
        &self.controller
    }

    /// Records a wind message received at `now` and feeds it to the core. The outer error is
    /// the recording's; the inner one says why the core refused the message.
    pub fn on_wind(&mut self, now: i64, msg: &msgs::WindCondition) -> Result<Result<(), Rejected>> {
        if let Some(rec) = &mut self.recorder {
            let stamp = log_time(msg.header.stamp.as_nanos());
            rec.write(&self.topics.wind_condition, log_time(now), stamp, msg)?;
        }
        Ok(self.controller.on_wind(now, msg))
    }

    /// As [`Session::on_wind`], for turbine states.
    pub fn on_turbines(
        &mut self,
        now: i64,
        msg: &msgs::TurbineStates,
    ) -> Result<Result<(), Rejected>> {
        if let Some(rec) = &mut self.recorder {
            let stamp = log_time(msg.header.stamp.as_nanos());
            rec.write(&self.topics.turbine_states, log_time(now), stamp, msg)?;
        }
        Ok(self.controller.on_turbines(now, msg))
    }

    /// Records a message the core does not take (a simulation's truth) at `now`, if
    /// recording.
    pub fn record<T: serde::Serialize>(&mut self, topic: &str, now: i64, msg: &T) -> Result<()> {
        match &mut self.recorder {
            Some(rec) => rec.write(topic, log_time(now), log_time(now), msg),
            None => Ok(()),
        }
    }

    /// What the schedule says is due at `now`: a decision, setpoints, or nothing.
    pub fn tick(&mut self, now: i64) -> Result<Tick> {
        self.observe(now);
        let held = self.controller.setpoints(now);
        Ok(match (self.schedule.due(now, held.is_some()), held) {
            ((true, _), _) => Tick::Decide,
            ((false, true), Some(sp)) => Tick::Setpoints(self.record_setpoints(now, sp)?),
            _ => Tick::Idle,
        })
    }

    /// A decision at `now`, recorded with its setpoints and flushed, so that a killed process
    /// loses nothing already decided; it says when the recording is failing. The node and
    /// the dry run call it when [`Tick::Decide`] says so; replay where the recording decided.
    pub fn decide(&mut self, now: i64) -> Result<Output> {
        self.observe(now);
        self.recorded_at(now);
        let mut out = self.controller.decide(now);
        memory::release_free_memory();
        if let Some(usage) = memory::usage() {
            self.memory.add(now, usage);
        }
        self.compute_seconds.push(out.decision.compute_seconds);
        if let Some(rec) = &mut self.recorder {
            let t = log_time(now);
            // A decision that is recorded says the recording works: replay, recording none,
            // makes the same bytes.
            rec.resume(t);
            out.decision.recording = rec.failure().unwrap_or_default();
            rec.write(&self.topics.decision, t, t, &out.decision)?;
            rec.write(&self.topics.yaw_setpoints, t, t, &out.setpoints)?;
            rec.flush();
        }
        Ok(out)
    }

    /// The setpoints commanded at `now`, recorded (none while the core has nothing to
    /// command).
    pub fn setpoints(&mut self, now: i64) -> Result<Option<msgs::YawSetpoints>> {
        self.observe(now);
        match self.controller.setpoints(now) {
            Some(sp) => self.record_setpoints(now, sp).map(Some),
            None => Ok(None),
        }
    }

    fn record_setpoints(&mut self, now: i64, sp: msgs::YawSetpoints) -> Result<msgs::YawSetpoints> {
        self.recorded_at(now);
        if let Some(rec) = &mut self.recorder {
            let t = log_time(now);
            rec.write(&self.topics.yaw_setpoints, t, t, &sp)?;
        }
        Ok(sp)
    }

    /// Ends the session, closing the recording.
    pub fn finish(self) -> SessionReport {
        let files = match self.recorder {
            Some(rec) => rec.finish(),
            None => Vec::new(),
        };
        SessionReport {
            decisions: self.controller.decisions(),
            counters: self.controller.counters,
            compute_seconds: self.compute_seconds,
            files,
            transport: Transport::default(),
            memory: self.memory,
        }
    }
}
