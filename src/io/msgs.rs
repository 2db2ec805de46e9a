//! The `wakesteer_msgs` messages (`msg/*.msg`, the fixed contract of docs/ros.md) as
//! plain serde structs, fields in .msg order because CDR is positional. No DDS here: the
//! control core takes and returns these, and the ROS layer only moves them over the wire.
//! A test parses `msg/` and checks every struct against its file, field for field.

use serde::{Deserialize, Serialize};

/// `builtin_interfaces/Time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// From nanoseconds since the epoch (or since sim start), saturating at the i32 range.
    pub fn from_nanos(ns: i64) -> Self {
        let sec = ns.div_euclid(1_000_000_000);
        Time {
            sec: sec.clamp(i32::MIN as i64, i32::MAX as i64) as i32,
            nanosec: ns.rem_euclid(1_000_000_000) as u32,
        }
    }

    pub fn as_nanos(self) -> i64 {
        self.sec as i64 * 1_000_000_000 + self.nanosec as i64
    }
}

/// `rosgraph_msgs/Clock`: sim time, published by the plant on `/clock`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

/// `wakesteer_msgs/WindCondition`: free-stream hub-height wind for the whole farm.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct WindCondition {
    pub header: Header,
    /// m/s, finite and > 0.
    pub speed: f64,
    /// deg, where the wind comes from, clockwise from north, [0, 360).
    pub direction: f64,
    /// Fraction, finite and in (0, 1).
    pub turbulence_intensity: f64,
}

/// `wakesteer_msgs/TurbineState`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TurbineState {
    pub turbine_id: String,
    /// false: stopped, faulted or curtailed; treated as absent from the farm.
    pub available: bool,
    /// deg, measured misalignment of the rotor axis to the wind (PyWake's sign).
    pub yaw_offset: f64,
    /// W, measured electrical power.
    pub power: f64,
    /// m/s, nacelle anemometer; NaN when not measured.
    pub wind_speed: f64,
}

/// `wakesteer_msgs/TurbineStates`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TurbineStates {
    pub header: Header,
    pub turbines: Vec<TurbineState>,
}

/// `wakesteer_msgs/YawSetpoints`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct YawSetpoints {
    pub header: Header,
    /// deg, the wind direction these offsets were chosen for.
    pub wind_direction: f64,
    pub turbine_ids: Vec<String>,
    /// deg, commanded misalignment per turbine.
    pub yaw_offset: Vec<f64>,
    /// deg, (wind_direction − yaw_offset) mod 360: the compass heading the rotor faces.
    pub nacelle_heading: Vec<f64>,
}

/// `wakesteer_msgs/Decision`: one per control decision.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    pub header: Header,
    pub sequence: u64,
    /// The filtered condition that was decided on.
    pub wind: WindCondition,
    /// "surrogate" or "wake_model".
    pub objective: String,
    pub optimiser: String,
    pub turbine_ids: Vec<String>,
    pub available: Vec<bool>,
    /// deg, as published.
    pub yaw_offset: Vec<f64>,
    /// W per turbine by the objective model at yaw_offset.
    pub predicted_power: Vec<f64>,
    pub predicted_farm_power: f64,
    /// W, same model, all offsets zero.
    pub baseline_farm_power: f64,
    pub evaluations: u32,
    pub compute_seconds: f64,
    /// Empty when the optimiser's result was used; otherwise the reason it was not.
    pub fallback: String,
    /// Empty while the node records; otherwise why it does not and what it lost (added in
    /// recording format 2).
    pub recording: String,
}

/// The message definitions, as shipped in `msg/`, by ROS type name.
pub const DEFINITIONS: [(&str, &str); 5] = [
    (
        "wakesteer_msgs/msg/WindCondition",
        include_str!("../../msg/WindCondition.msg"),
    ),
    (
        "wakesteer_msgs/msg/TurbineState",
        include_str!("../../msg/TurbineState.msg"),
    ),
    (
        "wakesteer_msgs/msg/TurbineStates",
        include_str!("../../msg/TurbineStates.msg"),
    ),
    (
        "wakesteer_msgs/msg/YawSetpoints",
        include_str!("../../msg/YawSetpoints.msg"),
    ),
    (
        "wakesteer_msgs/msg/Decision",
        include_str!("../../msg/Decision.msg"),
    ),
];

/// Definitions of the standard types the messages use, by full name.
pub const STANDARD_DEFINITIONS: [(&str, &str); 2] = [
    (
        "std_msgs/Header",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
    ),
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"),
];

/// (type, name) of each field of a .msg text, in order; comments and blank lines skipped.
pub fn fields(text: &str) -> Vec<(&str, &str)> {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .filter_map(|l| {
            let mut parts = l.split_whitespace();
            Some((parts.next()?, parts.next()?))
        })
        .collect()
}

/// The definition text of a type (`pkg/msg/T`, `pkg/T` or a bare name in `package`).
fn definition(name: &str) -> Option<(String, &'static str)> {
    let full = name.replace("/msg/", "/");
    let full = if full.contains('/') {
        full
    } else {
        format!("wakesteer_msgs/{full}")
    };
    STANDARD_DEFINITIONS
        .iter()
        .map(|(n, t)| (n.to_string(), *t))
        .chain(
            DEFINITIONS
                .iter()
                .map(|(n, t)| (n.replace("/msg/", "/"), *t)),
        )
        .find(|(n, _)| *n == full)
}

/// The `ros2msg` schema text of a type as rosbag2 writes it: its definition, then each
/// dependency once (depth first) after a line of 80 `=` and `MSG: pkg/Type`.
pub fn ros2msg_schema(type_name: &str) -> String {
    let (_, top) = definition(type_name).expect("a known message type");
    let mut text = top.to_string();
    let mut seen = Vec::new();
    fn walk(def: &str, seen: &mut Vec<String>, text: &mut String) {
        for (ty, _) in fields(def) {
            let base = ty.trim_end_matches("[]");
            if let Some((full, dep)) = definition(base) {
                if !seen.contains(&full) {
                    seen.push(full.clone());
                    text.push_str(&format!("\n{}\nMSG: {full}\n{dep}", "=".repeat(80)));
                    walk(dep, seen, text);
                }
            }
        }
    }
    walk(top, &mut seen, &mut text);
    text
}
