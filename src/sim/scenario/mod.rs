//! Scenario files (TOML): everything the simulator needs — the robot, the
//! tools as assumed and as they really are, the sensor, the laser and beam
//! analyzer, the workpieces, the noise, a seed for every random draw. The
//! format is documented in `docs/scenarios.md`. An error names the line, the
//! key and what was expected, then the file.
//!
//! By job: `spec` (the types a validated scenario holds), `file` (the file
//! format as serde reads it), `parse` (reading, and the errors that name the
//! line and key), `validate` and `workpieces` (the checks), `shipped` (the
//! scenarios built into the binary), `overrides` (typed changes for tests and
//! sweeps: the noise, without editing TOML text), `write` (a scenario back
//! as text that reads back to the same cell).

use std::path::Path;

use crate::files::input::{MAX_INPUT_BYTES, read_text_limited};

mod file;
mod overrides;
mod parse;
mod shipped;
mod spec;
mod validate;
mod workpieces;
mod write;

pub use overrides::NoiseOverride;
pub use parse::ScenarioError;
pub use shipped::SHIPPED;
pub use spec::{
    AnalyzerSetup, LaserSetup, Noise, NoisePreset, RobotSetup, Scenario, SensorSetup, StartPoses,
    ToolTruth,
};
pub use write::ScenarioWriteError;

impl Scenario {
    /// Load and validate a scenario file.
    ///
    /// # Errors
    /// Unreadable file; syntax; a missing, unknown or ill-typed key; a value
    /// out of range; a degenerate frame; an unknown workpiece kind.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text =
            read_text_limited(path, MAX_INPUT_BYTES).map_err(|source| ScenarioError::Io {
                path: path.display().to_string(),
                source,
            })?;
        Self::from_str_at(&text, &path.display().to_string(), path.parent())
    }
}
