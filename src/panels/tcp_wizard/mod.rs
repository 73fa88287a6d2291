//! The sensor TCP wizard (paper §3, SPEC §2.1): six numbered steps — put the
//! sensor over the calibration seam, center on seam, measure (method paper
//! or best, the procedure's own confirmation answered here, a progress bar
//! and the orientation being measured), the result (V per iteration, the
//! eq. 7 error table, the predicted σ; accept or iterate), the verification
//! like Fig. 4, and accept and save the tool.
//!
//! The wizard is the shared skeleton (`super::wizard`) with these steps: it
//! runs `backend::tcp::calibrate_tcp` through the backend thread and never
//! changes the cell's tools by itself: "Accept" sends `Command::SetTool`.
//! Everything it reads from the report goes through
//! `wizard::reports::TcpView`.

mod measure;
mod result;

use super::PanelContext;
use super::wizard::reports::{self, TcpView};
use super::wizard::{
    Acceptance, CalibrationSpec, Do, Mark, PreflightLine, StepItem, Wizard, WizardStep, at_pose,
    frame,
};
use crate::backend::calibration::default_tool_name;
use crate::backend::cell::ToolKind;
use crate::backend::center::CenterParams;
use crate::backend::tcp::{TcpMethod, TcpParams};
use crate::geometry::Location;
use crate::runtime::{ProcedureKind, ProcedureOutcome, ProcedureRequest};
use crate::ui::live::LiveState;
use crate::ui::run::{Phase, PhaseKey, RunTracker};

/// The procedure's name (`ProcedureRequest::CalibrateTcp(..).name()`).
pub const PROCEDURE: ProcedureKind = ProcedureKind::CalibrateTcp;
/// The save dialog's purpose.
pub const SAVE_DIALOG: &str = "tcp-wizard.save";

super::wizard::wizard_steps! {
    /// The wizard's steps.
    pub enum Step {
        /// Put the sensor over the calibration seam.
        Position => "Position the sensor",
        /// Center on seam (optional).
        Center => "Center on seam",
        /// Choose the method and run the calibration.
        Measure => "Measure",
        /// V, the error table, σ; accept or iterate.
        Result => "Result",
        /// Fig. 4.
        Verification => "Verification (Fig. 4)",
        /// Accept the tool and save its file.
        Save => "Accept and save",
    }
}

/// The method choice's labels and their one-line explanations.
pub const METHODS: [(TcpMethod, &str, &str); 2] = [
    (
        TcpMethod::Best,
        "Best — least squares",
        "27 planned poses in one fit with the seam as unknowns; about 25 µm per axis at the paper's noise.",
    ),
    (
        TcpMethod::Paper,
        "Paper — iterative",
        "The paper's §3: ±θ about xA, yA and zA, eq. 3 per component, repeated until every |Vi| < ε.",
    ),
];

/// What this wizard says of its tool.
const SPEC: CalibrationSpec<Step> = CalibrationSpec {
    title: "Sensor TCP calibration",
    tool: ToolKind::Sensor,
    restart: Step::Measure,
    start_name: "the calibration seam",
    save_dialog: SAVE_DIALOG,
    save_title: "Save the calibrated sensor tool",
    file_name: "sensor-calibrated.tool.json",
    record_id: "tcp-record",
    iterate_note: "iterate: calibrate again from the calibrated tool",
    accept_hover: "Set the calibrated tool in the cell's tool table (SetTool)",
    iterate_hover: "Set this tool in the cell and calibrate again from it: the new V shows what is left",
    save_instruction: "Make the calibrated tool the cell's sensor tool, and save it as a tool file with its calibration record.",
    not_yet: "Run the calibration first (step 3).",
};

/// What only this wizard asks for: center on seam.
#[derive(Debug)]
enum Own {
    Center,
}

/// The requests of a frame.
type Todo = Vec<Do<Step, Own>>;

/// The wizard's state.
#[derive(Debug)]
pub struct TcpWizardPanel {
    wizard: Wizard<Step>,
    method: TcpMethod,
    center: RunTracker,
}

impl Default for TcpWizardPanel {
    fn default() -> Self {
        Self {
            wizard: Wizard::new(default_tool_name(ToolKind::Sensor)),
            method: TcpMethod::Best,
            center: RunTracker::default(),
        }
    }
}

/// The step to show when the run's phase changes.
fn follow(key: PhaseKey) -> Option<Step> {
    match key {
        PhaseKey::Idle => None,
        PhaseKey::Starting | PhaseKey::Awaiting(_) | PhaseKey::Running(_) | PhaseKey::Failed => {
            Some(Step::Measure)
        }
        PhaseKey::Done => Some(Step::Result),
    }
}

/// The calibration's start with `method`.
fn request(method: TcpMethod) -> ProcedureRequest {
    ProcedureRequest::CalibrateTcp(Box::new(TcpParams {
        method,
        ..TcpParams::default()
    }))
}

/// The verification's button, when the run verified.
fn to_verification(v: &TcpView) -> Option<(&'static str, Step)> {
    v.verification
        .as_ref()
        .map(|_| ("Next: verification", Step::Verification))
}

impl TcpWizardPanel {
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
            center,
        } = self;
        let live = cx.live;
        let p = cx.palette;
        wizard.run.update(live);
        center.update(live);
        let mut todo: Todo = Vec::new();
        {
            let phase = wizard.run.phase(live);
            wizard.nav.follow(phase.key(), follow);
            let report = match phase {
                Phase::Done(_, ProcedureOutcome::Tcp(r)) => Some(&**r),
                _ => None,
            };
            wizard.outcome.save_if_chosen(cx, &SPEC, report);
            let view = report.map(TcpView::of);
            let cphase = center.phase(live);
            let start = live.connection().and_then(|c| c.layout.calibration_start);
            let items: Vec<StepItem> = Step::ALL
                .iter()
                .map(|&s| {
                    item(
                        s,
                        live,
                        &phase,
                        &cphase,
                        view.as_ref(),
                        &wizard.outcome,
                        start.as_ref(),
                    )
                })
                .collect();
            let s = wizard.nav.shown();
            let outcome = &mut wizard.outcome;
            let preflight = &mut wizard.preflight;
            let clicked = frame(ui, &p, SPEC.title, &items, s, |ui| {
                match (s, &view, report) {
                    (Step::Position, ..) => {
                        measure::position_step(ui, cx, s, start, &phase, &mut todo);
                    }
                    (Step::Center, ..) => measure::center_step(ui, cx, s, &cphase, &mut todo),
                    (Step::Measure, ..) => {
                        if !phase.active() {
                            let d = TcpParams::default();
                            let angles = match *method {
                                TcpMethod::Paper => d.theta_deg,
                                TcpMethod::Best => d.plan.limits_deg,
                            };
                            PreflightLine::refresh(
                                preflight,
                                live,
                                ToolKind::Sensor,
                                *method,
                                angles,
                                0.0,
                            );
                        }
                        measure::measure_step(
                            ui,
                            cx,
                            s,
                            method,
                            &phase,
                            preflight.as_ref(),
                            &mut todo,
                        );
                    }
                    (Step::Result, Some(v), _) => {
                        result::result_step(ui, cx, s, v, outcome, &mut todo);
                    }
                    (Step::Verification, Some(v), _) => {
                        result::verification_step(ui, &p, s, v, &mut todo);
                    }
                    (Step::Save, Some(v), Some(r)) => {
                        outcome.save_step(ui, cx, &SPEC, s, r, to_verification(v), &mut todo);
                    }
                    _ => Acceptance::not_yet(ui, cx, &SPEC),
                }
            });
            if let Some(c) = clicked {
                todo.push(Do::Show(c));
            }
        }
        for d in todo {
            let m = *method;
            if let Some(Own::Center) = wizard.carry_out(ui, cx, &SPEC, d, || request(m)) {
                let params = CenterParams {
                    speed_mm_s: cx.prefs.speed_mm_s.min(CenterParams::default().speed_mm_s),
                    ..CenterParams::default()
                };
                center.start(cx, ProcedureRequest::CenterOnSeam(params));
            }
        }
    }
}

/// "Centred in 3 corrections" (or "1 correction").
fn centred_note(steps: usize) -> String {
    if steps == 1 {
        "Centred in 1 correction".to_owned()
    } else {
        format!("Centred in {steps} corrections")
    }
}

/// The stepper's item of step `s`.
fn item(
    s: Step,
    live: &LiveState,
    phase: &Phase<'_>,
    cphase: &Phase<'_>,
    view: Option<&TcpView>,
    outcome: &Acceptance,
    start: Option<&Location>,
) -> StepItem {
    let done = view.is_some();
    let title = s.title();
    match s {
        Step::Position => {
            let at_seam = at_pose(live, ToolKind::Sensor, start);
            StepItem {
                title,
                note: if at_seam {
                    "At the calibration seam".into()
                } else {
                    "Go to the seam, or jog there".into()
                },
                mark: if at_seam || done || phase.active() {
                    Mark::Done
                } else {
                    Mark::Next
                },
                enabled: true,
            }
        }
        Step::Center => StepItem {
            title,
            note: match cphase {
                Phase::Done(_, ProcedureOutcome::Centered(c)) => centred_note(c.steps),
                Phase::Failed(_, e) => reports::failure_title(e).into(),
                Phase::Running(_) | Phase::Starting | Phase::Awaiting(..) => "Centering…".into(),
                _ => "Optional check: the seam is in view".into(),
            },
            mark: match cphase {
                Phase::Done(..) => Mark::Done,
                Phase::Failed(..) => Mark::Failed,
                Phase::Running(_) | Phase::Starting | Phase::Awaiting(..) => Mark::Busy,
                Phase::Idle if done => Mark::Done,
                Phase::Idle => Mark::Todo,
            },
            enabled: true,
        },
        Step::Measure => {
            let (note, mark) = match phase {
                Phase::Idle => ("Choose a method and start".into(), Mark::Next),
                Phase::Starting => ("Starting…".into(), Mark::Busy),
                Phase::Awaiting(..) => ("Confirm the start position".into(), Mark::Attention),
                Phase::Running(r) => (
                    r.progress
                        .as_ref()
                        .map_or_else(|| "Measuring…".to_owned(), |(_, m)| m.clone()),
                    Mark::Busy,
                ),
                Phase::Done(..) => (
                    view.map_or_else(String::new, |v| {
                        format!("{} moves, {:.1} s of robot time", v.moves, v.robot_time_s)
                    }),
                    Mark::Done,
                ),
                Phase::Failed(_, e) => (reports::failure_title(e).into(), Mark::Failed),
            };
            StepItem {
                title,
                note,
                mark,
                enabled: true,
            }
        }
        Step::Result => outcome.result_item(
            title,
            view.map(|v| v.correction_um),
            "V, the error table, σ",
        ),
        Step::Verification => {
            let ver = view.and_then(|v| v.verification.as_ref());
            StepItem {
                title,
                note: ver.map_or_else(
                    || "xs, ys, zs against the rotations".into(),
                    |v| {
                        if v.pass {
                            format!("Pass within ±{:.0} µm", v.fig.band_um)
                        } else {
                            format!("Outside ±{:.0} µm", v.fig.band_um)
                        }
                    },
                ),
                mark: match ver {
                    Some(v) if v.pass => Mark::Done,
                    Some(_) => Mark::Failed,
                    None => Mark::Todo,
                },
                enabled: ver.is_some(),
            }
        }
        Step::Save => outcome.save_item(title, done),
    }
}
