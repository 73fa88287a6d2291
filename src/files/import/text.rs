//! What every importer needs from the text: line numbers for byte offsets
//! (in logarithmic time, so 100 000 definitions stay linear), comments blanked
//! out with offsets kept, bracket matching without recursion, and numbers read
//! strictly — a comma decimal, a non-finite value or an offset no tool has is
//! refused with the line, never read as something else.

use super::ImportError;

/// The largest tool offset (mm) an import accepts on any axis: no tool on a
/// welding robot's flange reaches further; a bigger number is a unit mix-up
/// or a corrupt file.
pub const MAX_TOOL_OFFSET_MM: f64 = 5000.0;

/// The largest angle (deg) an import accepts: every controller writes its
/// angles within one turn.
pub const MAX_ANGLE_DEG: f64 = 360.0;

/// How deep brackets may nest in one definition (a RAPID `tooldata` needs 3).
pub const MAX_NESTING: usize = 16;

pub(super) fn syntax(line: usize, message: impl Into<String>) -> ImportError {
    ImportError::Syntax {
        line,
        message: message.into(),
    }
}

pub(super) fn value(line: usize, message: impl Into<String>) -> ImportError {
    ImportError::Value {
        line,
        message: message.into(),
    }
}

/// At most `n` characters of `s`, for quoting a part of a hostile line.
pub(super) fn shown(s: &str, n: usize) -> String {
    let s = s.trim();
    if s.chars().count() <= n {
        s.to_owned()
    } else {
        let head: String = s.chars().take(n).collect();
        format!("{head}…")
    }
}

/// Byte offsets of line starts, for 1-based line numbers.
#[derive(Debug)]
pub(super) struct Lines(Vec<usize>);

impl Lines {
    pub(super) fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(
            text.bytes()
                .enumerate()
                .filter(|(_, b)| *b == b'\n')
                .map(|(i, _)| i + 1),
        );
        Self(starts)
    }

    /// The 1-based line of byte `offset`.
    pub(super) fn of(&self, offset: usize) -> usize {
        self.0.partition_point(|&s| s <= offset)
    }

    /// The byte offset where the line holding `offset` starts.
    pub(super) fn start_of(&self, offset: usize) -> usize {
        self.0[self.of(offset) - 1]
    }
}

/// `text` with every comment (from `marker` to the end of the line, outside
/// double-quoted strings) blanked out, offsets kept.
pub(super) fn blank_comments(text: &str, marker: char) -> String {
    let mut out = String::with_capacity(text.len());
    let (mut in_string, mut in_comment) = (false, false);
    for c in text.chars() {
        if c == '\n' {
            (in_string, in_comment) = (false, false);
            out.push(c);
        } else if in_comment {
            out.extend(std::iter::repeat_n(' ', c.len_utf8()));
        } else {
            if c == '"' {
                in_string = !in_string;
            } else if c == marker && !in_string {
                in_comment = true;
                out.push(' ');
                continue;
            }
            out.push(c);
        }
    }
    out
}

/// Case-insensitive byte offsets of `needle` (ASCII) in `hay`.
pub(super) fn find_all(hay: &str, needle: &str) -> Vec<usize> {
    let (h, n) = (hay.as_bytes(), needle.as_bytes());
    if h.len() < n.len() {
        return Vec::new();
    }
    (0..=h.len() - n.len())
        .filter(|&i| h[i..i + n.len()].eq_ignore_ascii_case(n))
        .collect()
}

/// Whether the byte before `at` continues an identifier (so a match at `at`
/// is the tail of a longer word).
pub(super) fn inside_word(text: &str, at: usize) -> bool {
    text[..at]
        .chars()
        .next_back()
        .is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.' || c == '$')
}

/// The text from `open` (the offset of an opening bracket) to its matching
/// closing bracket, without the brackets, and the offset after it. Counts
/// only its own kind of bracket; iterative, so any depth is safe.
pub(super) fn bracketed(
    text: &str,
    open: usize,
    line: usize,
) -> Result<(&str, usize), ImportError> {
    let b = text.as_bytes();
    let (o, c) = match b[open] {
        b'(' => (b'(', b')'),
        b'[' => (b'[', b']'),
        _ => (b'{', b'}'),
    };
    let mut depth = 0usize;
    for (i, &ch) in b.iter().enumerate().skip(open) {
        if ch == o {
            depth += 1;
        } else if ch == c {
            depth -= 1;
            if depth == 0 {
                return Ok((&text[open + 1..i], i + 1));
            }
        }
    }
    Err(syntax(line, format!("`{}` is never closed", o as char)))
}

/// The identifier (letters, digits, `_ . $ [ ]`) that ends `before`, if any.
pub(super) fn trailing_name(before: &str) -> &str {
    let t = before.trim_end();
    // The end of the last character that is not part of a name: a BOM, a
    // zero-width space or `é` are several bytes long (a byte index past
    // its first byte would cut the character and panic).
    let start = t
        .char_indices()
        .rev()
        .find(|&(_, c)| !(c.is_ascii_alphanumeric() || "_.$[],".contains(c)))
        .map_or(0, |(i, c)| i + c.len_utf8());
    &t[start..]
}

/// Whether `s` is a plain identifier: a letter or `_`/`$` then letters,
/// digits, `_`.
pub(super) fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_' || c == '$')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// A number, read strictly: `what` names it in the message. A comma decimal
/// (`0,808`), `NaN`, `inf` and a value that overflows (`1e999`) are refused.
pub(super) fn number(s: &str, line: usize, what: &str) -> Result<f64, ImportError> {
    let t = s.trim();
    if t.is_empty() {
        return Err(syntax(line, format!("{what}: no value")));
    }
    if t.contains(',')
        && t.split(',')
            .all(|p| !p.trim().is_empty() && p.trim().parse::<f64>().is_ok())
    {
        return Err(syntax(
            line,
            format!(
                "{what}: `{}` has a comma as decimal point; write `{}`",
                shown(t, 40),
                shown(&t.replacen(',', ".", 1), 40)
            ),
        ));
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(value(
            line,
            format!("{what}: `{}` is not a finite number", shown(t, 40)),
        )),
        Err(_) => Err(syntax(
            line,
            format!("{what}: `{}` is not a number", shown(t, 40)),
        )),
    }
}

/// Check a tool offset component in mm.
pub(super) fn offset_mm(v: f64, line: usize, what: &str) -> Result<f64, ImportError> {
    if v.abs() > MAX_TOOL_OFFSET_MM {
        return Err(value(
            line,
            format!(
                "{what} = {v} mm is beyond {MAX_TOOL_OFFSET_MM} mm: no tool reaches that far (units, or a corrupt file?)"
            ),
        ));
    }
    Ok(v)
}

/// Check an angle in degrees.
pub(super) fn angle_deg(v: f64, line: usize, what: &str) -> Result<f64, ImportError> {
    if v.abs() > MAX_ANGLE_DEG {
        return Err(value(
            line,
            format!("{what} = {v}° is beyond ±{MAX_ANGLE_DEG}°: no controller writes that"),
        ));
    }
    Ok(v)
}

/// A number that must be a tool offset (mm); `what` names it, made only
/// for a message (100 000 definitions must not pay for six names each).
pub(super) fn offset_number(
    s: &str,
    line: usize,
    what: impl Fn() -> String,
) -> Result<f64, ImportError> {
    match fast(s) {
        Some(v) if v.abs() <= MAX_TOOL_OFFSET_MM => Ok(v),
        _ => offset_mm(number(s, line, &what())?, line, &what()),
    }
}

/// A number that must be an angle (deg); `what` as for [`offset_number`].
pub(super) fn angle_number(
    s: &str,
    line: usize,
    what: impl Fn() -> String,
) -> Result<f64, ImportError> {
    match fast(s) {
        Some(v) if v.abs() <= MAX_ANGLE_DEG => Ok(v),
        _ => angle_deg(number(s, line, &what())?, line, &what()),
    }
}

/// The common case of [`number`] without its checks' allocations: a plain
/// finite number with no comma.
fn fast(s: &str) -> Option<f64> {
    let t = s.trim();
    if t.contains(',') {
        return None;
    }
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// A hint for a list with more values than it should have.
pub(super) fn comma_hint(found: usize, expected: usize) -> &'static str {
    if found > expected {
        " (a comma used as the decimal point?)"
    } else {
        ""
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_by_binary_search() {
        let l = Lines::new("ab\ncd\n\nx");
        assert_eq!(
            [0, 2, 3, 5, 6, 7].map(|o| l.of(o)),
            [1, 1, 2, 2, 3, 4],
            "offset 2 is the first newline, still line 1"
        );
        assert_eq!(l.start_of(4), 3);
    }

    #[test]
    fn numbers_are_read_strictly() {
        assert_eq!(number(" 0.808 ", 1, "X").ok(), Some(0.808));
        for bad in [
            "0,808",
            "NaN",
            "inf",
            "-infinity",
            "1e999",
            "",
            "1..2",
            "0x10",
        ] {
            assert!(number(bad, 1, "X").is_err(), "{bad}");
        }
        let e = number("0,808", 4, "X").expect_err("comma");
        assert_eq!(
            e.to_string(),
            "line 4: X: `0,808` has a comma as decimal point; write `0.808`"
        );
        assert!(offset_mm(1e308, 1, "X").is_err());
        assert!(angle_deg(-361.0, 1, "A").is_err());
    }
}
