//! The pendant: jog in world or tool axes (one step per press, or hold to
//! jog), the speed override (capped at the safety guard's limit), move to a
//! typed location in the calculator's syntax, the TCP location as V+ prints
//! it and the joints, the live sensor reading with its 200 Hz strip chart,
//! and the 3-D view of the cell.

use std::time::Duration;

use egui::{Button, Layout, RichText, Slider, TextEdit, Vec2};

use super::PanelContext;
use crate::backend::cell::ToolKind;
use crate::backend::center::CenterParams;
use crate::backend::devices::MotionKind;
use crate::geometry::expr;
use crate::runtime::{Command, JogFrame, Level, ProcedureRequest};
use crate::ui::actions::{Action, HoldJog};
use crate::ui::strip_chart::{ChartView, StripChart, Trace};
use crate::ui::theme::{Palette, Status};
use crate::ui::view3d::{Camera, Scene, View3d};
use crate::ui::widgets::{card_sized, muted, num, pill, readout, value_cell};

/// Jog steps for translations (mm).
pub const STEPS_MM: [f64; 4] = [0.01, 0.1, 1.0, 10.0];
/// Jog steps for rotations (deg), same index as [`STEPS_MM`].
pub const STEPS_DEG: [f64; 4] = [0.01, 0.1, 1.0, 5.0];
/// Axis names of the jog rows.
pub const AXES: [&str; 6] = ["X", "Y", "Z", "Rx", "Ry", "Rz"];
/// Strip-chart windows offered (s).
pub const WINDOWS_S: [(f64, &str); 4] = [
    (10.0, "10 s"),
    (60.0, "1 min"),
    (600.0, "10 min"),
    (3600.0, "1 h"),
];

/// The label of the move-to field.
pub const MOVE_TARGET_LABEL: &str = "TCP target in the world";

/// The label of a jog button: `−X`, `+Rz`, …
#[must_use]
pub fn jog_label(axis: usize, positive: bool) -> String {
    format!("{}{}", if positive { "+" } else { "\u{2212}" }, AXES[axis])
}

/// The pendant's state.
#[derive(Debug)]
pub struct PendantPanel {
    expr: String,
    expr_error: Option<(usize, String)>,
    kind: MotionKind,
    held: Option<HoldJog>,
    chart_mm: StripChart,
    chart_deg: StripChart,
    view: View3d,
    /// Show where on the table the sensor TCP calibration fits.
    show_map: bool,
    /// The map, with what it was computed for (table height, seam yaw, tool).
    map: Option<PlacementMapCache>,
}

/// A placement map and what it was computed for.
#[derive(Debug)]
struct PlacementMapCache {
    key: [f64; 8],
    points: crate::backend::tcp::preflight::PlacementMap,
    z_mm: f64,
}

impl Default for PendantPanel {
    fn default() -> Self {
        Self {
            expr: String::new(),
            expr_error: None,
            kind: MotionKind::Linear,
            held: None,
            chart_mm: StripChart::default(),
            chart_deg: StripChart::default(),
            view: View3d::default(),
            show_map: false,
            map: None,
        }
    }
}

impl PendantPanel {
    /// Draw the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let Self {
            expr,
            expr_error,
            kind,
            held,
            chart_mm,
            chart_deg,
            view,
            show_map,
            map,
        } = self;
        let p = cx.palette;
        let total = ui.available_width();
        let gap = ui.spacing().item_spacing.x;
        let w_a = 318.0;
        let w_b = ((total - w_a - 2.0 * gap) * 0.5).max(360.0);
        let w_c = (total - w_a - w_b - 2.0 * gap).max(200.0);
        let h = ui.available_height();
        ui.horizontal_top(|ui| {
            ui.allocate_ui_with_layout(
                Vec2::new(w_a, h),
                Layout::top_down(egui::Align::Min),
                |ui| {
                    jog_card(ui, cx, held, w_a);
                    move_card(ui, cx, expr, expr_error, kind, w_a);
                    goto_card(ui, cx, w_a);
                },
            );
            ui.allocate_ui_with_layout(
                Vec2::new(w_b, h),
                Layout::top_down(egui::Align::Min),
                |ui| {
                    location_card(ui, cx, w_b);
                    sensor_card(ui, cx, chart_mm, chart_deg, w_b);
                },
            );
            ui.allocate_ui_with_layout(
                Vec2::new(w_c, h),
                Layout::top_down(egui::Align::Min),
                |ui| {
                    card_sized(
                        ui,
                        &p,
                        "Cell",
                        Vec2::new(w_c, ui.available_height()),
                        |ui| {
                            ui.horizontal(|ui| {
                                let cam = &mut view.camera;
                                muted(ui, &p, "View");
                                if ui.small_button("Iso").clicked() {
                                    *cam = Camera {
                                        perspective: cam.perspective,
                                        ..Camera::default()
                                    };
                                }
                                if ui.small_button("Top").clicked() {
                                    *cam = cam.top();
                                }
                                if ui.small_button("Front").clicked() {
                                    *cam = cam.front();
                                }
                                if ui.small_button("Side").clicked() {
                                    *cam = cam.side();
                                }
                                ui.separator();
                                ui.checkbox(&mut cam.perspective, "Perspective");
                            });
                            ui.horizontal(|ui| {
                                ui.checkbox(show_map, "Placement map (sensor TCP calibration)").on_hover_text(
                                    "Where on the table (at the calibration seam's height) the sensor TCP calibration fits: green comfortably, amber barely, red not at all",
                                );
                            });
                            let live = cx.live;
                            let model = live.model();
                            let snap = live.snapshot.as_deref();
                            if *show_map {
                                // At the calibration seam's height and along
                                // its direction (else where the TCP is now).
                                let start = live
                                    .connection()
                                    .and_then(|c| c.layout.calibration_start)
                                    .or_else(|| snap.map(|s| s.robot.tcp));
                                let tool = snap.map(|s| s.tools.sensor);
                                if let (Some(start), Some(tool)) = (start, tool) {
                                    let z = start.position().z;
                                    let xa = start.x_axis();
                                    let yaw = xa.y.atan2(xa.x).to_degrees();
                                    let t = tool.to_array();
                                    let key = [z, yaw, t[0], t[1], t[2], t[3], t[4], t[5]];
                                    if map
                                        .as_ref()
                                        .is_none_or(|m| (0..8).any(|k| (m.key[k] - key[k]).abs() > 1e-6))
                                    {
                                        *map = Some(PlacementMapCache {
                                            key,
                                            points: crate::backend::tcp::preflight::placement_map(
                                                &model,
                                                &tool,
                                                z,
                                                yaw,
                                                crate::backend::tcp::TcpParams::default().theta_deg,
                                            ),
                                            z_mm: z,
                                        });
                                    }
                                }
                            }
                            let placement = map
                                .as_ref()
                                .filter(|_| *show_map)
                                .map(|m| (&m.points, m.z_mm));
                            let scene = Scene {
                                scenario: live.scenario().map(AsRef::as_ref),
                                model: &model,
                                joints: snap.map(|s| &s.robot.joints),
                                flange: snap.map(|s| s.robot.flange),
                                tools: snap.map(|s| s.tools),
                                active: snap.map_or(ToolKind::Sensor, |s| s.tool_kind),
                                path: &[],
                                placement,
                            };
                            let size = Vec2::new(
                                ui.available_width(),
                                (ui.available_height() - 4.0).max(150.0),
                            );
                            view.show(ui, &scene, &p, size);
                        },
                    );
                },
            );
        });
    }
}

fn jog_card(ui: &mut egui::Ui, cx: &mut PanelContext<'_>, held: &mut Option<HoldJog>, w: f32) {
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

fn move_card(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    expr_text: &mut String,
    expr_error: &mut Option<(usize, String)>,
    kind: &mut MotionKind,
    w: f32,
) {
    let p = cx.palette;
    card_sized(ui, &p, "Move to", Vec2::new(w, 0.0), |ui| {
        let label = muted(ui, &p, MOVE_TARGET_LABEL);
        let r = ui
            .add(
                TextEdit::singleline(expr_text)
                    .font(egui::TextStyle::Monospace)
                    .hint_text("trans(650, 0, -580, 0, 180, 0) : rx(10)")
                    .desired_width(f32::INFINITY),
            )
            .labelled_by(label.id);
        let r = r.on_hover_text("The TCP's target in the world, in the calculator's syntax: trans, :, rx/ry/rz, inverse, shift, frame, joints");
        let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        let mut go = enter;
        ui.horizontal(|ui| {
            ui.selectable_value(kind, MotionKind::Linear, "Linear")
                .on_hover_text("Straight line of the TCP (V+ MOVES)");
            ui.selectable_value(kind, MotionKind::Joint, "Joint")
                .on_hover_text("Joint-interpolated (V+ MOVE)");
            ui.separator();
            if ui
                .add_enabled(cx.live.snapshot.is_some(), Button::new("Here"))
                .on_hover_text("Put the current TCP location in the field")
                .clicked()
                && let Some(s) = &cx.live.snapshot
            {
                let v = s.robot.tcp.decompose().to_array();
                *expr_text = format!(
                    "trans({}, {}, {}, {}, {}, {})",
                    num(v[0], 3),
                    num(v[1], 3),
                    num(v[2], 3),
                    num(v[3], 3),
                    num(v[4], 3),
                    num(v[5], 3)
                );
                *expr_error = None;
            }
            go |= ui
                .add_enabled(
                    cx.live.can_jog().is_ok(),
                    Button::new(RichText::new("Move").strong()),
                )
                .clicked();
        });
        if go {
            match expr::eval(expr_text, &cx.live.model()) {
                Ok(target) => {
                    *expr_error = None;
                    cx.move_to(None, target, *kind, format!("move to {target}"));
                }
                Err(e) => *expr_error = Some((e.column(), e.to_string())),
            }
        }
        if let Some((col, message)) = expr_error {
            let caret = format!("{}^", " ".repeat(col.saturating_sub(1)));
            ui.label(RichText::new(expr_text.as_str()).monospace().color(p.muted));
            ui.label(RichText::new(caret).monospace().color(p.fault).strong());
            ui.label(RichText::new(message.as_str()).color(p.fault));
        }
    });
}

fn goto_card(ui: &mut egui::Ui, cx: &mut PanelContext<'_>, w: f32) {
    let p = cx.palette;
    let layout = cx.live.connection().map(|c| c.layout.clone());
    let can = cx.live.can_jog().is_ok();
    card_sized(ui, &p, "Go to", Vec2::new(w, 0.0), |ui| {
        ui.horizontal_wrapped(|ui| {
            let targets = [
                (
                    "Calibration seam",
                    layout.as_ref().and_then(|l| l.calibration_start),
                ),
                ("Seam to teach", layout.as_ref().and_then(|l| l.teach_start)),
            ];
            for (name, target) in targets {
                if ui
                    .add_enabled(can && target.is_some(), Button::new(name))
                    .on_hover_text(
                        "Joint move of the sensor TCP onto the start pose the cell's layout gives",
                    )
                    .clicked()
                    && let Some(target) = target
                {
                    cx.move_to(
                        Some(ToolKind::Sensor),
                        target,
                        MotionKind::Joint,
                        format!("go to the {}", name.to_lowercase()),
                    );
                }
            }
            if ui
                .add_enabled(can, Button::new("Center on seam"))
                .on_hover_text("Servo the TCP until the sensor reads ys = zs = ρs = 0")
                .clicked()
            {
                cx.act(Action::Send(Command::Start(
                    ProcedureRequest::CenterOnSeam(CenterParams {
                        speed_mm_s: cx.prefs.speed_mm_s.min(CenterParams::default().speed_mm_s),
                        ..CenterParams::default()
                    }),
                )));
            }
        });
    });
}

fn location_card(ui: &mut egui::Ui, cx: &mut PanelContext<'_>, w: f32) {
    let p = cx.palette;
    let snap = cx.live.snapshot.as_deref();
    let tool = snap.map_or("TCP", |s| match s.tool_kind {
        ToolKind::Sensor => "Sensor TCP",
        ToolKind::Laser => "Laser focus",
    });
    card_sized(
        ui,
        &p,
        &format!("{tool} in the world"),
        Vec2::new(w, 0.0),
        |ui| {
            let pose = snap.map(|s| s.robot.tcp.decompose().to_array());
            let v = |i: usize| pose.map_or_else(|| "—".to_owned(), |a| num(a[i], 3));
            ui.columns(2, |cols| {
                egui::Grid::new("tcp-pos")
                    .num_columns(3)
                    .spacing([6.0, 3.0])
                    .show(&mut cols[0], |ui| {
                        for (i, n) in ["X", "Y", "Z"].iter().enumerate() {
                            readout(ui, &p, n, &v(i), "mm");
                            ui.end_row();
                        }
                    });
                egui::Grid::new("tcp-rot")
                    .num_columns(3)
                    .spacing([6.0, 3.0])
                    .show(&mut cols[1], |ui| {
                        for (i, n) in ["yaw", "pitch", "roll"].iter().enumerate() {
                            readout(ui, &p, n, &v(i + 3), "°");
                            ui.end_row();
                        }
                    });
            });
            if let Some(s) = snap {
                ui.horizontal(|ui| {
                    muted(ui, &p, "WHERE");
                    ui.add(
                        egui::Label::new(
                            RichText::new(s.robot.tcp.to_string())
                                .monospace()
                                .size(12.5),
                        )
                        .selectable(true),
                    )
                    .on_hover_text("As the controller prints it: X Y Z y p r (mm, °)");
                });
            }
            ui.add_space(2.0);
            joints(ui, &p, cx, w);
        },
    );
}

fn joints(ui: &mut egui::Ui, p: &Palette, cx: &PanelContext<'_>, w: f32) {
    let model = cx.live.model();
    let q = cx.live.snapshot.as_ref().map(|s| s.robot.joints);
    let cell_w = ((w - 26.0) / 3.0 - 8.0).max(90.0);
    egui::Grid::new("joints")
        .num_columns(3)
        .spacing([8.0, 4.0])
        .show(ui, |ui| {
            for row in 0..2 {
                for col in 0..3 {
                    let j = row * 3 + col;
                    ui.allocate_ui_with_layout(
                        Vec2::new(cell_w, 30.0),
                        Layout::top_down(egui::Align::Min),
                        |ui| {
                            ui.set_width(cell_w);
                            ui.horizontal(|ui| {
                                muted(ui, p, format!("J{}", j + 1));
                                let value = q.map_or_else(
                                    || "—".to_owned(),
                                    |q| format!("{}°", num(q[j], 2)),
                                );
                                value_cell(ui, p, &value, cell_w - 30.0);
                            });
                            let (rect, _) = ui
                                .allocate_exact_size(Vec2::new(cell_w, 6.0), egui::Sense::hover());
                            let track = egui::Rect::from_center_size(
                                rect.center(),
                                Vec2::new(rect.width(), 3.0),
                            );
                            ui.painter().rect_filled(track, 1.5, p.card_stroke);
                            if let Some(q) = q {
                                let (lo, hi) = (model.joint_min_deg[j], model.joint_max_deg[j]);
                                let f = ((q[j] - lo) / (hi - lo)).clamp(0.0, 1.0) as f32;
                                let near = (q[j] - lo).min(hi - q[j]) < 10.0;
                                let x = rect.left() + f * rect.width();
                                ui.painter().rect_filled(
                                    egui::Rect::from_center_size(
                                        egui::pos2(x, rect.center().y),
                                        Vec2::new(4.0, 8.0),
                                    ),
                                    1.0,
                                    if near { p.fault } else { p.info },
                                );
                            }
                        },
                    )
                    .response
                    .on_hover_text(format!(
                        "J{}: limits {} … {}°",
                        j + 1,
                        model.joint_min_deg[j],
                        model.joint_max_deg[j]
                    ));
                }
                ui.end_row();
            }
        });
}

fn sensor_card(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    chart_mm: &mut StripChart,
    chart_deg: &mut StripChart,
    w: f32,
) {
    let p = cx.palette;
    let live = cx.live;
    card_sized(
        ui,
        &p,
        "Seam sensor",
        Vec2::new(w, ui.available_height()),
        |ui| {
            let last = live.sensor.last;
            ui.horizontal(|ui| {
                match last {
                    None => pill(ui, &p, Status::Idle, "No reading"),
                    Some(r) if r.is_valid() => pill(ui, &p, Status::Good, "Seam found"),
                    Some(_) => pill(ui, &p, Status::Attention, "Seam lost"),
                };
                let total = live.sensor.readings;
                if total > 0 {
                    muted(
                        ui,
                        &p,
                        format!(
                            "{:.0} Hz · seam lost in {:.1} % of {} readings",
                            live.sensor.rate_hz(),
                            100.0 * live.sensor.lost as f64 / total as f64,
                            total
                        ),
                    );
                }
            });
            let pt = last.and_then(|r| r.point);
            let f = |v: Option<f64>, d: usize| v.map_or_else(|| "—".to_owned(), |v| num(v, d));
            egui::Grid::new("sensor-values")
                .num_columns(6)
                .spacing([4.0, 2.0])
                .show(ui, |ui| {
                    for (i, (name, v, unit)) in [
                        ("xs", f(pt.map(|p| p.xs_mm), 3), "mm"),
                        ("ys", f(pt.map(|p| p.ys_mm), 3), "mm"),
                        ("zs", f(pt.map(|p| p.zs_mm), 3), "mm"),
                        ("ρs", f(pt.map(|p| p.rho_deg), 2), "°"),
                    ]
                    .iter()
                    .enumerate()
                    {
                        readout(ui, &p, name, v, unit);
                        if i % 2 == 1 {
                            ui.end_row();
                        }
                    }
                });
            ui.horizontal(|ui| {
                muted(ui, &p, "Window");
                for (s, name) in WINDOWS_S {
                    ui.selectable_value(&mut cx.prefs.sensor_window_s, s, name);
                }
            });
            let now = live.sensor.latest_t_s();
            let window = cx.prefs.sensor_window_s;
            let h = ((ui.available_height() - 20.0) * 0.56).max(90.0);
            chart_mm.show(
                ui,
                "sensor-mm",
                &[
                    Trace {
                        name: "ys (mm)",
                        series: &live.sensor.ys,
                        color: p.series[0],
                    },
                    Trace {
                        name: "zs (mm)",
                        series: &live.sensor.zs,
                        color: p.series[1],
                    },
                ],
                ChartView {
                    now_s: now,
                    window_s: window,
                    height: h,
                    time_label: false,
                },
            );
            let h2 = (ui.available_height() - 6.0).max(70.0);
            chart_deg.show(
                ui,
                "sensor-deg",
                &[Trace {
                    name: "ρs (°)",
                    series: &live.sensor.rho,
                    color: p.series[2],
                }],
                ChartView {
                    now_s: now,
                    window_s: window,
                    height: h2,
                    time_label: true,
                },
            );
        },
    );
}
