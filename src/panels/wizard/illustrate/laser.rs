//! The laser-focus calibration's drawings: the laser head over the beam
//! analyzer, the laser-hazard sign, the caustic scan and the beam waist.

use super::{
    Align2, Canvas, Color32, Palette, Pos2, Response, Sense, Shape, Stroke, Ui, Vec2, W, pos2, vec2,
};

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
    fn the_caustic_is_narrowest_at_the_waist_and_root_two_wider_at_zr() {
        let w = |y| caustic_half(y, 50.0, 3.0, 10.0);
        assert!((w(50.0) - 3.0).abs() < 1e-6);
        assert!((w(60.0) - 3.0 * 2f32.sqrt()).abs() < 1e-5);
        assert!(w(40.0) > w(45.0));
    }
}
