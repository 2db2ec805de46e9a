//! Annual energy production over a site's wind climate, summed as PyWake's `aep()` sums it:
//! over directions, speeds and turbines, power × the bin's probability ([`Site::probabilities`])
//! × 8,760 hours. Each direction is one preparation of the wake model (it depends on
//! direction and TI, not speed) and one batch over its speeds (two with a yaw table);
//! directions run in parallel. Under direction uncertainty each flow case's power is the
//! expectation over the true direction about the measured one, with the headings set for
//! the measured one held (the controller's objective, [`crate::objective::uncertainty`]).

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::limits;
use crate::objective::uncertainty::{Uncertain, DEFAULT_SPACING, MAX_SHIFTED_YAW};
use crate::objective::{wrap_direction, WindCondition};
use crate::site::{Site, WindSeries};
use crate::table::YawTable;
use crate::wake::WakeModel;

/// PyWake's hours a year (`hours_pr_year = 24 * 365`).
pub const HOURS_PER_YEAR: f64 = 24.0 * 365.0;

/// Which flow cases an AEP sums over.
#[derive(Debug, Clone, PartialEq)]
pub struct FlowCases {
    /// Directions 0, step, 2·step, … below 360 [deg]; each stands for a bin as wide.
    pub wd_step: f64,
    /// Free-stream speeds [m/s], increasing.
    pub speeds: Vec<f64>,
    /// The ambient TI of every case instead of the site's.
    pub ti: Option<f64>,
    /// The true direction ~ N(the case's, σ²) [deg], headings held as the case's direction
    /// sets them (greedy and steered alike); none: the case's direction exactly.
    pub wd_std: Option<f64>,
}

impl FlowCases {
    /// PyWake's defaults for `site`: every degree, 3 to 25 m/s at 1 m/s, or a one-speed
    /// site's sectors at its speed.
    pub fn of(site: &Site) -> Self {
        FlowCases {
            wd_step: site.default_wd_step(),
            speeds: site.default_speeds(),
            ti: None,
            wd_std: None,
        }
    }

    pub fn validate(&self) -> Result<()> {
        limits::Interval::open_closed(0.0, 360.0).check("wd_step", self.wd_step)?;
        let steps = 360.0 / self.wd_step;
        if (steps - steps.round()).abs() > 1e-9 {
            return Err(Error::invalid(
                "wd_step",
                format!(
                    "{} does not divide 360°: the bins would not close the circle",
                    self.wd_step
                ),
            ));
        }
        limits::check_count("ws", self.speeds.len() as u64, 1, 1_000)?;
        for (i, &ws) in self.speeds.iter().enumerate() {
            limits::WIND_SPEED.check(format!("ws[{i}]"), ws)?;
        }
        if let Some(i) = self.speeds.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                format!("ws[{}]", i + 1),
                "speeds must increase",
            ));
        }
        if let Some(ti) = self.ti {
            limits::TURBULENCE.check("ti", ti)?;
        }
        if let Some(std) = self.wd_std {
            limits::DIRECTION_STD.check("wd_std", std)?;
        }
        Ok(())
    }

    /// The directions [deg].
    pub fn directions(&self) -> Vec<f64> {
        directions(self.wd_step)
    }
}

/// 0, `step`, 2·`step`, … below 360 [deg], for a step that divides 360.
pub fn directions(step: f64) -> Vec<f64> {
    (0..direction_count(step))
        .map(|i| i as f64 * step)
        .collect()
}

/// How many of [`directions`] there are.
pub fn direction_count(step: f64) -> usize {
    (360.0 / step).round() as usize
}

/// Energy of the farm in a year [GWh]: in its wakes unyawed, as if it had no wakes, and,
/// with a yaw table, steered by it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Energy {
    pub aep_gwh: f64,
    pub aep_no_wake_gwh: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aep_steered_gwh: Option<f64>,
    /// What steering adds to the unyawed energy [%].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uplift_pct: Option<f64>,
}

impl Energy {
    /// The share of the wake-free energy the wakes take [%].
    pub fn wake_loss_pct(&self) -> f64 {
        100.0 * (1.0 - self.aep_gwh / self.aep_no_wake_gwh)
    }

    fn add(&mut self, other: Energy) {
        self.aep_gwh += other.aep_gwh;
        self.aep_no_wake_gwh += other.aep_no_wake_gwh;
        if let Some(e) = other.aep_steered_gwh {
            *self.aep_steered_gwh.get_or_insert(0.0) += e;
        }
    }

    /// Sets the uplift once the sums are complete.
    fn finish(mut self) -> Self {
        self.uplift_pct = self
            .aep_steered_gwh
            .map(|e| 100.0 * (e / self.aep_gwh - 1.0));
        self
    }
}

/// One site sector's share: the directions nearest its centre.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectorEnergy {
    /// The sector's centre [deg].
    pub direction: f64,
    #[serde(flatten)]
    pub energy: Energy,
}

/// An AEP: the total and each site sector's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Aep {
    #[serde(flatten)]
    pub total: Energy,
    pub wake_loss_pct: f64,
    /// Directions × speeds summed.
    pub flow_cases: usize,
    /// The direction uncertainty each case was averaged over [deg], if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wd_std: Option<f64>,
    pub sectors: Vec<SectorEnergy>,
}

impl Aep {
    /// Each sector's AEP as a rose, to the PNG at `path`; steered in red, with a table.
    pub fn plot(&self, site_name: &str, path: &std::path::Path) -> Result<()> {
        let sectors: Vec<(f64, f64)> = self
            .sectors
            .iter()
            .map(|s| (s.direction, s.energy.aep_gwh))
            .collect();
        let steered: Option<Vec<f64>> = self
            .sectors
            .iter()
            .map(|s| s.energy.aep_steered_gwh)
            .collect();
        let unyawed = format!("{site_name}: AEP per sector, {:.1} GWh", self.total.aep_gwh);
        let title = match self.total.aep_steered_gwh {
            Some(e) => format!("{unyawed}; red: steered by the table, {e:.1} GWh"),
            None => unyawed,
        };
        crate::plot::RoseFigure {
            title: &title,
            sectors: &sectors,
            outline: steered.as_deref(),
            unit: "GWh",
        }
        .save(path)
    }
}

/// The AEP of turbines at `xy` under `model` on `site` over `cases`: unyawed, and steered
/// by `table` if one is given (its offsets interpolated to each case, [`YawTable::offsets`];
/// its turbines must be the layout's: [`YawTable::check_farm`]).
pub fn aep(
    model: &WakeModel,
    xy: &[[f64; 2]],
    site: &Site,
    cases: &FlowCases,
    table: Option<&YawTable>,
) -> Result<Aep> {
    cases.validate()?;
    site.validate()?;
    site.check_speeds(&cases.speeds)?;
    let directions = cases.directions();
    let speeds = &cases.speeds;
    let sum = CaseSum::new(model, xy, table, cases.wd_std)?;
    let per_direction: Vec<Energy> = directions
        .par_iter()
        .map(|&wd| {
            let p = site.probabilities(wd, cases.wd_step, speeds);
            match cases.ti {
                Some(ti) => sum.energy(wd, ti, speeds, &p),
                None if site.ti_varies_with_speed() => {
                    // One preparation per speed: TI sets the wake's expansion.
                    let mut e = Energy::default();
                    for (k, &ws) in speeds.iter().enumerate() {
                        e.add(sum.energy(wd, site.ti(wd, ws), &[ws], &p[k..=k])?);
                    }
                    Ok(e)
                }
                None => sum.energy(wd, site.ti(wd, speeds[0]), speeds, &p),
            }
        })
        .collect::<Result<_>>()?;
    let sectors = (0..site.sector_count()).map(|i| site.sector_centre(i));
    let of = |k: usize| site.sector_of(directions[k]);
    Ok(Aep::collect(
        sectors.collect(),
        per_direction,
        of,
        directions.len() * speeds.len(),
        cases.wd_std,
    ))
}

/// Sectors a time series' energy is reported in: twelve of 30°, as most wind roses have.
pub const SERIES_SECTORS: usize = 12;

/// The AEP of turbines at `xy` under `model` over a wind time series, each row an equal
/// share of the year (a regular series: 10-minute or hourly means), its TI the row's unless
/// `ti` replaces it; steered by `table` if given, under direction uncertainty `wd_std` if
/// given. Rows sharing a direction and TI share a preparation.
pub fn aep_series(
    model: &WakeModel,
    xy: &[[f64; 2]],
    series: &WindSeries,
    ti: Option<f64>,
    wd_std: Option<f64>,
    table: Option<&YawTable>,
) -> Result<Aep> {
    let rows: Vec<WindCondition> = series
        .0
        .iter()
        .map(|(_, w)| WindCondition {
            ti: ti.unwrap_or(w.ti),
            ..*w
        })
        .collect();
    for (i, w) in rows.iter().enumerate() {
        w.validate()
            .map_err(|e| e.within(format!("row {}", i + 1)))?;
    }
    if let Some(std) = wd_std {
        limits::DIRECTION_STD.check("wd_std", std)?;
    }
    let mut groups: BTreeMap<(u64, u64), Vec<f64>> = BTreeMap::new();
    for w in &rows {
        groups
            .entry((w.wd.to_bits(), w.ti.to_bits()))
            .or_default()
            .push(w.ws);
    }
    let groups: Vec<((f64, f64), Vec<f64>)> = groups
        .into_iter()
        .map(|((wd, ti), speeds)| ((f64::from_bits(wd), f64::from_bits(ti)), speeds))
        .collect();
    let sum = CaseSum::new(model, xy, table, wd_std)?;
    let share = 1.0 / rows.len() as f64;
    let per_group: Vec<Energy> = groups
        .par_iter()
        .map(|((wd, ti), speeds)| sum.energy(*wd, *ti, speeds, &vec![share; speeds.len()]))
        .collect::<Result<_>>()?;
    let width = 360.0 / SERIES_SECTORS as f64;
    let sectors = (0..SERIES_SECTORS).map(|i| i as f64 * width).collect();
    let of = |k: usize| ((groups[k].0 .0 / width + 0.5).floor() as usize) % SERIES_SECTORS;
    Ok(Aep::collect(sectors, per_group, of, rows.len(), wd_std))
}

impl Aep {
    /// Sums `parts` into the total and into the sectors centred at `sectors`, part k going to
    /// sector `of(k)`, in order (so the sums do not depend on the number of threads).
    fn collect(
        sectors: Vec<f64>,
        parts: Vec<Energy>,
        of: impl Fn(usize) -> usize,
        flow_cases: usize,
        wd_std: Option<f64>,
    ) -> Self {
        let mut sectors: Vec<SectorEnergy> = sectors
            .into_iter()
            .map(|direction| SectorEnergy {
                direction,
                energy: Energy::default(),
            })
            .collect();
        let mut total = Energy::default();
        for (k, e) in parts.into_iter().enumerate() {
            sectors[of(k)].energy.add(e);
            total.add(e);
        }
        for sector in &mut sectors {
            sector.energy = sector.energy.finish();
        }
        Aep {
            total: total.finish(),
            wake_loss_pct: total.wake_loss_pct(),
            flow_cases,
            wd_std,
            sectors,
        }
    }
}

/// What every flow case of an AEP shares: the model, the farm, the table and the
/// direction's quadrature.
struct CaseSum<'a> {
    model: &'a WakeModel,
    xy: &'a [[f64; 2]],
    table: Option<&'a YawTable>,
    /// (direction offset, weight) of the true direction about the case's, the controller's
    /// quadrature; one node of weight 1 without uncertainty, which sums the same bits.
    nodes: Vec<(f64, f64)>,
}

impl<'a> CaseSum<'a> {
    fn new(
        model: &'a WakeModel,
        xy: &'a [[f64; 2]],
        table: Option<&'a YawTable>,
        wd_std: Option<f64>,
    ) -> Result<Self> {
        let nodes = match wd_std {
            Some(std) => Uncertain::new(model, std, DEFAULT_SPACING)?
                .nodes()
                .to_vec(),
            None => vec![(0.0, 1.0)],
        };
        Ok(CaseSum {
            model,
            xy,
            table,
            nodes,
        })
    }

    /// The energy of the cases from `wd` at TI `ti` and `speeds`, of probabilities `p`
    /// [GWh]: one preparation per quadrature direction, the speeds (unyawed, then steered)
    /// as lanes of one batch.
    fn energy(&self, wd: f64, ti: f64, speeds: &[f64], p: &[f64]) -> Result<Energy> {
        let (model, n) = (self.model, self.xy.len());
        let gwh = |power: &[f64]| -> f64 {
            power.iter().zip(p).map(|(w, p)| w * p).sum::<f64>() * HOURS_PER_YEAR * 1e-9
        };
        // Rows: zero offsets at every speed, then the table's.
        let mut yaw = vec![0.0; n * speeds.len()];
        if let Some(t) = self.table {
            yaw.extend(speeds.iter().flat_map(|&ws| t.offsets(wd, ws)));
        }
        let rows = yaw.len() / n;
        let row_speeds: Vec<f64> = speeds.iter().cycle().take(rows).copied().collect();
        let (mut farm, mut free) = (vec![0.0; rows], vec![0.0; speeds.len()]);
        let mut shifted = vec![0.0; yaw.len()];
        for &(delta, weight) in &self.nodes {
            let at = WindCondition::new(speeds[0], wrap_direction(wd + delta), ti);
            for (s, y) in shifted.iter_mut().zip(&yaw) {
                *s = (y + delta).clamp(-MAX_SHIFTED_YAW, MAX_SHIFTED_YAW);
            }
            let flow = model.prepare(self.xy, at)?;
            let power = flow.evaluate_speeds(&row_speeds, &shifted)?.farm_power;
            for (f, p) in farm.iter_mut().zip(power) {
                *f += weight * p;
            }
            let cos = delta.to_radians().cos();
            for (f, &ws) in free.iter_mut().zip(speeds) {
                *f += weight * n as f64 * model.turbine.operating_point(ws, cos).power;
            }
        }
        let (unyawed, steered) = farm.split_at(speeds.len());
        Ok(Energy {
            aep_gwh: gwh(unyawed),
            aep_no_wake_gwh: gwh(&free),
            aep_steered_gwh: self.table.map(|_| gwh(steered)),
            uplift_pct: None,
        })
    }
}
