//! Stäubli VAL3 data (`.dtx`, the XML database of a VAL3 application).
//!
//! - Rotation: a `trsf` is x, y, z, rx, ry, rz with R = Rx(rx)·Ry(ry)·Rz(rz) —
//!   X-Y-Z intrinsic (rx about x, then ry about the new y, then rz about the new
//!   z). ry in [−90, 90], rx and rz in (−180, 180]; at ry = ±90 rz = 0.
//! - Units: mm and degrees.
//! - Rounding: 0.001 mm and 0.0001°. VAL3 `num`s are doubles, so nothing is
//!   lost on the controller; four decimals of a degree are 2 µrad, far below
//!   what a calibration resolves.
//! - Tool: a `tool` array of one, child of `flange[0]`, with no gripper I/O.
//! - Path: the tool, then a `pointRx` array (child of `world[0]`, the robot's
//!   world frame) with configuration `ssame`/`esame`/`wsame`, so `movel` keeps
//!   the arm's posture along the seam. A `.dtx` holds data only; the program
//!   that moves through it is the application's (`movej(pSeam[0], tSeam, mDesc)`
//!   then `movel(pSeam[i], tSeam, mDesc)` in a loop).
//! - Comments: XML comments (never `--` inside). Names: 15 characters at most.

use std::fmt::Write;

use super::rotation::xyz_deg;
use super::{ExportOptions, PathSource, ToolSource, ascii, fixed, identifier};
use crate::geometry::Location;

const MM_DECIMALS: usize = 3;
const DEG_DECIMALS: usize = 4;
const NAME_MAX: usize = 15;

const OPEN: &str = "<Database xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" xmlns=\"http://www.staubli.com/robotics/VAL3/Data/2\">\n  <Datas>\n";
const CLOSE: &str = "  </Datas>\n</Database>\n";

/// `x=".." y=".." z=".." rx=".." ry=".." rz=".."` of a location, rounded.
fn trsf(l: &Location) -> String {
    let p = l.position();
    let [rx, ry, rz] = xyz_deg(l.rotation());
    format!(
        "x=\"{}\" y=\"{}\" z=\"{}\" rx=\"{}\" ry=\"{}\" rz=\"{}\"",
        fixed(p.x, MM_DECIMALS),
        fixed(p.y, MM_DECIMALS),
        fixed(p.z, MM_DECIMALS),
        fixed(rx, DEG_DECIMALS),
        fixed(ry, DEG_DECIMALS),
        fixed(rz, DEG_DECIMALS)
    )
}

/// A VAL3 name: `prefix` then the name with its first letter capitalised.
fn name(prefix: &str, free: &str) -> String {
    let id = identifier(free, "", NAME_MAX);
    let mut chars = id.chars();
    let cap: String = chars
        .next()
        .map(|c| c.to_ascii_uppercase().to_string() + chars.as_str())
        .unwrap_or_default();
    identifier(&format!("{prefix}{cap}"), prefix, NAME_MAX)
}

fn comment(s: &str) -> String {
    let mut c = ascii(s);
    while c.contains("--") {
        c = c.replace("--", "- -");
    }
    format!("<!-- {c} -->\n")
}

fn head(out: &mut String, lines: &[String]) {
    out.push_str("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n");
    for l in lines {
        out.push_str(&comment(l));
    }
    out.push_str(&comment(
        "VAL3 trsf x,y,z,rx,ry,rz: R = Rx(rx)*Ry(ry)*Rz(rz) (X-Y-Z intrinsic), mm, deg",
    ));
    out.push_str(&comment("rounded to 0.001 mm and 0.0001 deg"));
    out.push_str(OPEN);
}

fn tool_data(out: &mut String, data: &str, l: &Location) {
    let _ = writeln!(
        out,
        "    <Data name=\"{data}\" access=\"public\" xsi:type=\"array\" type=\"tool\" size=\"1\">"
    );
    let _ = writeln!(
        out,
        "      <Value key=\"0\" {} fatherId=\"flange[0]\" />",
        trsf(l)
    );
    out.push_str("    </Data>\n");
}

pub(super) fn tool(src: &ToolSource, _o: &ExportOptions) -> String {
    let mut out = String::new();
    head(&mut out, &src.header);
    tool_data(&mut out, &name("t", &src.file.name), &src.location);
    out.push_str(CLOSE);
    out
}

pub(super) fn path(src: &PathSource, o: &ExportOptions) -> String {
    let mut out = String::new();
    head(&mut out, &src.header);
    tool_data(&mut out, &name("t", &src.file.tool.name), &src.tool);
    let points = name("p", o.program_name.as_deref().unwrap_or("seam"));
    let _ = writeln!(
        out,
        "    <Data name=\"{points}\" access=\"public\" xsi:type=\"array\" type=\"pointRx\" size=\"{}\">",
        src.points.len()
    );
    for (i, p) in src.points.iter().enumerate() {
        // The configuration the planner took there (VAL3's `config` of the
        // point), or `same` (keep the present one) where the model has none.
        let (shoulder, elbow, wrist) = match src.configs.get(i).copied().flatten() {
            Some(c) => (
                if c.righty { "righty" } else { "lefty" },
                if c.above { "epositive" } else { "enegative" },
                if c.flip { "wnegative" } else { "wpositive" },
            ),
            None => ("ssame", "esame", "wsame"),
        };
        let _ = writeln!(
            out,
            "      <Value key=\"{i}\" {} shoulder=\"{shoulder}\" elbow=\"{elbow}\" wrist=\"{wrist}\" fatherId=\"world[0]\" />",
            trsf(p)
        );
    }
    out.push_str("    </Data>\n");
    out.push_str(CLOSE);
    out
}
