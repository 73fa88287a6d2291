//! The laser-focus wizard (paper §3, last part; SPEC §2.2): six numbered
//! steps — put the laser focus over the beam analyzer (method, power, start,
//! the procedure's position confirmation), arm the laser (a deliberate,
//! visually distinct step that states the power and the analyzer's rating),
//! the caustic scans with their live plot, the result (d0, Rayleigh length,
//! M², focus position, σ, the calibrated laser tool and the sensor-to-laser
//! transform), the caustic of every orientation with its fitted hyperbola,
//! and accept and save the tool.
//!
//! The wizard runs `backend::focus::calibrate_focus` through the backend
//! thread; "Accept" sends `Command::SetTool`. Everything it reads from the
//! report goes through `wizard::reports::FocusView`.

use egui::{Button, Color32, Frame, Grid, Margin, RichText, Stroke, Vec2, vec2};

use super::wizard::plots::caustic;
use super::wizard::reports::{self, FocusView};
use super::wizard::{
    self, Mark, Phase, PhaseKey, RunTracker, StepItem, at_pose, confirm_positioned, failure,
    illustrate, iteration_grid, notice, step_header, tool_grid, um_row,
};
use super::{Panel, PanelContext};
use crate::backend::cell::ToolKind;
use crate::backend::focus::{FocusMethod, FocusParams};
use crate::backend::procedure::{ConfirmKind, ConfirmRequest, ProcedureError};
use crate::geometry::Location;
use crate::runtime::{Command, Level, ProcedureKind, ProcedureOutcome, ProcedureRequest};
use crate::ui::actions::Action;
use crate::ui::dialogs::{DialogKind, DialogSpec};
use crate::ui::live::LiveState;
use crate::ui::theme::{Palette, Status};
use crate::ui::widgets::{muted, num, pill};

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

/// The steps' titles.
pub const STEPS: [&str; 6] = [
    "Position the laser",
    "Arm the laser",
    "Caustics",
    "Result",
    "Caustic per orientation",
    "Accept and save",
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

enum Do {
    Start,
    Abort,
    Arm,
    Decline,
    Accept([f64; 6]),
    Iterate([f64; 6]),
    Discard,
    Show(usize),
    GoTo(Location),
    SaveDialog,
}

/// The wizard's state.
#[derive(Debug)]
pub struct FocusWizardPanel {
    shown: usize,
    last_key: Option<PhaseKey>,
    method: FocusMethod,
    power_w: f64,
    checks: [bool; 2],
    run: RunTracker,
    selected: usize,
    accepted: Option<[f64; 6]>,
    tool_name: String,
    saved: Option<String>,
    message: Option<(Status, String)>,
    /// The pre-flight check for where the laser focus is now.
    preflight: Option<wizard::PreflightLine>,
}

impl Default for FocusWizardPanel {
    fn default() -> Self {
        Self {
            shown: 0,
            last_key: None,
            method: FocusMethod::Best,
            power_w: FocusParams::default().power_w,
            checks: [false; 2],
            run: RunTracker::new(PROCEDURE),
            selected: 0,
            accepted: None,
            tool_name: "laser (calibrated)".to_owned(),
            saved: None,
            preflight: None,
            message: None,
        }
    }
}

/// Where the run stands in the procedure's steps (1 confirm, 2 arm, 3
/// caustics, 4 estimate, 5 laser off and return).
fn reached(phase: &Phase<'_>) -> usize {
    phase.run().map_or(0, |r| reports::step_reached(&r.events))
}

/// The step to show when the run's phase changes.
fn follow(key: PhaseKey, phase: &Phase<'_>) -> Option<usize> {
    match key {
        PhaseKey::Idle => None,
        PhaseKey::Starting | PhaseKey::Awaiting(ConfirmKind::Positioned) => Some(0),
        PhaseKey::Awaiting(_) => Some(1),
        PhaseKey::Running(s) => Some(match s {
            0 | 1 => 0,
            2 => 1,
            _ => 2,
        }),
        PhaseKey::Done => Some(3),
        PhaseKey::Failed => Some(match reached(phase) {
            0 | 1 => 0,
            2 => 1,
            _ => 2,
        }),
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
        self.shown
    }

    /// Draw the wizard.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let Self {
            shown,
            last_key,
            method,
            power_w,
            checks,
            run,
            selected,
            accepted,
            tool_name,
            saved,
            message,
            preflight,
        } = self;
        let live = cx.live;
        let p = cx.palette;
        run.update(live);
        let mut todo: Vec<Do> = Vec::new();
        {
            let phase = run.phase(live);
            let key = phase.key();
            if *last_key != Some(key) {
                if let Some(s) = follow(key, &phase) {
                    *shown = s;
                }
                if matches!(key, PhaseKey::Awaiting(ConfirmKind::ArmLaser)) {
                    // Every arming is ticked off afresh.
                    *checks = [false; 2];
                }
                *last_key = Some(key);
            }
            let plane = live.connection().and_then(|c| c.layout.analyzer_plane);
            let view = match phase {
                Phase::Done(_, ProcedureOutcome::Focus(r)) => {
                    Some(FocusView::of(r, plane.as_ref()))
                }
                _ => None,
            };
            if let Some(path) = cx.dialogs.take(SAVE_DIALOG)
                && let Some(v) = &view
            {
                // The run's whole report goes into the history with the tool.
                let report = match phase {
                    Phase::Done(_, ProcedureOutcome::Focus(r)) => {
                        serde_json::to_value(r).unwrap_or(serde_json::Value::Null)
                    }
                    _ => serde_json::Value::Null,
                };
                save(cx, v, tool_name, &path, report, saved, message);
            }
            let start = live.connection().and_then(|c| c.layout.focus_start);
            let items = step_items(
                live,
                &phase,
                view.as_ref(),
                *accepted,
                saved.as_deref(),
                start.as_ref(),
                *power_w,
            );
            let s = (*shown).min(STEPS.len() - 1);
            let clicked = wizard::frame(ui, &p, "Laser-focus calibration", &items, s, |ui| {
                let n = s + 1;
                match s {
                    0 => {
                        if !run.phase(live).active() {
                            let d = FocusParams::default();
                            wizard::PreflightLine::refresh(
                                preflight,
                                live,
                                ToolKind::Laser,
                                crate::backend::tcp::TcpMethod::Best,
                                [d.theta_deg[0], d.theta_deg[1], 0.0],
                                d.scan.coarse_range_mm,
                            );
                        }
                        position_step(
                            ui,
                            cx,
                            n,
                            start,
                            method,
                            power_w,
                            &phase,
                            preflight.as_ref(),
                            &mut todo,
                        );
                    }
                    1 => arm_step(ui, cx, n, *power_w, checks, &phase, &mut todo),
                    2 => caustics_step(ui, cx, n, &phase, &mut todo),
                    3 => match &view {
                        Some(v) => result_step(ui, cx, n, v, *accepted, &mut todo),
                        None => not_yet(ui, &p),
                    },
                    4 => match &view {
                        Some(v) => plots_step(ui, &p, n, v, selected, &mut todo),
                        None => not_yet(ui, &p),
                    },
                    _ => match &view {
                        Some(v) => save_step(
                            ui,
                            cx,
                            n,
                            v,
                            *accepted,
                            tool_name,
                            message.as_ref(),
                            &mut todo,
                        ),
                        None => not_yet(ui, &p),
                    },
                }
            });
            if let Some(c) = clicked {
                todo.push(Do::Show(c));
            }
        }
        for d in todo {
            match d {
                Do::Start => {
                    *accepted = None;
                    *saved = None;
                    *message = None;
                    *selected = 0;
                    run.start(cx, request(*method, *power_w));
                }
                Do::Abort => cx.act(Action::Send(Command::Abort)),
                Do::Arm => {
                    cx.act(Action::Note(
                        Level::Warning,
                        format!("laser arming confirmed by the operator at {power_w:.0} W"),
                    ));
                    cx.act(Action::Send(Command::Confirm(true)));
                }
                Do::Decline => {
                    cx.act(Action::Note(Level::Info, "laser arming declined".into()));
                    cx.act(Action::Send(Command::Confirm(false)));
                }
                Do::Accept(tool) => {
                    accept(cx, tool);
                    *accepted = Some(tool);
                }
                Do::Iterate(tool) => {
                    accept(cx, tool);
                    *accepted = None;
                    *saved = None;
                    cx.act(Action::Note(
                        Level::Info,
                        "iterate: calibrate the focus again from the calibrated tool".into(),
                    ));
                    run.start(cx, request(*method, *power_w));
                }
                Do::Discard => {
                    run.forget();
                    *accepted = None;
                    *saved = None;
                    *message = None;
                    *shown = 0;
                    *last_key = None;
                }
                Do::Show(s) => *shown = s,
                Do::GoTo(target) => wizard::go_to(cx, ToolKind::Laser, target, "the beam analyzer"),
                Do::SaveDialog => {
                    let ctx = ui.ctx().clone();
                    cx.dialogs.request(
                        &ctx,
                        SAVE_DIALOG,
                        DialogSpec {
                            title: "Save the calibrated laser tool".into(),
                            kind: DialogKind::Save {
                                file_name: "laser-calibrated.tool.json".into(),
                            },
                            filters: vec![("Tool file".into(), vec!["json".into()])],
                        },
                    );
                }
            }
        }
    }
}

fn request(method: FocusMethod, power_w: f64) -> ProcedureRequest {
    ProcedureRequest::CalibrateFocus(Box::new(FocusParams {
        method,
        power_w,
        ..FocusParams::default()
    }))
}

fn accept(cx: &mut PanelContext<'_>, tool: [f64; 6]) {
    let tool = Location::from_array(tool);
    cx.act(Action::Note(
        Level::Info,
        format!("calibrated laser tool accepted: {tool}"),
    ));
    cx.act(Action::Send(Command::SetTool {
        kind: ToolKind::Laser,
        tool,
    }));
}

fn not_yet(ui: &mut egui::Ui, p: &Palette) {
    muted(ui, p, "Run the calibration first (steps 1 to 3).");
}

fn step_items(
    live: &LiveState,
    phase: &Phase<'_>,
    view: Option<&FocusView>,
    accepted: Option<[f64; 6]>,
    saved: Option<&str>,
    start: Option<&Location>,
    power_w: f64,
) -> Vec<StepItem> {
    let done = view.is_some();
    let step = reached(phase);
    let here = at_pose(live, ToolKind::Laser, start);
    let declined_arm = matches!(phase, Phase::Failed(_, ProcedureError::Declined(_))) && step == 2;
    let position = StepItem {
        title: STEPS[0],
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
    };
    let arm = StepItem {
        title: STEPS[1],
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
    };
    let caustics = StepItem {
        title: STEPS[2],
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
    };
    let result = StepItem {
        title: STEPS[3],
        note: view.map_or_else(
            || "d0, zR, M², the tool, sensor to laser".into(),
            |v| {
                format!(
                    "V = ({}, {}, {}) µm",
                    num(v.correction_um[0], 0),
                    num(v.correction_um[1], 0),
                    num(v.correction_um[2], 0)
                )
            },
        ),
        mark: match (view, accepted) {
            (Some(_), Some(_)) => Mark::Done,
            (Some(_), None) => Mark::Next,
            _ => Mark::Todo,
        },
        enabled: done,
    };
    let plots = StepItem {
        title: STEPS[4],
        note: view.map_or_else(
            || "Diameters against z with the fit".into(),
            |v| format!("{} orientations", v.caustics.len()),
        ),
        mark: if done { Mark::Done } else { Mark::Todo },
        enabled: done,
    };
    let save = StepItem {
        title: STEPS[5],
        note: match (accepted, saved) {
            (_, Some(f)) => format!("Saved {f}"),
            (Some(_), None) => "Accepted: in the cell's tool table".into(),
            _ => "Set the tool in the cell, save the file".into(),
        },
        mark: match (accepted, saved) {
            (Some(_), Some(_)) => Mark::Done,
            (Some(_), None) | (None, Some(_)) => Mark::Next,
            _ => Mark::Todo,
        },
        enabled: done,
    };
    vec![position, arm, caustics, result, plots, save]
}

#[allow(clippy::too_many_arguments)]
fn position_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    n: usize,
    start: Option<Location>,
    method: &mut FocusMethod,
    power_w: &mut f64,
    phase: &Phase<'_>,
    preflight: Option<&wizard::PreflightLine>,
    todo: &mut Vec<Do>,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        n,
        "Position the laser focus over the beam analyzer",
        "The assumed focus over the analyzer's centre, the beam along its normal, within a few millimetres of the measurement plane.",
    );
    let active = phase.active();
    ui.horizontal_top(|ui| {
        ui.vertical(|ui| {
            illustrate::analyzer_positioning(ui, &p, Vec2::new(360.0, 202.0));
            let can = cx.live.can_jog().is_ok() && start.is_some() && !active;
            ui.horizontal(|ui| {
                if ui
                    .add_enabled(can, Button::new(RichText::new("Go to the beam analyzer").strong()))
                    .on_hover_text("Joint move of the laser focus to the cell's analyzer start (laser tool active)")
                    .clicked()
                    && let Some(t) = start
                {
                    todo.push(Do::GoTo(t));
                }
                if ui.link("Jog on the Pendant").clicked() {
                    cx.act(Action::Show(Panel::Pendant));
                }
            });
            let moving = cx.live.status().is_some_and(|s| s.moving);
            if at_pose(cx.live, ToolKind::Laser, start.as_ref()) {
                pill(ui, &p, Status::Good, "At the beam analyzer, laser tool active");
            } else if moving {
                pill(ui, &p, Status::Info, "Moving…");
            } else {
                pill(ui, &p, Status::Idle, "Not at the analyzer start");
            }
        });
        ui.add_space(12.0);
        ui.vertical(|ui| {
            ui.label(RichText::new("Method").strong());
            for (m, label, why) in METHODS {
                let r = ui.add_enabled(
                    !active,
                    Button::selectable(*method == m, RichText::new(label).strong()).min_size(vec2(190.0, 28.0)),
                );
                if r.clicked() {
                    *method = m;
                }
                ui.label(RichText::new(why).color(p.muted).size(12.5));
            }
            ui.add_space(4.0);
            let rating = rating_w(cx.live);
            ui.horizontal(|ui| {
                let label = muted(ui, &p, "Laser power per pulse");
                ui.add_enabled(
                    !active,
                    egui::DragValue::new(power_w)
                        .range(1.0..=rating.unwrap_or(10_000.0))
                        .speed(1.0)
                        .fixed_decimals(0)
                        .suffix(" W"),
                )
                .labelled_by(label.id);
                if let Some(r) = rating {
                    muted(ui, &p, format!("analyzer rated {r:.0} W"));
                }
            });
            ui.add_space(6.0);
            let can = cx.live.can_jog().is_ok() && !active;
            ui.horizontal(|ui| {
                let label = if matches!(phase, Phase::Failed(..)) {
                    "Try again"
                } else {
                    "Start focus calibration"
                };
                if ui
                    .add_enabled(can, Button::new(RichText::new(label).strong()).min_size(vec2(190.0, 34.0)))
                    .on_hover_text("Starts where the robot is: the laser focus over the analyzer")
                    .clicked()
                {
                    todo.push(Do::Start);
                }
                if matches!(phase, Phase::Running(_) | Phase::Awaiting(..))
                    && ui.button("Abort").clicked()
                {
                    todo.push(Do::Abort);
                }
            });
            if let Err(why) = cx.live.can_jog()
                && !active
            {
                muted(ui, &p, format!("Cannot start: {why}."));
            }
            if let Some(l) = preflight
                && !active
            {
                l.show(ui, &p);
            }
            ui.add_space(6.0);
            match phase {
                Phase::Awaiting(_, req) if req.kind == ConfirmKind::Positioned => {
                    confirm_positioned(ui, cx, req, "Yes, the focus is over the analyzer", "No, cancel");
                }
                Phase::Awaiting(..) => {
                    notice(ui, &p, Status::Attention, |ui| {
                        ui.label("The calibration waits in step 2: arm the laser.");
                        if ui.button("Go to step 2").clicked() {
                            todo.push(Do::Show(1));
                        }
                    });
                }
                Phase::Failed(_, e) if reached(phase) <= 1 => failure(ui, &p, cx.live, e),
                Phase::Starting => {
                    ui.horizontal(|ui| {
                        ui.spinner();
                        ui.label("Starting…");
                    });
                }
                _ => {}
            }
        });
    });
}

/// The laser card's stripes: black and yellow, as on a laser area's door.
fn hazard_band(ui: &mut egui::Ui, height: f32) {
    let (rect, _) =
        ui.allocate_exact_size(vec2(ui.available_width(), height), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 3.0, Color32::from_rgb(0xFF, 0xC8, 0x00));
    let black = Color32::from_rgb(0x12, 0x12, 0x12);
    let step = height * 1.6;
    let mut x = rect.left() - height;
    while x < rect.right() + height {
        painter.add(egui::Shape::convex_polygon(
            vec![
                egui::pos2(x, rect.bottom()),
                egui::pos2(x + height, rect.top()),
                egui::pos2(x + height + step * 0.45, rect.top()),
                egui::pos2(x + step * 0.45, rect.bottom()),
            ],
            black,
            Stroke::NONE,
        ));
        x += step;
    }
}

fn arm_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    n: usize,
    power_w: f64,
    checks: &mut [bool; 2],
    phase: &Phase<'_>,
    todo: &mut Vec<Do>,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        n,
        "Arm the laser",
        "The laser will fire short pulses into the beam analyzer. Read the values, check the cell, then arm — deliberately.",
    );
    let asking: Option<&ConfirmRequest> = match phase {
        Phase::Awaiting(_, r) if r.kind == ConfirmKind::ArmLaser => Some(r),
        _ => None,
    };
    let rating = rating_w(cx.live);
    let fault = p.fault;
    Frame::new()
        .fill(fault.gamma_multiply(if p.dark { 0.14 } else { 0.05 }))
        .stroke(Stroke::new(2.5, fault))
        .corner_radius(6)
        .inner_margin(Margin::same(0))
        .show(ui, |ui| {
            ui.set_width(ui.available_width());
            hazard_band(ui, 14.0);
            Frame::new().inner_margin(Margin::symmetric(14, 10)).show(ui, |ui| {
                ui.horizontal_top(|ui| {
                    illustrate::laser_hazard(ui, 96.0);
                    ui.add_space(12.0);
                    ui.vertical(|ui| {
                        ui.label(
                            RichText::new("LASER RADIATION — CLASS 4")
                                .strong()
                                .size(18.0)
                                .color(fault),
                        );
                        ui.label(RichText::new("Avoid eye or skin exposure to direct or scattered radiation.").color(p.strong));
                        ui.add_space(4.0);
                        Grid::new("arm-values").num_columns(2).spacing([16.0, 3.0]).show(ui, |ui| {
                            muted(ui, &p, "Power per pulse");
                            ui.label(RichText::new(format!("{power_w:.0} W")).strong().size(16.0));
                            ui.end_row();
                            muted(ui, &p, "Beam analyzer rated for");
                            match rating {
                                Some(r) => {
                                    let ok = power_w <= r;
                                    ui.horizontal(|ui| {
                                        ui.label(RichText::new(format!("{r:.0} W")).strong().size(16.0));
                                        if ok {
                                            pill(ui, &p, Status::Good, "within the rating");
                                        } else {
                                            pill(ui, &p, Status::Fault, "above the rating");
                                        }
                                    });
                                }
                                None => {
                                    ui.label("as the analyzer reports (see the request below)");
                                }
                            }
                            ui.end_row();
                            let d = FocusParams::default();
                            muted(ui, &p, "Pulses");
                            ui.label(format!(
                                "{:.2} s each, one per plane, at most {:.0} s in total",
                                d.pulse_s, d.max_laser_on_s
                            ));
                            ui.end_row();
                        });
                    });
                });
                ui.add_space(6.0);
                if let Some(req) = asking {
                        ui.label(RichText::new("The calibration asks:").strong());
                        ui.label(RichText::new(req.message.as_str()).color(p.strong));
                        ui.add_space(6.0);
                        for (k, text) in CHECKS.iter().enumerate() {
                            ui.checkbox(&mut checks[k], *text);
                        }
                        ui.add_space(8.0);
                        ui.horizontal(|ui| {
                            if ui
                                .add(Button::new(RichText::new(DECLINE_LABEL).strong()).min_size(vec2(200.0, 36.0)))
                                .on_hover_text("The laser stays off; the calibration ends")
                                .clicked()
                            {
                                todo.push(Do::Decline);
                            }
                            ui.add_space(60.0);
                            let ready = checks.iter().all(|c| *c);
                            let arm = ui.scope(|ui| {
                                let w = &mut ui.visuals_mut().widgets;
                                for v in [&mut w.inactive, &mut w.hovered, &mut w.active] {
                                    v.weak_bg_fill = fault;
                                    v.bg_fill = fault;
                                    v.fg_stroke = Stroke::new(1.0, Color32::WHITE);
                                }
                                ui.add_enabled(
                                    ready,
                                    Button::new(
                                        RichText::new(format!("{ARM_LABEL} at {power_w:.0} W"))
                                            .strong()
                                            .color(Color32::WHITE),
                                    )
                                    .min_size(vec2(220.0, 36.0)),
                                )
                            });
                            let arm = arm.inner.on_disabled_hover_text("Tick both checks first");
                            if arm.clicked() && ready {
                                todo.push(Do::Arm);
                            }
                        });
                        if !checks.iter().all(|c| *c) {
                            muted(ui, &p, "Tick both checks to enable arming.");
                        }
                } else {
                        let text = match phase {
                            Phase::Failed(_, ProcedureError::Declined(_)) if reached(phase) == 2 => {
                                "Arming was declined: the laser never fired. Start again from step 1."
                            }
                            _ if reached(phase) >= 3 => "The laser was armed for this calibration.",
                            _ => "The laser is armed only when the calibration asks for it, after you confirmed the position in step 1.",
                        };
                        ui.label(RichText::new(text).color(p.strong));
                }
            });
        });
    if let Phase::Failed(_, e) = phase
        && reached(phase) == 2
    {
        ui.add_space(6.0);
        failure(ui, &p, cx.live, e);
    }
}

fn caustics_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    n: usize,
    phase: &Phase<'_>,
    todo: &mut Vec<Do>,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        n,
        "Caustics",
        "At each orientation the focus moves through the plane, one pulse per plane; the fit d(z)² = d0² + Θ²(z − z0)² finds the waist.",
    );
    if armed(phase) {
        ui.horizontal(|ui| {
            pill(ui, &p, Status::Fault, "LASER ARMED");
            muted(
                ui,
                &p,
                "It fires one pulse per plane; STOP switches it off at once.",
            );
        });
    }
    let run = phase.run();
    ui.horizontal_top(|ui| {
        let left = (ui.available_width() * 0.62).max(420.0);
        wizard::column(ui, left, |ui| {
            match run.and_then(|r| reports::live_caustic(&r.events)) {
                Some((curve, fitted)) => {
                    ui.label(RichText::new(format!(
                        "Orientation {} · {fitted} caustic{} fitted",
                        curve.label,
                        if fitted == 1 { "" } else { "s" }
                    )).strong());
                    caustic(ui, &p, "focus-live-caustic", &curve, 280.0);
                    muted(ui, &p, "Raw D4σ diameters as the analyzer gives them; the result shows them corrected for a tilted beam.");
                }
                None => {
                    muted(ui, &p, "The caustics appear here once the laser is armed.");
                }
            }
        });
        ui.add_space(12.0);
        ui.vertical(|ui| {
            if let Some(r) = run {
                if let Some((i, total, name)) = &r.step {
                    ui.label(RichText::new(format!("Step {i} of {total}: {name}")).strong());
                }
                let (f, m) = r.progress.clone().unwrap_or((0.0, "waiting".to_owned()));
                let f = if matches!(phase, Phase::Done(..)) { 1.0 } else { f };
                ui.add(egui::ProgressBar::new(f as f32).desired_width(ui.available_width().min(320.0)).show_percentage());
                ui.label(RichText::new(m).color(p.muted));
            }
            let planes = run.map_or(0, |r| {
                r.events
                    .iter()
                    .filter(|e| matches!(e, crate::backend::procedure::ProcedureEvent::Caustic { .. }))
                    .count()
            });
            illustrate::caustic_scan(ui, &p, Vec2::new(320.0, 180.0), 17, planes.checked_sub(1).map(|i| i % 17));
            if planes > 0 {
                muted(ui, &p, format!("{planes} pulses so far"));
            }
            let busy = matches!(phase, Phase::Running(_) | Phase::Awaiting(..));
            if busy
                && ui
                    .button("Abort")
                    .on_hover_text("End the calibration; the laser goes off, the robot stops")
                    .clicked()
            {
                todo.push(Do::Abort);
            }
            if matches!(phase, Phase::Done(..)) && ui.button("Show the result").clicked() {
                todo.push(Do::Show(3));
            }
        });
    });
    if let Phase::Failed(_, e) = phase
        && reached(phase) >= 3
    {
        failure(ui, &p, cx.live, e);
        if ui.button("Back to step 1").clicked() {
            todo.push(Do::Show(0));
        }
    }
}

fn result_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    n: usize,
    v: &FocusView,
    accepted: Option<[f64; 6]>,
    todo: &mut Vec<Do>,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        n,
        "Result",
        "The beam as the 0° caustic shows it, the calibrated laser tool, and where the focus lies in the sensor frame.",
    );
    accept_row(ui, cx, v, accepted, todo, true);
    ui.add_space(8.0);
    ui.horizontal_top(|ui| {
        ui.vertical(|ui| {
            ui.set_width(300.0);
            ui.label(RichText::new("Beam").strong());
            Grid::new("focus-beam")
                .num_columns(3)
                .spacing([12.0, 3.0])
                .striped(true)
                .show(ui, |ui| {
                    let row = |ui: &mut egui::Ui, name: &str, value: String, unit: &str| {
                        muted(ui, &p, name);
                        ui.label(RichText::new(value).monospace().strong());
                        muted(ui, &p, unit);
                        ui.end_row();
                    };
                    row(ui, "Waist d0 (D4σ)", num(v.beam.d0_um, 1), "µm");
                    row(ui, "Rayleigh length zR", num(v.beam.rayleigh_mm, 3), "mm");
                    row(ui, "Beam quality M²", num(v.beam.m2, 2), "");
                    row(ui, "Divergence Θ", num(v.beam.theta_mrad, 1), "mrad");
                    row(ui, "Focus z0", num(v.beam.z0_mm, 3), "mm");
                    row(ui, "σ of z0", num(v.beam.z0_sigma_um, 1), "µm");
                });
            illustrate::beam_waist(ui, &p, Vec2::new(300.0, 150.0));
            muted(
                ui,
                &p,
                format!(
                    "{} pulses at {:.0} W, {:.1} s emission; {} moves, {:.1} s.",
                    v.pulses, v.power_w, v.laser_on_s, v.moves, v.robot_time_s
                ),
            );
        });
        ui.add_space(14.0);
        ui.vertical(|ui| {
            ui.label(RichText::new("Laser tool").strong());
            tool_grid(
                ui,
                &p,
                "focus-tools",
                &[
                    ("Assumed", Some(v.assumed)),
                    ("Calibrated", Some(v.calibrated)),
                    ("Simulator truth", v.truth),
                ],
            );
            Grid::new("focus-um")
                .num_columns(5)
                .spacing([14.0, 3.0])
                .show(ui, |ui| {
                    ui.label("");
                    for h in ["x", "y", "z (beam)", ""] {
                        ui.label(RichText::new(h).color(p.muted));
                    }
                    ui.end_row();
                    um_row(ui, &p, "Correction V", &v.correction_um, 1);
                    um_row(ui, &p, "Predicted σ", &v.sigma_um, 1);
                    if let Some(e) = v.error_um {
                        um_row(ui, &p, "Error vs truth", &e, 1);
                    }
                });
            ui.add_space(6.0);
            ui.label(
                RichText::new("Sensor-to-laser transform (the focus in the sensor frame)").strong(),
            );
            tool_grid(
                ui,
                &p,
                "focus-s2l",
                &[
                    ("Calibrated", Some(v.sensor_to_laser)),
                    ("Simulator truth", v.true_sensor_to_laser),
                ],
            );
            let sensor_calibrated = cx.live.assumed_tools.is_some_and(|a| {
                let t = a.sensor.to_array();
                (0..6).any(|i| (t[i] - v.sensor_tool[i]).abs() > 1e-9)
            });
            muted(
                ui,
                &p,
                format!(
                    "inverse(sensor tool) : laser tool, with the {} sensor tool.",
                    if sensor_calibrated {
                        "calibrated"
                    } else {
                        "assumed (not calibrated)"
                    }
                ),
            );
            ui.add_space(4.0);
            if v.iterations.len() > 1 {
                ui.label(RichText::new("V per iteration").strong());
                iteration_grid(ui, &p, "focus-iterations", &v.iterations);
            } else if let Some(it) = v.iterations.first() {
                muted(
                    ui,
                    &p,
                    format!(
                        "One estimate (iteration 1): V and σ as above, {}.",
                        if it.settled { "settled" } else { "not settled" }
                    ),
                );
            }
            for s in &v.skipped {
                muted(ui, &p, format!("Left out (the robot cannot take it): {s}"));
            }
        });
    });
}

fn accept_row(
    ui: &mut egui::Ui,
    cx: &PanelContext<'_>,
    v: &FocusView,
    accepted: Option<[f64; 6]>,
    todo: &mut Vec<Do>,
    iterate: bool,
) {
    let p = cx.palette;
    let in_cell = cx
        .live
        .snapshot
        .as_ref()
        .map(|s| s.tools.laser.to_array())
        .is_some_and(|t| (0..6).all(|i| (t[i] - v.calibrated[i]).abs() < 1e-6));
    let busy = cx.live.busy();
    ui.horizontal(|ui| {
        if accepted.is_some() && in_cell {
            pill(ui, &p, Status::Good, "Accepted: the cell's laser tool");
        } else if ui
            .add_enabled(
                !busy && cx.live.snapshot.is_some(),
                Button::new(RichText::new("Accept this tool").strong()).min_size(vec2(160.0, 32.0)),
            )
            .on_hover_text("Set the calibrated laser tool in the cell's tool table (SetTool)")
            .clicked()
        {
            todo.push(Do::Accept(v.calibrated));
        }
        if iterate {
            if ui
                .add_enabled(!busy && cx.live.can_jog().is_ok(), Button::new("Iterate from this tool").min_size(vec2(0.0, 32.0)))
                .on_hover_text("Set this tool in the cell and calibrate again from it (the laser is armed again)")
                .clicked()
            {
                todo.push(Do::Iterate(v.calibrated));
            }
            if ui
                .add_enabled(!busy, Button::new("Discard").min_size(vec2(0.0, 32.0)))
                .on_hover_text("Forget this result; the cell's tool table is not changed")
                .clicked()
            {
                todo.push(Do::Discard);
            }
            if ui.button("Next: caustic per orientation").clicked() {
                todo.push(Do::Show(4));
            }
        }
    });
}

fn plots_step(
    ui: &mut egui::Ui,
    p: &Palette,
    n: usize,
    v: &FocusView,
    selected: &mut usize,
    todo: &mut Vec<Do>,
) {
    step_header(
        ui,
        p,
        n,
        "Caustic per orientation",
        "Measured D4σ diameters (the oblique section divided out) with the fitted hyperbola; the dashed line marks z0, the band ±zR.",
    );
    if v.caustics.is_empty() {
        muted(ui, p, "No caustic was measured.");
        return;
    }
    *selected = (*selected).min(v.caustics.len() - 1);
    ui.horizontal_wrapped(|ui| {
        muted(ui, p, "Orientation");
        for (i, c) in v.caustics.iter().enumerate() {
            if ui
                .add(Button::selectable(*selected == i, c.title()))
                .clicked()
            {
                *selected = i;
            }
        }
    });
    let c = &v.caustics[*selected];
    let plot_h = (ui.available_height() - 80.0).clamp(260.0, 420.0);
    ui.horizontal_top(|ui| {
        let w = (ui.available_width() - 330.0).max(380.0);
        wizard::column(ui, w, |ui| {
            caustic(ui, p, "focus-caustic", &c.curve, plot_h);
        });
        ui.add_space(10.0);
        ui.vertical(|ui| {
            Grid::new("focus-caustics").num_columns(4).striped(true).spacing([10.0, 3.0]).show(ui, |ui| {
                for h in ["", "z0 (mm)", "d0 (µm)", "M²"] {
                    ui.label(RichText::new(h).color(p.muted));
                }
                ui.end_row();
                for (i, k) in v.caustics.iter().enumerate() {
                    let t = RichText::new(k.title());
                    ui.label(if i == *selected { t.strong().color(p.info) } else { t });
                    ui.label(RichText::new(format!("{:.3} ± {:.0} µm", k.z0.0, k.z0.1)).monospace());
                    ui.label(RichText::new(num(k.d0_um, 1)).monospace());
                    ui.label(RichText::new(num(k.m2, 2)).monospace());
                    ui.end_row();
                }
            });
            muted(
                ui,
                p,
                format!(
                    "{}: {} planes, {} within one Rayleigh length (ISO 11146: ≥ 10, ≥ 5); waist centroid ({}, {}) mm.",
                    c.title(),
                    c.planes.0,
                    c.planes.1,
                    num(c.centroid_mm[0], 3),
                    num(c.centroid_mm[1], 3)
                ),
            );
        });
    });
    if ui.button("Next: accept and save").clicked() {
        todo.push(Do::Show(5));
    }
}

#[allow(clippy::too_many_arguments)]
fn save_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    n: usize,
    v: &FocusView,
    accepted: Option<[f64; 6]>,
    tool_name: &mut String,
    message: Option<&(Status, String)>,
    todo: &mut Vec<Do>,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        n,
        "Accept and save",
        "Make the calibrated focus the cell's laser tool, and save it as a tool file with its calibration record.",
    );
    ui.horizontal_top(|ui| {
        illustrate::tool_file(
            ui,
            &p,
            Vec2::new(240.0, 150.0),
            "laser-calibrated.tool.json",
        );
        ui.add_space(10.0);
        ui.vertical(|ui| {
            accept_row(ui, cx, v, accepted, todo, false);
            ui.add_space(6.0);
            let record = v.record(wizard::now_rfc3339(cx.live), wizard::cell_name(cx.live));
            if wizard::record_and_save(
                ui,
                cx,
                "focus-record",
                ToolKind::Laser,
                &v.calibrated,
                tool_name,
                &record,
                message,
            ) {
                todo.push(Do::SaveDialog);
            }
        });
    });
}

fn save(
    cx: &mut PanelContext<'_>,
    v: &FocusView,
    name: &str,
    path: &std::path::Path,
    report: serde_json::Value,
    saved: &mut Option<String>,
    message: &mut Option<(Status, String)>,
) {
    let record = v.record(wizard::now_rfc3339(cx.live), wizard::cell_name(cx.live));
    wizard::save_tool_file(
        cx,
        ToolKind::Laser,
        v.calibrated,
        record,
        name,
        "laser (calibrated)",
        path,
        report,
        saved,
        message,
    );
}
