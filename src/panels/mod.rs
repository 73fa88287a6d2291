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

pub use crate::ui::{Panel, PanelContext};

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
