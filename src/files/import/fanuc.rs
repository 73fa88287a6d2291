//! FANUC TP listings (`.ls`): a tool is set by `UTOOL[t]=PR[r]` after
//! `PR[r]=P[m]`, with `P[m]` in the `/POS` section (`X = .. mm, .. R = .. deg`,
//! R = Rz(R)·Ry(P)·Rx(W)). Each of the six components must be there once; a
//! comma decimal (`X = 0,808 mm`, as a German-locale editor writes it) is
//! refused, not read as 0. `UFRAME[n]=PR[r]` sets a user frame, not a tool.

use std::collections::HashMap;

use super::text::{Lines, angle_number, bracketed, offset_number, shown, syntax};
use super::{FoundTool, ImportError, NotTool, Scan, location};
use crate::files::export::rotation::from_wpr_deg;

/// Every `P[index]{ .. }` in `/POS`: index → (line, body).
fn positions<'a>(
    text: &'a str,
    lines: &Lines,
) -> Result<HashMap<String, (usize, &'a str)>, ImportError> {
    let mut out = HashMap::new();
    let Some(pos) = text.find("/POS") else {
        return Ok(out);
    };
    let mut from = pos;
    while let Some(rel) = text[from..].find("P[") {
        let at = from + rel;
        from = at + 2;
        if super::text::inside_word(text, at) {
            continue; // `PR[`, `UP[`
        }
        let Some(close) = text[from..].find(']') else {
            break;
        };
        let index = text[from..from + close]
            .split(':')
            .next()
            .unwrap_or("")
            .trim()
            .to_owned();
        let rest = &text[from + close + 1..];
        let Some(brace) = rest.find('{') else { break };
        if !rest[..brace].trim().is_empty() {
            continue;
        }
        let line = lines.of(at);
        let (body, end) = bracketed(text, from + close + 1 + brace, line)?;
        from = end;
        out.insert(index, (line, body));
    }
    Ok(out)
}

/// The six numbers of a `P[..]` body.
fn position_values(index: &str, line: usize, body: &str) -> Result<[f64; 6], ImportError> {
    let mut v: [Option<f64>; 6] = [None; 6];
    let keys = ["X", "Y", "Z", "W", "P", "R"];
    let mut previous = "";
    for field in split_outside_quotes(body) {
        let field = field.trim();
        if field.is_empty() {
            continue;
        }
        let Some((k, value)) = field.split_once('=') else {
            if field.contains(':') || field.starts_with('\'') {
                previous = "";
                continue; // `GP1:`, `UF : 0`, `CONFIG : 'N U T, 0, 0, 0'`
            }
            if field.starts_with(|c: char| c.is_ascii_digit()) && !previous.is_empty() {
                return Err(syntax(
                    line,
                    format!(
                        "P[{index}]: `{previous},{}` has a comma as decimal point; FANUC writes a point",
                        shown(field, 20)
                    ),
                ));
            }
            return Err(syntax(
                line,
                format!("P[{index}]: `{}` is not `KEY = value`", shown(field, 30)),
            ));
        };
        previous = field;
        let key = k.trim();
        let Some(i) = keys.iter().position(|c| *c == key) else {
            continue; // joint values J1.., extended axes E1..
        };
        if v[i].is_some() {
            return Err(syntax(line, format!("P[{index}]: {key} is given twice")));
        }
        let value = value.trim().trim_end_matches("mm").trim_end_matches("deg");
        let what = || format!("P[{index}] {key}");
        v[i] = Some(if i < 3 {
            offset_number(value, line, what)?
        } else {
            angle_number(value, line, what)?
        });
    }
    let mut out = [0.0; 6];
    for ((slot, x), key) in out.iter_mut().zip(v).zip(keys) {
        *slot = x.ok_or_else(|| {
            syntax(
                line,
                format!("P[{index}]: no `{key} = ..` (a joint position cannot be a tool)"),
            )
        })?;
    }
    Ok(out)
}

/// `a, 'b, c', d` → `a`, `'b, c'`, `d`.
fn split_outside_quotes(s: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let (mut start, mut quoted) = (0, false);
    for (i, c) in s.char_indices() {
        match c {
            '\'' => quoted = !quoted,
            ',' if !quoted => {
                out.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(&s[start..]);
    out
}

pub(super) fn scan(text: &str) -> Result<Scan, ImportError> {
    let lines = Lines::new(text);
    let positions = positions(text, &lines)?;
    let mn_end = text.find("/POS").unwrap_or(text.len());
    // Which P each PR was last set from, in program order.
    let mut register_from: HashMap<String, String> = HashMap::new();
    let mut scan = Scan::default();
    let index_of = |s: &str, prefix: &str| -> Option<String> {
        let rest = s.strip_prefix(prefix)?;
        let close = rest.find(']')?;
        Some(rest[..close].split(':').next().unwrap_or("").to_owned())
    };
    for (i, raw) in text[..mn_end].lines().enumerate() {
        let line = i + 1;
        // `  12:  PR[100]=P[1]    ;` → `PR[100]=P[1]`.
        let stmt = raw.split_once(':').map_or(raw, |(_, s)| s);
        let stmt: String = stmt
            .trim()
            .trim_end_matches(';')
            .chars()
            .filter(|c| !c.is_whitespace())
            .collect();
        if stmt.starts_with('!') {
            continue;
        }
        let upper = stmt.to_ascii_uppercase();
        let Some((lhs, rhs)) = upper.split_once('=') else {
            continue;
        };
        if let (Some(r), Some(p)) = (index_of(lhs, "PR["), index_of(rhs, "P[")) {
            if !lhs.contains(',') {
                register_from.insert(r, p);
            }
        } else if let (Some(f), Some(_)) = (index_of(lhs, "UFRAME["), index_of(rhs, "PR[")) {
            scan.not_tools.push(NotTool {
                label: format!("UFRAME[{f}]"),
                line,
                what: "a FANUC user frame (the workpiece's coordinate system)",
            });
        } else if let (Some(t), Some(r)) = (index_of(lhs, "UTOOL["), index_of(rhs, "PR[")) {
            let p = register_from.get(&r).ok_or_else(|| {
                syntax(
                    line,
                    format!("UTOOL[{t}]=PR[{r}]: PR[{r}] is not set from a P[..] in this program"),
                )
            })?;
            let (pline, body) = positions.get(p).ok_or_else(|| {
                syntax(line, format!("UTOOL[{t}]=PR[{r}]: P[{p}] is not in /POS"))
            })?;
            let v = position_values(p, *pline, body)?;
            scan.tools.push(FoundTool {
                label: format!("UTOOL[{t}]"),
                line,
                location: location([v[0], v[1], v[2]], from_wpr_deg([v[3], v[4], v[5]])),
            });
        }
    }
    Ok(scan)
}
