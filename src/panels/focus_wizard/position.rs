//! The focus wizard's first step: put the laser focus over the beam
//! analyzer, choose the method and the power, start, and answer the
//! procedure's position question.

use egui::{Button, RichText, Vec2, vec2};

use super::{METHODS, Step, Todo, rating_w, reached};
use crate::backend::cell::ToolKind;
use crate::backend::focus::FocusMethod;
use crate::backend::procedure::ConfirmKind;
use crate::geometry::Location;
use crate::panels::wizard::{
    Do, PreflightLine, WizardStep, at_pose, confirm_positioned, failure, illustrate, notice,
    step_header,
};
use crate::ui::actions::Action;
use crate::ui::panel::{Panel, PanelContext};
use crate::ui::run::Phase;
use crate::ui::theme::Status;
use crate::ui::widgets::{muted, pill};

#[allow(clippy::too_many_arguments)]
pub(super) fn position_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    s: Step,
    start: Option<Location>,
    method: &mut FocusMethod,
    power_w: &mut f64,
    phase: &Phase<'_>,
    preflight: Option<&PreflightLine>,
    todo: &mut Todo,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        s.number(),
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
                            todo.push(Do::Show(Step::Arm));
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
