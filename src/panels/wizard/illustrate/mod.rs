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

mod laser;
mod sensor;

pub use laser::{analyzer_positioning, beam_waist, caustic_scan, laser_hazard};
pub use sensor::{center_on_seam, rotation, rotations, seam_positioning, tcp_vector};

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
}
