//! The wizards' small illustrations, drawn with egui's painter: the sensor
//! over the butt seam of the calibration plates, center on seam, the
//! rotation being measured, the vector V from the assumed to the real TCP,
//! the verification rotations, the laser head over the beam analyzer, the
//! laser-hazard sign, the caustic scan and the beam waist.
//!
//! Every drawing is laid out on a 320 × 180 design grid and scaled into the
//! space given, so it looks the same at any size. Colours come from the
//! palette: x / y / z in red / green / blue as everywhere, the seam orange,
//! the laser red.

use egui::epaint::PathStroke;
use egui::{Align2, Color32, FontId, Pos2, Response, Sense, Shape, Stroke, Ui, Vec2, pos2, vec2};

use crate::ui::theme::Palette;

/// Width of the design grid.
const W: f32 = 320.0;
/// Height of the design grid.
const H: f32 = 180.0;

/// A drawing area: design coordinates (320 × 180) mapped into a rectangle.
struct Canvas {
    painter: egui::Painter,
    origin: Pos2,
    scale: f32,
    p: Palette,
}

impl Canvas {
    /// Allocate `size`, paint the background and name it for screen readers.
    fn new(ui: &mut Ui, p: &Palette, size: Vec2, alt: &str) -> (Self, Response) {
        let (rect, response) = ui.allocate_exact_size(size, Sense::hover());
        let alt = alt.to_owned();
        response.widget_info(move || {
            egui::WidgetInfo::labeled(egui::accesskit::Role::Image, true, alt.clone())
        });
        let painter = ui.painter_at(rect);
        let bg = if p.dark {
            Color32::from_rgb(0x1B, 0x1E, 0x22)
        } else {
            Color32::from_rgb(0xF7, 0xF8, 0xFA)
        };
        painter.rect_filled(rect, 6.0, bg);
        let scale = (rect.width() / W).min(rect.height() / H);
        let used = vec2(W, H) * scale;
        let origin = rect.center() - used * 0.5;
        (
            Self {
                painter,
                origin,
                scale,
                p: *p,
            },
            response,
        )
    }

    fn at(&self, x: f32, y: f32) -> Pos2 {
        self.origin + vec2(x, y) * self.scale
    }

    fn pt(&self, q: Pos2) -> Pos2 {
        self.at(q.x, q.y)
    }

    fn stroke(&self, width: f32, color: Color32) -> Stroke {
        Stroke::new((width * self.scale).max(1.0), color)
    }

    fn line(&self, a: Pos2, b: Pos2, width: f32, color: Color32) {
        self.painter
            .line_segment([self.pt(a), self.pt(b)], self.stroke(width, color));
    }

    fn dashed(&self, pts: &[Pos2], width: f32, color: Color32) {
        let pts: Vec<Pos2> = pts.iter().map(|q| self.pt(*q)).collect();
        self.painter.extend(Shape::dashed_line(
            &pts,
            self.stroke(width, color),
            5.0 * self.scale,
            4.0 * self.scale,
        ));
    }

    fn polyline(&self, pts: &[Pos2], width: f32, color: Color32) {
        let pts: Vec<Pos2> = pts.iter().map(|q| self.pt(*q)).collect();
        self.painter.add(Shape::line(
            pts,
            PathStroke::new((width * self.scale).max(1.0), color),
        ));
    }

    fn polygon(&self, pts: &[Pos2], fill: Color32, outline: Color32) {
        let pts: Vec<Pos2> = pts.iter().map(|q| self.pt(*q)).collect();
        self.painter
            .add(Shape::convex_polygon(pts, fill, self.stroke(1.0, outline)));
    }

    fn arrow(&self, from: Pos2, to: Pos2, width: f32, color: Color32) {
        let a = self.pt(from);
        let b = self.pt(to);
        let d = b - a;
        let len = d.length();
        if len < 1.0 {
            return;
        }
        let u = d / len;
        let n = vec2(-u.y, u.x);
        let head = (7.0 * self.scale).min(len * 0.5);
        let s = self.stroke(width, color);
        self.painter.line_segment([a, b - u * head * 0.6], s);
        self.painter.add(Shape::convex_polygon(
            vec![
                b,
                b - u * head + n * head * 0.45,
                b - u * head - n * head * 0.45,
            ],
            color,
            Stroke::NONE,
        ));
    }

    fn dot(&self, c: Pos2, r: f32, color: Color32) {
        self.painter
            .circle_filled(self.pt(c), r * self.scale, color);
    }

    fn ring(&self, c: Pos2, r: f32, width: f32, color: Color32) {
        self.painter
            .circle_stroke(self.pt(c), r * self.scale, self.stroke(width, color));
    }

    fn text(&self, at: Pos2, align: Align2, text: &str, size: f32, color: Color32) {
        self.painter.text(
            self.pt(at),
            align,
            text,
            FontId::proportional((size * self.scale).max(9.0)),
            color,
        );
    }

    /// An arc about `c` of radius `r` from angle `a0` to `a1` (rad, screen
    /// convention: 0 = right, positive = clockwise on screen), with an arrow
    /// head at the end.
    fn arc_arrow(&self, c: Pos2, r: f32, a0: f32, a1: f32, width: f32, color: Color32) {
        let n = 24;
        let pts: Vec<Pos2> = (0..=n)
            .map(|i| {
                let a = a0 + (a1 - a0) * i as f32 / n as f32;
                c + vec2(a.cos(), a.sin()) * r
            })
            .collect();
        if pts.len() >= 2 {
            self.polyline(&pts[..pts.len() - 1], width, color);
            self.arrow(pts[pts.len() - 3], pts[pts.len() - 1], width, color);
        }
    }

    fn muted(&self) -> Color32 {
        self.p.muted
    }

    fn laser(&self) -> Color32 {
        self.p.fault
    }

    fn plate_fill(&self) -> Color32 {
        self.p
            .workpiece
            .gamma_multiply(if self.p.dark { 0.45 } else { 0.35 })
    }

    fn body_fill(&self) -> Color32 {
        self.p
            .robot
            .gamma_multiply(if self.p.dark { 0.8 } else { 0.85 })
    }
}

/// Rotate `q` about `c` by `deg` (screen convention: positive turns clockwise).
fn rot(q: Pos2, c: Pos2, deg: f32) -> Pos2 {
    let (s, co) = deg.to_radians().sin_cos();
    let d = q - c;
    c + vec2(d.x * co - d.y * s, d.x * s + d.y * co)
}

/// The sensor body seen from the front or side: a box above `tcp` at
/// `standoff`, tilted by `deg` about the TCP, with its emitter at the bottom.
/// Returns the emitter's position.
fn sensor_body(cv: &Canvas, tcp: Pos2, standoff: f32, deg: f32, ghost: bool) -> Pos2 {
    let (w, h) = (46.0, 52.0);
    let bottom = tcp.y - standoff;
    let corners = [
        pos2(tcp.x - w / 2.0, bottom - h),
        pos2(tcp.x + w / 2.0, bottom - h),
        pos2(tcp.x + w / 2.0, bottom),
        pos2(tcp.x - w / 2.0, bottom),
    ]
    .map(|q| rot(q, tcp, deg));
    let emitter = rot(pos2(tcp.x, bottom), tcp, deg);
    if ghost {
        let mut ring: Vec<Pos2> = corners.to_vec();
        ring.push(corners[0]);
        cv.dashed(&ring, 1.2, cv.muted());
    } else {
        cv.polygon(&corners, cv.body_fill(), cv.p.robot);
        // The mount to the flange.
        let top = rot(pos2(tcp.x, bottom - h), tcp, deg);
        let up = rot(pos2(tcp.x, bottom - h - 14.0), tcp, deg);
        cv.line(top, up, 6.0, cv.p.robot);
        cv.text(
            rot(pos2(tcp.x, bottom - h / 2.0), tcp, deg),
            Align2::CENTER_CENTER,
            "sensor",
            10.0,
            Color32::WHITE,
        );
    }
    emitter
}

/// The plates in cross-section, looking along the seam: two plates with the
/// butt seam's gap at `x`.
fn plates_section(cv: &Canvas, x: f32, top: f32) {
    let t = 16.0;
    cv.polygon(
        &[
            pos2(18.0, top),
            pos2(x - 2.0, top),
            pos2(x - 2.0, top + t),
            pos2(18.0, top + t),
        ],
        cv.plate_fill(),
        cv.p.workpiece,
    );
    cv.polygon(
        &[
            pos2(x + 2.0, top),
            pos2(W - 18.0, top),
            pos2(W - 18.0, top + t),
            pos2(x + 2.0, top + t),
        ],
        cv.plate_fill(),
        cv.p.workpiece,
    );
    cv.line(pos2(x, top), pos2(x, top + t), 2.5, cv.p.seam);
}

/// The laser sheet seen across (it contains ys): a fan from the emitter to
/// the plate surface, lit where it meets it.
fn sheet_fan(cv: &Canvas, emitter: Pos2, center: Pos2, half: f32) {
    let a = pos2(center.x - half, center.y);
    let b = pos2(center.x + half, center.y);
    cv.polygon(
        &[emitter, a, b],
        cv.laser().gamma_multiply(0.18),
        cv.laser().gamma_multiply(0.5),
    );
    cv.line(a, b, 2.0, cv.laser());
}

/// A small axis cross at `o`: arrows along the given screen directions.
fn axes(cv: &Canvas, o: Pos2, dirs: [Vec2; 3], names: [&str; 3], len: f32) {
    for k in 0..3 {
        let d = dirs[k];
        if d.length() < 1e-3 {
            continue;
        }
        let tip = o + d * len;
        cv.arrow(o, tip, 1.8, cv.p.axes[k]);
        cv.text(
            o + d * (len + 8.0),
            Align2::CENTER_CENTER,
            names[k],
            11.0,
            cv.p.axes[k],
        );
    }
}

/// Oblique projection of the plates' frame (x along the seam, y across, z up).
fn oblique(x: f32, y: f32, z: f32) -> Pos2 {
    let o = pos2(150.0, 118.0);
    o + vec2(0.95, 0.22) * x + vec2(-0.55, 0.32) * y + vec2(0.0, -1.0) * z
}

/// Step "position": the sensor over the butt seam of the calibration plates,
/// xs along the seam, zs toward the plates, the laser line across the seam.
pub fn seam_positioning(ui: &mut Ui, p: &Palette, size: Vec2) -> Response {
    let (cv, r) = Canvas::new(
        ui,
        p,
        size,
        "Illustration: the sensor over the butt seam, xs along the seam",
    );
    let (x0, x1, w) = (-125.0, 125.0, 62.0);
    // Front faces first, then the tops.
    for (ya, yb) in [(-w, -1.5), (1.5, w)] {
        let face = [
            oblique(x0, yb, 0.0),
            oblique(x1, yb, 0.0),
            oblique(x1, yb, -9.0),
            oblique(x0, yb, -9.0),
        ];
        cv.polygon(&face, cv.p.workpiece.gamma_multiply(0.55), cv.p.workpiece);
        let top = [
            oblique(x0, ya, 0.0),
            oblique(x1, ya, 0.0),
            oblique(x1, yb, 0.0),
            oblique(x0, yb, 0.0),
        ];
        cv.polygon(&top, cv.plate_fill(), cv.p.workpiece);
    }
    cv.line(oblique(x0, 0.0, 0.0), oblique(x1, 0.0, 0.0), 2.5, cv.p.seam);
    cv.text(
        oblique(x1 - 6.0, 0.0, 0.0) + vec2(4.0, -10.0),
        Align2::RIGHT_BOTTOM,
        "butt seam",
        10.0,
        cv.p.seam,
    );
    cv.text(
        oblique(x0 + 20.0, w - 10.0, 0.0),
        Align2::LEFT_CENTER,
        "calibration plates",
        10.0,
        cv.muted(),
    );
    // The laser sheet across the seam, from the sensor.
    let tcp = oblique(0.0, 0.0, 0.0);
    let emitter = oblique(-22.0, 0.0, 70.0);
    let a = oblique(0.0, -34.0, 0.0);
    let b = oblique(0.0, 34.0, 0.0);
    cv.polygon(
        &[emitter, a, b],
        cv.laser().gamma_multiply(0.16),
        cv.laser().gamma_multiply(0.45),
    );
    cv.line(a, b, 2.0, cv.laser());
    // The sensor body above.
    let box_pts = |z: f32| {
        [
            oblique(-48.0, -16.0, z),
            oblique(10.0, -16.0, z),
            oblique(10.0, 16.0, z),
            oblique(-48.0, 16.0, z),
        ]
    };
    let (lo, hi) = (box_pts(70.0), box_pts(112.0));
    cv.polygon(&[lo[3], lo[2], hi[2], hi[3]], cv.body_fill(), cv.p.robot);
    cv.polygon(
        &[lo[1], lo[2], hi[2], hi[1]],
        cv.p.robot.gamma_multiply(0.7),
        cv.p.robot,
    );
    cv.polygon(&hi, cv.p.robot.gamma_multiply(0.55), cv.p.robot);
    cv.text(
        oblique(-19.0, 16.0, 91.0),
        Align2::CENTER_CENTER,
        "sensor",
        10.0,
        Color32::WHITE,
    );
    // The sensor frame at the TCP: xs along the seam, ys completing, zs down.
    let dir = |q: Pos2| (q - tcp).normalized();
    axes(
        &cv,
        tcp,
        [
            dir(oblique(1.0, 0.0, 0.0)),
            dir(oblique(0.0, -1.0, 0.0)),
            dir(oblique(0.0, 0.0, -1.0)),
        ],
        ["xs", "ys", "zs"],
        40.0,
    );
    cv.dot(tcp, 3.0, cv.p.strong);
    r
}

/// Step "center on seam": the sensor, offset and tilted (dashed), servoed
/// until ys = zs = ρs = 0 (solid).
pub fn center_on_seam(ui: &mut Ui, p: &Palette, size: Vec2) -> Response {
    let (cv, r) = Canvas::new(
        ui,
        p,
        size,
        "Illustration: center on seam servos ys, zs and rho to zero",
    );
    let top = 140.0;
    plates_section(&cv, 160.0, top);
    // Before: offset across the seam, too high, tilted.
    let before = pos2(214.0, top + 10.0);
    sensor_body(&cv, before, 62.0, 14.0, true);
    // After: on the seam.
    let tcp = pos2(160.0, top);
    let emitter = sensor_body(&cv, tcp, 56.0, 0.0, false);
    sheet_fan(&cv, emitter, tcp, 38.0);
    cv.dot(tcp, 3.0, cv.p.strong);
    cv.arrow(pos2(226.0, 118.0), pos2(184.0, 118.0), 1.6, cv.p.info);
    cv.text(
        pos2(70.0, 52.0),
        Align2::LEFT_CENTER,
        "ys = 0",
        11.0,
        cv.p.info,
    );
    cv.text(
        pos2(70.0, 66.0),
        Align2::LEFT_CENTER,
        "zs = 0",
        11.0,
        cv.p.info,
    );
    cv.text(
        pos2(70.0, 80.0),
        Align2::LEFT_CENTER,
        "ρs = 0",
        11.0,
        cv.p.info,
    );
    cv.text(
        pos2(24.0, 30.0),
        Align2::LEFT_CENTER,
        "looking along the seam (xs)",
        10.0,
        cv.muted(),
    );
    axes(
        &cv,
        pos2(44.0, 100.0),
        [vec2(0.0, 0.0), vec2(-1.0, 0.0), vec2(0.0, 1.0)],
        ["xs", "ys", "zs"],
        22.0,
    );
    cv.ring(pos2(44.0, 100.0), 3.0, 1.5, cv.p.axes[0]);
    cv.dot(pos2(44.0, 100.0), 1.2, cv.p.axes[0]);
    r
}

/// Step "measure": the sensor turned about one of its axes by `angles_deg`
/// (about xs, ys, zs); the largest rotation is drawn, the assumed
/// orientation dashed.
pub fn rotation(ui: &mut Ui, p: &Palette, size: Vec2, angles_deg: [f64; 3]) -> Response {
    let axis = (0..3)
        .max_by(|&a, &b| angles_deg[a].abs().total_cmp(&angles_deg[b].abs()))
        .unwrap_or(1);
    let angle = angles_deg[axis] as f32;
    let names = ["xs", "ys", "zs"];
    let (cv, r) = Canvas::new(
        ui,
        p,
        size,
        &format!(
            "Illustration: the sensor turned {angle:+.1} degrees about {}",
            names[axis]
        ),
    );
    let top = 140.0;
    let tcp = pos2(160.0, top);
    match axis {
        // About xs: looking along the seam, the sensor tilts across it.
        0 => {
            plates_section(&cv, 160.0, top);
            sensor_body(&cv, tcp, 56.0, 0.0, true);
            let e = sensor_body(&cv, tcp, 56.0, angle, false);
            sheet_fan(&cv, e, tcp, 38.0);
            cv.text(
                pos2(24.0, 22.0),
                Align2::LEFT_CENTER,
                "looking along xs",
                10.0,
                cv.muted(),
            );
        }
        // About ys: looking across the seam, the sensor tilts along it.
        1 => {
            cv.polygon(
                &[
                    pos2(18.0, top),
                    pos2(W - 18.0, top),
                    pos2(W - 18.0, top + 16.0),
                    pos2(18.0, top + 16.0),
                ],
                cv.plate_fill(),
                cv.p.workpiece,
            );
            cv.line(pos2(18.0, top), pos2(W - 18.0, top), 2.5, cv.p.seam);
            sensor_body(&cv, tcp, 56.0, 0.0, true);
            let e = sensor_body(&cv, tcp, 56.0, angle, false);
            cv.line(e, tcp, 2.0, cv.laser());
            cv.text(
                pos2(24.0, 22.0),
                Align2::LEFT_CENTER,
                "looking along ys",
                10.0,
                cv.muted(),
            );
        }
        // About zs: from above, the laser line turns on the seam.
        _ => {
            let y = 96.0;
            cv.polygon(
                &[
                    pos2(18.0, 28.0),
                    pos2(W - 18.0, 28.0),
                    pos2(W - 18.0, y - 2.0),
                    pos2(18.0, y - 2.0),
                ],
                cv.plate_fill(),
                cv.p.workpiece,
            );
            cv.polygon(
                &[
                    pos2(18.0, y + 2.0),
                    pos2(W - 18.0, y + 2.0),
                    pos2(W - 18.0, 164.0),
                    pos2(18.0, 164.0),
                ],
                cv.plate_fill(),
                cv.p.workpiece,
            );
            cv.line(pos2(18.0, y), pos2(W - 18.0, y), 2.5, cv.p.seam);
            let c = pos2(160.0, y);
            let body = |deg: f32| {
                [
                    pos2(120.0, y - 22.0),
                    pos2(170.0, y - 22.0),
                    pos2(170.0, y + 22.0),
                    pos2(120.0, y + 22.0),
                ]
                .map(|q| rot(q, c, deg))
            };
            let mut ghost = body(0.0).to_vec();
            ghost.push(ghost[0]);
            cv.dashed(&ghost, 1.2, cv.muted());
            cv.polygon(&body(angle), cv.body_fill().gamma_multiply(0.6), cv.p.robot);
            cv.line(
                rot(pos2(160.0, y - 40.0), c, angle),
                rot(pos2(160.0, y + 40.0), c, angle),
                2.0,
                cv.laser(),
            );
            cv.text(
                pos2(24.0, 18.0),
                Align2::LEFT_CENTER,
                "from above",
                10.0,
                cv.muted(),
            );
        }
    }
    let c = if axis == 2 { pos2(160.0, 96.0) } else { tcp };
    cv.dot(c, 3.0, cv.p.strong);
    if angle.abs() > 0.5 {
        let a0 = -std::f32::consts::FRAC_PI_2;
        let a1 = a0 + angle.to_radians();
        let rr = if axis == 2 { 56.0 } else { 100.0 };
        let (a0, a1) = if axis == 2 {
            (0.0, angle.to_radians())
        } else {
            (a0, a1)
        };
        cv.arc_arrow(c, rr, a0, a1, 1.6, cv.p.axes[axis]);
    }
    cv.text(
        pos2(W - 20.0, 22.0),
        Align2::RIGHT_CENTER,
        &format!("about {}: {angle:+.1}°", names[axis]),
        13.0,
        cv.p.axes[axis],
    );
    r
}

/// Step "result": the vector V from the assumed TCP (A) to the real one (R)
/// (paper Fig. 3a); `v_um` sets the drawn direction in the xs–zs plane.
pub fn tcp_vector(ui: &mut Ui, p: &Palette, size: Vec2, v_um: [f64; 3]) -> Response {
    let (cv, r) = Canvas::new(
        ui,
        p,
        size,
        "Illustration: the vector V from the assumed to the real TCP",
    );
    let a = pos2(150.0, 118.0);
    sensor_body(&cv, a, 48.0, 0.0, false);
    // Exaggerated: a fixed length in the direction of (Vx, Vz).
    let d = vec2(v_um[0] as f32, v_um[2] as f32);
    let d = if d.length() > 1e-6 {
        d.normalized()
    } else {
        vec2(0.6, 0.8)
    };
    let rpt = a + d * 46.0;
    cv.line(
        pos2(30.0, 150.0),
        pos2(W - 30.0, 150.0),
        1.0,
        cv.p.workpiece,
    );
    cv.arrow(a, rpt, 2.2, cv.p.info);
    cv.ring(a, 5.0, 1.8, cv.p.strong);
    cv.dot(rpt, 4.0, cv.p.good);
    cv.text(
        a + vec2(-10.0, 0.0),
        Align2::RIGHT_CENTER,
        "assumed TCP (A)",
        11.0,
        cv.p.strong,
    );
    cv.text(
        rpt + vec2(10.0, 4.0),
        Align2::LEFT_CENTER,
        "real TCP (R)",
        11.0,
        cv.p.good,
    );
    cv.text(
        a + d * 23.0 + vec2(8.0, -8.0),
        Align2::LEFT_BOTTOM,
        "V",
        14.0,
        cv.p.info,
    );
    cv.text(
        pos2(16.0, 20.0),
        Align2::LEFT_CENTER,
        "TOOL' = TOOL :",
        10.0,
        cv.muted(),
    );
    cv.text(
        pos2(16.0, 33.0),
        Align2::LEFT_CENTER,
        "trans(Vx, Vy, Vz)",
        10.0,
        cv.muted(),
    );
    r
}

/// Step "verification": the calibrated TCP on the seam turned about its
/// xs, ys and zs axes in turn (paper Fig. 4).
pub fn rotations(ui: &mut Ui, p: &Palette, size: Vec2) -> Response {
    let (cv, r) = Canvas::new(
        ui,
        p,
        size,
        "Illustration: the calibrated TCP turned about xs, ys and zs",
    );
    let (x0, x1, w) = (-125.0, 125.0, 62.0);
    for (ya, yb) in [(-w, -1.5), (1.5, w)] {
        let top = [
            oblique(x0, ya, 0.0),
            oblique(x1, ya, 0.0),
            oblique(x1, yb, 0.0),
            oblique(x0, yb, 0.0),
        ];
        cv.polygon(&top, cv.plate_fill(), cv.p.workpiece);
    }
    cv.line(oblique(x0, 0.0, 0.0), oblique(x1, 0.0, 0.0), 2.5, cv.p.seam);
    let tcp = oblique(0.0, 0.0, 0.0);
    let dirs = [
        (oblique(1.0, 0.0, 0.0) - tcp).normalized(),
        (oblique(0.0, -1.0, 0.0) - tcp).normalized(),
        vec2(0.0, -1.0),
    ];
    // zs points into the plates; its turn is drawn about the axis above the TCP.
    let names = ["θx", "θy", "θz"];
    for k in 0..3 {
        let tip = tcp + dirs[k] * 70.0;
        cv.arrow(tcp, tip, 1.8, cv.p.axes[k]);
        let c = tcp + dirs[k] * 52.0;
        let n = vec2(-dirs[k].y, dirs[k].x);
        let pts: Vec<Pos2> = (0..=20)
            .map(|i| {
                let a = std::f32::consts::PI * (0.15 + 1.5 * i as f32 / 20.0);
                c + n * (a.cos() * 13.0) + dirs[k] * (a.sin() * 5.0)
            })
            .collect();
        cv.polyline(&pts[..pts.len() - 1], 1.6, cv.p.axes[k]);
        cv.arrow(pts[pts.len() - 3], pts[pts.len() - 1], 1.6, cv.p.axes[k]);
        cv.text(
            tip + dirs[k] * 12.0,
            Align2::CENTER_CENTER,
            names[k],
            12.0,
            cv.p.axes[k],
        );
    }
    cv.dot(tcp, 3.5, cv.p.strong);
    cv.text(
        pos2(16.0, 20.0),
        Align2::LEFT_CENTER,
        "signals stay within ±ε with a correct TCP",
        10.0,
        cv.muted(),
    );
    r
}

/// Step "save": a tool file.
pub fn tool_file(ui: &mut Ui, p: &Palette, size: Vec2, name: &str) -> Response {
    let (cv, r) = Canvas::new(ui, p, size, "Illustration: the calibrated tool as a file");
    let (x0, y0, x1, y1) = (112.0, 22.0, 208.0, 158.0);
    let fold = 20.0;
    cv.polygon(
        &[
            pos2(x0, y0),
            pos2(x1 - fold, y0),
            pos2(x1, y0 + fold),
            pos2(x1, y1),
            pos2(x0, y1),
        ],
        if cv.p.dark {
            Color32::from_rgb(0x2C, 0x30, 0x35)
        } else {
            Color32::WHITE
        },
        cv.p.card_stroke,
    );
    cv.polyline(
        &[
            pos2(x1 - fold, y0),
            pos2(x1 - fold, y0 + fold),
            pos2(x1, y0 + fold),
        ],
        1.0,
        cv.muted(),
    );
    for (k, w) in [60.0, 74.0, 50.0, 68.0, 40.0].iter().enumerate() {
        let y = y0 + 44.0 + k as f32 * 14.0;
        cv.line(pos2(x0 + 12.0, y), pos2(x0 + 12.0 + w, y), 3.0, cv.p.grid);
    }
    cv.text(
        pos2(x0 + 12.0, y0 + 22.0),
        Align2::LEFT_CENTER,
        "{ }",
        13.0,
        cv.p.info,
    );
    cv.text(
        pos2(160.0, y1 + 12.0),
        Align2::CENTER_CENTER,
        name,
        11.0,
        cv.p.strong,
    );
    r
}

/// The laser head's beam, a caustic about `axis_x`: the half width at `y`
/// for a waist of half width `w0` at `y0` and a Rayleigh length `zr`.
fn caustic_half(y: f32, y0: f32, w0: f32, zr: f32) -> f32 {
    w0 * (1.0 + ((y - y0) / zr).powi(2)).sqrt()
}

/// Draw a beam caustic between `ya` and `yb`.
fn beam(cv: &Canvas, x: f32, ya: f32, yb: f32, y0: f32, w0: f32, zr: f32) {
    let n = 40;
    let ys: Vec<f32> = (0..=n)
        .map(|i| ya + (yb - ya) * i as f32 / n as f32)
        .collect();
    let left: Vec<Pos2> = ys
        .iter()
        .map(|&y| pos2(x - caustic_half(y, y0, w0, zr), y))
        .collect();
    let right: Vec<Pos2> = ys
        .iter()
        .map(|&y| pos2(x + caustic_half(y, y0, w0, zr), y))
        .collect();
    for w in 0..n {
        cv.polygon(
            &[left[w], right[w], right[w + 1], left[w + 1]],
            cv.laser().gamma_multiply(0.22),
            Color32::TRANSPARENT,
        );
    }
    cv.polyline(&left, 1.4, cv.laser());
    cv.polyline(&right, 1.4, cv.laser());
}

/// The processing head (nozzle) above the beam.
fn laser_head(cv: &Canvas, x: f32, bottom: f32) {
    cv.polygon(
        &[
            pos2(x - 30.0, bottom - 46.0),
            pos2(x + 30.0, bottom - 46.0),
            pos2(x + 30.0, bottom - 18.0),
            pos2(x + 12.0, bottom),
            pos2(x - 12.0, bottom),
            pos2(x - 30.0, bottom - 18.0),
        ],
        cv.body_fill(),
        cv.p.robot,
    );
    cv.text(
        pos2(x, bottom - 30.0),
        Align2::CENTER_CENTER,
        "laser head",
        10.0,
        Color32::WHITE,
    );
}

/// Step "position" of the focus wizard: the laser head over the beam
/// analyzer, the assumed focus near its measurement plane, the beam along
/// the plane's normal.
pub fn analyzer_positioning(ui: &mut Ui, p: &Palette, size: Vec2) -> Response {
    let (cv, r) = Canvas::new(
        ui,
        p,
        size,
        "Illustration: the laser focus over the beam analyzer's measurement plane",
    );
    let x = 150.0;
    let plane = 122.0;
    laser_head(&cv, x, 62.0);
    beam(&cv, x, 62.0, plane + 14.0, plane - 4.0, 3.0, 14.0);
    // The analyzer.
    cv.polygon(
        &[
            pos2(80.0, plane),
            pos2(220.0, plane),
            pos2(220.0, 166.0),
            pos2(80.0, 166.0),
        ],
        cv.plate_fill(),
        cv.p.workpiece,
    );
    cv.dashed(&[pos2(40.0, plane), pos2(224.0, plane)], 1.3, cv.p.info);
    cv.text(
        pos2(228.0, plane),
        Align2::LEFT_CENTER,
        "measurement",
        10.0,
        cv.p.info,
    );
    cv.text(
        pos2(228.0, plane + 12.0),
        Align2::LEFT_CENTER,
        "plane",
        10.0,
        cv.p.info,
    );
    cv.text(
        pos2(150.0, 152.0),
        Align2::CENTER_CENTER,
        "beam analyzer",
        10.0,
        cv.muted(),
    );
    // The assumed focus.
    let f = pos2(x, plane - 4.0);
    cv.line(f + vec2(-8.0, 0.0), f + vec2(8.0, 0.0), 1.5, cv.p.strong);
    cv.line(f + vec2(0.0, -8.0), f + vec2(0.0, 8.0), 1.5, cv.p.strong);
    cv.text(
        f + vec2(-14.0, -6.0),
        Align2::RIGHT_CENTER,
        "assumed focus",
        10.0,
        cv.p.strong,
    );
    cv.arrow(pos2(236.0, 40.0), pos2(236.0, 100.0), 1.5, cv.p.axes[2]);
    for (k, line) in ["beam normal", "to the plane"].iter().enumerate() {
        cv.text(
            pos2(244.0, 64.0 + 12.0 * k as f32),
            Align2::LEFT_CENTER,
            line,
            10.0,
            cv.p.axes[2],
        );
    }
    r
}

/// The laser-hazard sign (ISO 7010 W004): a yellow triangle with a sunburst.
pub fn laser_hazard(ui: &mut Ui, size: f32) -> Response {
    let (rect, response) = ui.allocate_exact_size(Vec2::splat(size), Sense::hover());
    response.widget_info(|| {
        egui::WidgetInfo::labeled(egui::accesskit::Role::Image, true, "Laser hazard sign")
    });
    let painter = ui.painter_at(rect.expand(2.0));
    let r = rect.shrink(size * 0.04);
    let tri = vec![
        pos2(r.center().x, r.top()),
        pos2(r.right(), r.bottom()),
        pos2(r.left(), r.bottom()),
    ];
    let black = Color32::from_rgb(0x12, 0x12, 0x12);
    painter.add(Shape::convex_polygon(
        tri,
        Color32::from_rgb(0xFF, 0xC8, 0x00),
        Stroke::new(size * 0.06, black),
    ));
    let c = pos2(r.center().x - size * 0.06, r.top() + r.height() * 0.64);
    painter.circle_filled(c, size * 0.075, black);
    for k in 0..12 {
        let a = std::f32::consts::TAU * k as f32 / 12.0;
        let (r0, r1) = (size * 0.11, size * if k % 2 == 0 { 0.2 } else { 0.16 });
        let d = vec2(a.cos(), a.sin());
        painter.line_segment([c + d * r0, c + d * r1], Stroke::new(size * 0.02, black));
    }
    // The beam.
    painter.line_segment(
        [c, pos2(r.right() - size * 0.14, c.y)],
        Stroke::new(size * 0.035, black),
    );
    response
}

/// Step "caustics": the beam's caustic through the analyzer's plane, scanned
/// along z in `planes` steps; `current` (0-based) is highlighted.
pub fn caustic_scan(
    ui: &mut Ui,
    p: &Palette,
    size: Vec2,
    planes: usize,
    current: Option<usize>,
) -> Response {
    let (cv, r) = Canvas::new(
        ui,
        p,
        size,
        "Illustration: the caustic scanned through the measurement plane",
    );
    let x = 130.0;
    beam(&cv, x, 14.0, 166.0, 90.0, 6.0, 22.0);
    let n = planes.max(2);
    let (ya, yb) = (30.0, 150.0);
    for i in 0..n {
        let y = ya + (yb - ya) * i as f32 / (n - 1) as f32;
        let on = current == Some(i);
        let color = if on {
            cv.p.info
        } else {
            cv.p.muted.gamma_multiply(0.5)
        };
        cv.line(
            pos2(x - 44.0, y),
            pos2(x + 44.0, y),
            if on { 2.2 } else { 0.8 },
            color,
        );
    }
    cv.arrow(pos2(200.0, ya), pos2(200.0, yb), 1.6, cv.p.axes[2]);
    cv.text(
        pos2(210.0, 70.0),
        Align2::LEFT_CENTER,
        "z scan",
        11.0,
        cv.p.axes[2],
    );
    let planes = format!("{n} planes,");
    for (k, line) in [
        planes.as_str(),
        "one pulse each,",
        "a D4σ diameter",
        "per plane",
    ]
    .iter()
    .enumerate()
    {
        cv.text(
            pos2(210.0, 88.0 + 12.0 * k as f32),
            Align2::LEFT_CENTER,
            line,
            10.0,
            cv.muted(),
        );
    }
    r
}

/// Step "result" of the focus wizard: the waist d0 and the Rayleigh length zR.
pub fn beam_waist(ui: &mut Ui, p: &Palette, size: Vec2) -> Response {
    let (cv, r) = Canvas::new(
        ui,
        p,
        size,
        "Illustration: the beam waist d0 and the Rayleigh length",
    );
    // The beam lies on its side: z to the right.
    let (y, x0) = (92.0, 160.0);
    let n = 48;
    let (w0, zr) = (14.0, 46.0);
    let xs: Vec<f32> = (0..=n)
        .map(|i| 20.0 + (W - 40.0) * i as f32 / n as f32)
        .collect();
    let up: Vec<Pos2> = xs
        .iter()
        .map(|&x| pos2(x, y - caustic_half(x, x0, w0, zr)))
        .collect();
    let dn: Vec<Pos2> = xs
        .iter()
        .map(|&x| pos2(x, y + caustic_half(x, x0, w0, zr)))
        .collect();
    for k in 0..n {
        cv.polygon(
            &[up[k], up[k + 1], dn[k + 1], dn[k]],
            cv.laser().gamma_multiply(0.2),
            Color32::TRANSPARENT,
        );
    }
    cv.polyline(&up, 1.4, cv.laser());
    cv.polyline(&dn, 1.4, cv.laser());
    cv.dashed(&[pos2(20.0, y), pos2(W - 20.0, y)], 1.0, cv.muted());
    // d0 at the waist.
    cv.arrow(pos2(x0, y), pos2(x0, y - w0), 1.4, cv.p.strong);
    cv.arrow(pos2(x0, y), pos2(x0, y + w0), 1.4, cv.p.strong);
    cv.text(
        pos2(x0 + 6.0, y + w0 + 10.0),
        Align2::LEFT_CENTER,
        "d0",
        12.0,
        cv.p.strong,
    );
    cv.text(
        pos2(x0, 24.0),
        Align2::CENTER_CENTER,
        "z0 (focus)",
        11.0,
        cv.p.info,
    );
    cv.dashed(&[pos2(x0, 32.0), pos2(x0, 150.0)], 1.2, cv.p.info);
    // zR either side.
    for s in [-1.0, 1.0] {
        let x = x0 + s * zr;
        cv.dashed(&[pos2(x, 56.0), pos2(x, 128.0)], 0.9, cv.muted());
    }
    cv.arrow(pos2(x0, 140.0), pos2(x0 + zr, 140.0), 1.2, cv.muted());
    cv.text(
        pos2(x0 + zr * 0.5, 150.0),
        Align2::CENTER_TOP,
        "zR",
        11.0,
        cv.muted(),
    );
    cv.text(
        pos2(W - 20.0, 165.0),
        Align2::RIGHT_CENTER,
        "d(z)² = d0² + Θ²(z − z0)²",
        10.0,
        cv.muted(),
    );
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_about_the_tcp_keeps_the_centre_and_turns_clockwise_on_screen() {
        let c = pos2(10.0, 10.0);
        assert_eq!(rot(c, c, 33.0), c);
        // +90° on screen (y down) turns right into down.
        let q = rot(pos2(20.0, 10.0), c, 90.0);
        assert!(
            (q.x - 10.0).abs() < 1e-4 && (q.y - 20.0).abs() < 1e-4,
            "{q:?}"
        );
    }

    #[test]
    fn the_caustic_is_narrowest_at_the_waist_and_root_two_wider_at_zr() {
        let w = |y| caustic_half(y, 50.0, 3.0, 10.0);
        assert!((w(50.0) - 3.0).abs() < 1e-6);
        assert!((w(60.0) - 3.0 * 2f32.sqrt()).abs() < 1e-5);
        assert!(w(40.0) > w(45.0));
    }
}
