//! Flow cases in PyWake's golden-case JSON schema (docs/wake-model.md §0): parsing with errors that
//! name the case and the field, and writing the same schema back with computed outputs.

use std::collections::HashMap;
use std::hash::Hash;
use std::io::Write;
use std::path::Path;

use rayon::prelude::*;
use serde_json::{Map, Value};

use crate::error::{Error, Result};
use crate::farm::layout::validate_positions;
use crate::farm::turbine::Turbine;
use crate::limits;
use crate::objective::{FarmModel, WindCondition};
use crate::surrogate::Surrogate;
use crate::wake::{FlowBatch, RotorAverage, Turbulence, Variant, WakeModel};

/// What computes a case file's outputs.
pub enum CaseModel<'a> {
    /// The wake simulator with this turbine, each case's variant and rotor average.
    Wake(Turbine),
    /// The surrogate: power only (ws_eff and ct come out NaN, written as null), and the
    /// variant is the model's whatever the case says.
    Surrogate(&'a Surrogate),
}

impl CaseModel<'_> {
    /// The `engine` the output file names.
    pub fn engine(&self) -> &'static str {
        match self {
            CaseModel::Wake(_) => "wakesteer wake",
            CaseModel::Surrogate(_) => "wakesteer surrogate",
        }
    }

    /// Whether cases that differ only in free-stream speed share one preparation: the wake
    /// simulator's depends on direction and TI alone; the surrogate's on the whole wind.
    pub(crate) fn shares_speeds(&self) -> bool {
        matches!(self, CaseModel::Wake(_))
    }

    /// The outputs of one group's cases: one preparation, then the batch path.
    pub(crate) fn evaluate_group(&self, group: &Group) -> Result<FlowBatch> {
        let Group {
            choice,
            xy,
            wind,
            speeds,
            yaw,
        } = group;
        match self {
            CaseModel::Wake(turbine) => {
                WakeModel::new(turbine.clone(), choice.variant, choice.rotor_average)
                    .with_turbulence(choice.turbulence)?
                    .prepare(xy, *wind)?
                    .evaluate_speeds(speeds, yaw)
            }
            CaseModel::Surrogate(s) => {
                let mut power = vec![0.0; yaw.len()];
                s.prepare(xy, *wind)?.turbine_power_batch(yaw, &mut power)?;
                Ok(FlowBatch {
                    n_turbines: xy.len(),
                    ws_eff: vec![f64::NAN; yaw.len()],
                    ct: vec![f64::NAN; yaw.len()],
                    farm_power: power.chunks(xy.len()).map(|p| p.iter().sum()).collect(),
                    power,
                })
            }
        }
    }
}

impl CaseModel<'_> {
    /// Cases `range` split by `key` (equal keys share a preparation), each group made by
    /// `group` from its members and evaluated on the batch path, the groups in parallel.
    pub(crate) fn evaluate_grouped<'g, K: Hash + Eq>(
        &self,
        range: std::ops::Range<usize>,
        key: impl Fn(usize) -> K,
        group: impl Fn(&[usize]) -> Group<'g> + Sync,
    ) -> Result<Grouped> {
        let mut groups: HashMap<K, Vec<usize>> = HashMap::new();
        for i in range.clone() {
            groups.entry(key(i)).or_default().push(i);
        }
        let groups: Vec<Vec<usize>> = groups.into_values().collect();
        let batches = groups
            .par_iter()
            .map(|members| self.evaluate_group(&group(members)))
            .collect::<Result<Vec<_>>>()?;
        let mut at = vec![(0, 0); range.len()];
        for (g, members) in groups.iter().enumerate() {
            for (k, &i) in members.iter().enumerate() {
                at[i - range.start] = (g, k);
            }
        }
        Ok(Grouped { batches, at })
    }
}

/// What [`CaseModel::evaluate_grouped`] returns.
pub(crate) struct Grouped {
    pub batches: Vec<FlowBatch>,
    /// In range order, where each case's result is: (batch, row within it).
    pub at: Vec<(usize, usize)>,
}

/// The bits of `wind` that decide whether cases share a preparation: the speed only where
/// the model cannot share one across speeds.
pub(crate) fn wind_key(wind: &WindCondition, shares_speeds: bool) -> [u64; 3] {
    [
        if shares_speeds { 0 } else { wind.ws.to_bits() },
        wind.wd.to_bits(),
        wind.ti.to_bits(),
    ]
}

/// Cases that share a layout, a model and (but for the speed, where
/// [`CaseModel::shares_speeds`]) a wind, so one preparation serves them all.
pub(crate) struct Group<'a> {
    pub choice: ModelChoice,
    pub xy: &'a [[f64; 2]],
    /// The wind prepared for; each case blows at its own entry of `speeds`.
    pub wind: WindCondition,
    pub speeds: Vec<f64>,
    /// Yaw, a row of the layout's turbines per case (B×N).
    pub yaw: Vec<f64>,
}

/// The inputs of one case; any outputs already in the file are ignored.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub id: String,
    pub variant: Variant,
    pub rotor_average: RotorAverage,
    pub turbulence: Turbulence,
    pub wind: WindCondition,
    pub xy: Vec<[f64; 2]>,
    /// Yaw misalignment per turbine [deg], PyWake's sign.
    pub yaw: Vec<f64>,
}

impl Case {
    pub fn choice(&self) -> ModelChoice {
        ModelChoice {
            variant: self.variant,
            rotor_average: self.rotor_average,
            turbulence: self.turbulence,
        }
    }
}

/// The wake model a case asks for of the simulator (the surrogate is its own).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ModelChoice {
    pub variant: Variant,
    pub rotor_average: RotorAverage,
    pub turbulence: Turbulence,
}

/// The outputs written for one case.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseOutput {
    pub ws_eff: Vec<f64>,
    pub power: Vec<f64>,
    pub ct: Vec<f64>,
    pub farm_power: f64,
}

/// A parsed case file: the cases plus each one's original JSON object, so that keys this
/// program does not use (`group`, ...) survive the round trip.
#[derive(Debug, Clone)]
pub struct CaseFile {
    objects: Vec<Map<String, Value>>,
    pub cases: Vec<Case>,
}

impl CaseFile {
    /// Parses the schema's top-level object (or a bare array of cases). Python writes
    /// non-finite floats as bare `NaN`/`Infinity`; those are read so the error can name them.
    pub fn parse(text: &str) -> Result<Self> {
        let doc: Value = serde_json::from_str(&quote_non_finite(text))
            .map_err(|e| Error::invalid("JSON", format!("malformed: {e}")))?;
        let list = match doc {
            Value::Array(list) => list,
            Value::Object(mut top) => {
                if let Some(format) = top.get("format").filter(|f| *f != FORMAT) {
                    return Err(Error::invalid(
                        "format",
                        format!("{format} is not {FORMAT:?}"),
                    ));
                }
                match top.remove("cases") {
                    Some(Value::Array(list)) => list,
                    Some(_) => return Err(Error::invalid("cases", "must be an array")),
                    None => {
                        return Err(Error::invalid(
                            "cases",
                            "missing: expected a \"cases\" array",
                        ))
                    }
                }
            }
            _ => return Err(Error::invalid("JSON", "expected an object with \"cases\"")),
        };
        if list.is_empty() {
            return Err(Error::invalid("cases", "the file holds no case"));
        }
        let objects = list
            .into_iter()
            .enumerate()
            .map(|(i, value)| match value {
                Value::Object(obj) => Ok(obj),
                _ => Err(Error::invalid(format!("case {i}"), "is not a JSON object")),
            })
            .collect::<Result<Vec<_>>>()?;
        // In parallel, then in file order, so that the first bad case is the one named.
        let parsed: Vec<Result<Case>> = objects
            .par_iter()
            .enumerate()
            .map(|(i, obj)| parse_case(i, obj))
            .collect();
        let cases = parsed.into_iter().collect::<Result<Vec<_>>>()?;
        let mut ids = HashMap::new();
        for (i, case) in cases.iter().enumerate() {
            if let Some(first) = ids.insert(case.id.clone(), i) {
                return Err(Error::invalid(
                    format!("case {i}"),
                    format!(
                        "id {:?} is used more than once (first by case {first})",
                        case.id
                    ),
                ));
            }
        }
        Ok(CaseFile { objects, cases })
    }

    /// Every case's outputs, in file order.
    pub fn evaluate(&self, model: &CaseModel) -> Result<Vec<CaseOutput>> {
        self.evaluate_range(model, 0..self.cases.len())
    }

    /// The outputs of cases `range`: cases that share a layout, a model and a wind are
    /// prepared once and evaluated as one batch; groups run in parallel.
    fn evaluate_range(
        &self,
        model: &CaseModel,
        range: std::ops::Range<usize>,
    ) -> Result<Vec<CaseOutput>> {
        let Grouped { batches, at } = model.evaluate_grouped(
            range,
            |i| GroupKey::of(&self.cases[i], model.shares_speeds()),
            |members| {
                let first = &self.cases[members[0]];
                Group {
                    choice: first.choice(),
                    xy: &first.xy,
                    wind: first.wind,
                    speeds: members.iter().map(|&i| self.cases[i].wind.ws).collect(),
                    yaw: members
                        .iter()
                        .flat_map(|&i| self.cases[i].yaw.iter().copied())
                        .collect(),
                }
            },
        )?;
        Ok(at
            .into_iter()
            .map(|(g, k)| {
                let batch = &batches[g];
                let n = batch.n_turbines;
                CaseOutput {
                    ws_eff: batch.ws_eff[k * n..(k + 1) * n].to_vec(),
                    power: batch.power[k * n..(k + 1) * n].to_vec(),
                    ct: batch.ct[k * n..(k + 1) * n].to_vec(),
                    farm_power: batch.farm_power[k],
                }
            })
            .collect())
    }

    /// Evaluates every case and writes the schema with its outputs to `out`, a chunk of
    /// cases at a time (one case a line, like the golden files), so that a large file's
    /// outputs are never all held at once. `dest` names `out` in errors.
    pub fn write(&self, model: &CaseModel, out: &mut dyn Write, dest: &Path) -> Result<()> {
        let io = |e| Error::io(dest)(e);
        let meta = serde_json::json!({
            "engine": model.engine(),
            "wakesteer": env!("CARGO_PKG_VERSION"),
        });
        writeln!(
            out,
            "{{\"format\":{},\"meta\":{meta},\"n_cases\":{},\"cases\":[",
            Value::from(FORMAT),
            self.cases.len()
        )
        .map_err(io)?;
        for start in (0..self.cases.len()).step_by(WRITE_CHUNK) {
            let range = start..(start + WRITE_CHUNK).min(self.cases.len());
            let outputs = self.evaluate_range(model, range.clone())?;
            let lines: Vec<String> = self.objects[range.clone()]
                .par_iter()
                .zip(outputs)
                .map(|(obj, out)| {
                    let mut obj = obj.clone();
                    obj.insert("ws_eff".into(), out.ws_eff.into());
                    obj.insert("power".into(), out.power.into());
                    obj.insert("ct".into(), out.ct.into());
                    obj.insert("farm_power".into(), out.farm_power.into());
                    Value::Object(obj).to_string()
                })
                .collect();
            for (k, line) in lines.iter().enumerate() {
                let sep = if range.start + k == 0 { "" } else { ",\n" };
                write!(out, "{sep}{line}").map_err(io)?;
            }
        }
        out.write_all(b"\n]}\n").map_err(io)
    }
}

/// Cases evaluated and written together by [`CaseFile::write`].
const WRITE_CHUNK: usize = 4096;

/// What cases must share to share a preparation: model, layout and wind (but for the speed
/// where the model allows), compared bit for bit.
#[derive(PartialEq, Eq, Hash)]
struct GroupKey {
    choice: ModelChoice,
    wind: [u64; 3],
    xy: Vec<[u64; 2]>,
}

impl GroupKey {
    fn of(case: &Case, shares_speeds: bool) -> Self {
        GroupKey {
            choice: case.choice(),
            wind: wind_key(&case.wind, shares_speeds),
            xy: case.xy.iter().map(|p| p.map(f64::to_bits)).collect(),
        }
    }
}

fn parse_case(index: usize, obj: &Map<String, Value>) -> Result<Case> {
    let id = match obj.get("id") {
        Some(Value::String(s)) if !s.is_empty() => s.clone(),
        _ => {
            return Err(Error::invalid(
                format!("case {index}"),
                "needs an id, a non-empty string",
            ))
        }
    };
    let ctx = |e: Error| e.within(format!("case {id:?}"));
    // A field this program does not know may ask for a model feature it lacks: refuse it
    // rather than compute the case without it.
    if let Some(key) = obj.keys().find(|k| !CASE_FIELDS.contains(&k.as_str())) {
        return Err(ctx(Error::invalid(
            key.as_str(),
            format!("unknown field (known: {})", CASE_FIELDS.join(", ")),
        )));
    }
    let variant = one_of(
        obj,
        "variant",
        &[
            ("bastankhah", Variant::Bastankhah),
            ("niayifar", Variant::Niayifar),
            ("iea37", Variant::Iea37),
        ],
        "bastankhah, niayifar or iea37",
        None,
    )
    .map_err(ctx)?;
    let rotor_average = one_of(
        obj,
        "rotor_average",
        &[
            ("centre", RotorAverage::Centre),
            ("center", RotorAverage::Centre),
            ("gq4x4", RotorAverage::Gq4x4),
        ],
        "centre or gq4x4",
        Some(RotorAverage::Centre),
    )
    .map_err(ctx)?;
    let turbulence = one_of(
        obj,
        "turbulence",
        &[
            ("none", Turbulence::None),
            ("crespo_hernandez", Turbulence::CrespoHernandez),
        ],
        "none or crespo_hernandez",
        Some(Turbulence::None),
    )
    .map_err(ctx)?;
    turbulence.check_variant(variant).map_err(ctx)?;
    let wind = WindCondition::new(
        number(obj, "ws").map_err(ctx)?,
        number(obj, "wd").map_err(ctx)?,
        number(obj, "ti").map_err(ctx)?,
    );
    wind.validate().map_err(ctx)?;
    let x = numbers(obj, "x").map_err(ctx)?;
    let y = numbers(obj, "y").map_err(ctx)?;
    let yaw = numbers(obj, "yaw").map_err(ctx)?;
    if x.is_empty() {
        return Err(ctx(Error::invalid(
            "x",
            "empty layout: the case has no turbines",
        )));
    }
    for (name, v) in [("y", &y), ("yaw", &yaw)] {
        if v.len() != x.len() {
            return Err(ctx(Error::invalid(
                name,
                format!("has {} values but x has {}", v.len(), x.len()),
            )));
        }
    }
    for (i, v) in yaw.iter().enumerate() {
        limits::YAW.check(format!("yaw[{i}]"), *v).map_err(ctx)?;
    }
    let xy: Vec<[f64; 2]> = x.iter().zip(&y).map(|(a, b)| [*a, *b]).collect();
    validate_positions(&xy).map_err(ctx)?;
    Ok(Case {
        id,
        variant,
        rotor_average,
        turbulence,
        wind,
        xy,
        yaw,
    })
}

/// String field `key`, one of `options` (`expected` lists them for the error); `absent` where
/// it is missing or null, which `None` refuses.
fn one_of<T: Copy>(
    obj: &Map<String, Value>,
    key: &str,
    options: &[(&str, T)],
    expected: &str,
    absent: Option<T>,
) -> Result<T> {
    match obj.get(key) {
        None | Some(Value::Null) => absent.ok_or_else(|| Error::invalid(key, "missing")),
        Some(Value::String(s)) => options
            .iter()
            .find(|(name, _)| name == s)
            .map(|&(_, value)| value)
            .ok_or_else(|| {
                let what = key.replace('_', " ");
                Error::invalid(key, format!("unknown {what} {s:?} (expected {expected})"))
            }),
        Some(_) => Err(Error::invalid(key, "must be a string")),
    }
}

fn as_number(value: &Value) -> Option<f64> {
    match value {
        Value::Number(n) => n.as_f64(),
        Value::String(s) if s == NAN_MARK => Some(f64::NAN),
        Value::String(s) if s == INF_MARK => Some(f64::INFINITY),
        Value::String(s) if s == NEG_INF_MARK => Some(f64::NEG_INFINITY),
        _ => None,
    }
}

fn number(obj: &Map<String, Value>, key: &str) -> Result<f64> {
    let value = obj.get(key).ok_or_else(|| Error::invalid(key, "missing"))?;
    let v = as_number(value).ok_or_else(|| Error::invalid(key, "must be a number"))?;
    if !v.is_finite() {
        return Err(Error::invalid(key, format!("{v} is not a finite number")));
    }
    Ok(v)
}

fn numbers(obj: &Map<String, Value>, key: &str) -> Result<Vec<f64>> {
    let Some(Value::Array(list)) = obj.get(key) else {
        return Err(Error::invalid(key, "missing or not an array of numbers"));
    };
    list.iter()
        .enumerate()
        .map(|(i, v)| match as_number(v) {
            Some(x) if x.is_finite() => Ok(x),
            Some(x) => Err(Error::invalid(
                format!("{key}[{i}]"),
                format!("{x} is not finite"),
            )),
            None => Err(Error::invalid(format!("{key}[{i}]"), "must be a number")),
        })
        .collect()
}

/// The schema's `format`; a file may leave it out.
const FORMAT: &str = "pywake-golden-v1";

/// A case's fields: the inputs, `group`, and the outputs (ignored on input).
const CASE_FIELDS: [&str; 15] = [
    "id",
    "group",
    "variant",
    "rotor_average",
    "turbulence",
    "ws",
    "wd",
    "ti",
    "x",
    "y",
    "yaw",
    "ws_eff",
    "power",
    "ct",
    "farm_power",
];

const NAN_MARK: &str = "\u{0}NaN";
const INF_MARK: &str = "\u{0}Infinity";
const NEG_INF_MARK: &str = "\u{0}-Infinity";

/// Rewrites bare `NaN`, `Infinity` and `-Infinity` tokens (outside strings) as marked strings.
fn quote_non_finite(text: &str) -> std::borrow::Cow<'_, str> {
    // Most files hold neither token anywhere: skip the character-by-character pass.
    if !text.contains("NaN") && !text.contains("Infinity") {
        return text.into();
    }
    let mut out = String::with_capacity(text.len());
    let mut in_string = false;
    let mut escaped = false;
    let mut rest = text;
    while let Some(ch) = rest.chars().next() {
        if in_string {
            in_string = ch != '"' || escaped;
            escaped = ch == '\\' && !escaped;
        } else if ch == '"' {
            in_string = true;
        } else {
            let token = [
                ("-Infinity", NEG_INF_MARK),
                ("Infinity", INF_MARK),
                ("NaN", NAN_MARK),
            ]
            .into_iter()
            .find(|(tok, _)| rest.starts_with(tok));
            if let Some((tok, mark)) = token {
                out.push_str(&Value::from(mark).to_string());
                rest = &rest[tok.len()..];
                continue;
            }
        }
        out.push(ch);
        rest = &rest[ch.len_utf8()..];
    }
    out.into()
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"{"cases":[{"id":"a","variant":"niayifar","ws":8,"wd":270,"ti":0.06,
        "x":[0,560],"y":[0,0],"yaw":[10,0]}]}"#;

    fn err(text: &str) -> String {
        CaseFile::parse(text).unwrap_err().to_string()
    }

    #[test]
    fn parses_and_defaults_to_rotor_centre() {
        let f = CaseFile::parse(GOOD).unwrap();
        assert_eq!(f.cases[0].rotor_average, RotorAverage::Centre);
        assert_eq!(f.cases[0].xy, vec![[0.0, 0.0], [560.0, 0.0]]);
    }

    #[test]
    fn bad_inputs_name_case_and_field() {
        let e = err(&GOOD.replace("\"ws\":8", "\"ws\":0"));
        assert!(e.contains("case \"a\"") && e.contains("ws"), "{e}");
        let e = err(&GOOD.replace("[10,0]", "[10,NaN]"));
        assert!(e.contains("case \"a\"") && e.contains("yaw[1]"), "{e}");
        let e = err(&GOOD.replace("\"wd\":270", "\"wd\":-Infinity"));
        assert!(e.contains("wd") && e.contains("not a finite"), "{e}");
        let e = err(&GOOD.replace("0.06", "1.5"));
        assert!(e.contains("ti"), "{e}");
        let e = err(&GOOD.replace("\"y\":[0,0]", "\"y\":[0]"));
        assert!(
            e.contains("y") && e.contains("has 1 values but x has 2"),
            "{e}"
        );
        let e = err(&GOOD.replace("[0,560]", "[0,0]"));
        assert!(e.contains("same position"), "{e}");
        let e = err(&GOOD.replace("niayifar", "jensen"));
        assert!(e.contains("unknown variant \"jensen\""), "{e}");
        let e = err(&GOOD
            .replace("[0,560]", "[]")
            .replace("[0,0]", "[]")
            .replace("[10,0]", "[]"));
        assert!(e.contains("empty layout"), "{e}");
        assert!(err("{\"cases\": [").contains("malformed"));
    }

    /// Cases over two layouts and two winds, speeds and yaws varying, interleaved: more
    /// than a write chunk, so that groups span chunks.
    fn mixed(count: usize) -> String {
        let cases: Vec<String> = (0..count)
            .map(|k| {
                let (x2, wd) = if k % 3 == 0 { (400, 268) } else { (560, 270) };
                format!(
                    r#"{{"id":"c{k}","group":{k},"variant":"niayifar","ws":{},"wd":{wd},"ti":0.06,"rotor_average":"{}","x":[0,{x2},1100],"y":[0,20,0],"yaw":[{},{},0]}}"#,
                    4 + k % 9,
                    if k % 2 == 0 { "gq4x4" } else { "centre" },
                    (k % 41) as f64 - 20.0,
                    (k % 7) as f64
                )
            })
            .collect();
        format!(r#"{{"cases":[{}]}}"#, cases.join(","))
    }

    #[test]
    fn grouped_and_streamed_outputs_equal_each_case_prepared_alone() {
        let file = CaseFile::parse(&mixed(WRITE_CHUNK + 700)).unwrap();
        let model = CaseModel::Wake(Turbine::v80());
        let mut out = Vec::new();
        file.write(&model, &mut out, Path::new("memory")).unwrap();
        let doc: Value = serde_json::from_slice(&out).unwrap();
        assert_eq!(doc["n_cases"], WRITE_CHUNK + 700);
        let written = doc["cases"].as_array().unwrap();
        assert_eq!(written.len(), file.cases.len());
        for (k, (case, w)) in file.cases.iter().zip(written).enumerate() {
            let alone = WakeModel::new(Turbine::v80(), case.variant, case.rotor_average)
                .prepare(&case.xy, case.wind)
                .unwrap()
                .evaluate(&case.yaw)
                .unwrap();
            assert_eq!(w["id"], format!("c{k}"));
            assert_eq!(w["group"], k, "unused keys survive");
            let power: Vec<f64> = serde_json::from_value(w["power"].clone()).unwrap();
            let ws_eff: Vec<f64> = serde_json::from_value(w["ws_eff"].clone()).unwrap();
            assert_eq!(power, alone.power, "case {k}");
            assert_eq!(ws_eff, alone.ws_eff, "case {k}");
            assert_eq!(w["farm_power"].as_f64(), Some(alone.farm_power[0]));
        }
    }

    #[test]
    fn nan_inside_strings_is_left_alone() {
        let text = GOOD.replace("\"id\":\"a\"", "\"id\":\"NaN \\\" Infinity\"");
        assert_eq!(
            CaseFile::parse(&text).unwrap().cases[0].id,
            "NaN \" Infinity"
        );
    }
}
