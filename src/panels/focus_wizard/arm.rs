//! The focus wizard's laser steps: arming (a deliberate, visually distinct
//! card that states the power and the analyzer's rating, with the two
//! safety checks) and the caustic scans with their live plot.

use egui::{Button, Color32, Frame, Grid, Margin, RichText, Stroke, Vec2, vec2};

use super::{ARM_LABEL, CHECKS, DECLINE_LABEL, Own, Step, Todo, armed, rating_w, reached};
use crate::backend::focus::FocusParams;
use crate::backend::procedure::{ConfirmKind, ConfirmRequest, ProcedureError};
use crate::panels::wizard::plots::caustic;
use crate::panels::wizard::reports;
use crate::panels::wizard::{
    Do, WizardStep, column, failure, illustrate, run_progress, step_header,
};
use crate::ui::panel::PanelContext;
use crate::ui::run::Phase;
use crate::ui::theme::Status;
use crate::ui::widgets::{muted, pill};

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

pub(super) fn arm_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    s: Step,
    power_w: f64,
    checks: &mut [bool; 2],
    phase: &Phase<'_>,
    todo: &mut Todo,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        s.number(),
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
                                todo.push(Do::Own(Own::Decline));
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
                                todo.push(Do::Own(Own::Arm));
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

pub(super) fn caustics_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    s: Step,
    phase: &Phase<'_>,
    todo: &mut Todo,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        s.number(),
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
        column(ui, left, |ui| {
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
                run_progress(ui, &p, r, matches!(phase, Phase::Done(..)), 320.0);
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
                todo.push(Do::Show(Step::Result));
            }
        });
    });
    if let Phase::Failed(_, e) = phase
        && reached(phase) >= 3
    {
        failure(ui, &p, cx.live, e);
        if ui.button("Back to step 1").clicked() {
            todo.push(Do::Show(Step::Position));
        }
    }
}
