//! The sweep's table: one row per point, with its index, its state, its axis values and the
//! kept summary keys; written as CSV here (Parquet in `parquet_out.rs`).
//!
//! Every point of `sweep.json` gets a row, done or not, so a table of a sweep with failures
//! shows them (`state` = failed or pending, empty summary cells) rather than hiding them. A
//! column's type is read from its cells: integers, numbers, booleans, else text (lists and
//! tables as text: an axis value as written in TOML, a summary value as compact JSON).

use super::keys;
use super::layout::Manifest;
use super::point::{self, PointState};
use serde_json::Value;
use std::path::Path;

/// The type of a column, from its non-empty cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// All integers.
    Int,
    /// All numbers, some not integers.
    Float,
    /// All true or false.
    Bool,
    /// Anything else.
    Text,
}

/// One column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Its header: `point`, `state`, an axis key or a summary key.
    pub name: String,
    /// One cell per row: null, a bool, a number or a string.
    pub cells: Vec<Value>,
}

impl Column {
    /// The column's type.
    pub fn kind(&self) -> Kind {
        let mut vals = self.cells.iter().filter(|v| !v.is_null()).peekable();
        if vals.peek().is_none() {
            return Kind::Text;
        }
        let all = |f: fn(&Value) -> bool| self.cells.iter().filter(|v| !v.is_null()).all(f);
        if all(Value::is_boolean) {
            Kind::Bool
        } else if all(Value::is_i64) {
            Kind::Int
        } else if all(Value::is_number) {
            Kind::Float
        } else {
            Kind::Text
        }
    }

    /// A cell as a number, where it is one (booleans as 0 and 1).
    pub fn number(&self, row: usize) -> Option<f64> {
        match &self.cells[row] {
            Value::Number(n) => n.as_f64(),
            Value::Bool(b) => Some(if *b { 1.0 } else { 0.0 }),
            _ => None,
        }
    }

    /// A cell as text, as the CSV has it (empty for null); `kind` is the column's.
    pub fn text(&self, row: usize, kind: Kind) -> String {
        match &self.cells[row] {
            Value::Null => String::new(),
            Value::String(s) => s.clone(),
            Value::Number(n) if kind == Kind::Float => {
                n.as_f64().map_or(n.to_string(), |f| f.to_string())
            }
            other => other.to_string(),
        }
    }
}

/// The table of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Columns, all of the same length.
    pub columns: Vec<Column>,
    /// How many of the axis columns there are (they follow `point` and `state`).
    pub n_axes: usize,
}

fn scalar(v: Value) -> Value {
    match v {
        Value::Array(_) | Value::Object(_) => Value::String(v.to_string()),
        v => v,
    }
}

impl Table {
    /// Reads every point of the sweep in `dir` into a table keeping `keys`.
    pub fn build(dir: &Path, m: &Manifest, keys: &[String]) -> Result<Table, String> {
        for k in keys {
            keys::check(k).map_err(|e| format!("--keys: {e}"))?;
        }
        let mut columns = vec![
            Column {
                name: "point".into(),
                cells: Vec::new(),
            },
            Column {
                name: "state".into(),
                cells: Vec::new(),
            },
        ];
        for name in m.axes.iter().chain(keys) {
            let name = if columns.iter().any(|c| &c.name == name) {
                format!("summary.{name}")
            } else {
                name.clone()
            };
            columns.push(Column {
                name,
                cells: Vec::new(),
            });
        }
        for p in &m.points {
            let pd = dir.join(&p.dir);
            let state = match point::state(&pd) {
                PointState::Done => "done",
                PointState::Failed(_) => "failed",
                PointState::Pending => "pending",
            };
            let summary = point::summary(&pd).unwrap_or(Value::Null);
            let mut row = vec![Value::from(p.index), Value::from(state)];
            // A list or an inline table shows as written in the sweep file.
            row.extend(
                p.values
                    .iter()
                    .enumerate()
                    .map(|(i, v)| match p.labels.get(i) {
                        Some(l) if v.is_array() || v.is_object() => Value::String(l.clone()),
                        _ => scalar(v.clone()),
                    }),
            );
            row.resize(2 + m.axes.len(), Value::Null);
            row.extend(keys.iter().map(|k| scalar(keys::extract(&summary, k))));
            for (c, v) in columns.iter_mut().zip(row) {
                c.cells.push(v);
            }
        }
        Ok(Table {
            columns,
            n_axes: m.axes.len(),
        })
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.cells.len())
    }

    /// The column of that name.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// The axis columns.
    pub fn axes(&self) -> &[Column] {
        &self.columns[2..2 + self.n_axes]
    }

    /// The table as CSV (RFC 4180 quoting, a header row).
    pub fn to_csv(&self) -> String {
        fn field(s: &str) -> String {
            if s.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", s.replace('"', "\"\""))
            } else {
                s.to_string()
            }
        }
        let mut out = self
            .columns
            .iter()
            .map(|c| field(&c.name))
            .collect::<Vec<_>>()
            .join(",");
        out.push('\n');
        let kinds: Vec<Kind> = self.columns.iter().map(Column::kind).collect();
        for r in 0..self.rows() {
            let line: Vec<String> = self
                .columns
                .iter()
                .zip(&kinds)
                .map(|(c, &k)| field(&c.text(r, k)))
                .collect();
            out.push_str(&line.join(","));
            out.push('\n');
        }
        out
    }
}
