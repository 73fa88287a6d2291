//! The sensor wizard's first three steps: put the sensor over the seam,
//! center on seam, and measure (the method, the start, the procedure's
//! question, the progress and the orientation being measured).

use egui::{Button, RichText, Vec2, vec2};

use super::{METHODS, Own, Step, Todo, centred_note};
use crate::backend::cell::ToolKind;
use crate::backend::procedure::ConfirmKind;
use crate::backend::tcp::TcpMethod;
use crate::geometry::Location;
use crate::panels::wizard::reports;
use crate::panels::wizard::{
    Do, PreflightLine, WizardStep, at_pose, column, confirm_positioned, failure, illustrate,
    notice, run_progress, step_header,
};
use crate::runtime::ProcedureOutcome;
use crate::ui::actions::Action;
use crate::ui::panel::{Panel, PanelContext};
use crate::ui::run::Phase;
use crate::ui::theme::{Palette, Status};
use crate::ui::widgets::{muted, num, pill};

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

pub(super) fn position_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    s: Step,
    start: Option<Location>,
    phase: &Phase<'_>,
    todo: &mut Todo,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        s.number(),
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
                    todo.push(Do::Show(Step::Center));
                }
                if !phase.active() && ui.button("Skip to measure").clicked() {
                    todo.push(Do::Show(Step::Measure));
                }
            });
        });
    });
}

pub(super) fn center_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    s: Step,
    cphase: &Phase<'_>,
    todo: &mut Todo,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        s.number(),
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
                todo.push(Do::Own(Own::Center));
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
                todo.push(Do::Show(Step::Measure));
            }
        });
    });
}

pub(super) fn measure_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    s: Step,
    method: &mut TcpMethod,
    phase: &Phase<'_>,
    preflight: Option<&PreflightLine>,
    todo: &mut Todo,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        s.number(),
        "Measure",
        "The robot turns the sensor about its own axes over the seam and records ys and zs at every pose.",
    );
    let active = phase.active();
    ui.horizontal_top(|ui| {
        let left = (ui.available_width() * 0.5).clamp(360.0, 520.0);
        column(ui, left, |ui| {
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
                            todo.push(Do::Show(Step::Result));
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
    run_progress(ui, p, run, matches!(phase, Phase::Done(..)), 380.0);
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
