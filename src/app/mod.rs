//! The shell: the operator application, an [`eframe::App`] over the
//! runtime thread, and the screenshot renders. It is the top of the GUI: it
//! uses the panels and the context layer (`crate::ui`) beneath them, and
//! nothing beneath names it.
//!
//! Each frame it drains the runtime's events under a time budget into the
//! [`LiveState`], lets the panels draw and collect the operator's
//! [`Action`]s, and then carries those out in one place
//! ([`SeamPilotApp::dispatch`]) — the only code that sends commands to the
//! backend. It never waits for the cell. Preferences persist through
//! eframe's storage; live data does not.

pub mod screenshots;
pub mod wizard_shots;

use std::time::{Duration, Instant};

use egui::{Key, Modifiers};

use crate::panels::Panels;
use crate::panels::getting_started::GettingStarted;
use crate::panels::nav::{self, Nav};
use crate::panels::status_strip::StatusStrip;
use crate::panels::top_bar::{self, TopBar};
use crate::runtime::{Backend, Command, Level};
use crate::sim::TimeMode;
use crate::ui::actions::{Action, ConnectRequest, HoldJog};
use crate::ui::dialogs::Dialogs;
use crate::ui::live::{Link, LiveState, Source, TimeSource};
use crate::ui::prefs::Preferences;
use crate::ui::theme::{Palette, ThemeChoice};
use crate::ui::{Panel, PanelContext};

/// How long a frame may spend draining backend events.
pub const EVENT_BUDGET: Duration = Duration::from_millis(2);

/// How the application starts.
#[derive(Clone, Debug)]
pub struct AppOptions {
    /// Simulator time: real for the operator, virtual for tests and screenshots.
    pub time: TimeMode,
    /// Where log time stamps come from.
    pub clock: TimeSource,
    /// Connect to the preferred simulator scenario at start.
    pub connect_on_start: bool,
    /// Keep the 200 Hz sensor stream off (deterministic renders).
    pub sensor_stream: bool,
    /// List the system's serial ports when the connection panel first shows
    /// (off for renders that must look the same on every machine).
    pub list_ports: bool,
}

impl AppOptions {
    /// The operator's application: real time, connected at start.
    #[must_use]
    pub fn operator() -> Self {
        Self {
            time: TimeMode::Real { speed: 1.0 },
            clock: TimeSource::System,
            connect_on_start: true,
            sensor_stream: true,
            list_ports: true,
        }
    }

    /// Tests: virtual time (moves are instant), fixed time stamps.
    #[must_use]
    pub fn headless() -> Self {
        Self {
            time: TimeMode::Virtual,
            clock: TimeSource::Fixed {
                start_unix_s: 1_797_238_800.0, // 2026-12-14T09:00:00Z
            },
            connect_on_start: true,
            sensor_stream: true,
            list_ports: true,
        }
    }
}

/// The seampilot application.
pub struct SeamPilotApp {
    prefs: Preferences,
    live: LiveState,
    backend: Backend,
    options: AppOptions,
    panels: Panels,
    actions: Vec<Action>,
    dialogs: Dialogs,
    applied_theme: Option<ThemeChoice>,
    holding: bool,
}

impl std::fmt::Debug for SeamPilotApp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SeamPilotApp")
            .field("prefs", &self.prefs)
            .finish_non_exhaustive()
    }
}

impl SeamPilotApp {
    /// Start the application: the runtime thread (which wakes `ctx` on every
    /// event), the preferences from `storage`, and — if asked — the
    /// connection to the preferred simulator scenario.
    #[must_use]
    pub fn new(
        ctx: &egui::Context,
        storage: Option<&dyn eframe::Storage>,
        options: AppOptions,
    ) -> Self {
        let wake_ctx = ctx.clone();
        let backend = Backend::spawn(Box::new(move || wake_ctx.request_repaint()));
        let prefs = Preferences::load(storage);
        let mut app = Self {
            prefs,
            live: LiveState::new(options.clock),
            backend,
            panels: Panels::new(options.list_ports),
            actions: Vec::new(),
            dialogs: Dialogs::default(),
            applied_theme: None,
            holding: false,
            options,
        };
        if !app.options.sensor_stream {
            // Before the connection, so not a single reading is taken.
            app.dispatch(Action::Send(Command::StreamSensor(false)));
        }
        if app.options.connect_on_start {
            let r = ConnectRequest::Simulator(app.prefs.scenario.clone());
            app.dispatch(Action::Connect(r));
            if matches!(app.live.link, Link::Disconnected { .. }) {
                // The preferred scenario does not load any more: the paper's cell.
                app.prefs.scenario = crate::ui::prefs::ScenarioRef::default();
                app.dispatch(Action::Connect(ConnectRequest::Simulator(
                    app.prefs.scenario.clone(),
                )));
            }
        }
        app
    }

    /// The preferences (tests).
    #[must_use]
    pub fn prefs(&self) -> &Preferences {
        &self.prefs
    }

    /// The preferences, to change (tests, screenshots).
    pub fn prefs_mut(&mut self) -> &mut Preferences {
        &mut self.prefs
    }

    /// The live state (tests).
    #[must_use]
    pub fn live(&self) -> &LiveState {
        &self.live
    }

    /// The live state, to change (screenshots, benchmarks: injected sensor history).
    pub fn live_mut(&mut self) -> &mut LiveState {
        &mut self.live
    }

    /// The panels' state (tests, screenshots).
    #[must_use]
    pub fn panels(&self) -> &Panels {
        &self.panels
    }

    /// The panels' state, to change (screenshots).
    pub fn panels_mut(&mut self) -> &mut Panels {
        &mut self.panels
    }

    /// The file dialogs, to answer one without opening it (tests).
    pub fn dialogs_mut(&mut self) -> &mut Dialogs {
        &mut self.dialogs
    }

    /// The backend handle (tests).
    #[must_use]
    pub fn backend(&self) -> &Backend {
        &self.backend
    }

    /// Write the preferences to eframe storage.
    pub fn save_prefs(&self, storage: &mut dyn eframe::Storage) {
        self.prefs.save(storage);
    }

    /// Drain backend events for at most `budget`; true if some were left.
    pub fn drain_events(&mut self, budget: Duration) -> bool {
        let start = Instant::now();
        while let Some(e) = self.backend.try_recv() {
            self.live.apply(e);
            if start.elapsed() >= budget {
                return true;
            }
        }
        false
    }

    /// Carry out one action. The only place commands reach the backend.
    pub fn dispatch(&mut self, action: Action) {
        match action {
            Action::Send(cmd) => {
                if let (Command::Confirm(_), Some(p)) = (&cmd, &mut self.live.procedure) {
                    // Answered once; the question goes away at once.
                    p.awaiting = None;
                }
                self.send(cmd);
            }
            Action::Stop => {
                self.backend.stop();
                self.holding = false;
                self.live
                    .log(Level::Warning, Source::Operator, "STOP pressed");
            }
            Action::HoldJog(h) => self.hold_jog(h),
            Action::ReleaseJog => {
                if std::mem::take(&mut self.holding) {
                    self.live.expect_jog_release = true;
                    self.backend.stop();
                }
            }
            Action::Connect(req) => {
                match crate::ui::actions::cell_config(&req, self.options.time) {
                    Ok(cfg) => {
                        self.live
                            .log(Level::Info, Source::Operator, format!("connect to {req}"));
                        self.live.link = Link::Connecting {
                            what: req.to_string(),
                        };
                        self.live.connect_error = None;
                        self.send(Command::Connect(cfg));
                    }
                    Err(e) => {
                        self.live.log(
                            Level::Error,
                            Source::Operator,
                            format!("cannot connect to {req}: {e}"),
                        );
                        self.live.connect_error = Some(e.to_string());
                    }
                }
            }
            Action::Note(level, message) => self.live.log(level, Source::Operator, message),
            Action::Show(panel) => self.prefs.panel = panel,
            Action::Archive(tool, report) => {
                // Only where the app may look at the machine (not in renders and tests).
                if self.options.list_ports {
                    match crate::files::history::archive_tool(&tool, *report) {
                        Ok(Some((path, _))) => self.live.log(
                            Level::Info,
                            Source::Operator,
                            format!("calibration archived: {}", path.display()),
                        ),
                        Ok(None) => {}
                        Err(e) => self.live.log(Level::Error, Source::Operator, e.to_string()),
                    }
                    self.panels.history.reload();
                }
            }
        }
    }

    fn send(&mut self, cmd: Command) {
        if self.backend.send(cmd).is_err() {
            let why = if self.backend.is_alive() {
                "the backend's command queue is full; the command was not sent"
            } else {
                "the runtime thread is not running; restart seampilot"
            };
            self.live.log(Level::Error, Source::Cell, why);
        }
    }

    /// Keep a held jog going: at most one small jog queued behind the one
    /// that runs, so the motion is continuous and stops within two small
    /// steps of a release or a frozen window.
    fn hold_jog(&mut self, h: HoldJog) {
        if self.live.can_jog().is_err() {
            return;
        }
        self.holding = true;
        if self.backend.pending_commands() < 2 {
            self.send(h.command());
        }
    }

    /// STOP from the keyboard: Esc always, Space when no text field has the
    /// keyboard. The keys are consumed before any widget sees them.
    fn keyboard_stop(&mut self, ctx: &egui::Context) {
        let esc = ctx.input_mut(|i| i.consume_key(Modifiers::NONE, Key::Escape));
        let space = !ctx.egui_wants_keyboard_input()
            && ctx.input_mut(|i| i.consume_key(Modifiers::NONE, Key::Space));
        if esc || space {
            self.dispatch(Action::Stop);
        }
    }

    /// Draw one frame (the body of [`eframe::App::ui`]).
    pub fn frame(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        if self.applied_theme != Some(self.prefs.theme) {
            crate::ui::theme::apply(&ctx, self.prefs.theme);
            self.applied_theme = Some(self.prefs.theme);
        }
        self.keyboard_stop(&ctx);
        if self.drain_events(EVENT_BUDGET) {
            ctx.request_repaint();
        }
        self.dialogs.poll();
        if self.prefs.panel == Panel::Log {
            self.live.unread_errors = 0;
        }
        let palette = Palette::of(self.prefs.theme);
        let mut actions = std::mem::take(&mut self.actions);
        {
            let Self {
                prefs,
                live,
                panels,
                dialogs,
                ..
            } = self;
            let mut cx = PanelContext {
                live,
                prefs,
                palette,
                actions: &mut actions,
                dialogs,
            };
            egui::Panel::top("top-bar")
                .exact_size(top_bar::HEIGHT)
                .frame(
                    egui::Frame::new()
                        .fill(palette.bar)
                        .inner_margin(egui::Margin::symmetric(12, 6)),
                )
                .show(ui, |ui| TopBar.ui(ui, &mut cx));
            egui::Panel::bottom("status-strip")
                .exact_size(28.0)
                .show(ui, |ui| StatusStrip.ui(ui, &mut cx));
            egui::Panel::left("nav")
                .exact_size(nav::WIDTH)
                .resizable(false)
                .show(ui, |ui| Nav.ui(ui, &mut cx));
            if cx.prefs.show_guide {
                egui::Panel::top("guide")
                    .frame(
                        egui::Frame::new()
                            .fill(ui.visuals().panel_fill)
                            .inner_margin(egui::Margin {
                                left: 10,
                                right: 10,
                                top: 8,
                                bottom: 0,
                            }),
                    )
                    .show(ui, |ui| GettingStarted.ui(ui, &mut cx));
            }
            let panel = cx.prefs.panel;
            egui::CentralPanel::default()
                .frame(egui::Frame::central_panel(ui.style()).inner_margin(egui::Margin::same(10)))
                .show(ui, |ui| panels.ui(panel, ui, &mut cx));
        }
        for a in actions.drain(..) {
            self.dispatch(a);
        }
        self.actions = actions;
        if self.live.connection().is_some() {
            // Clocks and rates on screen move even when no event arrives.
            ctx.request_repaint_after(Duration::from_millis(250));
        }
    }
}

impl eframe::App for SeamPilotApp {
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        // Also while the window is hidden, so the reliable channel never piles up.
        if self.drain_events(EVENT_BUDGET) {
            ctx.request_repaint();
        }
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frame(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.save_prefs(storage);
    }

    fn on_exit(&mut self) {
        // Leave the cell halted.
        self.backend.stop();
    }
}

/// Open the operator application (the binary's default with no subcommand):
/// connected to the simulator on the paper's cell, in real time.
///
/// # Errors
/// The window could not be opened (no display, no graphics).
pub fn run() -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("seampilot")
            .with_inner_size([1366.0, 768.0])
            .with_min_inner_size([1100.0, 680.0]),
        ..Default::default()
    };
    eframe::run_native(
        "seampilot",
        options,
        Box::new(|cc| {
            Ok(Box::new(SeamPilotApp::new(
                &cc.egui_ctx,
                cc.storage,
                AppOptions::operator(),
            )))
        }),
    )
    .map_err(|e| anyhow::anyhow!("the window could not be opened: {e}"))
}
