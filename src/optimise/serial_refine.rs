//! Serial-Refine (Fleming et al. 2022, as in FLORIS 4): sweep the turbines front to back,
//! trying a few yaws for each with the others held at their current best, then narrow each
//! turbine's range around its best and sweep again (docs/architecture.md, Optimisers).

use serde::{Deserialize, Serialize};

use super::Search;
use crate::error::{Error, Result};
use crate::limits;
use crate::objective::WindFrame;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SerialRefineSettings {
    /// Yaw values tried per turbine in each pass; FLORIS's default is [5, 4].
    pub passes: Vec<usize>,
}

impl Default for SerialRefineSettings {
    fn default() -> Self {
        SerialRefineSettings { passes: vec![5, 4] }
    }
}

impl SerialRefineSettings {
    pub fn validate(&self) -> Result<()> {
        let count = self.passes.len() as u64;
        if !(1..=limits::MAX_PASSES).contains(&count) {
            return Err(Error::invalid(
                "passes",
                format!("{count} passes: give 1 to at most {}", limits::MAX_PASSES),
            ));
        }
        for (p, &ny) in self.passes.iter().enumerate() {
            if ny < 2 {
                return Err(Error::invalid(
                    format!("passes[{p}]"),
                    format!("{ny} points: each pass needs ≥ 2"),
                ));
            }
            limits::check_count(
                format!("passes[{p}]"),
                ny as u64,
                2,
                limits::MAX_PASS_POINTS,
            )?;
        }
        // After the first pass the centre is the previous best: an even count skips it.
        if let Some(p) = self.passes.iter().skip(1).position(|&ny| ny % 2 != 0) {
            return Err(Error::invalid(format!("passes[{}]", p + 1), "must be even"));
        }
        Ok(())
    }
}

pub(super) fn run(
    search: &mut Search<'_>,
    s: &SerialRefineSettings,
    warm_start: Option<&[f64]>,
) -> Result<()> {
    let mut start = search.rest();
    if let Some(seed) = warm_start {
        start.copy_from_slice(seed);
        search.legalise(&mut start);
        search.evaluate(&start, 0)?;
    }
    let (lo, hi) = search.bounds();
    refine(search, &s.passes, start, (hi - lo) / 2.0)?;
    Ok(())
}

/// Runs the passes from `start`, each turbine's first range being start ± `half_width`
/// (clipped to the bounds). Returns the refined configuration and its power.
pub(super) fn refine(
    search: &mut Search<'_>,
    passes: &[usize],
    start: Vec<f64>,
    half_width: f64,
) -> Result<(Vec<f64>, f64)> {
    let (lo, hi) = search.bounds();
    let frame = WindFrame::new(search.problem().wd);
    let xy = search.problem().xy;
    let mut order = search.free().to_vec();
    order.sort_by(|&a, &b| frame.downwind(xy[a]).total_cmp(&frame.downwind(xy[b])));

    let mut current = start;
    search.legalise(&mut current);
    let mut power = {
        let (best, p) = search.best();
        if best == current.as_slice() {
            p
        } else {
            match search.evaluate(&current, 0)?.first() {
                Some(&p) => p,
                None => return Ok((current, f64::NEG_INFINITY)),
            }
        }
    };
    let mut lb: Vec<f64> = current.iter().map(|y| (y - half_width).max(lo)).collect();
    let mut ub: Vec<f64> = current.iter().map(|y| (y + half_width).min(hi)).collect();
    let mut rows = Vec::new();
    for (p, &ny) in passes.iter().enumerate() {
        for &i in &order {
            if search.exhausted() {
                return Ok((current, power));
            }
            let (grid, step) = if p == 0 {
                (
                    linspace(lb[i], ub[i], ny),
                    (ub[i] - lb[i]) / (ny - 1) as f64,
                )
            } else {
                let mut g = linspace(lb[i], ub[i], ny + 1);
                g.remove(ny / 2);
                (g, (ub[i] - lb[i]) / ny as f64)
            };
            // FLORIS's memo: never re-evaluate the current best.
            let grid: Vec<f64> = grid
                .into_iter()
                .filter(|y| (y - current[i]).abs() > 0.01)
                .collect();
            rows.clear();
            for &y in &grid {
                let at = rows.len() + i;
                rows.extend_from_slice(&current);
                rows[at] = y;
            }
            let powers = search.evaluate(&rows, p + 1)?;
            if let Some((k, &best)) = powers
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)))
            {
                if best > power {
                    power = best;
                    current[i] = grid[k];
                }
            }
            lb[i] = (current[i] - 0.5 * step).max(lo);
            ub[i] = (current[i] + 0.5 * step).min(hi);
        }
        search.mark_step();
    }
    Ok((current, power))
}

/// `numpy.linspace(a, b, n)` with both ends.
fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            if k + 1 == n {
                b
            } else {
                a + (b - a) * k as f64 / (n - 1) as f64
            }
        })
        .collect()
}
