//! `URScript`: `set_tcp(p[x,y,z,rx,ry,rz])` in metres and a rotation vector in
//! radians, `#` comments — and the way UR programs usually write it, a
//! variable: `tcp = p[..]` then `set_tcp(tcp)`. Assignments (`global`/`local`
//! allowed) are read in program order; a pose's components may name numbers
//! set earlier. A `set_tcp` whose pose comes from something that cannot be
//! evaluated from the file (`get_actual_tcp_pose()`, `pose_trans(..)`) is
//! refused with what it came from.

use std::collections::HashMap;

use super::text::{
    Lines, MAX_ANGLE_DEG, blank_comments, bracketed, comma_hint, is_identifier, number, offset_mm,
    shown, syntax, value,
};
use super::{FoundTool, ImportError, Scan, location};
use crate::files::export::rotation::from_rotation_vector_rad;
use crate::geometry::Location;

/// A variable's value as far as the file shows it.
#[derive(Clone, Debug)]
enum Value {
    Pose([f64; 6]),
    Number(f64),
    /// Set from an expression seampilot does not evaluate: its text and line.
    Other(String, usize),
}

pub(super) fn scan(text: &str) -> Result<Scan, ImportError> {
    let clean = blank_comments(text, '#');
    let lines = Lines::new(&clean);
    let mut vars: HashMap<String, Value> = HashMap::new();
    let mut scan = Scan::default();
    let mut offset = 0;
    for raw in clean.split('\n') {
        let here = offset;
        let line = lines.of(offset);
        offset += raw.len() + 1;
        let stmt = raw.trim();
        if let Some((name, rhs)) = assignment(stmt) {
            let rhs_at = here + (rhs.as_ptr() as usize - raw.as_ptr() as usize);
            let v = evaluate(&clean, rhs_at, rhs, line, &vars)?;
            vars.insert(name.to_owned(), v);
            continue;
        }
        let mut from = 0;
        while let Some(rel) = raw[from..].find("set_tcp") {
            let at = from + rel;
            from = at + 7;
            if super::text::inside_word(raw, at) {
                continue;
            }
            let after = raw[from..].trim_start();
            if !after.starts_with('(') {
                continue;
            }
            let open = here + raw.len() - after.len();
            let (args, _) = bracketed(&clean, open, line)?;
            let pose = match evaluate(&clean, open + 1, args, line, &vars)? {
                Value::Pose(v) => v,
                Value::Number(n) => {
                    return Err(syntax(
                        line,
                        format!("set_tcp({n}): a pose is needed, not a number"),
                    ));
                }
                Value::Other(e, at) => {
                    let whence = if at == line {
                        String::new()
                    } else {
                        format!(" (set on line {at})")
                    };
                    return Err(syntax(
                        line,
                        format!(
                            "set_tcp({}): the pose comes from `{}`{whence}, which cannot be evaluated from the file; write it as p[x,y,z,rx,ry,rz]",
                            shown(args, 30),
                            shown(&e, 40)
                        ),
                    ));
                }
            };
            scan.tools.push(FoundTool {
                label: if scan.tools.is_empty() {
                    "set_tcp".into()
                } else {
                    format!("set_tcp (line {line})")
                },
                line,
                location: tool(pose, line)?,
            });
        }
    }
    Ok(scan)
}

/// `[global|local] name = value` (not `==`), the name and the value.
fn assignment(stmt: &str) -> Option<(&str, &str)> {
    let stmt = stmt
        .strip_prefix("global ")
        .or_else(|| stmt.strip_prefix("local "))
        .unwrap_or(stmt);
    let (name, rhs) = stmt.split_once('=')?;
    let name = name.trim();
    (is_identifier(name) && !rhs.starts_with('=') && !name.ends_with(['<', '>', '!']))
        .then_some((name, rhs.trim()))
}

/// The value of `e` (at byte `at` of `clean`, so a pose may span lines).
fn evaluate(
    clean: &str,
    at: usize,
    e: &str,
    line: usize,
    vars: &HashMap<String, Value>,
) -> Result<Value, ImportError> {
    let t = e.trim();
    if let Some(rest) = t.strip_prefix('p')
        && rest.trim_start().starts_with('[')
        && let Some(bracket) = e.find('[')
    {
        let (inner, end) = bracketed(clean, at + bracket, line)?;
        if !clean[end..(at + e.len()).max(end)].trim().is_empty() {
            return Ok(Value::Other(t.to_owned(), line));
        }
        return pose(inner, line, vars).map(Value::Pose);
    }
    if is_identifier(t) {
        return vars
            .get(t)
            .cloned()
            .ok_or_else(|| syntax(line, format!("`{t}` is used before it is set in this file")));
    }
    match number(t, line, t) {
        Ok(v) => Ok(Value::Number(v)),
        Err(e @ ImportError::Value { .. }) => Err(e),
        Err(_) => Ok(Value::Other(t.to_owned(), line)),
    }
}

/// The six components of `p[..]`, names resolved to numbers.
fn pose(inner: &str, line: usize, vars: &HashMap<String, Value>) -> Result<[f64; 6], ImportError> {
    let parts: Vec<&str> = inner.split(',').collect();
    if parts.len() != 6 {
        return Err(syntax(
            line,
            format!(
                "p[..]: a pose has 6 values, found {}{}",
                parts.len(),
                comma_hint(parts.len(), 6)
            ),
        ));
    }
    let mut v = [0.0; 6];
    for (slot, part) in v.iter_mut().zip(&parts) {
        let t = part.trim();
        let (sign, name) = t.strip_prefix('-').map_or((1.0, t), |n| (-1.0, n.trim()));
        *slot = if is_identifier(name) && !["inf", "nan", "NaN"].contains(&name) {
            match vars.get(name) {
                Some(Value::Number(n)) => sign * n,
                Some(_) => {
                    return Err(syntax(line, format!("p[..]: `{name}` is not a number")));
                }
                None => {
                    return Err(syntax(
                        line,
                        format!("p[..]: `{}` is not set in this file", shown(name, 30)),
                    ));
                }
            }
        } else {
            number(t, line, "p[..]")?
        };
    }
    Ok(v)
}

fn tool(v: [f64; 6], line: usize) -> Result<Location, ImportError> {
    for (x, axis) in v[..3].iter().zip(["x", "y", "z"]) {
        offset_mm(x * 1000.0, line, &format!("set_tcp {axis} (in mm)"))?;
    }
    let max_rad = MAX_ANGLE_DEG.to_radians();
    if v[3..].iter().any(|r| r.abs() > max_rad) {
        return Err(value(
            line,
            format!(
                "set_tcp: a rotation-vector component beyond {max_rad:.4} rad (one turn): [{}, {}, {}]",
                v[3], v[4], v[5]
            ),
        ));
    }
    Ok(location(
        [v[0] * 1000.0, v[1] * 1000.0, v[2] * 1000.0],
        from_rotation_vector_rad([v[3], v[4], v[5]]),
    ))
}
