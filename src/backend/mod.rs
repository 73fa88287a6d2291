//! The backend: the cell's device traits, the safety guard, the procedures
//! (calibrations, teaching, replay) and the thread that owns the cell.
//! Procedures are generic over the traits; none knows whether the cell is simulated.

pub mod cell;
pub mod center;
pub mod devices;
pub mod focus;
pub mod guard;
pub mod motion;
pub mod procedure;
pub mod serial;
pub mod tcp;
pub mod teach;
pub mod thread;

pub use cell::{Cell, CellLayout, CellMode, CellTools, Clock, StopSignal, ToolKind};
pub use devices::{
    BeamAnalyzer, BeamMeasurement, DeviceError, Laser, MoveRequest, Robot, SeamPoint, SeamReading,
    SeamSensor,
};
pub use procedure::{ProcedureContext, ProcedureError, ProcedureEvent};
