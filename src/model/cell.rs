//! The cell as described to every layer: where things are (the operator's
//! layout), the tool table, the guard's limits, simulator or hardware, and
//! the whole description a serial cell is opened with.

use serde::{Deserialize, Serialize};

pub use super::keepout::{KeepOut, KeepOutShape, ToolBody};
use crate::geometry::{Location, RobotModel};

/// Where things are, as an operator would tell the procedures (SPEC §2: the
/// operator positions the robot; headless runs take these from the scenario).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CellLayout {
    /// Assumed sensor TCP over the calibration seam, xs along it (world).
    pub calibration_start: Option<Location>,
    /// Assumed laser focus over the beam analyzer's measurement plane (world).
    pub focus_start: Option<Location>,
    /// Assumed sensor TCP at the start of the seam to teach, xs along it (world).
    pub teach_start: Option<Location>,
    /// The beam analyzer's measurement plane (z = 0 of this frame), as installed.
    pub analyzer_plane: Option<Location>,
}

/// The tool definitions the controller holds (assumed until calibrated).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellTools {
    /// The seam sensor's TCP on the flange.
    pub sensor: Location,
    /// The laser focus on the flange.
    pub laser: Location,
}

/// Which of the two tools.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ToolKind {
    /// The seam sensor's TCP.
    Sensor,
    /// The laser focus.
    Laser,
}

impl CellTools {
    /// The tool of the given kind.
    #[must_use]
    pub fn get(&self, kind: ToolKind) -> Location {
        match kind {
            ToolKind::Sensor => self.sensor,
            ToolKind::Laser => self.laser,
        }
    }
}

impl CellMode {
    /// The cell's name in reports, records and files: the scenario or the port.
    #[must_use]
    pub fn cell_name(&self) -> String {
        match self {
            Self::Simulator { scenario } => scenario.clone(),
            Self::Hardware { port } => port.clone(),
        }
    }
}

/// Simulator or hardware, for the top bar and the reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum CellMode {
    /// The built-in simulator on a scenario.
    Simulator {
        /// The scenario's name (or file).
        scenario: String,
    },
    /// The real cell over serial lines.
    Hardware {
        /// The controller's port.
        port: String,
    },
}

/// How far the tool bodies stay from the cell's parts unless the cell file
/// says otherwise (mm): more than the PC's uncertainty of where a body is
/// (an uncalibrated tool is off by about a millimetre, SPEC §2.1).
pub const DEFAULT_KEEP_OUT_CLEARANCE_MM: f64 = 2.0;

/// The limits the guard enforces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SafetyLimits {
    /// Lower corner of the TCP workspace box (world, mm).
    pub workspace_min_mm: [f64; 3],
    /// Upper corner of the TCP workspace box (world, mm).
    pub workspace_max_mm: [f64; 3],
    /// Highest Cartesian TCP speed (mm/s): 250 while anyone may be in the cell.
    pub max_speed_mm_s: f64,
    /// Longest straight step of an automatic or guided move (mm).
    pub max_auto_step_mm: f64,
    /// Largest reorientation of an automatic or guided move (deg).
    pub max_auto_rotation_deg: f64,
    /// Spacing of the reachability samples along a straight line (mm).
    pub path_check_step_mm: f64,
    /// Largest joint change between two path samples before the line is
    /// judged to pass a singularity or change configuration (deg).
    pub max_joint_jump_deg: f64,
    /// The bodies on the flange the guard keeps out of the parts.
    pub tool_bodies: Vec<ToolBody>,
    /// The parts of the cell no tool body may enter (the controller knows
    /// none of them: the PC checks every sweep).
    pub keep_out: Vec<KeepOut>,
    /// How far every tool body stays from every part (mm).
    pub keep_out_clearance_mm: f64,
}

impl Default for SafetyLimits {
    fn default() -> Self {
        Self {
            workspace_min_mm: [-1000.0, -1000.0, -700.0],
            workspace_max_mm: [1000.0, 1000.0, 1100.0],
            max_speed_mm_s: 250.0,
            max_auto_step_mm: 60.0,
            max_auto_rotation_deg: 45.0,
            path_check_step_mm: 5.0,
            max_joint_jump_deg: 30.0,
            tool_bodies: Vec::new(),
            keep_out: Vec::new(),
            keep_out_clearance_mm: DEFAULT_KEEP_OUT_CLEARANCE_MM,
        }
    }
}

/// Everything the PC must be told about a cell it did not simulate: the
/// robot's kinematic model, the guard's limits, the tools the controller
/// holds (assumed until calibrated) and the operator's layout. A scenario
/// describes its cell with one of these; a real cell's comes from the
/// integrator's files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellDescription {
    /// The robot's kinematic model.
    pub model: RobotModel,
    /// The guard's limits.
    pub safety: SafetyLimits,
    /// The tool table.
    pub tools: CellTools,
    /// Where things are.
    pub layout: CellLayout,
}

impl Default for CellDescription {
    /// An RX90 with the default limits, both tools at the flange and no
    /// layout: what a cell is until its description is known (the serial
    /// cell then reads the tools the controller holds).
    fn default() -> Self {
        Self {
            model: RobotModel::rx90(),
            safety: SafetyLimits::default(),
            tools: CellTools {
                sensor: Location::identity(),
                laser: Location::identity(),
            },
            layout: CellLayout::default(),
        }
    }
}
