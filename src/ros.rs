//! The ROS 2 adapter: nodes `wakesteer_controller` and `wakesteer_plant` on ros2-client/rustdds
//! under tokio. They only move messages between DDS and the control core ([`crate::control`])
//! or the simulated farm ([`crate::plant`]), and record them; all decisions are made there.
//!
//! It honours `ROS_DOMAIN_ID`, and `ROS_LOCALHOST_ONLY=1` or
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`, which keep discovery and data on 127.0.0.1
//! (ros2-client reads none of these itself).

use std::future::Future;
use std::path::PathBuf;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use anyhow::{anyhow, Context as _, Result};
use futures::StreamExt;
use ros2_client::{
    qos::{Durability, History, WhenFull},
    Context, Message, MessageTypeName, Name, NodeName, NodeOptions, QosProfile,
};
use rustdds::DomainParticipantBuilder;

use crate::config::NodeConfig;
use crate::control::{Controller, Counters};
use crate::msgs;
use crate::plant::{Plant, PlantConfig, Trace};
use crate::record::Recorder;

impl Message for msgs::WindCondition {}
impl Message for msgs::TurbineStates {}
impl Message for msgs::YawSetpoints {}
impl Message for msgs::Decision {}
impl Message for msgs::Clock {}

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

/// Creates a topic `name` of type `package/msg/ty`.
fn create_topic(
    node: &mut ros2_client::Node,
    name: &str,
    package: &str,
    ty: &str,
    q: &QosProfile,
) -> Result<rustdds::Topic> {
    node.create_topic(&topic_name(name)?, MessageTypeName::new(package, ty), q)
        .map_err(|e| anyhow!("topic {name}: {e:?}"))
}

fn create_node(context: &Context, name: &str) -> Result<ros2_client::Node> {
    context
        .new_node(
            NodeName::new("/", name).map_err(|e| anyhow!("{e:?}"))?,
            NodeOptions::new(),
        )
        .map_err(|e| anyhow!("ROS node {name}: {e:?}"))
}

/// `/clock` as ROS 2 does it: the publisher reliable, subscribers best effort, keep last 1.
fn clock_qos(reliable: bool) -> QosProfile {
    let q = qos(1, false);
    if reliable {
        q
    } else {
        q.reliability_best_effort()
    }
}

/// What the controller node did, for the caller that stopped it.
#[derive(Debug, Clone, Default)]
pub struct NodeReport {
    pub decisions: u64,
    pub counters: Counters,
    pub files: Vec<PathBuf>,
}

/// When setpoints and decisions fall due, in the node's time (wall or sim) [ns].
struct Schedule {
    control_ns: i64,
    setpoint_ns: i64,
    next_decision: Option<i64>,
    next_setpoint: i64,
    last: i64,
}

impl Schedule {
    fn new(control_period: f64, setpoint_period: f64) -> Self {
        Schedule {
            control_ns: (control_period * 1e9) as i64,
            setpoint_ns: (setpoint_period * 1e9) as i64,
            next_decision: None,
            next_setpoint: 0,
            last: i64::MIN,
        }
    }

    /// (decide, publish setpoints) at `now`. The first decision comes one control period
    /// after the first call; time running backwards (a restarted simulation) starts over.
    fn due(&mut self, now: i64) -> (bool, bool) {
        if now < self.last {
            tracing::warn!(
                "time went back by {} s: schedule restarted",
                (self.last - now) as f64 / 1e9
            );
            self.next_decision = None;
        }
        self.last = now;
        let next = *self.next_decision.get_or_insert_with(|| {
            self.next_setpoint = now;
            now + self.control_ns
        });
        let decide = now >= next;
        if decide {
            let behind = (now - next) / self.control_ns;
            self.next_decision = Some(next + (behind + 1) * self.control_ns);
        }
        let publish = decide || now >= self.next_setpoint;
        if publish {
            self.next_setpoint = now + self.setpoint_ns;
        }
        (decide, publish)
    }
}

/// Runs the controller node until `stop` resolves. With `use_sim_time` its clock is the last
/// `/clock` message, and the schedule advances only as sim time does.
pub async fn run(config: NodeConfig, stop: impl Future<Output = ()>) -> Result<NodeReport> {
    let (layout, turbine, model) = config.load_farm()?;
    let mut controller = Controller::new(
        config.control.clone(),
        layout.ids(),
        layout.positions(),
        model.as_ref(),
    )
    .map_err(|e| anyhow!("controller: {e}"))?;
    let mut recorder = if config.recording.dir.as_os_str().is_empty() {
        None
    } else {
        let session = config.session_metadata(&layout, &turbine, "node");
        Some(Recorder::create(
            &config.recording.dir,
            &format!("wakesteer_{}", now_ns() / 1_000_000_000),
            config.recorded_topics(),
            session,
            config.rotation(),
        )?)
    };

    let context = context_from_env()?;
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
        .map_err(|e| anyhow!("{e:?}"))?;
    let states_sub = node
        .create_subscription::<msgs::TurbineStates>(&states_topic, None)
        .map_err(|e| anyhow!("{e:?}"))?;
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
                .map_err(|e| anyhow!("{e:?}"))?,
        )
    } else {
        None
    };
    let setpoints_pub = node
        .create_publisher::<msgs::YawSetpoints>(&setpoints_topic, None)
        .map_err(|e| anyhow!("{e:?}"))?;
    let decision_pub = node
        .create_publisher::<msgs::Decision>(&decision_topic, None)
        .map_err(|e| anyhow!("{e:?}"))?;

    let mut wind_stream = Box::pin(wind_sub.async_stream());
    let mut states_stream = Box::pin(states_sub.async_stream());
    let mut clock_stream = clock_sub.as_ref().map(|s| Box::pin(s.async_stream()));
    // Wall time: look at the schedule often; sim time: at every /clock message.
    let mut wall_tick = tokio::time::interval(Duration::from_millis(20));
    let mut schedule = Schedule::new(config.control_period, config.setpoint_period);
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
    let ns = |v: i64| v.max(0) as u64;
    loop {
        let now = tokio::select! {
            Some(r) = wind_stream.next() => {
                match r {
                    Ok((msg, _)) => {
                        let now = clock(sim_now);
                        if let Some(rec) = &mut recorder { rec.write(&t.wind_condition, ns(now), ns(msg.header.stamp.as_nanos()), &msg)?; }
                        if let Err(e) = controller.on_wind(now, &msg) { tracing::warn!("{e}"); }
                    }
                    Err(e) => tracing::warn!("wind message not decoded: {e:?}"),
                }
                continue;
            }
            Some(r) = states_stream.next() => {
                match r {
                    Ok((msg, _)) => {
                        let now = clock(sim_now);
                        if let Some(rec) = &mut recorder { rec.write(&t.turbine_states, ns(now), ns(msg.header.stamp.as_nanos()), &msg)?; }
                        if let Err(e) = controller.on_turbines(now, &msg) { tracing::warn!("{e}"); }
                    }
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
        let (decide, publish) = schedule.due(now);
        if decide {
            // Optimising blocks this task for up to the budget; DDS queues input meanwhile.
            let out = tokio::task::block_in_place(|| controller.decide(now));
            if !out.decision.fallback.is_empty() {
                tracing::warn!(
                    "decision {}: fallback: {}",
                    out.decision.sequence,
                    out.decision.fallback
                );
            }
            if let Some(rec) = &mut recorder {
                rec.write(&t.decision, ns(now), ns(now), &out.decision)?;
                rec.write(&t.yaw_setpoints, ns(now), ns(now), &out.setpoints)?;
                rec.flush()?;
            }
            decision_pub
                .async_publish(out.decision)
                .await
                .map_err(|e| anyhow!("publishing decision: {e:?}"))?;
            setpoints_pub
                .async_publish(out.setpoints)
                .await
                .map_err(|e| anyhow!("publishing setpoints: {e:?}"))?;
        } else if publish {
            let sp = controller.setpoints(now);
            if let Some(rec) = &mut recorder {
                rec.write(&t.yaw_setpoints, ns(now), ns(now), &sp)?;
            }
            setpoints_pub
                .async_publish(sp)
                .await
                .map_err(|e| anyhow!("publishing setpoints: {e:?}"))?;
        }
    }
    // rustdds wants readers and writers gone before their participant.
    drop((wind_stream, states_stream, clock_stream));
    drop((wind_sub, states_sub, clock_sub, setpoints_pub, decision_pub));
    let mut report = NodeReport {
        decisions: controller.decisions(),
        counters: controller.counters,
        files: Vec::new(),
    };
    if let Some(rec) = recorder {
        report.files = rec.finish().context("finishing the recording")?;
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

/// Runs the plant node `wakesteer_plant` for its configured duration (or until `stop`):
/// sim time advances one step per `step / speed` wall seconds and goes out on `/clock`, with
/// wind and turbine states every publish period. Returns the plant's trace.
pub async fn run_plant(config: PlantConfig, stop: impl Future<Output = ()>) -> Result<Trace> {
    let (layout, model) = config.load_farm()?;
    let mut plant = Plant::new(&config, &layout, model)?;
    let context = context_from_env()?;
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
        .map_err(|e| anyhow!("{e:?}"))?;
    let states_pub = node
        .create_publisher::<msgs::TurbineStates>(&states_topic, None)
        .map_err(|e| anyhow!("{e:?}"))?;
    let clock_pub = node
        .create_publisher::<msgs::Clock>(&clock_topic, None)
        .map_err(|e| anyhow!("{e:?}"))?;
    let setpoints_sub = node
        .create_subscription::<msgs::YawSetpoints>(&setpoints_topic, None)
        .map_err(|e| anyhow!("{e:?}"))?;
    let mut setpoints = Box::pin(setpoints_sub.async_stream());
    let publish_clock = |now: i64| {
        clock_pub.async_publish(msgs::Clock {
            clock: msgs::Time::from_nanos(now),
        })
    };
    tokio::pin!(stop);

    if config.wait_for_controller > 0.0 {
        // Hold sim time at 0 until setpoints show that a controller hears the clock.
        let deadline =
            tokio::time::Instant::now() + Duration::from_secs_f64(config.wait_for_controller);
        let mut tick = tokio::time::interval(Duration::from_millis(100));
        loop {
            tokio::select! {
                Some(r) = setpoints.next() => if let Ok((sp, _)) = r {
                    if let Err(e) = plant.command(&sp) { tracing::warn!("{e}"); }
                    break;
                },
                _ = tick.tick() => {
                    if tokio::time::Instant::now() > deadline {
                        tracing::warn!("no controller after {} s: starting without one", config.wait_for_controller);
                        break;
                    }
                    publish_clock(0).await.map_err(|e| anyhow!("publishing clock: {e:?}"))?;
                }
                _ = &mut stop => return Ok(plant.trace),
            }
        }
    }
    tracing::info!(
        "wakesteer_plant up: {} turbines, {} s of sim time at {}x",
        layout.len(),
        config.duration,
        config.speed
    );
    let mut tick = tokio::time::interval(Duration::from_secs_f64(config.step / config.speed));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    while !plant.finished() {
        tokio::select! {
            Some(r) = setpoints.next() => match r {
                Ok((sp, _)) => if let Err(e) = plant.command(&sp) { tracing::warn!("{e}"); },
                Err(e) => tracing::warn!("setpoints not decoded: {e:?}"),
            },
            _ = tick.tick() => {
                publish_clock(plant.now()).await.map_err(|e| anyhow!("publishing clock: {e:?}"))?;
                if let Some(m) = plant.advance()? {
                    wind_pub.async_publish(m.wind).await.map_err(|e| anyhow!("publishing wind: {e:?}"))?;
                    states_pub.async_publish(m.states).await.map_err(|e| anyhow!("publishing turbine states: {e:?}"))?;
                }
            }
            _ = &mut stop => break,
        }
    }
    drop(setpoints);
    drop((setpoints_sub, wind_pub, states_pub, clock_pub));
    drop(node);
    drop(context);
    Ok(plant.trace)
}

/// The closed loop and its greedy twin: what `wakesteer demo` reports.
pub struct DemoReport {
    /// The plant steered by the controller over DDS.
    pub steered: Trace,
    /// The same plant and wind with every offset commanded 0 (run offline, no controller).
    pub greedy: Trace,
    pub node: NodeReport,
    /// Wall time of the closed-loop run [s].
    pub wall_seconds: f64,
}

/// Runs the plant and the controller (in sim time) together over DDS until the plant's
/// duration has run, then the same wind with steering off.
pub async fn run_demo(mut node: NodeConfig, plant: PlantConfig) -> Result<DemoReport> {
    node.use_sim_time = true;
    let started = std::time::Instant::now();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let controller = tokio::spawn(run(node, async {
        let _ = stop_rx.await;
    }));
    let steered = run_plant(plant.clone(), async {
        let _ = tokio::signal::ctrl_c().await;
    })
    .await;
    let _ = stop_tx.send(());
    let node = controller.await.context("controller task")??;
    let steered = steered?;
    let wall_seconds = started.elapsed().as_secs_f64();
    let (layout, model) = plant.load_farm()?;
    let greedy =
        tokio::task::block_in_place(|| Plant::new(&plant, &layout, model)?.run_open_loop())?;
    Ok(DemoReport {
        steered,
        greedy,
        node,
        wall_seconds,
    })
}
