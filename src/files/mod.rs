//! seampilot's own files: tool definitions and taught paths (versioned JSON),
//! and the exporters/importers for controller languages.

pub mod export;
pub mod history;
pub mod import;
pub mod input;
pub mod limits;
pub mod output;
pub mod path;
pub mod report;
pub mod tool;

use std::time::{SystemTime, UNIX_EPOCH};

/// The current UTC time as RFC 3339 (`2026-12-13T14:05:09Z`), for file metadata.
#[must_use]
pub fn now_rfc3339() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    rfc3339_from_unix(secs)
}

/// Format seconds since 1970 as RFC 3339 UTC (proleptic Gregorian calendar).
#[must_use]
pub fn rfc3339_from_unix(secs: u64) -> String {
    let days = (secs / 86_400).cast_signed();
    let rem = secs % 86_400;
    // Howard Hinnant's civil-from-days algorithm.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn rfc3339_check() {
        for ok in [
            "2026-12-13T14:05:09Z",
            "2000-02-29T00:00:00.125Z",
            "2026-01-01T23:59:60+01:00",
        ] {
            assert_eq!(super::check_rfc3339(ok), Ok(()), "{ok}");
        }
        for bad in [
            "2026-12-13",
            "2026-13-01T00:00:00Z",
            "2001-02-29T00:00:00Z",
            "2026-12-13T24:00:00Z",
            "2026-12-13T14:05:09",
            "2026-12-13T14:05:09+1:00",
            "yesterday at noon, roughly",
        ] {
            assert!(super::check_rfc3339(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn rfc3339_known_dates() {
        assert_eq!(super::rfc3339_from_unix(0), "1970-01-01T00:00:00Z");
        assert_eq!(
            super::rfc3339_from_unix(951_782_400),
            "2000-02-29T00:00:00Z"
        );
        assert_eq!(
            super::rfc3339_from_unix(1_797_170_709),
            "2026-12-13T14:05:09Z"
        );
    }
}

/// A seampilot file that cannot be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FileError {
    /// The file system said no.
    #[error("{action} failed: {source}: {path}")]
    Io {
        /// "reading" or "writing".
        action: &'static str,
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The content is not a valid file of this kind.
    #[error("invalid {what}: {}{message}: {path}", field.as_ref().map(|f| format!("field `{f}`: ")).unwrap_or_default())]
    Invalid {
        /// "tool file", "path file".
        what: &'static str,
        /// The file.
        path: String,
        /// The field at fault, as a path (`points[3].location`), where known.
        field: Option<String>,
        /// What is wrong.
        message: String,
    },
}

/// Read a versioned JSON file: `schema` must match, `version` must be one we
/// read, every field must parse; the error names the file and the field.
pub(crate) fn read_json<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    what: &'static str,
    schema: &str,
    max_version: u32,
) -> Result<T, FileError> {
    let shown = path.display().to_string();
    let text =
        input::read_text_limited(path, input::MAX_INPUT_BYTES).map_err(|source| FileError::Io {
            action: "reading",
            path: shown.clone(),
            source,
        })?;
    parse_json(&text, &shown, what, schema, max_version)
}

/// [`read_json`] on text already in memory; `shown` names it in errors.
pub(crate) fn parse_json<T: serde::de::DeserializeOwned>(
    text: &str,
    shown: &str,
    what: &'static str,
    schema: &str,
    max_version: u32,
) -> Result<T, FileError> {
    let invalid = |field: Option<String>, message: String| FileError::Invalid {
        what,
        path: shown.to_owned(),
        field,
        message,
    };
    // JSON has no NaN or infinity, yet other programs write them (`NaN`,
    // `Infinity`, `1e999`): quoted, they parse, and the field can be named.
    let (text, non_finite) = quote_non_finite(text);
    let text = text.as_ref();
    // Schema and version first, so an old or foreign file gets the right message.
    let head: serde_json::Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => {
            // A JSON-lines file (a teach journal) says what it is on its first line.
            let first: Option<serde_json::Value> = text
                .lines()
                .next()
                .and_then(|l| serde_json::from_str(l).ok());
            if let Some(found) = first
                .as_ref()
                .and_then(|v| v.get("schema"))
                .and_then(serde_json::Value::as_str)
                .filter(|s| *s != schema)
            {
                return Err(invalid(
                    Some("schema".into()),
                    wrong_kind(found, schema, what),
                ));
            }
            return Err(invalid(None, format!("not JSON: {e}")));
        }
    };
    if non_finite && let Some((field, token)) = find_non_finite(&head, String::new()) {
        return Err(invalid(
            (!field.is_empty()).then_some(field),
            format!("`{token}` is not a finite number (JSON has no NaN or infinity)"),
        ));
    }
    match head.get("schema").and_then(serde_json::Value::as_str) {
        Some(s) if s == schema => {}
        Some(s) => {
            return Err(invalid(Some("schema".into()), wrong_kind(s, schema, what)));
        }
        None => {
            let hint = if head.is_object() {
                " — a JSON file without one is a report a command printed (`--json`), not a file to load"
            } else {
                ""
            };
            return Err(invalid(
                Some("schema".into()),
                format!("missing (expected \"{schema}\"){hint}"),
            ));
        }
    }
    match head.get("version").and_then(serde_json::Value::as_u64) {
        Some(v) if v >= 1 && v <= u64::from(max_version) => {}
        Some(v) => {
            return Err(invalid(
                Some("version".into()),
                format!("version {v} is not one this seampilot reads (1 … {max_version})"),
            ));
        }
        None => {
            return Err(invalid(
                Some("version".into()),
                "missing or not a whole number".into(),
            ));
        }
    }
    // Orientations an export carried beside `trans` (`--rotation`): checked, then dropped.
    let mut head = head;
    let stripped = strip_derived_rotations(&mut head, "")
        .map_err(|(field, message)| invalid(Some(field), message))?;
    let restated;
    let text = if stripped {
        restated = head.to_string();
        restated.as_str()
    } else {
        text
    };
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let field = e.path().to_string();
        invalid((field != ".").then_some(field), e.inner().to_string())
    })
}

/// How far a carried `rotation_matrix` or `quaternion_wxyz` may differ from
/// the rotation of its `trans` (per entry; a quaternion and its negative are
/// the same rotation).
const DERIVED_ROTATION_TOLERANCE: f64 = 1e-9;

/// Check and remove the `rotation_matrix` / `quaternion_wxyz` that JSON
/// exports with `--rotation` put beside a `trans` or `location`; whether any
/// was there. The error names the field and says by how much it disagrees.
fn strip_derived_rotations(v: &mut serde_json::Value, at: &str) -> Result<bool, (String, String)> {
    use serde_json::Value;
    let mut any = false;
    match v {
        Value::Object(map) => {
            for (key, form) in [
                ("rotation_matrix", export::RotationColumns::Matrix),
                ("quaternion_wxyz", export::RotationColumns::Quaternion),
            ] {
                let Some(carried) = map.remove(key) else {
                    continue;
                };
                any = true;
                let field = if at.is_empty() {
                    key.to_owned()
                } else {
                    format!("{at}.{key}")
                };
                let sibling = map.get("trans").or_else(|| map.get("location"));
                let trans: Option<[f64; 6]> =
                    sibling.and_then(|t| serde_json::from_value(t.clone()).ok());
                let Some(trans) = trans else {
                    return Err((
                        field,
                        "only beside a `trans` or `location` of six numbers".into(),
                    ));
                };
                let want = form.values(&trans);
                let got: Vec<f64> = match form {
                    export::RotationColumns::Matrix => {
                        serde_json::from_value::<[[f64; 3]; 3]>(carried).map(|m| m.concat())
                    }
                    _ => serde_json::from_value::<[f64; 4]>(carried).map(|q| q.to_vec()),
                }
                .map_err(|e| (field.clone(), e.to_string()))?;
                let diff = |sign: f64| {
                    got.iter()
                        .zip(&want)
                        .map(|(g, w)| (g - sign * w).abs())
                        .fold(0.0, f64::max)
                };
                let off = if form == export::RotationColumns::Quaternion {
                    diff(1.0).min(diff(-1.0))
                } else {
                    diff(1.0)
                };
                if !(off <= DERIVED_ROTATION_TOLERANCE) {
                    return Err((
                        field,
                        format!(
                            "disagrees with the `trans` beside it (by {off:.3e}); edit `trans`, the orientation seampilot uses, and drop this"
                        ),
                    ));
                }
            }
            for (k, child) in map.iter_mut() {
                let field = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                any |= strip_derived_rotations(child, &field)?;
            }
        }
        Value::Array(items) => {
            for (i, child) in items.iter_mut().enumerate() {
                any |= strip_derived_rotations(child, &format!("{at}[{i}]"))?;
            }
        }
        _ => {}
    }
    Ok(any)
}

/// The `schema` a seampilot JSON file declares, if it has one. Numbers JSON
/// cannot hold (`NaN`, `1e999`) do not hide it, so the loader can then name
/// the field they are in.
#[must_use]
pub fn declared_schema(text: &str) -> Option<String> {
    let (text, _) = quote_non_finite(text);
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("schema")?.as_str().map(str::to_owned)
}

/// What a file of schema `found` is, for a message when `expected` was wanted.
fn wrong_kind(found: &str, expected: &str, what: &str) -> String {
    let kind = match found {
        "seampilot.tool" => "a tool file".to_owned(),
        "seampilot.path" => "a taught path file (`seampilot teach --out`)".to_owned(),
        "seampilot.journal" => {
            "a teach journal (make it a path with `seampilot recover`)".to_owned()
        }
        "seampilot.history" => "a calibration history entry".to_owned(),
        other => format!("a \"{other}\" file"),
    };
    format!("this is {kind}, not a {what} (expected \"{expected}\", found \"{found}\")")
}

/// The prefix of the strings [`quote_non_finite`] puts where a number was.
const NON_FINITE_MARK: &str = "\u{0}non-finite:";

/// `text` with every bare `NaN`, `Infinity`, `-Infinity`, `inf` and every
/// number that overflows a double (`1e999`) turned into a marked string, and
/// whether there was one. Strings are left alone.
fn quote_non_finite(text: &str) -> (std::borrow::Cow<'_, str>, bool) {
    let b = text.as_bytes();
    let mut out = String::new();
    let (mut copied, mut i, mut in_string) = (0, 0, false);
    while i < b.len() {
        let c = b[i];
        if in_string {
            match c {
                b'\\' => i += 1,
                b'"' => in_string = false,
                _ => {}
            }
            i += 1;
            continue;
        }
        if c == b'"' {
            in_string = true;
            i += 1;
            continue;
        }
        let starts = c == b'-' || c.is_ascii_alphanumeric() || c == b'.';
        if !starts {
            i += 1;
            continue;
        }
        let start = i;
        i += 1;
        while i < b.len() && (b[i].is_ascii_alphanumeric() || matches!(b[i], b'.' | b'+' | b'-')) {
            i += 1;
        }
        let token = &text[start..i];
        let word = token.trim_start_matches('-');
        let bad = matches!(
            word.to_ascii_lowercase().as_str(),
            "nan" | "inf" | "infinity"
        ) || (word.starts_with(|d: char| d.is_ascii_digit())
            && token.parse::<f64>().is_ok_and(f64::is_infinite));
        if bad {
            out.push_str(&text[copied..start]);
            out.push('"');
            out.push_str("\\u0000non-finite:"); // NON_FINITE_MARK, JSON-escaped
            out.push_str(token);
            out.push('"');
            copied = i;
        }
    }
    if copied == 0 {
        (std::borrow::Cow::Borrowed(text), false)
    } else {
        out.push_str(&text[copied..]);
        (std::borrow::Cow::Owned(out), true)
    }
}

/// The field path (`trans[0]`, `calibration.sigma_um[1]`) and original text
/// of the first marked string in `v`.
fn find_non_finite(v: &serde_json::Value, at: String) -> Option<(String, String)> {
    match v {
        serde_json::Value::String(s) => s
            .strip_prefix(NON_FINITE_MARK)
            .map(|token| (at, token.to_owned())),
        serde_json::Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, x)| find_non_finite(x, format!("{at}[{i}]"))),
        serde_json::Value::Object(map) => map.iter().find_map(|(k, x)| {
            let field = if at.is_empty() {
                k.clone()
            } else {
                format!("{at}.{k}")
            };
            find_non_finite(x, field)
        }),
        _ => None,
    }
}

/// Write JSON atomically (temporary file, fsync, rename), so a crash never
/// leaves half a file where a good one was.
pub(crate) fn write_json<T: serde::Serialize>(
    path: &std::path::Path,
    value: &T,
) -> Result<(), FileError> {
    output::write_atomic(path, json_text(path, value)?.as_bytes())
}

/// `value` as pretty JSON with a final newline; `path` names it in errors.
pub(crate) fn json_text<T: serde::Serialize>(
    path: &std::path::Path,
    value: &T,
) -> Result<String, FileError> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| FileError::Io {
        action: "writing",
        path: path.display().to_string(),
        source: std::io::Error::other(e),
    })?;
    text.push('\n');
    Ok(text)
}

/// Check an RFC 3339 date-time (`2026-12-13T14:05:09Z`, fractions of a second
/// and `±hh:mm` offsets allowed); the message says what is wrong.
pub(crate) fn check_rfc3339(s: &str) -> Result<(), String> {
    let bad = |why: &str| Err(format!("`{s}` is not an RFC 3339 date-time ({why})"));
    let b = s.as_bytes();
    let digits = |from: usize, n: usize| -> Option<u32> {
        let part = s.get(from..from + n)?;
        part.bytes()
            .all(|c| c.is_ascii_digit())
            .then(|| part.parse().ok())
            .flatten()
    };
    if b.len() < 20 {
        return bad("too short; expected YYYY-MM-DDThh:mm:ssZ");
    }
    let (Some(year), Some(month), Some(day), Some(hour), Some(min), Some(sec)) = (
        digits(0, 4),
        digits(5, 2),
        digits(8, 2),
        digits(11, 2),
        digits(14, 2),
        digits(17, 2),
    ) else {
        return bad("expected YYYY-MM-DDThh:mm:ss");
    };
    if b[4] != b'-'
        || b[7] != b'-'
        || !matches!(b[10], b'T' | b't' | b' ')
        || b[13] != b':'
        || b[16] != b':'
    {
        return bad("expected YYYY-MM-DDThh:mm:ss");
    }
    let leap = year % 4 == 0 && (year % 100 != 0 || year % 400 == 0);
    let month_days = [
        31,
        if leap { 29 } else { 28 },
        31,
        30,
        31,
        30,
        31,
        31,
        30,
        31,
        30,
        31,
    ];
    if !(1..=12).contains(&month) {
        return bad("month out of range");
    }
    if day == 0 || day > month_days[month as usize - 1] {
        return bad("day out of range");
    }
    if hour > 23 || min > 59 || sec > 60 {
        return bad("time out of range");
    }
    let mut rest = &s[19..];
    if let Some(frac) = rest.strip_prefix('.') {
        let n = frac.bytes().take_while(u8::is_ascii_digit).count();
        if n == 0 {
            return bad("empty fraction of a second");
        }
        rest = &frac[n..];
    }
    match rest {
        "Z" | "z" => Ok(()),
        _ if rest.len() == 6
            && matches!(rest.as_bytes()[0], b'+' | b'-')
            && rest.as_bytes()[3] == b':'
            && digits(s.len() - 5, 2).is_some_and(|h| h <= 23)
            && digits(s.len() - 2, 2).is_some_and(|m| m <= 59) =>
        {
            Ok(())
        }
        _ => bad("expected Z or an offset ±hh:mm at the end"),
    }
}

/// Check that every number in `values` is finite; `field` names them.
pub(crate) fn check_finite(values: &[f64], field: &str) -> Result<(), (String, String)> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err((field.to_owned(), "numbers must be finite".to_owned()))
    }
}
