//! `seampilot calibrate-tcp`, `calibrate-focus`, `error-table`, and the
//! calibrations' arms of `monte-carlo`.
//!
//! Each calibration command runs on the backend thread, as the GUI does: it
//! first moves the robot as an operator would (a joint move to the cell's
//! start pose with the right tool), then runs the procedure, confirming its
//! requests (the simulator; on hardware the operator's flags decide). The
//! Monte Carlo arms run the headless calibrations of
//! [`crate::sim::monte_carlo`] and print their summary.

use anyhow::{Context, anyhow};
use clap::Args;
use serde_json::json;

use super::common::{CellArgs, load_scenario};
use super::monte_carlo::McArgs;
use crate::backend::ToolKind;
use crate::backend::focus::{FocusMethod, FocusParams};
use crate::backend::procedure::ProcedureError;
use crate::backend::tcp::error_table::{ErrorModel, ErrorTableParams, error_table};
use crate::backend::tcp::{TcpMethod, TcpParams};
use crate::cli::common::{Answer, Session};
use crate::files::input::{MAX_INPUT_BYTES, read_text_limited};
use crate::files::output::OutputTarget;
use crate::files::tool::CalibrationRecord;
use crate::geometry::Location;
use crate::runtime::{Command, ProcedureOutcome, ProcedureRequest};
use crate::sim::monte_carlo::{McSummary, mc_focus, mc_tcp, mc_tcp_params, summarise};

mod text;
pub use text::{focus_text, tcp_text};

/// Arguments of `seampilot error-table`.
#[derive(Debug, Clone, Args)]
pub struct ErrorTableArgs {
    /// Sensor triangulation angle α (deg).
    #[arg(long, default_value_t = 50.0)]
    pub alpha_deg: f64,
    /// Rotation about xA (deg).
    #[arg(long, default_value_t = 18.0)]
    pub theta_x_deg: f64,
    /// Rotation about yA (deg).
    #[arg(long, default_value_t = 28.0)]
    pub theta_y_deg: f64,
    /// Rotation about zA (deg).
    #[arg(long, default_value_t = 35.0)]
    pub theta_z_deg: f64,
    /// Robot positioning error Δr (µm).
    #[arg(long, default_value_t = 50.0)]
    pub robot_um: f64,
    /// Sensor error Δs (µm).
    #[arg(long, default_value_t = 40.0)]
    pub sensor_um: f64,
    /// Noise model: `paper` (ε on every measured quantity, Table 1) or
    /// `separate` (Δr on the distance, Δs on the readings).
    #[arg(long, default_value = "paper", value_parser = ["paper", "separate"])]
    pub model: String,
    /// Readings averaged per pose (separate model).
    #[arg(long, default_value_t = 1)]
    pub samples: usize,
    /// Eq. 6 with the xs term.
    #[arg(long)]
    pub xs_term: bool,
    /// Print `{"rows":[{"axis":..,"method":..,"theta_deg":..,"dVx_um":..,..}]}`.
    #[arg(long)]
    pub json: bool,
}

/// Run `seampilot error-table`.
pub fn run_error_table(a: &ErrorTableArgs) -> anyhow::Result<()> {
    for (name, v) in [
        ("--theta-x-deg", a.theta_x_deg),
        ("--theta-y-deg", a.theta_y_deg),
        ("--theta-z-deg", a.theta_z_deg),
    ] {
        if !(v > 0.0 && v < 90.0) {
            anyhow::bail!("{name} {v}: expected an angle between 0 and 90°");
        }
    }
    if !(a.alpha_deg > 0.0 && a.alpha_deg < 90.0) {
        anyhow::bail!(
            "--alpha-deg {}: expected an angle between 0 and 90°",
            a.alpha_deg
        );
    }
    let p = ErrorTableParams {
        alpha_deg: a.alpha_deg,
        theta_deg: [a.theta_x_deg, a.theta_y_deg, a.theta_z_deg],
        robot_um: a.robot_um,
        sensor_um: a.sensor_um,
        samples: a.samples.max(1),
        xs_term: a.xs_term,
        model: if a.model == "separate" {
            ErrorModel::Separate
        } else {
            ErrorModel::Paper
        },
    };
    let rows = error_table(&p);
    let round = |v: Option<f64>| v.map(|x| (x * 10.0).round() / 10.0);
    if a.json {
        let rows: Vec<_> = rows
            .iter()
            .map(|r| {
                json!({
                    "axis": r.axis.name(),
                    "method": r.method.name(),
                    "theta_deg": r.theta_deg,
                    "dVx_um": round(r.d_vx_um),
                    "dVy_um": round(r.d_vy_um),
                    "dVz_um": round(r.d_vz_um),
                })
            })
            .collect();
        outln!("{}", json!({ "rows": rows }))?;
        return Ok(());
    }
    outln!(
        "Errors ΔVi (µm), eq. 7, ε = √(Δr² + Δs²) = {:.1} µm ({} model, α = {}°)",
        p.epsilon_um(),
        a.model,
        a.alpha_deg
    )?;
    outln!(
        "{:<14}{:<9}{:>7}{:>11}{:>11}{:>11}",
        "rotation",
        "method",
        "θ",
        "ΔVx",
        "ΔVy",
        "ΔVz"
    )?;
    let cell = |v: Option<f64>, applies: bool| match (v, applies) {
        (Some(x), _) => format!("±{x:.1}"),
        (None, true) => "-".to_owned(),
        (None, false) => "n.a.".to_owned(),
    };
    for r in &rows {
        let applies = crate::backend::tcp::error_table::method_applies(r.axis, r.method);
        outln!(
            "{:<14}{:<9}{:>6.0}°{:>11}{:>11}{:>11}",
            format!("{}A-axis", r.axis.name()),
            r.method.name(),
            r.theta_deg,
            cell(r.d_vx_um, applies),
            cell(r.d_vy_um, applies),
            cell(r.d_vz_um, applies)
        )?;
    }
    outln!(
        "zA rows follow the geometry: first order (sin θ) in Vx, second order (1 − cos θ) in Vy — Table 1 prints them swapped."
    )?;
    Ok(())
}

/// Arguments of `seampilot calibrate-tcp`.
// Each flag is an independent switch of the command line, as clap reads it.
#[allow(clippy::struct_excessive_bools)]
#[derive(Debug, Clone, Args)]
pub struct CalibrateTcpArgs {
    /// The cell.
    #[command(flatten)]
    pub cell: CellArgs,
    /// `paper` (the paper's iterative procedure) or `best` (least squares).
    #[arg(long, default_value = "best")]
    pub method: TcpMethod,
    /// Readings averaged per pose (default: 1 for paper, 10 for best).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Paper method: stop when every |Vi| is below this (µm).
    #[arg(long)]
    pub eps_stop_um: Option<f64>,
    /// Paper method: the most iterations.
    #[arg(long)]
    pub max_iterations: Option<usize>,
    /// Skip the Fig. 4 verification.
    #[arg(long)]
    pub no_verify: bool,
    /// All parameters from a JSON file (`TcpParams`); the flags above override it.
    #[arg(long)]
    pub params: Option<std::path::PathBuf>,
    /// Save the calibrated sensor tool here (a tool file with its
    /// calibration record; `docs/files.md`).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Start where the robot is: the operator has jogged the assumed TCP to
    /// the start (works with `--port` and no scenario).
    #[arg(long)]
    pub from_here: bool,
    /// Replace the --out file if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

impl CalibrateTcpArgs {
    fn params(&self) -> anyhow::Result<TcpParams> {
        let mut p = match &self.params {
            Some(path) => {
                let text = read_text_limited(path, MAX_INPUT_BYTES)
                    .with_context(|| format!("cannot read {}", path.display()))?;
                serde_json::from_str(&text)
                    .with_context(|| format!("invalid TcpParams: {}", path.display()))?
            }
            None => TcpParams::default(),
        };
        p.method = self.method;
        if let Some(s) = self.samples {
            p.samples_per_pose = Some(s);
        }
        if let Some(e) = self.eps_stop_um {
            p.eps_stop_um = e;
        }
        if let Some(m) = self.max_iterations {
            p.max_iterations = m;
        }
        if self.no_verify {
            p.verify = false;
        }
        // A start the operator jogged to: find the seam's direction first.
        if self.from_here {
            p.align_to_seam = true;
        }
        Ok(p)
    }
}

/// Run `seampilot calibrate-tcp` — through the backend thread, as the GUI does.
pub fn run_calibrate_tcp(a: &CalibrateTcpArgs) -> anyhow::Result<()> {
    let p = a.params()?;
    let target = output_target(a.out.as_deref(), a.force, &a.cell, a.params.as_deref())?;
    let session = Session::start(a.cell.open()?, Answer::Yes, !a.json)?;
    session.position_for(
        ToolKind::Sensor,
        session.layout.calibration_start,
        "calibration start pose",
        a.from_here,
    )?;
    let (result, events) = session.run(ProcedureRequest::CalibrateTcp(Box::new(p)))?;
    let report = match result {
        Ok(ProcedureOutcome::Tcp(r)) => r,
        Ok(_) => anyhow::bail!("the backend returned another procedure's result"),
        Err(e) => return Err(procedure_failed(&e, &events)),
    };
    let record = report.record(crate::files::now_rfc3339(), session.mode.cell_name());
    finish(
        target.as_ref(),
        a.out.as_deref(),
        (ToolKind::Sensor, report.calibrated_tool, record),
        &report,
        a.json,
        &tcp_text(&report, &session.mode),
    )
}

/// The `--out` target of a calibration, checked before any work: not the
/// scenario or parameter file, not a device, not an existing file without `--force`.
fn output_target(
    out: Option<&std::path::Path>,
    force: bool,
    cell: &CellArgs,
    params: Option<&std::path::Path>,
) -> anyhow::Result<Option<OutputTarget>> {
    let Some(out) = out else { return Ok(None) };
    let inputs: Vec<(&str, &std::path::Path)> =
        params.map(|p| ("parameter file", p)).into_iter().collect();
    Ok(Some(cell.output(out, force, &inputs)?))
}

/// Save the calibrated tool (the calibration is accepted) and archive it in
/// the calibration history with the run's report; the drift from the
/// previous calibration goes to stderr.
fn save_tool(
    out: &OutputTarget,
    kind: ToolKind,
    trans: [f64; 6],
    record: CalibrationRecord,
    report: serde_json::Value,
) -> anyhow::Result<()> {
    let f = crate::backend::calibration::tool_file("", kind, trans, record);
    out.check()?;
    f.save(out.path())?;
    if let Some((_, Some(d))) = crate::files::history::archive_tool(&f, report)? {
        let mark = if d.flagged { "DRIFT: " } else { "" };
        eprintln!("{mark}{}", d.message(kind));
    }
    Ok(())
}

/// How every calibration command ends: the tool saved (and archived) when
/// `--out` asks, then the report as JSON or as the log-book text.
fn finish<R: serde::Serialize>(
    target: Option<&OutputTarget>,
    out: Option<&std::path::Path>,
    (kind, calibrated, record): (ToolKind, [f64; 6], CalibrationRecord),
    report: &R,
    json: bool,
    text: &str,
) -> anyhow::Result<()> {
    if let Some(t) = target {
        save_tool(t, kind, calibrated, record, serde_json::to_value(report)?)?;
    }
    if json {
        outln!("{}", serde_json::to_string(report)?)?;
    } else {
        out!("{text}")?;
        if let Some(o) = out {
            outln!("tool saved: {}", o.display())?;
        }
    }
    Ok(())
}

/// The error with the procedure's last log line (e.g. the history of a
/// calibration that did not converge).
fn procedure_failed(
    e: &ProcedureError,
    events: &[crate::backend::ProcedureEvent],
) -> anyhow::Error {
    let log = events.iter().rev().find_map(|ev| match ev {
        crate::backend::ProcedureEvent::Log { message } => Some(message.clone()),
        _ => None,
    });
    match log {
        Some(l) if matches!(e, ProcedureError::NoConvergence { .. }) => anyhow!("{e}\n{l}"),
        _ => anyhow!("{e}"),
    }
}

/// Print a Monte Carlo summary.
pub fn print_summary(m: &McSummary, json: bool) -> anyhow::Result<()> {
    if json {
        outln!("{}", serde_json::to_string(m)?)?;
        return Ok(());
    }
    outln!(
        "Monte Carlo: {} calibration, {} method, {} runs (seeds {}…{}), {} failed",
        m.procedure,
        m.method,
        m.runs,
        m.seed,
        m.seed + m.runs.saturating_sub(1) as u64,
        m.failed
    )?;
    outln!(
        "{:<26}{:>10}{:>10}{:>10}",
        "(µm, flange axes)",
        "x",
        "y",
        "z"
    )?;
    for (name, v) in [
        ("empirical σ", m.sigma_um),
        ("predicted σ (rms)", m.predicted_sigma_um),
        ("mean error", m.mean_error_um),
    ] {
        outln!("{name:<26}{:>10.1}{:>10.1}{:>10.1}", v[0], v[1], v[2])?;
    }
    outln!(
        "per run: {:.1} moves, {:.2} s robot time, {:.2} iterations",
        m.mean_moves,
        m.mean_robot_time_s,
        m.mean_iterations
    )?;
    for f in &m.failures {
        outln!("  {f}")?;
    }
    Ok(())
}

/// `monte-carlo --procedure tcp`.
pub fn monte_carlo_tcp(args: &McArgs) -> anyhow::Result<()> {
    let scenario = load_scenario(&args.scenario)?;
    let p = mc_tcp_params(&args.method).map_err(|e| anyhow!(e))?;
    let results = mc_tcp(
        &scenario,
        &p,
        args.runs,
        args.seed,
        args.threads.unwrap_or(0),
    );
    print_summary(
        &summarise("tcp", p.method.name(), args.seed, &results),
        args.json,
    )
}

/// Arguments of `seampilot calibrate-focus`.
// Each flag is an independent switch of the command line, as clap reads it.
#[allow(clippy::struct_excessive_bools)]
#[derive(Debug, Clone, Args)]
pub struct CalibrateFocusArgs {
    /// The cell.
    #[command(flatten)]
    pub cell: CellArgs,
    /// `paper` (caustics at 0, ±θ, iterated) or `best` (waists and centroids, least squares).
    #[arg(long, default_value = "best")]
    pub method: FocusMethod,
    /// Laser power of every pulse (W), at most the analyzer's rating.
    #[arg(long)]
    pub power_w: Option<f64>,
    /// Use the sensor tool in the cell's table as it is, instead of
    /// calibrating it first (best method) for the sensor-to-laser transform.
    #[arg(long)]
    pub skip_sensor: bool,
    /// All parameters from a JSON file (`FocusParams`); the flags above override it.
    #[arg(long)]
    pub params: Option<std::path::PathBuf>,
    /// Save the calibrated laser tool here (a tool file with its
    /// calibration record; `docs/files.md`).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Start where the robot is: the operator has jogged the assumed laser
    /// focus over the analyzer; the sensor is not calibrated first (as with
    /// `--skip-sensor`).
    #[arg(long)]
    pub from_here: bool,
    /// Replace the --out file if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run `seampilot calibrate-focus`.
pub fn run_calibrate_focus(a: &CalibrateFocusArgs) -> anyhow::Result<()> {
    let mut p = match &a.params {
        Some(path) => {
            let text = read_text_limited(path, MAX_INPUT_BYTES)
                .with_context(|| format!("cannot read {}", path.display()))?;
            serde_json::from_str(&text)
                .with_context(|| format!("invalid FocusParams: {}", path.display()))?
        }
        None => FocusParams::default(),
    };
    p.method = a.method;
    if let Some(w) = a.power_w {
        p.power_w = w;
    }
    if a.cell.port.is_some() && a.cell.analyzer_port.is_none() {
        anyhow::bail!(
            "calibrate-focus measures the beam on the analyzer's own line: give --analyzer-port DEVICE with --port"
        );
    }
    let target = output_target(a.out.as_deref(), a.force, &a.cell, a.params.as_deref())?;
    let session = Session::start(a.cell.open()?, Answer::Yes, !a.json)?;
    if !(a.skip_sensor || a.from_here) {
        // The sensor first, accepted as an operator would accept it: the
        // transform from the sensor to the focus needs both tools.
        session.operator_to(
            ToolKind::Sensor,
            session.layout.calibration_start,
            "calibration start pose",
        )?;
        let tp = TcpParams {
            verify: false,
            ..TcpParams::default()
        };
        let (result, _) = session.run(ProcedureRequest::CalibrateTcp(Box::new(tp)))?;
        let calibrated = match result {
            Ok(ProcedureOutcome::Tcp(r)) => r.calibrated_tool,
            Ok(_) => anyhow::bail!("the backend returned another procedure's result"),
            Err(e) => anyhow::bail!("sensor calibration before the focus: {e}"),
        };
        session.command(vec![Command::SetTool {
            kind: ToolKind::Sensor,
            tool: Location::from_array(calibrated),
        }])?;
    }
    session.position_for(
        ToolKind::Laser,
        session.layout.focus_start,
        "focus start pose",
        a.from_here,
    )?;
    let (result, events) = session.run(ProcedureRequest::CalibrateFocus(Box::new(p)))?;
    let report = match result {
        Ok(ProcedureOutcome::Focus(r)) => r,
        Ok(_) => anyhow::bail!("the backend returned another procedure's result"),
        Err(e) => return Err(procedure_failed(&e, &events)),
    };
    let record = report.record(crate::files::now_rfc3339(), session.mode.cell_name());
    finish(
        target.as_ref(),
        a.out.as_deref(),
        (ToolKind::Laser, report.calibrated_tool, record),
        &report,
        a.json,
        &focus_text(&report, &session.mode, !a.skip_sensor),
    )
}

/// `monte-carlo --procedure focus`.
pub fn monte_carlo_focus(args: &McArgs) -> anyhow::Result<()> {
    let scenario = load_scenario(&args.scenario)?;
    let p = FocusParams {
        method: args.method.parse().map_err(|e: String| anyhow!(e))?,
        ..FocusParams::default()
    };
    let results = mc_focus(
        &scenario,
        &p,
        args.runs,
        args.seed,
        args.threads.unwrap_or(0),
    );
    print_summary(
        &summarise("focus", p.method.name(), args.seed, &results),
        args.json,
    )
}
