//! The sensor calibration's drawings: the sensor over the butt seam of the
//! calibration plates, center on seam, the rotation being measured, the
//! vector V from the assumed to the real TCP and the verification rotations.

use super::{
    Align2, Canvas, Color32, Palette, Pos2, Response, Ui, Vec2, W, axes, oblique, plates_section,
    pos2, rot, sensor_body, sheet_fan, vec2,
};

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
