//! `seampilot export` and `seampilot import`: tool definitions and taught
//! paths to controller languages, and tools already on a controller back into
//! seampilot's tool files (formats in `docs/files.md`).

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use clap::Args;

use crate::backend::cell::ToolKind;
use crate::files::declared_schema;
use crate::files::export::{
    ExportOptions, Format, RotationColumns, ToolLoad, export_path_with, export_tool_with,
};
use crate::files::import::{choose, import_tools};
use crate::files::input::{MAX_INPUT_BYTES, read_text_limited};
use crate::files::output::OutputTarget;
use crate::files::path::{PATH_SCHEMA, PathFile};
use crate::files::tool::{TOOL_SCHEMA, ToolFile};

fn parse_format(s: &str) -> Result<Format, String> {
    s.parse::<Format>().map_err(|e| e.to_string())
}

fn parse_kind(s: &str) -> Result<ToolKind, String> {
    match s.to_ascii_lowercase().as_str() {
        "sensor" => Ok(ToolKind::Sensor),
        "laser" => Ok(ToolKind::Laser),
        _ => Err(format!("`{s}` is not a tool kind (sensor, laser)")),
    }
}

/// Arguments of `seampilot export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// vplus, val3, rapid, krl, fanuc, urscript, json or csv.
    #[arg(long, value_parser = parse_format)]
    pub format: Format,
    /// A tool file (`*.tool.json`) or a path file (`*.path.json`); its `schema` tells which.
    pub input: PathBuf,
    /// Where to write; default: standard output.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Replace the output file if it exists.
    #[arg(long)]
    pub force: bool,
    /// The controller's tool slot (KRL `TOOL_DATA[n]`, FANUC `UTOOL[n]`).
    #[arg(long, default_value_t = 1)]
    pub tool_number: u16,
    /// The FANUC position register the tool goes through.
    #[arg(long, default_value_t = 100)]
    pub fanuc_register: u16,
    /// Path speed of the linear moves (mm/s).
    #[arg(long, default_value_t = 50.0)]
    pub speed_mm_s: f64,
    /// Program / module name; default: the output file's name, else the format's default.
    #[arg(long)]
    pub program_name: Option<String>,
    /// The tool's mass for RAPID's tooldata (kg).
    #[arg(long, requires = "cog_mm")]
    pub mass_kg: Option<f64>,
    /// The tool's centre of gravity in the flange frame for RAPID (mm, `x,y,z`).
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        requires = "mass_kg"
    )]
    pub cog_mm: Option<Vec<f64>>,
    /// Orientations in CSV and JSON: zyz (V+ yaw, pitch, roll), matrix or quaternion.
    #[arg(long, default_value = "zyz")]
    pub rotation: RotationColumns,
}

/// Arguments of `seampilot import`.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// vplus, val3, rapid, krl, fanuc, urscript or json.
    #[arg(long, value_parser = parse_format)]
    pub format: Format,
    /// The controller file holding the tool definition.
    pub file: PathBuf,
    /// The tool file to write.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Replace the output file if it exists.
    #[arg(long)]
    pub force: bool,
    /// Which tool, when the file holds several (`TOOL_DATA[2]`, `tGripper`, ...).
    #[arg(long)]
    pub select: Option<String>,
    /// The tool's name; default: its label and the file it came from.
    #[arg(long)]
    pub name: Option<String>,
    /// Which physical tool it is (sensor, laser).
    #[arg(long, value_parser = parse_kind)]
    pub kind: Option<ToolKind>,
}

/// The `schema` field of a JSON file, with errors that name the file.
fn schema_of(text: &str, shown: &str) -> anyhow::Result<String> {
    if let Some(s) = declared_schema(text) {
        return Ok(s);
    }
    let v: serde_json::Value =
        serde_json::from_str(text).with_context(|| format!("not a JSON file: {shown}"))?;
    v.get("schema")
        .and_then(serde_json::Value::as_str)
        .map(str::to_owned)
        .ok_or_else(|| {
            anyhow!(
                "field `schema` missing (expected \"{TOOL_SCHEMA}\" or \"{PATH_SCHEMA}\"): {shown}"
            )
        })
}

fn options(args: &ExportArgs) -> anyhow::Result<ExportOptions> {
    let stem = args
        .output
        .as_deref()
        .and_then(Path::file_stem)
        .and_then(|s| s.to_str())
        // `seam.path.mod` → `seam`: the first part names the program.
        .map(|s| s.split('.').next().unwrap_or(s).to_owned());
    let load = match (&args.mass_kg, &args.cog_mm) {
        (Some(m), Some(c)) => {
            let [x, y, z] = c[..] else {
                bail!("--cog-mm takes three numbers x,y,z (mm), not {}", c.len());
            };
            Some(ToolLoad {
                mass_kg: *m,
                cog_mm: [x, y, z],
            })
        }
        _ => None,
    };
    Ok(ExportOptions {
        tool_number: args.tool_number,
        fanuc_register: args.fanuc_register,
        speed_mm_s: args.speed_mm_s,
        program_name: args.program_name.clone().or(stem),
        load,
        rotation: args.rotation,
    })
}

/// Run `seampilot export`.
///
/// # Errors
/// An unreadable or invalid input (naming the file and field), an option the
/// controller cannot take, an unwritable output.
pub fn run_export(args: &ExportArgs) -> anyhow::Result<()> {
    let shown = args.input.display().to_string();
    let target = args
        .output
        .as_deref()
        .map(|o| OutputTarget::new(o, args.force).input("input file", &args.input));
    if let Some(t) = &target {
        t.check()?;
    }
    let text = read_text_limited(&args.input, MAX_INPUT_BYTES)
        .with_context(|| format!("reading failed: {shown}"))?;
    let schema = schema_of(&text, &shown)?;
    if args.rotation != RotationColumns::Zyz && !matches!(args.format, Format::Json | Format::Csv) {
        bail!(
            "--rotation is for csv and json; {} writes its controller's own convention (docs/files.md)",
            args.format.name()
        );
    }
    let opts = options(args)?;
    let (what, out) = if schema == TOOL_SCHEMA {
        // The text already read: a FIFO or a device would not give it twice.
        let tool = ToolFile::parse(&text, &shown)?;
        let out = export_tool_with(&tool, args.format, &opts)
            .with_context(|| format!("cannot export {shown}"))?;
        (format!("tool \"{}\"", tool.name), out)
    } else if schema == PATH_SCHEMA {
        let path = PathFile::load(&args.input)?;
        let out = export_path_with(&path, args.format, &opts)
            .with_context(|| format!("cannot export {shown}"))?;
        (format!("path of {} locations", path.points.len()), out)
    } else {
        bail!(
            "field `schema`: \"{schema}\" is neither \"{TOOL_SCHEMA}\" nor \"{PATH_SCHEMA}\": {shown}"
        );
    };
    match &target {
        Some(t) => {
            t.write(out.as_bytes())?;
            outln!(
                "wrote {} ({}) of the {what} to {}",
                args.format.label(),
                args.format.name(),
                t.path().display()
            )?;
        }
        None => out!("{out}")?,
    }
    Ok(())
}

/// Run `seampilot import`.
///
/// # Errors
/// An unreadable file, no tool or several without `--select`, a syntax error
/// (with its line), an unwritable output.
pub fn run_import(args: &ImportArgs) -> anyhow::Result<()> {
    let shown = args.file.display().to_string();
    // Before anything is read or written: a tool file with an empty name, or
    // one with a newline, is one no later command loads.
    if let Some(n) = &args.name {
        ToolFile::check_name(n).map_err(|m| anyhow!("--name {n:?}: {m}"))?;
    }
    let target = OutputTarget::new(&args.output, args.force).input("controller file", &args.file);
    target.check()?;
    let text = read_text_limited(&args.file, MAX_INPUT_BYTES)
        .with_context(|| format!("reading failed: {shown}"))?;
    let file_name = args
        .file
        .file_name()
        .map_or_else(|| shown.clone(), |n| n.to_string_lossy().into_owned());
    let (label, line, mut tool) = if args.format == Format::Json {
        // The whole file, its calibration record included.
        let mut t = ToolFile::parse(&text, &shown)?;
        if let Some(n) = &args.name {
            t.name.clone_from(n);
        }
        (t.name.clone(), 1, t)
    } else {
        // The file last, as every message of seampilot puts it.
        let found = import_tools(&text, args.format)
            .map_err(|e| anyhow!("cannot import a tool: {e}: {shown}"))?;
        let chosen = choose(&found, args.select.as_deref()).map_err(|e| {
            anyhow!("cannot import a tool: {e} (pick one with --select LABEL): {shown}")
        })?;
        let name = args
            .name
            .clone()
            .unwrap_or_else(|| format!("{} from {file_name}", chosen.label));
        (
            chosen.label.clone(),
            chosen.line,
            ToolFile::new(&name, None, &chosen.location),
        )
    };
    if args.kind.is_some() {
        tool.kind = args.kind;
    }
    target.check()?;
    tool.save(&args.output)?;
    outln!(
        "imported {label} (line {line}) from {shown}: {} -> {}",
        tool.location(),
        args.output.display()
    )?;
    Ok(())
}
