//! Flow cases as a CSV table on one layout, like PyWake's time-series mode: a row per case
//! with its wind and every turbine's yaw, evaluated a chunk at a time and written back a row
//! per case. Without per-case positions and per-turbine outputs to carry, it is the cheap way
//! to evaluate many configurations of one farm.

use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::farm::layout::Layout;
use crate::io::cases::{wind_key, CaseModel, Group, Grouped, ModelChoice};
use crate::limits;
use crate::objective::WindCondition;

/// The columns besides the turbines' yaw, in the order they are written back.
const WIND_COLUMNS: [&str; 3] = ["ws", "wd", "ti"];

/// A parsed case table: each row's wind and yaw, in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSeries {
    turbine_ids: Vec<String>,
    xy: Vec<[f64; 2]>,
    /// Each row's `id` column, when the file has one.
    ids: Option<Vec<String>>,
    winds: Vec<WindCondition>,
    /// Yaw per row, in the layout's turbine order (rows × turbines) [deg], PyWake's sign.
    yaw: Vec<f64>,
}

/// Where each input sits in a row.
struct Columns {
    id: Option<usize>,
    wind: [usize; 3],
    /// The column of each turbine, in the layout's order.
    yaw: Vec<usize>,
}

impl Columns {
    /// Reads the header: `ws`, `wd`, `ti` and one column per turbine id, each once, and an
    /// optional `id`; anything else is refused, as it would be silently ignored otherwise.
    fn of(header: &csv::StringRecord, turbine_ids: &[String]) -> Result<Self> {
        let mut at = HashMap::new();
        for (i, name) in header.iter().enumerate() {
            if at.insert(name, i).is_some() {
                return Err(Error::invalid(
                    "header",
                    format!("column {name:?} appears twice"),
                ));
            }
        }
        if let Some(name) = header.iter().find(|h| {
            *h != "id" && !WIND_COLUMNS.contains(h) && !turbine_ids.iter().any(|t| t == h)
        }) {
            return Err(Error::invalid(
                "header",
                format!("column {name:?} is neither id, ws, wd, ti nor a turbine id of the layout"),
            ));
        }
        let find = |name: &str| {
            at.get(name)
                .copied()
                .ok_or_else(|| Error::invalid("header", format!("missing the column {name:?}")))
        };
        Ok(Columns {
            id: at.get("id").copied(),
            wind: [find("ws")?, find("wd")?, find("ti")?],
            yaw: turbine_ids.iter().map(|t| find(t)).collect::<Result<_>>()?,
        })
    }
}

impl CaseSeries {
    /// Parses a case table on `layout`. Errors name the line (counting the header) and the
    /// column; the first bad row in the file is the one named.
    pub fn parse(text: &[u8], layout: &Layout) -> Result<Self> {
        let turbine_ids = layout.ids();
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::Headers)
            .flexible(true)
            .from_reader(text);
        let header = reader
            .headers()
            .map_err(|e| Error::invalid("header", e.to_string()))?
            .clone();
        let columns = Columns::of(&header, &turbine_ids)?;
        let body = &text[reader.position().byte() as usize..];
        let empty = CaseSeries {
            xy: layout.positions(),
            turbine_ids,
            ids: columns.id.map(|_| Vec::new()),
            winds: Vec::new(),
            yaw: Vec::new(),
        };
        let read = |piece: &[u8]| {
            let mut rows = empty.clone();
            rows.read(piece, &header, &columns).map(|()| rows)
        };
        // Pieces cut at line ends are read in parallel, unless a quoted field (which may
        // hold a line break) could straddle a cut.
        let pieces = cut_at_lines(body, 4 * rayon::current_num_threads());
        let parsed: Vec<_> = pieces
            .par_iter()
            .map(|piece| (!piece.contains(&b'"')).then(|| read(piece)))
            .collect::<Option<_>>()
            .unwrap_or_else(|| vec![read(body)]);
        let mut series = empty.clone();
        for (k, piece) in parsed.into_iter().enumerate() {
            let piece = piece.map_err(|(line, e)| {
                let before: usize = pieces[..k]
                    .iter()
                    .map(|p| p.iter().filter(|&&b| b == b'\n').count())
                    .sum();
                let line = reader.position().line() + before as u64 + line - 1;
                e.within(format!("line {line}"))
            })?;
            series.winds.extend(piece.winds);
            series.yaw.extend(piece.yaw);
            if let (Some(ids), Some(more)) = (&mut series.ids, piece.ids) {
                ids.extend(more);
            }
        }
        if series.is_empty() {
            return Err(Error::invalid("cases", "the table holds no row"));
        }
        Ok(series)
    }

    /// How many cases the table holds.
    pub fn len(&self) -> usize {
        self.winds.len()
    }

    pub fn is_empty(&self) -> bool {
        self.winds.is_empty()
    }

    /// Evaluates every row with `model` (the simulator as `choice` says) and writes a CSV to `out`: the row's id (when the
    /// table has them), wind and `farm_power` [W], and with `per_turbine` each turbine's
    /// `power_<id>` [W], `ws_eff_<id>` [m/s] and `ct_<id>`. Rows go a chunk at a time: those
    /// of a chunk that share a wind (but for the speed, where the model allows) are prepared
    /// once and evaluated as one batch, groups in parallel, and the chunk is formatted in
    /// parallel. `dest` names `out` in errors.
    pub fn write(
        &self,
        model: &CaseModel,
        choice: ModelChoice,
        per_turbine: bool,
        out: &mut dyn Write,
        dest: &Path,
    ) -> Result<()> {
        let io = |e| Error::io(dest)(e);
        let n = self.turbine_ids.len();
        let mut header: Vec<String> = self.ids.iter().map(|_| "id".to_owned()).collect();
        header.extend(WIND_COLUMNS.map(String::from));
        header.push("farm_power".into());
        if per_turbine {
            for name in ["power", "ws_eff", "ct"] {
                header.extend(self.turbine_ids.iter().map(|t| format!("{name}_{t}")));
            }
        }
        writeln!(out, "{}", header.join(",")).map_err(io)?;
        for start in (0..self.len()).step_by(CHUNK) {
            let range = start..(start + CHUNK).min(self.len());
            let Grouped { batches, at } = model.evaluate_grouped(
                range,
                |i| wind_key(&self.winds[i], model.shares_speeds()),
                |members| Group {
                    choice,
                    xy: &self.xy,
                    wind: self.winds[members[0]],
                    speeds: members.iter().map(|&i| self.winds[i].ws).collect(),
                    yaw: members
                        .iter()
                        .flat_map(|&i| self.yaw[i * n..(i + 1) * n].iter().copied())
                        .collect(),
                },
            )?;
            // Formatted in blocks of rows, so that each block is one large write.
            let blocks: Vec<String> = at
                .par_chunks(WRITE_BLOCK)
                .enumerate()
                .map(|(b, block)| {
                    let mut text = String::with_capacity(block.len() * 20 * (3 * n + 4));
                    let mut number = zmij::Buffer::new();
                    for (offset, &(g, k)) in block.iter().enumerate() {
                        let i = start + b * WRITE_BLOCK + offset;
                        let batch = &batches[g];
                        if let Some(ids) = &self.ids {
                            text.push_str(&csv_field(&ids[i]));
                            text.push(',');
                        }
                        let w = &self.winds[i];
                        let turbines = k * n..if per_turbine { (k + 1) * n } else { k * n };
                        let values = [w.ws, w.wd, w.ti, batch.farm_power[k]]
                            .into_iter()
                            .chain(batch.power[turbines.clone()].iter().copied())
                            .chain(batch.ws_eff[turbines.clone()].iter().copied())
                            .chain(batch.ct[turbines].iter().copied());
                        for (j, v) in values.enumerate() {
                            if j > 0 {
                                text.push(',');
                            }
                            text.push_str(number.format(v));
                        }
                        text.push('\n');
                    }
                    text
                })
                .collect();
            for block in &blocks {
                out.write_all(block.as_bytes()).map_err(io)?;
            }
        }
        Ok(())
    }
}

/// Rows evaluated and written together by [`CaseSeries::write`].
const CHUNK: usize = 4096;

/// Rows formatted into one buffer, and written at once, by [`CaseSeries::write`].
const WRITE_BLOCK: usize = 256;

/// `text` cut at line ends into about `count` pieces.
fn cut_at_lines(text: &[u8], count: usize) -> Vec<&[u8]> {
    let size = text.len().div_ceil(count.max(1)).max(1);
    let mut pieces = Vec::new();
    let mut rest = text;
    while !rest.is_empty() {
        let from = size.min(rest.len());
        let cut = rest[from..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(rest.len(), |k| from + k + 1);
        let (piece, tail) = rest.split_at(cut);
        pieces.push(piece);
        rest = tail;
    }
    pieces
}

impl CaseSeries {
    /// Appends the rows of `text`, a stretch of whole lines of the table; a bad row stops
    /// it with the error and its line within `text` (from 1).
    fn read(
        &mut self,
        text: &[u8],
        header: &csv::StringRecord,
        columns: &Columns,
    ) -> std::result::Result<(), (u64, Error)> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(text);
        let mut record = csv::ByteRecord::new();
        loop {
            let more = reader.read_byte_record(&mut record);
            let line = record.position().map_or(1, |p| p.line());
            match more {
                Ok(false) => return Ok(()),
                Ok(true) => self.push(&record, header, columns).map_err(|e| (line, e))?,
                Err(e) => return Err((line, Error::invalid("row", e.to_string()))),
            }
        }
    }
}

impl CaseSeries {
    /// Appends one row's id, wind and yaw (in the layout's order), validated; on an error
    /// the series is left as it was.
    fn push(
        &mut self,
        record: &csv::ByteRecord,
        header: &csv::StringRecord,
        columns: &Columns,
    ) -> Result<()> {
        let field = |c: usize| -> Result<&str> {
            let bytes = record.get(c).unwrap_or_default();
            std::str::from_utf8(bytes)
                .map(str::trim)
                .map_err(|_| Error::invalid(&header[c], "is not UTF-8 text"))
        };
        let number = |c: usize| -> Result<f64> {
            let text = field(c)?;
            let v: f64 = text
                .parse()
                .map_err(|_| Error::invalid(&header[c], format!("{text:?} is not a number")))?;
            if !v.is_finite() {
                return Err(Error::invalid(&header[c], format!("{v} is not finite")));
            }
            Ok(v)
        };
        if record.len() != header.len() {
            return Err(Error::invalid(
                "row",
                format!("has {} fields, the header {}", record.len(), header.len()),
            ));
        }
        let [ws, wd, ti] = columns.wind;
        let wind = WindCondition::new(number(ws)?, number(wd)?, number(ti)?);
        wind.validate()?;
        let kept = self.yaw.len();
        for &c in &columns.yaw {
            let v = number(c).and_then(|v| limits::YAW.check(&header[c], v).map(|()| v));
            match v {
                Ok(v) => self.yaw.push(v),
                Err(e) => {
                    self.yaw.truncate(kept);
                    return Err(e);
                }
            }
        }
        if let (Some(ids), Some(c)) = (&mut self.ids, columns.id) {
            ids.push(field(c)?.to_owned());
        }
        self.winds.push(wind);
        Ok(())
    }
}

/// `text` as one CSV field: quoted when it holds a separator, a quote or a line break.
fn csv_field(text: &str) -> std::borrow::Cow<'_, str> {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\"")).into()
    } else {
        text.into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::farm::turbine::Turbine;
    use crate::wake::{RotorAverage, Turbulence, Variant, WakeModel};

    const XY: [[f64; 2]; 3] = [[0.0, 0.0], [560.0, 0.0], [1120.0, 30.0]];

    /// Turbines A, B and C in a row along x, the third a little off it.
    fn layout() -> Layout {
        let mut layout = Layout::from_positions("test", &XY);
        for (site, id) in layout.turbines.iter_mut().zip(["A", "B", "C"]) {
            site.id = id.into();
        }
        layout
    }

    fn err(text: &str) -> String {
        CaseSeries::parse(text.as_bytes(), &layout())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn bad_tables_name_the_line_and_the_column() {
        let ok = "ws,wd,ti,A,B,C\n8,270,0.06,10,0,-5\n";
        assert!(CaseSeries::parse(ok.as_bytes(), &layout()).is_ok());
        let cases = [
            ("ws,wd,ti,A,B\n8,270,0.06,1,2\n", "missing the column \"C\""),
            (
                "ws,wd,ti,A,B,C,D\n8,270,0.06,1,2,3,4\n",
                "column \"D\" is neither",
            ),
            ("ws,wd,ti,A,A,B,C\n", "column \"A\" appears twice"),
            ("ws,wd,ti,A,B,C\n", "holds no row"),
            ("ws,wd,ti,A,B,C\n8,270,0.06,1,2\n", "line 2"),
            (
                "ws,wd,ti,A,B,C\n8,270,0.06,1,2,3\n8,270,0.06,x,2,3\n",
                "invalid line 3: A: \"x\" is not a number",
            ),
            (
                "ws,wd,ti,A,B,C\n8,270,0.06,1,2,NaN\n",
                "invalid line 2: C: NaN is not finite",
            ),
            ("ws,wd,ti,A,B,C\n8,270,0.06,1,200,3\n", "invalid line 2: B:"),
            ("ws,wd,ti,A,B,C\n-1,270,0.06,1,2,3\n", "invalid line 2: ws"),
        ];
        for (text, expected) in cases {
            let e = err(text);
            assert!(e.contains(expected), "{text:?}: {e}");
        }
        let binary = CaseSeries::parse(b"ws,wd,ti,A,B,C\n8,270,0.06,\xff,2,3\n", &layout());
        let e = binary.unwrap_err().to_string();
        assert!(e.contains("line 2: A: is not UTF-8 text"), "{e}");
    }

    /// Lines are counted across the pieces read in parallel, blank lines and quoted line
    /// breaks included.
    #[test]
    fn line_numbers_count_every_line() {
        let mut text = String::from("ws,wd,ti,A,B,C\n");
        for r in 0..500 {
            text += if r == 200 { "\n" } else { "8,270,0.06,1,2,3\n" };
        }
        let bad = text.clone() + "8,270,0.06,1,2,oops\n";
        assert!(err(&bad).contains("line 502: C:"), "{}", err(&bad));
        let quoted = "id,ws,wd,ti,A,B,C\n\"a\nb\",8,270,0.06,1,2,3\nc,8,270,0.06,1,2,x\n";
        assert!(err(quoted).contains("line 4: C:"), "{}", err(quoted));
        assert_eq!(
            CaseSeries::parse(text.as_bytes(), &layout()).unwrap().len(),
            499
        );
    }

    /// Rows of a few winds, interleaved, come out in file order and equal to evaluating each
    /// case alone; without `per_turbine` they hold the same farm power and no more.
    #[test]
    fn rows_equal_each_case_evaluated_alone() {
        let winds = [(8.0, 270.0, 0.06), (11.0, 270.0, 0.06), (8.0, 265.0, 0.1)];
        let mut text = String::from("id,ws,wd,ti,A,B,C\n");
        let mut expected = Vec::new();
        let model = WakeModel::new(Turbine::v80(), Variant::Niayifar, RotorAverage::Centre);
        for r in 0..20 {
            let (ws, wd, ti) = winds[r % 3];
            let yaw = [r as f64 - 10.0, 5.0 - r as f64 / 2.0, 0.0];
            text += &format!(
                "\"c,{r}\",{ws},{wd},{ti},{},{},{}\n",
                yaw[0], yaw[1], yaw[2]
            );
            let wind = WindCondition::new(ws, wd, ti);
            let flow = model.prepare(&XY, wind).unwrap().evaluate(&yaw).unwrap();
            let mut row = vec![ws, wd, ti, flow.farm_power[0]];
            row.extend(flow.power.iter().chain(&flow.ws_eff).chain(&flow.ct));
            expected.push(row);
        }
        let series = CaseSeries::parse(text.as_bytes(), &layout()).unwrap();
        let wake = CaseModel::Wake(Turbine::v80());
        for per_turbine in [true, false] {
            let mut out = Vec::new();
            series
                .write(
                    &wake,
                    ModelChoice {
                        variant: Variant::Niayifar,
                        rotor_average: RotorAverage::Centre,
                        turbulence: Turbulence::None,
                    },
                    per_turbine,
                    &mut out,
                    Path::new("out"),
                )
                .unwrap();
            let mut reader = csv::Reader::from_reader(out.as_slice());
            let mut header = vec!["id", "ws", "wd", "ti", "farm_power"];
            if per_turbine {
                header.extend([
                    "power_A", "power_B", "power_C", "ws_eff_A", "ws_eff_B", "ws_eff_C",
                ]);
                header.extend(["ct_A", "ct_B", "ct_C"]);
            }
            assert_eq!(reader.headers().unwrap().iter().collect::<Vec<_>>(), header);
            for (r, (row, expected)) in reader.records().zip(&expected).enumerate() {
                let row = row.unwrap();
                assert_eq!(&row[0], format!("c,{r}"));
                let values: Vec<f64> = row.iter().skip(1).map(|v| v.parse().unwrap()).collect();
                assert_eq!(values, expected[..header.len() - 1], "row {r}");
            }
        }
    }
}
