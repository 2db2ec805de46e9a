//! Wind climates: how often each wind blows at a site. A site is sectors centred at 0, w,
//! 2w, … (w = 360° / their count), each with a frequency and a Weibull distribution of
//! speed, and the ambient TI, as PyWake's `UniformWeibullSite` describes one (with its
//! default nearest-sector lookup); or sectors whose wind always blows at one speed, as
//! PyWake's `UniformSite` with one speed (IEA Wind Task 37's case studies).
//! [`Site::probabilities`] gives the probability of each direction × speed bin exactly as
//! PyWake computes it, so that an AEP sums the same terms. A site may also be measured
//! wind, a [`WindSeries`] (the plant's wind, and an AEP's, from a CSV).

use std::path::Path;

use serde::Deserialize;

use crate::error::{read_yaml, Error, Result};
use crate::limits;
use crate::objective::{angle_diff, WindCondition};

/// A site file (YAML), e.g. config/sites/hornsrev1.yaml.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Site {
    pub name: String,
    /// The ambient turbulence intensity: one for every flow case, one per sector
    /// (interpolated between sectors), or a curve over speed (see [`Site::ti`]).
    pub ti: SiteTi,
    pub sectors: Sectors,
}

/// Ambient TI [-], constant, per sector, or over speed.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(
    untagged,
    expecting = "a TI, one per sector, or {ws: [...], ti: [...]}"
)]
pub enum SiteTi {
    Constant(f64),
    PerSector(Vec<f64>),
    PerSpeed(TiCurve),
}

/// TI over free-stream speed: linear between the points, held beyond the ends.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TiCurve {
    /// [m/s], increasing.
    pub ws: Vec<f64>,
    pub ti: Vec<f64>,
}

/// The sectors' columns, one value per sector, the first sector centred on north (0°).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "SectorsFile")]
pub struct Sectors {
    /// How often the wind comes from each sector, relative: divided by their sum.
    pub frequency: Vec<f64>,
    pub speeds: SectorSpeeds,
}

/// How fast the wind blows in each sector.
#[derive(Debug, Clone, PartialEq)]
pub enum SectorSpeeds {
    /// A Weibull distribution per sector: scale A [m/s] and shape k [-].
    Weibull { a: Vec<f64>, k: Vec<f64> },
    /// Always this speed [m/s], in every sector.
    Constant(f64),
}

/// A site file's `sectors`: `weibull_a` and `weibull_k` columns, or one `speed`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SectorsFile {
    frequency: Vec<f64>,
    weibull_a: Option<Vec<f64>>,
    weibull_k: Option<Vec<f64>>,
    speed: Option<f64>,
}

impl TryFrom<SectorsFile> for Sectors {
    type Error = &'static str;

    fn try_from(f: SectorsFile) -> std::result::Result<Self, &'static str> {
        let speeds = match (f.weibull_a, f.weibull_k, f.speed) {
            (Some(a), Some(k), None) => SectorSpeeds::Weibull { a, k },
            (None, None, Some(speed)) => SectorSpeeds::Constant(speed),
            (_, _, Some(_)) => {
                return Err("gives one speed and Weibull columns: give one or the other")
            }
            _ => return Err("needs weibull_a and weibull_k columns, or one speed"),
        };
        Ok(Sectors {
            frequency: f.frequency,
            speeds,
        })
    }
}

/// Weibull A above this is no wind climate on Earth [m/s].
const WEIBULL_A: limits::Interval = limits::Interval::open_closed(0.0, 70.0);
/// Weibull k: ~1.2 (gusty inland) to ~4 (trade winds); 20 is a spike.
const WEIBULL_K: limits::Interval = limits::Interval::open_closed(0.0, 20.0);

impl Site {
    pub fn load(path: &Path) -> Result<Self> {
        let site: Site = read_yaml(path)?;
        site.validate().map_err(|e| e.within(path.display()))?;
        Ok(site)
    }

    pub fn validate(&self) -> Result<()> {
        let s = &self.sectors;
        let count = s.frequency.len();
        limits::check_count("sectors.frequency", count as u64, 1, 360)?;
        for i in 0..count {
            limits::NON_NEGATIVE.check(format!("sectors.frequency[{i}]"), s.frequency[i])?;
        }
        match &s.speeds {
            SectorSpeeds::Weibull { a, k } => {
                for (name, column, range) in
                    [("weibull_a", a, WEIBULL_A), ("weibull_k", k, WEIBULL_K)]
                {
                    if column.len() != count {
                        return Err(Error::invalid(
                            format!("sectors.{name}"),
                            format!("{} values for {count} sectors", column.len()),
                        ));
                    }
                    for (i, v) in column.iter().enumerate() {
                        range.check(format!("sectors.{name}[{i}]"), *v)?;
                    }
                }
            }
            SectorSpeeds::Constant(speed) => limits::WIND_SPEED.check("sectors.speed", *speed)?,
        }
        if s.frequency.iter().sum::<f64>() <= 0.0 {
            return Err(Error::invalid(
                "sectors.frequency",
                "all zero: the wind never blows",
            ));
        }
        match &self.ti {
            SiteTi::Constant(ti) => limits::TURBULENCE.check("ti", *ti),
            SiteTi::PerSector(ti) if ti.len() != count => Err(Error::invalid(
                "ti",
                format!("{} values for {count} sectors", ti.len()),
            )),
            SiteTi::PerSector(ti) => ti
                .iter()
                .enumerate()
                .try_for_each(|(i, t)| limits::TURBULENCE.check(format!("ti[{i}]"), *t)),
            SiteTi::PerSpeed(c) => {
                limits::check_count("ti.ws", c.ws.len() as u64, 1, 1_000)?;
                if c.ti.len() != c.ws.len() {
                    return Err(Error::invalid(
                        "ti.ti",
                        format!("{} values for {} speeds", c.ti.len(), c.ws.len()),
                    ));
                }
                for (i, (ws, ti)) in c.ws.iter().zip(&c.ti).enumerate() {
                    limits::WIND_SPEED.check(format!("ti.ws[{i}]"), *ws)?;
                    limits::TURBULENCE.check(format!("ti.ti[{i}]"), *ti)?;
                }
                match c.ws.windows(2).position(|w| w[1] <= w[0]) {
                    Some(i) => Err(Error::invalid(
                        format!("ti.ws[{}]", i + 1),
                        "speeds must increase",
                    )),
                    None => Ok(()),
                }
            }
        }
    }

    pub fn sector_count(&self) -> usize {
        self.sectors.frequency.len()
    }

    /// A sector's width [deg].
    pub fn sector_width(&self) -> f64 {
        360.0 / self.sector_count() as f64
    }

    /// The centre of sector `i` [deg].
    pub fn sector_centre(&self, i: usize) -> f64 {
        i as f64 * self.sector_width()
    }

    /// The sector whose centre is nearest `wd` (halfway rounds up, as PyWake's grid
    /// interpolator does: 15° of twelve sectors is the 30° sector).
    pub fn sector_of(&self, wd: f64) -> usize {
        ((wd / self.sector_width() + 0.5).floor() as usize) % self.sector_count()
    }

    /// The ambient TI of wind `ws` from `wd`: per-sector values are interpolated linearly
    /// between sector centres (PyWake reads TI linearly even where it reads the sectors'
    /// frequency and Weibull nearest), a curve over speed linearly between its points.
    pub fn ti(&self, wd: f64, ws: f64) -> f64 {
        match &self.ti {
            SiteTi::Constant(ti) => *ti,
            SiteTi::PerSector(ti) => {
                let x = wd / self.sector_width();
                let (i, f) = (x.floor(), x - x.floor());
                let i = i as usize % ti.len();
                ti[i] * (1.0 - f) + ti[(i + 1) % ti.len()] * f
            }
            SiteTi::PerSpeed(c) => crate::farm::turbine::interp(ws, &c.ws, &c.ti),
        }
    }

    /// Whether the TI changes with speed (so the speeds of one direction cannot share a
    /// preparation).
    pub fn ti_varies_with_speed(&self) -> bool {
        matches!(&self.ti, SiteTi::PerSpeed(c) if c.ws.len() > 1)
    }

    /// The probability of each bin of `speeds` (see [`speed_bins`]) with the wind in the
    /// `wd_bin`-degree bin around `wd`: the sector's frequency per degree times the bin's
    /// width, times the sector's Weibull probability of the speed bin (or 1 at a
    /// one-speed site's speed, which [`Site::check_speeds`] makes the only one).
    pub fn probabilities(&self, wd: f64, wd_bin: f64, speeds: &[f64]) -> Vec<f64> {
        let s = &self.sectors;
        let i = self.sector_of(wd);
        // PyWake's operations, in its order: frequency / sector width * bin size.
        let p_wd = s.frequency[i] / s.frequency.iter().sum::<f64>() / self.sector_width() * wd_bin;
        match &s.speeds {
            SectorSpeeds::Weibull { a, k } => {
                let (a, k) = (a[i], k[i]);
                speed_bins(speeds)
                    .into_iter()
                    .map(|(lower, upper)| {
                        p_wd * (weibull_cdf(upper, a, k) - weibull_cdf(lower, a, k))
                    })
                    .collect()
            }
            SectorSpeeds::Constant(speed) => speeds
                .iter()
                .map(|ws| if ws == speed { p_wd } else { 0.0 })
                .collect(),
        }
    }

    /// The speeds an AEP sums over by default: PyWake's 3 to 25 m/s at 1 m/s, or a one-speed
    /// site's speed.
    pub fn default_speeds(&self) -> Vec<f64> {
        match self.sectors.speeds {
            SectorSpeeds::Weibull { .. } => (3..=25).map(f64::from).collect(),
            SectorSpeeds::Constant(speed) => vec![speed],
        }
    }

    /// The direction step an AEP sums over by default: PyWake's 1°, or a one-speed site's
    /// sector width (PyWake's `UniformSite` takes its directions from its sectors).
    pub fn default_wd_step(&self) -> f64 {
        match self.sectors.speeds {
            SectorSpeeds::Weibull { .. } => 1.0,
            SectorSpeeds::Constant(_) => self.sector_width(),
        }
    }

    /// Refuses speeds a one-speed site never blows at.
    pub fn check_speeds(&self, speeds: &[f64]) -> Result<()> {
        match self.sectors.speeds {
            SectorSpeeds::Constant(speed) if speeds != [speed] => Err(Error::invalid(
                "ws",
                format!("the site {:?} blows at {speed} m/s only", self.name),
            )),
            _ => Ok(()),
        }
    }
}

/// The speed bins PyWake integrates over: each speed's bin reaches halfway to its
/// neighbours, the ends as far out as the nearest neighbour is (clipped at 0); a lone speed's
/// bin is 1 m/s wide. Returns (lower, upper) per speed.
pub fn speed_bins(speeds: &[f64]) -> Vec<(f64, f64)> {
    match speeds {
        [] => vec![],
        [ws] => vec![(ws - 0.5, ws + 0.5)],
        _ => {
            let half: Vec<f64> = speeds.windows(2).map(|w| (w[1] - w[0]) / 2.0).collect();
            let last = speeds.len() - 1;
            let mut edges = Vec::with_capacity(speeds.len() + 1);
            edges.push(speeds[0] - half[0]);
            edges.extend((0..last).map(|j| speeds[j] + half[j]));
            edges.push(speeds[last] + half[last - 1]);
            edges.iter_mut().for_each(|e| *e = e.max(0.0));
            edges.windows(2).map(|e| (e[0], e[1])).collect()
        }
    }
}

/// The Weibull cumulative distribution, as PyWake writes it.
fn weibull_cdf(ws: f64, a: f64, k: f64) -> f64 {
    1.0 - (-(1.0 / a * ws).powf(k)).exp()
}

/// A wind time series: (t [s], wind), t non-decreasing.
#[derive(Debug, Clone, PartialEq)]
pub struct WindSeries(pub Vec<(f64, WindCondition)>);

#[derive(Deserialize)]
struct WindRow {
    t: f64,
    speed: f64,
    direction: f64,
    ti: f64,
}

impl WindSeries {
    /// Reads a CSV with the columns t, speed, direction, ti. Rows are kept as they are (the
    /// controller must see invalid values to refuse them); only t is checked.
    pub fn load(path: &Path) -> Result<Self> {
        let bad = |reason: String| Error::Parse {
            path: path.to_owned(),
            reason,
        };
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| bad(e.to_string()))?;
        let header = reader.headers().map_err(|e| bad(format!("line 1: {e}")))?;
        if ["t", "speed", "direction", "ti"]
            .iter()
            .any(|c| !header.iter().any(|h| h == *c))
        {
            return Err(bad(format!(
                "line 1: expected the header t,speed,direction,ti, found {:?}",
                header.iter().collect::<Vec<_>>().join(",")
            )));
        }
        let mut rows: Vec<(f64, WindCondition)> = Vec::new();
        for (i, row) in reader.deserialize::<WindRow>().enumerate() {
            // Line numbers count the header.
            let line = i + 2;
            let row = row.map_err(|e| match e.kind() {
                csv::ErrorKind::Deserialize { err, .. } => bad(format!(
                    "line {line}: {} {}",
                    err.field()
                        .and_then(|f| ["t", "speed", "direction", "ti"].get(f as usize))
                        .map_or(String::new(), |c| format!("column {c}:")),
                    err.kind()
                )),
                _ => bad(format!("line {line}: {e}")),
            })?;
            limits::SERIES_TIME
                .check("t", row.t)
                .map_err(|e| bad(format!("line {line}: {e}")))?;
            if rows.last().is_some_and(|(t, _)| row.t < *t) {
                return Err(bad(format!(
                    "line {line}: t = {} is before the line above's; times must not decrease",
                    row.t
                )));
            }
            rows.push((row.t, WindCondition::new(row.speed, row.direction, row.ti)));
        }
        if rows.is_empty() {
            return Err(bad("no wind rows".into()));
        }
        Ok(WindSeries(rows))
    }

    /// The wind at `t`, interpolated (direction the short way round), held beyond the ends.
    pub fn at(&self, t: f64) -> WindCondition {
        let rows = &self.0;
        let k = rows.partition_point(|(tk, _)| *tk <= t);
        if k == 0 {
            return rows[0].1;
        }
        if k == rows.len() {
            return rows[k - 1].1;
        }
        let ((t0, a), (t1, b)) = (rows[k - 1], rows[k]);
        let f = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
        WindCondition::new(
            a.ws + f * (b.ws - a.ws),
            (a.wd + f * angle_diff(a.wd, b.wd)).rem_euclid(360.0),
            a.ti + f * (b.ti - a.ti),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn site(count: usize) -> Site {
        Site {
            name: "test".into(),
            ti: SiteTi::Constant(0.1),
            sectors: Sectors {
                frequency: (1..=count).map(|i| i as f64).collect(),
                speeds: SectorSpeeds::Weibull {
                    a: vec![9.0; count],
                    k: vec![2.0; count],
                },
            },
        }
    }

    #[test]
    fn directions_go_to_the_nearest_sector_and_halfway_rounds_up() {
        let s = site(12);
        assert_eq!(s.sector_of(0.0), 0);
        assert_eq!(s.sector_of(14.9), 0);
        assert_eq!(s.sector_of(15.0), 1);
        assert_eq!(s.sector_of(344.9), 11);
        assert_eq!(s.sector_of(345.0), 0);
        assert_eq!(s.sector_of(359.0), 0);
        assert_eq!(site(1).sector_of(200.0), 0);
    }

    #[test]
    fn per_sector_ti_is_linear_between_centres_and_wraps() {
        let mut s = site(4);
        s.ti = SiteTi::PerSector(vec![0.1, 0.2, 0.3, 0.4]);
        assert_eq!(s.ti(90.0, 8.0), 0.2);
        assert!((s.ti(45.0, 8.0) - 0.15).abs() < 1e-15);
        assert!((s.ti(315.0, 8.0) - 0.25).abs() < 1e-15);
        s.ti = SiteTi::PerSpeed(TiCurve {
            ws: vec![4.0, 12.0],
            ti: vec![0.2, 0.1],
        });
        assert_eq!(
            (s.ti(0.0, 3.0), s.ti(90.0, 20.0)),
            (0.2, 0.1),
            "held beyond the ends"
        );
        assert!((s.ti(0.0, 8.0) - 0.15).abs() < 1e-15);
    }

    #[test]
    fn speed_bins_meet_halfway_and_the_probabilities_sum_to_one() {
        assert_eq!(
            speed_bins(&[3.0, 4.0, 6.0]),
            vec![(2.5, 3.5), (3.5, 5.0), (5.0, 7.0)]
        );
        assert_eq!(speed_bins(&[0.25, 1.0]), vec![(0.0, 0.625), (0.625, 1.375)]);
        assert_eq!(speed_bins(&[8.0]), vec![(7.5, 8.5)]);
        // Every degree, speeds to far beyond the Weibull tail: the whole year.
        let s = site(12);
        let speeds: Vec<f64> = (0..=60).map(f64::from).collect();
        let total: f64 = (0..360)
            .flat_map(|wd| s.probabilities(wd as f64, 1.0, &speeds))
            .sum();
        assert!((total - 1.0).abs() < 1e-12, "{total}");
    }

    #[test]
    fn bad_sites_are_refused_by_name() {
        fn weibull(s: &mut Site) -> (&mut Vec<f64>, &mut Vec<f64>) {
            match &mut s.sectors.speeds {
                SectorSpeeds::Weibull { a, k } => (a, k),
                SectorSpeeds::Constant(_) => unreachable!(),
            }
        }
        let mut s = site(12);
        weibull(&mut s).1.pop();
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("sectors.weibull_k"));
        let mut s = site(12);
        s.sectors.frequency = vec![0.0; 12];
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("never blows"));
        let mut s = site(12);
        weibull(&mut s).0[3] = f64::NAN;
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("weibull_a[3]"));
        let mut s = site(12);
        s.ti = SiteTi::PerSector(vec![0.1; 11]);
        assert!(s.validate().unwrap_err().to_string().contains("11 values"));
        let file = |sectors: &str| {
            serde_norway::from_str::<Site>(&format!("name: x\nti: 0.1\nsectors: {sectors}"))
                .unwrap_err()
                .to_string()
        };
        assert!(file("{frequency: [1], weibull_a: [9]}").contains("or one speed"));
        assert!(
            file("{frequency: [1], weibull_a: [9], weibull_k: [2], speed: 8}")
                .contains("one or the other")
        );
    }

    #[test]
    fn a_one_speed_site_blows_at_its_speed_from_its_sectors() {
        let mut s = site(4);
        s.sectors.speeds = SectorSpeeds::Constant(9.8);
        assert_eq!(s.default_speeds(), [9.8]);
        assert_eq!(s.default_wd_step(), 90.0);
        assert_eq!(s.probabilities(90.0, 90.0, &[9.8]), [0.2]);
        assert!(s
            .check_speeds(&[9.0, 9.8])
            .unwrap_err()
            .to_string()
            .contains("9.8 m/s only"));
    }

    #[test]
    fn series_interpolate_the_short_way_round() {
        let s = WindSeries(vec![
            (0.0, WindCondition::new(8.0, 350.0, 0.06)),
            (10.0, WindCondition::new(10.0, 10.0, 0.08)),
        ]);
        let w = s.at(5.0);
        assert!((w.wd - 0.0).abs() < 1e-9 || (w.wd - 360.0).abs() < 1e-9);
        assert!((w.ws - 9.0).abs() < 1e-12);
        assert_eq!(s.at(-1.0), s.0[0].1);
        assert_eq!(s.at(99.0), s.0[1].1);
    }
}
