//! The controller node's configuration file (`config/controller.yaml` documents every key):
//! farm, topics, periods, objective, the control core's settings and recording.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::calibrate::Calibration;
use crate::control::{ControlConfig, Steering};
use crate::error::{read_yaml, Error, Result};
use crate::farm::layout::Layout;
use crate::farm::turbine::Turbine;
use crate::io::record::{Qos, Rotation, Topic};
use crate::limits;
use crate::objective::uncertainty::Uncertainty;
use crate::table::YawTable;
use crate::wake::{RotorAverage, Turbulence, Variant};

/// The session metadata key of the yaw table a session looks offsets up in (JSON).
pub const YAW_TABLE_METADATA: &str = "yaw_table";

/// What a configuration names about the farm, all of it recorded with every session so that
/// a replay needs no file: the layout, its turbine, and the yaw table of
/// `optimiser: {kind: table}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Farm {
    pub layout: Layout,
    pub turbine: Turbine,
    pub table: Option<YawTable>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NodeConfig {
    /// Layout file, relative to this file (its turbine file too).
    pub layout: PathBuf,
    pub topics: Topics,
    /// Take time from `/clock` instead of the system clock.
    pub use_sim_time: bool,
    /// Wall seconds without any message heard before the node leaves DDS and joins again
    /// with a new participant (0: never).
    pub rejoin_after: f64,
    /// Seconds between decisions.
    pub control_period: f64,
    /// Seconds between setpoint publications.
    pub setpoint_period: f64,
    pub objective: ObjectiveConfig,
    pub control: ControlConfig,
    /// Recorded with the configuration; seeds the randomised optimisers.
    pub seed: u64,
    pub recording: RecordingConfig,
    /// DDS Security (null: off unless `ROS_SECURITY_ENABLE=true`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub security: Option<Security>,
}

/// DDS Security as SROS2 sets it up: the node's participant proves its identity with its
/// enclave's certificate and keeps to the permissions the keystore's CA signed for it.
/// `ROS_SECURITY_ENABLE=true` turns it on without this section; `ROS_SECURITY_KEYSTORE`,
/// `ROS_SECURITY_ENCLAVE_OVERRIDE` and `ROS_SECURITY_STRATEGY` override its keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Security {
    /// The keystore folder (`wakesteer keystore create`), relative to this file.
    pub keystore: PathBuf,
    /// The enclave (null: the node's own, `/wakesteer/controller` or `/wakesteer/plant`).
    #[serde(default)]
    pub enclave: Option<String>,
    #[serde(default)]
    pub strategy: Strategy,
}

impl Security {
    pub fn validate(&self) -> Result<()> {
        if let Some(e) = &self.enclave {
            check_topic_name(e)
                .map_err(|reason| Error::invalid("security.enclave", format!("{e:?} {reason}")))?;
        }
        Ok(())
    }
}

/// What a node does when its enclave's files are missing.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// Refuse to start, naming the missing file.
    #[default]
    Enforce,
    /// Run unsecured, with a warning (ROS 2's `Permissive`).
    Permissive,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Topics {
    pub wind_condition: String,
    pub turbine_states: String,
    pub yaw_setpoints: String,
    pub decision: String,
    pub clock: String,
    /// Keep-last depth of the input topics and of the decision topic (setpoints keep 1).
    pub depth: u32,
}

/// The model an optimiser maximises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveKind {
    /// The PyWake-exact wake simulator.
    #[value(name = "wake")]
    WakeModel,
    /// A surrogate (`--model`, default the shipped residual one). It predicts power only:
    /// ws_eff and ct come out null, and the case's variant is the model's.
    Surrogate,
}

impl ObjectiveKind {
    /// The name config files use.
    pub fn name(self) -> &'static str {
        match self {
            ObjectiveKind::WakeModel => "wake_model",
            ObjectiveKind::Surrogate => "surrogate",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObjectiveConfig {
    pub kind: ObjectiveKind,
    /// Surrogate model directory (for `kind: surrogate`).
    pub model: Option<PathBuf>,
    pub variant: Variant,
    pub rotor_average: RotorAverage,
    /// Added turbulence of the wake model (left out of recordings when none, so that their
    /// configuration reads as before).
    #[serde(skip_serializing_if = "Turbulence::is_none")]
    pub turbulence: Turbulence,
    /// The wake model's parameters and the direction bias as `wakesteer calibrate` fits them
    /// (left out of recordings when default, as `turbulence` is).
    #[serde(skip_serializing_if = "Calibration::is_default")]
    pub tuning: Calibration,
    /// For large farms: skip the wake pairs whose deficit bounds at a turbine add up to at
    /// most this fraction of U∞ (docs/wake-model.md §9); null: exact (and left out of
    /// recordings).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deficit_cutoff: Option<f64>,
    /// Maximise the expected power over the wind direction's uncertainty (null: for the
    /// filtered direction exactly).
    pub uncertainty: Option<Uncertainty>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecordingConfig {
    /// Directory of the MCAP files, relative to the working directory; empty disables.
    pub dir: PathBuf,
    pub rotate_megabytes: u64,
    pub rotate_minutes: f64,
}

impl Default for NodeConfig {
    fn default() -> Self {
        NodeConfig {
            layout: PathBuf::from("layouts/hornsrev1.yaml"),
            topics: Topics::default(),
            use_sim_time: false,
            rejoin_after: 30.0,
            control_period: 10.0,
            setpoint_period: 1.0,
            objective: ObjectiveConfig::default(),
            control: ControlConfig::default(),
            seed: 1,
            recording: RecordingConfig::default(),
            security: None,
        }
    }
}

impl Default for Topics {
    fn default() -> Self {
        Topics {
            wind_condition: "/wind_farm/wind_condition".into(),
            turbine_states: "/wind_farm/turbine_states".into(),
            yaw_setpoints: "/wind_farm/yaw_setpoints".into(),
            decision: "/wakesteer/decision".into(),
            clock: "/clock".into(),
            depth: 10,
        }
    }
}

impl Topics {
    /// Each name a fully qualified ROS 2 topic name; depth 1 to 10 000.
    pub fn validate(&self) -> Result<()> {
        for (field, name) in [
            ("wind_condition", &self.wind_condition),
            ("turbine_states", &self.turbine_states),
            ("yaw_setpoints", &self.yaw_setpoints),
            ("decision", &self.decision),
            ("clock", &self.clock),
        ] {
            check_topic_name(name).map_err(|reason| {
                Error::invalid(format!("topics.{field}"), format!("{name:?} {reason}"))
            })?;
        }
        limits::check_count("topics.depth", self.depth.into(), 1, 10_000)
    }
}

/// ROS 2's rules for a fully qualified topic name (and an enclave's): `/`-separated tokens of
/// letters, digits and underscores, none empty or starting with a digit.
pub(crate) fn check_topic_name(name: &str) -> std::result::Result<(), &'static str> {
    let Some(rest) = name.strip_prefix('/') else {
        return Err("must start with /");
    };
    for token in rest.split('/') {
        if token.is_empty() {
            return Err("has an empty token (// or a trailing /)");
        }
        if !token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err("may hold only letters, digits, _ and /");
        }
        if token.starts_with(|c: char| c.is_ascii_digit()) {
            return Err("has a token starting with a digit");
        }
    }
    Ok(())
}

impl Default for ObjectiveConfig {
    fn default() -> Self {
        ObjectiveConfig {
            kind: ObjectiveKind::WakeModel,
            model: None,
            variant: Variant::Niayifar,
            rotor_average: RotorAverage::Gq4x4,
            turbulence: Turbulence::None,
            tuning: Calibration::default(),
            deficit_cutoff: None,
            uncertainty: Some(Uncertainty::default()),
        }
    }
}

impl ObjectiveConfig {
    /// Reads an `objective:` section from its own file (as `calibrate` writes it); a
    /// relative `model` path is resolved against the file's folder.
    pub fn load_file(path: &Path) -> Result<Self> {
        let mut o: ObjectiveConfig = read_yaml(path)?;
        if let Some(model) = &mut o.model {
            *model = path.parent().unwrap_or(Path::new(".")).join(&*model);
        }
        o.validate().map_err(|e| e.within(path.display()))?;
        Ok(o)
    }

    /// Checks the values against their ranges (which model files exist is for [`Self::load`]).
    pub fn validate(&self) -> Result<()> {
        if let Some(u) = &self.uncertainty {
            u.validate()?;
        }
        self.tuning.validate().map_err(|e| e.within("tuning"))?;
        if let Some(c) = self.deficit_cutoff {
            limits::DEFICIT_CUTOFF.check("deficit_cutoff", c)?;
        }
        Ok(())
    }

    /// The model the optimiser maximises: the wake simulator, or the surrogate in `model`
    /// (the shipped one when not named).
    pub fn load(
        &self,
        turbine: &crate::farm::turbine::Turbine,
    ) -> Result<Box<dyn crate::objective::FarmModel>> {
        let model: Box<dyn crate::objective::FarmModel> = match self.kind {
            ObjectiveKind::WakeModel => Box::new(
                crate::wake::WakeModel::new(turbine.clone(), self.variant, self.rotor_average)
                    .with_turbulence(self.turbulence)
                    .and_then(|m| m.with_tuning(self.tuning.tuning()))
                    .and_then(|m| m.with_deficit_cutoff(self.deficit_cutoff))
                    .map_err(|e| e.within("objective"))?,
            ),
            ObjectiveKind::Surrogate if self.turbulence != Turbulence::None => {
                return Err(Error::invalid(
                    "objective.turbulence",
                    "the surrogate's prior has no added turbulence: use kind: wake_model",
                ))
            }
            ObjectiveKind::Surrogate if self.deficit_cutoff.is_some() => {
                return Err(Error::invalid(
                    "objective.deficit_cutoff",
                    "a surrogate takes no cutoff (it has its own neighbourhood): use kind: \
                     wake_model",
                ))
            }
            ObjectiveKind::Surrogate if self.tuning.tuning() != crate::wake::Tuning::default() => {
                return Err(Error::invalid(
                    "objective.tuning",
                    "the surrogate's prior is the untuned wake model: a surrogate takes only \
                     direction_bias (fine-tune it to learn the farm)",
                ))
            }
            ObjectiveKind::Surrogate => {
                let surrogate = crate::surrogate::Surrogate::load_or_shipped(self.model.as_deref())
                    .map_err(|e| e.within("objective.model"))?;
                surrogate.check_prior(self.variant, self.rotor_average)?;
                Box::new(surrogate)
            }
        };
        Ok(self.tuning.correct_direction(model))
    }
}

impl Default for RecordingConfig {
    fn default() -> Self {
        RecordingConfig {
            dir: PathBuf::from("recordings"),
            rotate_megabytes: 256,
            rotate_minutes: 60.0,
        }
    }
}

impl NodeConfig {
    /// Reads and validates a configuration; relative paths are resolved against its folder.
    pub fn load(path: &Path) -> Result<Self> {
        let mut config: NodeConfig = read_yaml(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        config.layout = dir.join(&config.layout);
        if let Some(model) = &mut config.objective.model {
            *model = dir.join(&*model);
        }
        if let Steering::Table(t) = &mut config.control.optimiser {
            t.path = dir.join(&t.path);
        }
        if let Some(s) = &mut config.security {
            s.keystore = dir.join(&s.keystore);
        }
        config.validate().map_err(|e| e.within(path.display()))?;
        Ok(config)
    }

    pub fn validate(&self) -> Result<()> {
        limits::PERIOD.check("setpoint_period", self.setpoint_period)?;
        limits::PERIOD.check("control_period", self.control_period)?;
        if self.rejoin_after != 0.0 {
            limits::Interval::closed(1.0, 86_400.0).check("rejoin_after", self.rejoin_after)?;
        }
        if self.control_period < self.setpoint_period {
            return Err(Error::invalid(
                "control_period",
                format!(
                    "{} s is shorter than setpoint_period {} s",
                    self.control_period, self.setpoint_period
                ),
            ));
        }
        self.topics.validate()?;
        if let Some(s) = &self.security {
            s.validate()?;
        }
        self.control.validate().map_err(|e| e.within("control"))?;
        self.objective
            .validate()
            .map_err(|e| e.within("objective"))?;
        if self.objective.uncertainty.is_some() {
            // The objective then only predicts a decision's power, and averaging it over
            // directions would cost milliseconds a lookup does not.
            if matches!(self.control.optimiser, Steering::Table(_)) {
                return Err(Error::invalid(
                    "objective.uncertainty",
                    "a yaw table's offsets were chosen when it was made (`yaw-table --wd-std` \
                     for a robust one): set it null to steer from a table",
                ));
            }
        }
        limits::check_count(
            "recording.rotate_megabytes",
            self.recording.rotate_megabytes,
            1,
            1 << 20,
        )?;
        limits::POSITIVE.check("recording.rotate_minutes", self.recording.rotate_minutes)
    }

    /// The farm and the objective model the configuration names.
    pub fn load_farm(&self) -> Result<(Farm, Box<dyn crate::objective::FarmModel>)> {
        let (layout, turbine) = Layout::load_with_turbine(&self.layout)?;
        let table = match &self.control.optimiser {
            Steering::Table(t) => {
                let table = YawTable::load(&t.path).map_err(|e| e.within("control.optimiser"))?;
                self.control
                    .check_table(&layout.ids(), &table)
                    .map_err(|e| e.within(t.path.display()))?;
                Some(table)
            }
            Steering::Search(_) => None,
        };
        let model = self.objective.load(&turbine)?;
        Ok((
            Farm {
                layout,
                turbine,
                table,
            },
            model,
        ))
    }

    /// The recorded topics with their QoS (docs/ros.md's defaults).
    pub fn recorded_topics(&self) -> Vec<Topic> {
        let t = &self.topics;
        let volatile = Qos {
            depth: t.depth,
            transient_local: false,
        };
        vec![
            Topic {
                name: t.wind_condition.clone(),
                type_name: "wakesteer_msgs/msg/WindCondition",
                qos: volatile,
                simulation_only: false,
            },
            Topic {
                name: t.turbine_states.clone(),
                type_name: "wakesteer_msgs/msg/TurbineStates",
                qos: volatile,
                simulation_only: false,
            },
            Topic {
                name: t.yaw_setpoints.clone(),
                type_name: "wakesteer_msgs/msg/YawSetpoints",
                qos: Qos {
                    depth: 1,
                    transient_local: true,
                },
                simulation_only: false,
            },
            Topic {
                name: t.decision.clone(),
                type_name: "wakesteer_msgs/msg/Decision",
                qos: volatile,
                simulation_only: false,
            },
        ]
    }

    /// What a recording stores about its session, so that a replay needs nothing else.
    pub fn session_metadata(
        &self,
        farm: &Farm,
        source: &str,
    ) -> std::collections::BTreeMap<String, String> {
        let mut metadata = std::collections::BTreeMap::from([
            (
                "format_version".to_string(),
                crate::io::record::RECORDING_FORMAT_VERSION.to_string(),
            ),
            (
                "config".to_string(),
                serde_norway::to_string(self).expect("configs serialise"),
            ),
            ("layout".to_string(), farm.layout.to_yaml()),
            (
                "turbine".to_string(),
                serde_norway::to_string(&farm.turbine).expect("turbines serialise"),
            ),
            ("seed".to_string(), self.seed.to_string()),
            ("source".to_string(), source.to_string()),
            (
                "wakesteer".to_string(),
                env!("CARGO_PKG_VERSION").to_string(),
            ),
        ]);
        if let Some(table) = &farm.table {
            metadata.insert(
                YAW_TABLE_METADATA.to_string(),
                serde_json::to_string(table).expect("tables serialise"),
            );
        }
        metadata
    }

    pub fn rotation(&self) -> Rotation {
        Rotation {
            max_bytes: self.recording.rotate_megabytes * 1024 * 1024,
            max_duration_ns: (self.recording.rotate_minutes * 60e9) as u64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_file_documents_the_defaults() {
        let loaded = NodeConfig::load(Path::new("config/controller.yaml")).unwrap();
        let defaults = NodeConfig {
            layout: PathBuf::from("config/layouts/hornsrev1.yaml"),
            ..NodeConfig::default()
        };
        assert_eq!(loaded, defaults);
        assert!(loaded.layout.exists());
    }

    #[test]
    fn bad_configurations_are_named() {
        let dir = std::env::temp_dir().join(format!("wakesteer-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.yaml");
        for (text, fragment) in [
            ("control_period: -1\n", "control_period"),
            ("control: {yaw_min: 5}\n", "contain 0"),
            ("no_such_key: 1\n", "no_such_key"),
            ("control: {max_step: .nan}\n", "max_step"),
        ] {
            std::fs::write(&path, text).unwrap();
            let e = NodeConfig::load(&path).unwrap_err().to_string();
            assert!(e.contains(fragment), "{text:?}: {e}");
        }
        std::fs::remove_dir_all(dir).unwrap();
    }
}
