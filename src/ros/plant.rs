//! The plant node `wakesteer_plant`: the simulated farm ([`crate::plant`]) on DDS, with the
//! sim clock it publishes on `/clock`.

use std::future::Future;
use std::time::Duration;

use futures::StreamExt;

use super::keystore::PLANT_ENCLAVE;
use super::{clock_qos, context_from_env, create_node, create_topic, qos};
use crate::error::{Error, Result};
use crate::io::msgs;
use crate::plant::{Plant, PlantConfig, Trace};

/// Runs the plant node `wakesteer_plant` for its configured duration (or until `stop`):
/// sim time advances one step per `step / speed` wall seconds at most and goes out on
/// `/clock`, after the wind and turbine states of each publish period. In lockstep it waits
/// at each control instant for the controller's setpoints of that instant (or counts an
/// overrun). Returns the plant's trace.
pub async fn run_plant(config: PlantConfig, stop: impl Future<Output = ()>) -> Result<Trace> {
    let (layout, model) = config.load_farm()?;
    let mut plant = Plant::new(&config, &layout, model)?;
    let context = context_from_env(config.security.as_ref(), PLANT_ENCLAVE)?;
    let mut node = create_node(&context, "wakesteer_plant")?;
    let t = &config.topics;
    let pkg = "wakesteer_msgs";
    let output = qos(t.depth, false);
    let wind_topic = create_topic(&mut node, &t.wind_condition, pkg, "WindCondition", &output)?;
    let states_topic = create_topic(&mut node, &t.turbine_states, pkg, "TurbineStates", &output)?;
    let setpoints_topic = create_topic(
        &mut node,
        &t.yaw_setpoints,
        pkg,
        "YawSetpoints",
        &qos(1, true),
    )?;
    let clock_topic = create_topic(
        &mut node,
        &t.clock,
        "rosgraph_msgs",
        "Clock",
        &clock_qos(true),
    )?;
    let wind_pub = node
        .create_publisher::<msgs::WindCondition>(&wind_topic, None)
        .map_err(Error::ros("publisher of wind"))?;
    let states_pub = node
        .create_publisher::<msgs::TurbineStates>(&states_topic, None)
        .map_err(Error::ros("publisher of turbine states"))?;
    let clock_pub = node
        .create_publisher::<msgs::Clock>(&clock_topic, None)
        .map_err(Error::ros("publisher of the clock"))?;
    let setpoints_sub = node
        .create_subscription::<msgs::YawSetpoints>(&setpoints_topic, None)
        .map_err(Error::ros("subscribing to setpoints"))?;
    let mut setpoints = Box::pin(setpoints_sub.async_stream());
    let publish_clock = |now: i64| {
        clock_pub.async_publish(msgs::Clock {
            clock: msgs::Time::from_nanos(now),
        })
    };
    tokio::pin!(stop);
    let apply = |plant: &mut Plant, r: Result<(msgs::YawSetpoints, _), _>| match r {
        Ok((sp, _)) => {
            let stamp = sp.header.stamp.as_nanos();
            if let Err(e) = plant.command(&sp) {
                tracing::warn!("{e}");
            }
            Some(stamp)
        }
        Err(e) => {
            tracing::warn!("setpoints not decoded: {e:?}");
            None
        }
    };
    let mut lockstep = config.lockstep;

    if config.wait_for_controller > 0.0 {
        // Hold sim time at 0 until setpoints show that a controller hears the clock and the
        // turbines (it commands nothing before they report).
        let states = plant.states()?;
        let deadline =
            tokio::time::Instant::now() + Duration::from_secs_f64(config.wait_for_controller);
        let mut tick = tokio::time::interval(Duration::from_millis(100));
        loop {
            tokio::select! {
                Some(r) = setpoints.next() => if apply(&mut plant, r).is_some() { break },
                _ = tick.tick() => {
                    if tokio::time::Instant::now() > deadline {
                        tracing::warn!("no controller after {} s: starting without one, and without lockstep", config.wait_for_controller);
                        lockstep = None;
                        break;
                    }
                    states_pub
                        .async_publish(states.clone())
                        .await
                        .map_err(Error::ros("publishing turbine states"))?;
                    publish_clock(0).await.map_err(Error::ros("publishing clock"))?;
                }
                _ = &mut stop => return Ok(plant.trace),
            }
        }
    }
    tracing::info!(
        "wakesteer_plant up: {} turbines, {} s of sim time at up to {}x{}",
        layout.len(),
        config.duration,
        config.speed,
        if lockstep.is_some() {
            ", in lockstep with the controller"
        } else {
            ""
        }
    );
    // Sim time t is not published before start + t / speed of wall time; after a lockstep
    // wait it catches up.
    let start = tokio::time::Instant::now();
    'run: while !plant.finished() {
        let due = start + Duration::from_secs_f64(plant.now() as f64 / 1e9 / config.speed);
        loop {
            tokio::select! {
                Some(r) = setpoints.next() => { apply(&mut plant, r); }
                _ = tokio::time::sleep_until(due) => break,
                _ = &mut stop => break 'run,
            }
        }
        // Measurements first, then the clock that makes them due: a controller deciding at
        // this instant has them.
        let now = plant.now();
        if let Some(m) = plant.publication()? {
            wind_pub
                .async_publish(m.wind)
                .await
                .map_err(Error::ros("publishing wind"))?;
            states_pub
                .async_publish(m.states)
                .await
                .map_err(Error::ros("publishing turbine states"))?;
        }
        publish_clock(now)
            .await
            .map_err(Error::ros("publishing clock"))?;
        if let Some(l) = lockstep.filter(|l| l.due(now)) {
            let deadline = tokio::time::Instant::now() + Duration::from_secs_f64(l.timeout);
            // /clock is best effort: say it again until the decision comes.
            let mut again = tokio::time::interval(Duration::from_millis(100));
            again.tick().await;
            loop {
                tokio::select! {
                    Some(r) = setpoints.next() => if apply(&mut plant, r).is_some_and(|t| t >= now) { break },
                    _ = again.tick() => publish_clock(now).await.map_err(Error::ros("publishing clock"))?,
                    _ = tokio::time::sleep_until(deadline) => {
                        plant.trace.overruns += 1;
                        tracing::warn!(
                            "lockstep overrun: no decision for t = {} s within {} s: going on without it",
                            now as f64 / 1e9,
                            l.timeout
                        );
                        break;
                    }
                    _ = &mut stop => break 'run,
                }
            }
        }
        plant.step()?;
    }
    drop(setpoints);
    drop((setpoints_sub, wind_pub, states_pub, clock_pub));
    drop(node);
    drop(context);
    Ok(plant.trace)
}
