//! CSV listing: one location a row, for spreadsheets and plots.
//!
//! - Rotation: V+'s yaw, pitch, roll (Z-Y-Z, R = Rz(yaw)·Ry(pitch)·Rz(roll)):
//!   the `trans` values exactly as the tool or path file stores them; or,
//!   with `--rotation matrix|quaternion`, the matrix row by row
//!   (`r11 .. r33`) or the unit quaternion (`qw, qx, qy, qz`) in their place.
//! - Units: mm and degrees; the column names say so.
//! - Rounding: none — every number in its shortest form that reads back to the
//!   same double.
//! - Path: `index, arc_mm, x_mm, y_mm, z_mm, yaw_deg, pitch_deg, roll_deg`,
//!   then the sensor reading it was computed from, `xs_mm, ys_mm, zs_mm,
//!   rho_deg` (empty when the point has none).
//! - Tool: one row, `name, x_mm, .., roll_deg`.
//! - Header: `#` comment lines before the column names (pandas `comment='#'`).
//!   Fields with a comma or quote are quoted.

use std::fmt::Write;

use super::{PathSource, RotationColumns, ToolSource};

fn header(out: &mut String, lines: &[String], rotation: RotationColumns) {
    for l in lines {
        let _ = writeln!(out, "# {l}");
    }
    let _ = writeln!(out, "# {}", rotation.describe());
}

fn location(t: &[f64; 6], rotation: RotationColumns) -> String {
    let v: Vec<String> = t[..3]
        .iter()
        .copied()
        .chain(rotation.values(t))
        .map(|x| x.to_string())
        .collect();
    v.join(",")
}

fn columns(rotation: RotationColumns) -> String {
    let mut c = vec!["x_mm", "y_mm", "z_mm"];
    c.extend(rotation.columns());
    c.join(",")
}

fn quoted(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

pub(super) fn tool(src: &ToolSource, rotation: RotationColumns) -> String {
    let mut out = String::new();
    header(&mut out, &src.header, rotation);
    let _ = writeln!(out, "name,{}", columns(rotation));
    let _ = writeln!(
        out,
        "{},{}",
        quoted(&src.file.name),
        location(&src.file.trans, rotation)
    );
    out
}

pub(super) fn path(src: &PathSource, rotation: RotationColumns) -> String {
    let mut out = String::new();
    header(&mut out, &src.header, rotation);
    let _ = writeln!(
        out,
        "index,arc_mm,{},xs_mm,ys_mm,zs_mm,rho_deg",
        columns(rotation)
    );
    for (i, p) in src.file.points.iter().enumerate() {
        let reading = p.reading.map_or_else(
            || ",,,".to_owned(),
            |r| format!("{},{},{},{}", r.xs_mm, r.ys_mm, r.zs_mm, r.rho_deg),
        );
        let _ = writeln!(
            out,
            "{i},{},{},{reading}",
            p.arc_mm,
            location(&p.location, rotation)
        );
    }
    out
}
