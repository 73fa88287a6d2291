//! The cell card: the 3-D view of the cell with its camera presets, and the
//! placement map of where the sensor TCP calibration fits on the table.

use egui::Vec2;

use super::PlacementMapCache;
use crate::backend::cell::ToolKind;
use crate::panels::PanelContext;
use crate::ui::view3d::{Camera, Scene, View3d};
use crate::ui::widgets::{card_sized, muted};

/// The "Cell" card: the 3-D view, and the placement map when it is shown
/// (computed again only when what it depends on changed).
pub(super) fn cell_card(
    ui: &mut egui::Ui,
    cx: &PanelContext<'_>,
    view: &mut View3d,
    show_map: &mut bool,
    map: &mut Option<PlacementMapCache>,
    w: f32,
) {
    let p = cx.palette;
    card_sized(ui, &p, "Cell", Vec2::new(w, ui.available_height()), |ui| {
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
    });
}
