//! `--rotation zyz|matrix|quaternion` for CSV and JSON exports (issue 16):
//! the orientation as a matrix or a quaternion, checked against values worked
//! out by hand, and JSON that still loads (the loader checks what it carries).

use seampilot::files::export::{
    ExportOptions, Format, RotationColumns, export_path_with, export_tool_with,
};
use seampilot::files::path::PathFile;
use seampilot::files::tool::ToolFile;
use seampilot::geometry::Location;

/// trans(10, 20, 30, 90, 90, 0) = Transl · Rz(90) · Ry(90). By hand:
/// Rz(90) = [[0,−1,0],[1,0,0],[0,0,1]], Ry(90) = [[0,0,1],[0,1,0],[−1,0,0]],
/// their product [[0,−1,0],[0,0,1],[−1,0,0]]; the quaternion
/// (c,0,0,s)⊗(c,0,s,0) with c = s = √½ is [½, −½, ½, ½].
const MATRIX: [f64; 9] = [0.0, -1.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0];
const QUATERNION: [f64; 4] = [0.5, -0.5, 0.5, 0.5];

fn tool() -> ToolFile {
    ToolFile::new(
        "gun",
        None,
        &Location::trans(10.0, 20.0, 30.0, 90.0, 90.0, 0.0),
    )
}

fn opts(rotation: RotationColumns) -> ExportOptions {
    ExportOptions {
        rotation,
        ..ExportOptions::default()
    }
}

fn numbers(row: &str) -> Vec<f64> {
    row.split(',')
        .filter_map(|f| f.parse::<f64>().ok())
        .collect()
}

fn assert_near(got: &[f64], want: &[f64], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: {got:?}");
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-12, "{what}: {got:?} vs {want:?}");
    }
}

#[test]
fn csv_tool_as_matrix_and_quaternion() {
    let csv = export_tool_with(&tool(), Format::Csv, &opts(RotationColumns::Matrix)).expect("csv");
    let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(
        rows[0],
        "name,x_mm,y_mm,z_mm,r11,r12,r13,r21,r22,r23,r31,r32,r33"
    );
    let v = numbers(rows[1]);
    assert_near(&v[..3], &[10.0, 20.0, 30.0], "position");
    assert_near(&v[3..], &MATRIX, "matrix");

    let csv =
        export_tool_with(&tool(), Format::Csv, &opts(RotationColumns::Quaternion)).expect("csv");
    let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows[0], "name,x_mm,y_mm,z_mm,qw,qx,qy,qz");
    assert_near(&numbers(rows[1])[3..], &QUATERNION, "quaternion");
    // The default is unchanged: the stored trans values.
    let csv = export_tool_with(&tool(), Format::Csv, &ExportOptions::default()).expect("csv");
    assert!(
        csv.contains("name,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg\ngun,10,20,30,90,90,0\n"),
        "{csv}"
    );
}

#[test]
fn json_carries_the_rotation_and_still_loads() {
    let json =
        export_tool_with(&tool(), Format::Json, &opts(RotationColumns::Matrix)).expect("json");
    let v: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    let m: [[f64; 3]; 3] = serde_json::from_value(v["rotation_matrix"].clone()).expect("matrix");
    assert_near(&m.concat(), &MATRIX, "rotation_matrix");
    let back = ToolFile::parse(&json, "gun.json").expect("loads");
    assert_eq!(back, tool());
    // A carried orientation that disagrees with trans is refused, by name.
    let bad = json.replacen("-1.0", "-0.9", 1);
    let e = ToolFile::parse(&bad, "gun.json").expect_err("disagrees");
    assert!(
        e.to_string().contains("field `rotation_matrix`: disagrees"),
        "{e}"
    );
}

#[test]
fn path_json_and_csv_carry_quaternions() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = r#"{ "schema": "seampilot.path", "version": 1,
      "tool": { "name": "sensor", "trans": [0.0, 0.0, 200.0, 0.0, 0.0, 0.0] },
      "points": [ { "location": [10.0, 20.0, 30.0, 90.0, 90.0, 0.0], "arc_mm": 0.0 },
                  { "location": [11.0, 20.0, 30.0, 90.0, 90.0, 0.0], "arc_mm": 1.0 } ],
      "meta": { "cell": "paper", "date": "2026-12-13T15:20:00Z", "method": "paper", "step_mm": 1.0 } }"#;
    let f = dir.path().join("p.path.json");
    std::fs::write(&f, text).expect("writes");
    let path = PathFile::load(&f).expect("loads");
    let json =
        export_path_with(&path, Format::Json, &opts(RotationColumns::Quaternion)).expect("json");
    let v: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    let q: [f64; 4] = serde_json::from_value(v["points"][1]["quaternion_wxyz"].clone()).expect("q");
    assert_near(&q, &QUATERNION, "points[1]");
    let q0: [f64; 4] = serde_json::from_value(v["tool"]["quaternion_wxyz"].clone()).expect("q");
    assert_near(&q0, &[1.0, 0.0, 0.0, 0.0], "tool");
    let g = dir.path().join("q.path.json");
    std::fs::write(&g, &json).expect("writes");
    assert_eq!(PathFile::load(&g).expect("loads back"), path);

    let csv =
        export_path_with(&path, Format::Csv, &opts(RotationColumns::Quaternion)).expect("csv");
    let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(
        rows[0],
        "index,arc_mm,x_mm,y_mm,z_mm,qw,qx,qy,qz,xs_mm,ys_mm,zs_mm,rho_deg"
    );
    assert_near(
        &numbers(rows[2])[2..9],
        &[11.0, 20.0, 30.0, 0.5, -0.5, 0.5, 0.5],
        "row",
    );
}

#[test]
fn cli_refuses_rotation_for_a_controller_format() {
    let dir = tempfile::tempdir().expect("temp dir");
    let f = dir.path().join("gun.tool.json");
    tool().save(&f).expect("saves");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(["export", "--format", "krl", "--rotation", "quaternion"])
        .arg(&f)
        .output()
        .expect("runs");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--rotation is for csv and json"));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(["export", "--format", "csv", "--rotation", "matrix"])
        .arg(&f)
        .output()
        .expect("runs");
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains(",r11,"));
}
