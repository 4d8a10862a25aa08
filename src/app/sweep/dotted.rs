//! Dotted scenario keys in the sweep file's `[set]` and `[axes]`: the tables' leaves as key
//! paths, and the clashes between them (a key given twice, a key inside another's value).
//!
//! Sub-tables and TOML dotted keys are path segments, values (inline tables too) are leaves,
//! and a quoted key with dots (`"silo.outlet_width_m"`) is split into its segments, so the
//! three ways of writing a key give the same path.

use super::spec::{type_name, Axis, Cx, SetKey, SweepError};
use std::ops::Range;
use toml_edit::{Item, Table, Value};

/// Where a key of a table is written.
pub(super) fn key_span(t: &Table, k: &str) -> Option<Range<usize>> {
    t.get_key_value(k).and_then(|(key, _)| key.span())
}

/// A leaf: its path, its value and its line.
pub(super) type Leaf<'a> = (Vec<String>, &'a Value, Option<usize>);

/// The leaves of `[set]` or `[axes]`: sub-tables and dotted keys are path segments, values
/// (inline tables too) are leaves; a quoted key with dots is split into segments.
pub(super) fn flatten<'a>(
    cx: &Cx,
    section: &str,
    t: &'a Table,
) -> Result<Vec<Leaf<'a>>, SweepError> {
    fn walk<'a>(
        cx: &Cx,
        section: &str,
        t: &'a Table,
        prefix: &[String],
        out: &mut Vec<Leaf<'a>>,
    ) -> Result<(), SweepError> {
        for (k, item) in t.iter() {
            let mut path = prefix.to_vec();
            for seg in k.split('.') {
                if seg.is_empty() {
                    return Err(cx.err(
                        &format!("{section}.{k}"),
                        key_span(t, k),
                        "a key has an empty segment; write the dotted scenario key, e.g. \
                         \"silo.outlet_width_m\"",
                    ));
                }
                path.push(seg.to_string());
            }
            match item {
                Item::Table(sub) => walk(cx, section, sub, &path, out)?,
                Item::Value(v) => {
                    let line = cx.line(v.span().or_else(|| key_span(t, k)));
                    out.push((path, v, line));
                }
                other => {
                    return Err(cx.err(
                        &format!("{section}.{}", path.join(".")),
                        other.span(),
                        format!(
                            "got {}; give a value (in [axes]: a list of values)",
                            type_name(other)
                        ),
                    ))
                }
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(cx, section, t, &[], &mut out)?;
    Ok(out)
}

/// The same key twice, or a key inside another one's value, cannot both be written.
pub(super) fn check_clashes(cx: &Cx, set: &[SetKey], axes: &[Axis]) -> Result<(), SweepError> {
    let all: Vec<(&str, &[String], Option<usize>)> = set
        .iter()
        .map(|s| ("set", s.path.as_slice(), s.line))
        .chain(axes.iter().map(|a| ("axes", a.path.as_slice(), a.line)))
        .collect();
    for (i, (sec_a, a, _)) in all.iter().enumerate() {
        for (sec_b, b, line_b) in &all[i + 1..] {
            let (short, long) = if a.len() <= b.len() { (a, b) } else { (b, a) };
            if long.starts_with(short) {
                let (ka, kb) = (a.join("."), b.join("."));
                let msg = if a.len() == b.len() {
                    format!(
                        "`{ka}` is given twice (in [{sec_a}] and [{sec_b}]); keep one: a key is \
                         either fixed ([set]) or an axis"
                    )
                } else {
                    format!(
                        "`{}` lies inside `{}` (in [{sec_a}] and [{sec_b}]); give one of them: \
                         either the whole value or the key inside it",
                        long.join("."),
                        short.join(".")
                    )
                };
                return Err(SweepError {
                    line: *line_b,
                    ..cx.err(&format!("{sec_b}.{kb}"), None, msg)
                });
            }
        }
    }
    Ok(())
}
