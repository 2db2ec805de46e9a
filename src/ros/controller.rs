//! The controller node `wakesteer_controller`: DDS in and out of a [`Session`].

use std::future::Future;
use std::time::Duration;

use futures::StreamExt;

use super::{clock_qos, context_from_env, create_node, create_topic, now_ns, qos};
use crate::control::config::NodeConfig;
use crate::control::session::{Session, SessionReport, Tick};
use crate::error::{Error, Result};
use crate::farm::layout::Layout;
use crate::farm::turbine::Turbine;
use crate::io::msgs;
use crate::io::record::Recorder;
use crate::objective::FarmModel;

/// Runs the controller node until `stop` resolves. With `use_sim_time` its clock is the last
/// `/clock` message, and the schedule advances only as sim time does.
pub async fn run(config: NodeConfig, stop: impl Future<Output = ()>) -> Result<SessionReport> {
    let (layout, turbine, model) = config.load_farm()?;
    run_with_model(config, &layout, &turbine, model.as_ref(), stop).await
}

/// [`run`] with the objective model given instead of the one the configuration names.
pub async fn run_with_model(
    config: NodeConfig,
    layout: &Layout,
    turbine: &Turbine,
    model: &dyn FarmModel,
    stop: impl Future<Output = ()>,
) -> Result<SessionReport> {
    // DDS first: a refused domain must not leave an empty recording behind.
    let context = context_from_env()?;
    let recorder = if config.recording.dir.as_os_str().is_empty() {
        None
    } else {
        Some(Recorder::create(
            &config.recording.dir,
            &format!("wakesteer_{}", now_ns() / 1_000_000_000),
            config.recorded_topics(),
            config.session_metadata(layout, turbine, "node"),
            config.rotation(),
        )?)
    };
    let mut session = Session::new(&config, layout, model, recorder)?;

    let mut node = create_node(&context, "wakesteer_controller")?;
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
    let mut sim_now: Option<i64> = None;
    let clock = |sim_now: Option<i64>| {
        if config.use_sim_time {
            sim_now.unwrap_or(0)
        } else {
            now_ns()
        }
    };
    tokio::pin!(stop);
    tracing::info!(
        "wakesteer_controller up: {} turbines, deciding every {} s of {} time",
        layout.len(),
        config.control_period,
        if config.use_sim_time { "sim" } else { "wall" }
    );
    loop {
        let now = tokio::select! {
            Some(r) = wind_stream.next() => {
                match r {
                    Ok((msg, _)) => if let Err(e) = session.on_wind(clock(sim_now), &msg)? {
                        tracing::warn!("{e}");
                    },
                    Err(e) => tracing::warn!("wind message not decoded: {e:?}"),
                }
                continue;
            }
            Some(r) = states_stream.next() => {
                match r {
                    Ok((msg, _)) => if let Err(e) = session.on_turbines(clock(sim_now), &msg)? {
                        tracing::warn!("{e}");
                    },
                    Err(e) => tracing::warn!("turbine states not decoded: {e:?}"),
                }
                continue;
            }
            Some(r) = async { clock_stream.as_mut()?.next().await } => match r {
                Ok((msg, _)) => {
                    let now = msg.clock.as_nanos();
                    sim_now = Some(now);
                    now
                }
                Err(e) => { tracing::warn!("clock message not decoded: {e:?}"); continue; }
            },
            _ = wall_tick.tick(), if !config.use_sim_time => now_ns(),
            _ = &mut stop => break,
        };
        match session.tick(now)? {
            Tick::Idle => {}
            Tick::Setpoints(sp) => setpoints_pub
                .async_publish(sp)
                .await
                .map_err(Error::ros("publishing setpoints"))?,
            Tick::Decide => {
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
    }
    // rustdds wants readers and writers gone before their participant.
    drop((wind_stream, states_stream, clock_stream));
    drop((wind_sub, states_sub, clock_sub, setpoints_pub, decision_pub));
    let report = session.finish()?;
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
    drop(node);
    drop(context);
    Ok(report)
}
