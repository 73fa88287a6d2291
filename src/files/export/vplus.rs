//! V+ (Adept, and the Stäubli CS7 of the paper's cell).
//!
//! - Rotation: `TRANS(x, y, z, yaw, pitch, roll)` = Transl·Rz(yaw)·Ry(pitch)·Rz(roll),
//!   Z-Y-Z intrinsic — seampilot's own convention (SPEC §1, paper eq. 1), printed
//!   as `decompose` gives it: pitch in [0, 180], yaw and roll in (−180, 180],
//!   roll = 0 at the singular pitches 0 and 180.
//! - Units: mm and degrees.
//! - Rounding: 0.001 mm and 0.0001°. V+ `REAL`s are single precision (about
//!   7 significant digits): 1234.567 mm and 179.9999° are what it holds.
//! - Tool: a program with `TOOL TRANS(..)` (at the monitor: `DO TOOL TRANS(..)`).
//! - Path: a program that fills a location array with `SET seam[i] = TRANS(..)`,
//!   sets the path's tool, moves to `seam[0]` in joint interpolation at 10 %,
//!   then `MOVES` through the rest at the path speed (`SPEED .. MMPS ALWAYS`),
//!   with `BREAK` so the robot stops at each stored location (as the replay
//!   verification reads the sensor there).
//! - Comments: `;`. Names: letters, digits, `_`, 15 characters at most.

use std::fmt::Write;

use super::{ExportOptions, PathSource, ToolSource, fixed, identifier};
use crate::geometry::Location;

const MM_DECIMALS: usize = 3;
const DEG_DECIMALS: usize = 4;
const NAME_MAX: usize = 15;

/// `TRANS(x,y,z,yaw,pitch,roll)` of a location, rounded.
fn trans(l: &Location) -> String {
    let p = l.decompose();
    format!(
        "TRANS({},{},{},{},{},{})",
        fixed(p.x, MM_DECIMALS),
        fixed(p.y, MM_DECIMALS),
        fixed(p.z, MM_DECIMALS),
        fixed(p.yaw, DEG_DECIMALS),
        fixed(p.pitch, DEG_DECIMALS),
        fixed(p.roll, DEG_DECIMALS)
    )
}

fn header(out: &mut String, lines: &[String]) {
    for l in lines {
        let _ = writeln!(out, "; {l}");
    }
    out.push_str(
        "; V+ TRANS(x,y,z,yaw,pitch,roll) = Rz(yaw)*Ry(pitch)*Rz(roll) (Z-Y-Z), mm, deg\n",
    );
    out.push_str("; rounded to 0.001 mm and 0.0001 deg\n");
}

pub(super) fn tool(src: &ToolSource, o: &ExportOptions) -> String {
    let name = identifier(
        o.program_name.as_deref().unwrap_or("set_tool"),
        "p",
        NAME_MAX,
    );
    let t = trans(&src.location);
    let mut out = format!(".PROGRAM {name}()\n");
    header(&mut out, &src.header);
    let _ = writeln!(out, "; at the monitor: DO TOOL {t}");
    let _ = writeln!(out, "    TOOL {t}");
    out.push_str(".END\n");
    out
}

pub(super) fn path(src: &PathSource, o: &ExportOptions) -> String {
    let name = identifier(
        o.program_name.as_deref().unwrap_or("seam_path"),
        "p",
        NAME_MAX,
    );
    let mut out = format!(".PROGRAM {name}()\n");
    header(&mut out, &src.header);
    out.push_str("    AUTO i\n");
    let _ = writeln!(out, "    TOOL {}", trans(&src.tool));
    for (i, p) in src.points.iter().enumerate() {
        let _ = writeln!(out, "    SET seam[{i}] = {}", trans(p));
    }
    out.push_str("    SPEED 10\n    MOVE seam[0]\n    BREAK\n");
    let _ = writeln!(out, "    SPEED {} MMPS ALWAYS", fixed(o.speed_mm_s, 1));
    if src.points.len() > 1 {
        let _ = writeln!(out, "    FOR i = 1 TO {}", src.points.len() - 1);
        out.push_str("        MOVES seam[i]\n        BREAK\n    END\n");
    }
    out.push_str(".END\n");
    out
}
