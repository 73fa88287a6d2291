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
    // The arm configuration the planner took (V+ applies it at the next
    // joint move; a straight line cannot change it): one stretch of MOVES per
    // configuration, a joint move into each.
    let config_line = |out: &mut String, i: usize| {
        if let Some(Some(c)) = src.configs.get(i) {
            let _ = writeln!(out, "    {}", c.vplus_keywords().join("\n    "));
        }
    };
    config_line(&mut out, 0);
    out.push_str("    SPEED 10\n    MOVE seam[0]\n    BREAK\n");
    let _ = writeln!(out, "    SPEED {} MMPS ALWAYS", fixed(o.speed_mm_s, 1));
    let n = src.points.len();
    let mut start = 1;
    while start < n {
        let mut end = start;
        while end + 1 < n && src.configs.get(end + 1) == src.configs.get(start) {
            end += 1;
        }
        if src.configs.get(start) == src.configs.get(start - 1) {
            let _ = writeln!(out, "    FOR i = {start} TO {end}");
            out.push_str("        MOVES seam[i]\n        BREAK\n    END\n");
        } else {
            let _ = writeln!(
                out,
                "    ; configuration change before seam[{start}]: back off, joint move, come back"
            );
            out.push_str("    DEPARTS 60\n    BREAK\n");
            config_line(&mut out, start);
            let _ = writeln!(
                out,
                "    APPRO seam[{start}], 60\n    BREAK\n    MOVES seam[{start}]\n    BREAK"
            );
            if end > start {
                let _ = writeln!(out, "    FOR i = {} TO {end}", start + 1);
                out.push_str("        MOVES seam[i]\n        BREAK\n    END\n");
            }
        }
        start = end + 1;
    }
    out.push_str(".END\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::files::path::{PATH_SCHEMA, PATH_VERSION, PathFile, PathMeta, PathPoint, PathTool};
    use crate::geometry::ArmConfig;

    #[test]
    fn a_configuration_change_mid_path_is_a_joint_move_between_two_straight_stretches() {
        let loc = |x: f64| Location::trans(x, 0.0, -200.0, 0.0, 180.0, 0.0);
        let points: Vec<Location> = (0..5).map(|i| loc(600.0 + f64::from(i))).collect();
        let file = PathFile {
            schema: PATH_SCHEMA.into(),
            version: PATH_VERSION,
            tool: PathTool {
                name: "sensor".into(),
                trans: [0.0, 0.0, 250.0, 0.0, 0.0, 0.0],
            },
            points: points
                .iter()
                .enumerate()
                .map(|(i, l)| PathPoint {
                    location: l.to_array(),
                    reading: None,
                    arc_mm: i as f64,
                })
                .collect(),
            meta: PathMeta {
                cell: "t".into(),
                date: "2026-12-16T00:00:00Z".into(),
                method: "best".into(),
                step_mm: 1.0,
                note: String::new(),
                options: Vec::new(),
                spacing_mm: None,
                ended: None,
                stops: None,
            },
            raw: Vec::new(),
        };
        let noflip = ArmConfig {
            righty: true,
            above: true,
            flip: false,
        };
        let flip = ArmConfig {
            flip: true,
            ..noflip
        };
        let src = PathSource {
            file: &file,
            tool: Location::translation(0.0, 0.0, 250.0),
            points,
            header: Vec::new(),
            configs: vec![
                Some(noflip),
                Some(noflip),
                Some(noflip),
                Some(flip),
                Some(flip),
            ],
        };
        let text = path(&src, &ExportOptions::default());
        let lines: Vec<&str> = text.lines().map(str::trim).collect();
        let at = |s: &str| {
            lines
                .iter()
                .position(|l| *l == s)
                .unwrap_or_else(|| panic!("{s}: {text}"))
        };
        // NOFLIP before the first joint move, straight lines to seam[2], then
        // back off, FLIP, a joint approach to seam[3], straight on to seam[4].
        assert!(at("NOFLIP") < at("MOVE seam[0]"), "{text}");
        assert!(at("FOR i = 1 TO 2") < at("DEPARTS 60"), "{text}");
        assert!(at("DEPARTS 60") < at("FLIP"), "{text}");
        assert!(at("FLIP") < at("APPRO seam[3], 60"), "{text}");
        assert!(at("APPRO seam[3], 60") < at("MOVES seam[3]"), "{text}");
        assert!(at("MOVES seam[3]") < at("FOR i = 4 TO 4"), "{text}");
        assert_eq!(
            lines.iter().filter(|l| **l == "RIGHTY").count(),
            2,
            "{text}"
        );
    }
}
