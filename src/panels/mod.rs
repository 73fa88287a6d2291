//! What the operator sees: one panel a file, each a struct with a `ui`
//! method that reads the live state and pushes [`Action`]s.
//!
//! The frame around them — top bar, side navigation, getting-started strip
//! and status strip — lives here too. A new panel is one file and one
//! [`Panel`] variant: the compiler then points at the few `match`es that
//! must name it (its title, its place in the navigation, its `ui` call).

pub mod connection;
pub mod focus_wizard;
pub mod getting_started;
pub mod history;
pub mod log;
pub mod nav;
pub mod path_plots;
pub mod pendant;
pub mod replay;
pub mod status_strip;
pub mod tcp_wizard;
pub mod teach;
pub mod tools;
pub mod top_bar;
pub mod wizard;

use serde::{Deserialize, Serialize};

use crate::app::actions::Action;
use crate::app::dialogs::Dialogs;
use crate::app::live::LiveState;
use crate::app::prefs::Preferences;
use crate::app::theme::Palette;

/// The panels of the side navigation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Panel {
    /// Choose and open the cell.
    Connection,
    /// Jog, move, watch the sensor.
    #[default]
    Pendant,
    /// The sensor TCP calibration wizard.
    TcpWizard,
    /// The laser-focus calibration wizard.
    FocusWizard,
    /// Teach the seam (paper §4, Fig. 6a).
    Teach,
    /// Replay and verify a taught path (Fig. 6b).
    Replay,
    /// Tool definitions.
    Tools,
    /// Every accepted calibration over time.
    History,
    /// Every event and error.
    Log,
}

impl Panel {
    /// The navigation's order.
    pub const ALL: [Panel; 9] = [
        Self::Connection,
        Self::Pendant,
        Self::TcpWizard,
        Self::FocusWizard,
        Self::Teach,
        Self::Replay,
        Self::Tools,
        Self::History,
        Self::Log,
    ];

    /// The navigation label.
    #[must_use]
    pub fn title(self) -> &'static str {
        match self {
            Self::Connection => "Connection",
            Self::Pendant => "Pendant",
            Self::TcpWizard => "Sensor TCP",
            Self::FocusWizard => "Laser focus",
            Self::Teach => "Teach",
            Self::Replay => "Replay",
            Self::Tools => "Tools",
            Self::History => "History",
            Self::Log => "Log",
        }
    }

    /// One line on what the panel is for (navigation tooltip).
    #[must_use]
    pub fn purpose(self) -> &'static str {
        match self {
            Self::Connection => "Open the simulator or the real cell",
            Self::Pendant => "Jog the robot, move to a location, watch the sensor",
            Self::TcpWizard => "Calibrate the seam sensor's TCP on the calibration plates",
            Self::FocusWizard => "Calibrate the laser focus with the beam analyzer",
            Self::Teach => "Follow the seam with the sensor and store it in 6-D, with live plots",
            Self::Replay => "Run a taught path and check every location against ±ε",
            Self::Tools => "Sensor and laser tool definitions: view, edit, load, save",
            Self::History => "Every accepted calibration of each tool over time, with its drift",
            Self::Log => "Every event and error, filterable, saved on request",
        }
    }

    /// The file-name stem of the panel's screenshot.
    #[must_use]
    pub fn slug(self) -> &'static str {
        match self {
            Self::Connection => "connection",
            Self::Pendant => "pendant",
            Self::TcpWizard => "tcp-wizard",
            Self::FocusWizard => "focus-wizard",
            Self::Teach => "teach",
            Self::Replay => "replay",
            Self::Tools => "tools",
            Self::History => "history",
            Self::Log => "log",
        }
    }
}

/// What a panel gets each frame.
pub struct PanelContext<'a> {
    /// The cell as the GUI knows it.
    pub live: &'a LiveState,
    /// The operator's preferences (panels may change them).
    pub prefs: &'a mut Preferences,
    /// The current theme's colours.
    pub palette: Palette,
    /// Where the panel's requests go.
    pub actions: &'a mut Vec<Action>,
    /// Native file dialogs.
    pub dialogs: &'a mut Dialogs,
}

impl PanelContext<'_> {
    /// Ask for something.
    pub fn act(&mut self, action: Action) {
        self.actions.push(action);
    }
}

/// The state of every panel (what the operator typed and chose; not persisted
/// unless it is in the preferences).
#[derive(Debug, Default)]
pub struct Panels {
    /// The connection panel.
    pub connection: connection::ConnectionPanel,
    /// The pendant.
    pub pendant: pendant::PendantPanel,
    /// The sensor TCP wizard.
    pub tcp_wizard: tcp_wizard::TcpWizardPanel,
    /// The laser-focus wizard.
    pub focus_wizard: focus_wizard::FocusWizardPanel,
    /// The teach panel.
    pub teach: teach::TeachPanel,
    /// The replay panel.
    pub replay: replay::ReplayPanel,
    /// The tools panel.
    pub tools: tools::ToolsPanel,
    /// The calibration history.
    pub history: history::HistoryPanel,
    /// The log panel.
    pub log: log::LogPanel,
}

impl Panels {
    /// Every panel in its first state; `list_ports` lets the connection panel
    /// list the system's serial ports when it first shows.
    #[must_use]
    pub fn new(list_ports: bool) -> Self {
        Self {
            connection: connection::ConnectionPanel::new(list_ports),
            // Reading the data folder is looking at the machine, as listing ports is.
            history: history::HistoryPanel::new(list_ports),
            ..Self::default()
        }
    }

    /// Show one panel in `ui`.
    pub fn ui(&mut self, panel: Panel, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        self.history.share(ui.ctx());
        match panel {
            Panel::Connection => self.connection.ui(ui, cx),
            Panel::Pendant => self.pendant.ui(ui, cx),
            Panel::TcpWizard => self.tcp_wizard.ui(ui, cx),
            Panel::FocusWizard => self.focus_wizard.ui(ui, cx),
            Panel::Teach => self.teach.ui(ui, cx),
            Panel::Replay => self.replay.ui(ui, cx, &self.teach),
            Panel::Tools => self.tools.ui(ui, cx),
            Panel::History => self.history.ui(ui, cx),
            Panel::Log => self.log.ui(ui, cx),
        }
    }
}
