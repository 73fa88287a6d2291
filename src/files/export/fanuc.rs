//! FANUC TP programs as ASCII listings (`.ls`, R-30iA/B: load with the
//! controller's ASCII upload or compile with `MakeTP`).
//!
//! - Rotation: W, P, R with R = Rz(R)·Ry(P)·Rx(W) — W about the fixed X, then P
//!   about the fixed Y, then R about the fixed Z (the same matrix as KRL's
//!   A, B, C = R, P, W). P in [−90, 90], W and R in (−180, 180]; at P = ±90 W = 0.
//! - Units: mm and degrees.
//! - Rounding: 0.001 mm and 0.001°: the `/POS` section holds three decimals,
//!   written as the controller writes them (`.500` without its zero, an exact
//!   zero `0.000`, never `-0.000`), in fields nine wide.
//! - Tool: a TP program cannot set a frame from constants, so the tool is a
//!   position `P[1]` of the program, copied to a position register and from it
//!   to the tool frame: `PR[r]=P[1]`, `UTOOL[t]=PR[r]` (`r` = 100 and `t` = 1 by
//!   default; the register is overwritten).
//! - Path: the path's tool the same way (held in `P[n+1]`), `UFRAME_NUM=0`
//!   (the locations are in the world frame), `UTOOL_NUM=t`, `J P[1] 10% FINE`,
//!   then `L P[i] ..mm/sec FINE` through the rest, so the robot stops at each
//!   (the replay verification reads the sensor there). The file carries no arm
//!   configuration: `CONFIG : 'N U T, 0, 0, 0'` is assumed and said so.
//! - Remarks (`!`) hold 32 characters at most, so the header is wrapped.
//!   Lines end with CRLF, as controller exports do. Program names: upper case,
//!   36 characters at most.

use std::fmt::Write;

use super::rotation::wpr_deg;
use super::{ExportOptions, PathSource, ToolSource, ascii, fixed, identifier, wrap};
use crate::geometry::Location;

const DECIMALS: usize = 3;
const REMARK_MAX: usize = 32;
const NAME_MAX: usize = 36;
const CONFIG: &str = "'N U T, 0, 0, 0'";

/// A /POS number: three decimals, no leading zero below 1, never `-0.000`.
fn pos_number(v: f64) -> String {
    let s = fixed(v, DECIMALS);
    if s == "0.000" {
        return s;
    }
    if let Some(rest) = s.strip_prefix("0.") {
        format!(".{rest}")
    } else if let Some(rest) = s.strip_prefix("-0.") {
        format!("-.{rest}")
    } else {
        s
    }
}

/// One `P[i]{..};` block.
fn position(out: &mut String, index: usize, tool_number: u16, l: &Location) {
    let p = l.position();
    let [w, pp, r] = wpr_deg(l.rotation());
    let _ = write!(
        out,
        "P[{index}]{{\r\n   GP1:\r\n\tUF : 0, UT : {tool_number},\t\tCONFIG : {CONFIG},\r\n\
         \tX = {:>9}  mm,\tY = {:>9}  mm,\tZ = {:>9}  mm,\r\n\
         \tW = {:>9} deg,\tP = {:>9} deg,\tR = {:>9} deg\r\n}};\r\n",
        pos_number(p.x),
        pos_number(p.y),
        pos_number(p.z),
        pos_number(w),
        pos_number(pp),
        pos_number(r)
    );
}

/// `DATE yy-mm-dd  TIME hh:mm:ss` from an RFC 3339 date (the file's own date,
/// so the export is deterministic; the controller rewrites it on load).
fn attr_date(rfc3339: Option<&str>) -> String {
    let d = rfc3339.unwrap_or("");
    let ok = d.len() >= 19 && d.is_char_boundary(19) && d.as_bytes()[10] == b'T';
    if ok {
        format!("DATE {}  TIME {}", &d[2..10], &d[11..19])
    } else {
        "DATE 70-01-01  TIME 00:00:00".to_owned()
    }
}

fn remarks(lines: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    for l in lines {
        let clean: String = ascii(l)
            .chars()
            .map(|c| match c {
                ';' => ',',
                '"' | '\'' => ' ',
                _ => c,
            })
            .collect();
        out.extend(
            wrap(&clean, REMARK_MAX)
                .into_iter()
                .map(|r| format!("!{r} ;")),
        );
    }
    out
}

fn program(name: &str, comment: &str, date: &str, mn: &[String], pos: &str) -> String {
    let mut out = String::new();
    let _ = write!(
        out,
        "/PROG  {name}\r\n/ATTR\r\nOWNER\t\t= MNEDITOR;\r\nCOMMENT\t\t= \"{comment}\";\r\n\
         PROG_SIZE\t= 0;\r\nCREATE\t\t= {date};\r\nMODIFIED\t= {date};\r\nFILE_NAME\t= ;\r\n\
         VERSION\t\t= 0;\r\nLINE_COUNT\t= {};\r\nMEMORY_SIZE\t= 0;\r\nPROTECT\t\t= READ_WRITE;\r\n\
         TCD:  STACK_SIZE\t= 0,\r\n      TASK_PRIORITY\t= 50,\r\n      TIME_SLICE\t= 0,\r\n\
         \x20     BUSY_LAMP_OFF\t= 0,\r\n      ABORT_REQUEST\t= 0,\r\n      PAUSE_REQUEST\t= 0;\r\n\
         DEFAULT_GROUP\t= 1,*,*,*,*;\r\nCONTROL_CODE\t= 00000000 00000000;\r\n/MN\r\n",
        mn.len()
    );
    for (i, line) in mn.iter().enumerate() {
        // Motion lines put their letter right after the colon; others two spaces.
        let sep = if line.starts_with("J ") || line.starts_with("L ") {
            ""
        } else {
            "  "
        };
        let _ = write!(out, "{:>4}:{sep}{line}\r\n", i + 1);
    }
    out.push_str("/POS\r\n");
    out.push_str(pos);
    out.push_str("/END\r\n");
    out
}

fn name_of(o: &ExportOptions, default: &str) -> String {
    identifier(o.program_name.as_deref().unwrap_or(default), "P", NAME_MAX).to_ascii_uppercase()
}

pub(super) fn tool(src: &ToolSource, o: &ExportOptions) -> String {
    let (t, r) = (o.tool_number, o.fanuc_register);
    let mut head = src.header.clone();
    head.push("FANUC W,P,R: R = Rz(R)*Ry(P)*Rx(W), mm, deg, rounded to 0.001".into());
    head.push(format!(
        "sets UTOOL[{t}] through PR[{r}], select it with UTOOL_NUM={t}"
    ));
    let mut mn = remarks(&head);
    mn.push(format!("PR[{r}]=P[1]    ;"));
    mn.push(format!("UTOOL[{t}]=PR[{r}] ;"));
    let mut pos = String::new();
    position(&mut pos, 1, t, &src.location);
    let date = attr_date(src.file.calibration.as_ref().map(|c| c.date.as_str()));
    program(
        &name_of(o, &format!("SETUT{t}")),
        "seampilot tool",
        &date,
        &mn,
        &pos,
    )
}

pub(super) fn path(src: &PathSource, o: &ExportOptions) -> String {
    let (t, r) = (o.tool_number, o.fanuc_register);
    let n = src.points.len();
    let mut head = src.header.clone();
    head.push("FANUC W,P,R: R = Rz(R)*Ry(P)*Rx(W), mm, deg, rounded to 0.001".into());
    head.push(format!(
        "sets UTOOL[{t}] through PR[{r}] from P[{}]; CONFIG N U T, 0, 0, 0 is assumed: check it at P[1]",
        n + 1
    ));
    let mut mn = remarks(&head);
    mn.push(format!("PR[{r}]=P[{}]    ;", n + 1));
    mn.push(format!("UTOOL[{t}]=PR[{r}] ;"));
    mn.push("UFRAME_NUM=0 ;".into());
    mn.push(format!("UTOOL_NUM={t} ;"));
    let speed = o.speed_mm_s.round().max(1.0);
    for i in 1..=n {
        if i == 1 {
            mn.push("J P[1] 10% FINE    ;".into());
        } else {
            mn.push(format!("L P[{i}] {speed}mm/sec FINE    ;"));
        }
    }
    let mut pos = String::new();
    for (i, p) in src.points.iter().enumerate() {
        position(&mut pos, i + 1, t, p);
    }
    position(&mut pos, n + 1, t, &src.tool);
    let date = attr_date(Some(&src.file.meta.date));
    program(&name_of(o, "SEAMPATH"), "seampilot path", &date, &mn, &pos)
}
