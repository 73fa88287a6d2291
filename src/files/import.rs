//! Import of tool definitions already on a controller, so that one can be the
//! assumed tool of a calibration: V+ `TOOL TRANS(..)`, KRL `{X .., C ..}`,
//! RAPID `tooldata`, `URScript` `set_tcp(p[..])`, and — to read back what
//! seampilot exports — VAL3 `tool` data, FANUC `UTOOL[t]=PR[r]` programs and
//! seampilot's own JSON.
//!
//! Each reader finds every tool definition in the text (a label for each:
//! `TOOL`, `TOOL_DATA[3]`, `tGripper`, ...). [`import_tool`] takes the only one
//! there is; with several it asks for a choice ([`import_tool_select`]). A
//! KRL `$config.dat` lists all its slots, the unused ones zero: zero tools are
//! dropped when a non-zero one is there. The conventions are those of the
//! exporters ([`crate::files::export`]); errors give the line.

use nalgebra::{Matrix3, Vector3};

use crate::files::FileError;
use crate::files::export::Format;
use crate::files::export::rotation::{
    from_quaternion_wxyz, from_rotation_vector_rad, from_wpr_deg, from_xyz_deg, from_zyx_deg,
};
use crate::files::tool::ToolFile;
use crate::geometry::Location;

/// How far a RAPID quaternion's norm may be from 1 before it is refused rather
/// than normalised (ABB's own manual prints `[0.924, 0, 0.383, 0]`, 2e-4 off).
const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// A tool definition found in a controller file.
#[derive(Clone, Debug, PartialEq)]
pub struct FoundTool {
    /// What the file calls it: `TOOL`, `TOOL_DATA[3]`, `tGripper`, `set_tcp`.
    pub label: String,
    /// The line it starts on (1-based).
    pub line: usize,
    /// TCP = flange : `location`.
    pub location: Location,
}

/// Why a tool cannot be imported.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// The format has no tool definitions to read.
    #[error("{format} files hold no tool definitions to import")]
    Unsupported {
        /// The format.
        format: Format,
    },
    /// Nothing that looks like a tool definition.
    #[error("no tool definition found: expected {expected}")]
    NotFound {
        /// What was looked for.
        expected: &'static str,
    },
    /// A definition that does not parse.
    #[error("line {line}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Several definitions and no choice made.
    #[error("{} tool definitions found ({}); choose one", labels.len(), labels.join(", "))]
    Ambiguous {
        /// Their labels.
        labels: Vec<String>,
    },
    /// The chosen label is not there.
    #[error("no tool `{select}` in the file (found: {})", labels.join(", "))]
    NoSuchTool {
        /// What was asked for.
        select: String,
        /// What is there.
        labels: Vec<String>,
    },
    /// A seampilot JSON tool file that does not load.
    #[error(transparent)]
    File(#[from] FileError),
}

fn syntax(line: usize, message: impl Into<String>) -> ImportError {
    ImportError::Syntax {
        line,
        message: message.into(),
    }
}

/// Import the one tool definition in `text`, named `name`.
///
/// # Errors
/// No tool, several tools, a syntax error (with its line), a format without
/// tools (CSV).
pub fn import_tool(text: &str, format: Format, name: &str) -> Result<ToolFile, ImportError> {
    import_tool_select(text, format, name, None)
}

/// Import the tool labelled `select` (case-insensitive; e.g. `TOOL_DATA[2]`,
/// `tGripper`), or the only one when `select` is `None`.
///
/// # Errors
/// As [`import_tool`], and a label that is not in the file.
pub fn import_tool_select(
    text: &str,
    format: Format,
    name: &str,
    select: Option<&str>,
) -> Result<ToolFile, ImportError> {
    if format == Format::Json {
        let mut t = ToolFile::parse(text, name)?;
        if !name.trim().is_empty() {
            name.clone_into(&mut t.name);
        }
        return Ok(t);
    }
    let found = import_tools(text, format)?;
    let chosen = choose(&found, select)?;
    Ok(ToolFile::new(name, None, &chosen.location))
}

/// The tool labelled `select` among `found` (case-insensitive), or the only
/// one when `select` is `None`.
///
/// # Errors
/// Several tools and no choice, or a label that is not there.
pub fn choose<'a>(
    found: &'a [FoundTool],
    select: Option<&str>,
) -> Result<&'a FoundTool, ImportError> {
    let labels = || found.iter().map(|f| f.label.clone()).collect::<Vec<_>>();
    match select {
        Some(s) => found
            .iter()
            .find(|f| f.label.eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| ImportError::NoSuchTool {
                select: s.to_owned(),
                labels: labels(),
            }),
        None if found.len() == 1 => Ok(&found[0]),
        None => Err(ImportError::Ambiguous { labels: labels() }),
    }
}

/// Every tool definition in `text`.
///
/// # Errors
/// No tool at all, a syntax error, a format without tools.
pub fn import_tools(text: &str, format: Format) -> Result<Vec<FoundTool>, ImportError> {
    let found = match format {
        Format::Vplus => vplus(text)?,
        Format::Krl => krl(text)?,
        Format::Rapid => rapid(text)?,
        Format::Urscript => urscript(text)?,
        Format::Val3 => val3(text)?,
        Format::Fanuc => fanuc(text)?,
        Format::Json => {
            let t = ToolFile::parse(text, "tool file")?;
            vec![FoundTool {
                label: t.name.clone(),
                line: 1,
                location: t.location(),
            }]
        }
        Format::Csv => return Err(ImportError::Unsupported { format }),
    };
    if found.is_empty() {
        return Err(ImportError::NotFound {
            expected: match format {
                Format::Vplus => "a V+ `TRANS(x,y,z,y,p,r)`, e.g. `TOOL TRANS(..)`",
                Format::Krl => "a KRL frame `{X ..,Y ..,Z ..,A ..,B ..,C ..}`",
                Format::Rapid => "a RAPID `tooldata name:=[TRUE,[[x,y,z],[q1,q2,q3,q4]],..]`",
                Format::Urscript => "a URScript `set_tcp(p[x,y,z,rx,ry,rz])`",
                Format::Val3 => "a VAL3 `<Data .. type=\"tool\">` with a `<Value ..>`",
                _ => "a FANUC `UTOOL[t]=PR[r]` set from `PR[r]=P[m]`",
            },
        });
    }
    Ok(found)
}

// ---------------------------------------------------------------- helpers

/// 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset].bytes().filter(|b| *b == b'\n').count() + 1
}

/// `text` with every comment (from `marker` to the end of the line, outside
/// double-quoted strings) blanked out, offsets kept.
fn blank_comments(text: &str, marker: char) -> String {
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
fn find_all(hay: &str, needle: &str) -> Vec<usize> {
    let (h, n) = (hay.as_bytes(), needle.as_bytes());
    (0..h.len().saturating_sub(n.len() - 1))
        .filter(|&i| h[i..i + n.len()].eq_ignore_ascii_case(n))
        .collect()
}

fn number(s: &str, line: usize, what: &str) -> Result<f64, ImportError> {
    let t = s.trim();
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(syntax(line, format!("{what}: `{t}` is not a number"))),
    }
}

/// The text from `open` (the offset of an opening bracket) to its matching
/// closing bracket, without the brackets, and the offset after it.
fn bracketed(text: &str, open: usize, line: usize) -> Result<(&str, usize), ImportError> {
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

fn location(p_mm: [f64; 3], r: Matrix3<f64>) -> Location {
    Location::from_parts(Vector3::from(p_mm), r)
}

/// The identifier (letters, digits, `_ . $ [ ]`) that ends `before`, if any.
fn trailing_name(before: &str) -> &str {
    let t = before.trim_end();
    let start = t
        .rfind(|c: char| !(c.is_ascii_alphanumeric() || "_.$[],".contains(c)))
        .map_or(0, |i| i + 1);
    &t[start..]
}

// ---------------------------------------------------------------- V+

fn vplus(text: &str) -> Result<Vec<FoundTool>, ImportError> {
    let clean = blank_comments(text, ';');
    let mut tools = Vec::new();
    let mut others = Vec::new();
    for at in find_all(&clean, "trans") {
        let after = clean[at + 5..].trim_start();
        let prev = clean[..at].chars().next_back();
        if !after.starts_with('(')
            || prev.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
        {
            continue;
        }
        let line = line_of(&clean, at);
        let open = clean.len() - after.len();
        let (args, _) = bracketed(&clean, open, line)?;
        let parts: Vec<&str> = args.split(',').collect();
        if parts.len() > 6 {
            return Err(syntax(line, "TRANS takes at most six values"));
        }
        let mut v = [0.0; 6];
        for (i, part) in parts.iter().enumerate() {
            if !part.trim().is_empty() {
                v[i] = number(part, line, "TRANS")?;
            }
        }
        let before = &clean[clean[..at].rfind('\n').map_or(0, |i| i + 1)..at];
        let location = Location::from_array(v);
        let word = before.trim_end();
        if word.to_ascii_uppercase().ends_with("TOOL")
            && trailing_name(word).eq_ignore_ascii_case("TOOL")
        {
            tools.push(FoundTool {
                label: "TOOL".into(),
                line,
                location,
            });
        } else {
            let label = word
                .strip_suffix('=')
                .map(trailing_name)
                .filter(|n| !n.is_empty())
                .map_or_else(|| format!("TRANS (line {line})"), str::to_owned);
            others.push(FoundTool {
                label,
                line,
                location,
            });
        }
    }
    // A path program holds its points as TRANS too: its TOOL line is the tool.
    Ok(if tools.is_empty() { others } else { tools })
}

// ---------------------------------------------------------------- KRL

fn krl(text: &str) -> Result<Vec<FoundTool>, ImportError> {
    let clean = blank_comments(text, ';');
    let mut tools = Vec::new();
    let mut frames = Vec::new();
    let mut at = 0;
    while let Some(rel) = clean[at..].find('{') {
        let open = at + rel;
        let line = line_of(&clean, open);
        let (body, end) = bracketed(&clean, open, line)?;
        at = end;
        let line_start = clean[..open].rfind('\n').map_or(0, |i| i + 1);
        let before = clean[line_start..open].trim();
        let upper = before.to_ascii_uppercase();
        if ["PTP", "LIN", "CIRC", "SPTP", "SLIN", "SCIRC"]
            .iter()
            .any(|m| upper.ends_with(m))
        {
            continue; // a motion target, not a tool
        }
        let Some(values) = krl_frame(body, line)? else {
            continue; // another aggregate ($VEL, a structure)
        };
        let p = [values[0], values[1], values[2]];
        let location = location(p, from_zyx_deg([values[3], values[4], values[5]]));
        let label = trailing_name(before.trim_end_matches('=')).to_owned();
        let found = FoundTool {
            label: if label.is_empty() {
                format!("frame (line {line})")
            } else {
                label
            },
            line,
            location,
        };
        if upper.contains("TOOL") {
            tools.push(found);
        } else {
            frames.push(found);
        }
    }
    let mut found = if tools.is_empty() { frames } else { tools };
    // $config.dat lists every slot; the unused ones are zero.
    let is_zero = |f: &FoundTool| f.location.approx_eq(&Location::identity(), 0.0, 0.0);
    if found.len() > 1 && found.iter().any(|f| !is_zero(f)) {
        found.retain(|f| !is_zero(f));
    }
    Ok(found)
}

/// `X 1.0,Y 2,...` → `[X, Y, Z, A, B, C]` (missing ones 0), or `None` when it
/// names none of them. Status and turn (`S`, `T`) and external axes are ignored.
fn krl_frame(body: &str, line: usize) -> Result<Option<[f64; 6]>, ImportError> {
    // A typed aggregate `{FRAME: X 1, ...}`.
    let body = match body.split_once(':') {
        Some((ty, rest))
            if ty
                .trim()
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_') =>
        {
            rest
        }
        _ => body,
    };
    let mut v = [0.0; 6];
    let mut any = false;
    for item in body.split(',') {
        let item = item.trim();
        if item.is_empty() {
            continue;
        }
        let (key, value) = item
            .split_once(char::is_whitespace)
            .ok_or_else(|| syntax(line, format!("`{item}` is not `NAME value`")))?;
        let i = match key.to_ascii_uppercase().as_str() {
            "X" => 0,
            "Y" => 1,
            "Z" => 2,
            "A" => 3,
            "B" => 4,
            "C" => 5,
            "S" | "T" | "E1" | "E2" | "E3" | "E4" | "E5" | "E6" => continue,
            _ => return Ok(None),
        };
        v[i] = number(value, line, key)?;
        any = true;
    }
    Ok(any.then_some(v))
}

// ---------------------------------------------------------------- RAPID

/// A RAPID aggregate: `[a, [b, c], ..]`.
#[derive(Debug)]
enum Node {
    Atom(String),
    List(Vec<Node>),
}

fn rapid_aggregate(s: &str, line: usize) -> Result<Node, ImportError> {
    fn parse(chars: &[char], i: &mut usize, line: usize) -> Result<Node, ImportError> {
        while *i < chars.len() && chars[*i].is_whitespace() {
            *i += 1;
        }
        if chars.get(*i) == Some(&'[') {
            *i += 1;
            let mut items = Vec::new();
            loop {
                items.push(parse(chars, i, line)?);
                while *i < chars.len() && chars[*i].is_whitespace() {
                    *i += 1;
                }
                match chars.get(*i) {
                    Some(',') => *i += 1,
                    Some(']') => {
                        *i += 1;
                        return Ok(Node::List(items));
                    }
                    _ => return Err(syntax(line, "tooldata: expected `,` or `]`")),
                }
            }
        }
        let start = *i;
        while *i < chars.len() && !matches!(chars[*i], ',' | ']' | '[') {
            *i += 1;
        }
        let atom: String = chars[start..*i].iter().collect();
        Ok(Node::Atom(atom.trim().to_owned()))
    }
    let chars: Vec<char> = s.chars().collect();
    let mut i = 0;
    parse(&chars, &mut i, line)
}

fn rapid_numbers<const N: usize>(
    node: &Node,
    line: usize,
    what: &str,
) -> Result<[f64; N], ImportError> {
    match node {
        Node::List(items) if items.len() == N => {
            let mut v = [0.0; N];
            for (slot, item) in v.iter_mut().zip(items) {
                *slot = match item {
                    Node::Atom(a) => number(a, line, what)?,
                    Node::List(_) => {
                        return Err(syntax(line, format!("{what}: a number expected")));
                    }
                };
            }
            Ok(v)
        }
        _ => Err(syntax(line, format!("{what}: expected [{N} numbers]"))),
    }
}

fn rapid(text: &str) -> Result<Vec<FoundTool>, ImportError> {
    let clean = blank_comments(text, '!');
    let mut found = Vec::new();
    for at in find_all(&clean, "tooldata") {
        let prev = clean[..at].chars().next_back();
        if prev.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') {
            continue;
        }
        let line = line_of(&clean, at);
        let rest = &clean[at + 8..];
        let Some(assign) = rest.find(":=") else {
            continue; // a declaration without a value, or a parameter type
        };
        let name = rest[..assign].trim();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            continue; // `tooldata` in another position (a routine parameter)
        }
        let value_at = at + 8 + assign + 2;
        let open = value_at
            + clean[value_at..]
                .find(|c: char| !c.is_whitespace())
                .unwrap_or(0);
        if clean.as_bytes().get(open) != Some(&b'[') {
            return Err(syntax(
                line,
                format!("tooldata {name}: expected `[` after `:=`"),
            ));
        }
        let (_, end) = bracketed(&clean, open, line)?;
        let Node::List(parts) = rapid_aggregate(&clean[open..end], line)? else {
            return Err(syntax(line, "tooldata: expected an aggregate"));
        };
        if parts.len() != 3 {
            return Err(syntax(
                line,
                format!(
                    "tooldata {name}: expected [robhold, tframe, tload], found {} parts",
                    parts.len()
                ),
            ));
        }
        match &parts[0] {
            Node::Atom(a) if a.eq_ignore_ascii_case("TRUE") => {}
            Node::Atom(a) if a.eq_ignore_ascii_case("FALSE") => {
                return Err(syntax(
                    line,
                    format!(
                        "tooldata {name}: robhold FALSE is a stationary tool (its tframe is in world), not a tool on the flange"
                    ),
                ));
            }
            _ => {
                return Err(syntax(
                    line,
                    format!("tooldata {name}: robhold must be TRUE or FALSE"),
                ));
            }
        }
        let Node::List(frame) = &parts[1] else {
            return Err(syntax(
                line,
                format!("tooldata {name}: tframe must be [[x,y,z],[q1,q2,q3,q4]]"),
            ));
        };
        if frame.len() != 2 {
            return Err(syntax(
                line,
                format!("tooldata {name}: tframe must be [[x,y,z],[q1,q2,q3,q4]]"),
            ));
        }
        let p: [f64; 3] = rapid_numbers(&frame[0], line, "tframe.trans")?;
        let q: [f64; 4] = rapid_numbers(&frame[1], line, "tframe.rot")?;
        let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(syntax(
                line,
                format!(
                    "tooldata {name}: the quaternion's norm is {norm:.6}, not 1 (RAPID needs it normalised)"
                ),
            ));
        }
        let r = from_quaternion_wxyz(q)
            .ok_or_else(|| syntax(line, format!("tooldata {name}: zero quaternion")))?;
        found.push(FoundTool {
            label: name.to_owned(),
            line,
            location: location(p, r),
        });
    }
    Ok(found)
}

// ---------------------------------------------------------------- URScript

fn urscript(text: &str) -> Result<Vec<FoundTool>, ImportError> {
    let clean = blank_comments(text, '#');
    let mut found = Vec::new();
    for at in find_all(&clean, "set_tcp") {
        let line = line_of(&clean, at);
        let after = clean[at + 7..].trim_start();
        if !after.starts_with('(') {
            continue;
        }
        let open = clean.len() - after.len();
        let (args, _) = bracketed(&clean, open, line)?;
        let args = args.trim();
        let inner = args
            .strip_prefix('p')
            .map(str::trim_start)
            .and_then(|a| a.strip_prefix('['))
            .and_then(|a| a.strip_suffix(']'))
            .ok_or_else(|| syntax(line, "set_tcp: expected a pose literal p[x,y,z,rx,ry,rz]"))?;
        let parts: Vec<&str> = inner.split(',').collect();
        if parts.len() != 6 {
            return Err(syntax(
                line,
                format!("set_tcp: a pose has 6 values, found {}", parts.len()),
            ));
        }
        let mut v = [0.0; 6];
        for (slot, part) in v.iter_mut().zip(&parts) {
            *slot = number(part, line, "set_tcp")?;
        }
        found.push(FoundTool {
            label: if found.is_empty() {
                "set_tcp".into()
            } else {
                format!("set_tcp (line {line})")
            },
            line,
            location: location(
                [v[0] * 1000.0, v[1] * 1000.0, v[2] * 1000.0],
                from_rotation_vector_rad([v[3], v[4], v[5]]),
            ),
        });
    }
    Ok(found)
}

// ---------------------------------------------------------------- VAL3

/// The value of attribute `name="..."` in an XML start tag.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let mut from = 0;
    while let Some(rel) = tag[from..].find(name) {
        let at = from + rel;
        from = at + name.len();
        let before_ok = at == 0 || tag.as_bytes()[at - 1].is_ascii_whitespace();
        let rest = tag[from..].trim_start();
        if before_ok && let Some(rest) = rest.strip_prefix('=') {
            let rest = rest.trim_start();
            let quote = rest.chars().next()?;
            if quote == '"' || quote == '\'' {
                let body = &rest[1..];
                return body.find(quote).map(|end| &body[..end]);
            }
        }
    }
    None
}

fn val3(text: &str) -> Result<Vec<FoundTool>, ImportError> {
    // Blank out XML comments, keeping offsets for line numbers.
    let mut clean = text.to_owned();
    let mut from = 0;
    while let Some(rel) = clean[from..].find("<!--") {
        let start = from + rel;
        let end = clean[start..]
            .find("-->")
            .map_or(clean.len(), |e| start + e + 3);
        let blank: String = clean[start..end]
            .chars()
            .map(|c| if c == '\n' { '\n' } else { ' ' })
            .collect();
        clean.replace_range(start..end, &blank);
        from = start + blank.len();
    }
    let mut found = Vec::new();
    let mut at = 0;
    while let Some(rel) = clean[at..].find("<Data") {
        let start = at + rel;
        let line = line_of(&clean, start);
        let tag_end = clean[start..]
            .find('>')
            .map(|e| start + e)
            .ok_or_else(|| syntax(line, "<Data is never closed"))?;
        let tag = &clean[start..tag_end];
        at = tag_end;
        if attribute(tag, "type") != Some("tool") || tag.ends_with('/') {
            continue;
        }
        let name = attribute(tag, "name").unwrap_or("tool");
        let end = clean[tag_end..]
            .find("</Data>")
            .map_or(clean.len(), |e| tag_end + e);
        let mut vat = tag_end;
        while let Some(vrel) = clean[vat..end].find("<Value") {
            let vstart = vat + vrel;
            let vline = line_of(&clean, vstart);
            let vend = clean[vstart..end]
                .find('>')
                .map(|e| vstart + e)
                .ok_or_else(|| syntax(vline, "<Value is never closed"))?;
            let vtag = &clean[vstart..vend];
            vat = vend;
            let mut v = [0.0; 6];
            for (slot, key) in v.iter_mut().zip(["x", "y", "z", "rx", "ry", "rz"]) {
                if let Some(s) = attribute(vtag, key) {
                    *slot = number(s, vline, key)?;
                }
            }
            let key = attribute(vtag, "key").unwrap_or("0");
            found.push(FoundTool {
                label: format!("{name}[{key}]"),
                line: vline,
                location: location([v[0], v[1], v[2]], from_xyz_deg([v[3], v[4], v[5]])),
            });
        }
        at = end;
    }
    Ok(found)
}

// ---------------------------------------------------------------- FANUC

/// The six numbers of `P[index]{ .. X = .. R = .. }` in the /POS section.
fn fanuc_position(text: &str, index: &str) -> Result<Option<(usize, [f64; 6])>, ImportError> {
    let pos = text.find("/POS").unwrap_or(0);
    let head = format!("P[{index}]");
    let mut from = pos;
    while let Some(rel) = text[from..].find(&head) {
        let at = from + rel;
        from = at + head.len();
        let rest = &text[from..];
        // `P[3]{` or `P[3:comment]{`.
        let Some(brace) = rest.find('{') else { break };
        if !rest[..brace].trim().is_empty() {
            continue;
        }
        let line = line_of(text, at);
        let (body, _) = bracketed(text, from + brace, line)?;
        let mut v = [0.0; 6];
        for (slot, key) in v.iter_mut().zip(["X", "Y", "Z", "W", "P", "R"]) {
            let mut found = None;
            for field in body.split(',') {
                let field = field.trim();
                if let Some((k, value)) = field.split_once('=')
                    && k.trim() == key
                {
                    let value = value.trim().trim_end_matches("mm").trim_end_matches("deg");
                    found = Some(number(value, line, key)?);
                }
            }
            *slot = found.ok_or_else(|| {
                syntax(
                    line,
                    format!("P[{index}]: no `{key} = ..` (a joint position cannot be a tool)"),
                )
            })?;
        }
        return Ok(Some((line, v)));
    }
    Ok(None)
}

fn fanuc(text: &str) -> Result<Vec<FoundTool>, ImportError> {
    let mn_end = text.find("/POS").unwrap_or(text.len());
    let mn = &text[..mn_end];
    // Which P each PR was last set from, in program order.
    let mut register_from: Vec<(String, String)> = Vec::new();
    let mut found = Vec::new();
    for (i, raw) in mn.lines().enumerate() {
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
        let index_of = |s: &str, prefix: &str| -> Option<String> {
            let rest = s.strip_prefix(prefix)?;
            let close = rest.find(']')?;
            Some(rest[..close].split(':').next().unwrap_or("").to_owned())
        };
        if let Some((lhs, rhs)) = upper.split_once('=') {
            if let (Some(r), Some(p)) = (index_of(lhs, "PR["), index_of(rhs, "P[")) {
                if !lhs.contains(',') {
                    register_from.retain(|(reg, _)| *reg != r);
                    register_from.push((r, p));
                }
            } else if let (Some(t), Some(r)) = (index_of(lhs, "UTOOL["), index_of(rhs, "PR[")) {
                let p = register_from
                    .iter()
                    .find(|(reg, _)| *reg == r)
                    .map(|(_, p)| p.clone())
                    .ok_or_else(|| {
                        syntax(line, format!("UTOOL[{t}]=PR[{r}]: PR[{r}] is not set from a P[..] in this program"))
                    })?;
                let (_, v) = fanuc_position(text, &p)?.ok_or_else(|| {
                    syntax(line, format!("UTOOL[{t}]=PR[{r}]: P[{p}] is not in /POS"))
                })?;
                found.push(FoundTool {
                    label: format!("UTOOL[{t}]"),
                    line,
                    location: location([v[0], v[1], v[2]], from_wpr_deg([v[3], v[4], v[5]])),
                });
            }
        }
    }
    Ok(found)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vplus_omitted_arguments_are_zero_and_comments_ignored() {
        let t = import_tool(
            "; TOOL TRANS(1,2,3)\n  TOOL TRANS(,,100) ; flange\n",
            Format::Vplus,
            "x",
        )
        .expect("imports");
        assert!(
            t.location()
                .approx_eq(&Location::translation(0.0, 0.0, 100.0), 1e-12, 1e-12)
        );
    }

    #[test]
    fn krl_config_dat_drops_the_zero_slots() {
        let text = "TOOL_DATA[1]={X 0.0,Y 0.0,Z 0.0,A 0.0,B 0.0,C 0.0}\n\
                    TOOL_DATA[2]={X 10.0,Y 0.0,Z 200.0,A 0.0,B 90.0,C 0.0}\n\
                    TOOL_DATA[3]={X 0.0,Y 0.0,Z 0.0,A 0.0,B 0.0,C 0.0}\n";
        let found = import_tools(text, Format::Krl).expect("imports");
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].label, "TOOL_DATA[2]");
        assert_eq!(found[0].line, 2);
    }

    #[test]
    fn rapid_errors_name_the_line() {
        let e = import_tool("MODULE M\n  PERS tooldata t:=[FALSE,[[0,0,0],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];\n", Format::Rapid, "t")
            .expect_err("stationary");
        assert!(
            e.to_string()
                .starts_with("line 2: tooldata t: robhold FALSE"),
            "{e}"
        );
        let e = import_tool(
            "PERS tooldata t:=[TRUE,[[0,0,0],[2,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];",
            Format::Rapid,
            "t",
        )
        .expect_err("not normalised");
        assert!(e.to_string().contains("norm is 2.000000"), "{e}");
    }
}
