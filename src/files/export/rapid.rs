//! ABB RAPID (a `.mod` module for IRC5 / `OmniCore`).
//!
//! - Rotation: an `orient` is a unit quaternion `[q1, q2, q3, q4]` with q1 the
//!   scalar part w (w first, then x, y, z), as ABB's manual defines it
//!   (a 30° turn about y is `[0.965926, 0, 0.258819, 0]`). Written with w ≥ 0.
//! - Units: mm.
//! - Rounding: 0.001 mm and 1e-6 per quaternion component (RAPID `num`s are
//!   single precision; the controller accepts a quaternion whose squares sum
//!   to 1 within far more than the 4e-6 this rounding can cost).
//! - Tool: `PERS tooldata t..:=[TRUE,[[x,y,z],[q1,q2,q3,q4]],[mass,[cog],[1,0,0,0],0,0,0]]`
//!   (`robhold` TRUE: the robot holds the tool). seampilot's tool files carry
//!   no mass properties: with [`ToolLoad`](super::ToolLoad) given they are
//!   written, otherwise tool0's minimal load with a comment that it must be set.
//! - Path: the tool, a `speeddata`, a `robtarget` array, and a procedure that
//!   `MoveJ`s to the first location and `MoveL`s through the rest, `fine` at
//!   each (the replay verification reads the sensor there), `\WObj:=wobj0`
//!   (the locations are in the robot's base frame), with `ConfJ\Off` and
//!   `ConfL\Off` since the file carries no arm configuration (`[0,0,0,0]`).
//! - Comments: `!`. Names: 32 characters at most.

use std::fmt::Write;

use super::rotation::quaternion_wxyz;
use super::{ExportOptions, PathSource, ToolSource, fixed, identifier};
use crate::geometry::Location;

const MM_DECIMALS: usize = 3;
const Q_DECIMALS: usize = 6;
const NAME_MAX: usize = 32;
const NO_EXTERNAL_AXES: &str = "[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]";

/// `[[x,y,z],[q1,q2,q3,q4]]` of a location, rounded.
fn pose(l: &Location) -> String {
    let p = l.position();
    let q = quaternion_wxyz(l.rotation());
    format!(
        "[[{},{},{}],[{},{},{},{}]]",
        fixed(p.x, MM_DECIMALS),
        fixed(p.y, MM_DECIMALS),
        fixed(p.z, MM_DECIMALS),
        fixed(q[0], Q_DECIMALS),
        fixed(q[1], Q_DECIMALS),
        fixed(q[2], Q_DECIMALS),
        fixed(q[3], Q_DECIMALS)
    )
}

/// `[[x,y,z],[q1..q4],[0,0,0,0],[9E+09,..]]`.
fn robtarget(l: &Location) -> String {
    let p = pose(l);
    // pose() is `[[pos],[orient]]`: open it to append confdata and extjoint.
    format!("{},[0,0,0,0],{NO_EXTERNAL_AXES}]", &p[..p.len() - 1])
}

fn cap_name(prefix: &str, free: &str) -> String {
    let id = identifier(free, "", NAME_MAX);
    let mut chars = id.chars();
    let cap: String = chars
        .next()
        .map(|c| c.to_ascii_uppercase().to_string() + chars.as_str())
        .unwrap_or_default();
    identifier(&format!("{prefix}{cap}"), prefix, NAME_MAX)
}

fn header(out: &mut String, lines: &[String]) {
    for l in lines {
        let _ = writeln!(out, "  ! {l}");
    }
    out.push_str("  ! RAPID orient [q1,q2,q3,q4] = quaternion [w,x,y,z] (scalar first), mm\n");
    out.push_str("  ! rounded to 0.001 mm and 0.000001 per quaternion component\n");
}

fn tooldata(out: &mut String, data: &str, l: &Location, o: &ExportOptions) {
    let load = if let Some(load) = &o.load {
        format!(
            "[{},[{},{},{}],[1,0,0,0],0,0,0]",
            fixed(load.mass_kg, 3),
            fixed(load.cog_mm[0], MM_DECIMALS),
            fixed(load.cog_mm[1], MM_DECIMALS),
            fixed(load.cog_mm[2], MM_DECIMALS)
        )
    } else {
        out.push_str("  ! LOAD NOT KNOWN to seampilot: tool0's minimal load is written here.\n");
        out.push_str(
            "  ! Set mass (kg) and centre of gravity (mm) - or run LoadIdentify - before use.\n",
        );
        "[0.001,[0,0,0.001],[1,0,0,0],0,0,0]".to_owned()
    };
    let _ = writeln!(out, "  PERS tooldata {data}:=[TRUE,{},{load}];", pose(l));
}

pub(super) fn tool(src: &ToolSource, o: &ExportOptions) -> String {
    let module = identifier(o.program_name.as_deref().unwrap_or("SpTool"), "M", NAME_MAX);
    let mut out = format!("MODULE {module}\n");
    header(&mut out, &src.header);
    tooldata(&mut out, &cap_name("t", &src.file.name), &src.location, o);
    out.push_str("ENDMODULE\n");
    out
}

pub(super) fn path(src: &PathSource, o: &ExportOptions) -> String {
    let module = identifier(
        o.program_name.as_deref().unwrap_or("SeamPath"),
        "M",
        NAME_MAX,
    );
    let proc = identifier(&format!("Run{module}"), "R", NAME_MAX);
    let tool = cap_name("t", &src.file.tool.name);
    let n = src.points.len();
    let mut out = format!("MODULE {module}\n");
    header(&mut out, &src.header);
    tooldata(&mut out, &tool, &src.tool, o);
    let v = fixed(o.speed_mm_s, 1);
    let _ = writeln!(out, "  CONST speeddata vSeam:=[{v},500,5000,1000];");
    let _ = writeln!(out, "  CONST robtarget pSeam{{{n}}}:=[");
    for (i, p) in src.points.iter().enumerate() {
        let end = if i + 1 == n { "];" } else { "," };
        let _ = writeln!(out, "    {}{end}", robtarget(p));
    }
    let _ = writeln!(out, "  PROC {proc}()");
    out.push_str("    ConfJ\\Off;\n    ConfL\\Off;\n");
    let _ = writeln!(out, "    MoveJ pSeam{{1}},vSeam,fine,{tool}\\WObj:=wobj0;");
    if n > 1 {
        let _ = writeln!(out, "    FOR i FROM 2 TO {n} DO");
        let _ = writeln!(
            out,
            "      MoveL pSeam{{i}},vSeam,fine,{tool}\\WObj:=wobj0;"
        );
        out.push_str("    ENDFOR\n");
    }
    out.push_str("    ConfJ\\On;\n    ConfL\\On;\n  ENDPROC\nENDMODULE\n");
    out
}
