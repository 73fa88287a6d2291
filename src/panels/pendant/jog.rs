//! The jog card: world or tool axes, the step, one step per press or hold
//! to jog, and the speed override capped at the safety guard's limit.

use std::time::Duration;

use egui::{Button, RichText, Slider, Vec2};

use crate::panels::PanelContext;
use crate::runtime::{Command, JogFrame, Level};
use crate::ui::actions::{Action, HoldJog};
use crate::ui::widgets::{card_sized, muted, num};

use super::{AXES, STEPS_DEG, STEPS_MM, jog_label};

pub(super) fn jog_card(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    held: &mut Option<HoldJog>,
    w: f32,
) {
    let p = cx.palette;
    let can = cx.live.can_jog();
    let limit = cx.live.speed_limit_mm_s();
    cx.prefs.speed_mm_s = cx.prefs.speed_mm_s.clamp(1.0, limit);
    let step_i = cx.prefs.jog_step.min(STEPS_MM.len() - 1);
    cx.prefs.jog_step = step_i;
    let mut held_now = None;
    card_sized(ui, &p, "Jog", Vec2::new(w, 0.0), |ui| {
        egui::Grid::new("jog-settings")
            .num_columns(2)
            .spacing([8.0, 6.0])
            .show(ui, |ui| {
                muted(ui, &p, "Frame");
                ui.horizontal(|ui| {
                    ui.selectable_value(&mut cx.prefs.jog_frame, JogFrame::World, "World");
                    ui.selectable_value(&mut cx.prefs.jog_frame, JogFrame::Tool, "Tool");
                });
                ui.end_row();
                muted(ui, &p, "Mode");
                ui.horizontal(|ui| {
                    ui.selectable_value(&mut cx.prefs.jog_continuous, false, "Step");
                    ui.selectable_value(&mut cx.prefs.jog_continuous, true, "Hold to jog");
                });
                ui.end_row();
                muted(ui, &p, "Step");
                ui.add_enabled_ui(!cx.prefs.jog_continuous, |ui| {
                    ui.horizontal(|ui| {
                        for (i, (mm, deg)) in STEPS_MM.iter().zip(STEPS_DEG).enumerate() {
                            let text = format!("{mm}");
                            ui.selectable_value(&mut cx.prefs.jog_step, i, text)
                                .on_hover_text(format!("{mm} mm, {deg}° for rotations"));
                        }
                        muted(ui, &p, "mm");
                    });
                });
                ui.end_row();
                muted(ui, &p, "Speed");
                ui.add(
                    Slider::new(&mut cx.prefs.speed_mm_s, 1.0..=limit)
                        .suffix(" mm/s")
                        .fixed_decimals(0),
                )
                .on_hover_text(format!(
                    "Speed override for jogs and moves; the safety guard's limit is {limit:.0} mm/s"
                ));
                ui.end_row();
            });
        ui.add_space(4.0);
        let tcp = cx.live.snapshot.as_ref().map(|s| s.robot.tcp.decompose());
        let step = STEPS_MM[cx.prefs.jog_step];
        let step_deg = STEPS_DEG[cx.prefs.jog_step];
        ui.add_enabled_ui(can.is_ok(), |ui| {
            egui::Grid::new("jog-axes")
                .num_columns(4)
                .spacing([8.0, 5.0])
                .show(ui, |ui| {
                    for axis in 0..6 {
                        ui.label(RichText::new(AXES[axis]).strong().color(if axis < 3 {
                            p.axes[axis]
                        } else {
                            p.axes[axis - 3]
                        }));
                        for positive in [false, true] {
                            // Drag sense too: a press held longer than a click
                            // stays "down on" the button.
                            let r = ui.add(
                                Button::new(RichText::new(jog_label(axis, positive)).size(15.0))
                                    .min_size(Vec2::new(70.0, 30.0))
                                    .sense(egui::Sense::click_and_drag()),
                            );
                            let sign = if positive { 1.0 } else { -1.0 };
                            if cx.prefs.jog_continuous {
                                if r.is_pointer_button_down_on() || r.dragged() {
                                    held_now = Some(HoldJog {
                                        frame: cx.prefs.jog_frame,
                                        axis,
                                        direction: sign,
                                        speed_mm_s: cx.prefs.speed_mm_s,
                                    });
                                }
                            } else if r.clicked() {
                                let (s, unit) = if axis < 3 {
                                    (step, "mm")
                                } else {
                                    (step_deg, "°")
                                };
                                cx.act(Action::Note(
                                    Level::Info,
                                    format!(
                                        "jog {:?} {} {:+} {unit}",
                                        cx.prefs.jog_frame,
                                        AXES[axis],
                                        sign * s
                                    )
                                    .to_lowercase(),
                                ));
                                cx.act(Action::Send(Command::Jog {
                                    frame: cx.prefs.jog_frame,
                                    axis,
                                    step: sign * s,
                                    speed_mm_s: cx.prefs.speed_mm_s,
                                }));
                            }
                        }
                        let value = tcp.map_or_else(
                            || "—".to_owned(),
                            |t| {
                                let v = t.to_array();
                                match (cx.prefs.jog_frame, axis) {
                                    (JogFrame::World, 0..=2) => format!("{} mm", num(v[axis], 3)),
                                    _ => String::new(),
                                }
                            },
                        );
                        ui.label(RichText::new(value).monospace().color(p.muted));
                        ui.end_row();
                    }
                });
        });
        if let Err(why) = can {
            ui.label(RichText::new(format!("Jog disabled: {why}")).color(p.attention));
        } else if cx.prefs.jog_continuous {
            muted(ui, &p, "Hold a button to move; release to stop.");
        }
    });
    match (*held, held_now) {
        (_, Some(h)) => {
            if held.is_none() {
                cx.act(Action::Note(
                    Level::Info,
                    format!(
                        "hold-to-jog {:?} {}{}",
                        h.frame,
                        if h.direction > 0.0 { "+" } else { "-" },
                        AXES[h.axis]
                    )
                    .to_lowercase(),
                ));
            }
            cx.act(Action::HoldJog(h));
            ui.ctx().request_repaint_after(Duration::from_millis(20));
        }
        (Some(_), None) => cx.act(Action::ReleaseJog),
        (None, None) => {}
    }
    *held = held_now;
}
