//! KRL: frame aggregates `{X ..,Y ..,Z ..,A ..,B ..,C ..}` in programs and
//! `$config.dat`, `;` comments. A frame assigned to a name with `TOOL` in it
//! (`TOOL_DATA[n]`, `$TOOL`) is a tool; `$BASE`, `BASE_DATA[n]`, `$ROBROOT`,
//! `$WORLD` and positions (`POS`, `E6POS`, motion targets) are not. Simple
//! assignments `$TOOL=tcp1` take the value of a frame defined in the file
//! (`$NULLFRAME` is zero). A frame aggregate must give all six components,
//! each once: KRL keeps the previous value of a component left out, which a
//! file cannot show.

use std::collections::HashMap;

use super::text::{
    Lines, angle_number, blank_comments, bracketed, offset_number, shown, syntax, trailing_name,
};
use super::{FoundTool, ImportError, NotTool, Scan, location};
use crate::files::export::rotation::from_zyx_deg;
use crate::geometry::Location;

const MOTIONS: [&str; 6] = ["PTP", "LIN", "CIRC", "SPTP", "SLIN", "SCIRC"];
const COMPONENTS: [&str; 6] = ["X", "Y", "Z", "A", "B", "C"];

/// What a name says a frame is, when it is not a tool.
fn not_a_tool(label: &str, ty: &str) -> Option<&'static str> {
    let l = label.to_ascii_uppercase();
    if l.starts_with("$BASE") || l.starts_with("BASE_DATA") {
        Some("KRL's base frame (the workpiece's coordinate system in the world)")
    } else if l.starts_with("$ROBROOT") || l.starts_with("$WORLD") {
        Some("the robot's place in the world ($ROBROOT / $WORLD)")
    } else if matches!(ty, "POS" | "E6POS" | "AXIS" | "E6AXIS") {
        Some("a position (a motion target)")
    } else {
        None
    }
}

pub(super) fn scan(text: &str) -> Result<Scan, ImportError> {
    let clean = blank_comments(text, ';');
    let lines = Lines::new(&clean);
    let mut scan = Scan::default();
    let mut frames = Vec::new();
    // Every frame defined, by name (upper case), for assignments.
    let mut defined: HashMap<String, Location> = HashMap::new();
    defined.insert("$NULLFRAME".into(), Location::identity());
    let mut at = 0;
    while let Some(rel) = clean[at..].find('{') {
        let open = at + rel;
        let line = lines.of(open);
        let (body, end) = bracketed(&clean, open, line)?;
        at = end;
        let before = clean[lines.start_of(open)..open].trim();
        if MOTIONS.iter().any(|m| ends_with_ignore_case(before, m)) {
            continue; // a motion target, not a tool
        }
        let (typed, fields) = split_type(body);
        let declared = before.trim_end_matches('=').trim_end();
        let label = trailing_name(declared).to_owned();
        let ty = typed.map_or_else(|| declared_type(declared, &label), str::to_ascii_uppercase);
        if let Some(what) = not_a_tool(&label, &ty) {
            scan.not_tools.push(NotTool { label, line, what });
            continue;
        }
        let Some(values) = frame(fields, line, &label)? else {
            continue; // another aggregate ($VEL, a structure)
        };
        let p = [values[0], values[1], values[2]];
        let loc = location(p, from_zyx_deg([values[3], values[4], values[5]]));
        if !label.is_empty() {
            defined.insert(label.to_ascii_uppercase(), loc);
        }
        let found = FoundTool {
            label: if label.is_empty() {
                format!("frame (line {line})")
            } else {
                label.clone()
            },
            line,
            location: loc,
        };
        if contains_ignore_case(&label, "TOOL") {
            scan.tools.push(found);
        } else {
            frames.push(found);
        }
    }
    assignments(&clean, &lines, &defined, &mut scan);
    let mut found = if scan.tools.is_empty() {
        frames
    } else {
        std::mem::take(&mut scan.tools)
    };
    // $config.dat lists every slot; the unused ones are zero.
    let is_zero = |f: &FoundTool| f.location.approx_eq(&Location::identity(), 0.0, 0.0);
    if found.len() > 1 && found.iter().any(|f| !is_zero(f)) {
        found.retain(|f| !is_zero(f));
    }
    scan.tools = found;
    Ok(scan)
}

fn ends_with_ignore_case(s: &str, tail: &str) -> bool {
    s.len()
        .checked_sub(tail.len())
        .and_then(|i| s.get(i..))
        .is_some_and(|t| t.eq_ignore_ascii_case(tail))
}

fn contains_ignore_case(s: &str, needle: &str) -> bool {
    s.as_bytes()
        .windows(needle.len())
        .any(|w| w.eq_ignore_ascii_case(needle.as_bytes()))
}

/// `$TOOL=tcp1`, `TOOL_DATA[2]=$NULLFRAME`: a tool set from a frame by name.
fn assignments(clean: &str, lines: &Lines, defined: &HashMap<String, Location>, scan: &mut Scan) {
    let mut offset = 0;
    for raw in clean.split('\n') {
        let line = lines.of(offset);
        offset += raw.len() + 1;
        let Some((lhs, rhs)) = raw.split_once('=') else {
            continue;
        };
        let (lhs, rhs) = (trailing_name(lhs), rhs.trim());
        let is_name = rhs.starts_with(|c: char| c.is_ascii_alphabetic() || c == '$' || c == '_')
            && rhs
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_$[],".contains(c));
        if !is_name || !lhs.to_ascii_uppercase().contains("TOOL") {
            continue;
        }
        let key = rhs.to_ascii_uppercase();
        if key.contains("TOOL") && defined.contains_key(&key) {
            continue; // `$TOOL=TOOL_DATA[1]`: that tool is already listed
        }
        match defined.get(&key) {
            Some(l) => scan.tools.push(FoundTool {
                label: lhs.to_owned(),
                line,
                location: *l,
            }),
            None => scan.unresolved.push(syntax(
                line,
                format!(
                    "{lhs} = {}: `{}` is not defined in this file (it is in the controller's memory; export it from there)",
                    shown(rhs, 40),
                    shown(rhs, 40)
                ),
            )),
        }
    }
}

/// `FRAME: X 1, ...` → (`Some("FRAME")`, `X 1, ...`).
fn split_type(body: &str) -> (Option<&str>, &str) {
    match body.split_once(':') {
        Some((ty, rest))
            if !ty.trim().is_empty()
                && ty
                    .trim()
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_') =>
        {
            (Some(ty.trim()), rest)
        }
        _ => (None, body),
    }
}

/// The type in `DECL [GLOBAL] TYPE name`, upper case, or empty.
fn declared_type(declared: &str, label: &str) -> String {
    let words: Vec<&str> = declared[..declared.len() - label.len()]
        .split_whitespace()
        .collect();
    words
        .last()
        .filter(|w| !matches!(w.to_ascii_uppercase().as_str(), "DECL" | "GLOBAL" | "CONST"))
        .map(|w| w.to_ascii_uppercase())
        .unwrap_or_default()
}

/// `X 1.0,Y 2,...` → `[X, Y, Z, A, B, C]`, or `None` when it names a field
/// that is not a frame's. Status and turn (`S`, `T`) and external axes are
/// ignored.
fn frame(body: &str, line: usize, label: &str) -> Result<Option<[f64; 6]>, ImportError> {
    let mut v: [Option<f64>; 6] = [None; 6];
    let mut previous = "";
    for item in body.split(',') {
        let item = item.trim();
        if item.is_empty() {
            return Err(syntax(
                line,
                format!("{label}: an empty field between commas"),
            ));
        }
        let (key, text) = match item.split_once(char::is_whitespace) {
            Some((k, t)) if k.starts_with(|c: char| c.is_ascii_alphabetic() || c == '$') => (k, t),
            _ if item.starts_with(|c: char| c.is_ascii_digit()) && !previous.is_empty() => {
                return Err(syntax(
                    line,
                    format!(
                        "{label}: `{previous},{}` has a comma as decimal point (KRL writes `{previous}.{}`)",
                        shown(item, 20),
                        shown(item, 20)
                    ),
                ));
            }
            _ => {
                return Err(syntax(
                    line,
                    format!("{label}: `{}` is not `NAME value`", shown(item, 40)),
                ));
            }
        };
        previous = item;
        let Some(i) = COMPONENTS.iter().position(|c| c.eq_ignore_ascii_case(key)) else {
            let upper = key.to_ascii_uppercase();
            if matches!(upper.as_str(), "S" | "T")
                || (upper.len() == 2
                    && upper.starts_with('E')
                    && upper.as_bytes()[1].is_ascii_digit())
            {
                continue;
            }
            return Ok(None);
        };
        let upper = COMPONENTS[i];
        if v[i].is_some() {
            return Err(syntax(
                line,
                format!(
                    "{label}: {upper} is given twice (KRL would keep the last; which was meant?)"
                ),
            ));
        }
        let what = || format!("{label} {upper}");
        v[i] = Some(if i < 3 {
            offset_number(text, line, what)?
        } else {
            angle_number(text, line, what)?
        });
    }
    if v.iter().all(Option::is_none) {
        return Ok(None);
    }
    let missing: Vec<&str> = COMPONENTS
        .iter()
        .zip(&v)
        .filter(|(_, x)| x.is_none())
        .map(|(c, _)| *c)
        .collect();
    if !missing.is_empty() {
        return Err(syntax(
            line,
            format!(
                "{label}: no {} (KRL keeps a left-out component's previous value, which the file does not show)",
                missing.join(", ")
            ),
        ));
    }
    Ok(Some(v.map(Option::unwrap_or_default)))
}
