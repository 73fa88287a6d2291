//! The command line: `seampilot` alone opens the GUI on the built-in
//! simulator; each subcommand runs one job headless and prints a report
//! (`--json` for machines). Errors go to stderr and give a non-zero exit status.

pub mod calibrate;
pub mod common;
mod export;
mod fit_caustic;
mod history;
mod loc;
mod monte_carlo;
mod report;
mod screenshots;
mod sense;
mod sim_device;
mod teach;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// seampilot — TCP calibration, seam teaching and replay for a laser-welding cell.
#[derive(Debug, Parser)]
#[command(name = "seampilot", version, about, long_about = None)]
pub struct Cli {
    /// What to do; without one, the GUI opens on the built-in simulator.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The headless subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Evaluate a V+ location expression, e.g. 'trans(600,0,400,0,180,0):rx(20)'.
    Loc(loc::LocArgs),
    /// Every joint solution that puts the flange at a location expression.
    Ik(loc::IkArgs),
    /// Put the assumed sensor TCP at a location in a scenario and take one reading.
    Sense(sense::SenseArgs),
    /// Many seeded runs of a procedure: empirical against predicted spread.
    MonteCarlo(monte_carlo::McArgs),
    /// Serve the simulated controller on a pseudo-terminal (prints `device: /dev/pts/N`).
    SimDevice(sim_device::SimDeviceArgs),
    /// Export a tool or a taught path to a controller language (or JSON, CSV).
    Export(export::ExportArgs),
    /// Import a tool definition from a controller file into a tool file.
    Import(export::ImportArgs),
    /// Render every GUI panel in a deterministic state to PNG files (1366×768).
    Screenshots(screenshots::ScreenshotsArgs),
    /// Table 1: the errors of V by rotation axis and method (paper eq. 7).
    ErrorTable(calibrate::ErrorTableArgs),
    /// Calibrate the seam sensor's TCP on the calibration plates.
    CalibrateTcp(calibrate::CalibrateTcpArgs),
    /// Calibrate the laser focus with the beam analyzer (fires the laser).
    CalibrateFocus(calibrate::CalibrateFocusArgs),
    /// Teach the seam under the sensor (paper §4): center on it, follow it, store the path.
    Teach(teach::TeachArgs),
    /// Replay a taught path with the sensor or the laser tool and judge it (Fig. 6b).
    Replay(teach::ReplayArgs),
    /// Recover a path from the journal of an interrupted teach.
    Recover(teach::RecoverArgs),
    /// ISO 11146 fit of a caustic measured elsewhere (CSV: `z_mm`, `d_um` or `dx_um`, `dy_um`).
    FitCaustic(fit_caustic::FitCausticArgs),
    /// The archived calibrations of each tool, with their drift (data folder, `$SEAMPILOT_DATA`).
    History(history::HistoryArgs),
    /// A printable HTML report of a calibration (a calibrated tool file or a history entry).
    Report(report::ReportArgs),
}

/// Parse the command line and run it. `gui` opens the application when no
/// subcommand is given (the binary passes the real GUI; tests can pass a fake).
#[must_use]
pub fn main_with(gui: impl FnOnce() -> anyhow::Result<()>) -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => gui(),
        Some(cmd) => run(cmd),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("seampilot: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cmd: Command) -> anyhow::Result<()> {
    match cmd {
        Command::Loc(a) => loc::run_loc(&a),
        Command::Ik(a) => loc::run_ik(&a),
        Command::Sense(a) => sense::run(&a),
        Command::MonteCarlo(a) => monte_carlo::run(&a),
        Command::SimDevice(a) => sim_device::run(&a),
        Command::Export(a) => export::run_export(&a),
        Command::Import(a) => export::run_import(&a),
        Command::Screenshots(a) => screenshots::run(&a),
        Command::ErrorTable(a) => calibrate::run_error_table(&a),
        Command::CalibrateTcp(a) => calibrate::run_calibrate_tcp(&a),
        Command::CalibrateFocus(a) => calibrate::run_calibrate_focus(&a),
        Command::Teach(a) => teach::run_teach(&a),
        Command::Replay(a) => teach::run_replay(&a),
        Command::Recover(a) => teach::run_recover(&a),
        Command::FitCaustic(a) => fit_caustic::run(&a),
        Command::History(a) => history::run(&a),
        Command::Report(a) => report::run(&a),
    }
}
