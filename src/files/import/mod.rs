//! Import of tool definitions already on a controller, so that one can be the
//! assumed tool of a calibration: V+ `TOOL ..` (any location expression, see
//! [`crate::geometry::expr`]), KRL `{X .., C ..}`, RAPID `tooldata`,
//! `URScript` `set_tcp(..)`, and — to read back what seampilot exports — VAL3
//! `tool` data, FANUC `UTOOL[t]=PR[r]` programs and seampilot's own JSON.
//!
//! Each reader finds every tool definition in the text (a label for each:
//! `TOOL`, `TOOL_DATA[3]`, `tGripper`, ...). [`import_tool`] takes the only one
//! there is; with several it asks for a choice ([`import_tool_select`]). A
//! KRL `$config.dat` lists all its slots, the unused ones zero: zero tools are
//! dropped when a non-zero one is there. The conventions are those of the
//! exporters ([`crate::files::export`]).
//!
//! An import is never silent: it evaluates what it reads completely (a V+
//! expression through the calculator, simple variables in `URScript`, RAPID
//! and KRL resolved) or refuses with the line and the part it could not use.
//! Frames that are not tools (KRL `$BASE`, RAPID `wobjdata`, V+ `BASE`, ...)
//! are refused as tools, saying what they are. Comma decimals, duplicated or
//! missing components, non-finite numbers and offsets beyond
//! [`MAX_TOOL_OFFSET_MM`] are refused. Every reader is linear in the file's
//! length and recurses nowhere, so hostile files get an error, not a hang or
//! a stack overflow.

mod fanuc;
mod krl;
mod rapid;
mod text;
mod urscript;
mod val3;
mod vplus;

use std::collections::HashMap;
use std::fmt::Write as _;

use nalgebra::{Matrix3, Vector3};

use crate::files::FileError;
use crate::files::export::Format;
use crate::files::tool::ToolFile;
use crate::geometry::Location;

pub use text::{MAX_ANGLE_DEG, MAX_NESTING, MAX_TOOL_OFFSET_MM};

/// A tool definition found in a controller file.
#[derive(Clone, Debug, PartialEq)]
pub struct FoundTool {
    /// What the file calls it: `TOOL`, `TOOL_DATA[3]`, `tGripper`, `set_tcp`.
    pub label: String,
    /// The line it starts on (1-based).
    pub line: usize,
    /// TCP = flange : `location`.
    pub location: Location,
}

/// Why a tool cannot be imported.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// The format has no tool definitions to read.
    #[error("{format} files hold no tool definitions to import")]
    Unsupported {
        /// The format.
        format: Format,
    },
    /// Nothing that looks like a tool definition.
    #[error("no tool definition found: expected {expected}")]
    NotFound {
        /// What was looked for.
        expected: &'static str,
    },
    /// A definition that does not parse, or a part of it that cannot be used.
    #[error("line {line}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A number that parses but no tool can have (non-finite, too large).
    #[error("line {line}: {message}")]
    Value {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The file defines frames, but none of them is a tool.
    #[error("line {line}: `{label}` is {what}, not a tool")]
    NotATool {
        /// 1-based line.
        line: usize,
        /// What the file calls it.
        label: String,
        /// What it is instead.
        what: &'static str,
    },
    /// Several definitions and no choice made.
    #[error("{} tool definitions found ({}); choose one", labels.len(), list(labels))]
    Ambiguous {
        /// Their labels.
        labels: Vec<String>,
    },
    /// The chosen label is not there.
    #[error("no tool `{select}` in the file (found: {})", list(labels))]
    NoSuchTool {
        /// What was asked for.
        select: String,
        /// What is there.
        labels: Vec<String>,
    },
    /// A seampilot JSON tool file that does not load.
    #[error(transparent)]
    File(#[from] FileError),
}

impl ImportError {
    /// The 1-based line this error points at, if it points at one.
    #[must_use]
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::Syntax { line, .. } | Self::Value { line, .. } | Self::NotATool { line, .. } => {
                Some(*line)
            }
            _ => None,
        }
    }
}

/// Labels for a message: the first ten, then how many more.
fn list(labels: &[String]) -> String {
    const SHOWN: usize = 10;
    let mut s = labels
        .iter()
        .take(SHOWN)
        .map(String::as_str)
        .collect::<Vec<_>>()
        .join(", ");
    if labels.len() > SHOWN {
        let _ = write!(s, ", … {} more", labels.len() - SHOWN);
    }
    s
}

/// A definition that is deliberately not offered as a tool.
#[derive(Clone, Debug)]
struct NotTool {
    label: String,
    line: usize,
    what: &'static str,
}

/// What a reader found: the tools, the frames that are something else, and
/// tool definitions it could not evaluate (reported when no tool is left).
#[derive(Debug, Default)]
struct Scan {
    tools: Vec<FoundTool>,
    not_tools: Vec<NotTool>,
    unresolved: Vec<ImportError>,
}

/// Import the one tool definition in `text`, named `name`.
///
/// # Errors
/// No tool, several tools, a syntax error or an unusable value (with its
/// line), a frame that is not a tool, a format without tools (CSV).
pub fn import_tool(text: &str, format: Format, name: &str) -> Result<ToolFile, ImportError> {
    import_tool_select(text, format, name, None)
}

/// Import the tool labelled `select` (case-insensitive; e.g. `TOOL_DATA[2]`,
/// `tGripper`), or the only one when `select` is `None`.
///
/// # Errors
/// As [`import_tool`], and a label that is not in the file.
pub fn import_tool_select(
    text: &str,
    format: Format,
    name: &str,
    select: Option<&str>,
) -> Result<ToolFile, ImportError> {
    if format == Format::Json {
        let mut t = ToolFile::parse(text, name)?;
        if !name.trim().is_empty() {
            name.clone_into(&mut t.name);
        }
        return Ok(t);
    }
    let found = import_tools(text, format)?;
    let chosen = choose(&found, select)?;
    Ok(ToolFile::new(name, None, &chosen.location))
}

/// The tool labelled `select` among `found` (case-insensitive), or the only
/// one when `select` is `None`.
///
/// # Errors
/// Several tools and no choice, or a label that is not there.
pub fn choose<'a>(
    found: &'a [FoundTool],
    select: Option<&str>,
) -> Result<&'a FoundTool, ImportError> {
    let labels = || found.iter().map(|f| f.label.clone()).collect::<Vec<_>>();
    match select {
        Some(s) => found
            .iter()
            .find(|f| f.label.eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| ImportError::NoSuchTool {
                select: s.to_owned(),
                labels: labels(),
            }),
        None if found.len() == 1 => Ok(&found[0]),
        None => Err(ImportError::Ambiguous { labels: labels() }),
    }
}

/// Every tool definition in `text`. Labels that occur twice get their line
/// (`$TOOL (line 12)`), so each stays selectable.
///
/// # Errors
/// No tool at all, a syntax error or an unusable value, only frames that are
/// not tools, a format without tools.
pub fn import_tools(text: &str, format: Format) -> Result<Vec<FoundTool>, ImportError> {
    let scan = match format {
        Format::Vplus => vplus::scan(text)?,
        Format::Krl => krl::scan(text)?,
        Format::Rapid => rapid::scan(text)?,
        Format::Urscript => urscript::scan(text)?,
        Format::Val3 => val3::scan(text)?,
        Format::Fanuc => fanuc::scan(text)?,
        Format::Json => {
            let t = ToolFile::parse(text, "tool file")?;
            Scan {
                tools: vec![FoundTool {
                    label: t.name.clone(),
                    line: 1,
                    location: t.location(),
                }],
                ..Scan::default()
            }
        }
        Format::Csv => return Err(ImportError::Unsupported { format }),
    };
    let Scan {
        mut tools,
        not_tools,
        unresolved,
    } = scan;
    if tools.is_empty() {
        if let Some(e) = unresolved.into_iter().next() {
            return Err(e);
        }
        if let Some(n) = not_tools.into_iter().next() {
            return Err(ImportError::NotATool {
                line: n.line,
                label: n.label,
                what: n.what,
            });
        }
        return Err(ImportError::NotFound {
            expected: match format {
                Format::Vplus => "a V+ `TOOL location` or `SET name = location`",
                Format::Krl => "a KRL frame `{X ..,Y ..,Z ..,A ..,B ..,C ..}`",
                Format::Rapid => "a RAPID `tooldata name:=[TRUE,[[x,y,z],[q1,q2,q3,q4]],..]`",
                Format::Urscript => "a URScript `set_tcp(p[x,y,z,rx,ry,rz])`",
                Format::Val3 => "a VAL3 `<Data .. type=\"tool\">` with a `<Value ..>`",
                _ => "a FANUC `UTOOL[t]=PR[r]` set from `PR[r]=P[m]`",
            },
        });
    }
    for t in &tools {
        check_location(t)?;
    }
    disambiguate(&mut tools);
    Ok(tools)
}

/// The last line of defence, whatever the reader: finite, and within reach.
fn check_location(t: &FoundTool) -> Result<(), ImportError> {
    if !t.location.is_finite() {
        return Err(text::value(
            t.line,
            format!("`{}` is not a finite location", t.label),
        ));
    }
    let d = t.location.position().norm();
    if d > MAX_TOOL_OFFSET_MM {
        return Err(text::value(
            t.line,
            format!(
                "`{}` is {d:.0} mm from the flange, beyond {MAX_TOOL_OFFSET_MM} mm: no tool reaches that far",
                t.label
            ),
        ));
    }
    Ok(())
}

/// Give every label that occurs more than once its line.
fn disambiguate(tools: &mut [FoundTool]) {
    let mut count: HashMap<String, usize> = HashMap::new();
    for t in tools.iter() {
        *count.entry(t.label.to_ascii_lowercase()).or_default() += 1;
    }
    for t in tools.iter_mut() {
        if count[&t.label.to_ascii_lowercase()] > 1 {
            t.label = format!("{} (line {})", t.label, t.line);
        }
    }
}

fn location(p_mm: [f64; 3], r: Matrix3<f64>) -> Location {
    Location::from_parts(Vector3::from(p_mm), r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vplus_omitted_arguments_are_zero_and_comments_ignored() {
        let t = import_tool(
            "; TOOL TRANS(1,2,3)\n  TOOL TRANS(,,100) ; flange\n",
            Format::Vplus,
            "x",
        )
        .expect("imports");
        assert!(
            t.location()
                .approx_eq(&Location::translation(0.0, 0.0, 100.0), 1e-12, 1e-12)
        );
    }

    #[test]
    fn krl_config_dat_drops_the_zero_slots() {
        let text = "TOOL_DATA[1]={X 0.0,Y 0.0,Z 0.0,A 0.0,B 0.0,C 0.0}\n\
                    TOOL_DATA[2]={X 10.0,Y 0.0,Z 200.0,A 0.0,B 90.0,C 0.0}\n\
                    TOOL_DATA[3]={X 0.0,Y 0.0,Z 0.0,A 0.0,B 0.0,C 0.0}\n";
        let found = import_tools(text, Format::Krl).expect("imports");
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].label, "TOOL_DATA[2]");
        assert_eq!(found[0].line, 2);
    }

    #[test]
    fn rapid_errors_name_the_line() {
        let e = import_tool("MODULE M\n  PERS tooldata t:=[FALSE,[[0,0,0],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];\n", Format::Rapid, "t")
            .expect_err("stationary");
        assert!(
            e.to_string()
                .starts_with("line 2: tooldata t: robhold FALSE"),
            "{e}"
        );
        let e = import_tool(
            "PERS tooldata t:=[TRUE,[[0,0,0],[2,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];",
            Format::Rapid,
            "t",
        )
        .expect_err("not normalised");
        assert!(e.to_string().contains("norm is 2.000000"), "{e}");
    }
}
