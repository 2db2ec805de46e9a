//! Geometric yaw (Stanley et al., WES 8, 1341, 2023): offsets from the layout alone, no power
//! model. Each turbine looks for its nearest downstream neighbour inside a Jensen-like cone
//! and yaws by a bilinear function of that neighbour's (dx, dy) over a trapezoid
//! (docs/architecture.md, Optimisers). A cheap seed for the other optimisers.

use serde::{Deserialize, Serialize};

use super::{Problem, WAKE_CONE_SLOPE};
use crate::error::Result;
use crate::limits;
use crate::objective::WindFrame;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeometricSettings {
    /// Downstream distance [D] beyond which no yaw is applied.
    pub right_x: f64,
    /// Trapezoid half-width [D] at dx = 0 and at dx = right_x.
    pub top_left_y: f64,
    pub top_right_y: f64,
    /// |yaw| [deg] at dx = 0 on the wake axis (bottom) and at the trapezoid's edge (top);
    /// `None` takes the bound on that side, as the FLORIS wrapper does.
    pub bottom_left_yaw: Option<f64>,
    pub top_left_yaw: Option<f64>,
    /// |yaw| [deg] at dx = right_x.
    pub bottom_right_yaw: f64,
    pub top_right_yaw: f64,
}

impl Default for GeometricSettings {
    fn default() -> Self {
        GeometricSettings {
            right_x: 25.0,
            top_left_y: 1.0,
            top_right_y: 1.0,
            bottom_left_yaw: None,
            top_left_yaw: None,
            bottom_right_yaw: 0.0,
            top_right_yaw: 0.0,
        }
    }
}

impl GeometricSettings {
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("right_x", self.right_x),
            ("top_left_y", self.top_left_y),
            ("top_right_y", self.top_right_y),
            ("bottom_right_yaw", self.bottom_right_yaw),
            ("top_right_yaw", self.top_right_yaw),
        ] {
            limits::NON_NEGATIVE.check(name, v)?;
        }
        for (name, v) in [
            ("bottom_left_yaw", self.bottom_left_yaw),
            ("top_left_yaw", self.top_left_yaw),
        ] {
            if let Some(v) = v {
                limits::YAW.check(name, v)?;
            }
        }
        Ok(())
    }
}

/// The geometric yaw of every turbine [deg], in PyWake's sign: a neighbour on the left
/// looking downstream (dy ≥ -0.01 D) gets its wake pushed right, by positive yaw.
pub fn geometric_yaw(problem: &Problem<'_>, s: &GeometricSettings) -> Vec<f64> {
    let d = problem.rotor_diameter;
    let frame = WindFrame::new(problem.wd);
    let (lo, hi) = problem.bounds;
    let xy = problem.xy;
    (0..xy.len())
        .map(|i| {
            let nearest = (0..xy.len())
                .filter(|&j| j != i)
                .map(|j| frame.offset(xy[i], xy[j]))
                .filter(|&(dx, dy)| dx > 0.0 && dy.abs() < WAKE_CONE_SLOPE * dx + d)
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let Some((dx, dy)) = nearest else { return 0.0 };
            let (dx, dy) = (dx / d, dy / d);
            if dx >= s.right_x {
                return 0.0;
            }
            let f = dx / s.right_x;
            let edge_y = s.top_left_y + (s.top_right_y - s.top_left_y) * f;
            if dy.abs() > edge_y {
                return 0.0;
            }
            let upper = dy >= -0.01;
            let side_bound = if upper { hi.max(0.0) } else { (-lo).max(0.0) };
            let left_bottom = s.bottom_left_yaw.unwrap_or(side_bound);
            let left_top = s.top_left_yaw.unwrap_or(side_bound);
            let bottom = left_bottom + (s.bottom_right_yaw - left_bottom) * f;
            let top = left_top + (s.top_right_yaw - left_top) * f;
            let magnitude = bottom + (top - bottom) * dy.abs() / edge_y;
            (if upper { magnitude } else { -magnitude }).clamp(lo, hi)
        })
        .collect()
}
