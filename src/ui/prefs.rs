//! Operator preferences: what persists between sessions through eframe's
//! storage (the panel, the theme, the last scenario or serial port, the plot
//! windows, the pendant's settings). Live data — the connection, readings,
//! the log — never persists. Every field has a default, so a preferences file
//! from an older or newer version still loads.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::panel::Panel;
use super::theme::ThemeChoice;
use crate::backend::cell::ToolKind;
use crate::backend::teach::TeachMethod;
use crate::runtime::JogFrame;

/// The key under which the preferences are stored.
pub const STORAGE_KEY: &str = "seampilot.preferences";

/// Which scenario the simulator runs.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ScenarioRef {
    /// A shipped scenario by file name (`paper.toml`).
    Shipped(String),
    /// A scenario file.
    File(PathBuf),
}

impl Default for ScenarioRef {
    fn default() -> Self {
        Self::Shipped("paper.toml".to_owned())
    }
}

impl std::fmt::Display for ScenarioRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Shipped(name) => write!(f, "{name} (shipped)"),
            Self::File(path) => write!(f, "{}", path.display()),
        }
    }
}

/// Simulator or serial line, as last chosen on the connection panel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum SourceKind {
    /// The built-in simulator.
    #[default]
    Simulator,
    /// The real cell on a serial port.
    Serial,
}

/// How the replay panel moves the robot along a path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ReplayMotion {
    /// A stop and a reading at each location (Fig. 6b).
    #[default]
    Stops,
    /// One continuous motion, every 200 Hz reading judged (issue 14).
    OnTheMove,
}

/// The operator's preferences.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Preferences {
    /// The panel shown.
    pub panel: Panel,
    /// Light or dark.
    pub theme: ThemeChoice,
    /// Show the getting-started strip (on until the operator hides it).
    pub show_guide: bool,
    /// The last simulator scenario.
    pub scenario: ScenarioRef,
    /// Simulator or serial, last chosen.
    pub source: SourceKind,
    /// The last serial port.
    pub port: String,
    /// The last baud rate.
    pub baud: u32,
    /// The last beam analyzer port (empty: none).
    pub analyzer_port: String,
    /// Describe a serial cell with the chosen scenario (model, limits,
    /// assumed tools, start poses).
    pub describe_serial_with_scenario: bool,
    /// Time window of the live sensor strip chart (s).
    pub sensor_window_s: f64,
    /// Jog frame.
    pub jog_frame: JogFrame,
    /// Jog step, index into the pendant's step table.
    pub jog_step: usize,
    /// Hold-to-jog (continuous) instead of one step per press.
    pub jog_continuous: bool,
    /// Speed override for jogs and moves (mm/s), capped at the guard's limit.
    pub speed_mm_s: f64,
    /// Teach panel: the method.
    pub teach_method: TeachMethod,
    /// Teach panel: the step Δ (mm).
    pub teach_step_mm: f64,
    /// Teaching on the move: the speed along the seam (mm/s).
    pub teach_speed_mm_s: f64,
    /// The sensor's clock against the controller's, as last calibrated
    /// (teaching on the move pairs its readings with it); `None`: not yet.
    pub sensor_clock: Option<crate::model::timing::SensorClock>,
    /// Replay panel: stop at each location, or follow the path without
    /// stopping (sensor tool) at the teach-on-the-move speed.
    pub replay_motion: ReplayMotion,
    /// Where taught paths (and the journals of running teaches) are saved;
    /// `None`: `paths` in seampilot's data folder (on Linux
    /// `~/.local/share/seampilot/paths`), else `seampilot-paths` here.
    pub paths_dir: Option<PathBuf>,
    /// Replay panel: the tool whose TCP visits the locations.
    pub replay_tool: ToolKind,
}

impl Default for Preferences {
    fn default() -> Self {
        Self {
            panel: Panel::default(),
            theme: ThemeChoice::default(),
            show_guide: true,
            scenario: ScenarioRef::default(),
            source: SourceKind::default(),
            port: String::new(),
            baud: 115_200,
            analyzer_port: String::new(),
            describe_serial_with_scenario: true,
            sensor_window_s: 10.0,
            jog_frame: JogFrame::World,
            jog_step: 2,
            jog_continuous: false,
            speed_mm_s: 50.0,
            teach_method: TeachMethod::Best,
            teach_step_mm: 1.0,
            teach_speed_mm_s: 50.0,
            sensor_clock: None,
            replay_motion: ReplayMotion::Stops,
            paths_dir: None,
            replay_tool: ToolKind::Sensor,
        }
    }
}

impl Preferences {
    /// The folder for taught paths and teach journals.
    #[must_use]
    pub fn paths_folder(&self) -> PathBuf {
        self.paths_dir.clone().unwrap_or_else(|| {
            eframe::storage_dir("seampilot")
                .map_or_else(|| PathBuf::from("seampilot-paths"), |d| d.join("paths"))
        })
    }

    /// Load from eframe storage; defaults when absent or unreadable.
    #[must_use]
    pub fn load(storage: Option<&dyn eframe::Storage>) -> Self {
        storage
            .and_then(|s| eframe::get_value(s, STORAGE_KEY))
            .unwrap_or_default()
    }

    /// Save to eframe storage.
    pub fn save(&self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, STORAGE_KEY, self);
    }
}
