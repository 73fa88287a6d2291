//! KUKA KRL (a `.src` program for KR C4 / KSS 8).
//!
//! - Rotation: a `FRAME` `{X, Y, Z, A, B, C}` with R = Rz(A)·Ry(B)·Rx(C): A about
//!   Z, then B about the new Y', then C about the newest X''. B in [−90, 90],
//!   A and C in (−180, 180]; at B = ±90 C = 0.
//! - Units: mm and degrees.
//! - Rounding: 0.001 mm and 0.0001°. KRL `REAL`s are single precision (about
//!   7 significant digits).
//! - Tool: a program that sets `TOOL_DATA[n]={X ..,Y ..,Z ..,A ..,B ..,C ..}`
//!   (the same line can go in `$config.dat` as it is).
//! - Path: `BAS(#INITMOV,0)`, the path's tool as `$TOOL`, `$BASE=$NULLFRAME`
//!   (the locations are in the robot's base frame, `$WORLD` when `$ROBROOT`
//!   is at the world origin), `PTP` to the first location at 10 % and `LIN`
//!   through the rest at `$VEL.CP` (m/s), without approximation, so the robot
//!   stops at each (the replay verification reads the sensor there).
//! - Comments: `;`. Names: 24 characters at most; the file name must match
//!   the `DEF` name (`seampath.src`).

use std::fmt::Write;

use super::rotation::zyx_deg;
use super::{ExportOptions, PathSource, ToolSource, fixed, identifier};
use crate::geometry::Location;

const MM_DECIMALS: usize = 3;
const DEG_DECIMALS: usize = 4;
const NAME_MAX: usize = 24;

/// `{X ..,Y ..,Z ..,A ..,B ..,C ..}` of a location, rounded.
fn frame(l: &Location) -> String {
    let p = l.position();
    let [a, b, c] = zyx_deg(l.rotation());
    format!(
        "{{X {},Y {},Z {},A {},B {},C {}}}",
        fixed(p.x, MM_DECIMALS),
        fixed(p.y, MM_DECIMALS),
        fixed(p.z, MM_DECIMALS),
        fixed(a, DEG_DECIMALS),
        fixed(b, DEG_DECIMALS),
        fixed(c, DEG_DECIMALS)
    )
}

fn head(out: &mut String, name: &str, lines: &[String]) {
    let _ = write!(out, "&ACCESS RVP\n&REL 1\nDEF {name}( )\n");
    for l in lines {
        let _ = writeln!(out, ";{l}");
    }
    out.push_str(
        ";KRL {X,Y,Z,A,B,C}: R = Rz(A)*Ry(B)*Rx(C) (A about Z, B about Y', C about X''), mm, deg\n",
    );
    out.push_str(";rounded to 0.001 mm and 0.0001 deg\n");
}

pub(super) fn tool(src: &ToolSource, o: &ExportOptions) -> String {
    let default = format!("sp_tool{}", o.tool_number);
    let name = identifier(o.program_name.as_deref().unwrap_or(&default), "p", NAME_MAX);
    let mut out = String::new();
    head(&mut out, &name, &src.header);
    out.push_str(";the TOOL_DATA line below can also go in $config.dat as it is\n");
    let _ = writeln!(out, "TOOL_DATA[{}]={}", o.tool_number, frame(&src.location));
    out.push_str("END\n");
    out
}

pub(super) fn path(src: &PathSource, o: &ExportOptions) -> String {
    let name = identifier(
        o.program_name.as_deref().unwrap_or("seampath"),
        "p",
        NAME_MAX,
    );
    let mut out = String::new();
    head(&mut out, &name, &src.header);
    out.push_str("BAS(#INITMOV,0)\nBAS(#VEL_PTP,10)\n");
    let _ = writeln!(out, "$TOOL={}", frame(&src.tool));
    out.push_str("$BASE=$NULLFRAME\n");
    let _ = writeln!(out, "$VEL.CP={}", fixed(o.speed_mm_s / 1000.0, 4));
    for (i, p) in src.points.iter().enumerate() {
        let motion = if i == 0 { "PTP" } else { "LIN" };
        let _ = writeln!(out, "{motion} {}", frame(p));
    }
    out.push_str("END\n");
    out
}
