//! The simulated cell against hand-worked geometry, the paper's eq. 5 and 6,
//! its noise statistics, the beam, the workpieces and bad scenario files.

mod support {
    pub mod scenarios;
}

use nalgebra::Vector3;
use seampilot::backend::devices::{MotionKind, MoveRequest, SeamPoint};
use seampilot::backend::{Cell, ToolKind};
use seampilot::geometry::Location;
use seampilot::sim::workpiece::{SeamShape, Workpiece};
use seampilot::sim::{Scenario, SimCell, TimeMode};

use support::scenarios::NoisePreset;

fn scenario(noise: NoisePreset) -> Scenario {
    support::scenarios::paper(noise)
}

fn exact() -> (SimCell, Cell) {
    let sim = SimCell::new(scenario(NoisePreset::None), TimeMode::Virtual);
    let cell = sim.cell();
    (sim, cell)
}

/// The assumed sensor TCP over the calibration seam (plates at z = −600,
/// seam along world +x through (650, 0)): xs = +x, ys = −y, zs = −z.
fn over_seam() -> Location {
    Location::trans(600.0, 0.0, -200.0, 0.0, 0.0, 0.0) * Location::rx(180.0)
}

fn go(cell: &mut Cell, tcp: Location) {
    cell.robot
        .move_to(&MoveRequest::operator(tcp, 250.0, MotionKind::Joint))
        .unwrap_or_else(|e| panic!("move to {tcp}: {e}"));
}

fn read(cell: &mut Cell) -> Option<SeamPoint> {
    cell.sensor.read().expect("read").point
}

#[test]
fn known_tool_error_gives_known_reading() {
    // True tool = assumed : trans(0.8, −0.5, 1.2). With the assumed TCP on the
    // seam, the true TCP sits 0.8 along xs, −0.5 along ys and 1.2 mm along zs
    // (into the plate), so the seam is seen at ys = +0.5, zs = −1.2 and, on
    // the sheet, xs = zs / tan 50° = −1.00692 mm.
    let (_sim, mut cell) = exact();
    cell.use_tool(ToolKind::Sensor).expect("tool");
    go(&mut cell, over_seam());
    let p = read(&mut cell).expect("seam visible");
    assert!((p.ys_mm - 0.5).abs() < 1e-9, "{p:?}");
    assert!((p.zs_mm + 1.2).abs() < 1e-9, "{p:?}");
    assert!(
        (p.xs_mm + 1.2 / 50f64.to_radians().tan()).abs() < 1e-9,
        "{p:?}"
    );
    assert!(p.rho_deg.abs() < 1e-9, "{p:?}");
    // 3 mm higher: zs grows by 3, ys unchanged.
    go(
        &mut cell,
        over_seam() * Location::translation(0.0, 0.0, -3.0),
    );
    let q = read(&mut cell).expect("seam visible");
    assert!(
        (q.zs_mm - 1.8).abs() < 1e-9 && (q.ys_mm - 0.5).abs() < 1e-9,
        "{q:?}"
    );
}

#[test]
fn rho_sign_convention() {
    let (_sim, mut cell) = exact();
    let loc = over_seam() * Location::rx(10.0);
    go(&mut cell, loc);
    let p = read(&mut cell).expect("visible");
    assert!((p.rho_deg + 10.0).abs() < 1e-9, "{p:?}");
    // After loc : rx(ρs) the sensor reads ρs = 0 (SPEC §1).
    go(&mut cell, loc * Location::rx(p.rho_deg));
    let q = read(&mut cell).expect("visible");
    assert!(q.rho_deg.abs() < 1e-9, "{q:?}");
}

#[test]
fn seam_lost_outside_the_view_and_past_the_end() {
    let (_sim, mut cell) = exact();
    // ys ≈ 0.5 + 9 = 9.5 mm > 8 mm half width.
    go(
        &mut cell,
        over_seam() * Location::translation(0.0, 9.0, 0.0),
    );
    assert!(read(&mut cell).is_none());
    // 7 mm is still in view.
    go(
        &mut cell,
        over_seam() * Location::translation(0.0, 7.0, 0.0),
    );
    assert!(read(&mut cell).is_some());
    // zs > 10 mm: too far above the plate.
    go(
        &mut cell,
        over_seam() * Location::translation(0.0, 0.0, -12.0),
    );
    assert!(read(&mut cell).is_none());
    // The plates are 300 mm long: x = 650 ± 150. The sheet meets the seam
    // 1 mm behind the TCP, so 149 mm is seen and 152 mm is not.
    go(
        &mut cell,
        over_seam() * Location::translation(149.0, 0.0, 0.0),
    );
    assert!(read(&mut cell).is_some());
    go(
        &mut cell,
        over_seam() * Location::translation(152.0, 0.0, 0.0),
    );
    assert!(read(&mut cell).is_none());
}

/// Height of the true sensor TCP above the plate (world z, plate at −200).
fn true_height(cell: &Cell) -> f64 {
    let truth = cell.truth.as_ref().expect("simulator");
    (truth.true_flange() * truth.true_sensor_tool())
        .position()
        .z
        + 200.0
}

/// Lateral distance from the true TCP to the seam, measured along the
/// unrotated ys (world −y): the seam (world y = 0) lies at the TCP's world y along ys.
fn true_lateral(cell: &Cell) -> f64 {
    let truth = cell.truth.as_ref().expect("simulator");
    (truth.true_flange() * truth.true_sensor_tool())
        .position()
        .y
}

#[test]
fn eq5_holds_for_rotations_about_ya() {
    let (_sim, mut cell) = exact();
    let alpha = 50f64.to_radians();
    for theta in [18.0_f64, 28.0] {
        for sign in [1.0, -1.0] {
            // 4 mm above the plate, tilted by ±θ about yA.
            let loc =
                over_seam() * Location::translation(0.0, 0.0, -4.0) * Location::ry(sign * theta);
            go(&mut cell, loc);
            let p = read(&mut cell).expect("visible");
            let l = p.zs_mm * (alpha - sign * theta.to_radians()).sin() / alpha.sin();
            assert!(
                (l - true_height(&cell)).abs() < 1e-9,
                "θ = {}: {l} vs {}",
                sign * theta,
                true_height(&cell)
            );
        }
    }
}

#[test]
fn eq6_holds_on_the_plate_and_needs_the_xs_term_off_it() {
    let (_sim, mut cell) = exact();
    // Put the *true* TCP on the plate: the assumed TCP 1.2 mm higher.
    for theta in [20.0_f64, 35.0] {
        for sign in [1.0, -1.0] {
            let t = sign * theta;
            let on_plate = over_seam() * Location::translation(0.0, 0.0, -1.2) * Location::rz(t);
            go(&mut cell, on_plate);
            let p = read(&mut cell).expect("visible");
            assert!(p.zs_mm.abs() < 1e-9, "{p:?}");
            // eq. 6: the distance to the seam is ys·cos θ.
            let l = p.ys_mm * t.to_radians().cos();
            assert!(
                (l - true_lateral(&cell)).abs() < 1e-9,
                "θ = {t}: {l} vs {}",
                true_lateral(&cell)
            );
            // Off the plate (5 mm above it) the sheet meets the seam xs ahead:
            // L = ys·cos θ + xs·sin θ; eq. 6 alone is off by xs·sin θ.
            let above = on_plate * Location::translation(0.0, 0.0, -5.0);
            go(&mut cell, above);
            let p = read(&mut cell).expect("visible");
            let general = p.ys_mm * t.to_radians().cos() + p.xs_mm * t.to_radians().sin();
            assert!(
                (general - true_lateral(&cell)).abs() < 1e-9,
                "θ = {t}: {general}"
            );
            let plain = p.ys_mm * t.to_radians().cos();
            assert!(
                (plain - true_lateral(&cell)).abs() > 1.0,
                "the xs term matters here"
            );
        }
    }
}

#[test]
fn noise_statistics_match_the_configuration() {
    let sim = SimCell::new(scenario(NoisePreset::Paper), TimeMode::Virtual);
    let mut cell = sim.cell();
    go(&mut cell, over_seam());
    let n = 4000;
    let mut v: Vec<SeamPoint> = Vec::with_capacity(n);
    for _ in 0..n {
        v.push(read(&mut cell).expect("visible"));
    }
    let stats = |f: &dyn Fn(&SeamPoint) -> f64| {
        let mean = v.iter().map(f).sum::<f64>() / n as f64;
        let var = v.iter().map(|p| (f(p) - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        (mean, var.sqrt())
    };
    let (_, sy) = stats(&|p| p.ys_mm);
    let (_, sz) = stats(&|p| p.zs_mm);
    let (_, sr) = stats(&|p| p.rho_deg);
    // σ of a σ estimate from 4000 samples is 1.1 %: allow 4 %.
    assert!((sy / 0.040 - 1.0).abs() < 0.04, "σ ys = {sy}");
    assert!((sz / 0.040 - 1.0).abs() < 0.04, "σ zs = {sz}");
    assert!((sr / 3.0 - 1.0).abs() < 0.04, "σ ρ = {sr}");
    // Robot repeatability: a fresh 50 µm error per axis per move.
    let truth_z: Vec<f64> = (0..1500)
        .map(|i| {
            let off = if i % 2 == 0 { 0.0 } else { 1.0 };
            go(
                &mut cell,
                over_seam() * Location::translation(off, 0.0, 0.0),
            );
            let t = cell.truth.as_ref().expect("sim");
            t.true_flange().position().z
        })
        .collect();
    let mean = truth_z.iter().sum::<f64>() / truth_z.len() as f64;
    let sd = (truth_z.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / (truth_z.len() - 1) as f64)
        .sqrt();
    assert!((sd / 0.050 - 1.0).abs() < 0.07, "σ robot z = {sd}");
}

#[test]
fn beam_diameter_at_the_waist_and_one_rayleigh_length() {
    let sim = SimCell::new(scenario(NoisePreset::None), TimeMode::Virtual);
    let sc = sim.scenario();
    let zr = sc.laser.rayleigh_mm();
    let mut cell = sim.cell();
    cell.use_tool(ToolKind::Laser).expect("tool");
    let plane = sc.analyzer.expect("analyzer").frame;
    // The true focus differs from the assumed one by (0.3, 0.4, −0.9) mm in the flange frame.
    let true_focus_offset = cell.tools.laser.inverse() * sc.laser_tool.truth;
    let laser = cell.laser.as_mut().expect("laser");
    laser.arm().expect("arm");
    for (dz, expect_um) in [(0.0, 300.0), (zr, 300.0 * 2f64.sqrt())] {
        // Assumed focus pointing down at the plane, placed so the *true* focus is dz above it.
        let at = plane
            * Location::rx(180.0)
            * true_focus_offset.inverse()
            * Location::translation(0.0, 0.0, -dz);
        go(&mut cell, at);
        cell.laser
            .as_mut()
            .expect("laser")
            .fire(100.0, 1.0)
            .expect("fire");
        let m = cell
            .analyzer
            .as_mut()
            .expect("analyzer")
            .measure()
            .expect("measure");
        assert!(
            (m.d4s_x_um - expect_um).abs() < 1e-6 && (m.d4s_y_um - expect_um).abs() < 1e-6,
            "{m:?}"
        );
        // The centroid is where the true focus axis meets the plane: right under it.
        assert!(
            m.centroid_x_mm.abs() < 1e-9 && m.centroid_y_mm.abs() < 1e-9,
            "{m:?}"
        );
    }
    // A lateral offset of the focus moves the centroid by the same amount.
    let at = plane
        * Location::rx(180.0)
        * true_focus_offset.inverse()
        * Location::translation(1.5, -0.7, 0.0);
    go(&mut cell, at);
    cell.laser
        .as_mut()
        .expect("laser")
        .fire(100.0, 1.0)
        .expect("fire");
    let m = cell
        .analyzer
        .as_mut()
        .expect("analyzer")
        .measure()
        .expect("measure");
    // rx(180) flips y: +1.5 along the tool x is +x, −0.7 along tool y is +y of the plane.
    assert!(
        (m.centroid_x_mm - 1.5).abs() < 1e-9 && (m.centroid_y_mm - 0.7).abs() < 1e-9,
        "{m:?}"
    );
    // Tilted 30° about the plane's y: the footprint stretches along x by 1/cos 30°.
    let at = plane * Location::rx(180.0) * Location::ry(30.0) * true_focus_offset.inverse();
    go(&mut cell, at);
    cell.laser
        .as_mut()
        .expect("laser")
        .fire(100.0, 1.0)
        .expect("fire");
    let m = cell
        .analyzer
        .as_mut()
        .expect("analyzer")
        .measure()
        .expect("measure");
    assert!(
        (m.d4s_x_um - 300.0 / 30f64.to_radians().cos()).abs() < 1e-6,
        "{m:?}"
    );
    assert!((m.d4s_y_um - 300.0).abs() < 1e-6, "{m:?}");
    // No beam when the laser is off; saturation above the rating.
    cell.laser.as_mut().expect("laser").off().expect("off");
    assert!(cell.analyzer.as_mut().expect("analyzer").measure().is_err());
    let laser = cell.laser.as_mut().expect("laser");
    laser.arm().expect("arm");
    laser.fire(900.0, 1.0).expect("fire");
    let e = cell
        .analyzer
        .as_mut()
        .expect("analyzer")
        .measure()
        .expect_err("saturated");
    assert!(e.to_string().contains("saturated"), "{e}");
}

fn kinds() -> Vec<Workpiece> {
    let f = Location::trans(100.0, 50.0, -20.0, 20.0, 10.0, 5.0);
    vec![
        Workpiece::new(
            "plates".into(),
            f,
            SeamShape::CalibrationPlates {
                length: 300.0,
                width: 100.0,
                unevenness: 0.02,
                unevenness_wavelength: 120.0,
            },
            vec![],
        ),
        Workpiece::new("line".into(), f, SeamShape::Line { length: 200.0 }, vec![]),
        Workpiece::new(
            "arc".into(),
            f,
            SeamShape::Arc {
                radius: 80.0,
                angle_deg: -120.0,
            },
            vec![],
        ),
        Workpiece::new(
            "sine".into(),
            f,
            SeamShape::Sine {
                length: 200.0,
                amplitude: 10.0,
                wavelength: 100.0,
            },
            vec![],
        ),
        Workpiece::new(
            "polyline".into(),
            f,
            SeamShape::Polyline {
                points: vec![[0.0, 0.0], [60.0, 0.0], [90.0, 40.0], [40.0, 80.0]],
                corner_radius: 12.0,
            },
            vec![],
        ),
        Workpiece::new(
            "helix".into(),
            f,
            SeamShape::Helix {
                radius: 20.0,
                lead: 62.832,
                length: 39.0,
                start_deg: -50.0,
            },
            vec![],
        ),
    ]
}

#[test]
fn every_seam_lies_on_its_surface_with_a_continuous_tangent() {
    for w in kinds() {
        let (u0, u1) = w.u_range();
        let step = 0.05;
        let n = ((u1 - u0) / step) as usize;
        let mut prev: Option<Vector3<f64>> = None;
        let mut max_turn: f64 = 0.0;
        for i in 0..=n {
            let u = u0 + (u1 - u0) * i as f64 / n as f64;
            let c = w.eval_local(u);
            let h = w.height_above_surface(&c.p).expect("over the workpiece");
            assert!(h.abs() < 1e-9, "{}: height {h} at u = {u}", w.name);
            assert!((c.t.norm() - 1.0).abs() < 1e-12 && (c.n.norm() - 1.0).abs() < 1e-12);
            assert!(
                c.t.dot(&c.n).abs() < 1e-9,
                "{}: tangent not in the surface",
                w.name
            );
            // The tangent matches the numerical derivative of the curve.
            if i > 0 && i < n {
                let d = (w.eval_local(u + 1e-4).p - w.eval_local(u - 1e-4).p).normalize();
                assert!((d - c.t).norm() < 1e-5, "{}: tangent at {u}", w.name);
            }
            if let Some(t) = prev {
                max_turn = max_turn.max((c.t - t).norm());
            }
            prev = Some(c.t);
        }
        // Continuity: between samples 0.05 mm apart the tangent turns by at most
        // κ_max·Δu (κ_max = 1/12 mm for the fillet, 1/25 mm for the helix).
        assert!(
            max_turn < 0.05 / 12.0 * 1.01,
            "{}: tangent jumps by {max_turn}",
            w.name
        );
    }
}

fn bad(text: &str) -> String {
    Scenario::from_str_at(text, "bad.toml", None)
        .expect_err("must fail")
        .to_string()
}

#[test]
fn bad_scenarios_say_where_and_what() {
    let base = "seed = 1\n[sensor_tool]\nassumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]\ntrue = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]\n";
    // Missing key.
    let e = bad(
        "[sensor_tool]\nassumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]\ntrue = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]\n",
    );
    assert!(e.contains("seed") && e.contains("bad.toml"), "{e}");
    // Wrong type, with line and key.
    let e = bad(&format!("{base}[sensor]\nalpha_deg = \"fifty\"\n"));
    assert!(
        e.contains("line 6") && e.contains("sensor.alpha_deg"),
        "{e}"
    );
    // Unknown workpiece kind.
    let e = bad(&format!(
        "{base}[[workpiece]]\nkind = \"donut\"\nframe = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n"
    ));
    assert!(
        e.contains("line 6") && e.contains("workpiece[1].kind") && e.contains("donut"),
        "{e}"
    );
    // A key that does not belong to the kind.
    let e = bad(&format!(
        "{base}[[workpiece]]\nkind = \"line\"\nframe = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nlength = 10.0\namplitude = 3.0\n"
    ));
    assert!(
        e.contains("line 9") && e.contains("workpiece[1].amplitude"),
        "{e}"
    );
    // A missing shape key.
    let e = bad(&format!(
        "{base}[[workpiece]]\nkind = \"sine\"\nframe = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nlength = 10.0\n"
    ));
    assert!(
        e.contains("workpiece[1].amplitude") && e.contains("missing"),
        "{e}"
    );
    // Degenerate frame (collinear points).
    let e = bad(&format!(
        "{base}[[workpiece]]\nkind = \"line\"\nlength = 10.0\nframe = \"frame(trans(0,0,0), trans(1,0,0), trans(2,0,0), trans(0,0,0))\"\n"
    ));
    assert!(
        e.contains("line 8") && e.contains("workpiece[1].frame") && e.contains("collinear"),
        "{e}"
    );
    // A frame with five numbers.
    let e = bad(&format!(
        "{base}[[workpiece]]\nkind = \"line\"\nlength = 10.0\nframe = [0.0, 0.0, 0.0, 0.0, 0.0]\n"
    ));
    assert!(
        e.contains("six numbers") && e.contains("workpiece[1].frame"),
        "{e}"
    );
    // Negative length.
    let e = bad(&format!(
        "{base}[[workpiece]]\nkind = \"line\"\nlength = -10.0\nframe = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n"
    ));
    assert!(e.contains("line 7") && e.contains("positive"), "{e}");
    // Unknown top-level key.
    let e = bad(&format!("{base}colour = \"red\"\n"));
    assert!(e.contains("colour"), "{e}");
    // An unknown noise preset.
    let e = bad(&format!("{base}[noise]\npreset = \"loud\"\n"));
    assert!(e.contains("noise.preset") && e.contains("loud"), "{e}");
}

#[test]
fn shipped_scenarios_load() {
    for (name, _) in seampilot::sim::scenario::SHIPPED {
        let s = Scenario::shipped(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!s.workpieces.is_empty());
    }
}

#[test]
fn center_on_seam_puts_the_true_tcp_on_the_seam() {
    use seampilot::backend::center::{CenterParams, center_on_seam};
    use seampilot::backend::procedure::RecordingContext;
    let (sim, mut cell) = exact();
    go(
        &mut cell,
        over_seam() * Location::translation(3.0, 2.0, -4.0) * Location::rx(8.0),
    );
    let mut ctx = RecordingContext::new(sim.stop_signal());
    let c = center_on_seam(&mut cell, &mut ctx, &CenterParams::default()).expect("centers");
    assert!(c.steps <= 2, "{c:?}");
    let truth = cell.truth.as_ref().expect("sim");
    let tcp = truth.true_flange() * truth.true_sensor_tool();
    // On the plate (z = −600), on the seam (y = 0), ys in the surface.
    assert!(
        (tcp.position().z + 200.0).abs() < 1e-9 && tcp.position().y.abs() < 1e-9,
        "{tcp}"
    );
    assert!(tcp.y_axis().z.abs() < 1e-9);
}
