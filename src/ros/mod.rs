//! The ROS 2 adapter: nodes `wakesteer_controller` and `wakesteer_plant` on ros2-client/rustdds
//! under tokio. They only move messages between DDS and the control core ([`crate::control`])
//! or the simulated farm ([`crate::plant`]), and record them; all decisions are made there.
//!
//! It honours `ROS_DOMAIN_ID`, and `ROS_LOCALHOST_ONLY=1` or
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`, which keep discovery and data on 127.0.0.1,
//! and the `ROS_SECURITY_*` variables ([`security`]); ros2-client reads none of these itself.

use std::time::{SystemTime, UNIX_EPOCH};

use ros2_client::{
    qos::{Durability, History, WhenFull},
    Context, Message, MessageTypeName, Name, NodeName, NodeOptions, QosProfile,
};
use rustdds::DomainParticipantBuilder;

use crate::error::{Error, Result};
use crate::io::msgs;

mod controller;
mod demo;
pub mod keystore;
mod plant;
pub mod security;

pub use controller::{run, run_with_model};
pub use demo::run_demo;
pub use plant::run_plant;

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
            .ok_or_else(|| {
                Error::invalid("ROS_DOMAIN_ID", format!("{v:?} is not a domain id (0-232)"))
            })?,
        _ => 0,
    };
    let localhost = std::env::var("ROS_LOCALHOST_ONLY").is_ok_and(|v| v.trim() == "1")
        || std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .is_ok_and(|v| v.trim().eq_ignore_ascii_case("LOCALHOST"));
    Ok((domain, localhost))
}

/// A ros2-client context for the environment's domain (loopback-only when asked), secured
/// when the node's `security` section or the environment asks, with the node's own enclave
/// `own_enclave` unless another is named.
pub fn context_from_env(
    security: Option<&crate::control::config::Security>,
    own_enclave: &str,
) -> Result<Context> {
    let enclave = security::enclave(security, own_enclave, &|k| std::env::var(k).ok())?;
    let (domain, localhost) = domain_from_env()?;
    if enclave.is_some() && domain > keystore::MAX_SECURED_DOMAIN {
        return Err(Error::invalid(
            "ROS_DOMAIN_ID",
            format!(
                "{domain}: a secured node's keystore covers domains 0-{}",
                keystore::MAX_SECURED_DOMAIN
            ),
        ));
    }
    let mut builder = DomainParticipantBuilder::new(domain);
    if localhost {
        builder = builder.with_only_networks([std::net::Ipv4Addr::LOCALHOST]);
    }
    if let Some(dir) = &enclave {
        // SROS2's keys are unencrypted (and rustdds reads no other).
        builder = builder.builtin_security(
            rustdds::DomainParticipantSecurityConfigFiles::with_ros_default_names(
                dir,
                String::new(),
            ),
        );
    }
    let participant = builder.build().map_err(Error::ros("DDS participant"))?;
    Context::from_domain_participant(participant).map_err(Error::ros("ROS context"))
}

/// `/a/b/c` → namespace `/a/b`, base name `c`.
fn topic_name(full: &str) -> Result<Name> {
    let (ns, base) = full
        .rsplit_once('/')
        .ok_or_else(|| Error::invalid(format!("topic {full:?}"), "must start with /"))?;
    Name::new(if ns.is_empty() { "/" } else { ns }, base)
        .map_err(Error::ros(format!("topic {full:?}")))
}

pub(crate) fn qos(depth: u32, transient_local: bool) -> QosProfile {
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

pub(crate) fn now_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

/// Creates a topic `name` of type `package/msg/ty`.
pub(crate) fn create_topic(
    node: &mut ros2_client::Node,
    name: &str,
    package: &str,
    ty: &str,
    q: &QosProfile,
) -> Result<rustdds::Topic> {
    node.create_topic(&topic_name(name)?, MessageTypeName::new(package, ty), q)
        .map_err(Error::ros(format!("topic {name}")))
}

pub(crate) fn create_node(context: &Context, name: &str) -> Result<ros2_client::Node> {
    context
        .new_node(
            NodeName::new("/", name).map_err(Error::ros(format!("node name {name:?}")))?,
            NodeOptions::new(),
        )
        .map_err(Error::ros(format!("ROS node {name}")))
}

/// `/clock` as ROS 2 does it: the publisher reliable, subscribers best effort, keep last 1.
pub(crate) fn clock_qos(reliable: bool) -> QosProfile {
    let q = qos(1, false);
    if reliable {
        q
    } else {
        q.reliability_best_effort()
    }
}
