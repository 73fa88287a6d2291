//! RAPID modules: `PERS|VAR|CONST tooldata name := [robhold, tframe, tload];`
//! and later `name := [..];` assignments, `!` comments. Names in an aggregate
//! (`[TRUE, gun_frame, load1]`, `[[x,y,z], gun_rot]`) are resolved from the
//! module's own `pose`, `pos` and `orient` declarations. A `wobjdata` is a
//! work object (a fixture's frames), not a tool. Aggregates are parsed
//! without recursion and refused past [`MAX_NESTING`] levels.

use std::collections::{HashMap, HashSet};

use super::text::{
    Lines, MAX_NESTING, blank_comments, comma_hint, is_identifier, number, offset_mm, shown,
    syntax, value,
};
use super::{FoundTool, ImportError, NotTool, Scan, location};
use crate::files::export::rotation::from_quaternion_wxyz;

/// How far a RAPID quaternion's norm may be from 1 before it is refused rather
/// than normalised (ABB's own manual prints `[0.924, 0, 0.383, 0]`, 2e-4 off).
const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// How many names deep a value may refer (`a := b`, `b := [..]`).
const MAX_REFERENCES: usize = 8;

/// A RAPID aggregate: `[a, [b, c], ..]`.
#[derive(Clone, Debug)]
enum Node {
    Atom(String),
    List(Vec<Node>),
}

/// One `name := value` in the module.
#[derive(Debug)]
struct Assignment<'a> {
    ty: Option<String>,
    name: &'a str,
    value: &'a str,
    line: usize,
}

pub(super) fn scan(text: &str) -> Result<Scan, ImportError> {
    let clean = blank_strings(&blank_comments(text, '!'));
    let lines = Lines::new(&clean);
    let mut assignments = Vec::new();
    let mut start = 0;
    for stmt in clean.split(';') {
        let here = start;
        start += stmt.len() + 1;
        if let Some(a) = assignment(stmt, here, &lines) {
            assignments.push(a);
        }
    }
    let tool_names: HashSet<String> = declared(&clean, "tooldata");
    let mut vars: HashMap<String, (&str, usize)> = HashMap::new();
    for a in &assignments {
        if let Some(ty) = &a.ty
            && matches!(ty.as_str(), "pose" | "pos" | "orient")
        {
            vars.insert(a.name.to_ascii_lowercase(), (a.value, a.line));
        }
    }
    let mut scan = Scan::default();
    for a in &assignments {
        if !is_identifier(a.name) {
            if a.ty.as_deref() == Some("tooldata") {
                return Err(syntax(
                    a.line,
                    format!(
                        "tooldata `{}`: not a name seampilot reads (an array of tools? declare each on its own)",
                        shown(a.name, 30)
                    ),
                ));
            }
            continue; // an array `p{3}`, a record field `t.tframe`
        }
        let is_tool = match a.ty.as_deref() {
            Some("tooldata") => true,
            Some("wobjdata") => {
                scan.not_tools.push(NotTool {
                    label: a.name.to_owned(),
                    line: a.line,
                    what: "a RAPID work object (wobjdata: the user and object frames of a fixture)",
                });
                false
            }
            Some(_) => false,
            None => tool_names.contains(&a.name.to_ascii_lowercase()),
        };
        if is_tool {
            scan.tools.push(tooldata(a, &vars)?);
        }
    }
    Ok(scan)
}

/// String contents blanked (quotes kept), so a `;` or `:=` in a string
/// cannot end or start a statement.
fn blank_strings(text: &str) -> String {
    let mut in_string = false;
    text.chars()
        .map(|c| match c {
            '"' => {
                in_string = !in_string;
                c
            }
            '\n' => {
                in_string = false;
                c
            }
            _ if in_string => ' ',
            _ => c,
        })
        .collect()
}

/// The names declared with type `ty` (with or without a value), lower case.
fn declared(clean: &str, ty: &str) -> HashSet<String> {
    let mut out = HashSet::new();
    for at in super::text::find_all(clean, ty) {
        if super::text::inside_word(clean, at) {
            continue;
        }
        let rest = clean[at + ty.len()..].trim_start();
        let end = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        if end > 0 {
            out.insert(rest[..end].to_ascii_lowercase());
        }
    }
    out
}

/// `[LOCAL|TASK] PERS|VAR|CONST type name := value` or `name := value`, from
/// the line holding the `:=` (a statement may start with block headers such
/// as `MODULE m` or `PROC p()` on lines of their own).
fn assignment<'a>(stmt: &'a str, offset: usize, lines: &Lines) -> Option<Assignment<'a>> {
    let k = stmt.find(":=")?;
    let line_start = stmt[..k].rfind('\n').map_or(0, |i| i + 1);
    let mut from = line_start;
    if stmt[line_start..k].trim().is_empty() {
        // `name` on the line before the `:=`.
        from = stmt[..line_start.saturating_sub(1)]
            .rfind('\n')
            .map_or(0, |i| i + 1);
    }
    let head = stmt[from..k].trim();
    let lead = stmt[from..k].len() - stmt[from..k].trim_start().len();
    let words: Vec<&str> = head.split_whitespace().collect();
    let (ty, name) = match words.as_slice() {
        [name] => (None, *name),
        [.., storage, ty, name]
            if matches!(
                storage.to_ascii_uppercase().as_str(),
                "PERS" | "VAR" | "CONST"
            ) =>
        {
            (Some(ty.to_ascii_lowercase()), *name)
        }
        _ => return None,
    };
    Some(Assignment {
        ty,
        name,
        value: stmt[k + 2..].trim(),
        line: lines.of(offset + from + lead),
    })
}

/// Parse an aggregate without recursion.
fn aggregate(s: &str, line: usize, what: &str) -> Result<Node, ImportError> {
    let s = s.trim();
    if !s.starts_with('[') {
        return Ok(Node::Atom(s.to_owned()));
    }
    let mut stack: Vec<Vec<Node>> = Vec::new();
    let mut atom = String::new();
    let mut closed: Option<Node> = None; // a list just closed, not yet placed
    for (i, c) in s.char_indices() {
        match c {
            '[' => {
                if closed.is_some() || !atom.trim().is_empty() {
                    return Err(syntax(line, format!("{what}: `[` where a `,` belongs")));
                }
                if stack.len() >= MAX_NESTING {
                    return Err(syntax(
                        line,
                        format!("{what}: brackets nested deeper than {MAX_NESTING}"),
                    ));
                }
                stack.push(Vec::new());
            }
            ',' | ']' => {
                let Some(top) = stack.last_mut() else {
                    return Err(syntax(line, format!("{what}: `{c}` outside the brackets")));
                };
                match closed.take() {
                    Some(node) if atom.trim().is_empty() => top.push(node),
                    Some(_) => {
                        return Err(syntax(
                            line,
                            format!("{what}: `{}` after `]`", shown(&atom, 20)),
                        ));
                    }
                    None => top.push(Node::Atom(atom.trim().to_owned())),
                }
                atom.clear();
                if c == ']' {
                    let list = stack.pop().unwrap_or_default();
                    if stack.is_empty() {
                        if !s[i + 1..].trim().is_empty() {
                            return Err(syntax(
                                line,
                                format!("{what}: `{}` after the value", shown(&s[i + 1..], 20)),
                            ));
                        }
                        return Ok(Node::List(list));
                    }
                    closed = Some(Node::List(list));
                }
            }
            _ => atom.push(c),
        }
    }
    Err(syntax(line, format!("{what}: `[` is never closed")))
}

/// A node with names replaced by the values they were declared with.
fn resolve(
    node: Node,
    vars: &HashMap<String, (&str, usize)>,
    line: usize,
    what: &str,
) -> Result<Node, ImportError> {
    let mut node = node;
    for _ in 0..MAX_REFERENCES {
        match node {
            Node::Atom(ref a)
                if is_identifier(a)
                    && !a.eq_ignore_ascii_case("TRUE")
                    && !a.eq_ignore_ascii_case("FALSE") =>
            {
                let Some((text, at)) = vars.get(&a.to_ascii_lowercase()) else {
                    return Err(syntax(
                        line,
                        format!("{what}: `{a}` is not declared in this module with a value"),
                    ));
                };
                node = aggregate(text, *at, a)?;
            }
            _ => return Ok(node),
        }
    }
    Err(syntax(
        line,
        format!("{what}: names refer to names more than {MAX_REFERENCES} deep"),
    ))
}

fn numbers<const N: usize>(
    node: Node,
    vars: &HashMap<String, (&str, usize)>,
    line: usize,
    what: &str,
) -> Result<[f64; N], ImportError> {
    match resolve(node, vars, line, what)? {
        Node::List(items) if items.len() == N => {
            let mut v = [0.0; N];
            for (slot, item) in v.iter_mut().zip(items) {
                *slot = match item {
                    Node::Atom(a) => number(&a, line, what)?,
                    Node::List(_) => {
                        return Err(syntax(line, format!("{what}: a number expected")));
                    }
                };
            }
            Ok(v)
        }
        Node::List(items) => Err(syntax(
            line,
            format!(
                "{what}: expected [{N} numbers], found {}{}",
                items.len(),
                comma_hint(items.len(), N)
            ),
        )),
        Node::Atom(a) => Err(syntax(
            line,
            format!("{what}: expected [{N} numbers], found `{}`", shown(&a, 30)),
        )),
    }
}

fn tooldata(
    a: &Assignment,
    vars: &HashMap<String, (&str, usize)>,
) -> Result<FoundTool, ImportError> {
    let (name, line) = (a.name, a.line);
    let what = format!("tooldata {name}");
    let node = resolve(aggregate(a.value, line, &what)?, vars, line, &what)?;
    let Node::List(mut parts) = node else {
        return Err(syntax(
            line,
            format!("{what}: expected an aggregate [robhold, tframe, tload]"),
        ));
    };
    if parts.len() != 3 {
        return Err(syntax(
            line,
            format!(
                "{what}: expected [robhold, tframe, tload], found {} parts",
                parts.len()
            ),
        ));
    }
    let tframe = parts.swap_remove(1);
    match &parts[0] {
        Node::Atom(r) if r.eq_ignore_ascii_case("TRUE") => {}
        Node::Atom(r) if r.eq_ignore_ascii_case("FALSE") => {
            return Err(syntax(
                line,
                format!(
                    "{what}: robhold FALSE is a stationary tool (its tframe is in world), not a tool on the flange"
                ),
            ));
        }
        _ => {
            return Err(syntax(
                line,
                format!("{what}: robhold must be TRUE or FALSE"),
            ));
        }
    }
    let frame_what = format!("{what}: tframe");
    let Node::List(mut frame) = resolve(tframe, vars, line, &frame_what)? else {
        return Err(syntax(
            line,
            format!("{frame_what} must be [[x,y,z],[q1,q2,q3,q4]]"),
        ));
    };
    if frame.len() != 2 {
        return Err(syntax(
            line,
            format!("{frame_what} must be [[x,y,z],[q1,q2,q3,q4]]"),
        ));
    }
    let rot = frame.pop().unwrap_or(Node::List(Vec::new()));
    let trans = frame.pop().unwrap_or(Node::List(Vec::new()));
    let p: [f64; 3] = numbers(trans, vars, line, &format!("{what}: tframe.trans"))?;
    for (v, axis) in p.iter().zip(["x", "y", "z"]) {
        offset_mm(*v, line, &format!("{what}: tframe.trans.{axis}"))?;
    }
    let q: [f64; 4] = numbers(rot, vars, line, &format!("{what}: tframe.rot"))?;
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(value(
            line,
            format!(
                "{what}: the quaternion's norm is {norm:.6}, not 1 (RAPID needs it normalised)"
            ),
        ));
    }
    let r =
        from_quaternion_wxyz(q).ok_or_else(|| value(line, format!("{what}: zero quaternion")))?;
    Ok(FoundTool {
        label: name.to_owned(),
        line,
        location: location(p, r),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aggregates_parse_flat_and_nested() {
        let Ok(Node::List(v)) = aggregate("[TRUE,[[1,2,3],[1,0,0,0]],x]", 1, "t") else {
            panic!("parses");
        };
        assert_eq!(v.len(), 3);
        assert!(aggregate("[1,2", 1, "t").is_err());
        assert!(aggregate("[1,2]]", 1, "t").is_err());
        assert!(aggregate("[[1]x]", 1, "t").is_err());
        let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
        let e = aggregate(&deep, 7, "t").expect_err("too deep");
        assert!(e.to_string().contains("nested deeper"), "{e}");
    }
}
