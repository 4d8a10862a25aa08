//! The summary keys a sweep's table can keep, and how a cell is read out of `summary.json`.
//!
//! A key is a top-level key of the run summary (`io::summary::Summary`, listed here so a sweep
//! file is checked before anything runs; a test compares the list with a real summary), a
//! path into one of its lists (`arch_events.0.t_formed`, `arch_events.last.t_broken`,
//! `arch_events.len`, `wall_segments.3.mean_normal_pressure_pa`, `flow_rate_window_s.1`), or
//! one of the derived keys below, named for the questions sweeps ask.

use serde_json::Value;

/// Top-level summary keys holding one value (number, string, bool or null).
pub const SCALAR_KEYS: [&str; 30] = [
    "scenario",
    "figure",
    "dimension",
    "integrator",
    "dt",
    "steps",
    "sim_time_s",
    "settle_time_s",
    "wall_time_s",
    "particle_steps_per_s",
    "threads",
    "particles_initial",
    "particles_final",
    "discharged",
    "discharge_mode",
    "mean_flow_rate_kg_s",
    "mean_flow_rate_particles_s",
    "inserted",
    "reinserted",
    "lost",
    "bottom_wall_mean_normal_pressure_pa",
    "pressure_thickness_m",
    "mass_model",
    "status",
    "stop_reason",
    "started_from",
    "state_saved",
    "neighbour_builds",
    "frames",
    "recording",
];

/// Top-level summary keys holding a list of records, with the records' fields.
pub const LIST_KEYS: [(&str, &[&str]); 3] = [
    ("discharge_series", &["t_s", "count", "mass_kg"]),
    (
        "wall_segments",
        &[
            "wall",
            "index",
            "a_m",
            "b_m",
            "mean_normal_pressure_pa",
            "mean_shear_pressure_pa",
        ],
    ),
    (
        "arch_events",
        &[
            "t_formed",
            "t_detected",
            "t_broken",
            "n_particles",
            "span_m",
            "height_m",
            "particle_ids",
        ],
    ),
];

/// Top-level summary keys holding a short list of plain values (a window, a pair).
pub const ARRAY_KEYS: [&str; 3] = ["flow_rate_window_s", "pressure_window_s", "damping"];

/// Keys computed from the summary.
pub const DERIVED_KEYS: [(&str, &str); 3] = [
    (
        "arch_count",
        "the number of arches detected over the outlet",
    ),
    (
        "clogged",
        "true when the last arch held to the end of the run (the outlet was blocked)",
    ),
    (
        "first_arch_formed_s",
        "when the flow stopped behind the first arch (s), empty without one",
    ),
];

/// The keys a table keeps when the sweep file names none.
pub fn default_keys() -> Vec<String> {
    [
        "status",
        "sim_time_s",
        "wall_time_s",
        "particles_initial",
        "discharged",
        "mean_flow_rate_kg_s",
        "bottom_wall_mean_normal_pressure_pa",
        "arch_count",
        "clogged",
    ]
    .map(String::from)
    .to_vec()
}

fn is_selector(s: &str) -> bool {
    s == "len" || s == "first" || s == "last" || s.parse::<usize>().is_ok()
}

/// Checks a key; the error says what is known.
pub fn check(key: &str) -> Result<(), String> {
    let segs: Vec<&str> = key.split('.').collect();
    let head = segs[0];
    let known = || {
        format!(
            "the summary's keys are {}; lists take .N, .first, .last or .len ({}), derived keys \
             are {}",
            SCALAR_KEYS.join(", "),
            LIST_KEYS
                .iter()
                .map(|(k, _)| *k)
                .chain(ARRAY_KEYS)
                .collect::<Vec<_>>()
                .join(", "),
            DERIVED_KEYS.map(|(k, _)| k).join(", ")
        )
    };
    if DERIVED_KEYS.iter().any(|(k, _)| *k == key) || SCALAR_KEYS.contains(&key) {
        return Ok(());
    }
    if SCALAR_KEYS.contains(&head) || DERIVED_KEYS.iter().any(|(k, _)| *k == head) {
        return Err(format!(
            "\"{key}\": `{head}` holds one value, nothing is inside it; keep \"{head}\""
        ));
    }
    if ARRAY_KEYS.contains(&head) {
        return match segs.len() {
            1 => Ok(()),
            2 if is_selector(segs[1]) => Ok(()),
            _ => Err(format!(
                "\"{key}\": `{head}` is a list of plain values; keep \"{head}\" or \
                 \"{head}.0\", \"{head}.1\", \"{head}.len\""
            )),
        };
    }
    if let Some((_, fields)) = LIST_KEYS.iter().find(|(k, _)| *k == head) {
        let ok = match segs.len() {
            1 => true,
            2 => is_selector(segs[1]),
            3 => is_selector(segs[1]) && segs[1] != "len" && fields.contains(&segs[2]),
            _ => false,
        };
        return if ok {
            Ok(())
        } else {
            Err(format!(
                "\"{key}\": `{head}` is a list of records with the fields {}; keep e.g. \
                 \"{head}.len\", \"{head}.0.{}\" or \"{head}.last.{}\"",
                fields.join(", "),
                fields[0],
                fields[0]
            ))
        };
    }
    Err(format!(
        "\"{key}\" is not a summary key; {} (README \"Sweeps\")",
        known()
    ))
}

fn select<'a>(v: &'a Value, sel: &str) -> Option<Value> {
    let a = v.as_array()?;
    let pick = |x: Option<&'a Value>| x.cloned().unwrap_or(Value::Null);
    Some(match sel {
        "len" => Value::from(a.len()),
        "first" => pick(a.first()),
        "last" => pick(a.last()),
        n => pick(n.parse::<usize>().ok().and_then(|i| a.get(i))),
    })
}

/// The value of a (checked) key in a summary; null where the summary has none.
pub fn extract(summary: &Value, key: &str) -> Value {
    let arches = summary.get("arch_events").and_then(Value::as_array);
    match key {
        "arch_count" => return arches.map_or(Value::Null, |a| Value::from(a.len())),
        "clogged" => {
            return arches.map_or(Value::Null, |a| {
                Value::Bool(
                    a.last()
                        .is_some_and(|e| e.get("t_broken") == Some(&Value::Null)),
                )
            })
        }
        "first_arch_formed_s" => {
            return arches
                .and_then(|a| a.first())
                .and_then(|e| e.get("t_formed"))
                .cloned()
                .unwrap_or(Value::Null)
        }
        _ => {}
    }
    let mut segs = key.split('.');
    let mut v = match segs.next().and_then(|h| summary.get(h)) {
        Some(v) => v.clone(),
        None => return Value::Null,
    };
    if let Some(sel) = segs.next() {
        v = select(&v, sel).unwrap_or(Value::Null);
    }
    if let Some(field) = segs.next() {
        v = v.get(field).cloned().unwrap_or(Value::Null);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_and_derived_keys_read_the_summary() {
        let s: Value = serde_json::from_str(
            r#"{"status": "completed", "discharged": 12, "flow_rate_window_s": [0.5, 1.5],
                "arch_events": [{"t_formed": 1.0, "t_broken": 2.0}, {"t_formed": 3.0, "t_broken": null}],
                "wall_segments": [{"mean_normal_pressure_pa": 7.5}]}"#,
        )
        .unwrap();
        assert_eq!(extract(&s, "status"), Value::from("completed"));
        assert_eq!(extract(&s, "arch_count"), Value::from(2));
        assert_eq!(extract(&s, "clogged"), Value::Bool(true));
        assert_eq!(extract(&s, "first_arch_formed_s"), Value::from(1.0));
        assert_eq!(extract(&s, "arch_events.last.t_formed"), Value::from(3.0));
        assert_eq!(extract(&s, "flow_rate_window_s.1"), Value::from(1.5));
        assert_eq!(
            extract(&s, "wall_segments.0.mean_normal_pressure_pa"),
            Value::from(7.5)
        );
        assert_eq!(extract(&s, "wall_segments.4.index"), Value::Null);
        assert_eq!(extract(&s, "mean_flow_rate_kg_s"), Value::Null);
    }

    #[test]
    fn bad_keys_are_refused_with_the_known_ones() {
        for ok in [
            "status",
            "clogged",
            "arch_events.len",
            "arch_events.0.t_formed",
            "flow_rate_window_s.0",
        ] {
            assert!(check(ok).is_ok(), "{ok}");
        }
        assert!(check("flow_rate")
            .unwrap_err()
            .contains("mean_flow_rate_kg_s"));
        assert!(check("status.0").unwrap_err().contains("holds one value"));
        assert!(check("arch_events.0.span").unwrap_err().contains("span_m"));
    }
}
