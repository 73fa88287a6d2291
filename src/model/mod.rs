//! The model: the data every layer speaks, at the bottom of the crate above
//! `geometry`. Files read and write it, the backend computes with it, the
//! simulator and the serial cell describe themselves with it. It names no
//! other layer (see `docs/architecture.md`).

pub mod caustic;
pub mod cell;
pub mod keepout;
pub mod named;
pub mod seam;
pub mod timing;

pub use caustic::{CausticAxes, CausticFit};
pub use cell::{CellDescription, CellLayout, CellMode, CellTools, SafetyLimits, ToolKind};
pub use keepout::{KeepOut, KeepOutShape, ToolBody};
pub use seam::{SeamPoint, TeachEnd};
