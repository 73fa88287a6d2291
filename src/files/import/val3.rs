//! VAL3 `.dtx` data: `<Data name=.. type="tool">` holding
//! `<Value key x y z rx ry rz ..>` (R = Rx·Ry·Rz, mm and degrees). Tags are
//! read strictly — every attribute `name="value"`, none twice, a broken quote
//! is an error — and a tool value must give all six components (VAL3 writes
//! them all; a missing one is a damaged file, not a zero). `frame` data is a
//! user frame, not a tool.

use super::text::{Lines, angle_number, offset_number, shown, syntax};
use super::{FoundTool, ImportError, NotTool, Scan, location};
use crate::files::export::rotation::from_xyz_deg;

/// The attributes of a start tag (`<Name a="1" b='2' />`), in order.
fn attributes(tag: &str, line: usize) -> Result<Vec<(&str, &str)>, ImportError> {
    let body = tag.trim_start_matches('<').trim_end_matches('>').trim_end();
    let body = body.strip_suffix('/').unwrap_or(body);
    let name_end = body.find(char::is_whitespace).unwrap_or(body.len());
    let element = &body[..name_end];
    let mut rest = &body[name_end..];
    let mut out: Vec<(&str, &str)> = Vec::new();
    loop {
        rest = rest.trim_start();
        if rest.is_empty() {
            return Ok(out);
        }
        let eq = rest.find('=').ok_or_else(|| {
            syntax(
                line,
                format!("<{element}: `{}` is not name=\"value\"", shown(rest, 30)),
            )
        })?;
        let name = rest[..eq].trim();
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_:.-".contains(c))
        {
            return Err(syntax(
                line,
                format!("<{element}: `{}` is not an attribute name", shown(name, 30)),
            ));
        }
        let after = rest[eq + 1..].trim_start();
        let quote = after
            .chars()
            .next()
            .filter(|q| *q == '"' || *q == '\'')
            .ok_or_else(|| syntax(line, format!("<{element}: {name}= without a quoted value")))?;
        let close = after[1..].find(quote).ok_or_else(|| {
            syntax(
                line,
                format!("<{element}: {name}: the quote is never closed"),
            )
        })?;
        let v = &after[1..=close];
        rest = &after[close + 2..];
        if !rest.is_empty() && !rest.starts_with(char::is_whitespace) {
            return Err(syntax(
                line,
                format!(
                    "<{element}: {name}=\"{}\" runs into `{}` (a broken quote?)",
                    shown(v, 20),
                    shown(rest, 20)
                ),
            ));
        }
        if out.iter().any(|(n, _)| *n == name) {
            return Err(syntax(line, format!("<{element}: {name} is given twice")));
        }
        out.push((name, v));
    }
}

fn get<'a>(attrs: &[(&str, &'a str)], name: &str) -> Option<&'a str> {
    attrs.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

pub(super) fn scan(text: &str) -> Result<Scan, ImportError> {
    let clean = blank_xml_comments(text);
    let lines = Lines::new(&clean);
    let mut scan = Scan::default();
    let mut at = 0;
    while let Some(rel) = clean[at..].find("<Data") {
        let start = at + rel;
        let line = lines.of(start);
        let tag_end = clean[start..]
            .find('>')
            .map(|e| start + e)
            .ok_or_else(|| syntax(line, "<Data is never closed"))?;
        at = tag_end;
        let tag = &clean[start..tag_end];
        if !tag[5..].starts_with(char::is_whitespace) {
            continue; // `<Datas>`
        }
        let attrs = attributes(tag, line)?;
        let name = get(&attrs, "name").unwrap_or("tool");
        match get(&attrs, "type") {
            Some("tool") => {}
            Some("frame") => {
                scan.not_tools.push(NotTool {
                    label: name.to_owned(),
                    line,
                    what: "a VAL3 frame (a user frame for a workpiece)",
                });
                continue;
            }
            _ => continue,
        }
        if tag.ends_with('/') {
            continue;
        }
        let end = clean[tag_end..]
            .find("</Data>")
            .map_or(clean.len(), |e| tag_end + e);
        let mut vat = tag_end;
        while let Some(vrel) = clean[vat..end].find("<Value") {
            let vstart = vat + vrel;
            let vline = lines.of(vstart);
            let vend = clean[vstart..end]
                .find('>')
                .map(|e| vstart + e)
                .ok_or_else(|| syntax(vline, "<Value is never closed"))?;
            vat = vend;
            let vattrs = attributes(&clean[vstart..vend], vline)?;
            let key = get(&vattrs, "key").unwrap_or("0");
            let label = format!("{name}[{key}]");
            let mut v = [0.0; 6];
            for (i, (slot, k)) in v
                .iter_mut()
                .zip(["x", "y", "z", "rx", "ry", "rz"])
                .enumerate()
            {
                let s = get(&vattrs, k).ok_or_else(|| {
                    syntax(
                        vline,
                        format!(
                            "{label}: no `{k}` (VAL3 writes all six; a missing one is not a zero)"
                        ),
                    )
                })?;
                let what = || format!("{label} {k}");
                *slot = if i < 3 {
                    offset_number(s, vline, what)?
                } else {
                    angle_number(s, vline, what)?
                };
            }
            scan.tools.push(FoundTool {
                label,
                line: vline,
                location: location([v[0], v[1], v[2]], from_xyz_deg([v[3], v[4], v[5]])),
            });
        }
        at = end;
    }
    Ok(scan)
}

/// XML comments blanked out, offsets and line ends kept.
fn blank_xml_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find("<!--") {
        out.push_str(&rest[..start]);
        let end = rest[start..]
            .find("-->")
            .map_or(rest.len(), |e| start + e + 3);
        out.extend(rest[start..end].chars().map(|c| match c {
            '\n' => "\n".to_owned(),
            c => " ".repeat(c.len_utf8()),
        }));
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strict_attributes() {
        let a = attributes("<Value key=\"0\" x='1' />", 1).expect("parses");
        assert_eq!(a, [("key", "0"), ("x", "1")]);
        assert!(
            attributes("<Value y=\"1 z=\"2\"", 1).is_err(),
            "broken quote"
        );
        assert!(attributes("<Value x=\"1\" x=\"2\"", 1).is_err(), "twice");
        assert!(attributes("<Value x=1", 1).is_err(), "unquoted");
        assert_eq!(
            blank_xml_comments("a<!-- é\n -->b").len(),
            "a<!-- é\n -->b".len()
        );
    }
}
