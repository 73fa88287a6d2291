//! Every export format's rotation convention, against formulas written out
//! here by hand (not the library's): the angles, quaternion or rotation
//! vector of many seeded random rotations — and of the singular ones (pitch 0
//! and 180 for Z-Y-Z, ±90° for X-Y-Z and Z-Y-X, half turns for quaternions and
//! rotation vectors, and rotations just beside each) — rebuild the original
//! matrix within 1e-9 before rounding, and the numbers printed in each file
//! rebuild it within what their printed precision allows.

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use seampilot::files::export::rotation;
use seampilot::files::export::{Format, export_path, export_tool};
use seampilot::files::path::{PATH_SCHEMA, PATH_VERSION, PathFile, PathMeta, PathPoint, PathTool};
use seampilot::files::tool::{CalibrationRecord, ToolFile};
use seampilot::geometry::Location;

// ------------------------------------------------------- independent formulas

fn sc(deg: f64) -> (f64, f64) {
    deg.to_radians().sin_cos()
}

/// Rz(a)·Ry(b)·Rz(c), entries multiplied out by hand.
fn zyz(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    let ((sa, ca), (sb, cb), (s3, c3)) = (sc(a), sc(b), sc(c));
    Matrix3::new(
        ca * cb * c3 - sa * s3,
        -ca * cb * s3 - sa * c3,
        ca * sb,
        sa * cb * c3 + ca * s3,
        -sa * cb * s3 + ca * c3,
        sa * sb,
        -sb * c3,
        sb * s3,
        cb,
    )
}

/// Rx(a)·Ry(b)·Rz(c) (VAL3), entries multiplied out by hand.
fn xyz(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    let ((sa, ca), (sb, cb), (s3, c3)) = (sc(a), sc(b), sc(c));
    Matrix3::new(
        cb * c3,
        -cb * s3,
        sb,
        ca * s3 + sa * sb * c3,
        ca * c3 - sa * sb * s3,
        -sa * cb,
        sa * s3 - ca * sb * c3,
        sa * c3 + ca * sb * s3,
        ca * cb,
    )
}

/// Rz(a)·Ry(b)·Rx(c) (KRL A, B, C; FANUC R, P, W), entries multiplied out by hand.
fn zyx(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    let ((sa, ca), (sb, cb), (s3, c3)) = (sc(a), sc(b), sc(c));
    Matrix3::new(
        ca * cb,
        ca * sb * s3 - sa * c3,
        ca * sb * c3 + sa * s3,
        sa * cb,
        sa * sb * s3 + ca * c3,
        sa * sb * c3 - ca * s3,
        -sb,
        cb * s3,
        cb * c3,
    )
}

/// Rotation by `angle` (rad) about the unit `axis`: cos θ·I + sin θ·[k]× + (1 − cos θ)·k·kᵀ.
fn axis_angle(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let k = axis.normalize();
    let kx = Matrix3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
    Matrix3::identity() * angle.cos() + kx * angle.sin() + k * k.transpose() * (1.0 - angle.cos())
}

/// The rotation of a quaternion [w, x, y, z], through its axis and angle
/// (normalised first; a different route from the library's quadratic form).
fn quat(q: [f64; 4]) -> Matrix3<f64> {
    let v = Vector3::new(q[1], q[2], q[3]);
    if v.norm() == 0.0 {
        return Matrix3::identity();
    }
    axis_angle(v, 2.0 * v.norm().atan2(q[0]))
}

/// The rotation of a rotation vector, through the quaternion
/// (cos θ/2, sin θ/2·k) and its quadratic form.
fn rotvec(v: [f64; 3]) -> Matrix3<f64> {
    let v = Vector3::from(v);
    let t = v.norm();
    if t == 0.0 {
        return Matrix3::identity();
    }
    let k = v / t;
    let (w, x, y, z) = (
        (t / 2.0).cos(),
        k.x * (t / 2.0).sin(),
        k.y * (t / 2.0).sin(),
        k.z * (t / 2.0).sin(),
    );
    Matrix3::new(
        w * w + x * x - y * y - z * z,
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        w * w - x * x + y * y - z * z,
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        w * w - x * x - y * y + z * z,
    )
}

fn max_diff(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).amax()
}

// ------------------------------------------------------- the rotations tested

fn random_axis(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if v.norm() > 0.1 && v.norm() <= 1.0 {
            return v.normalize();
        }
    }
}

/// Uniform random rotations, then every singular family with a few near it.
fn rotations(seed: u64, random: usize) -> Vec<(String, Matrix3<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for i in 0..random {
        let axis = random_axis(&mut rng);
        let angle = rng.random_range(0.0..std::f64::consts::PI);
        out.push((format!("random #{i}"), axis_angle(axis, angle)));
    }
    let mut deg = || rng.random_range(-180.0..180.0);
    let near = [0.0, 1e-13, -1e-13, 1e-9, -1e-9, 1e-6, -1e-6, 1e-3, -1e-3];
    for d in near {
        for _ in 0..4 {
            let (a, c) = (deg(), deg());
            out.push((format!("Z-Y-Z pitch {d}"), zyz(a, d, c)));
            out.push((format!("Z-Y-Z pitch 180{d:+}"), zyz(a, 180.0 + d, c)));
            out.push((format!("X-Y-Z ry 90{d:+}"), xyz(a, 90.0 + d, c)));
            out.push((format!("X-Y-Z ry -90{d:+}"), xyz(a, -90.0 + d, c)));
            out.push((format!("Z-Y-X B 90{d:+}"), zyx(a, 90.0 + d, c)));
            out.push((format!("Z-Y-X B -90{d:+}"), zyx(a, -90.0 + d, c)));
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 1);
    let pi = std::f64::consts::PI;
    for e in [Vector3::x(), Vector3::y(), Vector3::z(), -Vector3::x()] {
        out.push(("half turn about an axis".into(), axis_angle(e, pi)));
    }
    for d in [0.0, 1e-12, 1e-9, 1e-6] {
        for _ in 0..6 {
            let axis = random_axis(&mut rng);
            out.push((format!("half turn -{d}"), axis_angle(axis, pi - d)));
            out.push((format!("near identity {d}"), axis_angle(axis, d)));
        }
    }
    out
}

// ------------------------------------------------------- before rounding

#[test]
fn every_convention_rebuilds_the_matrix_before_rounding() {
    let mut worst = [0.0f64; 6];
    for (what, r) in rotations(9, 3000) {
        let [yaw, pitch, roll] = rotation::zyz_deg(&r);
        assert!((0.0..=180.0).contains(&pitch), "{what}: pitch {pitch}");
        let [rx, ry, rz] = rotation::xyz_deg(&r);
        let [a, b, c] = rotation::zyx_deg(&r);
        let [w, p, rr] = rotation::wpr_deg(&r);
        for (name, v) in [("ry", ry), ("B", b), ("P", p)] {
            assert!((-90.0..=90.0).contains(&v), "{what}: {name} = {v}");
        }
        for v in [yaw, roll, rx, rz, a, c, w, rr] {
            assert!(v > -180.0 && v <= 180.0, "{what}: {v} outside (-180, 180]");
        }
        let q = rotation::quaternion_wxyz(&r);
        assert!(q[0] >= 0.0, "{what}: w < 0");
        assert!(
            (q.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-14,
            "{what}: |q| != 1"
        );
        let v = rotation::rotation_vector_rad(&r);
        assert!(
            Vector3::from(v).norm() <= std::f64::consts::PI + 1e-15,
            "{what}: |v| > pi"
        );

        let errors = [
            max_diff(&zyz(yaw, pitch, roll), &r),
            max_diff(&xyz(rx, ry, rz), &r),
            max_diff(&zyx(a, b, c), &r),
            // FANUC: R = Rz(r)·Ry(p)·Rx(w).
            max_diff(&zyx(rr, p, w), &r),
            max_diff(&quat(q), &r),
            max_diff(&rotvec(v), &r),
        ];
        for (k, e) in errors.iter().enumerate() {
            assert!(
                *e < 1e-9,
                "{what}: convention {k} rebuilds with error {e:e}"
            );
            worst[k] = worst[k].max(*e);
        }
    }
    // Far below 1e-9: rounding error. V+'s Z-Y-Z (the foundation's
    // `decompose`) sets roll = 0 below sin(pitch) = 1e-12 (SPEC §1), which
    // costs up to about that much for a tilt of 1e-12 rad; the others here
    // treat the singularity without any such loss.
    assert!(worst[0] < 1e-11, "Z-Y-Z worst error {:e}", worst[0]);
    assert!(
        worst[1..].iter().all(|w| *w < 1e-13),
        "worst errors {worst:?}"
    );
}

#[test]
fn inverse_conversions_agree_with_the_hand_formulas() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for _ in 0..500 {
        let a: [f64; 3] = [
            rng.random_range(-180.0..180.0),
            rng.random_range(-90.0..90.0),
            rng.random_range(-180.0..180.0),
        ];
        assert!(max_diff(&rotation::from_xyz_deg(a), &xyz(a[0], a[1], a[2])) < 1e-14);
        assert!(max_diff(&rotation::from_zyx_deg(a), &zyx(a[0], a[1], a[2])) < 1e-14);
        assert!(max_diff(&rotation::from_wpr_deg(a), &zyx(a[2], a[1], a[0])) < 1e-14);
        let q = [
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ];
        let lib = rotation::from_quaternion_wxyz(q).expect("non-zero");
        // q and −q are one rotation; the hand formula wants w ≥ 0 only for its angle's range.
        assert!(max_diff(&lib, &quat(q)) < 1e-13);
        let v = [
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
        ];
        assert!(max_diff(&rotation::from_rotation_vector_rad(v), &rotvec(v)) < 1e-13);
    }
    assert!(rotation::from_quaternion_wxyz([0.0; 4]).is_none());
}

// ------------------------------------------------------- after rounding

/// Half a unit in the last printed digit of `s`.
fn half_ulp(s: &str) -> f64 {
    let decimals = s.split_once('.').map_or(0, |(_, f)| f.len());
    0.5 * 10f64.powi(-i32::try_from(decimals).expect("a few decimals"))
}

fn num(s: &str) -> f64 {
    s.trim()
        .parse()
        .unwrap_or_else(|_| panic!("`{s}` is not a number"))
}

/// The text between `start` and the next `end` after it.
fn between<'a>(text: &'a str, start: &str, end: &str) -> &'a str {
    let from = text
        .find(start)
        .unwrap_or_else(|| panic!("no `{start}` in\n{text}"))
        + start.len();
    let len = text[from..]
        .find(end)
        .unwrap_or_else(|| panic!("no `{end}` after `{start}`"));
    &text[from..from + len]
}

/// `key="value"` in an XML tag.
fn attr<'a>(tag: &'a str, key: &str) -> &'a str {
    between(tag, &format!(" {key}=\""), "\"")
}

/// A location as printed: position strings (mm unless `metres`) and rotation strings.
struct Printed {
    position: Vec<String>,
    rotation: Vec<String>,
    metres: bool,
}

fn printed(position: &[&str], rotation: &[&str]) -> Printed {
    Printed {
        position: position.iter().map(|s| s.trim().to_owned()).collect(),
        rotation: rotation.iter().map(|s| s.trim().to_owned()).collect(),
        metres: false,
    }
}

fn split6(s: &str) -> Printed {
    let v: Vec<&str> = s.split(',').collect();
    assert_eq!(v.len(), 6, "`{s}`");
    printed(&v[..3], &v[3..])
}

fn krl_frame(s: &str) -> Printed {
    let v: Vec<&str> = s
        .split(',')
        .map(|kv| kv.trim().split_once(' ').expect("NAME value").1)
        .collect();
    assert_eq!(v.len(), 6, "`{s}`");
    printed(&v[..3], &v[3..])
}

fn rapid_pose(s: &str) -> Printed {
    // `x,y,z],[q1,q2,q3,q4`
    let (p, q) = s.split_once("],[").expect("[[x,y,z],[q..]]");
    let p: Vec<&str> = p.split(',').collect();
    let q: Vec<&str> = q.split(',').collect();
    printed(&p, &q)
}

fn fanuc_block(block: &str) -> Printed {
    let get = |k: &str| {
        let s = between(
            block,
            &format!("\t{k} ="),
            if "XYZ".contains(k) { "mm" } else { "deg" },
        );
        s.trim().to_owned()
    };
    let p: Vec<String> = ["X", "Y", "Z"].iter().map(|k| get(k)).collect();
    let r: Vec<String> = ["W", "P", "R"].iter().map(|k| get(k)).collect();
    Printed {
        position: p,
        rotation: r,
        metres: false,
    }
}

fn val3_tag(tag: &str) -> Printed {
    let p: Vec<&str> = ["x", "y", "z"].iter().map(|k| attr(tag, k)).collect();
    let r: Vec<&str> = ["rx", "ry", "rz"].iter().map(|k| attr(tag, k)).collect();
    printed(&p, &r)
}

fn ur_pose(s: &str) -> Printed {
    let mut p = split6(s);
    p.metres = true;
    p
}

/// The tool's printed location in each format's text.
fn printed_tool(format: Format, text: &str) -> Printed {
    match format {
        Format::Vplus => split6(between(text, "    TOOL TRANS(", ")")),
        Format::Val3 => val3_tag(between(text, "<Value key=\"0\"", "/>")),
        Format::Rapid => rapid_pose(between(text, ":=[TRUE,[[", "]]")),
        Format::Krl => krl_frame(between(text, "TOOL_DATA[1]={", "}")),
        Format::Fanuc => fanuc_block(between(text, "P[1]{", "};")),
        Format::Urscript => ur_pose(between(text, "set_tcp(p[", "]")),
        Format::Csv => {
            let last = text.lines().last().expect("a row");
            split6(last.split_once(',').expect("name,...").1)
        }
        Format::Json => {
            let t: ToolFile = serde_json::from_str(text).expect("tool JSON");
            let s: Vec<String> = t.trans.iter().map(|v| format!("{v:?}")).collect();
            let refs: Vec<&str> = s.iter().map(String::as_str).collect();
            printed(&refs[..3], &refs[3..])
        }
    }
}

/// Every path location as printed.
fn printed_path(format: Format, text: &str) -> Vec<Printed> {
    match format {
        Format::Vplus => text
            .lines()
            .filter(|l| l.contains("SET seam["))
            .map(|l| split6(between(l, "TRANS(", ")")))
            .collect(),
        Format::Val3 => text
            .lines()
            .filter(|l| l.contains("<Value key=") && l.contains("shoulder="))
            .map(val3_tag)
            .collect(),
        Format::Rapid => text
            .lines()
            .filter(|l| l.starts_with("    [["))
            .map(|l| rapid_pose(between(l, "[[", "],[0,0,0,0]")))
            .collect(),
        Format::Krl => text
            .lines()
            .filter(|l| l.starts_with("PTP {") || l.starts_with("LIN {"))
            .map(|l| krl_frame(between(l, "{", "}")))
            .collect(),
        Format::Fanuc => {
            let n = text.matches("}{").count().max(text.matches("]{").count());
            // The last P holds the tool, not a path point.
            (1..n)
                .map(|i| fanuc_block(between(text, &format!("P[{i}]{{"), "};")))
                .collect()
        }
        Format::Urscript => text
            .lines()
            .filter(|l| l.contains("movej(p[") || l.contains("movel(p["))
            .map(|l| ur_pose(between(l, "(p[", "]")))
            .collect(),
        Format::Csv => text
            .lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("index"))
            .map(|l| {
                let v: Vec<&str> = l.split(',').collect();
                printed(&v[2..5], &v[5..8])
            })
            .collect(),
        Format::Json => {
            let p: PathFile = serde_json::from_str(text).expect("path JSON");
            p.points
                .iter()
                .map(|q| {
                    let s: Vec<String> = q.location.iter().map(|v| format!("{v:?}")).collect();
                    let refs: Vec<&str> = s.iter().map(String::as_str).collect();
                    printed(&refs[..3], &refs[3..])
                })
                .collect()
        }
    }
}

/// The printed location rebuilt by this file's formulas, and the largest
/// error its rounding allows: position (mm) and matrix entries.
fn rebuild(format: Format, p: &Printed) -> (Vector3<f64>, Matrix3<f64>, f64, f64) {
    let scale = if p.metres { 1000.0 } else { 1.0 };
    let pos = Vector3::new(
        num(&p.position[0]),
        num(&p.position[1]),
        num(&p.position[2]),
    ) * scale;
    let tol_mm = p.position.iter().map(|s| half_ulp(s)).fold(0.0, f64::max) * scale;
    let r: Vec<f64> = p.rotation.iter().map(|s| num(s)).collect();
    let h: Vec<f64> = p.rotation.iter().map(|s| half_ulp(s)).collect();
    // Each Euler factor moved by δ moves the product by at most δ (rad) in
    // the operator norm, which bounds every entry.
    let euler_tol = h.iter().sum::<f64>().to_radians();
    let (m, tol) = match format {
        Format::Vplus | Format::Csv | Format::Json => (zyz(r[0], r[1], r[2]), euler_tol),
        Format::Val3 => (xyz(r[0], r[1], r[2]), euler_tol),
        Format::Krl => (zyx(r[0], r[1], r[2]), euler_tol),
        Format::Fanuc => (zyx(r[2], r[1], r[0]), euler_tol),
        // |Δq| ≤ 2δ, doubled by normalising; the rotation moves by at most
        // twice the quaternion's angle.
        Format::Rapid => (quat([r[0], r[1], r[2], r[3]]), 8.0 * h[0]),
        // exp is a contraction on rotation vectors: the rotation moves by at most |Δv| ≤ √3·δ.
        Format::Urscript => (rotvec([r[0], r[1], r[2]]), 3f64.sqrt() * h[0]),
    };
    (pos, m, tol_mm + 1e-9, tol * 1.01 + 1e-12)
}

fn random_location(rng: &mut ChaCha8Rng, r: Matrix3<f64>) -> Location {
    let p = Vector3::new(
        rng.random_range(-900.0..900.0),
        rng.random_range(-900.0..900.0),
        rng.random_range(-700.0..700.0),
    );
    Location::from_parts(p, r)
}

fn tool_file(location: &Location) -> ToolFile {
    let mut t = ToolFile::new("laser head #2", None, location);
    t.calibration = Some(CalibrationRecord {
        method: "laser-focus/paper".into(),
        sigma_um: [31.0, 29.5, 41.25],
        date: "2026-11-02T08:30:00Z".into(),
        assumed: [0.0, 0.0, 300.0, 0.0, 0.0, 0.0],
        cell: "helix".into(),
        caustics: Vec::new(),
    });
    t
}

#[test]
fn printed_tools_rebuild_within_their_precision() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let rots = rotations(17, 300);
    for (what, r) in &rots {
        let loc = random_location(&mut rng, *r);
        let tool = tool_file(&loc);
        // What the exporter sees: the tool file's trans values.
        let truth = tool.location();
        for &format in Format::all() {
            let text = export_tool(&tool, format).expect("exports");
            let (pos, m, tol_mm, tol) = rebuild(format, &printed_tool(format, &text));
            let (dp, dr) = (
                (pos - truth.position()).amax(),
                max_diff(&m, truth.rotation()),
            );
            assert!(
                dp <= tol_mm && dr <= tol,
                "{format} {what}: {dp:e} mm (tol {tol_mm:e}), {dr:e} (tol {tol:e})\n{text}"
            );
        }
    }
}

#[test]
fn printed_paths_rebuild_within_their_precision() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let rots = rotations(18, 200);
    for chunk in rots.chunks(40) {
        let points: Vec<PathPoint> = chunk
            .iter()
            .enumerate()
            .map(|(i, (_, r))| PathPoint {
                location: random_location(&mut rng, *r).to_array(),
                reading: None,
                arc_mm: i as f64,
            })
            .collect();
        let path = PathFile {
            schema: PATH_SCHEMA.into(),
            version: PATH_VERSION,
            tool: PathTool {
                name: "sensor".into(),
                trans: [1.0, 2.0, 250.0, 0.0, 30.0, 0.0],
            },
            points,
            meta: PathMeta {
                cell: "paper".into(),
                date: "2026-12-13T15:20:00Z".into(),
                method: "paper".into(),
                step_mm: 1.0,
                note: String::new(),
                options: Vec::new(),
                spacing_mm: None,
                ended: None,
                stops: None,
            },
            raw: Vec::new(),
        };
        for &format in Format::all() {
            let text = export_path(&path, format).expect("exports");
            let found = printed_path(format, &text);
            assert_eq!(
                found.len(),
                path.points.len(),
                "{format}: every location printed"
            );
            for (i, (pr, point)) in found.iter().zip(&path.points).enumerate() {
                let truth = Location::from_array(point.location);
                let (pos, m, tol_mm, tol) = rebuild(format, pr);
                let (dp, dr) = (
                    (pos - truth.position()).amax(),
                    max_diff(&m, truth.rotation()),
                );
                assert!(
                    dp <= tol_mm && dr <= tol,
                    "{format} point {i} ({}): {dp:e} mm, {dr:e} (tol {tol:e})",
                    chunk[i].0
                );
            }
        }
    }
}

#[test]
fn every_file_says_which_tool_and_calibration_it_came_from() {
    let tool = tool_file(&Location::trans(1.0, 2.0, 3.0, 10.0, 20.0, 30.0));
    for &format in Format::all() {
        let text = export_tool(&tool, format).expect("exports");
        for needle in [
            "laser head #2",
            "laser-focus/paper",
            "2026-11-02T08:30:00Z",
            "helix",
        ] {
            assert!(
                text.contains(needle),
                "{format}: `{needle}` missing from\n{text}"
            );
        }
    }
}
