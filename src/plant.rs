//! The simulated wind farm: true wind from a CSV series or a seeded generator, yaw drives with
//! a rate limit and a deadband, outages on a schedule, and turbine power from the wake
//! simulator at the actual yaw. It knows nothing of DDS: [`Plant::advance`] steps sim time and
//! hands back what a SCADA system would publish; the ROS layer (`ros::run_plant`) and the
//! offline greedy run of `wakesteer demo` both drive it.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::calibrate::Calibration;
use crate::control::config::{ObjectiveConfig, ObjectiveKind, Security, Topics};
use crate::error::{read_yaml, Error, Result};
use crate::farm::layout::Layout;
use crate::io::msgs::{self, Header, Time};
use crate::limits;
use crate::objective::{angle_diff, available_power_batch, DirectionSum, WindCondition};
use crate::site::WindSeries;
use crate::wake::{RotorAverage, Tuning, Turbulence, Variant, WakeModel};

const NS: f64 = 1e9;

/// The plant's configuration; `config/plant.yaml` documents each key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantConfig {
    /// Layout file, relative to this file (its turbine file too).
    pub layout: PathBuf,
    pub wind: WindSource,
    /// The plant's own wake model: independent of the controller's, so that a reality gap
    /// can be set on purpose.
    pub variant: Variant,
    pub rotor_average: RotorAverage,
    /// How the farm departs from that model.
    pub truth: Truth,
    /// Sim seconds per step (yaw drives and `/clock`).
    pub step: f64,
    /// Sim seconds between wind and turbine-state publications (and power samples).
    pub publish_period: f64,
    /// Yaw drive rate [deg/s].
    pub yaw_rate: f64,
    /// A drive starts moving when its heading is this far from the target [deg].
    pub deadband: f64,
    pub outages: Vec<Outage>,
    pub noise: Noise,
    pub topics: Topics,
    /// Seeds the wind generator and the measurement noise.
    pub seed: u64,
    /// Sim seconds to run.
    pub duration: f64,
    /// Sim seconds per wall second.
    pub speed: f64,
    /// Wall seconds to hold sim time at 0 until a controller's setpoints arrive (0: start at
    /// once). A controller that is still discovering would otherwise miss the start.
    pub wait_for_controller: f64,
    /// Hold sim time at each control instant until the controller's decision for it has
    /// arrived (null: sim time runs at `speed` whatever the controller does).
    pub lockstep: Option<Lockstep>,
    /// DDS Security of the plant node (null: off unless `ROS_SECURITY_ENABLE=true`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub security: Option<Security>,
}

/// Lockstep with a controller in sim time: at every multiple of `control_period` the plant
/// waits for setpoints stamped at that instant (the decision's), so the run does not depend
/// on how fast the controller computes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Lockstep {
    /// The controller's control period [sim s]: a whole number of publish periods.
    pub control_period: f64,
    /// Wall seconds to wait for a decision before going on without it (an overrun).
    pub timeout: f64,
}

impl Default for Lockstep {
    fn default() -> Self {
        Lockstep {
            control_period: 10.0,
            timeout: 10.0,
        }
    }
}

impl Lockstep {
    /// Whether sim time `now` [ns] is a control instant (t = 0 is not: nothing is decided
    /// before the first period).
    pub fn due(&self, now: i64) -> bool {
        let period = (self.control_period * NS).round() as i64;
        now > 0 && now % period == 0
    }
}

/// Where the true wind comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WindSource {
    Generator(WindGenerator),
    /// CSV with the columns t (s), speed (m/s), direction (deg), ti; interpolated linearly
    /// (direction the short way round), held beyond the ends. Relative to the config file.
    Csv {
        path: PathBuf,
    },
}

/// A slowly veering, fluctuating wind: trends plus Ornstein-Uhlenbeck fluctuations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WindGenerator {
    /// Direction at t = 0 [deg] and its trend [deg/h].
    pub direction: f64,
    pub veer: f64,
    /// Standard deviation of the direction fluctuation [deg].
    pub direction_std: f64,
    /// Speed at t = 0 [m/s], its trend [m/s per h] and fluctuation [m/s].
    pub speed: f64,
    pub speed_change: f64,
    pub speed_std: f64,
    /// TI at t = 0, its trend [per h] and fluctuation.
    pub ti: f64,
    pub ti_change: f64,
    pub ti_std: f64,
    /// Correlation time of the fluctuations [s].
    pub time_constant: f64,
}

/// A turbine out of service from `start` to `end` [sim s].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outage {
    pub turbine: String,
    pub start: f64,
    pub end: f64,
}

/// What the plant's farm does that its wake model alone does not; the default is the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Truth {
    /// Added turbulence in the wakes.
    pub turbulence: Turbulence,
    /// The yaw power loss exponent p (docs/wake-model.md §11).
    pub yaw_loss_exponent: f64,
    /// Multiplies the wake expansion rate k.
    pub expansion_scale: f64,
    /// A factor on a turbine's power, by id (a degraded turbine: below 1).
    pub power_scale: BTreeMap<String, f64>,
}

impl Default for Truth {
    fn default() -> Self {
        let tuning = Tuning::default();
        Truth {
            turbulence: Turbulence::None,
            yaw_loss_exponent: tuning.yaw_loss_exponent,
            expansion_scale: tuning.expansion_scale,
            power_scale: BTreeMap::new(),
        }
    }
}

impl Truth {
    /// The wake model's share of it.
    pub fn tuning(&self) -> Tuning {
        Tuning {
            expansion_scale: self.expansion_scale,
            yaw_loss_exponent: self.yaw_loss_exponent,
        }
    }

    fn validate(&self) -> Result<()> {
        self.tuning().validate()?;
        for (id, factor) in &self.power_scale {
            limits::POWER_SCALE.check(format!("power_scale.{id}"), *factor)?;
        }
        Ok(())
    }
}

/// Measurement error of the published wind: a bias plus white noise.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Noise {
    pub speed_bias: f64,
    pub speed_std: f64,
    pub direction_bias: f64,
    pub direction_std: f64,
    pub ti_std: f64,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            layout: PathBuf::from("layouts/hornsrev1.yaml"),
            wind: WindSource::Generator(WindGenerator::default()),
            variant: Variant::Niayifar,
            rotor_average: RotorAverage::Gq4x4,
            truth: Truth::default(),
            step: 0.2,
            publish_period: 1.0,
            yaw_rate: 0.3,
            deadband: 4.0,
            outages: vec![Outage {
                turbine: "WT02".into(),
                start: 1200.0,
                end: 2100.0,
            }],
            noise: Noise {
                direction_std: 1.0,
                speed_std: 0.1,
                ..Noise::default()
            },
            topics: Topics::default(),
            seed: 1,
            duration: 3600.0,
            speed: 60.0,
            wait_for_controller: 30.0,
            lockstep: Some(Lockstep::default()),
            security: None,
        }
    }
}

impl Default for WindGenerator {
    fn default() -> Self {
        WindGenerator {
            direction: 262.0,
            veer: 16.0,
            direction_std: 2.0,
            speed: 8.0,
            speed_change: 0.0,
            speed_std: 0.4,
            ti: 0.06,
            ti_change: 0.0,
            ti_std: 0.005,
            time_constant: 60.0,
        }
    }
}

impl PlantConfig {
    /// Reads and validates a configuration; relative paths are resolved against its folder.
    pub fn load(path: &Path) -> Result<Self> {
        let mut config: PlantConfig = read_yaml(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        config.layout = dir.join(&config.layout);
        if let WindSource::Csv { path: csv } = &mut config.wind {
            *csv = dir.join(&*csv);
        }
        if let Some(s) = &mut config.security {
            s.keystore = dir.join(&s.keystore);
        }
        config.validate().map_err(|e| e.within(path.display()))?;
        Ok(config)
    }

    pub fn validate(&self) -> Result<()> {
        self.truth.validate().map_err(|e| e.within("truth"))?;
        self.truth
            .turbulence
            .check_variant(self.variant)
            .map_err(|e| e.within("truth"))?;
        limits::PERIOD.check("step", self.step)?;
        limits::PERIOD.check("publish_period", self.publish_period)?;
        limits::POSITIVE.check("yaw_rate", self.yaw_rate)?;
        limits::SIM_SECONDS.check("duration", self.duration)?;
        limits::SIM_SPEED.check("speed", self.speed)?;
        self.topics.validate()?;
        if let Some(s) = &self.security {
            s.validate()?;
        }
        if !(self.deadband.is_finite() && self.deadband >= 0.0) {
            return Err(Error::invalid("deadband", "must be ≥ 0"));
        }
        if !(self.wait_for_controller.is_finite() && self.wait_for_controller >= 0.0) {
            return Err(Error::invalid("wait_for_controller", "must be ≥ 0"));
        }
        whole_multiple("publish_period", self.publish_period, self.step, "steps")?;
        if let Some(l) = &self.lockstep {
            limits::PERIOD.check("lockstep.control_period", l.control_period)?;
            limits::POSITIVE.check("lockstep.timeout", l.timeout)?;
            whole_multiple(
                "lockstep.control_period",
                l.control_period,
                self.publish_period,
                "publish periods",
            )?;
        }
        for (i, o) in self.outages.iter().enumerate() {
            if !(o.start.is_finite() && o.end.is_finite() && o.start < o.end) {
                return Err(Error::invalid(
                    format!("outages[{i}]"),
                    "needs finite start < end",
                ));
            }
        }
        let n = &self.noise;
        if [n.speed_std, n.direction_std, n.ti_std]
            .iter()
            .any(|s| !(s.is_finite() && *s >= 0.0))
            || !(n.speed_bias.is_finite() && n.direction_bias.is_finite())
        {
            return Err(Error::invalid("noise", "needs finite biases and stds ≥ 0"));
        }
        if let WindSource::Generator(g) = &self.wind {
            let values = [
                g.direction,
                g.veer,
                g.direction_std,
                g.speed,
                g.speed_change,
                g.speed_std,
                g.ti,
                g.ti_change,
                g.ti_std,
                g.time_constant,
            ];
            if values.iter().any(|v| !v.is_finite())
                || g.time_constant <= 0.0
                || [g.direction_std, g.speed_std, g.ti_std]
                    .iter()
                    .any(|s| *s < 0.0)
            {
                return Err(Error::invalid(
                    "wind",
                    "generator values must be finite, stds ≥ 0, time_constant > 0",
                ));
            }
            limits::WIND_SPEED.check("wind.speed", g.speed)?;
            limits::WIND_DIRECTION.check("wind.direction", g.direction)?;
            limits::TURBULENCE.check("wind.ti", g.ti)?;
        }
        Ok(())
    }

    /// The controller objective that knows this plant's truth: its wake model and knobs, and
    /// the vane's bias to take out of the measured direction (the per-turbine power scale,
    /// which no objective takes, aside).
    pub fn oracle(&self) -> ObjectiveConfig {
        let t = &self.truth;
        ObjectiveConfig {
            kind: ObjectiveKind::WakeModel,
            model: None,
            variant: self.variant,
            rotor_average: self.rotor_average,
            turbulence: t.turbulence,
            tuning: Calibration {
                expansion_scale: t.expansion_scale,
                yaw_loss_exponent: t.yaw_loss_exponent,
                direction_bias: self.noise.direction_bias,
            },
            deficit_cutoff: None,
            uncertainty: None,
        }
    }

    /// The layout and the plant's wake model.
    pub fn load_farm(&self) -> Result<(Layout, WakeModel)> {
        let (layout, turbine) = Layout::load_with_turbine(&self.layout)?;
        let model = WakeModel::new(turbine, self.variant, self.rotor_average)
            .with_turbulence(self.truth.turbulence)
            .map_err(|e| e.within("truth"))?
            .with_tuning(self.truth.tuning())?;
        Ok((layout, model))
    }
}

/// Refuses `value` unless it is a whole number of `unit`s.
fn whole_multiple(field: &str, value: f64, unit: f64, units: &str) -> Result<()> {
    let n = value / unit;
    if (n - n.round()).abs() > 1e-9 {
        return Err(Error::invalid(
            field,
            format!("must be a whole number of {units} ({unit} s)"),
        ));
    }
    Ok(())
}

/// The true wind as time goes on.
enum Wind {
    Series(WindSeries),
    Generated {
        g: WindGenerator,
        rng: Box<ChaCha8Rng>,
        /// Fluctuations of direction, speed and TI.
        x: [f64; 3],
    },
}

impl Wind {
    fn at(&mut self, t: f64, dt: f64) -> WindCondition {
        match self {
            Wind::Series(s) => s.at(t),
            Wind::Generated { g, rng, x } => {
                // Exact Ornstein-Uhlenbeck update over dt.
                let a = (-dt / g.time_constant).exp();
                let b = (1.0 - a * a).sqrt();
                for (xi, std) in x.iter_mut().zip([g.direction_std, g.speed_std, g.ti_std]) {
                    let z: f64 = StandardNormal.sample(rng.as_mut());
                    *xi = a * *xi + b * std * z;
                }
                let hours = t / 3600.0;
                WindCondition::new(
                    (g.speed + g.speed_change * hours + x[1]).max(0.5),
                    (g.direction + g.veer * hours + x[0]).rem_euclid(360.0),
                    (g.ti + g.ti_change * hours + x[2]).clamp(0.01, 0.5),
                )
            }
        }
    }
}

/// What the plant publishes at a publication instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurements {
    pub wind: msgs::WindCondition,
    pub states: msgs::TurbineStates,
    /// The wind without measurement error: simulation only, never published to a controller.
    pub true_wind: msgs::WindCondition,
}

/// Length of the windows a closed loop's energies are compared over [s].
pub const WINDOW_SECONDS: f64 = 600.0;

/// Publications a trace keeps for its figure: once twice this many are held every other one
/// goes, so that a run of any length (a plant node runs for up to a year) keeps a bounded
/// number of rows.
const FIGURE_ROWS: usize = 1000;

/// Turbines whose yaw the figure draws, spread over the layout (more lines cannot be read).
const FIGURE_TURBINES: usize = 100;

/// The plant's history, in memory that does not grow with the run: totals, each whole
/// [`WINDOW_SECONDS`] window's energy and wind, and a thinned series for the figure.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Sim seconds between publications.
    pub publish_period: f64,
    /// Publications so far.
    pub rows: u64,
    pub turbines: usize,
    /// Σ true farm power over the publications [W]: energy is this times the period.
    pub power_sum: f64,
    /// Yaw-drive wear: degrees turned, all drives together, and how many times a drive
    /// started moving.
    pub yaw_travel: f64,
    pub drive_starts: u64,
    /// Control instants at which the lockstep gave up waiting for a decision.
    pub overruns: u64,
    /// The whole windows from t = 0, in order, of this many publications each.
    pub windows: Vec<WindowSum>,
    per_window: u64,
    /// The window being filled.
    open: WindowSum,
    /// Every `stride`-th publication from t = 0.
    pub samples: Vec<Sample>,
    stride: u64,
    /// The turbines (layout indices) whose yaw the samples keep.
    pub drawn: Vec<usize>,
}

/// One window's publications, summed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WindowSum {
    /// Sim time of its first publication [s].
    pub start: f64,
    /// Σ true farm power [W].
    pub power_sum: f64,
    /// The true wind direction's circular sums.
    pub direction: DirectionSum,
    rows: u64,
}

/// One publication, as the figure draws it.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Sim time [s].
    pub t: f64,
    /// True farm power [W].
    pub farm_power: f64,
    /// True wind direction [deg].
    pub wd: f64,
    /// Actual yaw offsets of the [`Trace::drawn`] turbines [deg].
    pub yaw_offset: Vec<f64>,
}

impl Trace {
    fn new(publish_period: f64, turbines: usize) -> Self {
        let drawn = FIGURE_TURBINES.min(turbines);
        Trace {
            publish_period,
            turbines,
            stride: 1,
            per_window: ((WINDOW_SECONDS / publish_period).round() as u64).max(1),
            drawn: (0..drawn).map(|k| k * turbines / drawn).collect(),
            ..Trace::default()
        }
    }

    /// Adds the publication at `t` [s].
    fn push(&mut self, t: f64, wind: WindCondition, farm_power: f64, yaw_offset: &[f64]) {
        let open = &mut self.open;
        if open.rows == 0 {
            open.start = t;
        }
        open.power_sum += farm_power;
        open.direction.add(wind.wd);
        open.rows += 1;
        if open.rows == self.per_window {
            self.windows.push(std::mem::take(open));
        }
        self.power_sum += farm_power;
        if self.rows.is_multiple_of(self.stride) {
            self.samples.push(Sample {
                t,
                farm_power,
                wd: wind.wd,
                yaw_offset: self.drawn.iter().map(|&i| yaw_offset[i]).collect(),
            });
            if self.samples.len() == 2 * FIGURE_ROWS {
                let mut k = 0;
                self.samples.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.stride *= 2;
            }
        }
        self.rows += 1;
    }

    /// Sim seconds the trace covers.
    pub fn sim_seconds(&self) -> f64 {
        self.rows as f64 * self.publish_period
    }

    /// Energy over the run [MWh]: power sampled at each publication, held for one period.
    pub fn energy_mwh(&self) -> f64 {
        self.power_sum * self.publish_period / 3.6e9
    }

    /// Yaw travel per turbine and hour of sim time [deg].
    pub fn travel_per_turbine_hour(&self) -> f64 {
        let hours = self.sim_seconds() / 3600.0;
        if hours > 0.0 && self.turbines > 0 {
            self.yaw_travel / (self.turbines as f64 * hours)
        } else {
            0.0
        }
    }
}

/// The simulated farm.
pub struct Plant {
    ids: Vec<String>,
    index: HashMap<String, usize>,
    xy: Vec<[f64; 2]>,
    model: WakeModel,
    config: PlantConfig,
    outages: Vec<(usize, f64, f64)>,
    /// The truth's factor on each turbine's power, in layout order.
    power_scale: Vec<f64>,
    wind: Wind,
    true_wind: WindCondition,
    noise_rng: ChaCha8Rng,
    step_ns: i64,
    publish_every: u64,
    steps: u64,
    /// Nacelle headings [deg], whether each drive is moving, and the commanded offsets [deg].
    heading: Vec<f64>,
    moving: Vec<bool>,
    command: Vec<f64>,
    available: Vec<bool>,
    pub trace: Trace,
    /// Setpoint messages refused.
    pub rejected: u64,
}

impl Plant {
    pub fn new(config: &PlantConfig, layout: &Layout, model: WakeModel) -> Result<Self> {
        config.validate()?;
        let ids = layout.ids();
        let index: HashMap<String, usize> = ids
            .iter()
            .enumerate()
            .map(|(i, id)| (id.clone(), i))
            .collect();
        let outages = config
            .outages
            .iter()
            .enumerate()
            .map(|(k, o)| match index.get(&o.turbine) {
                Some(&i) => Ok((i, o.start, o.end)),
                None => Err(Error::invalid(
                    format!("outages[{k}].turbine"),
                    format!("unknown turbine id {:?}", o.turbine),
                )),
            })
            .collect::<Result<Vec<_>>>()?;
        let mut power_scale = vec![1.0; ids.len()];
        for (id, factor) in &config.truth.power_scale {
            let &i = index.get(id).ok_or_else(|| {
                Error::invalid(format!("truth.power_scale.{id}"), "unknown turbine id")
            })?;
            power_scale[i] = *factor;
        }
        let mut wind = match &config.wind {
            WindSource::Csv { path } => Wind::Series(WindSeries::load(path)?),
            WindSource::Generator(g) => Wind::Generated {
                g: g.clone(),
                rng: Box::new(stream(config.seed, 1)),
                x: [0.0; 3],
            },
        };
        let step = config.step;
        let true_wind = wind.at(0.0, step);
        true_wind
            .validate()
            .map_err(|e| e.within("wind at t = 0"))?;
        let n = ids.len();
        let mut plant = Plant {
            xy: layout.positions(),
            ids,
            index,
            model,
            outages,
            power_scale,
            wind,
            true_wind,
            noise_rng: stream(config.seed, 2),
            step_ns: (step * NS).round() as i64,
            publish_every: (config.publish_period / step).round() as u64,
            steps: 0,
            heading: vec![true_wind.wd; n],
            moving: vec![false; n],
            command: vec![0.0; n],
            available: vec![true; n],
            trace: Trace::new(config.publish_period, n),
            rejected: 0,
            config: config.clone(),
        };
        plant.update_availability();
        Ok(plant)
    }

    pub fn turbine_ids(&self) -> &[String] {
        &self.ids
    }

    /// Sim time [ns].
    pub fn now(&self) -> i64 {
        self.steps as i64 * self.step_ns
    }

    /// Whether the configured duration has run.
    pub fn finished(&self) -> bool {
        self.now() as f64 / NS >= self.config.duration - 1e-9
    }

    pub fn true_wind(&self) -> WindCondition {
        self.true_wind
    }

    /// Actual offsets [deg]: the true wind direction minus the nacelle heading.
    pub fn yaw_offsets(&self) -> Vec<f64> {
        self.heading
            .iter()
            .map(|h| angle_diff(*h, self.true_wind.wd))
            .collect()
    }

    /// Takes commanded offsets. A message naming an unknown turbine, or with non-finite or
    /// mismatched values, is refused whole; turbines it does not name keep their command.
    pub fn command(&mut self, sp: &msgs::YawSetpoints) -> Result<()> {
        let problem = if sp.turbine_ids.len() != sp.yaw_offset.len() {
            Some(format!(
                "{} ids for {} offsets",
                sp.turbine_ids.len(),
                sp.yaw_offset.len()
            ))
        } else {
            sp.turbine_ids
                .iter()
                .zip(&sp.yaw_offset)
                .find_map(|(id, y)| match self.index.get(id) {
                    None => Some(format!("unknown turbine id {id:?}")),
                    Some(_) if !limits::YAW.contains(*y) => Some(format!(
                        "turbine {id:?}: offset {y} is outside {}",
                        limits::YAW
                    )),
                    Some(_) => None,
                })
        };
        if let Some(reason) = problem {
            self.rejected += 1;
            return Err(Error::invalid("setpoints", reason));
        }
        for (id, y) in sp.turbine_ids.iter().zip(&sp.yaw_offset) {
            self.command[self.index[id]] = *y;
        }
        Ok(())
    }

    /// True power per turbine [W] at the actual yaw; unavailable turbines make none and cast
    /// no wake, and so does a rotor turned 90° or more from the wind (a drive lagging a wind
    /// swing), which is outside the wake model's domain.
    pub fn powers(&self) -> Result<Vec<f64>> {
        let (standing, yaw): (Vec<bool>, Vec<f64>) = self
            .available
            .iter()
            .zip(self.yaw_offsets())
            .map(|(a, y)| {
                if limits::YAW.contains(y) {
                    (*a, y)
                } else {
                    (false, 0.0)
                }
            })
            .unzip();
        let mut powers =
            available_power_batch(&self.model, &self.xy, &standing, self.true_wind, &yaw)?;
        for (p, scale) in powers.iter_mut().zip(&self.power_scale) {
            *p *= scale;
        }
        Ok(powers)
    }

    fn update_availability(&mut self) {
        let t = self.now() as f64 / NS;
        self.available.fill(true);
        for &(i, start, end) in &self.outages {
            if (start..end).contains(&t) {
                self.available[i] = false;
            }
        }
    }

    /// Moves every available drive one step towards its target heading.
    fn drive(&mut self) {
        let dt = self.config.step;
        let reach = self.config.yaw_rate * dt;
        for i in 0..self.ids.len() {
            if !self.available[i] {
                self.moving[i] = false;
                continue;
            }
            let target = self.true_wind.wd - self.command[i];
            let error = angle_diff(self.heading[i], target);
            if error.abs() > self.config.deadband {
                if !self.moving[i] {
                    self.trace.drive_starts += 1;
                }
                self.moving[i] = true;
            }
            if self.moving[i] {
                if error.abs() <= reach {
                    self.heading[i] = target.rem_euclid(360.0);
                    self.moving[i] = false;
                    self.trace.yaw_travel += error.abs();
                } else {
                    self.heading[i] = (self.heading[i] + reach * error.signum()).rem_euclid(360.0);
                    self.trace.yaw_travel += reach;
                }
            }
        }
    }

    /// [`Plant::publication`], then [`Plant::step`]: what an open loop does each step.
    pub fn advance(&mut self) -> Result<Option<Measurements>> {
        let out = self.publication()?;
        self.step()?;
        Ok(out)
    }

    /// The measurements of this instant when it is a publication (t = 0 and every publish
    /// period), recorded in the trace; `None` between publications.
    pub fn publication(&mut self) -> Result<Option<Measurements>> {
        if self.steps.is_multiple_of(self.publish_every) {
            self.publish().map(Some)
        } else {
            Ok(None)
        }
    }

    /// Advances one step: the wind moves, the schedule sets availability, the drives turn
    /// towards the commands as they stand.
    pub fn step(&mut self) -> Result<()> {
        self.steps += 1;
        self.true_wind = self.wind.at(self.now() as f64 / NS, self.config.step);
        self.true_wind
            .validate()
            .map_err(|e| e.within(format!("true wind at t = {} s", self.now() as f64 / NS)))?;
        self.update_availability();
        self.drive();
        Ok(())
    }

    /// Runs with the commands as they stand (all 0 for a new plant: greedy operation), as
    /// fast as it computes, to the end or until the trace has `rows` publications (the twin
    /// of a run stopped early). Returns the trace.
    pub fn run_open_loop(mut self, rows: u64) -> Result<Trace> {
        while !self.finished() && self.trace.rows < rows {
            self.advance()?;
        }
        Ok(self.trace)
    }

    /// The turbine states as they are now (not a publication: the trace does not see them).
    pub fn states(&self) -> Result<msgs::TurbineStates> {
        Ok(self.states_of(&self.powers()?, &self.yaw_offsets()))
    }

    fn states_of(&self, powers: &[f64], offsets: &[f64]) -> msgs::TurbineStates {
        msgs::TurbineStates {
            header: Header {
                stamp: Time::from_nanos(self.now()),
                frame_id: String::new(),
            },
            turbines: self
                .ids
                .iter()
                .enumerate()
                .map(|(i, id)| msgs::TurbineState {
                    turbine_id: id.clone(),
                    available: self.available[i],
                    yaw_offset: offsets[i],
                    power: powers[i],
                    wind_speed: f64::NAN,
                })
                .collect(),
        }
    }

    fn publish(&mut self) -> Result<Measurements> {
        let powers = self.powers()?;
        let offsets = self.yaw_offsets();
        let states = self.states_of(&powers, &offsets);
        let farm: f64 = powers.iter().sum();
        let now = self.now();
        self.trace
            .push(now as f64 / NS, self.true_wind, farm, &offsets);

        let header = states.header.clone();
        let n = &self.config.noise;
        let rng = &mut self.noise_rng;
        let mut z = || -> f64 { StandardNormal.sample(rng) };
        let w = self.true_wind;
        let true_wind = msgs::WindCondition {
            header: header.clone(),
            speed: w.ws,
            direction: w.wd,
            turbulence_intensity: w.ti,
        };
        let wind = msgs::WindCondition {
            header,
            speed: (w.ws + n.speed_bias + n.speed_std * z()).max(0.1),
            direction: (w.wd + n.direction_bias + n.direction_std * z()).rem_euclid(360.0),
            turbulence_intensity: (w.ti + n.ti_std * z()).clamp(0.005, 0.5),
        };
        Ok(Measurements {
            wind,
            states,
            true_wind,
        })
    }
}

/// An independent ChaCha8 stream of `seed`.
fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The defaults, less their Horns Rev 1 outage.
    fn defaults() -> PlantConfig {
        PlantConfig {
            outages: Vec::new(),
            ..PlantConfig::default()
        }
    }

    fn row_plant(config: PlantConfig) -> Plant {
        Plant::new(&config, &base_layout(), WakeModel::default_v80()).unwrap()
    }

    fn steady() -> PlantConfig {
        PlantConfig {
            wind: WindSource::Generator(WindGenerator {
                direction: 270.0,
                veer: 0.0,
                direction_std: 0.0,
                speed_std: 0.0,
                ti_std: 0.0,
                ..WindGenerator::default()
            }),
            ..defaults()
        }
    }

    #[test]
    fn a_trace_keeps_bounded_memory_and_exact_totals() {
        // A day at 1 Hz: 86,400 publications of 500 turbines.
        let mut trace = Trace::new(1.0, 500);
        let mut sum = 0.0;
        for k in 0..86_400u64 {
            let power = 1e6 + (k % 7) as f64;
            sum += power;
            let wind = WindCondition::new(8.0, 270.0 + (k % 3) as f64, 0.06);
            trace.push(k as f64, wind, power, &[k as f64; 500]);
        }
        assert_eq!(trace.rows, 86_400);
        assert_eq!(trace.power_sum, sum);
        assert!(
            trace.samples.len() < 2 * FIGURE_ROWS,
            "{}",
            trace.samples.len()
        );
        assert!(trace.samples.len() >= FIGURE_ROWS / 2);
        // Every sample is the publication of its time, evenly spaced from t = 0.
        let step = trace.samples[1].t - trace.samples[0].t;
        for (i, s) in trace.samples.iter().enumerate() {
            assert_eq!(s.t, i as f64 * step);
            assert_eq!(s.yaw_offset.len(), FIGURE_TURBINES);
            assert_eq!(s.yaw_offset.last(), Some(&s.t));
        }
        assert_eq!(trace.windows.len(), 144);
        let w = &trace.windows[1];
        assert_eq!(w.start, 600.0);
        let want: f64 = (600..1200u64).map(|k| 1e6 + (k % 7) as f64).sum();
        assert_eq!(w.power_sum, want);
        let (_, spread) = w.direction.mean_std().unwrap();
        assert!((spread - 0.8165).abs() < 1e-3, "{spread}");
    }

    fn setpoints(ids: &[&str], yaw: &[f64]) -> msgs::YawSetpoints {
        msgs::YawSetpoints {
            turbine_ids: ids.iter().map(|s| s.to_string()).collect(),
            yaw_offset: yaw.to_vec(),
            ..Default::default()
        }
    }

    #[test]
    fn a_rotor_turned_away_from_the_wind_makes_nothing_and_casts_no_wake() {
        let mut p = row_plant(steady());
        let aligned = p.powers().unwrap();
        p.heading[0] = (p.true_wind().wd + 150.0).rem_euclid(360.0);
        let turned = p.powers().unwrap();
        assert_eq!(turned[0], 0.0);
        assert!(
            turned[1] > aligned[1],
            "its wake is gone: {turned:?} {aligned:?}"
        );
    }

    #[test]
    fn drives_turn_at_their_rate_and_ignore_the_deadband() {
        let mut p = row_plant(steady());
        let ids: Vec<String> = p.turbine_ids().to_vec();
        let ids: Vec<&str> = ids.iter().map(|s| s.as_str()).collect();
        p.command(&setpoints(&ids, &[20.0, 3.0, 0.0])).unwrap();
        for _ in 0..50 {
            p.advance().unwrap(); // 10 s at 0.2 s
        }
        let y = p.yaw_offsets();
        assert!((y[0] - 3.0).abs() < 1e-9, "0.3 deg/s for 10 s: {y:?}");
        assert_eq!(y[1], 0.0, "3° is inside the 4° deadband");
        for _ in 0..500 {
            p.advance().unwrap();
        }
        assert!(
            (p.yaw_offsets()[0] - 20.0).abs() < 1e-9,
            "arrives and stops"
        );
        assert!(
            (p.trace.yaw_travel - 20.0).abs() < 1e-9,
            "{}",
            p.trace.yaw_travel
        );
        assert_eq!(p.trace.drive_starts, 1, "one drive started, once");
    }

    #[test]
    fn steering_the_front_turbine_gains_and_outages_remove_turbines() {
        let config = PlantConfig {
            outages: vec![Outage {
                turbine: "T2".into(),
                start: 5.0,
                end: 8.0,
            }],
            ..steady()
        };
        let mut p = row_plant(config);
        let before = p.powers().unwrap();
        let greedy: f64 = before.iter().sum();
        for _ in 0..30 {
            p.advance().unwrap();
        }
        let m = p.advance().unwrap().expect("t = 6 s is a publication");
        assert!(!m.states.turbines[1].available && m.states.turbines[1].power == 0.0);
        assert!(
            m.states.turbines[2].power > before[2] * 1.05,
            "T2's wake is gone"
        );
        let ids = ["T1", "T2", "T3"];
        assert!(p.command(&setpoints(&["nope"], &[1.0])).is_err());
        assert!(p.command(&setpoints(&ids, &[f64::NAN, 0.0, 0.0])).is_err());
        assert_eq!(p.rejected, 2);
        p.command(&setpoints(&ids, &[20.0, 15.0, 0.0])).unwrap();
        for _ in 0..400 {
            p.advance().unwrap();
        }
        let steered: f64 = p.powers().unwrap().iter().sum();
        assert!(steered > greedy, "{steered} vs {greedy}");
    }

    #[test]
    fn the_same_seed_gives_the_same_wind_and_noise() {
        let noisy = PlantConfig {
            noise: Noise {
                direction_std: 1.0,
                speed_std: 0.2,
                ..Noise::default()
            },
            ..defaults()
        };
        let run = |c: &PlantConfig| {
            let mut p = row_plant(c.clone());
            (0..100)
                .filter_map(|_| p.advance().unwrap())
                .map(|m| m.wind)
                .collect::<Vec<_>>()
        };
        assert_eq!(run(&noisy), run(&noisy));
        let other = PlantConfig {
            seed: 2,
            ..noisy.clone()
        };
        assert_ne!(run(&noisy), run(&other));
    }

    #[test]
    fn the_shipped_file_documents_the_defaults() {
        let loaded = PlantConfig::load(Path::new("config/plant.yaml")).unwrap();
        let defaults = PlantConfig {
            layout: PathBuf::from("config/layouts/hornsrev1.yaml"),
            ..PlantConfig::default()
        };
        assert_eq!(loaded, defaults);
        let (layout, model) = loaded.load_farm().unwrap();
        Plant::new(&loaded, &layout, model).unwrap();
    }

    #[test]
    fn bad_configurations_are_named() {
        let dir = std::env::temp_dir().join(format!("wakesteer-plant-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.yaml");
        for (text, fragment) in [
            ("yaw_rate: 0\n", "yaw_rate"),
            ("step: 0.3\n", "whole number of steps"),
            (
                "outages: [{turbine: WT01, start: 5, end: 1}]\n",
                "outages[0]",
            ),
            ("wind: {kind: generator, speed: .nan}\n", "wind"),
            ("wind: {kind: csv}\n", "path"),
            ("noise: {speed_std: -1}\n", "noise"),
            ("nope: 1\n", "nope"),
            ("truth: {turbulence: jensen}\n", "jensen"),
            (
                "variant: bastankhah\ntruth: {turbulence: crespo_hernandez}\n",
                "truth: turbulence",
            ),
            (
                "truth: {yaw_loss_exponent: -1}\n",
                "truth: yaw_loss_exponent",
            ),
            ("truth: {expansion_scale: 0}\n", "truth: expansion_scale"),
            (
                "truth: {power_scale: {WT01: 3}}\n",
                "truth: power_scale.WT01",
            ),
            ("truth: {tilt: 5}\n", "tilt"),
        ] {
            std::fs::write(&path, text).unwrap();
            let e = PlantConfig::load(&path).unwrap_err().to_string();
            assert!(e.contains(fragment), "{text:?}: {e}");
        }
        let layout = Layout::from_positions("row", &[[0.0, 0.0], [560.0, 0.0]]);
        let e = Plant::new(&PlantConfig::default(), &layout, WakeModel::default_v80())
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("WT02"), "{e}");
        let mut truth = Truth::default();
        truth.power_scale.insert("WT99".into(), 0.9);
        let config = PlantConfig {
            truth,
            ..defaults()
        };
        let e = Plant::new(&config, &layout, WakeModel::default_v80())
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("truth.power_scale.WT99: unknown turbine id"),
            "{e}"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }

    /// Each truth knob on its own: a power scale scales that turbine's power and nothing
    /// else; the model's knobs reach the plant's wake model.
    #[test]
    fn truth_knobs_change_what_they_name() {
        let run = |mut plant: Plant| {
            plant
                .command(&setpoints(&["T1", "T2", "T3"], &[20.0, 0.0, 0.0]))
                .unwrap();
            for _ in 0..500 {
                plant.advance().unwrap();
            }
            plant.powers().unwrap()
        };
        let with = |truth: Truth| {
            let model = WakeModel::default_v80()
                .with_tuning(truth.tuning())
                .unwrap();
            let config = PlantConfig { truth, ..steady() };
            run(Plant::new(&config, &base_layout(), model).unwrap())
        };
        let reference = run(row_plant(steady()));
        let mut truth = Truth::default();
        assert_eq!(with(truth.clone()), reference, "the defaults are the model");
        truth.power_scale.insert("T2".into(), 0.9);
        let scaled = with(truth);
        assert_eq!(scaled[1], reference[1] * 0.9);
        assert_eq!([scaled[0], scaled[2]], [reference[0], reference[2]]);
        let softer = with(Truth {
            yaw_loss_exponent: 1.88,
            ..Truth::default()
        });
        assert!(
            softer[0] > reference[0],
            "T1 is yawed: {softer:?} {reference:?}"
        );
        assert_eq!(
            softer[1..],
            reference[1..],
            "the thrust, so the wakes, are unchanged"
        );
        let wider = with(Truth {
            expansion_scale: 1.5,
            ..Truth::default()
        });
        assert_eq!(wider[0], reference[0]);
        assert!(
            wider[1] > reference[1] && wider[2] > reference[2],
            "{wider:?}"
        );
    }

    fn base_layout() -> Layout {
        Layout::from_positions("row", &[[0.0, 0.0], [560.0, 0.0], [1120.0, 0.0]])
    }
}
