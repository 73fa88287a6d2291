//! The skeleton every calibration wizard is: its steps as an enum
//! ([`WizardStep`], declared with [`wizard_steps!`]), the step shown and how
//! it follows the run ([`Nav`]), the operator's requests of a frame that
//! every wizard carries out alike ([`Do`], [`Wizard::carry_out`]), and the
//! frame — the stepper on the left, the shown step on the right.

use std::fmt::Debug;

use egui::{Align2, Color32, FontId, RichText, Sense, Ui, Vec2, vec2};

use super::accept::{Acceptance, CalibrationSpec};
use super::cards::go_to;
use super::preflight::PreflightLine;
use super::stepper::{StepItem, step_label, stepper};
use crate::geometry::Location;
use crate::runtime::{Command, Level, ProcedureRequest};
use crate::ui::actions::Action;
use crate::ui::panel::PanelContext;
use crate::ui::run::{PhaseKey, RunTracker};
use crate::ui::theme::Palette;
use crate::ui::widgets::card_sized;

/// A wizard's steps, in order: an enum whose variants are the steps.
pub trait WizardStep: Copy + PartialEq + Debug + 'static {
    /// Every step, top to bottom.
    const ALL: &'static [Self];

    /// Its title in the stepper.
    fn title(self) -> &'static str;

    /// Its place (0-based).
    fn index(self) -> usize {
        Self::ALL.iter().position(|s| *s == self).unwrap_or(0)
    }

    /// Its number as the operator reads it (1-based).
    fn number(self) -> usize {
        self.index() + 1
    }

    /// The first step.
    #[must_use]
    fn first() -> Self {
        Self::ALL[0]
    }

    /// The step after this one (the last stays the last).
    #[must_use]
    fn next(self) -> Self {
        Self::ALL.get(self.index() + 1).copied().unwrap_or(self)
    }

    /// The step before this one (the first stays the first).
    #[must_use]
    fn back(self) -> Self {
        self.index().checked_sub(1).map_or(self, |i| Self::ALL[i])
    }

    /// Its accessible name: "Step 2: Center on seam".
    fn label(self) -> String {
        step_label(self.number(), self.title())
    }
}

/// Declare a wizard's steps: the enum, its [`WizardStep`] impl and `STEPS`,
/// the titles in order.
macro_rules! wizard_steps {
    ($(#[$m:meta])* $vis:vis enum $name:ident { $($(#[$vm:meta])* $v:ident => $title:literal,)+ }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        $vis enum $name {
            $($(#[$vm])* $v,)+
        }

        impl $crate::panels::wizard::WizardStep for $name {
            const ALL: &'static [Self] = &[$(Self::$v,)+];

            fn title(self) -> &'static str {
                match self {
                    $(Self::$v => $title,)+
                }
            }
        }

        /// The steps' titles, in order.
        pub const STEPS: [&str; [$($title,)+].len()] = [$($title,)+];
    };
}

pub(crate) use wizard_steps;

/// The step shown, and the run's phase it last followed.
#[derive(Debug)]
pub struct Nav<S> {
    shown: S,
    last_key: Option<PhaseKey>,
}

impl<S: WizardStep> Default for Nav<S> {
    fn default() -> Self {
        Self {
            shown: S::first(),
            last_key: None,
        }
    }
}

impl<S: WizardStep> Nav<S> {
    /// The step shown.
    #[must_use]
    pub fn shown(&self) -> S {
        self.shown
    }

    /// Show `step`.
    pub fn show(&mut self, step: S) {
        self.shown = step;
    }

    /// Follow the run: when its phase changed since the last frame, show
    /// the step `to` names for the new phase (if any). True on a change.
    pub fn follow(&mut self, key: PhaseKey, to: impl FnOnce(PhaseKey) -> Option<S>) -> bool {
        if self.last_key == Some(key) {
            return false;
        }
        if let Some(s) = to(key) {
            self.shown = s;
        }
        self.last_key = Some(key);
        true
    }

    /// Start over at `step`, whatever phase the run was in.
    pub fn restart(&mut self, step: S) {
        self.shown = step;
        self.last_key = None;
    }
}

/// What the operator asked for this frame, carried out after drawing; `X`
/// is what only one wizard asks for.
#[derive(Debug)]
pub enum Do<S, X> {
    /// Start the calibration.
    Start,
    /// Abort the running procedure.
    Abort,
    /// Accept the calibrated tool into the cell.
    Accept([f64; 6]),
    /// Accept it and calibrate again from it.
    Iterate([f64; 6]),
    /// Forget the result.
    Discard,
    /// Show a step.
    Show(S),
    /// Move to the calibration's start pose.
    GoTo(Location),
    /// Open the save dialog for the tool file.
    SaveDialog,
    /// The wizard's own request.
    Own(X),
}

/// The state every calibration wizard has: the step shown, its run, what
/// was accepted and saved, the pre-flight check.
#[derive(Debug)]
pub struct Wizard<S> {
    /// The step shown.
    pub nav: Nav<S>,
    /// The calibration run.
    pub run: RunTracker,
    /// The accepted tool, its name, the saved file.
    pub outcome: Acceptance,
    /// The pre-flight check for the robot's present pose and the method.
    pub preflight: Option<PreflightLine>,
}

impl<S: WizardStep> Wizard<S> {
    /// A wizard at its first step; `tool_name` is the default file name.
    #[must_use]
    pub fn new(tool_name: &str) -> Self {
        Self {
            nav: Nav::default(),
            run: RunTracker::default(),
            outcome: Acceptance::new(tool_name),
            preflight: None,
        }
    }

    /// Carry out a request every wizard makes alike (`request` builds the
    /// calibration's start); the wizard's own request comes back.
    pub fn carry_out<X>(
        &mut self,
        ui: &Ui,
        cx: &mut PanelContext<'_>,
        spec: &CalibrationSpec<S>,
        todo: Do<S, X>,
        request: impl FnOnce() -> ProcedureRequest,
    ) -> Option<X> {
        match todo {
            Do::Start => {
                self.outcome.clear();
                self.run.start(cx, request());
            }
            Do::Abort => cx.act(Action::Send(Command::Abort)),
            Do::Accept(tool) => self.outcome.accept(cx, spec.tool, tool),
            Do::Iterate(tool) => {
                self.outcome.iterate(cx, spec.tool, tool);
                cx.act(Action::Note(Level::Info, spec.iterate_note.into()));
                self.run.start(cx, request());
            }
            Do::Discard => {
                self.run.forget();
                self.outcome.clear();
                self.nav.restart(spec.restart);
            }
            Do::Show(s) => self.nav.show(s),
            Do::GoTo(target) => go_to(cx, spec.tool, target, spec.start_name),
            Do::SaveDialog => Acceptance::ask_where(ui, cx, spec),
            Do::Own(x) => return Some(x),
        }
        None
    }
}

/// Width of the steps column (points).
pub const STEPS_WIDTH: f32 = 248.0;

/// The wizard's frame: the steps (`items`, in the order of `S::ALL`) on the
/// left, the `shown` step on the right. Returns the step clicked.
pub fn frame<S: WizardStep>(
    ui: &mut Ui,
    p: &Palette,
    title: &str,
    items: &[StepItem],
    shown: S,
    content: impl FnOnce(&mut Ui),
) -> Option<S> {
    let h = ui.available_height();
    let mut clicked = None;
    ui.horizontal_top(|ui| {
        card_sized(ui, p, title, Vec2::new(STEPS_WIDTH, h), |ui| {
            ui.add_space(6.0);
            clicked = stepper(ui, p, items, shown.index());
        });
        ui.add_space(2.0);
        let w = ui.available_width();
        card_sized(ui, p, "", Vec2::new(w, h), |ui| {
            egui::ScrollArea::vertical()
                .auto_shrink([false, false])
                .show(ui, content);
        });
    });
    clicked.and_then(|i| S::ALL.get(i).copied())
}

/// A top-down column `width` wide (inside a row: text wraps in it).
pub fn column<R>(ui: &mut Ui, width: f32, add_contents: impl FnOnce(&mut Ui) -> R) -> R {
    ui.allocate_ui_with_layout(
        vec2(width, 0.0),
        egui::Layout::top_down(egui::Align::Min),
        |ui| {
            ui.set_width(width);
            add_contents(ui)
        },
    )
    .inner
}

/// A step's heading: its number, its title and a one-line instruction.
pub fn step_header(ui: &mut Ui, p: &Palette, n: usize, title: &str, instruction: &str) {
    ui.horizontal(|ui| {
        let (rect, _) = ui.allocate_exact_size(Vec2::splat(30.0), Sense::hover());
        ui.painter().circle_filled(rect.center(), 14.0, p.info);
        ui.painter().text(
            rect.center(),
            Align2::CENTER_CENTER,
            n.to_string(),
            FontId::proportional(16.0),
            Color32::WHITE,
        );
        ui.vertical(|ui| {
            ui.label(RichText::new(title).size(18.0).strong().color(p.strong));
            ui.label(RichText::new(instruction).color(p.muted));
        });
    });
    ui.add_space(6.0);
}
