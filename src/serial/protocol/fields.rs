//! Splitting and parsing the space-separated fields of a line body.

use super::{ProtocolError, num, parse_num};
use crate::backend::devices::MotionKind;

/// Split off the next space-separated field.
pub(super) fn field<'a>(
    rest: &mut &'a str,
    name: &'static str,
    line: &str,
) -> Result<&'a str, ProtocolError> {
    let t = rest.trim_start_matches(' ');
    if t.is_empty() {
        return Err(ProtocolError::Missing {
            field: name,
            line: line.to_owned(),
        });
    }
    let end = t.find(' ').unwrap_or(t.len());
    let (f, r) = t.split_at(end);
    *rest = r;
    Ok(f)
}

pub(super) fn num_field(
    rest: &mut &str,
    name: &'static str,
    line: &str,
) -> Result<f64, ProtocolError> {
    parse_num(name, field(rest, name, line)?)
}

pub(super) fn six(
    rest: &mut &str,
    names: [&'static str; 6],
    line: &str,
) -> Result<[f64; 6], ProtocolError> {
    let mut out = [0.0; 6];
    for (o, n) in out.iter_mut().zip(names) {
        *o = num_field(rest, n, line)?;
    }
    Ok(out)
}

pub(super) fn no_more(rest: &str) -> Result<(), ProtocolError> {
    let t = rest.trim();
    if t.is_empty() {
        Ok(())
    } else {
        Err(ProtocolError::Trailing(t.to_owned()))
    }
}

pub(super) fn flag(rest: &mut &str, name: &'static str, line: &str) -> Result<bool, ProtocolError> {
    match field(rest, name, line)? {
        "0" => Ok(false),
        "1" => Ok(true),
        t => Err(ProtocolError::BadField {
            field: name,
            text: t.to_owned(),
        }),
    }
}

pub(super) fn seq_of(text: &str) -> Result<u16, ProtocolError> {
    text.parse::<u16>()
        .ok()
        .filter(|&s| s != 0 && text.len() <= 5 && text.bytes().all(|b| b.is_ascii_digit()))
        .ok_or_else(|| ProtocolError::BadSeq(text.to_owned()))
}

pub(super) const POSE: [&str; 6] = ["x", "y", "z", "yaw", "pitch", "roll"];
pub(super) const JOINTS: [&str; 6] = ["q1", "q2", "q3", "q4", "q5", "q6"];

pub(super) fn push_six(
    out: &mut String,
    name: &'static str,
    v: &[f64; 6],
) -> Result<(), ProtocolError> {
    for &x in v {
        out.push(' ');
        out.push_str(&num(name, x)?);
    }
    Ok(())
}

/// `MOVE` and `CHECK` say how: `L` straight line, `J` joint-interpolated.
pub(super) fn kind_letter(kind: MotionKind) -> &'static str {
    match kind {
        MotionKind::Linear => "L",
        MotionKind::Joint => "J",
    }
}

pub(super) fn parse_kind(text: &str) -> Result<MotionKind, ProtocolError> {
    match text {
        "L" => Ok(MotionKind::Linear),
        "J" => Ok(MotionKind::Joint),
        t => Err(ProtocolError::BadField {
            field: "kind",
            text: t.to_owned(),
        }),
    }
}
