//! `seampilot monte-carlo`: many seeded runs of one procedure on a scenario,
//! reporting the empirical spread against the predicted one.

use clap::{Args, ValueEnum};

/// Which procedure to repeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum McProcedure {
    /// Sensor TCP calibration.
    Tcp,
    /// Laser-focus calibration.
    Focus,
    /// Seam teaching.
    Teach,
}

/// The sensor clock of a Monte Carlo teach on the move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum McClock {
    /// The simulator's own clock.
    True,
    /// Measured by the timing calibration on each run's cell.
    Calibrated,
    /// No calibration: the sensor's clock taken as the controller's.
    None,
}

/// Arguments of `seampilot monte-carlo`.
#[derive(Debug, Clone, Args)]
pub struct McArgs {
    /// Scenario file, or the name of a shipped one.
    #[arg(long)]
    pub scenario: String,
    /// The procedure to repeat.
    #[arg(long, value_enum)]
    pub procedure: McProcedure,
    /// The procedure's method (`paper` or `best`).
    #[arg(long, default_value = "best")]
    pub method: String,
    /// Number of runs.
    #[arg(long, default_value_t = 200)]
    pub runs: usize,
    /// Seed of the first run; run i uses seed + i.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Teaching step Δ (mm), for `--procedure teach`.
    #[arg(long)]
    pub step_mm: Option<f64>,
    /// Teaching speed (mm/s), for `--procedure teach` (on the move: along the seam).
    #[arg(long)]
    pub speed_mm_s: Option<f64>,
    /// On the move, the sensor clock the readings are paired with: `true`
    /// (the simulated one, as if calibrated perfectly), `calibrated` (what
    /// `calibrate-timing` measures on the run's own cell first), `none`
    /// (the clocks taken as one).
    #[arg(long, value_enum, default_value = "calibrated")]
    pub clock: McClock,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run `seampilot monte-carlo`.
pub fn run(args: &McArgs) -> anyhow::Result<()> {
    // 10⁹ runs allocated their results up front and aborted.
    crate::files::limits::count("--runs", args.runs, crate::files::limits::MAX_RUNS)
        .map_err(anyhow::Error::msg)?;
    match args.procedure {
        McProcedure::Tcp => super::calibrate::monte_carlo_tcp(args),
        McProcedure::Focus => super::calibrate::monte_carlo_focus(args),
        McProcedure::Teach => super::teach::monte_carlo_teach(args),
    }
}
