//! Flow cases in PyWake's golden-case JSON schema (docs/wake-model.md §0): parsing with errors that
//! name the case and the field, and writing the same schema back with computed outputs.

use rayon::prelude::*;
use serde_json::{Map, Value};

use crate::error::{Error, Result};
use crate::farm::layout::validate_positions;
use crate::farm::turbine::Turbine;
use crate::limits;
use crate::objective::{FarmModel, WindCondition};
use crate::surrogate::Surrogate;
use crate::wake::{RotorAverage, Variant, WakeModel};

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

    /// One case's outputs.
    pub fn evaluate(&self, case: &Case) -> Result<CaseOutput> {
        match self {
            CaseModel::Wake(turbine) => {
                let model = WakeModel::new(turbine.clone(), case.variant, case.rotor_average);
                let r = model.prepare(&case.xy, case.wind)?.evaluate(&case.yaw)?;
                Ok(CaseOutput {
                    ws_eff: r.ws_eff,
                    power: r.power,
                    ct: r.ct,
                    farm_power: r.farm_power[0],
                })
            }
            CaseModel::Surrogate(s) => {
                let mut power = vec![0.0; case.yaw.len()];
                s.prepare(&case.xy, case.wind)?
                    .turbine_power_batch(&case.yaw, &mut power)?;
                Ok(CaseOutput {
                    ws_eff: vec![f64::NAN; power.len()],
                    ct: vec![f64::NAN; power.len()],
                    farm_power: power.iter().sum(),
                    power,
                })
            }
        }
    }
}

/// The inputs of one case; any outputs already in the file are ignored.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub id: String,
    pub variant: Variant,
    pub rotor_average: RotorAverage,
    pub wind: WindCondition,
    pub xy: Vec<[f64; 2]>,
    /// Yaw misalignment per turbine [deg], PyWake's sign.
    pub yaw: Vec<f64>,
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
        let mut objects = Vec::with_capacity(list.len());
        let mut cases = Vec::with_capacity(list.len());
        let mut ids = std::collections::HashMap::new();
        for (i, value) in list.into_iter().enumerate() {
            let Value::Object(obj) = value else {
                return Err(Error::invalid(format!("case {i}"), "is not a JSON object"));
            };
            let case = parse_case(i, &obj)?;
            if let Some(first) = ids.insert(case.id.clone(), i) {
                return Err(Error::invalid(
                    format!("case {i}"),
                    format!(
                        "id {:?} is used more than once (first by case {first})",
                        case.id
                    ),
                ));
            }
            objects.push(obj);
            cases.push(case);
        }
        Ok(CaseFile { objects, cases })
    }

    /// Every case's outputs, in parallel, in file order.
    pub fn evaluate(&self, model: &CaseModel) -> Result<Vec<CaseOutput>> {
        self.cases.par_iter().map(|c| model.evaluate(c)).collect()
    }

    /// The schema with each case's outputs replaced by `outputs` (same order as `cases`).
    pub fn to_json(&self, outputs: &[CaseOutput], engine: &str) -> String {
        assert_eq!(outputs.len(), self.objects.len(), "one output per case");
        let cases: Vec<Value> = self
            .objects
            .iter()
            .zip(outputs)
            .map(|(obj, out)| {
                let mut obj = obj.clone();
                obj.insert("ws_eff".into(), out.ws_eff.clone().into());
                obj.insert("power".into(), out.power.clone().into());
                obj.insert("ct".into(), out.ct.clone().into());
                obj.insert("farm_power".into(), out.farm_power.into());
                Value::Object(obj)
            })
            .collect();
        let doc = serde_json::json!({
            "format": "pywake-golden-v1",
            "meta": { "engine": engine, "wakesteer": env!("CARGO_PKG_VERSION") },
            "n_cases": cases.len(),
            "cases": cases,
        });
        // One case per line, like the golden files.
        let mut text = String::from("{");
        let Value::Object(top) = doc else {
            unreachable!()
        };
        for (key, value) in &top {
            if key == "cases" {
                continue;
            }
            text += &format!("{}:{},", Value::from(key.as_str()), value);
        }
        text += "\"cases\":[\n";
        let lines: Vec<String> = top["cases"]
            .as_array()
            .expect("cases is an array")
            .iter()
            .map(Value::to_string)
            .collect();
        text += &lines.join(",\n");
        text += "\n]}\n";
        text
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
    let variant = match obj.get("variant") {
        Some(Value::String(s)) => match s.as_str() {
            "bastankhah" => Variant::Bastankhah,
            "niayifar" => Variant::Niayifar,
            other => {
                return Err(ctx(Error::invalid(
                    "variant",
                    format!("unknown variant {other:?} (expected bastankhah or niayifar)"),
                )))
            }
        },
        Some(_) => return Err(ctx(Error::invalid("variant", "must be a string"))),
        None => return Err(ctx(Error::invalid("variant", "missing"))),
    };
    let rotor_average = match obj.get("rotor_average") {
        None | Some(Value::Null) => RotorAverage::Centre,
        Some(Value::String(s)) => match s.as_str() {
            "centre" | "center" => RotorAverage::Centre,
            "gq4x4" => RotorAverage::Gq4x4,
            other => {
                return Err(ctx(Error::invalid(
                    "rotor_average",
                    format!("unknown rotor average {other:?} (expected centre or gq4x4)"),
                )))
            }
        },
        Some(_) => return Err(ctx(Error::invalid("rotor_average", "must be a string"))),
    };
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
        wind,
        xy,
        yaw,
    })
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
const CASE_FIELDS: [&str; 14] = [
    "id",
    "group",
    "variant",
    "rotor_average",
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
fn quote_non_finite(text: &str) -> String {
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
    out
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

    #[test]
    fn nan_inside_strings_is_left_alone() {
        let text = GOOD.replace("\"id\":\"a\"", "\"id\":\"NaN \\\" Infinity\"");
        assert_eq!(
            CaseFile::parse(&text).unwrap().cases[0].id,
            "NaN \" Infinity"
        );
    }
}
