//! `seampilot teach`, `replay` and `recover`, and `monte-carlo --procedure teach`.
//!
//! `teach` and `replay` run on the backend thread, as the GUI does (a headless
//! [`Session`]), on the simulator (`--scenario`) or the real cell (`--port`):
//! the robot is first put where the operator would put it (an operator joint
//! move of the tool to the cell's start), tool overrides are set with
//! `SetTool`, then the procedure runs and its confirmations are answered.
//! The simulator-only options (`--real-time`, `--compare`, `true` tools) are
//! refused with `--port`. The Monte Carlo arm calls the procedure directly on
//! fresh simulated cells with a [`RecordingContext`].

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use clap::{Args, ValueEnum};
use serde_json::{Value, json};

use super::common::{Answer, CellArgs, OpenedCell, Session, load_scenario};
use super::monte_carlo::McArgs;
use crate::backend::Cell;
use crate::backend::cell::ToolKind;
use crate::backend::procedure::RecordingContext;
use crate::backend::teach::{
    PathAccuracy, ReplayParams, ReplayReport, TeachEnd, TeachMethod, TeachOptions, TeachParams,
    TeachReport, build_path, journal, teach,
};
use crate::files::input::{MAX_INPUT_BYTES, check_input_file, read_text_limited};
use crate::files::output::OutputTarget;
use crate::files::path::PathFile;
use crate::files::tool::ToolFile;
use crate::geometry::Location;
use crate::runtime::{Command, ProcedureOutcome, ProcedureRequest};
use crate::sim::{SimCell, TimeMode};

/// The teaching method on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// The paper's 7 steps.
    Paper,
    /// Prediction, adaptive Δ, averaging, smoothing.
    Best,
}

impl From<MethodArg> for TeachMethod {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Paper => TeachMethod::Paper,
            MethodArg::Best => TeachMethod::Best,
        }
    }
}

/// The tool on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ToolArg {
    /// The seam sensor's TCP.
    Sensor,
    /// The laser focus.
    Laser,
}

impl From<ToolArg> for ToolKind {
    fn from(t: ToolArg) -> Self {
        match t {
            ToolArg::Sensor => ToolKind::Sensor,
            ToolArg::Laser => ToolKind::Laser,
        }
    }
}

/// Tool definitions to use instead of the cell's.
#[derive(Debug, Clone, Args)]
pub struct ToolOverrides {
    /// Sensor tool: a tool file (`*.tool.json`), or `true` for the
    /// simulator's true tool (as if perfectly calibrated).
    #[arg(long, value_name = "FILE|true")]
    pub sensor_tool: Option<String>,
    /// Laser tool: a tool file, or `true` for the simulator's true tool.
    #[arg(long, value_name = "FILE|true")]
    pub laser_tool: Option<String>,
}

impl ToolOverrides {
    /// The tool files given (not `true`), as inputs an output must not replace.
    fn inputs(&self) -> Vec<(&'static str, &Path)> {
        [
            (&self.sensor_tool, "sensor tool file"),
            (&self.laser_tool, "laser tool file"),
        ]
        .into_iter()
        .filter_map(|(a, role)| {
            a.as_deref()
                .filter(|a| *a != "true")
                .map(|a| (role, Path::new(a)))
        })
        .collect()
    }

    /// Refuse `true` tools over serial before anything is opened.
    fn check(&self, cell: &CellArgs) -> anyhow::Result<()> {
        for (arg, flag) in [
            (&self.sensor_tool, "--sensor-tool"),
            (&self.laser_tool, "--laser-tool"),
        ] {
            if cell.port.is_some() && arg.as_deref() == Some("true") {
                bail!(
                    "{flag} true: the true tool exists only in the simulator (--scenario without --port); give a tool file"
                );
            }
        }
        Ok(())
    }

    /// The tool definitions these overrides ask for, resolved on the opened
    /// cell (`true` needs the simulator's truth).
    fn resolve(&self, opened: &OpenedCell) -> anyhow::Result<Vec<(ToolKind, Location)>> {
        let mut set = Vec::new();
        for (arg, kind) in [
            (&self.sensor_tool, ToolKind::Sensor),
            (&self.laser_tool, ToolKind::Laser),
        ] {
            if let Some(a) = arg {
                set.push((kind, tool_from(a, &opened.cell, kind)?));
            }
        }
        Ok(set)
    }
}

fn tool_from(arg: &str, cell: &Cell, kind: ToolKind) -> anyhow::Result<Location> {
    let flag = match kind {
        ToolKind::Sensor => "--sensor-tool",
        ToolKind::Laser => "--laser-tool",
    };
    if arg == "true" {
        let truth = cell.truth.as_deref().ok_or_else(|| {
            anyhow!(
                "{flag} true: the true tool exists only in the simulator (--scenario without --port); give a tool file"
            )
        })?;
        return Ok(match kind {
            ToolKind::Sensor => truth.true_sensor_tool(),
            ToolKind::Laser => truth.true_laser_tool(),
        });
    }
    // A tool file is small; `/dev/zero` would never end.
    let text = read_text_limited(Path::new(arg), MAX_INPUT_BYTES)
        .map_err(|e| anyhow!("{flag}: cannot read the tool file: {e}: {arg}"))?;
    Ok(ToolFile::parse(&text, arg)?.location())
}

/// Arguments of `seampilot teach`.
#[derive(Debug, Args)]
#[allow(clippy::struct_excessive_bools)] // each switch is a command-line flag
pub struct TeachArgs {
    /// The cell.
    #[command(flatten)]
    pub cell: CellArgs,
    /// Tool overrides.
    #[command(flatten)]
    pub tools: ToolOverrides,
    /// The teaching method.
    #[arg(long, value_enum, default_value = "best")]
    pub method: MethodArg,
    /// Step Δ along the seam (mm); for adaptive steps the nominal one.
    #[arg(long, default_value_t = 1.0)]
    pub step_mm: f64,
    /// Smallest adaptive Δ (mm).
    #[arg(long)]
    pub min_step_mm: Option<f64>,
    /// Largest adaptive Δ (mm; default Δ: the step only shrinks).
    #[arg(long)]
    pub max_step_mm: Option<f64>,
    /// Best method: no curvature-aware prediction (straight steps along xs).
    #[arg(long)]
    pub no_predict: bool,
    /// Best method: no adaptive Δ.
    #[arg(long)]
    pub no_adapt: bool,
    /// Best method: readings averaged per stop (1: no averaging).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Best method: no smoothing (the stops as taught).
    #[arg(long)]
    pub no_smooth: bool,
    /// Best method: half width of the smoothing window (mm).
    #[arg(long)]
    pub window_mm: Option<f64>,
    /// Best method: spacing of the resampled path (mm; default Δ).
    #[arg(long)]
    pub spacing_mm: Option<f64>,
    /// Best method: stops at each end of the path for the smoothing.
    #[arg(long)]
    pub end_stops: Option<usize>,
    /// Stop after this much seam (mm).
    #[arg(long)]
    pub max_length_mm: Option<f64>,
    /// Save the path here (`*.path.json`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The journal (default with --out: OUT.journal.jsonl, removed once the
    /// path is saved; a journal given here is kept).
    #[arg(long)]
    pub journal: Option<PathBuf>,
    /// Replace the --out file if it exists.
    #[arg(long)]
    pub force: bool,
    /// Run the simulator in real time, this many times faster (to watch, or
    /// to interrupt it).
    #[arg(long, value_name = "SPEED")]
    pub real_time: Option<f64>,
    /// Teach the same seam with the paper's method and the best method with
    /// its improvements switched on one by one, and print the comparison.
    #[arg(long)]
    pub compare: bool,
    /// A note for the path's metadata.
    #[arg(long, default_value = "")]
    pub note: String,
    /// Start where the robot is: the operator has jogged the sensor to the
    /// seam's start (works with `--port` and no scenario).
    #[arg(long)]
    pub from_here: bool,
    /// Print `{"method","locations":[[x,y,z,yaw,pitch,roll],..],"moves","length_mm","robot_time_s",..}`.
    #[arg(long)]
    pub json: bool,
}

impl TeachArgs {
    fn params(&self) -> TeachParams {
        let base = TeachParams::default();
        let mut o = TeachOptions::default();
        o.predict &= !self.no_predict;
        o.adapt &= !self.no_adapt;
        o.smooth &= !self.no_smooth;
        if let Some(n) = self.samples {
            o.samples = n;
        }
        if let Some(w) = self.window_mm {
            o.smooth_window_mm = w;
        }
        if let Some(s) = self.spacing_mm {
            o.spacing_mm = s;
        }
        if let Some(e) = self.end_stops {
            o.end_stops = e;
        }
        let step = self.step_mm;
        TeachParams {
            method: self.method.into(),
            step_mm: step,
            min_step_mm: self.min_step_mm.unwrap_or(base.min_step_mm.min(step)),
            max_step_mm: self.max_step_mm.unwrap_or(step),
            options: o,
            max_length_mm: self.max_length_mm.unwrap_or(base.max_length_mm),
            note: self.note.clone(),
            ..base
        }
    }
}

/// Open the cell: the simulator on virtual time, on real time with
/// `--real-time` (simulator only), or the serial cell with `--port`.
fn open(cell: &CellArgs, real_time: Option<f64>) -> anyhow::Result<OpenedCell> {
    let Some(speed) = real_time else {
        return cell.open();
    };
    if cell.port.is_some() {
        bail!(
            "--real-time applies to the simulator only, not with --port (the real cell runs in real time)"
        );
    }
    let Some(s) = &cell.scenario else {
        bail!("--real-time applies to the simulator (--scenario) only");
    };
    if !(speed > 0.0) {
        bail!("--real-time needs a positive speed factor, got {speed}");
    }
    let mut sc = load_scenario(s)?;
    if let Some(seed) = cell.seed {
        sc.seed = seed;
    }
    let sim = SimCell::new(sc, TimeMode::Real { speed });
    Ok(OpenedCell {
        cell: sim.cell(),
        sim: Some(sim),
    })
}

/// Hand the opened cell to the backend thread (as the GUI does) and set the
/// tool overrides there with `SetTool`.
fn session(opened: OpenedCell, tools: &ToolOverrides, verbose: bool) -> anyhow::Result<Session> {
    let set = tools.resolve(&opened)?;
    let mut session = Session::start(opened, Answer::Yes, verbose)?;
    session.command(
        set.iter()
            .map(|&(kind, tool)| Command::SetTool { kind, tool })
            .collect(),
    )?;
    for (kind, tool) in set {
        match kind {
            ToolKind::Sensor => session.tools.sensor = tool,
            ToolKind::Laser => session.tools.laser = tool,
        }
    }
    Ok(session)
}

/// Put the sensor at the teach start (where the cell's layout says an
/// operator would; where it is if there is none) and teach, on the backend.
fn teach_on(session: &Session, p: &TeachParams, from_here: bool) -> anyhow::Result<TeachReport> {
    if from_here {
        session.command(vec![Command::SelectTool(ToolKind::Sensor)])?;
    } else if let Some(start) = session.layout.teach_start {
        session.operator_to(ToolKind::Sensor, Some(start), "teach start")?;
    }
    let (result, _) = session.run(ProcedureRequest::Teach(Box::new(p.clone())))?;
    match result {
        Ok(ProcedureOutcome::Teach(r)) => Ok(*r),
        Ok(_) => bail!("the backend returned another procedure's result"),
        Err(e) => Err(e.into()),
    }
}

/// The operator's move: `kind`'s TCP to `target` (joint move).
fn position(cell: &mut Cell, kind: ToolKind, target: &Location) -> anyhow::Result<()> {
    crate::backend::motion::position_tool(cell, kind, *target)
        .map_err(|e| anyhow!("the operator cannot put the {kind:?} TCP at {target}: {e}"))
}

/// Put the sensor at the teach start and teach, directly on the cell (the
/// Monte Carlo runs: thousands of teaches need no backend thread each).
fn teach_once(opened: &mut OpenedCell, p: &TeachParams) -> anyhow::Result<TeachReport> {
    let cell = &mut opened.cell;
    if let Some(start) = cell.layout.teach_start {
        position(cell, ToolKind::Sensor, &start)?;
    }
    let mut ctx = RecordingContext::quiet(cell.stop.clone());
    Ok(teach(cell, &mut ctx, p)?)
}

fn accuracy_json(a: Option<&PathAccuracy>) -> Value {
    a.map_or(Value::Null, |a| {
        json!({
            "points": a.points, "rms_um": a.rms_um, "max_um": a.max_um,
            "lateral_rms_um": a.lateral_rms_um, "height_rms_um": a.height_rms_um,
            "tangent_rms_deg": a.tangent_rms_deg, "tangent_max_deg": a.tangent_max_deg,
            "normal_rms_deg": a.normal_rms_deg, "normal_max_deg": a.normal_max_deg,
        })
    })
}

fn report_json(r: &TeachReport) -> Value {
    json!({
        "method": r.method.name(),
        "options": r.path.meta.options,
        "step_mm": r.path.meta.step_mm,
        "locations": r.path.points.iter().map(|p| p.location).collect::<Vec<_>>(),
        "stops": r.raw.len(),
        "moves": r.moves,
        "readings": r.readings,
        "length_mm": r.length_mm,
        "robot_time_s": r.robot_time_s,
        "ended": r.ended,
        "end_message": r.end_message,
        "step_stats_mm": r.step_stats_mm,
        "accuracy": accuracy_json(r.accuracy.as_ref()),
        "raw_accuracy": accuracy_json(r.raw_accuracy.as_ref()),
    })
}

fn print_summary(r: &TeachReport) -> anyhow::Result<()> {
    outln!(
        "{} method{}: {} stops ({} moves), a path of {} locations, {:.1} mm, {:.1} s robot time; ended: {} ({})",
        r.method.name(),
        if r.path.meta.options.is_empty() {
            String::new()
        } else {
            format!(" [{}]", r.path.meta.options.join(", "))
        },
        r.raw.len(),
        r.moves,
        r.path.points.len(),
        r.length_mm,
        r.robot_time_s,
        r.ended.describe(),
        r.end_message
    )?;
    if let Some(a) = &r.accuracy {
        outln!(
            "against the true seam: RMS {:.1} µm, max {:.1} µm (lateral {:.1}, height {:.1} µm RMS); xs to tangent {:.2}° RMS, zs to normal {:.2}° RMS",
            a.rms_um,
            a.max_um,
            a.lateral_rms_um,
            a.height_rms_um,
            a.tangent_rms_deg,
            a.normal_rms_deg
        )?;
    }
    Ok(())
}

/// Run `seampilot teach`.
pub fn run_teach(args: &TeachArgs) -> anyhow::Result<()> {
    if args.compare {
        return run_compare(args);
    }
    let mut p = args.params();
    let default_journal = args
        .out
        .as_ref()
        .map(|o| PathBuf::from(format!("{}.journal.jsonl", o.display())));
    p.journal = args.journal.clone().or_else(|| default_journal.clone());
    p.validate()?;
    args.tools.check(&args.cell)?;
    let target = match &args.out {
        Some(out) => {
            let mut inputs = args.tools.inputs();
            if let Some(j) = &p.journal {
                inputs.push(("journal", j));
            }
            Some(args.cell.output(out, args.force, &inputs)?)
        }
        None => None,
    };
    let session = session(open(&args.cell, args.real_time)?, &args.tools, !args.json)?;
    let r = teach_on(&session, &p, args.from_here)?;
    drop(session);
    if let Some(t) = &target {
        t.check()?;
        r.path.save(t.path())?;
        if args.journal.is_none()
            && let Some(j) = &default_journal
        {
            // The path file now holds every taught location (`raw`).
            std::fs::remove_file(j)
                .with_context(|| format!("removing the journal {}", j.display()))?;
        }
    }
    if args.json {
        let mut v = report_json(&r);
        v["out"] = json!(args.out);
        v["journal"] = json!(args.journal);
        outln!("{v}")?;
    } else {
        print_summary(&r)?;
        if let Some(out) = &args.out {
            outln!("path saved: {}", out.display())?;
        }
    }
    Ok(())
}

/// The comparison rows: the paper, then the best method with its
/// improvements switched on one by one.
fn compare_rows(p: &TeachParams) -> Vec<(String, TeachParams)> {
    let o = TeachOptions::plain();
    let with = |o: TeachOptions| TeachParams {
        method: TeachMethod::Best,
        options: o,
        ..p.clone()
    };
    let predict = TeachOptions {
        predict: true,
        ..o.clone()
    };
    let average = TeachOptions {
        samples: TeachOptions::default().samples,
        ..predict.clone()
    };
    let smooth = TeachOptions {
        smooth: true,
        ..average.clone()
    };
    let adapt = TeachOptions {
        adapt: true,
        ..smooth.clone()
    };
    vec![
        (
            "paper".to_owned(),
            TeachParams {
                method: TeachMethod::Paper,
                ..p.clone()
            },
        ),
        ("best: plain (one stop per location)".to_owned(), with(o)),
        ("+ predict".to_owned(), with(predict)),
        ("+ average".to_owned(), with(average)),
        ("+ smooth".to_owned(), with(smooth)),
        ("+ adapt (= best)".to_owned(), with(adapt)),
    ]
}

fn run_compare(args: &TeachArgs) -> anyhow::Result<()> {
    if args.cell.port.is_some() {
        bail!(
            "--compare teaches the same seam six times on fresh simulated cells: simulator only, not with --port"
        );
    }
    if args.real_time.is_some() {
        bail!("--compare runs on virtual time: not with --real-time");
    }
    let mut rows = Vec::new();
    for (name, p) in compare_rows(&args.params()) {
        p.validate()?;
        let session = session(open(&args.cell, None)?, &args.tools, false)?;
        let r = teach_on(&session, &p, false).with_context(|| format!("variant {name}"))?;
        rows.push((name, r));
    }
    if args.json {
        let v: Vec<Value> = rows
            .iter()
            .map(|(name, r)| {
                let mut v = report_json(r);
                v["name"] = json!(name);
                v.as_object_mut().map(|m| m.remove("locations"));
                v
            })
            .collect();
        outln!("{}", Value::Array(v))?;
        return Ok(());
    }
    outln!(
        "| variant | stops | moves | length mm | robot s | RMS µm | max µm | xs∠t RMS ° | zs∠n RMS ° | ended |"
    )?;
    outln!("|---|---|---|---|---|---|---|---|---|---|")?;
    for (name, r) in &rows {
        let (rms, max, t, n) = r.accuracy.as_ref().map_or(
            (
                "—".to_owned(),
                "—".to_owned(),
                "—".to_owned(),
                "—".to_owned(),
            ),
            |a| {
                (
                    format!("{:.1}", a.rms_um),
                    format!("{:.1}", a.max_um),
                    format!("{:.2}", a.tangent_rms_deg),
                    format!("{:.2}", a.normal_rms_deg),
                )
            },
        );
        outln!(
            "| {name} | {} | {} | {:.1} | {:.1} | {rms} | {max} | {t} | {n} | {} |",
            r.raw.len(),
            r.moves,
            r.length_mm,
            r.robot_time_s,
            match r.ended {
                TeachEnd::SeamLost => "seam lost",
                TeachEnd::LengthLimit => "length limit",
                TeachEnd::Stopped => "stopped",
                TeachEnd::Aborted => "aborted",
                TeachEnd::Unreachable => "unreachable",
                TeachEnd::JournalFailed => "journal failed",
            }
        )?;
    }
    Ok(())
}

/// Arguments of `seampilot replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The cell.
    #[command(flatten)]
    pub cell: CellArgs,
    /// Tool overrides.
    #[command(flatten)]
    pub tools: ToolOverrides,
    /// The taught path (`*.path.json`).
    #[arg(long)]
    pub path: PathBuf,
    /// Which tool's TCP goes to the locations.
    #[arg(long, value_enum, default_value = "sensor")]
    pub tool: ToolArg,
    /// Readings averaged at each location.
    #[arg(long, default_value_t = 1)]
    pub samples: usize,
    /// Move every location by `DX,DY,DZ` in its own frame first (mm): a
    /// deliberately wrong path, to see the verification fail.
    #[arg(long, value_name = "DX,DY,DZ", allow_hyphen_values = true)]
    pub offset_mm: Option<String>,
    /// Print `{"readings":[..],"max_abs_ys_um","max_abs_zs_um","pass",..}`.
    #[arg(long)]
    pub json: bool,
}

/// Run `seampilot replay`.
pub fn run_replay(args: &ReplayArgs) -> anyhow::Result<()> {
    let mut path = PathFile::load(&args.path)?;
    if let Some(o) = &args.offset_mm {
        let v: Vec<f64> = o
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| anyhow!("--offset-mm {o}: {e} (expected DX,DY,DZ in mm)"))?;
        let [dx, dy, dz] = v[..] else {
            bail!("--offset-mm {o}: expected three numbers DX,DY,DZ (mm)");
        };
        path = path.offset(dx, dy, dz);
    }
    args.tools.check(&args.cell)?;
    let session = session(open(&args.cell, None)?, &args.tools, !args.json)?;
    let kind: ToolKind = args.tool.into();
    let taught_with = path.tool_location();
    if kind == ToolKind::Sensor && !taught_with.approx_eq(&session.tools.sensor, 1e-6, 1e-9) {
        eprintln!(
            "seampilot: warning: the path was taught with sensor tool {taught_with}, the cell's is {}",
            session.tools.sensor
        );
    }
    let mut p = ReplayParams::for_path(&path, kind);
    p.samples = args.samples;
    let first = *p
        .locations
        .first()
        .ok_or_else(|| anyhow!("the path has no locations: {}", args.path.display()))?;
    let planned = p.locations.len();
    session.operator_to(
        kind,
        Some(first * Location::translation(0.0, 0.0, -p.approach_mm)),
        "approach of the path's first location",
    )?;
    let (result, _) = session.run(ProcedureRequest::Replay(Box::new(p)))?;
    drop(session);
    let r = match result {
        Ok(ProcedureOutcome::Replay(r)) => r,
        Ok(_) => bail!("the backend returned another procedure's result"),
        Err(e) => return Err(e.into()),
    };
    if args.json {
        outln!("{}", replay_json(&r))?;
    } else {
        outln!(
            "replay of {} with the {} tool: {} of {} locations, {} moves, {:.1} s",
            args.path.display(),
            match kind {
                ToolKind::Sensor => "sensor",
                ToolKind::Laser => "laser",
            },
            r.visited,
            planned,
            r.moves,
            r.robot_time_s
        )?;
        if let Some(f) = &r.focus {
            outln!(
                "true focus to seam: RMS {:.1} µm, max {:.1} µm (lateral {:.1}, height {:.1} µm RMS)",
                f.rms_um,
                f.max_um,
                f.lateral_rms_um,
                f.height_rms_um
            )?;
        }
        outln!("{}", r.verdict)?;
    }
    replay_exit(&r)
}

/// A failing verdict fails the process, with a code per outcome
/// (`cli::exit`): incomplete, seam lost, or out of bounds.
fn replay_exit(r: &ReplayReport) -> anyhow::Result<()> {
    use super::exit;
    let code = if !r.completed {
        exit::REPLAY_INCOMPLETE
    } else if r.readings.iter().any(|x| !x.valid) {
        exit::REPLAY_SEAM_LOST
    } else if !r.pass {
        exit::REPLAY_FAIL
    } else {
        return Ok(());
    };
    Err(super::ReplayFailed {
        code,
        verdict: r.verdict.clone(),
    }
    .into())
}

fn replay_json(r: &ReplayReport) -> Value {
    let mut v = serde_json::to_value(r).unwrap_or(Value::Null);
    if let Some(f) = v.get_mut("focus").and_then(Value::as_object_mut) {
        f.remove("per_location");
        if let Some(per) = &r.focus {
            f.insert(
                "distance_um".into(),
                json!(
                    per.per_location
                        .iter()
                        .map(|e| e.distance_um)
                        .collect::<Vec<_>>()
                ),
            );
        }
    }
    v
}

/// Arguments of `seampilot recover`.
#[derive(Debug, Args)]
pub struct RecoverArgs {
    /// The journal of a teach (`*.journal.jsonl`).
    #[arg(long)]
    pub journal: PathBuf,
    /// Save the recovered path here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the --out file if it exists.
    #[arg(long)]
    pub force: bool,
    /// The locations as taught, without the smoothing the teach would have done.
    #[arg(long)]
    pub raw: bool,
    /// Print `{"locations":[..],"stops","ended","warnings":[..]}`.
    #[arg(long)]
    pub json: bool,
}

/// The largest journal `recover` reads (bytes): 256 MiB, a million locations.
const MAX_JOURNAL_BYTES: u64 = 256 << 20;

/// Run `seampilot recover`.
pub fn run_recover(args: &RecoverArgs) -> anyhow::Result<()> {
    let target = args
        .out
        .as_deref()
        .map(|o| OutputTarget::new(o, args.force).input("journal", &args.journal));
    if let Some(t) = &target {
        t.check()?;
    }
    // A journal grows with the seam, a few hundred bytes per location; a
    // device node or a FIFO is no journal.
    check_input_file(&args.journal, MAX_JOURNAL_BYTES)
        .map_err(|e| anyhow!("cannot read the journal: {e}: {}", args.journal.display()))?;
    let rec = journal::recover(&args.journal)?;
    for w in &rec.warnings {
        eprintln!("seampilot: warning: {w}");
    }
    let mut p = rec.header.params.clone();
    if args.raw {
        p.options.smooth = false;
    }
    let tool = Location::from_array(rec.header.tool.trans);
    let ended = rec.end.as_ref().map(|e| e.reason);
    let mut path = build_path(
        &rec.points,
        &p,
        &rec.header.cell,
        &rec.header.date,
        &tool,
        ended,
    );
    path.meta.note = if rec.end.is_some() {
        p.note.clone()
    } else {
        format!(
            "recovered from {} (teaching did not end normally){}",
            args.journal.display(),
            if p.note.is_empty() {
                String::new()
            } else {
                format!("; {}", p.note)
            }
        )
    };
    if let Some(t) = &target {
        t.check()?;
        path.save(t.path())?;
    }
    if args.json {
        outln!(
            "{}",
            json!({
                "journal": args.journal,
                "stops": rec.points.len(),
                "locations": path.points.iter().map(|q| q.location).collect::<Vec<_>>(),
                "ended": ended,
                "complete": rec.end.is_some(),
                "warnings": rec.warnings,
                "out": args.out,
            })
        )?;
    } else {
        outln!(
            "{}: {} locations taught{}; {} in the path{}",
            args.journal.display(),
            rec.points.len(),
            match &rec.end {
                Some(e) => format!(", ended: {}", e.reason.describe()),
                None => ", teaching did not end normally".to_owned(),
            },
            path.points.len(),
            args.out
                .as_ref()
                .map(|o| format!(", saved: {}", o.display()))
                .unwrap_or_default()
        )?;
    }
    Ok(())
}

/// One Monte Carlo run's numbers.
struct McRun {
    errors_um: Vec<f64>,
    rms_um: f64,
    max_um: f64,
    moves: usize,
    stops: usize,
    robot_time_s: f64,
    length_mm: f64,
    ended: TeachEnd,
}

/// `monte-carlo --procedure teach`: seeded teaches with the simulator's true
/// sensor tool (the teaching error alone, not the tool's), error of the
/// final path against the true seam.
pub fn monte_carlo_teach(args: &McArgs) -> anyhow::Result<()> {
    let method: TeachMethod = args.method.parse().map_err(|e: String| anyhow!(e))?;
    let step = args.step_mm.unwrap_or(1.0);
    let p = TeachParams {
        method,
        ..TeachParams::best(step)
    };
    p.validate()?;
    if args.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let scenario = load_scenario(&args.scenario)?;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
        .clamp(1, args.runs);
    let one = |i: usize| -> anyhow::Result<McRun> {
        let mut sc = scenario.clone();
        sc.seed = args.seed + i as u64;
        let sim = SimCell::new(sc, TimeMode::Virtual);
        let mut opened = OpenedCell {
            cell: sim.cell(),
            sim: Some(sim),
        };
        opened.cell.tools.sensor = tool_from("true", &opened.cell, ToolKind::Sensor)?;
        let r = teach_once(&mut opened, &p).with_context(|| format!("run {i}"))?;
        let a = r
            .accuracy
            .ok_or_else(|| anyhow!("run {i}: no truth to judge against"))?;
        Ok(McRun {
            rms_um: a.rms_um,
            max_um: a.max_um,
            errors_um: a.per_point_um,
            moves: r.moves,
            stops: r.raw.len(),
            robot_time_s: r.robot_time_s,
            length_mm: r.length_mm,
            ended: r.ended,
        })
    };
    let results: Vec<anyhow::Result<McRun>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let one = &one;
                scope.spawn(move || {
                    (t..args.runs)
                        .step_by(threads)
                        .map(|i| (i, one(i)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut all: Vec<(usize, anyhow::Result<McRun>)> = handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_default())
            .collect();
        all.sort_by_key(|(i, _)| *i);
        all.into_iter().map(|(_, r)| r).collect()
    });
    let runs: Vec<McRun> = results.into_iter().collect::<anyhow::Result<_>>()?;
    if runs.len() != args.runs {
        bail!(
            "{} of {} runs did not finish",
            args.runs - runs.len(),
            args.runs
        );
    }
    let n = runs.len() as f64;
    let all: Vec<f64> = runs
        .iter()
        .flat_map(|r| r.errors_um.iter().copied())
        .collect();
    let rms_um = (all.iter().map(|e| e * e).sum::<f64>() / all.len().max(1) as f64).sqrt();
    let max_um = runs.iter().map(|r| r.max_um).fold(0.0, f64::max);
    let mut maxes: Vec<f64> = runs.iter().map(|r| r.max_um).collect();
    maxes.sort_by(f64::total_cmp);
    let p95 = maxes[((maxes.len() as f64 * 0.95).ceil() as usize).clamp(1, maxes.len()) - 1];
    let mean = |f: &dyn Fn(&McRun) -> f64| runs.iter().map(f).sum::<f64>() / n;
    let mut ended = serde_json::Map::new();
    for r in &runs {
        let k = serde_json::to_value(r.ended)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default();
        let c = ended.get(&k).and_then(Value::as_u64).unwrap_or(0);
        ended.insert(k, json!(c + 1));
    }
    let v = json!({
        "procedure": "teach",
        "scenario": args.scenario,
        "method": method.name(),
        "options": if method == TeachMethod::Best { p.options.labels() } else { Vec::new() },
        "step_mm": step,
        "sensor_tool": "true",
        "runs": runs.len(),
        "rms_um": rms_um,
        "max_um": max_um,
        "p95_max_um": p95,
        "mean_run_rms_um": mean(&|r| r.rms_um),
        "mean_run_max_um": mean(&|r| r.max_um),
        "moves": mean(&|r| r.moves as f64),
        "stops": mean(&|r| r.stops as f64),
        "robot_time_s": mean(&|r| r.robot_time_s),
        "length_mm": mean(&|r| r.length_mm),
        "ended": ended,
    });
    if args.json {
        outln!("{v}")?;
    } else {
        outln!(
            "{} runs of teach ({} method, Δ = {step} mm) on {}: error RMS {rms_um:.1} µm, max {max_um:.1} µm (95 % of runs below {p95:.1} µm); {:.1} moves, {:.1} s robot time, {:.1} mm per run",
            runs.len(),
            method.name(),
            args.scenario,
            mean(&|r| r.moves as f64),
            mean(&|r| r.robot_time_s),
            mean(&|r| r.length_mm)
        )?;
    }
    Ok(())
}
