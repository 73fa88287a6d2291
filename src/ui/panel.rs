//! What a panel is to the rest of the GUI: its identity in the navigation
//! ([`Panel`]) and what it gets each frame ([`PanelContext`]: the live
//! state, the preferences, the palette, the action queue, the dialogs).

use serde::{Deserialize, Serialize};

use super::actions::Action;
use super::dialogs::Dialogs;
use super::live::LiveState;
use super::prefs::Preferences;
use super::theme::Palette;
use crate::backend::devices::MotionKind;
use crate::geometry::Location;
use crate::model::ToolKind;
use crate::runtime::{Command, Level};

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

    /// The operator's move, the one way every panel moves the robot to a
    /// pose: `note` to the log, the `tool` made active first when another is
    /// (none: the active tool's TCP), then a move of `kind` at the pendant's
    /// speed (the runtime plans a joint move's configuration,
    /// `backend::motion::operator_move`).
    pub fn move_to(
        &mut self,
        tool: Option<ToolKind>,
        target: Location,
        kind: MotionKind,
        note: impl Into<String>,
    ) {
        self.act(Action::Note(Level::Info, note.into()));
        if let Some(tool) = tool
            && self
                .live
                .snapshot
                .as_ref()
                .is_some_and(|s| s.tool_kind != tool)
        {
            self.act(Action::Send(Command::SelectTool(tool)));
        }
        self.act(Action::Send(Command::MoveTo {
            target,
            speed_mm_s: self.prefs.speed_mm_s,
            kind,
        }));
    }
}
