//! Farm layouts: turbine ids and positions, loaded from YAML or CSV and validated.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{read_file, Error, Result};
use crate::farm::turbine::Turbine;

/// One turbine position in a layout. x is east and y north, in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Site {
    pub id: String,
    pub x: f64,
    pub y: f64,
}

/// A farm layout as stored in `config/layouts/*.yaml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    #[serde(default)]
    pub name: String,
    /// Turbine type file, relative to the layout file; the V80 when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turbine: Option<PathBuf>,
    pub turbines: Vec<Site>,
}

/// Two turbines closer than this [m] count as one position (PyWake refuses those).
pub const MIN_SEPARATION: f64 = 0.01;

impl Layout {
    /// Builds an unnamed layout with ids `T1`, `T2`, ... from positions.
    pub fn from_positions(name: &str, xy: &[[f64; 2]]) -> Self {
        Layout {
            name: name.to_owned(),
            turbine: None,
            turbines: xy
                .iter()
                .enumerate()
                .map(|(i, p)| Site {
                    id: format!("T{}", i + 1),
                    x: p[0],
                    y: p[1],
                })
                .collect(),
        }
    }

    /// Loads a layout from `.yaml`/`.yml` or `.csv` (`id,x,y` with a header) and validates it.
    pub fn load(path: &Path) -> Result<Self> {
        let text = read_file(path)?;
        let parse_err = |reason: String| Error::Parse {
            path: path.to_owned(),
            reason,
        };
        let layout = match path.extension().and_then(|e| e.to_str()) {
            Some("csv") => {
                let mut reader = csv::ReaderBuilder::new()
                    .trim(csv::Trim::All)
                    .from_reader(text.as_bytes());
                let turbines = reader
                    .deserialize()
                    .collect::<Result<Vec<Site>, _>>()
                    .map_err(|e| parse_err(e.to_string()))?;
                Layout {
                    name: path
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    turbine: None,
                    turbines,
                }
            }
            Some("yaml" | "yml") => {
                serde_norway::from_str(&text).map_err(|e| parse_err(e.to_string()))?
            }
            _ => {
                return Err(parse_err(
                    "unknown layout format: use .yaml, .yml or .csv".into(),
                ))
            }
        };
        layout.validate().map_err(|e| e.within(path.display()))?;
        Ok(layout)
    }

    /// Loads the layout and its turbine type (the file it names, else the V80).
    pub fn load_with_turbine(path: &Path) -> Result<(Self, Turbine)> {
        let layout = Self::load(path)?;
        let turbine = match &layout.turbine {
            Some(rel) => Turbine::load(&path.parent().unwrap_or(Path::new(".")).join(rel))?,
            None => Turbine::v80(),
        };
        Ok((layout, turbine))
    }

    /// Checks ids are unique and non-empty, positions finite and distinct.
    pub fn validate(&self) -> Result<()> {
        validate_positions(&self.positions())?;
        let mut seen = HashSet::new();
        for (i, site) in self.turbines.iter().enumerate() {
            if site.id.is_empty() {
                return Err(Error::invalid(format!("turbines[{i}].id"), "is empty"));
            }
            if !seen.insert(site.id.as_str()) {
                return Err(Error::invalid(
                    format!("turbines[{i}].id"),
                    format!("duplicate id {:?}", site.id),
                ));
            }
        }
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.turbines.len()
    }

    pub fn is_empty(&self) -> bool {
        self.turbines.is_empty()
    }

    pub fn ids(&self) -> Vec<String> {
        self.turbines.iter().map(|t| t.id.clone()).collect()
    }

    /// Each turbine id's position in the layout.
    pub fn index(&self) -> std::collections::BTreeMap<&str, usize> {
        self.turbines
            .iter()
            .enumerate()
            .map(|(i, t)| (t.id.as_str(), i))
            .collect()
    }

    pub fn positions(&self) -> Vec<[f64; 2]> {
        self.turbines.iter().map(|t| [t.x, t.y]).collect()
    }

    /// The sub-layout of the turbines where `keep` is true, in the same order.
    pub fn subset(&self, keep: &[bool]) -> Layout {
        Layout {
            name: self.name.clone(),
            turbine: self.turbine.clone(),
            turbines: self
                .turbines
                .iter()
                .zip(keep)
                .filter(|(_, k)| **k)
                .map(|(t, _)| t.clone())
                .collect(),
        }
    }

    /// Writes the layout as YAML in the `config/layouts` format.
    pub fn to_yaml(&self) -> String {
        serde_norway::to_string(self).expect("layouts serialise")
    }
}

/// Checks a set of positions: non-empty, finite, no two within [`MIN_SEPARATION`].
pub fn validate_positions(xy: &[[f64; 2]]) -> Result<()> {
    if xy.is_empty() {
        return Err(Error::invalid("layout", "has no turbines"));
    }
    for (i, p) in xy.iter().enumerate() {
        for (axis, v) in ["x", "y"].iter().zip(p) {
            if !v.is_finite() {
                return Err(Error::invalid(
                    format!("{axis}[{i}]"),
                    format!("{v} is not finite"),
                ));
            }
        }
    }
    // Sort by x so the distinctness check is near-linear for spread-out farms.
    let mut order: Vec<usize> = (0..xy.len()).collect();
    order.sort_by(|&a, &b| xy[a][0].total_cmp(&xy[b][0]));
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if xy[j][0] - xy[i][0] >= MIN_SEPARATION {
                break;
            }
            if (xy[j][1] - xy[i][1]).abs() < MIN_SEPARATION {
                let (a, b) = (i.min(j), i.max(j));
                return Err(Error::invalid(
                    format!("x[{b}], y[{b}]"),
                    format!("turbines {a} and {b} stand at the same position"),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hornsrev1_loads_with_its_turbine() {
        let (layout, turbine) =
            Layout::load_with_turbine(Path::new("config/layouts/hornsrev1.yaml")).unwrap();
        assert_eq!(layout.len(), 80);
        assert_eq!(layout.turbines[0].id, "WT01");
        assert_eq!(layout.turbines[79].id, "WT80");
        assert_eq!(turbine, Turbine::v80());
    }

    #[test]
    fn csv_layouts_load_and_bad_ones_are_named() {
        let dir = std::env::temp_dir().join(format!("wakesteer-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("farm.csv");
        std::fs::write(&good, "id,x,y\nA1, 0.0, 0.0\nA2,560,0\n").unwrap();
        let (layout, turbine) = Layout::load_with_turbine(&good).unwrap();
        assert_eq!(layout.ids(), ["A1", "A2"]);
        assert_eq!(layout.positions(), vec![[0.0, 0.0], [560.0, 0.0]]);
        assert_eq!(layout.name, "farm");
        assert_eq!(turbine.diameter, 80.0);
        for (text, fragment) in [
            ("id,x,y\nA1,0,zero\n", "farm.csv"),
            ("id,x,y\nA1,0,0\nA1,500,0\n", "duplicate id"),
            ("id,x\nA1,0\n", "farm.csv"),
            ("id,x,y\n", "no turbines"),
        ] {
            std::fs::write(&good, text).unwrap();
            let e = Layout::load(&good).unwrap_err().to_string();
            assert!(e.contains(fragment), "{text:?}: {e}");
        }
        let e = Layout::load(&dir.join("farm.txt")).unwrap_err().to_string();
        assert!(e.contains("farm.txt"), "{e}");
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn duplicates_and_coincident_turbines_are_refused() {
        let mut l = Layout::from_positions("t", &[[0.0, 0.0], [400.0, 0.0]]);
        l.turbines[1].id = "T1".into();
        assert!(l
            .validate()
            .unwrap_err()
            .to_string()
            .contains("duplicate id"));
        let l = Layout::from_positions("t", &[[0.0, 0.0], [400.0, 0.0], [0.0, 0.0]]);
        assert!(l
            .validate()
            .unwrap_err()
            .to_string()
            .contains("same position"));
        assert!(validate_positions(&[]).is_err());
        assert!(validate_positions(&[[f64::NAN, 0.0]])
            .unwrap_err()
            .to_string()
            .contains("x[0]"));
    }
}
