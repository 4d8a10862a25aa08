//! The sweep's folder on disk: `sweep.json` (the points and their axis values) and one folder
//! per point with its expanded `scenario.toml`.
//!
//! Writing is idempotent, so a sweep is resumed by running the same command again: a point's
//! folder is kept as it is when its scenario is unchanged. A point whose scenario changed (the
//! sweep file or the base scenario was edited) is reset when it has not completed, and refused
//! when it has, so a table never mixes results of two different expansions.

use super::expand::{dir_name, Sweep};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `sweep.json`: what collect and the Slurm tasks need to know about a written sweep.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    /// The sweep's name.
    pub name: String,
    /// The sweep file it was expanded from.
    pub sweep_file: String,
    /// The base scenario.
    pub scenario: String,
    /// "grid" or "zip".
    pub combine: String,
    /// The axis keys, in order.
    pub axes: Vec<String>,
    /// The fixed keys and their values.
    pub set: Vec<(String, serde_json::Value)>,
    /// Summary keys for the table.
    pub keys: Vec<String>,
    /// Whether each point keeps its recording.
    pub keep_recording: bool,
    /// The points.
    pub points: Vec<ManifestPoint>,
}

/// One point in `sweep.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ManifestPoint {
    /// Its index.
    pub index: usize,
    /// Its folder, relative to the sweep's.
    pub dir: String,
    /// Its axis values, in the order of [`Manifest::axes`].
    pub values: Vec<serde_json::Value>,
    /// The same as written in TOML (what the table shows for lists and inline tables).
    #[serde(default)]
    pub labels: Vec<String>,
}

/// A TOML value as JSON (inline tables become objects, dates strings).
pub fn to_json(v: &toml_edit::Value) -> serde_json::Value {
    use serde_json::Value as J;
    use toml_edit::Value as T;
    match v {
        T::String(s) => J::from(s.value().as_str()),
        T::Integer(i) => J::from(*i.value()),
        T::Float(f) => serde_json::Number::from_f64(*f.value())
            .map_or_else(|| J::from(f.value().to_string()), J::Number),
        T::Boolean(b) => J::Bool(*b.value()),
        T::Datetime(d) => J::from(d.value().to_string()),
        T::Array(a) => J::Array(a.iter().map(to_json).collect()),
        T::InlineTable(t) => {
            J::Object(t.iter().map(|(k, v)| (k.to_string(), to_json(v))).collect())
        }
    }
}

impl Manifest {
    /// The manifest of an expanded sweep.
    pub fn of(sweep: &Sweep) -> Manifest {
        let s = &sweep.spec;
        Manifest {
            name: s.name.clone(),
            sweep_file: s.file.display().to_string(),
            scenario: s.scenario.display().to_string(),
            combine: s.combine.word().into(),
            axes: s.axes.iter().map(|a| a.key.clone()).collect(),
            set: s
                .set
                .iter()
                .map(|k| (k.key.clone(), to_json(&k.value)))
                .collect(),
            keys: s.keys.clone(),
            keep_recording: s.keep_recording,
            points: sweep
                .points
                .iter()
                .map(|p| ManifestPoint {
                    index: p.index,
                    dir: p.dir_name(),
                    values: p.values.iter().map(to_json).collect(),
                    labels: p.values.iter().map(super::spec::show).collect(),
                })
                .collect(),
        }
    }

    /// Reads `DIR/sweep.json`.
    pub fn read(dir: &Path) -> Result<Manifest, String> {
        let path = dir.join("sweep.json");
        let text = std::fs::read_to_string(&path).map_err(|e| {
            let hint = subdirs_with_manifest(dir);
            format!(
                "cannot read {}: {e}; give the sweep's own folder (OUT/NAME, written by \
                 `siloflow sweep`){hint}",
                path.display()
            )
        })?;
        serde_json::from_str(&text).map_err(|e| {
            format!(
                "{} is not a sweep manifest: {e}; run `siloflow sweep` again to rewrite it",
                path.display()
            )
        })
    }
}

fn subdirs_with_manifest(dir: &Path) -> String {
    let mut found: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().join("sweep.json").is_file())
        .map(|e| e.path().display().to_string())
        .collect();
    found.sort();
    if found.is_empty() {
        String::new()
    } else {
        format!("; sweeps found there: {}", found.join(", "))
    }
}

/// Writes a file through a temporary one, so a reader never sees half of it.
pub fn write_atomic(path: &Path, text: &str) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The folder of point `i` of the sweep in `dir`.
pub fn point_dir(dir: &Path, i: usize) -> PathBuf {
    dir.join(dir_name(i))
}

/// Writes the sweep's folder: the manifest, the cache folder and each point's scenario.
pub fn write(sweep: &Sweep, dir: &Path) -> Result<(), String> {
    let mk = |d: &Path| {
        std::fs::create_dir_all(d).map_err(|e| {
            format!(
                "cannot create {}: {e}; choose another --out folder",
                d.display()
            )
        })
    };
    mk(&dir.join("cache"))?;
    for p in &sweep.points {
        let pd = point_dir(dir, p.index);
        mk(&pd)?;
        let scn = pd.join("scenario.toml");
        match std::fs::read_to_string(&scn) {
            Ok(old) if old == p.scenario => continue,
            Ok(_) if pd.join("summary.json").exists() => {
                return Err(format!(
                    "{} ran another scenario than this sweep now expands to (the sweep file or \
                     the base scenario changed since): its results would mix with the new ones; \
                     write this sweep elsewhere (--out, or another `name`) or remove {}",
                    pd.display(),
                    dir.display()
                ))
            }
            Ok(_) => {
                // Not completed: its old status (failed, interrupted) is of another scenario.
                let _ = std::fs::remove_file(pd.join("status.json"));
            }
            Err(_) => {}
        }
        write_atomic(&scn, &p.scenario)?;
    }
    let js = serde_json::to_string_pretty(&Manifest::of(sweep))
        .map_err(|e| format!("sweep.json: {e}"))?;
    write_atomic(&dir.join("sweep.json"), &(js + "\n"))
}
