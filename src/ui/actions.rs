//! What the operator asked for this frame, as values. Panels push
//! [`Action`]s; the application carries them out in one place after the
//! frame ([`super::SeamPilotApp`]), turning them into backend
//! [`Command`]s — so no widget talks to the cell itself.

use super::panel::Panel;
use crate::runtime::{CellConfig, Command, JogFrame, Level};
use crate::serial::SerialConfig;
use crate::sim::{Scenario, TimeMode};

use super::prefs::ScenarioRef;

/// One thing the operator asked for.
#[derive(Debug)]
pub enum Action {
    /// Send a command to the backend.
    Send(Command),
    /// STOP: halt the cell now, discard queued motion.
    Stop,
    /// A hold-to-jog button is held: keep the robot moving (paced by the app).
    HoldJog(HoldJog),
    /// The hold-to-jog button was released: halt.
    ReleaseJog,
    /// Open a cell.
    Connect(ConnectRequest),
    /// A line for the log from the GUI itself.
    Note(Level, String),
    /// Show a panel.
    Show(Panel),
    /// A calibration was accepted (its tool file saved): archive it in the
    /// calibration history, with the run's whole report (its raw data).
    Archive(Box<crate::files::tool::ToolFile>, Box<serde_json::Value>),
}

/// A continuous jog: one axis, one direction, while the button is held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoldJog {
    /// World or tool axes.
    pub frame: JogFrame,
    /// 0–5: x, y, z, rx, ry, rz.
    pub axis: usize,
    /// +1 or −1.
    pub direction: f64,
    /// TCP speed (mm/s).
    pub speed_mm_s: f64,
}

/// Period of the small jogs a held button sends (s).
pub const HOLD_PERIOD_S: f64 = 0.05;

impl HoldJog {
    /// The step of one small jog: the distance covered in one period at the
    /// speed (mm), or for rotations a fifth of the speed in °/s (deg).
    #[must_use]
    pub fn step(&self) -> f64 {
        let per_s = if self.axis < 3 {
            self.speed_mm_s
        } else {
            self.speed_mm_s / 5.0
        };
        self.direction.signum() * per_s * HOLD_PERIOD_S
    }

    /// The jog command for one period.
    #[must_use]
    pub fn command(&self) -> Command {
        Command::Jog {
            frame: self.frame,
            axis: self.axis,
            step: self.step(),
            speed_mm_s: self.speed_mm_s,
        }
    }
}

/// Which cell to open, as the connection panel says it.
#[derive(Clone, Debug, PartialEq)]
pub enum ConnectRequest {
    /// The simulator on a scenario.
    Simulator(ScenarioRef),
    /// The real cell on a serial port.
    Serial {
        /// The controller's port.
        port: String,
        /// Baud rate.
        baud: u32,
        /// The beam analyzer's port (its own line, same baud); empty: none.
        analyzer_port: String,
        /// The cell described by a scenario file (robot model, safety
        /// limits, assumed tools, start poses; no truth), else the defaults.
        description: Option<ScenarioRef>,
    },
}

impl std::fmt::Display for ConnectRequest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Simulator(s) => write!(f, "the simulator on {s}"),
            Self::Serial { port, baud, .. } => write!(f, "{port} at {baud} baud"),
        }
    }
}

/// A connection that cannot be requested.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConnectError {
    /// The scenario does not load.
    #[error("the scenario does not load: {0}")]
    Scenario(#[from] crate::sim::ScenarioError),
    /// No port was given.
    #[error("give the controller's serial port (e.g. /dev/ttyUSB0 or COM3)")]
    NoPort,
}

/// Load a scenario reference.
///
/// # Errors
/// The scenario's own error (file, line, key).
pub fn load_scenario(r: &ScenarioRef) -> Result<Scenario, crate::sim::ScenarioError> {
    match r {
        ScenarioRef::Shipped(name) => Scenario::shipped(name),
        ScenarioRef::File(path) => Scenario::from_file(path),
    }
}

/// The backend configuration for a request. This is the one place the GUI
/// turns a connection request into a cell. A serial cell is described by a
/// scenario file when the operator chose one (its robot model, safety
/// limits, assumed tools and start poses — what `--scenario` with `--port`
/// does on the command line), else as [`SerialConfig::new`] does (an RX90,
/// the default safety limits, both tools at the flange, no start poses);
/// whether the port opens is the backend's answer (`Disconnected` with the
/// reason, naming the port).
///
/// # Errors
/// A scenario that does not load; a serial request without a port.
pub fn cell_config(req: &ConnectRequest, time: TimeMode) -> Result<CellConfig, ConnectError> {
    match req {
        ConnectRequest::Simulator(r) => Ok(CellConfig::Simulator {
            scenario: Box::new(load_scenario(r)?),
            time,
        }),
        ConnectRequest::Serial {
            port,
            baud,
            analyzer_port,
            description,
        } => {
            let port = port.trim();
            if port.is_empty() {
                return Err(ConnectError::NoPort);
            }
            let mut cfg = match description {
                Some(r) => SerialConfig::describing(port, load_scenario(r)?.description()),
                None => SerialConfig::new(port),
            };
            cfg.baud = *baud;
            let analyzer = analyzer_port.trim();
            if !analyzer.is_empty() {
                cfg.analyzer_port = Some(analyzer.to_owned());
                cfg.analyzer_baud = *baud;
            }
            Ok(CellConfig::Serial(Box::new(cfg)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hold_jog_steps_cover_one_period_at_the_speed() {
        let h = HoldJog {
            frame: JogFrame::World,
            axis: 1,
            direction: -1.0,
            speed_mm_s: 40.0,
        };
        assert!((h.step() + 2.0).abs() < 1e-12);
        let r = HoldJog { axis: 4, ..h };
        assert!((r.step() + 0.4).abs() < 1e-12);
    }

    #[test]
    fn requests_resolve_to_configs_or_clear_errors() {
        let paper = ConnectRequest::Simulator(ScenarioRef::default());
        assert!(matches!(
            cell_config(&paper, TimeMode::Virtual),
            Ok(CellConfig::Simulator { .. })
        ));
        let missing = ConnectRequest::Simulator(ScenarioRef::File("/nonexistent/cell.toml".into()));
        let e = cell_config(&missing, TimeMode::Virtual).expect_err("no file");
        assert!(e.to_string().contains("/nonexistent/cell.toml"), "{e}");
        let serial = ConnectRequest::Serial {
            port: "/dev/ttyUSB0".into(),
            baud: 115_200,
            analyzer_port: String::new(),
            description: None,
        };
        match cell_config(&serial, TimeMode::Virtual) {
            Ok(CellConfig::Serial(cfg)) => {
                assert_eq!((cfg.port.as_str(), cfg.baud), ("/dev/ttyUSB0", 115_200));
                assert_eq!(cfg.analyzer_port, None);
                assert!(cfg.cell.layout.calibration_start.is_none());
            }
            other => panic!("{other:?}"),
        }
        // Described by the paper's scenario, with the analyzer on its line.
        let described = ConnectRequest::Serial {
            port: "/dev/ttyUSB0".into(),
            baud: 57_600,
            analyzer_port: " /dev/ttyUSB1".into(),
            description: Some(ScenarioRef::default()),
        };
        let paper = crate::sim::Scenario::paper().expect("shipped");
        match cell_config(&described, TimeMode::Virtual) {
            Ok(CellConfig::Serial(cfg)) => {
                assert_eq!(cfg.analyzer_port.as_deref(), Some("/dev/ttyUSB1"));
                assert_eq!((cfg.baud, cfg.analyzer_baud), (57_600, 57_600));
                assert_eq!(cfg.cell.tools.sensor, paper.sensor_tool.assumed);
                assert_eq!(cfg.cell.layout, crate::sim::layout_of(&paper));
            }
            other => panic!("{other:?}"),
        }
        let bad = ConnectRequest::Serial {
            port: "/dev/ttyUSB0".into(),
            baud: 57_600,
            analyzer_port: String::new(),
            description: Some(ScenarioRef::File("/nonexistent/cell.toml".into())),
        };
        let e = cell_config(&bad, TimeMode::Virtual).expect_err("no file");
        assert!(e.to_string().contains("/nonexistent/cell.toml"), "{e}");
        let padded = ConnectRequest::Serial {
            port: " /dev/ttyS1 ".into(),
            baud: 9600,
            analyzer_port: String::new(),
            description: None,
        };
        assert!(matches!(
            cell_config(&padded, TimeMode::Virtual),
            Ok(CellConfig::Serial(c)) if c.port == "/dev/ttyS1" && c.baud == 9600
        ));
        let empty = ConnectRequest::Serial {
            port: " ".into(),
            baud: 9600,
            analyzer_port: String::new(),
            description: None,
        };
        assert!(matches!(
            cell_config(&empty, TimeMode::Virtual),
            Err(ConnectError::NoPort)
        ));
    }
}
