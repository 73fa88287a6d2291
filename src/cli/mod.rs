//! The command line: `seampilot` alone opens the GUI on the built-in
//! simulator; each subcommand runs one job headless and prints a report
//! (`--json` for machines). Errors go to stderr and give a non-zero exit status
//! (the codes: [`exit`], and the README).

/// `println!` that returns the error (as [`StdoutError`]) instead of panicking
/// when standard output is a closed pipe or a full device: use it with `?`.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*).map_err($crate::cli::StdoutError)
    }};
}

/// `print!` that returns the error instead of panicking (see `outln!`).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*).map_err($crate::cli::StdoutError)
    }};
}

pub mod calibrate;
pub mod common;
mod export;
mod fit_caustic;
mod history;
mod loc;
mod monte_carlo;
pub mod progress;
mod reliability;
mod report;
mod screenshots;
mod sense;
mod sim_device;
pub mod sweep;
mod teach;
mod timing;
mod vplus;

use std::io::Write as _;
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
    /// Measure the seam sensor's clock against the controller's by crossing
    /// the calibration seam on the move; writes the sensor tool with it.
    CalibrateTiming(timing::CalibrateTimingArgs),
    /// Teach the seam under the sensor (paper §4): center on it, follow it, store the path.
    Teach(teach::TeachArgs),
    /// Replay a taught path with the sensor or the laser tool and judge it (Fig. 6b).
    Replay(teach::ReplayArgs),
    /// Recover a path from the journal of an interrupted teach.
    Recover(teach::RecoverArgs),
    /// Run the procedures at seeded placements of the whole cell over the
    /// robot's reach (or of one part in the front box): successes, refusals
    /// up front, failures part way, each failure with a command that reruns it.
    WorkspaceSweep(sweep::SweepArgs),
    /// Run this binary against hostile input and conditions and judge every
    /// case (`docs/reliability.md`).
    Reliability(reliability::ReliabilityArgs),
    /// ISO 11146 fit of a caustic measured elsewhere (CSV: `z_mm`, `d_um` or `dx_um`, `dy_um`).
    FitCaustic(fit_caustic::FitCausticArgs),
    /// The archived calibrations of each tool, with their drift (data folder, `$SEAMPILOT_DATA`).
    History(history::HistoryArgs),
    /// A printable HTML report of a calibration (a calibrated tool file or a history entry).
    Report(report::ReportArgs),
    /// V+ program files: `vplus check` says whether the controller would load them.
    Vplus(vplus::VplusArgs),
}

/// Parse the command line and run it. `gui` opens the application when no
/// subcommand is given (the binary passes the real GUI; tests can pass a fake).
#[must_use]
pub fn main_with(gui: impl FnOnce() -> anyhow::Result<()>) -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // `--help` and `--version` are output like any other: it must
        // arrive, or exit 1 (clap's own `exit` ignores a failed write).
        Err(e)
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
            ) =>
        {
            let text = e.render().to_string();
            let mut out = std::io::stdout();
            let written = out.write_all(text.as_bytes()).and_then(|()| out.flush());
            return match written {
                Ok(()) => ExitCode::SUCCESS,
                Err(w) => {
                    let _ = writeln!(std::io::stderr(), "seampilot: {}", describe_stdout(&w));
                    ExitCode::from(exit::ERROR)
                }
            };
        }
        Err(e) => e.exit(),
    };
    let result = match cli.command {
        None => gui(),
        Some(cmd) => run(cmd),
    }
    // What is still buffered for a pipe or a file must reach it, or say why not.
    .and_then(|()| Ok(std::io::stdout().flush().map_err(StdoutError)?));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A failed `eprintln!` would panic: stderr's errors are ignored.
            let _ = writeln!(std::io::stderr(), "seampilot: {}", message_of(&e));
            ExitCode::from(exit_code_of(&e))
        }
    }
}

/// Writing to standard output failed (a closed pipe, a full device).
#[derive(Debug, thiserror::Error)]
#[error("{}", describe_stdout(.0))]
pub struct StdoutError(pub std::io::Error);

fn describe_stdout(e: &std::io::Error) -> String {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        "standard output was closed before the output was complete (broken pipe)".to_owned()
    } else {
        format!("writing to standard output failed, the output is incomplete: {e}")
    }
}

/// The process's exit codes (the README lists them).
pub mod exit {
    /// Done; a replay's verdict passed.
    pub const OK: u8 = 0;
    /// An error: invalid input, a refused output, the cell, standard output.
    pub const ERROR: u8 = 1;
    /// Wrong command-line usage (clap's code).
    pub const USAGE: u8 = 2;
    /// `replay`: every location visited, the verdict is FAIL.
    pub const REPLAY_FAIL: u8 = 3;
    /// `replay`: ended before the last location.
    pub const REPLAY_INCOMPLETE: u8 = 4;
    /// `replay`: the sensor lost the seam at a location.
    pub const REPLAY_SEAM_LOST: u8 = 5;
}

/// A replay that ran to its verdict, and the verdict failed.
#[derive(Debug, thiserror::Error)]
#[error("replay: {verdict}")]
pub struct ReplayFailed {
    /// One of the `exit::REPLAY_*` codes.
    pub code: u8,
    /// The verdict, in words.
    pub verdict: String,
}

/// The error and its causes, each said once: many of our errors print their
/// source in their own message already (`{during}: {source}`), and anyhow's
/// `{:#}` would print it again.
#[must_use]
pub fn message_of(e: &anyhow::Error) -> String {
    let mut msg = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !msg.contains(&c) {
            msg.push_str(": ");
            msg.push_str(&c);
        }
    }
    msg
}

fn exit_code_of(e: &anyhow::Error) -> u8 {
    e.downcast_ref::<ReplayFailed>()
        .map_or(exit::ERROR, |r| r.code)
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
        Command::CalibrateTiming(a) => timing::run(&a),
        Command::CalibrateFocus(a) => calibrate::run_calibrate_focus(&a),
        Command::Teach(a) => teach::run_teach(&a),
        Command::Replay(a) => teach::run_replay(&a),
        Command::Recover(a) => teach::run_recover(&a),
        Command::WorkspaceSweep(a) => sweep::run(&a),
        Command::Reliability(a) => reliability::run(&a),
        Command::FitCaustic(a) => fit_caustic::run(&a),
        Command::History(a) => history::run(&a),
        Command::Report(a) => report::run(&a),
        Command::Vplus(a) => vplus::run(&a),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("teach: {source}")]
    struct Outer {
        source: std::io::Error,
    }

    #[test]
    fn a_cause_in_the_message_is_not_repeated() {
        let e = anyhow::Error::new(Outer {
            source: std::io::Error::other("the journal's disk is full"),
        });
        assert_eq!(format!("{e:#}").matches("disk is full").count(), 2);
        assert_eq!(message_of(&e), "teach: the journal's disk is full");
        let e = anyhow::Error::new(std::io::Error::other("inner")).context("outer");
        assert_eq!(message_of(&e), "outer: inner");
    }

    #[test]
    fn a_failed_replay_has_its_own_exit_code() {
        let e = anyhow::Error::new(ReplayFailed {
            code: exit::REPLAY_SEAM_LOST,
            verdict: "seam lost at 3 of 12 locations".into(),
        });
        assert_eq!(exit_code_of(&e), 5);
        assert_eq!(exit_code_of(&anyhow::anyhow!("other")), exit::ERROR);
    }
}
