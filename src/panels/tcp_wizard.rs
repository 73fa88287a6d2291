//! The sensor TCP wizard (paper §3, SPEC §2.1): six numbered steps — put the
//! sensor over the calibration seam, center on seam, measure (method paper
//! or best, the procedure's own confirmation answered here, a progress bar
//! and the orientation being measured), the result (V per iteration, the
//! eq. 7 error table, the predicted σ; accept or iterate), the verification
//! like Fig. 4, and accept and save the tool.
//!
//! The wizard runs `backend::tcp::calibrate_tcp` through the backend thread
//! and never changes the cell's tools by itself: "Accept" sends
//! `Command::SetTool`. Everything it reads from the report goes through
//! `wizard::reports::TcpView`.

use egui::{Button, Grid, RichText, Vec2, vec2};

use super::wizard::plots::{fig4, fig4_legend};
use super::wizard::reports::{self, TcpView};
use super::wizard::{
    self, Mark, Phase, PhaseKey, RunTracker, StepItem, at_pose, confirm_positioned, failure,
    illustrate, iteration_grid, notice, step_header, tool_grid, um_row,
};
use super::{Panel, PanelContext};
use crate::backend::cell::ToolKind;
use crate::backend::center::CenterParams;
use crate::backend::procedure::ConfirmKind;
use crate::backend::tcp::{TcpMethod, TcpParams};
use crate::geometry::Location;
use crate::runtime::{Command, Level, ProcedureKind, ProcedureOutcome, ProcedureRequest};
use crate::ui::actions::Action;
use crate::ui::dialogs::{DialogKind, DialogSpec};
use crate::ui::theme::{Palette, Status};
use crate::ui::widgets::{muted, num, pill};

/// The procedure's name (`ProcedureRequest::CalibrateTcp(..).name()`).
pub const PROCEDURE: ProcedureKind = ProcedureKind::CalibrateTcp;
/// The name of center on seam.
const CENTER: ProcedureKind = ProcedureKind::CenterOnSeam;
/// The save dialog's purpose.
pub const SAVE_DIALOG: &str = "tcp-wizard.save";

/// The steps' titles.
pub const STEPS: [&str; 6] = [
    "Position the sensor",
    "Center on seam",
    "Measure",
    "Result",
    "Verification (Fig. 4)",
    "Accept and save",
];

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

/// What the operator asked for this frame (carried out after drawing).
enum Do {
    Start,
    Center,
    Abort,
    Accept([f64; 6]),
    Iterate([f64; 6]),
    Discard,
    Show(usize),
    GoTo(Location),
    SaveDialog,
}

/// The wizard's state.
#[derive(Debug)]
pub struct TcpWizardPanel {
    shown: usize,
    last_key: Option<PhaseKey>,
    method: TcpMethod,
    run: RunTracker,
    center: RunTracker,
    /// The calibrated tool the operator accepted into the cell.
    accepted: Option<[f64; 6]>,
    /// The name written into the tool file.
    tool_name: String,
    /// The last file saved.
    saved: Option<String>,
    message: Option<(Status, String)>,
    /// The pre-flight check for the robot's present pose and the method,
    /// recomputed when either changes.
    preflight: Option<wizard::PreflightLine>,
}

impl Default for TcpWizardPanel {
    fn default() -> Self {
        Self {
            shown: 0,
            last_key: None,
            method: TcpMethod::Best,
            run: RunTracker::new(PROCEDURE),
            center: RunTracker::new(CENTER),
            accepted: None,
            tool_name: "sensor (calibrated)".to_owned(),
            saved: None,
            preflight: None,
            message: None,
        }
    }
}

/// The step to show when the run's phase changes.
fn follow(key: PhaseKey) -> Option<usize> {
    match key {
        PhaseKey::Idle => None,
        PhaseKey::Starting | PhaseKey::Awaiting(_) | PhaseKey::Running(_) | PhaseKey::Failed => {
            Some(2)
        }
        PhaseKey::Done => Some(3),
    }
}

impl TcpWizardPanel {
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
            run,
            center,
            accepted,
            tool_name,
            saved,
            message,
            preflight,
        } = self;
        let live = cx.live;
        let p = cx.palette;
        run.update(live);
        center.update(live);
        let mut todo: Vec<Do> = Vec::new();
        {
            let phase = run.phase(live);
            let key = phase.key();
            if *last_key != Some(key) {
                if let Some(s) = follow(key) {
                    *shown = s;
                }
                *last_key = Some(key);
            }
            let view = match phase {
                Phase::Done(_, ProcedureOutcome::Tcp(r)) => Some(TcpView::of(r)),
                _ => None,
            };
            if let Some(path) = cx.dialogs.take(SAVE_DIALOG)
                && let Some(v) = &view
            {
                // The run's whole report goes into the history with the tool.
                let report = match phase {
                    Phase::Done(_, ProcedureOutcome::Tcp(r)) => {
                        serde_json::to_value(r).unwrap_or(serde_json::Value::Null)
                    }
                    _ => serde_json::Value::Null,
                };
                save(cx, v, tool_name, &path, report, saved, message);
            }
            let cphase = center.phase(live);
            let start = live.connection().and_then(|c| c.layout.calibration_start);
            let items = step_items(
                live,
                &phase,
                &cphase,
                view.as_ref(),
                *accepted,
                saved.as_deref(),
                start.as_ref(),
            );
            let s = (*shown).min(STEPS.len() - 1);
            let clicked = wizard::frame(ui, &p, "Sensor TCP calibration", &items, s, |ui| {
                let n = s + 1;
                match s {
                    0 => position_step(ui, cx, n, start, &phase, &mut todo),
                    1 => center_step(ui, cx, n, &cphase, &mut todo),
                    2 => {
                        if !run.phase(live).active() {
                            let d = TcpParams::default();
                            let angles = match *method {
                                TcpMethod::Paper => d.theta_deg,
                                TcpMethod::Best => d.plan.limits_deg,
                            };
                            wizard::PreflightLine::refresh(
                                preflight,
                                live,
                                ToolKind::Sensor,
                                *method,
                                angles,
                                0.0,
                            );
                        }
                        measure_step(ui, cx, n, method, &phase, preflight.as_ref(), &mut todo);
                    }
                    3 => match &view {
                        Some(v) => result_step(ui, cx, n, v, *accepted, &mut todo),
                        None => not_yet(ui, &p),
                    },
                    4 => match &view {
                        Some(v) => verification_step(ui, &p, n, v, &mut todo),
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
                    let params = TcpParams {
                        method: *method,
                        ..TcpParams::default()
                    };
                    run.start(cx, ProcedureRequest::CalibrateTcp(Box::new(params)));
                }
                Do::Center => {
                    let params = CenterParams {
                        speed_mm_s: cx.prefs.speed_mm_s.min(CenterParams::default().speed_mm_s),
                        ..CenterParams::default()
                    };
                    center.start(cx, ProcedureRequest::CenterOnSeam(params));
                }
                Do::Abort => cx.act(Action::Send(Command::Abort)),
                Do::Accept(tool) => {
                    accept(cx, tool);
                    *accepted = Some(tool);
                }
                Do::Iterate(tool) => {
                    accept(cx, tool);
                    *accepted = None;
                    *saved = None;
                    let params = TcpParams {
                        method: *method,
                        ..TcpParams::default()
                    };
                    cx.act(Action::Note(
                        Level::Info,
                        "iterate: calibrate again from the calibrated tool".into(),
                    ));
                    run.start(cx, ProcedureRequest::CalibrateTcp(Box::new(params)));
                }
                Do::Discard => {
                    run.forget();
                    *accepted = None;
                    *saved = None;
                    *message = None;
                    *shown = 2;
                    *last_key = None;
                }
                Do::Show(s) => *shown = s,
                Do::GoTo(target) => {
                    wizard::go_to(cx, ToolKind::Sensor, target, "the calibration seam");
                }
                Do::SaveDialog => {
                    let ctx = ui.ctx().clone();
                    cx.dialogs.request(
                        &ctx,
                        SAVE_DIALOG,
                        DialogSpec {
                            title: "Save the calibrated sensor tool".into(),
                            kind: DialogKind::Save {
                                file_name: "sensor-calibrated.tool.json".into(),
                            },
                            filters: vec![("Tool file".into(), vec!["json".into()])],
                        },
                    );
                }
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

/// Send the calibrated tool to the cell's tool table.
fn accept(cx: &mut PanelContext<'_>, tool: [f64; 6]) {
    let tool = Location::from_array(tool);
    cx.act(Action::Note(
        Level::Info,
        format!("calibrated sensor tool accepted: {tool}"),
    ));
    cx.act(Action::Send(Command::SetTool {
        kind: ToolKind::Sensor,
        tool,
    }));
}

fn not_yet(ui: &mut egui::Ui, p: &Palette) {
    muted(ui, p, "Run the calibration first (step 3).");
}

#[allow(clippy::too_many_arguments)]
fn step_items(
    live: &crate::ui::live::LiveState,
    phase: &Phase<'_>,
    cphase: &Phase<'_>,
    view: Option<&TcpView>,
    accepted: Option<[f64; 6]>,
    saved: Option<&str>,
    start: Option<&Location>,
) -> Vec<StepItem> {
    let at_seam = at_pose(live, ToolKind::Sensor, start);
    let done = view.is_some();
    let position = StepItem {
        title: STEPS[0],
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
    };
    let center = StepItem {
        title: STEPS[1],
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
    };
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
    let measure = StepItem {
        title: STEPS[2],
        note,
        mark,
        enabled: true,
    };
    let result = StepItem {
        title: STEPS[3],
        note: view.map_or_else(
            || "V, the error table, σ".into(),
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
    let ver = view.and_then(|v| v.verification.as_ref());
    let verification = StepItem {
        title: STEPS[4],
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
    vec![position, center, measure, result, verification, save]
}

/// The live sensor reading in one line.
fn live_reading(ui: &mut egui::Ui, cx: &PanelContext<'_>) {
    let p = cx.palette;
    match cx.live.sensor.last {
        Some(r) if r.is_valid() => {
            if let Some(pt) = r.point {
                ui.horizontal(|ui| {
                    pill(ui, &p, Status::Good, "Seam in view");
                    ui.label(
                        RichText::new(format!(
                            "ys {} mm · zs {} mm · ρs {}°",
                            num(pt.ys_mm, 3),
                            num(pt.zs_mm, 3),
                            num(pt.rho_deg, 1)
                        ))
                        .monospace(),
                    );
                });
            }
        }
        Some(_) => {
            pill(
                ui,
                &p,
                Status::Attention,
                "Seam lost: the sensor does not see the seam",
            );
        }
        None => {
            muted(ui, &p, "No live sensor reading (the stream is off).");
        }
    }
}

fn position_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    n: usize,
    start: Option<Location>,
    phase: &Phase<'_>,
    todo: &mut Vec<Do>,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        n,
        "Position the sensor over the calibration seam",
        "The straight butt seam of the two calibration plates: xs along the seam, the laser line across it.",
    );
    ui.horizontal_top(|ui| {
        illustrate::seam_positioning(ui, &p, Vec2::new(400.0, 225.0));
        ui.add_space(10.0);
        ui.vertical(|ui| {
            ui.label(RichText::new("Do this").strong());
            ui.label("1. Jog the sensor over the seam on the Pendant (ys ≈ 0, zs ≈ 0),");
            ui.label("    or let the robot go to the calibration start of this cell:");
            let can = cx.live.can_jog().is_ok() && start.is_some();
            ui.horizontal(|ui| {
                if ui
                    .add_enabled(can, Button::new(RichText::new("Go to the calibration seam").strong()))
                    .on_hover_text("Joint move of the sensor TCP to the cell's calibration start (sensor tool active)")
                    .clicked()
                    && let Some(t) = start
                {
                    todo.push(Do::GoTo(t));
                }
                if ui.link("Jog on the Pendant").clicked() {
                    cx.act(Action::Show(Panel::Pendant));
                }
            });
            ui.label("2. Check that the sensor sees the seam:");
            live_reading(ui, cx);
            ui.add_space(4.0);
            let moving = cx.live.status().is_some_and(|s| s.moving);
            if at_pose(cx.live, ToolKind::Sensor, start.as_ref()) {
                pill(ui, &p, Status::Good, "At the calibration seam, sensor tool active");
            } else if moving {
                pill(ui, &p, Status::Info, "Moving…");
            } else if let Err(why) = cx.live.can_jog() {
                pill(ui, &p, Status::Attention, &format!("Cannot move: {why}"));
            } else {
                pill(ui, &p, Status::Idle, "Not at the calibration start");
            }
            if cx
                .live
                .snapshot
                .as_ref()
                .is_some_and(|s| s.tool_kind != ToolKind::Sensor)
            {
                muted(ui, &p, "The laser tool is active; the calibration works with the sensor tool.");
            }
            ui.add_space(8.0);
            ui.horizontal(|ui| {
                if ui.button("Next: center on seam").clicked() {
                    todo.push(Do::Show(1));
                }
                if !phase.active() && ui.button("Skip to measure").clicked() {
                    todo.push(Do::Show(2));
                }
            });
        });
    });
}

fn center_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    n: usize,
    cphase: &Phase<'_>,
    todo: &mut Vec<Do>,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        n,
        "Center on seam",
        "The robot servos the sensor until it reads ys = zs = ρs = 0. The calibration centres again by itself; this checks the seam is in view.",
    );
    ui.horizontal_top(|ui| {
        illustrate::center_on_seam(ui, &p, Vec2::new(400.0, 225.0));
        ui.add_space(10.0);
        ui.vertical(|ui| {
            let busy = cphase.active();
            if ui
                .add_enabled(
                    cx.live.can_jog().is_ok() && !busy,
                    Button::new(RichText::new("Center on seam").strong()),
                )
                .on_hover_text("Servo the TCP until the sensor reads ys = zs = ρs = 0")
                .clicked()
            {
                todo.push(Do::Center);
            }
            ui.add_space(4.0);
            match cphase {
                Phase::Starting | Phase::Running(_) | Phase::Awaiting(..) => {
                    ui.horizontal(|ui| {
                        ui.spinner();
                        ui.label("Centering on the seam…");
                    });
                }
                Phase::Done(_, ProcedureOutcome::Centered(c)) => {
                    notice(ui, &p, Status::Good, |ui| {
                        ui.label(RichText::new(centred_note(c.steps)).strong().color(p.good));
                        ui.label(
                            RichText::new(format!(
                                "ys {} mm · zs {} mm · ρs {}°",
                                num(c.point.ys_mm, 3),
                                num(c.point.zs_mm, 3),
                                num(c.point.rho_deg, 1)
                            ))
                            .monospace(),
                        );
                    });
                }
                Phase::Failed(_, e) => failure(ui, &p, cx.live, e),
                _ => {
                    live_reading(ui, cx);
                }
            }
            ui.add_space(8.0);
            if ui.button("Next: measure").clicked() {
                todo.push(Do::Show(2));
            }
        });
    });
}

fn measure_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    n: usize,
    method: &mut TcpMethod,
    phase: &Phase<'_>,
    preflight: Option<&wizard::PreflightLine>,
    todo: &mut Vec<Do>,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        n,
        "Measure",
        "The robot turns the sensor about its own axes over the seam and records ys and zs at every pose.",
    );
    let active = phase.active();
    ui.horizontal_top(|ui| {
        let left = (ui.available_width() * 0.5).clamp(360.0, 520.0);
        wizard::column(ui, left, |ui| {
            ui.label(RichText::new("Method").strong());
            for (m, label, why) in METHODS {
                ui.horizontal(|ui| {
                    let r = ui.add_enabled(
                        !active,
                        Button::selectable(*method == m, RichText::new(label).strong())
                            .min_size(vec2(190.0, 28.0)),
                    );
                    if r.clicked() {
                        *method = m;
                    }
                });
                ui.label(RichText::new(why).color(p.muted).size(12.5));
                ui.add_space(2.0);
            }
            ui.add_space(6.0);
            let can = cx.live.can_jog().is_ok() && !active;
            ui.horizontal(|ui| {
                let label = if matches!(phase, Phase::Failed(..)) {
                    "Try again"
                } else {
                    "Start calibration"
                };
                if ui
                    .add_enabled(
                        can,
                        Button::new(RichText::new(label).strong()).min_size(vec2(170.0, 34.0)),
                    )
                    .on_hover_text(
                        "Starts where the robot is: the sensor over the calibration seam",
                    )
                    .clicked()
                {
                    todo.push(Do::Start);
                }
                if matches!(phase, Phase::Running(_) | Phase::Awaiting(..))
                    && ui
                        .button("Abort")
                        .on_hover_text("End the calibration; the robot stops (STOP does the same)")
                        .clicked()
                {
                    todo.push(Do::Abort);
                }
            });
            if let Some(l) = preflight
                && !active
            {
                l.show(ui, &p);
            }
            if let Err(why) = cx.live.can_jog()
                && !active
            {
                muted(ui, &p, format!("Cannot start: {why}."));
            }
            ui.add_space(6.0);
            match phase {
                Phase::Awaiting(_, req) if req.kind == ConfirmKind::Positioned => {
                    confirm_positioned(
                        ui,
                        cx,
                        req,
                        "Yes, the sensor is over the seam",
                        "No, cancel",
                    );
                }
                Phase::Awaiting(_, req) => {
                    confirm_positioned(ui, cx, req, "Confirm", "Decline");
                }
                Phase::Failed(_, e) => failure(ui, &p, cx.live, e),
                Phase::Done(..) => {
                    notice(ui, &p, Status::Good, |ui| {
                        ui.label(RichText::new("Calibrated").strong().color(p.good));
                        if ui.button("Show the result").clicked() {
                            todo.push(Do::Show(3));
                        }
                    });
                }
                Phase::Starting => {
                    ui.horizontal(|ui| {
                        ui.spinner();
                        ui.label("Starting…");
                    });
                }
                _ => {}
            }
        });
        ui.add_space(12.0);
        ui.vertical(|ui| {
            progress(ui, &p, phase);
        });
    });
}

/// The measurement's progress: the step, the bar, the orientation.
fn progress(ui: &mut egui::Ui, p: &Palette, phase: &Phase<'_>) {
    let Some(run) = phase.run() else {
        illustrate::rotation(ui, p, Vec2::new(380.0, 214.0), [0.0, 28.0, 0.0]);
        muted(
            ui,
            p,
            "Each rotation turns the sensor about its own TCP; a wrong TCP moves off the seam, and the readings show by how much.",
        );
        return;
    };
    if let Some((i, total, name)) = &run.step {
        ui.label(RichText::new(format!("Step {i} of {total}: {name}")).strong());
    }
    let (fraction, message) = run.progress.clone().unwrap_or((0.0, "waiting".to_owned()));
    let fraction = if matches!(phase, Phase::Done(..)) {
        1.0
    } else {
        fraction
    };
    ui.add(
        egui::ProgressBar::new(fraction as f32)
            .desired_width(ui.available_width().min(380.0))
            .show_percentage(),
    );
    ui.label(RichText::new(message).color(p.muted));
    let o = reports::live_orientation(&run.events);
    let angles = o.as_ref().map_or([0.0; 3], |o| o.angles_deg);
    illustrate::rotation(ui, p, Vec2::new(380.0, 200.0), angles);
    if let Some(o) = o {
        ui.label(RichText::new(format!("Last measured: {}", o.label)).strong());
        ui.label(
            RichText::new(format!(
                "about xs {:+.1}° · ys {:+.1}° · zs {:+.1}°",
                o.angles_deg[0], o.angles_deg[1], o.angles_deg[2]
            ))
            .monospace(),
        );
        if let Some([ys, zs, rho]) = o.reading {
            ui.label(
                RichText::new(format!(
                    "reading ys {} mm · zs {} mm · ρs {}° · {} readings",
                    num(ys, 3),
                    num(zs, 3),
                    num(rho, 1),
                    o.count
                ))
                .color(p.muted),
            );
        }
    }
}

fn result_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    n: usize,
    v: &TcpView,
    accepted: Option<[f64; 6]>,
    todo: &mut Vec<Do>,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        n,
        "Result",
        "The correction V of the assumed TCP, its predicted σ, and the calibrated tool. Accept it into the cell, or iterate.",
    );
    accept_row(ui, cx, v, accepted, todo, true);
    ui.add_space(8.0);
    ui.horizontal_top(|ui| {
        let left = (ui.available_width() * 0.55).max(420.0);
        wizard::column(ui, left, |ui| {
            tool_grid(
                ui,
                &p,
                "tcp-result-tools",
                &[
                    ("Assumed", Some(v.assumed)),
                    ("Calibrated", Some(v.calibrated)),
                    ("Simulator truth", v.truth),
                ],
            );
            ui.add_space(6.0);
            Grid::new("tcp-result-um")
                .num_columns(5)
                .spacing([14.0, 3.0])
                .show(ui, |ui| {
                    ui.label("");
                    for h in ["x", "y", "z", ""] {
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
            ui.label(RichText::new("V per iteration").strong());
            iteration_grid(ui, &p, "tcp-iterations", &v.iterations);
            if let Some(b) = v.best {
                muted(
                    ui,
                    &p,
                    format!(
                        "{} of {} planned poses used ({} of {} candidates reachable), χ² = {:.1} / {} dof{}.",
                        b.poses_used,
                        b.planned,
                        b.candidates.1,
                        b.candidates.0,
                        b.chi2.0,
                        b.chi2.1,
                        if b.flagged > 0 {
                            format!(", {} left out as bad measurements", b.flagged)
                        } else {
                            String::new()
                        }
                    ),
                );
            }
        });
        ui.add_space(12.0);
        ui.vertical(|ui| {
            ui.label(RichText::new("Error table (eq. 7)").strong());
            error_table(ui, &p, v);
            ui.add_space(4.0);
            illustrate::tcp_vector(ui, &p, Vec2::new(300.0, 150.0), v.correction_um);
        });
    });
}

/// Accept / iterate / discard.
fn accept_row(
    ui: &mut egui::Ui,
    cx: &PanelContext<'_>,
    v: &TcpView,
    accepted: Option<[f64; 6]>,
    todo: &mut Vec<Do>,
    iterate: bool,
) {
    let p = cx.palette;
    let in_cell = cx
        .live
        .snapshot
        .as_ref()
        .map(|s| s.tools.sensor.to_array())
        .is_some_and(|t| (0..6).all(|i| (t[i] - v.calibrated[i]).abs() < 1e-6));
    let busy = cx.live.busy();
    ui.horizontal(|ui| {
        if accepted.is_some() && in_cell {
            pill(ui, &p, Status::Good, "Accepted: the cell's sensor tool");
        } else if ui
            .add_enabled(
                !busy && cx.live.snapshot.is_some(),
                Button::new(RichText::new("Accept this tool").strong()).min_size(vec2(160.0, 32.0)),
            )
            .on_hover_text("Set the calibrated tool in the cell's tool table (SetTool)")
            .clicked()
        {
            todo.push(Do::Accept(v.calibrated));
        }
        if iterate {
            if ui
                .add_enabled(
                    !busy && cx.live.can_jog().is_ok(),
                    Button::new("Iterate from this tool").min_size(vec2(0.0, 32.0)),
                )
                .on_hover_text(
                    "Set this tool in the cell and calibrate again from it: the new V shows what is left",
                )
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
        }
        if v.verification.is_some() && ui.button("Next: verification").clicked() {
            todo.push(Do::Show(4));
        }
    });
}

/// Table 1 for the run's angles and noise: the chosen rows highlighted.
fn error_table(ui: &mut egui::Ui, p: &Palette, v: &TcpView) {
    Grid::new("tcp-error-table")
        .num_columns(6)
        .striped(true)
        .spacing([12.0, 3.0])
        .show(ui, |ui| {
            for h in ["About", "Method", "θ", "ΔVx", "ΔVy", "ΔVz"] {
                ui.label(RichText::new(h).color(p.muted));
            }
            ui.end_row();
            // A rotation that gives no component by a method has no row.
            for r in v
                .table
                .iter()
                .filter(|r| r.d_um.iter().any(Option::is_some))
            {
                ui.label(&r.axis);
                ui.label(r.method);
                ui.label(format!("{:.0}°", r.theta_deg));
                for i in 0..3 {
                    let text = r.d_um[i].map_or_else(|| "—".to_owned(), |x| format!("±{x:.1}"));
                    let t = RichText::new(text).monospace();
                    ui.label(if r.chosen[i] {
                        t.strong().color(p.info)
                    } else {
                        t
                    });
                }
                ui.end_row();
            }
        });
    let note = if v.method == TcpMethod::Paper.name() {
        "µm, 1σ. Blue: the rows the calibration took each component from (the least error)."
    } else {
        "µm, 1σ: the paper method's single-shot errors for the same noise, for comparison; the least-squares fit above does better."
    };
    muted(ui, p, note);
}

fn verification_step(ui: &mut egui::Ui, p: &Palette, n: usize, v: &TcpView, todo: &mut Vec<Do>) {
    step_header(
        ui,
        p,
        n,
        "Verification (Fig. 4)",
        "The calibrated TCP centred on the seam and turned about xs, ys and zs: with a correct TCP every signal stays within ±ε.",
    );
    let Some(ver) = &v.verification else {
        muted(ui, p, "The verification was not run.");
        return;
    };
    ui.horizontal(|ui| {
        if ver.pass {
            pill(ui, p, Status::Good, "PASS");
        } else {
            pill(ui, p, Status::Fault, "FAIL");
        }
        let samples: usize = ver.fig.per_axis.iter().map(Vec::len).sum();
        ui.label(format!(
            "largest |xs|, |ys|, |zs| = {:.0}, {:.0}, {:.0} µm within ±{:.0} µm; {samples} samples",
            ver.max_abs_um[0], ver.max_abs_um[1], ver.max_abs_um[2], ver.fig.band_um
        ));
    });
    fig4_legend(ui, p, ver.fig.band_um);
    let h = (ui.available_height() - 70.0).clamp(200.0, 400.0);
    fig4(ui, p, "tcp-fig4", &ver.fig, h);
    for s in &ver.skipped {
        muted(ui, p, format!("Left out (the robot cannot take it): {s}"));
    }
    ui.add_space(4.0);
    if ui.button("Next: accept and save").clicked() {
        todo.push(Do::Show(5));
    }
}

#[allow(clippy::too_many_arguments)]
fn save_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    n: usize,
    v: &TcpView,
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
        "Make the calibrated tool the cell's sensor tool, and save it as a tool file with its calibration record.",
    );
    ui.horizontal_top(|ui| {
        illustrate::tool_file(
            ui,
            &p,
            Vec2::new(240.0, 150.0),
            "sensor-calibrated.tool.json",
        );
        ui.add_space(10.0);
        ui.vertical(|ui| {
            accept_row(ui, cx, v, accepted, todo, false);
            ui.add_space(6.0);
            let record = v.record(wizard::now_rfc3339(cx.live), wizard::cell_name(cx.live));
            if wizard::record_and_save(
                ui,
                cx,
                "tcp-record",
                ToolKind::Sensor,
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

/// Write the tool file.
fn save(
    cx: &mut PanelContext<'_>,
    v: &TcpView,
    name: &str,
    path: &std::path::Path,
    report: serde_json::Value,
    saved: &mut Option<String>,
    message: &mut Option<(Status, String)>,
) {
    let record = v.record(wizard::now_rfc3339(cx.live), wizard::cell_name(cx.live));
    wizard::save_tool_file(
        cx,
        ToolKind::Sensor,
        v.calibrated,
        record,
        name,
        "sensor (calibrated)",
        path,
        report,
        saved,
        message,
    );
}
