//! Table 1 of the paper, reproduced by eq. 7 through the procedure's own
//! formulas, and printed by `seampilot error-table`.

use seampilot::backend::procedure::Axis;
use seampilot::backend::tcp::components::LMethod;
use seampilot::backend::tcp::error_table::{ErrorModel, ErrorTableParams, error_row, error_table};

/// A row of Table 1: axis, method, then the errors of Vx, Vy, Vz (µm).
type Row = (Axis, LMethod, Option<f64>, Option<f64>, Option<f64>);

/// Table 1 as printed.
const TABLE_1: [Row; 6] = [
    (Axis::Y, LMethod::Move, Some(96.4), None, Some(670.0)),
    (Axis::Y, LMethod::Measure, Some(93.1), None, Some(662.3)),
    (Axis::X, LMethod::Move, None, Some(146.5), Some(1602.4)),
    (Axis::X, LMethod::Measure, None, None, None),
    (Axis::Z, LMethod::Move, Some(433.7), Some(78.9), None),
    (Axis::Z, LMethod::Measure, Some(409.2), Some(64.7), None),
];

fn close(got: Option<f64>, want: Option<f64>, what: &str) {
    match (got, want) {
        (Some(g), Some(w)) => assert!(
            (g / w - 1.0).abs() < 0.005,
            "{what}: {g:.2} vs {w} (> 0.5 %)"
        ),
        (None, None) => {}
        _ => panic!("{what}: {got:?} vs {want:?}"),
    }
}

#[test]
fn ya_and_xa_rows_reproduce_table_1() {
    let p = ErrorTableParams::default();
    for (axis, method, dx, dy, dz) in TABLE_1.iter().filter(|r| r.0 != Axis::Z) {
        let r = error_row(&p, *axis, *method);
        let name = format!("{axis:?} {method:?}");
        close(r.d_vx_um, *dx, &format!("{name} ΔVx"));
        close(r.d_vy_um, *dy, &format!("{name} ΔVy"));
        close(r.d_vz_um, *dz, &format!("{name} ΔVz"));
    }
}

#[test]
fn za_rows_follow_the_geometry_with_table_1s_numbers_swapped() {
    let p = ErrorTableParams::default();
    for (axis, method, dx, dy, _) in TABLE_1.iter().filter(|r| r.0 == Axis::Z) {
        let r = error_row(&p, *axis, *method);
        // First order in Vx, second order in Vy: Table 1's columns exchanged.
        close(r.d_vx_um, *dy, &format!("zA {method:?} ΔVx"));
        close(r.d_vy_um, *dx, &format!("zA {method:?} ΔVy"));
        assert!(r.d_vz_um.is_none());
    }
}

#[test]
fn hand_worked_measure_row() {
    // yA measure, θ = 28°, α = 50°: ∂Vx/∂zs± = ±sin(α ∓ θ) / (sin α · 2 sin θ).
    let (a, t) = (50f64.to_radians(), 28f64.to_radians());
    let eps = 50f64.hypot(40.0);
    let dp = (a - t).sin() / (a.sin() * 2.0 * t.sin());
    let dm = (a + t).sin() / (a.sin() * 2.0 * t.sin());
    let dvx = eps * dp.hypot(dm);
    let k = 2.0 - 2.0 * t.cos();
    let dvz = eps
        * (4.0 + ((a - t).sin() / a.sin()).powi(2) + ((a + t).sin() / a.sin()).powi(2)).sqrt()
        / k;
    let r = error_row(&ErrorTableParams::default(), Axis::Y, LMethod::Measure);
    assert!((r.d_vx_um.expect("x") - dvx).abs() < 1e-6);
    assert!((r.d_vz_um.expect("z") - dvz).abs() < 1e-6);
}

#[test]
fn separate_model_makes_move_and_measure_alike() {
    // With Δr on the distance and Δs on the readings, both methods read at a
    // pose and differ only in where: the yA rows coincide.
    let p = ErrorTableParams {
        model: ErrorModel::Separate,
        ..ErrorTableParams::default()
    };
    let rows = error_table(&p);
    let (mv, me) = (rows[0], rows[1]);
    assert!((mv.d_vx_um.expect("x") - me.d_vx_um.expect("x")).abs() < 1e-6);
    // And a hand value: ΔVx² = (Δr² + Δs²(sin(α−θ)/sin α)²) + (… α+θ …), / (2 sin θ)².
    let (a, t) = (50f64.to_radians(), 28f64.to_radians());
    let l = |c: f64| 50f64.powi(2) + (40.0 * c / a.sin()).powi(2);
    let want = (l((a - t).sin()) + l((a + t).sin())).sqrt() / (2.0 * t.sin());
    assert!((me.d_vx_um.expect("x") - want).abs() < 1e-6, "{me:?}");
}

#[test]
fn cli_prints_the_table_as_json() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(["error-table", "--json"])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let rows = v["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 6);
    let ym = rows
        .iter()
        .find(|r| r["axis"] == "y" && r["method"] == "measure")
        .expect("yA measure");
    assert_eq!(ym["theta_deg"], 28.0);
    assert!((ym["dVx_um"].as_f64().expect("n") - 93.1).abs() < 0.5);
    assert!(ym["dVy_um"].is_null());
    assert!((ym["dVz_um"].as_f64().expect("n") - 662.3).abs() < 3.3);
    let xm = rows
        .iter()
        .find(|r| r["axis"] == "x" && r["method"] == "measure")
        .expect("xA measure");
    assert!(xm["dVx_um"].is_null() && xm["dVy_um"].is_null() && xm["dVz_um"].is_null());
}
