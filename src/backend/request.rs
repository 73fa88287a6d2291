//! What the runtime asks the backend to do, by type: which procedure
//! ([`ProcedureKind`], its identity everywhere: events, panels, logs),
//! with which parameters ([`ProcedureRequest`]), and what it produced
//! ([`ProcedureOutcome`]). [`run_procedure`] dispatches one on a cell;
//! [`jog_target`] is where a jog goes.

use serde::Serialize;

use super::cell::Cell;
use super::center::{CenterParams, Centered, center_on_seam};
use super::focus::{FocusParams, FocusReport, calibrate_focus};
use super::procedure::{ProcedureContext, ProcedureError, run_safely};
use super::tcp::{TcpParams, TcpReport, calibrate_tcp};
use super::teach::{ReplayParams, ReplayReport, TeachParams, TeachReport, replay, teach};
use super::timing_cal::{TimingParams, TimingReport, calibrate_timing};
use crate::geometry::Location;

/// The frame a jog moves in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
pub enum JogFrame {
    /// World axes, rotations about the TCP.
    World,
    /// The active tool's axes.
    Tool,
}

/// A procedure to run.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum ProcedureRequest {
    /// Servo the active tool's TCP onto the seam.
    CenterOnSeam(CenterParams),
    /// Calibrate the seam sensor's TCP on the calibration plates.
    CalibrateTcp(Box<TcpParams>),
    /// Calibrate the laser focus with the beam analyzer.
    CalibrateFocus(Box<FocusParams>),
    /// Teach the seam under the sensor (paper §4).
    Teach(Box<TeachParams>),
    /// Replay a taught path and judge it (Fig. 6b).
    Replay(Box<ReplayParams>),
    /// Measure the sensor's clock against the controller's (issue 14).
    CalibrateTiming(Box<TimingParams>),
}

/// Which procedure: the typed identity a request, its events and the
/// panels that follow it share (never a string to compare).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum ProcedureKind {
    /// Servo the active tool's TCP onto the seam.
    CenterOnSeam,
    /// The seam sensor's TCP calibration.
    CalibrateTcp,
    /// The laser-focus calibration.
    CalibrateFocus,
    /// Seam teaching.
    Teach,
    /// Replay of a taught path.
    Replay,
    /// The sensor clock's calibration.
    CalibrateTiming,
}

impl ProcedureKind {
    /// A short name for logs and the GUI.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::CenterOnSeam => "center on seam",
            Self::CalibrateTcp => "sensor TCP calibration",
            Self::CalibrateFocus => "laser-focus calibration",
            Self::Teach => "seam teaching",
            Self::Replay => "replay",
            Self::CalibrateTiming => "sensor timing calibration",
        }
    }
}

impl std::fmt::Display for ProcedureKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl ProcedureRequest {
    /// Which procedure this is.
    #[must_use]
    pub fn kind(&self) -> ProcedureKind {
        match self {
            Self::CenterOnSeam(_) => ProcedureKind::CenterOnSeam,
            Self::CalibrateTcp(_) => ProcedureKind::CalibrateTcp,
            Self::CalibrateFocus(_) => ProcedureKind::CalibrateFocus,
            Self::Teach(_) => ProcedureKind::Teach,
            Self::Replay(_) => ProcedureKind::Replay,
            Self::CalibrateTiming(_) => ProcedureKind::CalibrateTiming,
        }
    }

    /// A short name for logs and the GUI.
    #[must_use]
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }
}

/// What a procedure produced.
#[derive(Clone, Debug, Serialize)]
#[non_exhaustive]
pub enum ProcedureOutcome {
    /// Center on seam.
    Centered(Centered),
    /// Sensor TCP calibration.
    Tcp(Box<TcpReport>),
    /// Laser-focus calibration.
    Focus(Box<FocusReport>),
    /// Seam teaching.
    Teach(Box<TeachReport>),
    /// Replay.
    Replay(Box<ReplayReport>),
    /// The sensor clock's calibration.
    Timing(Box<TimingReport>),
}

/// Run a procedure request on the cell.
///
/// # Errors
/// The procedure's error; the cell is halted first.
pub fn run_procedure(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    request: &ProcedureRequest,
) -> Result<ProcedureOutcome, ProcedureError> {
    match request {
        ProcedureRequest::CenterOnSeam(p) => {
            run_safely(cell, ctx, |cell, ctx| center_on_seam(cell, ctx, p))
                .map(ProcedureOutcome::Centered)
        }
        // Both calibrations halt the cell on failure themselves (run_safely inside).
        ProcedureRequest::CalibrateTcp(p) => {
            calibrate_tcp(cell, ctx, p).map(|r| ProcedureOutcome::Tcp(Box::new(r)))
        }
        ProcedureRequest::CalibrateFocus(p) => {
            calibrate_focus(cell, ctx, p).map(|r| ProcedureOutcome::Focus(Box::new(r)))
        }
        ProcedureRequest::Teach(p) => run_safely(cell, ctx, |cell, ctx| teach(cell, ctx, p))
            .map(|r| ProcedureOutcome::Teach(Box::new(r))),
        ProcedureRequest::Replay(p) => run_safely(cell, ctx, |cell, ctx| replay(cell, ctx, p))
            .map(|r| ProcedureOutcome::Replay(Box::new(r))),
        // It halts the cell on failure itself (run_safely inside).
        ProcedureRequest::CalibrateTiming(p) => {
            calibrate_timing(cell, ctx, p).map(|r| ProcedureOutcome::Timing(Box::new(r)))
        }
    }
}

/// The target of a jog: world axes translate in the world and rotate about
/// the TCP's position; tool axes translate and rotate in the tool frame.
#[must_use]
pub fn jog_target(tcp: &Location, frame: JogFrame, axis: usize, step: f64) -> Option<Location> {
    let delta = match axis {
        0 => Location::translation(step, 0.0, 0.0),
        1 => Location::translation(0.0, step, 0.0),
        2 => Location::translation(0.0, 0.0, step),
        3 => Location::rx(step),
        4 => Location::ry(step),
        5 => Location::rz(step),
        _ => return None,
    };
    Some(match frame {
        JogFrame::Tool => *tcp * delta,
        JogFrame::World if axis < 3 => {
            let d = delta.position();
            tcp.shift(d.x, d.y, d.z)
        }
        JogFrame::World => Location::from_parts(tcp.position(), delta.rotation() * tcp.rotation()),
    })
}
