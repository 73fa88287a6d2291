//! Calibrations run headless on fresh simulated cells, for the Monte Carlo
//! studies, the sweeps and the tests: each run starts as an operator would
//! start it (a joint move to the cell's start pose with the right tool) and
//! calls the procedure directly with a quiet [`RecordingContext`], so
//! thousands of runs need no backend thread each.

use crate::backend::calibration::ToolCalibration;
use crate::backend::cell::{Cell, ToolKind};
use crate::backend::focus::{FocusParams, FocusReport, calibrate_focus};
use crate::backend::procedure::{ProcedureError, RecordingContext};
pub use crate::backend::tcp::monte_carlo::{McRun, McSummary, summarise};
use crate::backend::tcp::monte_carlo::{flange_sigma, run_parallel};
use crate::backend::tcp::{TcpParams, TcpReport, calibrate_tcp};
use crate::geometry::Location;
use crate::sim::{Scenario, SimCell, TimeMode};

/// Why a headless run ended without its result, by kind: the sweep tells a
/// placement refused up front from one that failed part way by these, never
/// by the words.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimRunError {
    /// The cell's layout has no such start pose.
    #[error("the cell's layout gives no {0}")]
    NoStart(String),
    /// The operator's joint move to the start pose was refused or failed.
    #[error("cannot put the {kind:?} TCP at the {what} {target}: {source}")]
    Positioning {
        /// The tool.
        kind: ToolKind,
        /// The start pose, in words.
        what: String,
        /// Where.
        target: Box<Location>,
        /// Why not.
        source: Box<crate::backend::devices::DeviceError>,
    },
    /// The procedure itself failed (its pre-flight refusal included).
    #[error(transparent)]
    Procedure(#[from] crate::backend::procedure::ProcedureError),
}

/// Move the robot as an operator would: the tool of `kind` active, a joint
/// move to `target` (`what` names it in the error, e.g. "focus start pose").
///
/// # Errors
/// No target in the cell's layout, or the move failed.
pub fn operator_to(
    cell: &mut Cell,
    kind: ToolKind,
    target: Option<Location>,
    what: &str,
) -> Result<(), SimRunError> {
    let target = target.ok_or_else(|| SimRunError::NoStart(what.to_owned()))?;
    crate::backend::motion::position_tool(cell, kind, target).map_err(|source| {
        SimRunError::Positioning {
            kind,
            what: what.to_owned(),
            target: Box::new(target),
            source: Box::new(source),
        }
    })
}

/// One sensor TCP calibration on a fresh simulated cell of `scenario` with
/// `seed`, started as an operator would start it.
///
/// # Errors
/// The start pose cannot be reached, or the calibration failed.
pub fn tcp_on_sim(
    mut scenario: Scenario,
    seed: u64,
    p: &TcpParams,
) -> Result<TcpReport, SimRunError> {
    scenario.seed = seed;
    let sim = SimCell::new(scenario, TimeMode::Virtual);
    let mut cell = sim.cell();
    let start = cell.layout.calibration_start;
    operator_to(&mut cell, ToolKind::Sensor, start, "calibration start pose")?;
    let mut ctx = RecordingContext::quiet(cell.stop.clone());
    Ok(calibrate_tcp(&mut cell, &mut ctx, p)?)
}

/// One laser-focus calibration on a fresh simulated cell of `scenario` with
/// `seed`, started as an operator would start it (the sensor tool as assumed).
///
/// # Errors
/// The start pose cannot be reached, or the calibration failed.
pub fn focus_on_sim(
    mut scenario: Scenario,
    seed: u64,
    p: &FocusParams,
) -> Result<FocusReport, SimRunError> {
    scenario.seed = seed;
    let sim = SimCell::new(scenario, TimeMode::Virtual);
    let mut cell = sim.cell();
    let start = cell.layout.focus_start;
    operator_to(&mut cell, ToolKind::Laser, start, "focus start pose")?;
    let mut ctx = RecordingContext::quiet(cell.stop.clone());
    Ok(calibrate_focus(&mut cell, &mut ctx, p)?)
}

/// The parameters the Monte Carlo runs of the sensor calibration use: the
/// defaults, the method (`"paper"`, `"best"`), no verification.
///
/// # Errors
/// An unknown method.
pub fn mc_tcp_params(method: &str) -> Result<TcpParams, String> {
    Ok(TcpParams {
        method: method.parse()?,
        verify: false,
        ..TcpParams::default()
    })
}

/// One Monte Carlo sample from a calibration's head: the error against the
/// truth and the predicted σ, both in flange axes (µm).
fn sample<M>(
    c: &ToolCalibration<M>,
    moves: usize,
    time_s: f64,
    iterations: usize,
) -> Result<McRun, String> {
    let err = c.error_um.ok_or("the simulator reported no truth")?;
    let tool = Location::from_array(c.calibrated_tool);
    Ok(McRun {
        error_um: err,
        sigma_um: flange_sigma(&tool, &c.predicted_cov_um2),
        moves,
        time_s,
        iterations,
    })
}

/// `runs` seeded sensor calibrations (run i: seed + i) on `threads` threads.
#[must_use]
pub fn mc_tcp(
    scenario: &Scenario,
    p: &TcpParams,
    runs: usize,
    seed: u64,
    threads: usize,
) -> Vec<Result<McRun, String>> {
    run_parallel(runs, threads, |i| {
        let r = tcp_on_sim(scenario.clone(), seed + i as u64, p).map_err(|e| e.to_string())?;
        sample(&r.calibration, r.moves, r.robot_time_s, r.iterations.len())
    })
}

/// `runs` seeded focus calibrations (run i: seed + i) on `threads` threads.
#[must_use]
pub fn mc_focus(
    scenario: &Scenario,
    p: &FocusParams,
    runs: usize,
    seed: u64,
    threads: usize,
) -> Vec<Result<McRun, String>> {
    run_parallel(runs, threads, |i| {
        let r = focus_on_sim(scenario.clone(), seed + i as u64, p).map_err(|e| e.to_string())?;
        sample(&r.calibration, r.moves, r.robot_time_s, r.iterations.len())
    })
}

/// How much the robot moved while a procedure ran, counted by the simulated
/// controller itself (its completed moves and continuous motions, and the
/// joints before and after): a refusal is *up front* only where nothing moved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ProcedureMotion {
    /// Moves the controller completed during the procedure (the operator's
    /// positioning before it not counted).
    pub moves: usize,
    /// The joints at the end differ from those at the procedure's start (a
    /// move halted part way completes no move but still moved the arm).
    pub joints_changed: bool,
}

impl ProcedureMotion {
    /// Did the robot move at all during the procedure?
    #[must_use]
    pub fn moved(&self) -> bool {
        self.moves > 0 || self.joints_changed
    }
}

/// A procedure on a fresh simulated cell of `scenario` (its own seed),
/// started as an operator would start it (the tool of `kind` active, a joint
/// move to the layout's start pose `start` picks), with the robot's motion
/// during the procedure counted. The positioning's failure comes back as
/// [`SimRunError::Positioning`] or [`SimRunError::NoStart`] with no motion.
pub fn counted_on_sim<T>(
    scenario: Scenario,
    kind: ToolKind,
    start: impl FnOnce(&crate::backend::cell::CellLayout) -> Option<Location>,
    what: &str,
    procedure: impl FnOnce(&mut Cell, &mut RecordingContext) -> Result<T, ProcedureError>,
) -> (Result<T, SimRunError>, ProcedureMotion) {
    let sim = SimCell::new(scenario, TimeMode::Virtual);
    let mut cell = sim.cell();
    let target = start(&cell.layout);
    if let Err(e) = operator_to(&mut cell, kind, target, what) {
        return (Err(e), ProcedureMotion::default());
    }
    let (moves0, q0) = {
        let w = sim.world();
        (w.moves, w.joints)
    };
    let mut ctx = RecordingContext::quiet(cell.stop.clone());
    let result = procedure(&mut cell, &mut ctx).map_err(SimRunError::from);
    let w = sim.world();
    let motion = ProcedureMotion {
        moves: w.moves.saturating_sub(moves0),
        // Exact on purpose: any change of the joints is a motion.
        #[allow(clippy::float_cmp)]
        joints_changed: w.joints != q0,
    };
    (result, motion)
}

/// One clock calibration (`calibrate-timing`) on a fresh simulated cell of
/// `scenario`, from the calibration start pose, with its motion counted.
pub fn timing_on_sim(
    scenario: Scenario,
    p: &crate::backend::timing_cal::TimingParams,
) -> (
    Result<crate::backend::timing_cal::TimingReport, SimRunError>,
    ProcedureMotion,
) {
    counted_on_sim(
        scenario,
        ToolKind::Sensor,
        |l| l.calibration_start,
        "calibration start pose",
        |cell, ctx| crate::backend::timing_cal::calibrate_timing(cell, ctx, p),
    )
}
