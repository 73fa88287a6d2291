//! The laser-focus wizard (paper §3, last part; SPEC §2.2): six numbered
//! steps — put the laser focus over the beam analyzer (method, power, start,
//! the procedure's position confirmation), arm the laser (a deliberate,
//! visually distinct step that states the power and the analyzer's rating),
//! the caustic scans with their live plot, the result (d0, Rayleigh length,
//! M², focus position, σ, the calibrated laser tool and the sensor-to-laser
//! transform), the caustic of every orientation with its fitted hyperbola,
//! and accept and save the tool.
//!
//! The wizard is the shared skeleton (`super::wizard`) with these steps: it
//! runs `backend::focus::calibrate_focus` through the backend thread;
//! "Accept" sends `Command::SetTool`. Everything it reads from the report
//! goes through `wizard::reports::FocusView`.

mod arm;
mod position;
mod result;

use super::PanelContext;
use super::wizard::reports::{self, FocusView};
use super::wizard::{
    Acceptance, CalibrationSpec, Do, Mark, PreflightLine, StepItem, Wizard, WizardStep, at_pose,
    frame,
};
use crate::backend::calibration::default_tool_name;
use crate::backend::cell::ToolKind;
use crate::backend::focus::{FocusMethod, FocusParams};
use crate::backend::procedure::{ConfirmKind, ProcedureError};
use crate::geometry::Location;
use crate::runtime::{Command, Level, ProcedureKind, ProcedureOutcome, ProcedureRequest};
use crate::ui::actions::Action;
use crate::ui::live::LiveState;
use crate::ui::run::{Phase, PhaseKey};

/// The procedure's name (`ProcedureRequest::CalibrateFocus(..).name()`).
pub const PROCEDURE: ProcedureKind = ProcedureKind::CalibrateFocus;
/// The save dialog's purpose.
pub const SAVE_DIALOG: &str = "focus-wizard.save";
/// The label of the button that arms the laser.
pub const ARM_LABEL: &str = "Arm the laser";
/// The label of the button that declines arming.
pub const DECLINE_LABEL: &str = "Do not arm — cancel";
/// The two safety checks the operator ticks before arming.
pub const CHECKS: [&str; 2] = [
    "The enclosure is closed and its interlocks are made",
    "Everyone who can see the cell wears laser eyewear",
];

/// The method choice's labels and their one-line explanations.
pub const METHODS: [(FocusMethod, &str, &str); 2] = [
    (
        FocusMethod::Best,
        "Best — least squares",
        "Caustics at seven orientations; waists and beam centroids in one fit with covariance (≈ 6 / 6 / 17 µm).",
    ),
    (
        FocusMethod::Paper,
        "Paper — iterative",
        "The paper's move method: caustics at 0 and ±θ about yA and xA, eq. 3, repeated until every |Vi| < ε.",
    ),
];

super::wizard::wizard_steps! {
    /// The wizard's steps.
    pub enum Step {
        /// Put the focus over the analyzer, choose, start, confirm.
        Position => "Position the laser",
        /// Arm the laser, deliberately.
        Arm => "Arm the laser",
        /// The caustic scans.
        Caustics => "Caustics",
        /// The beam and the calibrated laser tool; accept or iterate.
        Result => "Result",
        /// Every caustic with its fit.
        Plots => "Caustic per orientation",
        /// Accept the tool and save its file.
        Save => "Accept and save",
    }
}

/// What this wizard says of its tool.
const SPEC: CalibrationSpec<Step> = CalibrationSpec {
    title: "Laser-focus calibration",
    tool: ToolKind::Laser,
    restart: Step::Position,
    start_name: "the beam analyzer",
    save_dialog: SAVE_DIALOG,
    save_title: "Save the calibrated laser tool",
    file_name: "laser-calibrated.tool.json",
    record_id: "focus-record",
    iterate_note: "iterate: calibrate the focus again from the calibrated tool",
    accept_hover: "Set the calibrated laser tool in the cell's tool table (SetTool)",
    iterate_hover: "Set this tool in the cell and calibrate again from it (the laser is armed again)",
    save_instruction: "Make the calibrated focus the cell's laser tool, and save it as a tool file with its calibration record.",
    not_yet: "Run the calibration first (steps 1 to 3).",
};

/// What only this wizard asks for: the answer to the arming question.
#[derive(Debug)]
enum Own {
    Arm,
    Decline,
}

/// The requests of a frame.
type Todo = Vec<Do<Step, Own>>;

/// The wizard's state.
#[derive(Debug)]
pub struct FocusWizardPanel {
    wizard: Wizard<Step>,
    method: FocusMethod,
    power_w: f64,
    checks: [bool; 2],
    /// The orientation shown in the caustic plots.
    selected: usize,
}

impl Default for FocusWizardPanel {
    fn default() -> Self {
        Self {
            wizard: Wizard::new(default_tool_name(ToolKind::Laser)),
            method: FocusMethod::Best,
            power_w: FocusParams::default().power_w,
            checks: [false; 2],
            selected: 0,
        }
    }
}

/// Where the run stands in the procedure's steps (1 confirm, 2 arm, 3
/// caustics, 4 estimate, 5 laser off and return).
fn reached(phase: &Phase<'_>) -> usize {
    phase.run().map_or(0, |r| reports::step_reached(&r.events))
}

/// The step to show when the run's phase changes.
fn follow(key: PhaseKey, phase: &Phase<'_>) -> Option<Step> {
    // The procedure's steps: 1 confirm, 2 arm, 3 caustics and on.
    let at = |procedure_step: usize| match procedure_step {
        0 | 1 => Step::Position,
        2 => Step::Arm,
        _ => Step::Caustics,
    };
    match key {
        PhaseKey::Idle => None,
        PhaseKey::Starting | PhaseKey::Awaiting(ConfirmKind::Positioned) => Some(Step::Position),
        PhaseKey::Awaiting(_) => Some(Step::Arm),
        PhaseKey::Running(s) => Some(at(s)),
        PhaseKey::Done => Some(Step::Result),
        PhaseKey::Failed => Some(at(reached(phase))),
    }
}

/// Has the run's laser been armed (and not yet switched off)?
fn armed(phase: &Phase<'_>) -> bool {
    matches!(phase, Phase::Running(_)) && (3..5).contains(&reached(phase))
}

/// The analyzer's power rating, when the cell says it (simulator).
fn rating_w(live: &LiveState) -> Option<f64> {
    live.scenario()
        .and_then(|s| s.analyzer.as_ref())
        .map(|a| a.rated_power_w)
}

impl FocusWizardPanel {
    /// The step shown (0-based).
    #[must_use]
    pub fn shown(&self) -> usize {
        self.wizard.nav.shown().index()
    }

    /// Draw the wizard.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let Self {
            wizard,
            method,
            power_w,
            checks,
            selected,
        } = self;
        let live = cx.live;
        let p = cx.palette;
        wizard.run.update(live);
        let mut todo: Todo = Vec::new();
        {
            let phase = wizard.run.phase(live);
            let key = phase.key();
            if wizard.nav.follow(key, |k| follow(k, &phase))
                && matches!(key, PhaseKey::Awaiting(ConfirmKind::ArmLaser))
            {
                // Every arming is ticked off afresh.
                *checks = [false; 2];
            }
            let report = match phase {
                Phase::Done(_, ProcedureOutcome::Focus(r)) => Some(&**r),
                _ => None,
            };
            wizard.outcome.save_if_chosen(cx, &SPEC, report);
            let plane = live.connection().and_then(|c| c.layout.analyzer_plane);
            let view = report.map(|r| FocusView::of(r, plane.as_ref()));
            let start = live.connection().and_then(|c| c.layout.focus_start);
            let items: Vec<StepItem> = Step::ALL
                .iter()
                .map(|&s| {
                    item(
                        s,
                        live,
                        &phase,
                        view.as_ref(),
                        &wizard.outcome,
                        start.as_ref(),
                        *power_w,
                    )
                })
                .collect();
            let s = wizard.nav.shown();
            let outcome = &mut wizard.outcome;
            let preflight = &mut wizard.preflight;
            let clicked = frame(ui, &p, SPEC.title, &items, s, |ui| {
                match (s, &view, report) {
                    (Step::Position, ..) => {
                        if !phase.active() {
                            let d = FocusParams::default();
                            PreflightLine::refresh(
                                preflight,
                                live,
                                ToolKind::Laser,
                                crate::backend::tcp::TcpMethod::Best,
                                [d.theta_deg[0], d.theta_deg[1], 0.0],
                                d.scan.coarse_range_mm,
                            );
                        }
                        position::position_step(
                            ui,
                            cx,
                            s,
                            start,
                            method,
                            power_w,
                            &phase,
                            preflight.as_ref(),
                            &mut todo,
                        );
                    }
                    (Step::Arm, ..) => {
                        arm::arm_step(ui, cx, s, *power_w, checks, &phase, &mut todo);
                    }
                    (Step::Caustics, ..) => arm::caustics_step(ui, cx, s, &phase, &mut todo),
                    (Step::Result, Some(v), _) => {
                        result::result_step(ui, cx, s, v, outcome, &mut todo);
                    }
                    (Step::Plots, Some(v), _) => {
                        result::plots_step(ui, &p, s, v, selected, &mut todo);
                    }
                    (Step::Save, Some(_), Some(r)) => {
                        outcome.save_step(ui, cx, &SPEC, s, r, None, &mut todo);
                    }
                    _ => Acceptance::not_yet(ui, cx, &SPEC),
                }
            });
            if let Some(c) = clicked {
                todo.push(Do::Show(c));
            }
        }
        for d in todo {
            if matches!(d, Do::Start) {
                *selected = 0;
            }
            let (m, w) = (*method, *power_w);
            match wizard.carry_out(ui, cx, &SPEC, d, || request(m, w)) {
                Some(Own::Arm) => {
                    cx.act(Action::Note(
                        Level::Warning,
                        format!("laser arming confirmed by the operator at {power_w:.0} W"),
                    ));
                    cx.act(Action::Send(Command::Confirm(true)));
                }
                Some(Own::Decline) => {
                    cx.act(Action::Note(Level::Info, "laser arming declined".into()));
                    cx.act(Action::Send(Command::Confirm(false)));
                }
                None => {}
            }
        }
    }
}

/// The calibration's start with `method` at `power_w` per pulse.
fn request(method: FocusMethod, power_w: f64) -> ProcedureRequest {
    ProcedureRequest::CalibrateFocus(Box::new(FocusParams {
        method,
        power_w,
        ..FocusParams::default()
    }))
}

/// The stepper's item of step `s`.
fn item(
    s: Step,
    live: &LiveState,
    phase: &Phase<'_>,
    view: Option<&FocusView>,
    outcome: &Acceptance,
    start: Option<&Location>,
    power_w: f64,
) -> StepItem {
    let done = view.is_some();
    let step = reached(phase);
    let title = s.title();
    match s {
        Step::Position => {
            let here = at_pose(live, ToolKind::Laser, start);
            StepItem {
                title,
                note: match phase {
                    Phase::Awaiting(_, r) if r.kind == ConfirmKind::Positioned => {
                        "Confirm the start position".into()
                    }
                    Phase::Starting => "Starting…".into(),
                    _ if here => "At the beam analyzer".into(),
                    _ => "Go to the analyzer, choose, start".into(),
                },
                mark: match phase {
                    Phase::Awaiting(_, r) if r.kind == ConfirmKind::Positioned => Mark::Attention,
                    Phase::Failed(..) if step <= 1 => Mark::Failed,
                    _ if step >= 2 || done => Mark::Done,
                    _ => Mark::Next,
                },
                enabled: true,
            }
        }
        Step::Arm => {
            let declined_arm =
                matches!(phase, Phase::Failed(_, ProcedureError::Declined(_))) && step == 2;
            StepItem {
                title,
                note: match phase {
                    Phase::Awaiting(_, r) if r.kind == ConfirmKind::ArmLaser => {
                        "Waiting for you to arm".into()
                    }
                    _ if declined_arm => "Declined: the laser did not fire".into(),
                    _ if done || step >= 3 => {
                        // While running the power cannot be changed: the wizard's is the run's.
                        format!("Armed at {:.0} W", view.map_or(power_w, |v| v.power_w))
                    }
                    _ => "A deliberate confirmation".into(),
                },
                mark: match phase {
                    Phase::Awaiting(_, r) if r.kind == ConfirmKind::ArmLaser => Mark::Attention,
                    _ if declined_arm => Mark::Failed,
                    _ if done || step >= 3 => Mark::Done,
                    _ => Mark::Todo,
                },
                enabled: true,
            }
        }
        Step::Caustics => StepItem {
            title,
            note: match phase {
                Phase::Running(r) if step >= 3 => r
                    .progress
                    .as_ref()
                    .map_or_else(|| "Scanning…".to_owned(), |(_, m)| m.clone()),
                Phase::Failed(_, e) if step >= 3 => reports::failure_title(e).into(),
                _ => view.map_or_else(
                    || "One pulse per plane".into(),
                    |v| format!("{} caustics, {} pulses", v.caustics.len(), v.pulses),
                ),
            },
            mark: match phase {
                Phase::Running(_) if step >= 3 => Mark::Busy,
                Phase::Failed(..) if step >= 3 => Mark::Failed,
                Phase::Done(..) => Mark::Done,
                _ => Mark::Todo,
            },
            enabled: true,
        },
        Step::Result => outcome.result_item(
            title,
            view.map(|v| v.correction_um),
            "d0, zR, M², the tool, sensor to laser",
        ),
        Step::Plots => StepItem {
            title,
            note: view.map_or_else(
                || "Diameters against z with the fit".into(),
                |v| format!("{} orientations", v.caustics.len()),
            ),
            mark: if done { Mark::Done } else { Mark::Todo },
            enabled: done,
        },
        Step::Save => outcome.save_item(title, done),
    }
}
