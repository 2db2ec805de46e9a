//! The ROS 2 adapter: node `wakesteer_controller` on ros2-client/rustdds under tokio. It only
//! moves messages between DDS and the control core ([`crate::control`]) and records them; all
//! decisions are made there.
//!
//! It honours `ROS_DOMAIN_ID`, and `ROS_LOCALHOST_ONLY=1` or
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`, which keep discovery and data on 127.0.0.1
//! (ros2-client reads none of these itself).

use std::future::Future;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use anyhow::{anyhow, Context as _, Result};
use futures::StreamExt;
use ros2_client::{
    qos::{Durability, History, WhenFull},
    Context, Message, MessageTypeName, Name, NodeName, NodeOptions, QosProfile,
};
use rustdds::DomainParticipantBuilder;

use crate::config::NodeConfig;
use crate::control::Controller;
use crate::msgs;
use crate::record::Recorder;

impl Message for msgs::WindCondition {}
impl Message for msgs::TurbineStates {}
impl Message for msgs::YawSetpoints {}
impl Message for msgs::Decision {}

/// The DDS domain and whether to stay on loopback, from the ROS 2 environment variables.
pub fn domain_from_env() -> Result<(u16, bool)> {
    let domain = match std::env::var("ROS_DOMAIN_ID") {
        Ok(v) if !v.trim().is_empty() => v
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or_else(|| anyhow!("ROS_DOMAIN_ID={v:?} is not a domain id (0-232)"))?,
        _ => 0,
    };
    let localhost = std::env::var("ROS_LOCALHOST_ONLY").is_ok_and(|v| v.trim() == "1")
        || std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .is_ok_and(|v| v.trim().eq_ignore_ascii_case("LOCALHOST"));
    Ok((domain, localhost))
}

/// A ros2-client context for the environment's domain (loopback-only when asked).
pub fn context_from_env() -> Result<Context> {
    let (domain, localhost) = domain_from_env()?;
    let mut builder = DomainParticipantBuilder::new(domain);
    if localhost {
        builder = builder.with_only_networks([std::net::Ipv4Addr::LOCALHOST]);
    }
    let participant = builder
        .build()
        .map_err(|e| anyhow!("DDS participant: {e:?}"))?;
    Context::from_domain_participant(participant).map_err(|e| anyhow!("ROS context: {e:?}"))
}

/// `/a/b/c` → namespace `/a/b`, base name `c`.
fn topic_name(full: &str) -> Result<Name> {
    let (ns, base) = full
        .rsplit_once('/')
        .ok_or_else(|| anyhow!("topic {full:?} must start with /"))?;
    Name::new(if ns.is_empty() { "/" } else { ns }, base)
        .map_err(|e| anyhow!("topic {full:?}: {e:?}"))
}

fn qos(depth: u32, transient_local: bool) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(if transient_local {
            Durability::TransientLocal
        } else {
            Durability::Volatile
        })
        .history(History::KeepLast {
            depth: depth as usize,
        })
}

fn now_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

/// Runs the controller node until `stop` resolves.
pub async fn run(config: NodeConfig, stop: impl Future<Output = ()>) -> Result<()> {
    let (layout, model) = config.load_farm()?;
    let mut controller = Controller::new(
        config.control.clone(),
        layout.ids(),
        layout.positions(),
        &model,
    )
    .map_err(|e| anyhow!("controller: {e}"))?;
    let mut recorder = if config.recording.dir.as_os_str().is_empty() {
        None
    } else {
        let session = config.session_metadata(&layout, "node");
        Some(Recorder::create(
            &config.recording.dir,
            &format!("wakesteer_{}", now_ns() / 1_000_000_000),
            config.recorded_topics(),
            session,
            config.rotation(),
        )?)
    };

    let context = context_from_env()?;
    let mut node = context
        .new_node(
            NodeName::new("/", "wakesteer_controller").map_err(|e| anyhow!("{e:?}"))?,
            NodeOptions::new(),
        )
        .map_err(|e| anyhow!("ROS node: {e:?}"))?;
    let t = &config.topics;
    let input = qos(t.depth, false);
    let topic = |node: &mut ros2_client::Node, name: &str, ty: &str, q: &QosProfile| {
        node.create_topic(
            &topic_name(name)?,
            MessageTypeName::new("wakesteer_msgs", ty),
            q,
        )
        .map_err(|e| anyhow!("topic {name}: {e:?}"))
    };
    let wind_topic = topic(&mut node, &t.wind_condition, "WindCondition", &input)?;
    let states_topic = topic(&mut node, &t.turbine_states, "TurbineStates", &input)?;
    let setpoint_qos = qos(1, true);
    let setpoints_topic = topic(&mut node, &t.yaw_setpoints, "YawSetpoints", &setpoint_qos)?;
    let decision_topic = topic(&mut node, &t.decision, "Decision", &input)?;
    let wind_sub = node
        .create_subscription::<msgs::WindCondition>(&wind_topic, None)
        .map_err(|e| anyhow!("{e:?}"))?;
    let states_sub = node
        .create_subscription::<msgs::TurbineStates>(&states_topic, None)
        .map_err(|e| anyhow!("{e:?}"))?;
    let setpoints_pub = node
        .create_publisher::<msgs::YawSetpoints>(&setpoints_topic, None)
        .map_err(|e| anyhow!("{e:?}"))?;
    let decision_pub = node
        .create_publisher::<msgs::Decision>(&decision_topic, None)
        .map_err(|e| anyhow!("{e:?}"))?;

    let mut wind_stream = Box::pin(wind_sub.async_stream());
    let mut states_stream = Box::pin(states_sub.async_stream());
    let mut setpoint_tick = tokio::time::interval(Duration::from_secs_f64(config.setpoint_period));
    let mut decision_tick = tokio::time::interval(Duration::from_secs_f64(config.control_period));
    decision_tick.tick().await; // the first tick is immediate: decide after one period
    tokio::pin!(stop);
    tracing::info!(
        "wakesteer_controller up: {} turbines, deciding every {} s",
        layout.len(),
        config.control_period
    );
    let ns = |v: i64| v.max(0) as u64;
    loop {
        tokio::select! {
            Some(r) = wind_stream.next() => match r {
                Ok((msg, _)) => {
                    let now = now_ns();
                    if let Some(rec) = &mut recorder { rec.write(&t.wind_condition, ns(now), ns(msg.header.stamp.as_nanos()), &msg)?; }
                    if let Err(e) = controller.on_wind(now, &msg) { tracing::warn!("{e}"); }
                }
                Err(e) => tracing::warn!("wind message not decoded: {e:?}"),
            },
            Some(r) = states_stream.next() => match r {
                Ok((msg, _)) => {
                    let now = now_ns();
                    if let Some(rec) = &mut recorder { rec.write(&t.turbine_states, ns(now), ns(msg.header.stamp.as_nanos()), &msg)?; }
                    if let Err(e) = controller.on_turbines(now, &msg) { tracing::warn!("{e}"); }
                }
                Err(e) => tracing::warn!("turbine states not decoded: {e:?}"),
            },
            _ = setpoint_tick.tick() => {
                let now = now_ns();
                let sp = controller.setpoints(now);
                if let Some(rec) = &mut recorder { rec.write(&t.yaw_setpoints, ns(now), ns(now), &sp)?; }
                setpoints_pub.async_publish(sp).await.map_err(|e| anyhow!("publishing setpoints: {e:?}"))?;
            },
            _ = decision_tick.tick() => {
                let now = now_ns();
                // Optimising blocks this task for up to the budget; DDS queues input meanwhile.
                let out = tokio::task::block_in_place(|| controller.decide(now));
                if !out.decision.fallback.is_empty() { tracing::warn!("decision {}: fallback: {}", out.decision.sequence, out.decision.fallback); }
                if let Some(rec) = &mut recorder {
                    rec.write(&t.decision, ns(now), ns(now), &out.decision)?;
                    rec.write(&t.yaw_setpoints, ns(now), ns(now), &out.setpoints)?;
                    rec.flush()?;
                }
                decision_pub.async_publish(out.decision).await.map_err(|e| anyhow!("publishing decision: {e:?}"))?;
                setpoints_pub.async_publish(out.setpoints).await.map_err(|e| anyhow!("publishing setpoints: {e:?}"))?;
            },
            _ = &mut stop => break,
        }
    }
    if let Some(rec) = recorder {
        let files = rec.finish().context("finishing the recording")?;
        tracing::info!(
            "recorded {}",
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    drop(node);
    drop(context);
    Ok(())
}
