//! The controller node `wakesteer_controller`: DDS in and out of a [`Session`].

use std::collections::HashMap;
use std::future::Future;
use std::time::Duration;

use futures::StreamExt;
use ros2_client::Gid;

use super::keystore::CONTROLLER_ENCLAVE;
use super::{clock_qos, context_from_env, create_node, create_topic, now_ns, qos};
use crate::control::config::{Farm, NodeConfig};
use crate::control::session::{Session, SessionReport, Tick, Transport};
use crate::error::{Error, Result};
use crate::io::msgs;
use crate::io::record::{next_session, Recorder, PREVIOUS_SESSION};
use crate::objective::FarmModel;

/// How long a decision in sim time waits for inputs stamped at its instant [wall].
const SIM_INPUT_WAIT: Duration = Duration::from_secs(1);

/// What the node has received: the newest stamps [ns] (for the sim-time wait before a
/// decision), and the samples DDS lost before the node read them.
#[derive(Default)]
struct Inputs {
    wind: i64,
    states: i64,
    wind_gaps: Gaps,
    states_gaps: Gaps,
}

type Received<M> = ros2_client::ReadResult<(M, ros2_client::MessageInfo)>;

/// One input message as received.
enum Input {
    Wind(Received<msgs::WindCondition>),
    States(Received<msgs::TurbineStates>),
}

/// The next sequence number expected from each publisher of a topic, and the samples missing
/// between those seen. A publisher's first sample sets where it starts: what it sent before
/// the node heard it is not counted.
#[derive(Default)]
struct Gaps {
    next: HashMap<Gid, i64>,
    lost: u64,
}

impl Gaps {
    fn see(&mut self, info: &ros2_client::MessageInfo) {
        let seq = info.sequence_number();
        // DDS hands over each publisher's samples in order (a late one it drops itself).
        let next = self.next.entry(info.publisher_gid()).or_insert(seq);
        self.lost += seq.saturating_sub(*next).max(0) as u64;
        *next = (*next).max(seq + 1);
    }
}

impl Inputs {
    /// Feeds one received input to the session at the time `at` gives for its stamp and notes
    /// the stamp and sequence number; a refusal or an undecodable message is logged.
    fn take(
        &mut self,
        session: &mut Session<'_>,
        input: Input,
        at: impl Fn(&msgs::Time) -> i64,
    ) -> Result<()> {
        let refused = match input {
            Input::Wind(Ok((m, info))) => {
                self.wind_gaps.see(&info);
                self.wind = self.wind.max(m.header.stamp.as_nanos());
                session.on_wind(at(&m.header.stamp), &m)?
            }
            Input::States(Ok((m, info))) => {
                self.states_gaps.see(&info);
                self.states = self.states.max(m.header.stamp.as_nanos());
                session.on_turbines(at(&m.header.stamp), &m)?
            }
            Input::Wind(Err(e)) => {
                tracing::warn!("wind message not decoded: {e:?}");
                return Ok(());
            }
            Input::States(Err(e)) => {
                tracing::warn!("turbine states not decoded: {e:?}");
                return Ok(());
            }
        };
        if let Err(e) = refused {
            tracing::warn!("{e}");
        }
        Ok(())
    }

    /// Forgets the stamps (a restarted simulation's inputs start again); the losses stay.
    fn restart(&mut self) {
        (self.wind, self.states) = (0, 0);
    }
}

/// Runs the controller node until `stop` resolves. With `use_sim_time` its clock is the last
/// `/clock` message, the schedule advances only as sim time does, and a decision is made
/// once the wind and turbine states of its instant are in (or a second has passed).
pub async fn run(config: NodeConfig, stop: impl Future<Output = ()>) -> Result<SessionReport> {
    let (farm, model) = config.load_farm()?;
    run_with_model(config, &farm, model.as_ref(), stop).await
}

/// [`run`] with the objective model given instead of the one the configuration names.
pub async fn run_with_model(
    config: NodeConfig,
    farm: &Farm,
    model: &dyn FarmModel,
    stop: impl Future<Output = ()>,
) -> Result<SessionReport> {
    // DDS first: a refused domain must not leave an empty recording behind.
    let context = context_from_env(config.security.as_ref(), CONTROLLER_ENCLAVE)?;
    let recorder = if config.recording.dir.as_os_str().is_empty() {
        None
    } else {
        let dir = &config.recording.dir;
        let (name, previous) = next_session(dir, "wakesteer", (now_ns() / 1_000_000_000) as u64);
        let mut metadata = config.session_metadata(farm, "node");
        if let Some(previous) = previous {
            metadata.insert(PREVIOUS_SESSION.into(), previous);
        }
        Some(Recorder::create(
            dir,
            &name,
            config.recorded_topics(),
            metadata,
            config.rotation(),
        )?)
    };
    let mut session = Session::new(&config, farm, model, recorder)?;
    tracing::info!(
        "wakesteer_controller up: {} turbines, deciding every {} s of {} time",
        farm.layout.len(),
        config.control_period,
        if config.use_sim_time { "sim" } else { "wall" }
    );
    tokio::pin!(stop);
    let mut clock = SimClock::default();
    let mut context = context;
    let mut rejoins = 0;
    while let Served::Silent = serve(&context, &config, &mut session, &mut clock, &mut stop).await?
    {
        // Peers that lost each other for longer than the DDS participant lease do not
        // rediscover each other; a new participant is new to them.
        tracing::warn!(
            "nothing heard for {} s: rejoining DDS with a new participant",
            config.rejoin_after
        );
        drop(context);
        context = context_from_env(config.security.as_ref(), CONTROLLER_ENCLAVE)?;
        rejoins += 1;
    }
    let mut report = session.finish();
    report.transport = Transport {
        rejoins,
        lost_wind: clock.inputs.wind_gaps.lost,
        lost_turbines: clock.inputs.states_gaps.lost,
    };
    if !report.files.is_empty() {
        tracing::info!(
            "recorded {}",
            report
                .files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    drop(context);
    Ok(report)
}

/// Sim time as the node has heard it, kept across participants.
#[derive(Default)]
struct SimClock {
    /// The latest `/clock` [ns].
    now: i64,
    inputs: Inputs,
}

/// How one participant's service ended.
enum Served {
    Stopped,
    /// Nothing heard for `rejoin_after`.
    Silent,
}

/// Serves the session on one DDS participant of `context` until `stop` resolves or, with
/// `rejoin_after` set, nothing has been heard for that long.
async fn serve(
    context: &ros2_client::Context,
    config: &NodeConfig,
    session: &mut Session<'_>,
    clock: &mut SimClock,
    stop: &mut std::pin::Pin<&mut impl Future<Output = ()>>,
) -> Result<Served> {
    let mut node = create_node(context, "wakesteer_controller")?;

    let t = &config.topics;
    let input = qos(t.depth, false);
    let pkg = "wakesteer_msgs";
    let wind_topic = create_topic(&mut node, &t.wind_condition, pkg, "WindCondition", &input)?;
    let states_topic = create_topic(&mut node, &t.turbine_states, pkg, "TurbineStates", &input)?;
    let setpoint_qos = qos(1, true);
    let setpoints_topic = create_topic(
        &mut node,
        &t.yaw_setpoints,
        pkg,
        "YawSetpoints",
        &setpoint_qos,
    )?;
    let decision_topic = create_topic(&mut node, &t.decision, pkg, "Decision", &input)?;
    let wind_sub = node
        .create_subscription::<msgs::WindCondition>(&wind_topic, None)
        .map_err(Error::ros("subscribing to wind"))?;
    let states_sub = node
        .create_subscription::<msgs::TurbineStates>(&states_topic, None)
        .map_err(Error::ros("subscribing to turbine states"))?;
    let clock_sub = if config.use_sim_time {
        let topic = create_topic(
            &mut node,
            &t.clock,
            "rosgraph_msgs",
            "Clock",
            &clock_qos(false),
        )?;
        Some(
            node.create_subscription::<msgs::Clock>(&topic, Some(clock_qos(false)))
                .map_err(Error::ros("subscribing to the clock"))?,
        )
    } else {
        None
    };
    let setpoints_pub = node
        .create_publisher::<msgs::YawSetpoints>(&setpoints_topic, None)
        .map_err(Error::ros("publisher of setpoints"))?;
    let decision_pub = node
        .create_publisher::<msgs::Decision>(&decision_topic, None)
        .map_err(Error::ros("publisher of decisions"))?;

    let mut wind_stream = Box::pin(wind_sub.async_stream());
    let mut states_stream = Box::pin(states_sub.async_stream());
    let mut clock_stream = clock_sub.as_ref().map(|s| Box::pin(s.async_stream()));
    // Wall time: look at the schedule often; sim time: at every /clock message.
    let mut wall_tick = tokio::time::interval(Duration::from_millis(20));
    let rejoin_after = Duration::from_secs_f64(config.rejoin_after);
    let mut watchdog = tokio::time::interval(Duration::from_secs(1));
    let mut heard = tokio::time::Instant::now();
    let sim = config.use_sim_time;
    let control_ns = (config.control_period * 1e9).round() as i64;
    // Sim time has no transport delay: a message counts as received at its own stamp (at
    // most a control period ahead of the clock), so its place in the filter window does not
    // depend on when DDS delivered it. Wall time: when it arrived.
    let received = |stamp: &msgs::Time, sim_now: i64| {
        if sim {
            stamp.as_nanos().min(sim_now + control_ns)
        } else {
            now_ns()
        }
    };
    let served = loop {
        // Inputs before the clock: a decision falls due only once what came before it is in.
        let now = tokio::select! {
            biased;
            Some(r) = wind_stream.next() => {
                heard = tokio::time::Instant::now();
                clock.inputs.take(session, Input::Wind(r), |t| received(t, clock.now))?;
                continue;
            }
            Some(r) = states_stream.next() => {
                heard = tokio::time::Instant::now();
                clock.inputs.take(session, Input::States(r), |t| received(t, clock.now))?;
                continue;
            }
            Some(r) = async { clock_stream.as_mut()?.next().await } => match r {
                Ok((msg, _)) => {
                    heard = tokio::time::Instant::now();
                    let t = msg.clock.as_nanos();
                    if t < clock.now {
                        // A restarted simulation: the inputs so far are the old timeline's.
                        clock.inputs.restart();
                    }
                    clock.now = t;
                    t
                }
                Err(e) => { tracing::warn!("clock message not decoded: {e:?}"); continue; }
            },
            _ = wall_tick.tick(), if !sim => now_ns(),
            _ = watchdog.tick(), if !rejoin_after.is_zero() => {
                if heard.elapsed() > rejoin_after {
                    break Served::Silent;
                }
                continue;
            }
            _ = stop.as_mut() => break Served::Stopped,
        };
        match session.tick(now)? {
            Tick::Idle => {}
            Tick::Setpoints(sp) => setpoints_pub
                .async_publish(sp)
                .await
                .map_err(Error::ros("publishing setpoints"))?,
            Tick::Decide => {
                if sim {
                    // DDS orders messages within a topic, not across: wait (briefly) until
                    // both inputs have reached this instant, so the decision has every
                    // message stamped up to it.
                    let deadline = tokio::time::Instant::now() + SIM_INPUT_WAIT;
                    let inputs = &mut clock.inputs;
                    while inputs.wind < now || inputs.states < now {
                        tokio::select! {
                            Some(r) = wind_stream.next() => inputs.take(session, Input::Wind(r), |t| received(t, clock.now))?,
                            Some(r) = states_stream.next() => inputs.take(session, Input::States(r), |t| received(t, clock.now))?,
                            _ = tokio::time::sleep_until(deadline) => break,
                        }
                    }
                }
                // Optimising blocks this task for up to the budget; DDS queues input meanwhile.
                let out = tokio::task::block_in_place(|| session.decide(now))?;
                if !out.decision.fallback.is_empty() {
                    tracing::warn!(
                        "decision {}: fallback: {}",
                        out.decision.sequence,
                        out.decision.fallback
                    );
                }
                decision_pub
                    .async_publish(out.decision)
                    .await
                    .map_err(Error::ros("publishing decision"))?;
                setpoints_pub
                    .async_publish(out.setpoints)
                    .await
                    .map_err(Error::ros("publishing setpoints"))?;
            }
        }
    };
    // rustdds wants readers and writers gone before their participant.
    drop((wind_stream, states_stream, clock_stream));
    drop((wind_sub, states_sub, clock_sub, setpoints_pub, decision_pub));
    drop(node);
    Ok(served)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(publisher: u8, seq: i64) -> ros2_client::MessageInfo {
        ros2_client::MessageInfo::new(None, None, seq, Gid::from([publisher; 16]), None)
    }

    #[test]
    fn gaps_count_what_each_publisher_sent_unseen() {
        let mut gaps = Gaps::default();
        // Publisher 1 is first heard at 40: what it sent before is not counted; 42 to 44
        // never came.
        for seq in [40, 41, 45, 46] {
            gaps.see(&info(1, seq));
        }
        assert_eq!(gaps.lost, 3);
        // A second publisher (a restarted plant) keeps its own numbers.
        for seq in [1, 2, 10] {
            gaps.see(&info(2, seq));
        }
        gaps.see(&info(1, 47));
        assert_eq!(gaps.lost, 3 + 7);
    }
}
