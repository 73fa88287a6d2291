//! A 3-D view of the cell drawn with egui's painter: the robot's links from
//! forward kinematics, the workpieces (plates, seams, the cylinder of a 3-D
//! seam), the beam analyzer's measurement plane, the sensor and laser frames,
//! and a taught path when there is one. Orbit with the primary button, pan
//! with the secondary, zoom with the wheel; perspective or orthographic.
//!
//! World axes follow the robot: z up, the work table below the shoulder.

use egui::{Align2, Color32, FontId, Pos2, Rect, Response, Sense, Shape, Stroke, Ui, Vec2};
use nalgebra::Vector3;

use super::theme::Palette;
use crate::backend::cell::{CellTools, ToolKind};
use crate::geometry::{Joints, Location, RobotModel};
use crate::sim::Scenario;
use crate::sim::workpiece::SeamShape;

/// Vertical field of view of the perspective camera (deg).
const FOV_DEG: f32 = 40.0;

/// Where the camera looks from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Azimuth about world z (deg).
    pub yaw_deg: f32,
    /// Elevation above the xy plane (deg).
    pub pitch_deg: f32,
    /// Distance from the target (mm).
    pub distance_mm: f32,
    /// The point looked at (world, mm).
    pub target: [f64; 3],
    /// Perspective (true) or orthographic.
    pub perspective: bool,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            yaw_deg: -50.0,
            pitch_deg: 30.0,
            distance_mm: 1750.0,
            target: [400.0, 20.0, -330.0],
            perspective: true,
        }
    }
}

impl Camera {
    /// Looking straight down.
    #[must_use]
    pub fn top(self) -> Self {
        Self {
            yaw_deg: -90.0,
            pitch_deg: 89.0,
            ..self
        }
    }

    /// Looking along +y (the front: x to the right, z up).
    #[must_use]
    pub fn front(self) -> Self {
        Self {
            yaw_deg: -90.0,
            pitch_deg: 0.0,
            ..self
        }
    }

    /// Looking along −x (the side).
    #[must_use]
    pub fn side(self) -> Self {
        Self {
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            ..self
        }
    }

    fn basis(&self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (y, p) = (
            f64::from(self.yaw_deg).to_radians(),
            f64::from(self.pitch_deg).to_radians(),
        );
        let back = Vector3::new(p.cos() * y.cos(), p.cos() * y.sin(), p.sin());
        let target = Vector3::from(self.target);
        let eye = target + back * f64::from(self.distance_mm);
        let forward = -back;
        let mut right = forward.cross(&Vector3::z());
        if right.norm() < 1e-9 {
            right = Vector3::x();
        }
        let right = right.normalize();
        let up = right.cross(&forward);
        (eye, right, up, forward)
    }
}

/// A camera fixed for one frame: world points to screen points.
struct Projector {
    eye: Vector3<f64>,
    right: Vector3<f64>,
    up: Vector3<f64>,
    forward: Vector3<f64>,
    center: Pos2,
    /// Screen points per mm at unit depth (perspective) or per mm (ortho).
    scale: f64,
    perspective: bool,
}

/// Closest depth drawn (mm).
const NEAR_MM: f64 = 10.0;

impl Projector {
    fn new(cam: &Camera, rect: Rect) -> Self {
        let (eye, right, up, forward) = cam.basis();
        let half_h = f64::from(rect.height()) * 0.5;
        let tan = f64::from(FOV_DEG * 0.5).to_radians().tan();
        let scale = if cam.perspective {
            half_h / tan
        } else {
            half_h / (f64::from(cam.distance_mm) * tan)
        };
        Self {
            eye,
            right,
            up,
            forward,
            center: rect.center(),
            scale,
            perspective: cam.perspective,
        }
    }

    /// View coordinates (right, up, depth).
    fn view(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let d = p - self.eye;
        Vector3::new(d.dot(&self.right), d.dot(&self.up), d.dot(&self.forward))
    }

    fn screen(&self, v: &Vector3<f64>) -> Pos2 {
        let s = if self.perspective {
            self.scale / v.z
        } else {
            self.scale
        };
        Pos2::new(
            self.center.x + (v.x * s) as f32,
            self.center.y - (v.y * s) as f32,
        )
    }

    fn point(&self, p: &Vector3<f64>) -> Option<Pos2> {
        let v = self.view(p);
        (!self.perspective || v.z > NEAR_MM).then(|| self.screen(&v))
    }

    /// A segment, clipped at the near plane.
    fn segment(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> Option<[Pos2; 2]> {
        let (mut va, mut vb) = (self.view(a), self.view(b));
        if self.perspective {
            if va.z <= NEAR_MM && vb.z <= NEAR_MM {
                return None;
            }
            if va.z <= NEAR_MM {
                va = vb + (va - vb) * ((vb.z - NEAR_MM) / (vb.z - va.z));
            } else if vb.z <= NEAR_MM {
                vb = va + (vb - va) * ((va.z - NEAR_MM) / (va.z - vb.z));
            }
        }
        Some([self.screen(&va), self.screen(&vb)])
    }
}

/// What the view shows.
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    /// The simulated cell's scenario (workpieces, analyzer); `None` on hardware.
    pub scenario: Option<&'a Scenario>,
    /// The robot's kinematics.
    pub model: &'a RobotModel,
    /// The joints (deg), when known.
    pub joints: Option<&'a Joints>,
    /// The flange (world), when known.
    pub flange: Option<Location>,
    /// The tool table.
    pub tools: Option<CellTools>,
    /// The active tool.
    pub active: ToolKind,
    /// Taught locations to draw (world).
    pub path: &'a [Location],
    /// A placement map on the table at height `.1` (mm): where the sensor
    /// TCP calibration's pose set fits comfortably, barely, or not at all.
    pub placement: Option<(&'a crate::backend::tcp::preflight::PlacementMap, f64)>,
}

/// Cached world geometry of a scenario (seams and outlines), rebuilt when the scenario changes.
#[derive(Debug, Default)]
pub struct SceneCache {
    key: usize,
    seams: Vec<(String, Vec<Vector3<f64>>)>,
    outlines: Vec<Vec<Vector3<f64>>>,
    cylinders: Vec<Vec<Vec<Vector3<f64>>>>,
    floor_z: f64,
}

impl SceneCache {
    fn update(&mut self, sc: Option<&Scenario>) {
        let key = sc.map_or(0, |s| std::ptr::from_ref(s) as usize);
        if key == self.key && key != 0 {
            return;
        }
        *self = Self {
            key,
            floor_z: -600.0,
            ..Self::default()
        };
        let Some(sc) = sc else {
            return;
        };
        let mut floor = f64::INFINITY;
        for wp in &sc.workpieces {
            self.seams.push((wp.name.clone(), wp.world_polyline(4.0)));
            floor = floor.min(wp.frame.position().z);
            match &wp.shape {
                SeamShape::CalibrationPlates { length, width, .. } => {
                    let (hx, hy) = (length * 0.5, *width);
                    self.outlines.push(rect_world(&wp.frame, -hx, hx, -hy, hy));
                }
                SeamShape::Helix { radius, .. } => {
                    let xs: Vec<f64> = wp.samples().iter().map(|s| s.1.x).collect();
                    let (x0, x1) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &x| {
                        (a.0.min(x), a.1.max(x))
                    });
                    self.cylinders
                        .push(cylinder_world(&wp.frame, x0 - 20.0, x1 + 20.0, *radius));
                }
                _ => {
                    let (mut x0, mut x1, mut y0, mut y1) = (
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                    );
                    for s in wp.samples() {
                        x0 = x0.min(s.1.x);
                        x1 = x1.max(s.1.x);
                        y0 = y0.min(s.1.y);
                        y1 = y1.max(s.1.y);
                    }
                    let m = 30.0;
                    self.outlines
                        .push(rect_world(&wp.frame, x0 - m, x1 + m, y0 - m, y1 + m));
                }
            }
        }
        if let Some(a) = &sc.analyzer {
            // The housing (about 80 mm square) and the measuring area in it.
            let h = a.half_aperture_mm.max(2.0);
            let house = (h * 4.0).max(40.0);
            self.outlines
                .push(rect_world(&a.frame, -house, house, -house, house));
            self.outlines.push(rect_world(&a.frame, -h, h, -h, h));
            floor = floor.min(a.frame.position().z);
        }
        if floor.is_finite() {
            self.floor_z = floor;
        }
    }
}

fn rect_world(frame: &Location, x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<Vector3<f64>> {
    [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        .iter()
        .map(|&(x, y)| frame.transform_point(&Vector3::new(x, y, 0.0)))
        .collect()
}

/// End circles and generators of a cylinder along local x at z = −r.
fn cylinder_world(frame: &Location, x0: f64, x1: f64, r: f64) -> Vec<Vec<Vector3<f64>>> {
    let circle = |x: f64| -> Vec<Vector3<f64>> {
        (0..=36)
            .map(|i| {
                let a = f64::from(i) * 10f64.to_radians();
                frame.transform_point(&Vector3::new(x, r * a.sin(), -r + r * a.cos()))
            })
            .collect()
    };
    let mut v = vec![circle(x0), circle(x1)];
    for k in 0..8 {
        let a = f64::from(k) * 45f64.to_radians();
        let (y, z) = (r * a.sin(), -r + r * a.cos());
        v.push(vec![
            frame.transform_point(&Vector3::new(x0, y, z)),
            frame.transform_point(&Vector3::new(x1, y, z)),
        ]);
    }
    v
}

/// The 3-D view's state: the camera and the geometry cache.
#[derive(Debug, Default)]
pub struct View3d {
    /// The camera.
    pub camera: Camera,
    cache: SceneCache,
}

impl View3d {
    /// Draw the scene into a `size` area; handles orbit, pan and zoom.
    pub fn show(
        &mut self,
        ui: &mut Ui,
        scene: &Scene<'_>,
        palette: &Palette,
        size: Vec2,
    ) -> Response {
        let Self { camera, cache } = self;
        cache.update(scene.scenario);
        let (rect, response) = ui.allocate_exact_size(size, Sense::click_and_drag());
        let response = response
            .on_hover_text("Drag: orbit · right-drag: pan · wheel: zoom · double-click: reset");
        response.widget_info(|| {
            egui::WidgetInfo::labeled(egui::accesskit::Role::Canvas, true, "3-D view of the cell")
        });
        interact(ui, &response, camera);
        let painter = ui.painter_at(rect);
        let bg = if palette.dark {
            Color32::from_rgb(0x1B, 0x1E, 0x22)
        } else {
            Color32::from_rgb(0xF7, 0xF8, 0xFA)
        };
        painter.rect_filled(rect, 4.0, bg);
        let pr = Projector::new(camera, rect);
        let line = |a: &Vector3<f64>, b: &Vector3<f64>, s: Stroke| {
            if let Some(seg) = pr.segment(a, b) {
                painter.line_segment(seg, s);
            }
        };
        let polyline = |pts: &[Vector3<f64>], s: Stroke| {
            for w in pts.windows(2) {
                line(&w[0], &w[1], s);
            }
        };
        // Labels are painted last, over everything else.
        let labels = std::cell::RefCell::new(Vec::new());
        let label = |p: &Vector3<f64>, text: &str, color: Color32| {
            if let Some(s) = pr.point(p) {
                labels.borrow_mut().push((s, text.to_owned(), color));
            }
        };

        // Floor grid, every 100 mm.
        let z = cache.floor_z;
        let grid = Stroke::new(1.0, palette.grid);
        for i in -6..=12 {
            let x = f64::from(i) * 100.0;
            line(
                &Vector3::new(x, -700.0, z),
                &Vector3::new(x, 700.0, z),
                grid,
            );
        }
        for j in -7..=7 {
            let y = f64::from(j) * 100.0;
            line(
                &Vector3::new(-600.0, y, z),
                &Vector3::new(1200.0, y, z),
                grid,
            );
        }

        // World axes at the origin (the shoulder).
        for (k, name) in ["X", "Y", "Z"].iter().enumerate() {
            let mut e = Vector3::zeros();
            e[k] = 150.0;
            line(&Vector3::zeros(), &e, Stroke::new(2.0, palette.axes[k]));
            label(&e, name, palette.axes[k]);
        }

        // Workpieces and the analyzer.
        let wp_fill = palette
            .workpiece
            .gamma_multiply(if palette.dark { 0.35 } else { 0.22 });
        for o in &cache.outlines {
            let pts: Option<Vec<Pos2>> = o.iter().map(|p| pr.point(p)).collect();
            if let Some(pts) = pts {
                painter.add(Shape::convex_polygon(
                    pts,
                    wp_fill,
                    Stroke::new(1.0, palette.workpiece),
                ));
            }
        }
        for c in &cache.cylinders {
            for l in c {
                polyline(l, Stroke::new(1.0, palette.workpiece));
            }
        }
        for (name, seam) in &cache.seams {
            polyline(seam, Stroke::new(2.5, palette.seam));
            if let Some(last) = seam.last() {
                label(last, name, palette.muted);
            }
        }
        if let Some(a) = scene.scenario.and_then(|s| s.analyzer.as_ref()) {
            label(&a.frame.position(), "beam analyzer", palette.muted);
        }

        // The placement map: a dot per grid point, green where the
        // calibration fits comfortably, amber where barely, red where not.
        if let Some((map, z_map)) = scene.placement {
            use crate::backend::tcp::preflight::Fit;
            for ([x, y], fit) in map {
                let c = match fit {
                    Fit::Comfortable => palette.good,
                    Fit::Tight => palette.attention,
                    Fit::Impossible => palette.fault.gamma_multiply(0.5),
                };
                if let Some(s) = pr.point(&Vector3::new(*x, *y, z_map)) {
                    painter.circle_filled(s, 2.0, c);
                }
            }
        }

        // Taught path.
        let path: Vec<Vector3<f64>> = scene.path.iter().map(Location::position).collect();
        polyline(&path, Stroke::new(2.0, palette.path));
        for p in &path {
            if let Some(s) = pr.point(p) {
                painter.circle_filled(s, 2.5, palette.path);
            }
        }

        // The robot.
        if let Some(q) = scene.joints {
            let pts = scene.model.link_points(q);
            let base = pts[0];
            let foot = Vector3::new(base.x, base.y, z);
            line(
                &foot,
                &base,
                Stroke::new(10.0, palette.robot.gamma_multiply(0.7)),
            );
            let widths = [9.0, 8.0, 6.0, 4.0];
            for (i, w) in pts.windows(2).enumerate() {
                line(&w[0], &w[1], Stroke::new(widths[i], palette.robot));
            }
            for p in &pts {
                if let Some(s) = pr.point(p) {
                    painter.circle_filled(s, 4.5, palette.strong.gamma_multiply(0.8));
                }
            }
        }
        if let (Some(flange), Some(tools)) = (scene.flange, scene.tools) {
            for (kind, tool, name) in [
                (ToolKind::Sensor, tools.sensor, "sensor"),
                (ToolKind::Laser, tools.laser, "laser"),
            ] {
                let tcp = flange * tool;
                let active = kind == scene.active;
                line(
                    &flange.position(),
                    &tcp.position(),
                    Stroke::new(3.0, palette.robot.gamma_multiply(0.8)),
                );
                let len = if active { 70.0 } else { 45.0 };
                let width = if active { 2.5 } else { 1.5 };
                for k in 0..3 {
                    let mut e = Vector3::zeros();
                    e[k] = len;
                    line(
                        &tcp.position(),
                        &tcp.transform_point(&e),
                        Stroke::new(width, palette.axes[k]),
                    );
                }
                if active {
                    label(&tcp.position(), name, palette.strong);
                }
            }
        }
        let mut placed: Vec<Rect> = Vec::new();
        for (s, text, color) in labels.take() {
            // Near the right edge the label goes to the left of its point.
            let (offset, align) = if s.x > rect.right() - 130.0 {
                (Vec2::new(-6.0, -4.0), Align2::RIGHT_BOTTOM)
            } else {
                (Vec2::new(6.0, -4.0), Align2::LEFT_BOTTOM)
            };
            let galley = painter.layout_no_wrap(text, FontId::proportional(12.0), color);
            let mut r = align.anchor_size(s + offset, galley.size());
            // A label that would cover one already drawn goes below it.
            for _ in 0..4 {
                match placed.iter().find(|p| p.expand(2.0).intersects(r)) {
                    Some(p) => r = r.translate(Vec2::new(0.0, p.bottom() + 5.0 - r.top())),
                    None => break,
                }
            }
            placed.push(r);
            painter.rect_filled(r.expand(2.0), 3.0, bg.gamma_multiply(0.85));
            painter.galley(r.min, galley, color);
        }
        let mode = if camera.perspective {
            "perspective"
        } else {
            "orthographic"
        };
        painter.text(
            rect.left_bottom() + Vec2::new(8.0, -6.0),
            Align2::LEFT_BOTTOM,
            format!("{mode} · grid 100 mm"),
            FontId::proportional(11.0),
            palette.muted,
        );
        response
    }
}

fn interact(ui: &Ui, response: &Response, cam: &mut Camera) {
    if response.double_clicked() {
        *cam = Camera {
            perspective: cam.perspective,
            ..Camera::default()
        };
        return;
    }
    if response.dragged_by(egui::PointerButton::Primary) {
        let d = response.drag_delta();
        cam.yaw_deg -= d.x * 0.4;
        cam.pitch_deg = (cam.pitch_deg + d.y * 0.4).clamp(-89.0, 89.0);
    }
    if response.dragged_by(egui::PointerButton::Secondary)
        || response.dragged_by(egui::PointerButton::Middle)
    {
        let d = response.drag_delta();
        let (_, right, up, _) = cam.basis();
        let mm_per_pt = f64::from(cam.distance_mm) / 600.0;
        let shift = (-right * f64::from(d.x) + up * f64::from(d.y)) * mm_per_pt;
        for k in 0..3 {
            cam.target[k] += shift[k];
        }
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            cam.distance_mm = (cam.distance_mm * (-scroll * 0.002).exp()).clamp(200.0, 8000.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_projects_to_the_centre_and_up_is_up() {
        let cam = Camera::default();
        let rect = Rect::from_min_size(Pos2::ZERO, Vec2::new(400.0, 300.0));
        for perspective in [true, false] {
            let pr = Projector::new(&Camera { perspective, ..cam }, rect);
            let t = Vector3::from(cam.target);
            let c = pr.point(&t).expect("in front");
            assert!((c - rect.center()).length() < 1e-3);
            let above = pr
                .point(&(t + Vector3::new(0.0, 0.0, 100.0)))
                .expect("in front");
            assert!(above.y < c.y, "z up is up on the screen");
        }
    }

    #[test]
    fn segments_behind_the_camera_are_clipped() {
        let cam = Camera {
            distance_mm: 500.0,
            ..Camera::default()
        };
        let rect = Rect::from_min_size(Pos2::ZERO, Vec2::new(400.0, 300.0));
        let pr = Projector::new(&cam, rect);
        let (eye, _, _, forward) = cam.basis();
        let behind = eye - forward * 100.0;
        let ahead = eye + forward * 400.0;
        assert!(pr.segment(&behind, &(behind - forward)).is_none());
        let seg = pr.segment(&behind, &ahead).expect("half visible");
        assert!(seg.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
    }
}
