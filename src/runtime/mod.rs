//! The runtime: the thread that owns a cell (simulator or hardware), takes
//! [`Command`]s on a bounded channel and sends [`Event`]s back, waking the GUI
//! after each batch. The GUI never blocks on the cell, and the backend never
//! blocks on the GUI: samples (sensor stream, state snapshots, live readings)
//! travel on a bounded lossy channel whose drops are counted; everything else
//! (results, errors, taught locations, log lines) on a reliable one.
//!
//! STOP pre-empts everything: [`Backend::stop`] raises the cell's
//! [`StopSignal`] at once — devices poll it while they move, so it reaches
//! the robot before any queued work — and every motion command queued before
//! it is discarded. A running procedure ends at its next checkpoint.
//!
//! It sits above the backend (procedures, guard, device traits) and above
//! both implementations of the device traits (`crate::sim`, `crate::serial`):
//! it is the one place that opens either, from a [`CellConfig`] or as an
//! already opened [`Cell`]. See `docs/architecture.md`.
//!
//! - `handle`: [`Backend`], the GUI's and CLI's side of the channels;
//! - `worker`: the thread's loop, commands on the cell, the procedure
//!   context (confirmations, pause, abort);
//! - here: the messages ([`Command`], [`Event`]) and the typed errors.

mod handle;
mod worker;

use std::sync::Arc;
use std::time::Duration;

use serde::Serialize;

pub use handle::{Backend, BackendGone};

use crate::backend::cell::{CellLayout, CellMode, CellTools, ToolKind};
use crate::backend::devices::{DeviceError, MotionKind, RobotState, SeamReading};
use crate::backend::procedure::{ConfirmRequest, ProcedureError, ProcedureEvent};
pub use crate::backend::request::{
    JogFrame, ProcedureKind, ProcedureOutcome, ProcedureRequest, jog_target, run_procedure,
};
use crate::geometry::Location;
use crate::serial::SerialConfig;
use crate::sim::{Scenario, SimCell, TimeMode};

/// Capacity of the command channel.
pub const COMMAND_CAPACITY: usize = 256;
/// Capacity of the lossy sample channel (about 5 s of a 200 Hz stream).
pub const SAMPLE_CAPACITY: usize = 1024;
/// How often a state snapshot is sent while idle.
pub(crate) const STATE_PERIOD: Duration = Duration::from_millis(50);
/// The sensor stream's period (200 Hz).
pub(crate) const SENSOR_PERIOD: Duration = Duration::from_millis(5);

/// Which cell to connect to.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum CellConfig {
    /// The built-in simulator on a scenario.
    Simulator {
        /// The scenario.
        scenario: Box<Scenario>,
        /// Virtual (instant) or real time.
        time: TimeMode,
    },
    /// The real cell over serial lines (or `seampilot sim-device`): the
    /// controller's port and baud rate, the beam analyzer's if it has its
    /// own line, and the cell's description (model, limits, tools, layout).
    Serial(Box<SerialConfig>),
}

/// What the GUI (or a CLI command) asks of the backend.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum Command {
    /// Open a cell (closing the current one).
    Connect(CellConfig),
    /// Close the cell.
    Disconnect,
    /// Move one axis by `step` (mm for axes 0–2, degrees for 3–5).
    Jog {
        /// World or tool axes.
        frame: JogFrame,
        /// 0 = x, 1 = y, 2 = z, 3 = rx, 4 = ry, 5 = rz.
        axis: usize,
        /// Step (mm or deg), signed.
        step: f64,
        /// TCP speed (mm/s).
        speed_mm_s: f64,
    },
    /// Move the TCP to a location.
    MoveTo {
        /// Target (world).
        target: Location,
        /// TCP speed (mm/s).
        speed_mm_s: f64,
        /// Straight line or joint-interpolated.
        kind: MotionKind,
    },
    /// Make a tool active on the robot.
    SelectTool(ToolKind),
    /// Change a tool definition (e.g. accept a calibration).
    SetTool {
        /// Which tool.
        kind: ToolKind,
        /// The new definition (flange : tool).
        tool: Location,
    },
    /// Run a procedure.
    Start(ProcedureRequest),
    /// Answer the procedure's confirmation request.
    Confirm(bool),
    /// Abort the running procedure (the cell halts).
    Abort,
    /// Hold the running procedure at its next step boundary: the current
    /// device action (a move, a reading) finishes, then nothing more runs
    /// until [`Command::Resume`]. STOP and abort still end it at once.
    Pause,
    /// Go on with a paused procedure.
    Resume,
    /// Start or stop the live sensor stream.
    StreamSensor(bool),
    /// End the runtime thread.
    Shutdown,
}

impl Command {
    /// Commands that move the robot: discarded when a STOP overtakes them.
    pub(crate) fn moves(&self) -> bool {
        matches!(
            self,
            Self::Jog { .. } | Self::MoveTo { .. } | Self::Start(_)
        )
    }
}

/// A snapshot of the cell for the GUI.
#[derive(Clone, Debug, Serialize)]
pub struct Snapshot {
    /// The controller's state (location, joints, tool, status).
    pub robot: RobotState,
    /// Which tool is active.
    pub tool_kind: ToolKind,
    /// The tool table.
    pub tools: CellTools,
    /// The cell's clock (s).
    pub t_s: f64,
    /// Samples dropped so far because the GUI was slow.
    pub dropped_samples: u64,
    /// Flange location where it really is, when simulated (for the 3-D view).
    pub true_flange: Option<Location>,
}

/// Severity of a log line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Level {
    /// Information.
    Info,
    /// Something the operator should notice.
    Warning,
    /// A failure.
    Error,
}

/// What is known about a freshly opened cell.
#[derive(Clone, Debug)]
pub struct Connection {
    /// Simulator or hardware.
    pub mode: CellMode,
    /// Operator hints.
    pub layout: CellLayout,
    /// The tool table.
    pub tools: CellTools,
    /// The robot's kinematic model (the pre-flight check in the wizards).
    pub model: crate::geometry::RobotModel,
    /// The scenario, when simulated (for the 3-D view).
    pub scenario: Option<Arc<Scenario>>,
    /// The simulator itself, when simulated: tests and fault injection read
    /// its world (e.g. the laser's pulse count). The GUI never drives a
    /// device through it; commands go through the backend.
    pub sim: Option<SimCell>,
}

/// What the backend tells the GUI.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum Event {
    /// A cell is open.
    Connected(Box<Connection>),
    /// The cell is closed (with the reason if it was not asked for).
    Disconnected {
        /// Why, if it failed.
        reason: Option<String>,
    },
    /// A state snapshot (lossy).
    State(Box<Snapshot>),
    /// A live sensor reading (lossy).
    Sensor(SeamReading),
    /// A procedure began.
    Started {
        /// Which.
        kind: ProcedureKind,
    },
    /// An event of the running procedure (readings and progress are lossy).
    Procedure(ProcedureEvent),
    /// The procedure waits for the operator.
    AwaitingConfirmation(ConfirmRequest),
    /// A procedure ended.
    Finished {
        /// Which.
        kind: ProcedureKind,
        /// The outcome, or why it failed.
        result: Result<Box<ProcedureOutcome>, ProcedureError>,
    },
    /// STOP was executed: the cell is halted.
    Stopped {
        /// From the operator's press to the halt command issued to the devices.
        latency: Duration,
    },
    /// A command failed.
    Error(CellError),
    /// The running procedure is held (true) or goes on again (false).
    Paused(bool),
    /// A line for the log.
    Log {
        /// Severity.
        level: Level,
        /// Text.
        message: String,
    },
}

impl Event {
    pub(crate) fn lossy(&self) -> bool {
        matches!(
            self,
            Self::State(_)
                | Self::Sensor(_)
                | Self::Procedure(ProcedureEvent::Reading { .. } | ProcedureEvent::Progress { .. })
        )
    }
}

/// What went wrong with a command, by type: the GUI logs and shows it, the
/// CLI prints it; the device's own error travels with it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CellError {
    /// A command that needs a cell came with none open.
    #[error("no cell is connected")]
    NoCell,
    /// A command arrived while a procedure runs and was refused.
    #[error("busy: a procedure is running; {0} was refused")]
    Busy(String),
    /// A jog named an axis that does not exist.
    #[error("jog: no axis {0}")]
    NoAxis(usize),
    /// A device refused or failed an operator command (`what` says which).
    #[error("{what}: {source}")]
    Device {
        /// The command, in words ("jog", "move to …", "select tool").
        what: String,
        /// The device's error.
        source: DeviceError,
    },
    /// Halting the cell failed: the robot or the laser may not have stopped.
    #[error("halting the cell {when} failed: {source}")]
    Halt {
        /// When the halt was asked for ("on STOP", "before connecting").
        when: &'static str,
        /// The device's error.
        source: DeviceError,
    },
    /// The live sensor stream ended on a sensor error.
    #[error("sensor stream stopped: {0}")]
    SensorStream(DeviceError),
    /// The robot's state query failed.
    #[error("the robot does not answer: {0}")]
    RobotSilent(DeviceError),
}

impl CellError {
    /// A device error in the words of the command it failed.
    pub fn device(what: impl Into<String>, source: DeviceError) -> Self {
        Self::Device {
            what: what.into(),
            source,
        }
    }
}
