//! The backend: the cell's device traits, the safety guard, the procedures
//! (calibrations, teaching, replay) and the typed requests that start them.
//! Above it, `crate::runtime` owns a cell on a thread; below it, `crate::model`
//! holds the data every layer speaks.
//! Procedures are generic over the traits; none knows whether the cell is simulated.

pub mod calibration;
pub mod cell;
pub mod center;
pub mod devices;
pub mod focus;
pub mod guard;
pub mod motion;
pub mod procedure;
pub mod request;
pub mod tcp;
pub mod teach;
pub mod timing;
pub mod timing_cal;

pub use cell::{Cell, CellLayout, CellMode, CellTools, Clock, StopSignal, ToolKind};
pub use devices::{
    BeamAnalyzer, BeamMeasurement, DeviceError, Laser, MoveRequest, Robot, SeamPoint, SeamReading,
    SeamSensor,
};
pub use procedure::{ProcedureContext, ProcedureError, ProcedureEvent};
