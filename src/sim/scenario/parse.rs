//! Reading scenario text: TOML into the file format, and the errors that
//! name the file, the 1-based line and the key (`workpiece[2].frame`) with
//! what was expected. The checks of the values are in `validate`.

use std::fmt;
use std::path::Path;

use super::Scenario;
use super::file::FileSpec;

/// A scenario file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file cannot be read.
    #[error("cannot read scenario: {source}: {path}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a valid scenario.
    #[error("invalid scenario: {}{}{message}: {path}",
        line.map(|l| format!("line {l}, ")).unwrap_or_default(),
        key.as_ref().map(|k| format!("key `{k}`: ")).unwrap_or_default())]
    Invalid {
        /// The file (or `<built-in>`).
        path: String,
        /// 1-based line, where known.
        line: Option<usize>,
        /// The key at fault, as a path (`workpiece[2].frame`), where known.
        key: Option<String>,
        /// What was expected.
        message: String,
    },
}

impl Scenario {
    /// Parse and validate scenario text; `path` names it in errors, `dir`
    /// resolves a relative robot model file.
    ///
    /// # Errors
    /// As [`Scenario::from_file`].
    pub fn from_str_at(text: &str, path: &str, dir: Option<&Path>) -> Result<Self, ScenarioError> {
        let ctx = Ctx { text, path };
        let de = toml::Deserializer::parse(text).map_err(|e| ctx.toml_error(&e, None))?;
        let spec: FileSpec = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = clean_key(&e.path().to_string());
            let key = (key != ".").then_some(key);
            ctx.toml_error(e.inner(), key)
        })?;
        ctx.build(spec, dir)
    }
}

/// A number as a message shows it: `1e308`, not 309 digits.
pub(super) fn short_number(v: f64) -> String {
    if v.abs() >= 1e6 {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// A key path as the user wrote it: serde's internal name for a spanned
/// value removed, and workpieces counted from 1 as in every other message
/// (`workpiece[0].$__serde_spanned_private_value.length` → `workpiece[1].length`).
fn clean_key(key: &str) -> String {
    const INTERNAL: &str = "$__serde_spanned_private_value";
    let parts: Vec<&str> = key.split('.').filter(|p| *p != INTERNAL).collect();
    let mut out = parts.join(".");
    if let Some(rest) = out.strip_prefix("workpiece[")
        && let Some((n, tail)) = rest.split_once(']')
        && let Ok(i) = n.parse::<usize>()
    {
        out = format!("workpiece[{}]{tail}", i + 1);
    }
    out
}

/// The 1-based line of `key` (`robot.accel_mm_s2`, `seed`) in TOML `text`:
/// the line of `name = ...` inside the table `[section]`; for keys whose
/// value carries no position, so a range error still names its line.
fn line_of_key(text: &str, key: &str) -> Option<usize> {
    let (section, name) = key.rsplit_once('.').unwrap_or(("", key));
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix('[') {
            current.clear();
            current.push_str(
                h.trim_start_matches('[')
                    .split(']')
                    .next()
                    .unwrap_or("")
                    .trim(),
            );
            continue;
        }
        if current == section
            && let Some(rest) = t.strip_prefix(name)
            && rest.trim_start().starts_with('=')
        {
            return Some(i + 1);
        }
    }
    None
}

/// A scenario text being read: its text (for lines) and its name (for errors).
pub(super) struct Ctx<'a> {
    pub(super) text: &'a str,
    pub(super) path: &'a str,
}

impl Ctx<'_> {
    fn line_of(&self, offset: usize) -> usize {
        self.text[..offset.min(self.text.len())]
            .bytes()
            .filter(|b| *b == b'\n')
            .count()
            + 1
    }

    fn toml_error(&self, e: &toml::de::Error, key: Option<String>) -> ScenarioError {
        ScenarioError::Invalid {
            path: self.path.to_owned(),
            line: e.span().map(|s| self.line_of(s.start)),
            key,
            message: e.message().trim().to_owned(),
        }
    }

    pub(super) fn err(
        &self,
        span: Option<std::ops::Range<usize>>,
        key: &str,
        message: impl fmt::Display,
    ) -> ScenarioError {
        ScenarioError::Invalid {
            path: self.path.to_owned(),
            line: span
                .map(|s| self.line_of(s.start))
                .or_else(|| line_of_key(self.text, key)),
            key: Some(key.to_owned()),
            message: message.to_string(),
        }
    }
}
