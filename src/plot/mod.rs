//! PNG figures: farms with yawed rotors, convergence curves, energy roses and bin maps,
//! rendered with plotters' bitmap backend and an embedded DejaVu Sans (no system font or
//! library needed).

use std::path::Path;
use std::sync::Once;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
pub use plotters::style::RGBColor;
use plotters::style::{register_font, FontStyle};

use crate::error::{Error, Result};

const FONT: &[u8] = include_bytes!("DejaVuSans.ttf");

fn ensure_font() {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // The embedded file is a valid TrueType font; failure here is a build defect.
        register_font("sans-serif", FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("embedded DejaVu Sans is invalid"));
    });
}

/// Positions in kilometres from the farm's centre (so UTM coordinates plot well), and the
/// largest |x| or |y| among them.
fn centred_km(xy: &[[f64; 2]]) -> (Vec<(f64, f64)>, f64) {
    let n = xy.len().max(1) as f64;
    let cx = xy.iter().map(|p| p[0]).sum::<f64>() / n;
    let cy = xy.iter().map(|p| p[1]).sum::<f64>() / n;
    let pts: Vec<(f64, f64)> = xy
        .iter()
        .map(|p| ((p[0] - cx) / 1e3, (p[1] - cy) / 1e3))
        .collect();
    let reach = pts
        .iter()
        .map(|p| p.0.abs().max(p.1.abs()))
        .fold(0.0, f64::max);
    (pts, reach)
}

type FarmChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A farm plan spanning ±`half` km east and north, with its caption and mesh.
fn farm_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    caption_size: u32,
    half: f64,
) -> std::result::Result<FarmChart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", caption_size))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-half..half, -half..half)?;
    chart
        .configure_mesh()
        .x_desc("east [km]")
        .y_desc("north [km]")
        .label_style(("sans-serif", 14))
        .draw()?;
    Ok(chart)
}

/// The wind arrow on the upwind side of a farm chart spanning ±`half`, pointing downstream,
/// along (−sin wd, −cos wd).
fn draw_wind_arrow<DB: DrawingBackend>(
    chart: &mut FarmChart<'_, DB>,
    wind_from: f64,
    half: f64,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let wd = wind_from.to_radians();
    let (ux, uy) = (-wd.sin(), -wd.cos());
    let tail = (-0.8 * half * ux, -0.8 * half * uy);
    let head = (tail.0 + 0.25 * half * ux, tail.1 + 0.25 * half * uy);
    chart.draw_series(LineSeries::new([tail, head], BLACK.stroke_width(3)))?;
    chart.draw_series(std::iter::once(Circle::new(head, 5, BLACK.filled())))?;
    Ok(())
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Parse {
        path: path.to_owned(),
        reason: format!("drawing failed: {e}"),
    }
}

/// The PNG at `path` (checked first), `size` pixels on white, with what `draw` puts there.
fn save_png<E: std::fmt::Display>(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(
        &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    ) -> std::result::Result<(), E>,
) -> Result<()> {
    crate::error::check_output(path)?;
    ensure_font();
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    draw(&root).map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))
}

/// A farm seen from above with each rotor drawn as a bar across its axis, coloured by yaw,
/// and the wind direction; beside it the best farm power per step of the optimiser.
pub struct FarmFigure<'a> {
    pub title: &'a str,
    pub xy: &'a [[f64; 2]],
    /// Yaw per turbine [deg], PyWake's sign; NaN marks an unavailable turbine.
    pub yaw: &'a [f64],
    /// Wind direction [deg]; `None` draws the turbines as dots, with no wind.
    pub wd: Option<f64>,
    pub rotor_diameter: f64,
    /// Best farm power per generation or pass [W]; empty draws no curve.
    pub history: &'a [f64],
}

impl FarmFigure<'_> {
    pub fn save(&self, path: &Path) -> Result<()> {
        let width = if self.history.is_empty() { 900 } else { 1500 };
        save_png(path, (width, 800), |root| {
            if self.history.is_empty() {
                return self.draw_farm(root);
            }
            let (farm_area, curve_area) = root.split_horizontally(900);
            self.draw_farm(&farm_area)?;
            self.draw_history(&curve_area)
        })
    }

    fn draw_farm<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let d = self.rotor_diameter;
        let (pts, reach) = centred_km(self.xy);
        let half = reach + 3.0 * d / 1e3;
        let mut chart = farm_chart(area, self.title, 22, half)?;
        let max_yaw = self
            .yaw
            .iter()
            .filter(|y| y.is_finite())
            .fold(1.0f64, |m, y| m.max(y.abs()));
        // Rotor bars are drawn 2.5× their true size so that they show on a large farm.
        let bar = 2.5 * d / 2.0 / 1e3;
        let Some(wind_from) = self.wd else {
            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, BLUE.filled())))?;
            return Ok(());
        };
        for (p, &yaw) in pts.iter().zip(self.yaw) {
            if !yaw.is_finite() {
                chart.draw_series(std::iter::once(Cross::new(*p, 6, RED.stroke_width(2))))?;
                continue;
            }
            // The rotor faces ψ = (90° − wd) + yaw (ENU, counter-clockwise from east); the
            // disc lies across it.
            let psi = (90.0 - wind_from + yaw).to_radians();
            let (ax, ay) = (-psi.sin() * bar, psi.cos() * bar);
            let t = (yaw / max_yaw + 1.0) / 2.0;
            let colour = RGBColor((255.0 * t) as u8, 60, (255.0 * (1.0 - t)) as u8);
            chart.draw_series(LineSeries::new(
                [(p.0 - ax, p.1 - ay), (p.0 + ax, p.1 + ay)],
                colour.stroke_width(3),
            ))?;
        }
        draw_wind_arrow(&mut chart, wind_from, half)?;
        chart.draw_series(std::iter::once(Text::new(
            format!(
                "wind from {:.0}°; bars: rotors (blue −{m:.0}°, red +{m:.0}°)",
                wind_from,
                m = max_yaw
            ),
            (-half * 0.95, half * 0.92),
            ("sans-serif", 16),
        )))?;
        Ok(())
    }

    fn draw_history<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let mw: Vec<f64> = self.history.iter().map(|p| p / 1e6).collect();
        let lo = mw.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = mw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let pad = ((hi - lo) * 0.05).max(1e-3);
        let mut chart = ChartBuilder::on(area)
            .caption("best individual per step", ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0usize..mw.len().max(2) - 1, (lo - pad)..(hi + pad))?;
        chart
            .configure_mesh()
            .x_desc("generation / pass")
            .y_desc("farm power [MW]")
            .label_style(("sans-serif", 14))
            .draw()?;
        chart.draw_series(LineSeries::new(
            mw.iter().copied().enumerate(),
            BLUE.stroke_width(2),
        ))?;
        Ok(())
    }
}

/// One series of a [`TimeSeriesFigure`] panel; an empty label leaves it out of the legend.
pub struct Series {
    pub label: String,
    pub colour: RGBColor,
    pub mark: Mark,
    pub points: Vec<(f64, f64)>,
}

/// How a [`Series`] is drawn: joined up, or a dot per point (a scatter).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    Line,
    Dots,
}

/// A panel of a [`TimeSeriesFigure`]: lines over a shared x axis.
pub struct Panel {
    pub y_desc: String,
    pub series: Vec<Series>,
}

/// Panels stacked above each other over one x axis (time, decision number, or a measure a
/// scatter is drawn against).
pub struct TimeSeriesFigure {
    pub title: String,
    pub x_desc: String,
    pub panels: Vec<Panel>,
}

impl TimeSeriesFigure {
    pub fn save(&self, path: &Path) -> Result<()> {
        let height = 80 + 360 * self.panels.len().max(1) as u32;
        save_png(path, (1400, height), |root| self.draw(root))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let root = root.titled(&self.title, ("sans-serif", 26))?;
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        let points = || {
            self.panels
                .iter()
                .flat_map(|p| &p.series)
                .flat_map(|s| &s.points)
        };
        let x0 = points().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let x1 = points().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        let (x0, x1) = if x0 < x1 { (x0, x1) } else { (0.0, 1.0) };
        for (panel, area) in self.panels.iter().zip(&areas) {
            self.draw_panel(panel, area, x0..x1)?;
        }
        Ok(())
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        panel: &Panel,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        x: std::ops::Range<f64>,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let ys = || panel.series.iter().flat_map(|s| &s.points).map(|p| p.1);
        let lo = ys().fold(f64::INFINITY, f64::min);
        let hi = ys().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo < hi {
            (lo, hi)
        } else if lo.is_finite() {
            (lo - 1.0, lo + 1.0)
        } else {
            (0.0, 1.0)
        };
        let pad = (hi - lo) * 0.05;
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x, (lo - pad)..(hi + pad))?;
        chart
            .configure_mesh()
            .x_desc(self.x_desc.as_str())
            .y_desc(panel.y_desc.as_str())
            .label_style(("sans-serif", 14))
            .draw()?;
        let mut labelled = false;
        for s in &panel.series {
            let line = match s.mark {
                Mark::Line => chart.draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    s.colour.stroke_width(2),
                ))?,
                Mark::Dots => chart.draw_series(
                    s.points
                        .iter()
                        .map(|p| Circle::new(*p, 4, s.colour.filled())),
                )?,
            };
            if !s.label.is_empty() {
                let (colour, mark) = (s.colour, s.mark);
                line.label(s.label.as_str()).legend(
                    move |(x, y)| -> DynElement<'static, DB, (i32, i32)> {
                        match mark {
                            Mark::Line => {
                                PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(3))
                                    .into_dyn()
                            }
                            Mark::Dots => Circle::new((x + 10, y), 4, colour.filled()).into_dyn(),
                        }
                    },
                );
                labelled = true;
            }
        }
        if labelled {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()?;
        }
        Ok(())
    }
}

/// A farm with an arrow from turbine j to turbine i wherever i's attention to j exceeds the
/// threshold (the paper's attention figure), and the wind direction.
pub struct AttentionFigure<'a> {
    pub title: &'a str,
    pub xy: &'a [[f64; 2]],
    pub wd: f64,
    /// Row i: turbine i's attention over every turbine (rows sum to 1).
    pub attention: &'a [Vec<f32>],
    pub threshold: f32,
}

impl AttentionFigure<'_> {
    pub fn save(&self, path: &Path) -> Result<()> {
        save_png(path, (1000, 900), |root| self.draw(root))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let (pts, reach) = centred_km(self.xy);
        let half = reach * 1.15 + 0.3;
        let mut chart = farm_chart(area, self.title, 20, half)?;
        for (i, row) in self.attention.iter().enumerate() {
            for (j, &a) in row.iter().enumerate() {
                if i == j || a <= self.threshold {
                    continue;
                }
                let (from, to) = (pts[j], pts[i]);
                let shade = (255.0 * (1.0 - a.min(1.0) as f64)) as u8;
                let colour = RGBColor(255, shade / 2, shade / 2);
                chart.draw_series(LineSeries::new([from, to], colour.stroke_width(2)))?;
                // The head: a dot near the receiving turbine.
                let head = (
                    from.0 + 0.85 * (to.0 - from.0),
                    from.1 + 0.85 * (to.1 - from.1),
                );
                chart.draw_series(std::iter::once(Circle::new(head, 3, colour.filled())))?;
            }
        }
        chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, BLUE.filled())))?;
        draw_wind_arrow(&mut chart, self.wd, half)?;
        Ok(())
    }
}

/// A rose of one value per direction sector (energy, say): a wedge per sector from north,
/// clockwise, its radius the value; `outline`, where given, a second value per sector drawn
/// as a red edge on each wedge (the same with steering).
pub struct RoseFigure<'a> {
    pub title: &'a str,
    /// Each sector's centre [deg, from north] and value.
    pub sectors: &'a [(f64, f64)],
    pub outline: Option<&'a [f64]>,
    /// What the radius measures, with its unit.
    pub unit: &'a str,
}

impl RoseFigure<'_> {
    pub fn save(&self, path: &Path) -> Result<()> {
        save_png(path, (900, 900), |root| self.draw(root))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let largest = self
            .sectors
            .iter()
            .map(|s| s.1)
            .chain(self.outline.into_iter().flatten().copied())
            .fold(0.0f64, f64::max)
            .max(f64::MIN_POSITIVE);
        let half = 1.15 * largest;
        let mut chart = ChartBuilder::on(area)
            .caption(self.title, ("sans-serif", 20))
            .margin(15)
            .build_cartesian_2d(-half..half, -half..half)?;
        let width = 360.0 / self.sectors.len() as f64;
        // From north, clockwise: east is +x.
        let at = |deg: f64, r: f64| (r * deg.to_radians().sin(), r * deg.to_radians().cos());
        let wedge = |centre: f64, r: f64| -> Vec<(f64, f64)> {
            let mut points = vec![(0.0, 0.0)];
            points.extend((0..=16).map(|k| at(centre - width / 2.0 + width * k as f64 / 16.0, r)));
            points
        };
        for ring in 1..=4 {
            let r = largest * ring as f64 / 4.0;
            let circle: Vec<(f64, f64)> = (0..=72).map(|k| at(5.0 * k as f64, r)).collect();
            chart.draw_series(LineSeries::new(circle, BLACK.mix(0.2)))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("{r:.0} {}", self.unit),
                at(0.0, r),
                ("sans-serif", 13),
            )))?;
        }
        for &(centre, value) in self.sectors {
            chart.draw_series(std::iter::once(Polygon::new(
                wedge(centre, value),
                RGBColor(70, 130, 180).mix(0.6).filled(),
            )))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("{centre:.0}°"),
                at(centre, 1.07 * largest),
                ("sans-serif", 14),
            )))?;
        }
        if let Some(outline) = self.outline {
            for (&(centre, _), &value) in self.sectors.iter().zip(outline) {
                let mut edge = wedge(centre, value);
                edge.push((0.0, 0.0));
                chart.draw_series(LineSeries::new(edge, RED.stroke_width(2)))?;
            }
        }
        Ok(())
    }
}

/// A map over direction × speed bins, one cell a bin, its colour the value (white at 0 to
/// dark blue at the largest; negative values red).
pub struct BinMapFigure<'a> {
    pub title: &'a str,
    /// Bin centres: directions [deg] evenly spaced, speeds [m/s].
    pub directions: &'a [f64],
    pub speeds: &'a [f64],
    /// One value per bin, direction-major (all speeds of the first direction first).
    pub values: &'a [f64],
    /// What the colour measures, with its unit.
    pub unit: &'a str,
}

impl BinMapFigure<'_> {
    pub fn save(&self, path: &Path) -> Result<()> {
        save_png(path, (1400, 600), |root| self.draw(root))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let largest = self.values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let step = 360.0 / self.directions.len() as f64;
        let (lo, hi) = (self.speeds[0], self.speeds[self.speeds.len() - 1]);
        let half_speed = match self.speeds {
            [_, second, ..] => (second - lo) / 2.0,
            _ => 0.5,
        };
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("{} (darkest: {largest:.2} {})", self.title, self.unit),
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..360.0, lo - half_speed..hi + half_speed)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("wind direction [deg]")
            .y_desc("wind speed [m/s]")
            .label_style(("sans-serif", 14))
            .draw()?;
        let speeds = self.speeds.len();
        chart.draw_series(self.values.iter().enumerate().map(|(k, &v)| {
            let (wd, ws) = (self.directions[k / speeds], self.speeds[k % speeds]);
            let shade =
                |x: f64| (255.0 * (1.0 - (x / largest.max(f64::MIN_POSITIVE)).min(1.0))) as u8;
            let colour = if v >= 0.0 {
                RGBColor(shade(v), shade(v), 255 - (255 - shade(v)) / 3)
            } else {
                RGBColor(255, shade(-v), shade(-v))
            };
            Rectangle::new(
                [
                    (wd - step / 2.0, ws - half_speed),
                    (wd + step / 2.0, ws + half_speed),
                ],
                colour.filled(),
            )
        }))?;
        Ok(())
    }
}
