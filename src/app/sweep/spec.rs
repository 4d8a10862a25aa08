//! The sweep file: what to vary, what to fix, what to keep.
//!
//! ```toml
//! name = "clogging"                              # the folder under --out (default: file stem)
//! scenario = "../scenarios/arching_a15_d004.toml"  # relative to this file
//! combine = "grid"                               # or "zip": the i-th values of every axis
//!
//! [set]                                          # fixed keys, written into every point
//! "time.duration_s" = 30
//!
//! [axes]                                         # dotted scenario keys -> lists of values
//! "silo.outlet_width_m" = [0.04, 0.06, 0.08]
//! "particles.seed" = [1, 2, 3, 4, 5]
//!
//! [output]
//! keys = ["status", "arch_count", "clogged"]     # summary keys for the table (keys.rs)
//! keep_recording = false                         # keep each point's run.rrd
//! ```
//!
//! A key in `set` or `axes` is a dotted path into the scenario, written quoted
//! (`"silo.outlet_width_m"`) or as TOML dotted keys or sub-tables (`[axes.silo]`); a number
//! segment indexes an array (`"particles.classes.0.count"`). A value may be a whole inline
//! table (`"materials.particle_particle.damping" = [{ restitution = 0.5 }, { gamma_per_s = 130 }]`).
//! Whether a key exists in the scenario schema is checked by [`super::expand`], which parses
//! every point. Parsing here is strict: an unknown key, a wrong type or a clash between keys is
//! a [`SweepError`] naming the key, its line, the value and the fix.

use super::dotted::{check_clashes, flatten, key_span};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml_edit::{ImDocument, Item, Table, Value};

/// A sweep file that could not be read, with where and how to fix it.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepError {
    /// The sweep file.
    pub file: String,
    /// The key at fault (dotted), or the file's own name when the whole file is.
    pub key: String,
    /// 1-based line in the sweep file, when known.
    pub line: Option<usize>,
    /// What is wrong and what to do.
    pub message: String,
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "sweep file {}: `{}`", self.file, self.key)?;
        if let Some(l) = self.line {
            write!(f, " (line {l})")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for SweepError {}

/// How the axes combine into points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Combine {
    /// Every combination; the first axis varies slowest.
    Grid,
    /// The i-th value of every axis together; all axes have the same length.
    Zip,
}

impl Combine {
    /// The word in the sweep file.
    pub fn word(self) -> &'static str {
        match self {
            Combine::Grid => "grid",
            Combine::Zip => "zip",
        }
    }
}

/// A fixed key of `[set]`.
#[derive(Debug, Clone)]
pub struct SetKey {
    /// Dotted key, e.g. `time.duration_s`.
    pub key: String,
    /// Its segments.
    pub path: Vec<String>,
    /// The value written into every point.
    pub value: Value,
    /// Line in the sweep file.
    pub line: Option<usize>,
}

/// An axis of `[axes]`.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Dotted key, e.g. `silo.outlet_width_m`.
    pub key: String,
    /// Its segments.
    pub path: Vec<String>,
    /// The values, in the file's order.
    pub values: Vec<Value>,
    /// Line in the sweep file.
    pub line: Option<usize>,
}

/// A parsed sweep file (not yet expanded).
#[derive(Debug, Clone)]
pub struct SweepSpec {
    /// The sweep file as given.
    pub file: PathBuf,
    /// The sweep's name: its folder under --out.
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// The base scenario, resolved against the sweep file's folder.
    pub scenario: PathBuf,
    /// Grid or zip.
    pub combine: Combine,
    /// Fixed keys.
    pub set: Vec<SetKey>,
    /// The axes, in the file's order.
    pub axes: Vec<Axis>,
    /// Summary keys kept in the table.
    pub keys: Vec<String>,
    /// Keep each point's recording.
    pub keep_recording: bool,
}

const TOP_KEYS: [&str; 7] = [
    "name",
    "description",
    "scenario",
    "combine",
    "set",
    "axes",
    "output",
];
const OUTPUT_KEYS: [&str; 2] = ["keys", "keep_recording"];

pub(super) struct Cx<'a> {
    pub(super) file: &'a str,
    pub(super) src: &'a str,
}

impl Cx<'_> {
    pub(super) fn line(&self, span: Option<Range<usize>>) -> Option<usize> {
        span.map(|s| {
            self.src[..s.start.min(self.src.len())]
                .matches('\n')
                .count()
                + 1
        })
    }

    /// The value as written in the file (a value taken out of the parsed file shows only its
    /// default form, `0.000005` for `5e-6`).
    pub(super) fn own(&self, v: &Value) -> Value {
        v.span()
            .and_then(|sp| self.src.get(sp))
            .and_then(|text| text.parse::<Value>().ok())
            .unwrap_or_else(|| v.clone())
    }

    pub(super) fn err(
        &self,
        key: &str,
        span: Option<Range<usize>>,
        msg: impl Into<String>,
    ) -> SweepError {
        SweepError {
            file: self.file.to_string(),
            key: key.to_string(),
            line: self.line(span),
            message: msg.into(),
        }
    }
}

/// Shows a value as TOML on one line, without the file's spacing or comments.
pub fn show(v: &Value) -> String {
    fn tidy(v: &mut Value) {
        match v {
            Value::Array(a) => {
                a.iter_mut().for_each(tidy);
                a.set_trailing_comma(false);
                a.set_trailing("");
                a.fmt();
            }
            Value::InlineTable(t) => {
                t.iter_mut().for_each(|(_, x)| tidy(x));
                t.fmt();
            }
            _ => {}
        }
        v.decor_mut().clear();
    }
    let mut v = v.clone();
    tidy(&mut v);
    v.to_string()
}

pub(super) fn type_name(item: &Item) -> &'static str {
    match item {
        Item::None => "nothing",
        Item::Table(_) => "a table",
        Item::ArrayOfTables(_) => "an array of tables",
        Item::Value(v) => v.type_name(),
    }
}

impl SweepSpec {
    /// Reads and checks a sweep file.
    pub fn from_path(path: &Path) -> Result<SweepSpec, SweepError> {
        let src = std::fs::read_to_string(path).map_err(|e| SweepError {
            file: path.display().to_string(),
            key: path.display().to_string(),
            line: None,
            message: format!("cannot read the file: {e}; give the path of a sweep file (TOML)"),
        })?;
        SweepSpec::from_str(&src, path)
    }

    /// Parses sweep text; `path` names the file in messages and anchors the scenario path.
    pub fn from_str(src: &str, path: &Path) -> Result<SweepSpec, SweepError> {
        let file = path.display().to_string();
        let cx = Cx { file: &file, src };
        let doc = ImDocument::parse(src).map_err(|e| {
            cx.err(
                &file,
                e.span(),
                format!(
                    "not valid TOML: {}; see README \"Sweeps\" for the shape of the file",
                    e.message()
                ),
            )
        })?;
        let root = doc.as_table();
        for (k, item) in root.iter() {
            if !TOP_KEYS.contains(&k) {
                return Err(cx.err(
                    k,
                    item.span().or_else(|| key_span(root, k)),
                    format!(
                        "unknown key; a sweep file has {}",
                        TOP_KEYS.map(|k| format!("`{k}`")).join(", ")
                    ),
                ));
            }
        }
        let string = |k: &str| -> Result<Option<Spanned>, SweepError> {
            match root.get(k) {
                None => Ok(None),
                Some(Item::Value(Value::String(s))) => Ok(Some((s.value().clone(), s.span()))),
                Some(other) => Err(cx.err(
                    k,
                    other.span(),
                    format!("expected a string, got {}", type_name(other)),
                )),
            }
        };
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let (name, name_span) = string("name")?.unwrap_or((stem, None));
        let good_name = !name.is_empty()
            && !name.starts_with('.')
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c));
        if !good_name {
            return Err(cx.err(
                "name",
                name_span,
                format!(
                    "\"{name}\" cannot name the sweep's folder; use letters, digits, '.', '_' \
                     and '-' (not starting with '.')"
                ),
            ));
        }
        let description = string("description")?.map(|(s, _)| s);
        let (scn, scn_span) = string("scenario")?.ok_or_else(|| {
            cx.err(
                "scenario",
                None,
                "missing: give the base scenario, e.g. scenario = \"../scenarios/default.toml\" \
                 (relative to the sweep file)",
            )
        })?;
        let base_dir = path.parent().unwrap_or(Path::new(""));
        let scenario = base_dir.join(&scn);
        if !scenario.is_file() {
            return Err(cx.err(
                "scenario",
                scn_span,
                format!(
                    "\"{scn}\": no file at {} (the path is relative to the sweep file's folder); \
                     give the base scenario's path from there",
                    scenario.display()
                ),
            ));
        }
        let combine = match string("combine")? {
            None => Combine::Grid,
            Some((w, _)) if w == "grid" => Combine::Grid,
            Some((w, _)) if w == "zip" => Combine::Zip,
            Some((w, sp)) => {
                return Err(cx.err(
                    "combine",
                    sp,
                    format!("\"{w}\": use \"grid\" (every combination) or \"zip\" (the i-th values together)"),
                ))
            }
        };
        let set = match section(&cx, root, "set")? {
            None => Vec::new(),
            Some(t) => flatten(&cx, "set", t)?
                .into_iter()
                .map(|(path, value, line)| SetKey {
                    key: path.join("."),
                    path,
                    value: cx.own(value),
                    line,
                })
                .collect(),
        };
        let mut axes = Vec::new();
        if let Some(t) = section(&cx, root, "axes")? {
            for (path, value, line) in flatten(&cx, "axes", t)? {
                let key = path.join(".");
                let Value::Array(a) = value else {
                    return Err(SweepError {
                        line,
                        ..cx.err(
                            &format!("axes.{key}"),
                            None,
                            format!(
                                "an axis is a list of values, got {} ({}); write \
                                 \"{key}\" = [{}, ...]",
                                value.type_name(),
                                show(value),
                                show(value)
                            ),
                        )
                    });
                };
                if a.is_empty() {
                    return Err(SweepError {
                        line,
                        ..cx.err(
                            &format!("axes.{key}"),
                            None,
                            "the list of values is empty; give at least one value or remove the axis",
                        )
                    });
                }
                axes.push(Axis {
                    key,
                    path,
                    values: a.iter().map(|v| cx.own(v)).collect(),
                    line,
                });
            }
        }
        check_clashes(&cx, &set, &axes)?;
        if combine == Combine::Zip {
            if let Some(first) = axes.first() {
                if let Some(bad) = axes.iter().find(|a| a.values.len() != first.values.len()) {
                    return Err(SweepError {
                        line: bad.line,
                        ..cx.err(
                            &format!("axes.{}", bad.key),
                            None,
                            format!(
                                "combine = \"zip\" takes the i-th value of every axis together, so \
                                 the axes need as many values each: `{}` has {} and `{}` has {}; \
                                 give them the same length or use combine = \"grid\"",
                                first.key,
                                first.values.len(),
                                bad.key,
                                bad.values.len()
                            ),
                        )
                    });
                }
            }
        }
        let (keys, keep_recording) = output(&cx, root)?;
        Ok(SweepSpec {
            file: path.to_path_buf(),
            name,
            description,
            scenario,
            combine,
            set,
            axes,
            keys,
            keep_recording,
        })
    }
}

fn section<'a>(cx: &Cx, root: &'a Table, name: &str) -> Result<Option<&'a Table>, SweepError> {
    match root.get(name) {
        None => Ok(None),
        Some(Item::Table(t)) => Ok(Some(t)),
        Some(other) => Err(cx.err(
            name,
            other.span(),
            format!(
                "expected a table ([{name}] with dotted keys), got {}",
                type_name(other)
            ),
        )),
    }
}

/// A string of the file and where it is.
type Spanned = (String, Option<Range<usize>>);

fn output(cx: &Cx, root: &Table) -> Result<(Vec<String>, bool), SweepError> {
    let Some(t) = section(cx, root, "output")? else {
        return Ok((super::keys::default_keys(), false));
    };
    for (k, item) in t.iter() {
        if !OUTPUT_KEYS.contains(&k) {
            return Err(cx.err(
                &format!("output.{k}"),
                item.span().or_else(|| key_span(t, k)),
                "unknown key; [output] has `keys` (summary keys for the table) and \
                 `keep_recording` (true to keep each point's run.rrd)",
            ));
        }
    }
    let keep = match t.get("keep_recording") {
        None => false,
        Some(Item::Value(Value::Boolean(b))) => *b.value(),
        Some(other) => {
            return Err(cx.err(
                "output.keep_recording",
                other.span(),
                format!("expected true or false, got {}", type_name(other)),
            ))
        }
    };
    let keys = match t.get("keys") {
        None => super::keys::default_keys(),
        Some(Item::Value(Value::Array(a))) => {
            let mut keys = Vec::new();
            for v in a.iter() {
                let Value::String(s) = v else {
                    return Err(cx.err(
                        "output.keys",
                        v.span(),
                        format!(
                            "{} is not a key name; give the summary keys as strings, e.g. \
                             keys = [\"status\", \"mean_flow_rate_kg_s\"]",
                            show(v)
                        ),
                    ));
                };
                super::keys::check(s.value()).map_err(|m| cx.err("output.keys", s.span(), m))?;
                keys.push(s.value().clone());
            }
            keys
        }
        Some(other) => {
            return Err(cx.err(
                "output.keys",
                other.span(),
                format!("expected a list of summary keys, got {}", type_name(other)),
            ))
        }
    };
    Ok((keys, keep))
}
