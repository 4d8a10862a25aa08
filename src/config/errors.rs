//! Scenario errors: what is wrong, at which key and line of the file, and what to do.

use std::fmt;

/// A scenario that could not be read, with where and how to fix it.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// Dotted key, e.g. `silo.outlet_width_m`.
    pub key: String,
    /// 1-based line in the file, when known.
    pub line: Option<usize>,
    /// What is wrong and what to do.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(
                f,
                "scenario error at `{}` (line {}): {}",
                self.key, l, self.message
            ),
            None => write!(f, "scenario error at `{}`: {}", self.key, self.message),
        }
    }
}

impl std::error::Error for ScenarioError {}

/// The 1-based line of the dotted key `path` in the TOML text `src`, if it is there.
pub(crate) fn line_of(src: &str, path: &[&str]) -> Option<usize> {
    let doc = toml_edit::ImDocument::parse(src).ok()?;
    let mut item = doc.as_item();
    let mut span = None;
    for seg in path {
        let next = if let Ok(i) = seg.parse::<usize>() {
            item.get(i)
        } else {
            if let Some(t) = item.as_table_like() {
                if let Some((k, _)) = t.get_key_value(seg) {
                    span = k.span().or(span);
                }
            }
            item.get(*seg)
        };
        match next {
            Some(n) => {
                item = n;
                span = item.span().or(span);
            }
            None => break,
        }
    }
    let off = span?.start;
    Some(src[..off.min(src.len())].matches('\n').count() + 1)
}

/// The dotted key nearest a byte span, for serde errors that carry only a span.
pub(crate) fn key_at(src: &str, span: Option<std::ops::Range<usize>>) -> String {
    let Some(span) = span else {
        return "(file)".into();
    };
    let before = &src[..span.start.min(src.len())];
    let section = before
        .lines()
        .rev()
        .find_map(|l| {
            let t = l.trim();
            t.strip_prefix("[[")
                .and_then(|r| r.strip_suffix("]]"))
                .or_else(|| t.strip_prefix('[').and_then(|r| r.strip_suffix(']')))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_default();
    let at = span.start.min(src.len());
    let line_start = src[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = src[line_start..].lines().next().unwrap_or("");
    let key = line.split('=').next().unwrap_or("").trim();
    match (section.is_empty(), key.is_empty() || key.starts_with('[')) {
        (true, _) => key.to_string(),
        (false, true) => section,
        (false, false) => format!("{section}.{key}"),
    }
}
