//! Export of tool definitions and taught paths to controller languages: V+,
//! Stäubli VAL3, ABB RAPID, KUKA KRL, FANUC TP (`.ls`), Universal Robots
//! `URScript`, plus seampilot's own JSON and a CSV listing.
//!
//! Each format is a small module with its conventions at its top (rotation
//! convention, units, the rounding its controller accepts). Every file
//! starts with a header saying which tool — and which calibration, when one
//! produced it — or which taught path it came from. Output is deterministic:
//! no export time is written, so the same input always gives the same bytes
//! (the golden files in `tests/golden/` rely on it). Schema and formats in
//! `docs/files.md`.

mod csv;
mod fanuc;
mod json;
mod krl;
mod rapid;
pub mod rotation;
mod urscript;
mod val3;
mod vplus;

use std::fmt;
use std::str::FromStr;

use crate::files::path::PathFile;
use crate::files::tool::ToolFile;
use crate::geometry::Location;

/// A file format seampilot writes (and, for tools, mostly reads).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Adept/Stäubli V+ (`TOOL TRANS(..)`, a location-array program).
    Vplus,
    /// Stäubli VAL3 data (`.dtx`: `tool` and `pointRx` entries).
    Val3,
    /// ABB RAPID module (`tooldata`, `robtarget`s, `MoveL`).
    Rapid,
    /// KUKA KRL (`TOOL_DATA[n]`, `LIN`).
    Krl,
    /// FANUC TP listing (`.ls`: UTOOL through a position register, `L P[i]`).
    Fanuc,
    /// Universal Robots `URScript` (`set_tcp`, `movel`).
    Urscript,
    /// seampilot's own versioned JSON (the tool or path file itself).
    Json,
    /// A CSV listing: one location a row, with the sensor reading.
    Csv,
}

impl Format {
    /// Every format, in the order menus show them.
    #[must_use]
    pub fn all() -> &'static [Format] {
        &[
            Format::Vplus,
            Format::Val3,
            Format::Rapid,
            Format::Krl,
            Format::Fanuc,
            Format::Urscript,
            Format::Json,
            Format::Csv,
        ]
    }

    /// The name used on the command line (`vplus`, `val3`, ...).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Format::Vplus => "vplus",
            Format::Val3 => "val3",
            Format::Rapid => "rapid",
            Format::Krl => "krl",
            Format::Fanuc => "fanuc",
            Format::Urscript => "urscript",
            Format::Json => "json",
            Format::Csv => "csv",
        }
    }

    /// The usual file extension, without the dot.
    #[must_use]
    pub fn extension(self) -> &'static str {
        match self {
            Format::Vplus => "v2",
            Format::Val3 => "dtx",
            Format::Rapid => "mod",
            Format::Krl => "src",
            Format::Fanuc => "ls",
            Format::Urscript => "script",
            Format::Json => "json",
            Format::Csv => "csv",
        }
    }

    /// A label for menus ("ABB RAPID").
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Format::Vplus => "V+",
            Format::Val3 => "Stäubli VAL3",
            Format::Rapid => "ABB RAPID",
            Format::Krl => "KUKA KRL",
            Format::Fanuc => "FANUC TP",
            Format::Urscript => "URScript",
            Format::Json => "seampilot JSON",
            Format::Csv => "CSV",
        }
    }

    /// Whether [`import_tool`](crate::files::import::import_tool) reads tools in this format.
    #[must_use]
    pub fn imports_tools(self) -> bool {
        !matches!(self, Format::Csv)
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A format name that is not one of [`Format::all`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown format `{given}` (one of: vplus, val3, rapid, krl, fanuc, urscript, json, csv)")]
pub struct UnknownFormat {
    /// What was given.
    pub given: String,
}

impl FromStr for Format {
    type Err = UnknownFormat;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.trim().to_ascii_lowercase();
        let alias = match lower.as_str() {
            "v+" | "vplus" => Some(Format::Vplus),
            "ur" => Some(Format::Urscript),
            "kuka" => Some(Format::Krl),
            "abb" => Some(Format::Rapid),
            "staubli" => Some(Format::Val3),
            _ => None,
        };
        alias
            .or_else(|| Format::all().iter().copied().find(|f| f.name() == lower))
            .ok_or(UnknownFormat {
                given: s.to_owned(),
            })
    }
}

/// The mass properties RAPID's `tooldata` needs; seampilot's tool files do not
/// carry them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToolLoad {
    /// The tool's mass (kg), > 0.
    pub mass_kg: f64,
    /// Its centre of gravity in the flange frame (mm).
    pub cog_mm: [f64; 3],
}

/// Choices an export needs beyond the file itself.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportOptions {
    /// The controller's tool slot: KRL `TOOL_DATA[n]`, FANUC `UTOOL[n]`.
    pub tool_number: u16,
    /// The FANUC position register the tool goes through (`PR[n]=P[..]`, `UTOOL[t]=PR[n]`).
    pub fanuc_register: u16,
    /// Path speed (mm/s) of the linear moves; the approach to the first point
    /// is a joint move at a low override.
    pub speed_mm_s: f64,
    /// Program / module name; default from the format (`seampath`, `sp_tool1`, ...).
    pub program_name: Option<String>,
    /// The tool's mass properties for RAPID; `None` writes tool0's minimal load
    /// with a comment saying it must be set.
    pub load: Option<ToolLoad>,
    /// How CSV and JSON exports give orientations (the controller formats
    /// have their own convention).
    pub rotation: RotationColumns,
}

/// The orientation columns of CSV and JSON exports (`--rotation`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RotationColumns {
    /// V+ yaw, pitch, roll (Z-Y-Z), the `trans` values as stored.
    #[default]
    Zyz,
    /// The rotation matrix, row by row: `r11 r12 r13 r21 .. r33`.
    Matrix,
    /// The unit quaternion `[w, x, y, z]`, w ≥ 0.
    Quaternion,
}

impl std::str::FromStr for RotationColumns {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "zyz" => Ok(Self::Zyz),
            "matrix" => Ok(Self::Matrix),
            "quaternion" => Ok(Self::Quaternion),
            _ => Err(format!(
                "`{s}` is not a rotation form (zyz, matrix, quaternion)"
            )),
        }
    }
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            tool_number: 1,
            fanuc_register: 100,
            speed_mm_s: 50.0,
            program_name: None,
            load: None,
            rotation: RotationColumns::Zyz,
        }
    }
}

/// Why an export cannot be written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExportError {
    /// A number in the input is NaN or infinite.
    #[error("field `{field}` is not a finite number")]
    NotFinite {
        /// The field, as a path (`points[3].location`).
        field: String,
    },
    /// A path without locations.
    #[error("the path has no locations to export")]
    EmptyPath,
    /// An option outside what the controller accepts.
    #[error("option `{option}`: {message}")]
    BadOption {
        /// The option (`speed_mm_s`, `tool_number`, ...).
        option: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// A tool, ready for a format module: its location and the header lines.
pub(crate) struct ToolSource<'a> {
    /// The tool file.
    pub file: &'a ToolFile,
    /// TCP = flange : `location`.
    pub location: Location,
    /// Where it came from, ASCII, one line each, without comment markers.
    pub header: Vec<String>,
}

/// A path, ready for a format module.
pub(crate) struct PathSource<'a> {
    /// The path file.
    pub file: &'a PathFile,
    /// The path's tool: TCP = flange : `tool`.
    pub tool: Location,
    /// The TCP locations, in order.
    pub points: Vec<Location>,
    /// Where it came from, ASCII, one line each, without comment markers.
    pub header: Vec<String>,
    /// The arm configuration the motion planner takes at each location
    /// (`None`: unreachable in the nominal model), for V+ and VAL3.
    pub configs: Vec<Option<crate::geometry::ArmConfig>>,
}

/// Export a tool definition with the default [`ExportOptions`].
///
/// # Errors
/// A non-finite number in the tool.
pub fn export_tool(tool: &ToolFile, format: Format) -> Result<String, ExportError> {
    export_tool_with(tool, format, &ExportOptions::default())
}

/// Export a taught path with the default [`ExportOptions`].
///
/// # Errors
/// An empty path, or a non-finite number in it.
pub fn export_path(path: &PathFile, format: Format) -> Result<String, ExportError> {
    export_path_with(path, format, &ExportOptions::default())
}

/// Export a tool definition.
///
/// # Errors
/// A non-finite number in the tool, or an option the controller cannot take.
pub fn export_tool_with(
    tool: &ToolFile,
    format: Format,
    options: &ExportOptions,
) -> Result<String, ExportError> {
    check_options(options)?;
    finite(&tool.trans, "trans")?;
    if let Some(c) = &tool.calibration {
        finite(&c.sigma_um, "calibration.sigma_um")?;
        finite(&c.assumed, "calibration.assumed")?;
    }
    let src = ToolSource {
        file: tool,
        location: tool.location(),
        header: tool_header(tool),
    };
    Ok(match format {
        Format::Vplus => vplus::tool(&src, options),
        Format::Val3 => val3::tool(&src, options),
        Format::Rapid => rapid::tool(&src, options),
        Format::Krl => krl::tool(&src, options),
        Format::Fanuc => fanuc::tool(&src, options),
        Format::Urscript => urscript::tool(&src, options),
        Format::Json => json::tool(tool, options.rotation),
        Format::Csv => csv::tool(&src, options.rotation),
    })
}

/// Export a taught path: its tool, then a linear move through every location.
///
/// # Errors
/// An empty path, a non-finite number in it, or an option the controller
/// cannot take.
pub fn export_path_with(
    path: &PathFile,
    format: Format,
    options: &ExportOptions,
) -> Result<String, ExportError> {
    check_options(options)?;
    if path.points.is_empty() {
        return Err(ExportError::EmptyPath);
    }
    finite(&path.tool.trans, "tool.trans")?;
    for (i, p) in path.points.iter().enumerate() {
        finite(&p.location, &format!("points[{i}].location"))?;
    }
    let tool = Location::from_array(path.tool.trans);
    let points: Vec<Location> = path
        .points
        .iter()
        .map(|p| Location::from_array(p.location))
        .collect();
    let configs = if matches!(format, Format::Vplus | Format::Val3) {
        // The nominal RX90: the robot a path file is taught on (SPEC §1).
        crate::geometry::posture::path_configurations(
            &crate::geometry::RobotModel::rx90(),
            &tool,
            &points,
        )
    } else {
        Vec::new()
    };
    let src = PathSource {
        file: path,
        tool,
        points,
        header: path_header(path),
        configs,
    };
    Ok(match format {
        Format::Vplus => vplus::path(&src, options),
        Format::Val3 => val3::path(&src, options),
        Format::Rapid => rapid::path(&src, options),
        Format::Krl => krl::path(&src, options),
        Format::Fanuc => fanuc::path(&src, options),
        Format::Urscript => urscript::path(&src, options),
        Format::Json => json::path(path, options.rotation),
        Format::Csv => csv::path(&src, options.rotation),
    })
}

fn check_options(o: &ExportOptions) -> Result<(), ExportError> {
    if !(o.speed_mm_s > 0.0 && o.speed_mm_s <= 2000.0) {
        return Err(ExportError::BadOption {
            option: "speed_mm_s",
            message: format!("{} is not in (0, 2000] mm/s", o.speed_mm_s),
        });
    }
    if o.tool_number == 0 || o.tool_number > 32 {
        return Err(ExportError::BadOption {
            option: "tool_number",
            message: format!("{} is not a tool slot (1 ... 32)", o.tool_number),
        });
    }
    if o.fanuc_register == 0 {
        return Err(ExportError::BadOption {
            option: "fanuc_register",
            message: "position registers start at 1".into(),
        });
    }
    if let Some(l) = &o.load
        && !(l.mass_kg > 0.0 && l.mass_kg.is_finite() && l.cog_mm.iter().all(|v| v.is_finite()))
    {
        return Err(ExportError::BadOption {
            option: "load",
            message: format!(
                "mass {} kg must be > 0 and the centre of gravity finite",
                l.mass_kg
            ),
        });
    }
    Ok(())
}

fn finite(values: &[f64], field: &str) -> Result<(), ExportError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ExportError::NotFinite {
            field: field.to_owned(),
        })
    }
}

/// `trans(x, y, z, yaw, pitch, roll)` with 4 decimals, for headers.
fn trans_text(t: &[f64; 6]) -> String {
    let v: Vec<String> = t.iter().map(|v| fixed(*v, 4)).collect();
    format!("trans({})", v.join(", "))
}

fn tool_header(t: &ToolFile) -> Vec<String> {
    let kind = match t.kind {
        Some(crate::model::ToolKind::Sensor) => " (seam sensor)",
        Some(crate::model::ToolKind::Laser) => " (laser focus)",
        None => "",
    };
    let mut h = vec![
        format!("seampilot tool \"{}\"{kind}", ascii(&t.name)),
        format!(
            "TCP = flange : {} (V+ Z-Y-Z, mm, deg)",
            trans_text(&t.location().to_array())
        ),
    ];
    match &t.calibration {
        Some(c) => {
            h.push(format!(
                "calibrated by {} on {}, cell {}",
                ascii(&c.method),
                ascii(&c.date),
                ascii(&c.cell)
            ));
            h.push(format!(
                "predicted 1-sigma {:.1} / {:.1} / {:.1} um along tool x / y / z",
                c.sigma_um[0], c.sigma_um[1], c.sigma_um[2]
            ));
            h.push(format!(
                "started from the assumed tool {}",
                trans_text(&c.assumed)
            ));
        }
        None => h.push("not from a calibration (a plain tool definition)".into()),
    }
    h
}

fn path_header(p: &PathFile) -> Vec<String> {
    let length_mm = p.points.last().map_or(0.0, |q| q.arc_mm);
    let mut h = vec![
        format!(
            "seampilot path: {} locations, {} mm along the seam",
            p.points.len(),
            fixed(length_mm, 3)
        ),
        format!(
            "taught {} on cell {}, method {}, step {} mm",
            ascii(&p.meta.date),
            ascii(&p.meta.cell),
            ascii(&p.meta.method),
            fixed(p.meta.step_mm, 3)
        ),
        format!(
            "tool \"{}\": TCP = flange : {} (V+ Z-Y-Z, mm, deg)",
            ascii(&p.tool.name),
            trans_text(&Location::from_array(p.tool.trans).to_array())
        ),
    ];
    if !p.meta.note.trim().is_empty() {
        h.push(format!("note: {}", ascii(&p.meta.note)));
    }
    h
}

/// `v` with `decimals` decimals, never `-0.000`.
pub(crate) fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_owned(),
        _ => s,
    }
}

/// Printable ASCII only, on one line (controller files are often Latin-1 or
/// ASCII; a comment must not break the file).
pub(crate) fn ascii(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            ' '..='~' => c,
            '\n' | '\r' | '\t' => ' ',
            _ => '?',
        })
        .collect()
}

/// An identifier from a free name: letters, digits and `_`, starting with a
/// letter (`prefix` is put in front when it would not), at most `max` long.
pub(crate) fn identifier(name: &str, prefix: &str, max: usize) -> String {
    let mut out = String::new();
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c);
        } else if !out.ends_with('_') && !out.is_empty() {
            out.push('_');
        }
    }
    let trimmed = out.trim_end_matches('_');
    let mut id = if trimmed.starts_with(|c: char| c.is_ascii_alphabetic()) {
        trimmed.to_owned()
    } else {
        format!("{prefix}{trimmed}")
    };
    id.truncate(max);
    id.trim_end_matches('_').to_owned()
}

/// Greedy word wrap to lines of at most `width` characters (longer words are cut).
pub(crate) fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let mut word = word.to_owned();
        while word.len() > width {
            if !line.is_empty() {
                lines.push(std::mem::take(&mut line));
            }
            let rest = word.split_off(width);
            lines.push(word);
            word = rest;
        }
        if !line.is_empty() && line.len() + 1 + word.len() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(&word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

impl RotationColumns {
    /// The column names (CSV) of this form, after `x_mm, y_mm, z_mm`.
    #[must_use]
    pub fn columns(self) -> &'static [&'static str] {
        match self {
            Self::Zyz => &["yaw_deg", "pitch_deg", "roll_deg"],
            Self::Matrix => &[
                "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33",
            ],
            Self::Quaternion => &["qw", "qx", "qy", "qz"],
        }
    }

    /// The orientation of `trans` in this form.
    #[must_use]
    pub fn values(self, trans: &[f64; 6]) -> Vec<f64> {
        let r = *Location::from_array(*trans).rotation();
        match self {
            Self::Zyz => trans[3..].to_vec(),
            Self::Matrix => (0..9).map(|i| r[(i / 3, i % 3)]).collect(),
            Self::Quaternion => rotation::quaternion_wxyz(&r).to_vec(),
        }
    }

    /// A one-line description for file headers.
    #[must_use]
    pub fn describe(self) -> &'static str {
        match self {
            Self::Zyz => {
                "yaw, pitch, roll: V+ Z-Y-Z, R = Rz(yaw)*Ry(pitch)*Rz(roll); mm, deg; not rounded"
            }
            Self::Matrix => {
                "r11..r33: the rotation matrix row by row (columns: the frame's x, y, z axes in its parent); mm; not rounded"
            }
            Self::Quaternion => {
                "qw, qx, qy, qz: unit quaternion, scalar first, qw >= 0; mm; not rounded"
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_parse_by_name() {
        for f in Format::all() {
            assert_eq!(f.name().parse::<Format>(), Ok(*f));
        }
        assert_eq!("V+".parse::<Format>(), Ok(Format::Vplus));
        assert!("gcode".parse::<Format>().is_err());
    }

    #[test]
    fn helpers() {
        assert_eq!(fixed(-0.0001, 3), "0.000");
        assert_eq!(fixed(-0.0006, 3), "-0.001");
        assert_eq!(
            identifier("sensor calibrated 2026-12-13", "t", 32),
            "sensor_calibrated_2026_12_13"
        );
        assert_eq!(identifier("2nd tool", "t", 5), "t2nd");
        assert_eq!(identifier("", "t", 5), "t");
        assert_eq!(wrap("abc defg hi", 7), vec!["abc", "defg hi"]);
        assert_eq!(wrap("abcdefghij", 4), vec!["abcd", "efgh", "ij"]);
    }
}
