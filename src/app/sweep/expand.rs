//! A sweep file expanded into points: the base scenario with each point's values written in.
//!
//! The base scenario is edited as a TOML document (toml_edit), so a point's `scenario.toml`
//! keeps the base file's comments and order, with the swept keys marked. Every point is parsed
//! with `Scenario::from_str` here, before anything runs or is written: an axis key outside the
//! scenario schema or a value the scenario refuses is reported with the point, its values and
//! the scenario's own message.
//!
//! A point is read by the engine of its `dimension`: this crate's own (2-D) reader, or the
//! reader of the other engine that the `siloflow` binary, which links both, registers with
//! [`read_3d_with`]. The points run through the binary, which picks each one's engine again.

use super::spec::{show, Combine, SweepError, SweepSpec};
use crate::config::{Scenario, ScenarioError};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::OnceLock;
use toml_edit::{DocumentMut, InlineTable, Item, Table, TableLike, Value};

/// Reads a point's scenario text (`src`, default name) with an engine and says whether its
/// time step is stable; the error is the engine's own scenario error.
pub type PointReader = fn(&str, &str) -> Result<bool, ScenarioError>;

static READ_3D: OnceLock<PointReader> = OnceLock::new();

/// Registers the reader of 3-D points (the 3-D engine's `Scenario::from_str` and `check`); a
/// sweep without one refuses 3-D points. The first registration holds.
pub fn read_3d_with(reader: PointReader) {
    let _ = READ_3D.set(reader);
}

/// Reads a point with the engine of its `dimension`: `Ok(stable)` or the scenario error.
fn read_point(doc: &DocumentMut, body: &str, stem: &str) -> Result<bool, ScenarioError> {
    if doc.get("dimension").and_then(Item::as_integer) == Some(3) {
        return match READ_3D.get() {
            Some(read) => read(body, stem),
            None => Err(ScenarioError {
                key: "dimension".into(),
                line: None,
                message: "a 3-D point is read by the 3-D engine, which this program lacks: run \
                          the sweep with the `siloflow` binary"
                    .into(),
            }),
        };
    }
    let scn = Scenario::from_str(body, stem)?;
    Ok(crate::config::check::check(&scn).is_stable())
}

/// One point of a sweep.
#[derive(Debug, Clone)]
pub struct Point {
    /// 0-based index: the Slurm array task id and the folder's number.
    pub index: usize,
    /// One value per axis, in the axes' order.
    pub values: Vec<Value>,
    /// The expanded scenario file.
    pub scenario: String,
}

impl Point {
    /// The point's folder name, `point-0007`.
    pub fn dir_name(&self) -> String {
        dir_name(self.index)
    }
}

/// The folder name of point `i`.
pub fn dir_name(i: usize) -> String {
    format!("point-{i:04}")
}

/// A checked, expanded sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file.
    pub spec: SweepSpec,
    /// The points, in index order.
    pub points: Vec<Point>,
    /// Things that will not stop the sweep but may surprise (a point the run will refuse).
    pub warnings: Vec<String>,
}

impl Sweep {
    /// Reads, expands and checks a sweep file.
    pub fn load(path: &Path) -> Result<Sweep, SweepError> {
        Sweep::from_spec(SweepSpec::from_path(path)?)
    }

    /// Expands a parsed sweep file and parses every point.
    pub fn from_spec(spec: SweepSpec) -> Result<Sweep, SweepError> {
        let fail = |key: &str, line: Option<usize>, message: String| SweepError {
            file: spec.file.display().to_string(),
            key: key.to_string(),
            line,
            message,
        };
        let base_src = std::fs::read_to_string(&spec.scenario).map_err(|e| {
            fail(
                "scenario",
                None,
                format!(
                    "cannot read the base scenario {}: {e}",
                    spec.scenario.display()
                ),
            )
        })?;
        let base: DocumentMut = base_src.parse().map_err(|e: toml_edit::TomlError| {
            fail(
                "scenario",
                None,
                format!(
                    "the base scenario {} is not valid TOML: {}; fix it (`siloflow check` reports \
                     its errors)",
                    spec.scenario.display(),
                    e.message()
                ),
            )
        })?;
        let stem = spec
            .scenario
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        // A state fill's `state_file` is relative to its scenario's folder, and a point's
        // scenario.toml lives in the point's folder: relative paths are written out from here.
        let parent = spec.scenario.parent().unwrap_or(Path::new("."));
        let base_dir = std::fs::canonicalize(parent)
            .or_else(|_| std::path::absolute(parent))
            .unwrap_or_else(|_| parent.to_path_buf());
        let mut points = Vec::new();
        let mut warnings = Vec::new();
        for (index, values) in combinations(&spec).into_iter().enumerate() {
            let mut doc = base.clone();
            for s in &spec.set {
                place(doc.as_table_mut(), &s.path, &s.value, "set by the sweep")
                    .map_err(|m| fail(&format!("set.{}", s.key), s.line, m))?;
            }
            for (a, v) in spec.axes.iter().zip(&values) {
                place(doc.as_table_mut(), &a.path, v, "a sweep axis")
                    .map_err(|m| fail(&format!("axes.{}", a.key), a.line, m))?;
            }
            anchor_state_file(&mut doc, &base_dir);
            let body = doc.to_string();
            let label = label(&spec, &values);
            let stable = read_point(&doc, &body, &stem).map_err(|e| {
                let culprit = spec
                    .axes
                    .iter()
                    .map(|a| (format!("axes.{}", a.key), &a.key, a.line))
                    .chain(
                        spec.set
                            .iter()
                            .map(|s| (format!("set.{}", s.key), &s.key, s.line)),
                    )
                    .find(|(_, k, _)| e.key == **k || e.key.starts_with(&format!("{k}.")));
                let (key, line) = culprit.map_or((spec.name.clone(), None), |(k, _, l)| (k, l));
                let hint = if e.message.contains("unknown field") {
                    "; an axis or set key must be a key of the scenario schema (README \"Scenario \
                     files\")"
                } else {
                    ""
                };
                fail(
                    &key,
                    line,
                    format!(
                        "point {index} ({label}) is not a valid scenario: {e}{hint}; fix the \
                         value or the key in the sweep file (line numbers count in the base \
                         scenario {} with the point's values written in)",
                        spec.scenario.display()
                    ),
                )
            })?;
            if !stable {
                warnings.push(format!(
                    "point {index} ({label}): the time step is unstable for this point, so \
                     `siloflow run` will refuse it and the point will fail; see `siloflow check` \
                     on its scenario.toml"
                ));
            }
            let mut scenario = format!(
                "# Point {index} of the sweep \"{}\" ({}): {label}.\n# Expanded from {}; \
                 written by `siloflow sweep`.\n\n",
                spec.name,
                spec.file.display(),
                spec.scenario.display()
            );
            scenario.push_str(&body);
            points.push(Point {
                index,
                values,
                scenario,
            });
        }
        Ok(Sweep {
            spec,
            points,
            warnings,
        })
    }

    /// The point's axis values as text, `silo.outlet_width_m = 0.04, particles.seed = 1`.
    pub fn label(&self, p: &Point) -> String {
        label(&self.spec, &p.values)
    }

    /// What `--dry-run` prints: the points, their values and where they would go.
    pub fn describe(&self, dir: &Path) -> String {
        let mut s = format!(
            "sweep \"{}\": {} point(s) of {} ({}) into {}\n",
            self.spec.name,
            self.points.len(),
            self.spec.scenario.display(),
            self.spec.combine.word(),
            dir.display()
        );
        for k in &self.spec.set {
            let _ = writeln!(s, "  set {} = {}", k.key, show(&k.value));
        }
        for p in &self.points {
            let _ = writeln!(s, "  {}  {}", p.dir_name(), self.label(p));
        }
        let _ = writeln!(s, "  table keys: {}", self.spec.keys.join(", "));
        s
    }
}

fn label(spec: &SweepSpec, values: &[Value]) -> String {
    if spec.axes.is_empty() {
        return "no axes".into();
    }
    spec.axes
        .iter()
        .zip(values)
        .map(|(a, v)| format!("{} = {}", a.key, show(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The value lists of the points: every combination (the first axis slowest) or the zip.
fn combinations(spec: &SweepSpec) -> Vec<Vec<Value>> {
    match spec.combine {
        Combine::Zip => {
            let n = spec.axes.first().map_or(1, |a| a.values.len());
            (0..n)
                .map(|i| spec.axes.iter().map(|a| a.values[i].clone()).collect())
                .collect()
        }
        Combine::Grid => {
            let mut out = vec![Vec::new()];
            for a in &spec.axes {
                out = out
                    .into_iter()
                    .flat_map(|pre| {
                        a.values.iter().map(move |v| {
                            let mut p = pre.clone();
                            p.push(v.clone());
                            p
                        })
                    })
                    .collect();
            }
            out
        }
    }
}

fn fresh(v: &Value, comment: Option<&str>) -> Value {
    let mut v = v.clone();
    match comment {
        Some(c) => {
            v.decor_mut().set_prefix(" ");
            v.decor_mut().set_suffix(format!("  # {c}"));
        }
        // Inside an inline table or an array: the default spacing of the place.
        None => v.decor_mut().clear(),
    }
    v
}

/// Writes `v` at `path` in a table, making the tables on the way; a number segment indexes an
/// array. `inline`: the table is an inline one (no comment can follow a value there).
fn place_in(
    t: &mut dyn TableLike,
    path: &[String],
    v: &Value,
    comment: &str,
    inline: bool,
    done: &[String],
) -> Result<(), String> {
    let (seg, rest) = path.split_first().expect("a key has at least one segment");
    let here = || {
        done.iter()
            .chain(std::iter::once(seg))
            .cloned()
            .collect::<Vec<_>>()
            .join(".")
    };
    if rest.is_empty() {
        let mut nv = fresh(v, (!inline).then_some(comment));
        if let (true, Some(old)) = (inline, t.get(seg).and_then(Item::as_value)) {
            *nv.decor_mut() = old.decor().clone();
        }
        t.insert(seg, Item::Value(nv));
        return Ok(());
    }
    if t.get(seg).is_none() {
        let child = if inline {
            Item::Value(Value::InlineTable(InlineTable::new()))
        } else {
            let mut tab = Table::new();
            tab.set_implicit(true);
            Item::Table(tab)
        };
        t.insert(seg, child);
    }
    let mut done = done.to_vec();
    done.push(seg.clone());
    match t.get_mut(seg).expect("inserted above") {
        Item::Table(sub) => place_in(sub, rest, v, comment, false, &done),
        Item::Value(Value::InlineTable(sub)) => place_in(sub, rest, v, comment, true, &done),
        Item::ArrayOfTables(arr) => {
            let (i, rest2) = index(rest, arr.len(), &here())?;
            if rest2.is_empty() {
                return Err(format!(
                    "`{}` is a table of the array [[{}]]; set the keys inside it (`{}.{i}.KEY`)",
                    here() + "." + &i.to_string(),
                    here(),
                    here()
                ));
            }
            done.push(i.to_string());
            place_in(
                arr.get_mut(i).expect("index checked"),
                rest2,
                v,
                comment,
                false,
                &done,
            )
        }
        Item::Value(Value::Array(arr)) => {
            let (i, rest2) = index(rest, arr.len(), &here())?;
            if rest2.is_empty() {
                let mut nv = fresh(v, None);
                *nv.decor_mut() = arr.get(i).expect("index checked").decor().clone();
                arr.replace_formatted(i, nv);
                return Ok(());
            }
            done.push(i.to_string());
            match arr.get_mut(i).expect("index checked") {
                Value::InlineTable(sub) => place_in(sub, rest2, v, comment, true, &done),
                other => Err(format!(
                    "`{}.{i}` is {} in the base scenario, not a table, so `{}` cannot be set \
                     inside it; give the whole value instead",
                    here(),
                    other.type_name(),
                    path.join(".")
                )),
            }
        }
        Item::Value(other) => Err(format!(
            "`{}` is {} ({}) in the base scenario, not a table, so nothing can be set inside \
             it; sweep `{}` itself",
            here(),
            other.type_name(),
            show(other),
            here()
        )),
        Item::None => unreachable!("inserted above"),
    }
}

fn index<'a>(rest: &'a [String], len: usize, key: &str) -> Result<(usize, &'a [String]), String> {
    let seg = &rest[0];
    match seg.parse::<usize>() {
        Ok(i) if i < len => Ok((i, &rest[1..])),
        Ok(i) => Err(format!(
            "`{key}` has {len} entries in the base scenario, so there is no `{key}.{i}`; index \
             from 0 to {}",
            len.saturating_sub(1)
        )),
        Err(_) => Err(format!(
            "`{key}` is an array in the base scenario; give an index after it (`{key}.0.{seg}`), \
             not `{seg}`"
        )),
    }
}

/// Makes the relative files of the base scenario absolute, from its folder `base_dir`, so that
/// the point's scenario finds them from its own folder: `particles.fill.state_file` and each
/// `[[walls]]` mesh's `stl`.
fn anchor_state_file(doc: &mut DocumentMut, base_dir: &Path) {
    if let Some(item) = doc
        .get_mut("particles")
        .and_then(|p| p.get_mut("fill"))
        .and_then(|f| f.get_mut("state_file"))
    {
        anchor(item, base_dir);
    }
    if let Some(walls) = doc
        .get_mut("walls")
        .and_then(|w| w.as_array_of_tables_mut())
    {
        for w in walls.iter_mut() {
            if let Some(item) = w.get_mut("stl") {
                anchor(item, base_dir);
            }
        }
    }
}

/// A relative path string made absolute from `base_dir`, its comments kept.
fn anchor(item: &mut Item, base_dir: &Path) {
    let Some(Value::String(old)) = item.as_value() else {
        return;
    };
    let rel = Path::new(old.value());
    if rel.is_absolute() {
        return;
    }
    let mut v = Value::from(base_dir.join(rel).display().to_string());
    *v.decor_mut() = old.decor().clone();
    *item = Item::Value(v);
}

/// Writes `v` at the dotted `path` of the document's root table.
pub fn place(root: &mut Table, path: &[String], v: &Value, comment: &str) -> Result<(), String> {
    place_in(root, path, v, comment, false, &[])
}
