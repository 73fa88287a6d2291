//! CSV listing: one location a row, for spreadsheets and plots.
//!
//! - Rotation: V+'s yaw, pitch, roll (Z-Y-Z, R = Rz(yaw)·Ry(pitch)·Rz(roll)):
//!   the `trans` values exactly as the tool or path file stores them.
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

use super::{PathSource, ToolSource};

fn header(out: &mut String, lines: &[String]) {
    for l in lines {
        let _ = writeln!(out, "# {l}");
    }
    out.push_str(
        "# yaw, pitch, roll: V+ Z-Y-Z, R = Rz(yaw)*Ry(pitch)*Rz(roll); mm, deg; not rounded\n",
    );
}

fn location(t: &[f64; 6]) -> String {
    let v: Vec<String> = t.iter().map(f64::to_string).collect();
    v.join(",")
}

fn quoted(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

pub(super) fn tool(src: &ToolSource) -> String {
    let mut out = String::new();
    header(&mut out, &src.header);
    out.push_str("name,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg\n");
    let _ = writeln!(
        out,
        "{},{}",
        quoted(&src.file.name),
        location(&src.file.trans)
    );
    out
}

pub(super) fn path(src: &PathSource) -> String {
    let mut out = String::new();
    header(&mut out, &src.header);
    out.push_str(
        "index,arc_mm,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg,xs_mm,ys_mm,zs_mm,rho_deg\n",
    );
    for (i, p) in src.file.points.iter().enumerate() {
        let reading = p.reading.map_or_else(
            || ",,,".to_owned(),
            |r| format!("{},{},{},{}", r.xs_mm, r.ys_mm, r.zs_mm, r.rho_deg),
        );
        let _ = writeln!(out, "{i},{},{},{reading}", p.arc_mm, location(&p.location));
    }
    out
}
