//! V+ programs: `TOOL location` (also `DO TOOL ..` at the monitor) and
//! `SET name = location`, one statement a line, `;` comments. A location is
//! any expression of the calculator ([`crate::geometry::expr`]) —
//! `TRANS(1,2,3,10,20,30):RZ(15)` is evaluated whole — and may name locations
//! set earlier in the file. `BASE` (which moves the world frame) and precision
//! points (`#name`, joint values) are not tools. When the file has a `TOOL`
//! statement (a path program) only that is the tool; otherwise each `SET` is
//! one.

use std::collections::HashMap;
use std::fmt::Write as _;

use super::text::{Lines, blank_comments, number, shown, syntax, value};
use super::{FoundTool, ImportError, NotTool, Scan};
use crate::geometry::{Location, RobotModel, expr};

/// The calculator's words: everything else in an expression is a variable.
const KEYWORDS: [&str; 9] = [
    "trans", "rx", "ry", "rz", "inverse", "shift", "frame", "joints", "by",
];

/// How many brackets and signs one expression may hold. The calculator
/// recurses on each; a real tool expression has a handful.
const MAX_OPERATORS: usize = 256;

/// The largest literal (mm or deg) a tool expression may hold.
const MAX_LITERAL: f64 = 1e5;

pub(super) fn scan(text: &str) -> Result<Scan, ImportError> {
    let clean = blank_comments(text, ';');
    let lines = Lines::new(&clean);
    let model = RobotModel::rx90();
    let mut scan = Scan::default();
    // Variables set so far: name (lower case) → its value or why it has none.
    let mut vars: HashMap<String, Result<Location, String>> = HashMap::new();
    let mut sets: Vec<(String, usize, Result<Location, ImportError>)> = Vec::new();
    let mut offset = 0;
    for raw in clean.split('\n') {
        let line = lines.of(offset);
        offset += raw.len() + 1;
        let stmt = raw.trim();
        let stmt = strip_word(stmt, "DO").unwrap_or(stmt);
        if let Some(rest) = strip_word(stmt, "TOOL") {
            if rest.is_empty() {
                continue; // `TOOL` alone: the null tool, nothing to import
            }
            let location = evaluate(rest, line, &vars, &model)?;
            scan.tools.push(FoundTool {
                label: "TOOL".into(),
                line,
                location,
            });
        } else if strip_word(stmt, "BASE").is_some() {
            scan.not_tools.push(NotTool {
                label: "BASE".into(),
                line,
                what: "the robot's base (V+ BASE moves the world frame)",
            });
        } else if let Some(rest) = strip_word(stmt, "SET") {
            let Some((name, rhs)) = rest.split_once('=') else {
                return Err(syntax(line, "SET: expected `SET name = location`"));
            };
            let name = name.trim();
            if name.starts_with('#') {
                scan.not_tools.push(NotTool {
                    label: name.to_owned(),
                    line,
                    what: "a precision point (joint values)",
                });
                continue;
            }
            if !is_vplus_name(name) {
                return Err(syntax(
                    line,
                    format!("SET: `{}` is not a location variable", shown(name, 40)),
                ));
            }
            let result = evaluate(rhs, line, &vars, &model);
            vars.insert(
                name.to_ascii_lowercase(),
                result.as_ref().map(|l| *l).map_err(ToString::to_string),
            );
            sets.push((name.to_owned(), line, result));
        }
    }
    if scan.tools.is_empty() {
        // No TOOL statement: every location set is a candidate, and one that
        // cannot be evaluated is an error, not a silent omission.
        for (label, line, result) in sets {
            scan.tools.push(FoundTool {
                label,
                line,
                location: result?,
            });
        }
    }
    Ok(scan)
}

/// `stmt` without its first word when that is `word` (case-insensitive).
fn strip_word<'a>(stmt: &'a str, word: &str) -> Option<&'a str> {
    let head = stmt.get(..word.len())?;
    let rest = &stmt[word.len()..];
    (head.eq_ignore_ascii_case(word)
        && (rest.is_empty() || rest.starts_with(|c: char| c.is_whitespace())))
    .then(|| rest.trim())
}

/// A V+ location variable: a letter, then letters, digits, `.` and `_`, with
/// an optional array index `[..]`.
fn is_vplus_name(s: &str) -> bool {
    let base = s
        .split_once('[')
        .map_or(s, |(b, i)| if i.ends_with(']') { b } else { "" });
    let mut chars = base.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '.' || c == '_')
}

/// Evaluate one location expression: variables replaced by their values,
/// literals checked, recursion bounded, then the calculator.
fn evaluate(
    expression: &str,
    line: usize,
    vars: &HashMap<String, Result<Location, String>>,
    model: &RobotModel,
) -> Result<Location, ImportError> {
    let e = expression.trim();
    let quoted = shown(e, 60);
    let operators = e.chars().filter(|c| matches!(c, '(' | '-' | '+')).count();
    if operators > MAX_OPERATORS {
        return Err(syntax(
            line,
            format!(
                "`{quoted}`: {operators} brackets and signs, more than the {MAX_OPERATORS} a location expression may hold"
            ),
        ));
    }
    let substituted = omitted_as_zero(&substitute(e, line, vars)?);
    check_literals(&substituted, line)?;
    let location = expr::eval(&substituted, model)
        .map_err(|err| syntax(line, format!("`{quoted}`: {err}")))?;
    if !location.is_finite() {
        return Err(value(line, format!("`{quoted}` is not a finite location")));
    }
    Ok(location)
}

/// `e` with every variable name replaced by `TRANS(..)` of its value (to the
/// last bit: Rust prints the shortest text that reads back the same double).
fn substitute(
    e: &str,
    line: usize,
    vars: &HashMap<String, Result<Location, String>>,
) -> Result<String, ImportError> {
    let mut out = String::with_capacity(e.len());
    let mut rest = e;
    while let Some(start) = rest.find(|c: char| c.is_ascii_alphabetic()) {
        let (before, from) = rest.split_at(start);
        // A letter inside a number (`1e5`) belongs to the number.
        if before.ends_with(|c: char| c.is_ascii_digit() || c == '.') {
            let end = from
                .find(|c: char| !c.is_ascii_alphanumeric())
                .unwrap_or(from.len());
            out.push_str(before);
            out.push_str(&from[..end]);
            rest = &from[end..];
            continue;
        }
        let mut end = from
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '_'))
            .unwrap_or(from.len());
        // An array element `seam[3]`.
        if from[end..].starts_with('[')
            && let Some(close) = from[end..].find(']')
        {
            end += close + 1;
        }
        let word = &from[..end];
        out.push_str(before);
        if ["nan", "inf", "infinity"].contains(&word.to_ascii_lowercase().as_str()) {
            return Err(value(line, format!("`{word}` is not a finite number")));
        }
        if KEYWORDS.contains(&word.to_ascii_lowercase().as_str()) {
            if word.eq_ignore_ascii_case("joints") {
                return Err(syntax(
                    line,
                    "JOINTS(..) is a flange position from joint angles, not a tool",
                ));
            }
            out.push_str(word);
        } else {
            match vars.get(&word.to_ascii_lowercase()) {
                Some(Ok(l)) => {
                    let a = l.to_array();
                    let _ = write!(
                        out,
                        "TRANS({},{},{},{},{},{})",
                        a[0], a[1], a[2], a[3], a[4], a[5]
                    );
                }
                Some(Err(why)) => {
                    return Err(syntax(
                        line,
                        format!("`{word}` was set to a location that cannot be used ({why})"),
                    ));
                }
                None => {
                    return Err(syntax(
                        line,
                        format!(
                            "`{}` is not set in this file (seampilot cannot read the controller's memory)",
                            shown(word, 40)
                        ),
                    ));
                }
            }
        }
        rest = &from[end..];
    }
    out.push_str(rest);
    Ok(out)
}

/// V+ leaves out zero arguments (`TRANS(,,100)`); the calculator wants them.
fn omitted_as_zero(e: &str) -> String {
    let mut out = String::with_capacity(e.len() + 8);
    let mut prev = ' ';
    for c in e.chars() {
        if (c == ',' && matches!(prev, '(' | ',')) || (c == ')' && prev == ',') {
            out.push('0');
        }
        out.push(c);
        if !c.is_whitespace() {
            prev = c;
        }
    }
    out
}

/// Every numeric literal finite and of a size a tool can have.
fn check_literals(e: &str, line: usize) -> Result<(), ImportError> {
    let b = e.as_bytes();
    let mut i = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_digit() || b[i] == b'.')
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if !starts {
            i += 1;
            continue;
        }
        let from = i;
        while i < b.len() && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E')) {
            if matches!(b[i], b'e' | b'E') && matches!(b.get(i + 1), Some(b'+' | b'-')) {
                i += 1;
            }
            i += 1;
        }
        let token = &e[from..i];
        if let Ok(v) = number(token, line, "TRANS") {
            if v.abs() > MAX_LITERAL {
                return Err(value(
                    line,
                    format!(
                        "`{}` is beyond {MAX_LITERAL:e}: no tool offset (mm) or angle (deg) is that large",
                        shown(token, 40)
                    ),
                ));
            }
        } else if token.parse::<f64>().is_ok() {
            return Err(value(
                line,
                format!("`{}` is not a finite number", shown(token, 40)),
            ));
        }
        // A malformed literal is left for the calculator to point at.
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_words() {
        assert_eq!(strip_word("TOOL TRANS(1)", "tool"), Some("TRANS(1)"));
        assert_eq!(strip_word("TOOLS x", "TOOL"), None);
        assert!(is_vplus_name("tool.sensor"));
        assert!(is_vplus_name("seam[3]"));
        assert!(!is_vplus_name("3x"));
        assert!(!is_vplus_name("a b"));
    }
}
