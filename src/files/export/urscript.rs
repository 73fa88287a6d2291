//! Universal Robots `URScript` (a `.script` program for CB3 / e-Series).
//!
//! - Rotation: a pose `p[x, y, z, rx, ry, rz]` carries a rotation vector —
//!   the unit axis times the angle, in radians — with the angle in [0, π]
//!   (at exactly π its sign is the one the quaternion convention picks).
//! - Units: metres and radians (the only format here that is not mm/deg).
//! - Rounding: 1e-6 m (1 µm) and 1e-6 rad (0.00006°); the controller holds doubles.
//! - Tool: `set_tcp(p[..])` in a program `def set_tool(): .. end` (in a
//!   Polyscope script node, the `set_tcp` line alone). The mass is not in
//!   seampilot's tool files: set the payload on the robot.
//! - Path: `set_tcp` with the path's tool, `movej` to the first location (the
//!   controller's inverse kinematics, joint speed 0.2 rad/s), then `movel`
//!   through the rest at the path speed with no blend radius, so the robot
//!   stops at each (the replay verification reads the sensor there). The poses
//!   are in the robot's base frame.
//! - Comments: `#`.

use std::fmt::Write;

use super::rotation::rotation_vector_rad;
use super::{ExportOptions, PathSource, ToolSource, fixed, identifier};
use crate::geometry::Location;

const M_DECIMALS: usize = 6;
const RAD_DECIMALS: usize = 6;

/// `p[x,y,z,rx,ry,rz]` of a location: metres and a rotation vector, rounded.
fn pose(l: &Location) -> String {
    let p = l.position() / 1000.0;
    let v = rotation_vector_rad(l.rotation());
    format!(
        "p[{},{},{},{},{},{}]",
        fixed(p.x, M_DECIMALS),
        fixed(p.y, M_DECIMALS),
        fixed(p.z, M_DECIMALS),
        fixed(v[0], RAD_DECIMALS),
        fixed(v[1], RAD_DECIMALS),
        fixed(v[2], RAD_DECIMALS)
    )
}

fn header(out: &mut String, lines: &[String]) {
    for l in lines {
        let _ = writeln!(out, "# {l}");
    }
    out.push_str(
        "# URScript p[x,y,z,rx,ry,rz]: metres, rotation vector (axis * angle) in radians\n",
    );
    out.push_str("# rounded to 0.000001 m and 0.000001 rad\n");
}

fn name(o: &ExportOptions, default: &str) -> String {
    identifier(o.program_name.as_deref().unwrap_or(default), "p", 64).to_ascii_lowercase()
}

pub(super) fn tool(src: &ToolSource, o: &ExportOptions) -> String {
    let mut out = String::new();
    header(&mut out, &src.header);
    let _ = writeln!(out, "def {}():", name(o, "set_tool"));
    let _ = writeln!(out, "  set_tcp({})", pose(&src.location));
    out.push_str("end\n");
    out
}

pub(super) fn path(src: &PathSource, o: &ExportOptions) -> String {
    let mut out = String::new();
    header(&mut out, &src.header);
    let _ = writeln!(out, "def {}():", name(o, "seam_path"));
    let _ = writeln!(out, "  set_tcp({})", pose(&src.tool));
    let v = fixed(o.speed_mm_s / 1000.0, 4);
    for (i, p) in src.points.iter().enumerate() {
        if i == 0 {
            let _ = writeln!(out, "  movej({}, a=0.5, v=0.2)", pose(p));
        } else {
            let _ = writeln!(out, "  movel({}, a=0.5, v={v})", pose(p));
        }
    }
    out.push_str("end\n");
    out
}
