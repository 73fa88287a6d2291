//! Raw data out (issue 16, item 2): `seampilot fit-caustic` on caustics
//! measured elsewhere, checked against hyperbolas worked out by hand, and the
//! caustics a focus calibration keeps in its record — measured and fitted
//! planes, the fit per axis.

use std::fmt::Write as _;
use std::process::Command;

use serde_json::Value;

use seampilot::files::tool::ToolFile;

fn seampilot(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(args)
        // A saved calibration is archived in the data folder's history: not the user's.
        .env("SEAMPILOT_DATA", env!("CARGO_TARGET_TMPDIR"))
        .output()
        .expect("runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// d(z) = d0·√(1 + ((z − z0)/zR)²).
fn hyperbola(d0_um: f64, zr_mm: f64, z0_mm: f64, z_mm: f64) -> f64 {
    d0_um * (1.0 + ((z_mm - z0_mm) / zr_mm).powi(2)).sqrt()
}

/// M² = π·d0·Θ/(4λ) with Θ = d0/zR (D4σ, full angle).
fn m2(d0_um: f64, zr_mm: f64, wavelength_nm: f64) -> f64 {
    let (d0_mm, lambda_mm) = (d0_um * 1e-3, wavelength_nm * 1e-6);
    std::f64::consts::PI * d0_mm * (d0_mm / zr_mm) / (4.0 * lambda_mm)
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn fit_caustic_on_a_round_beam() {
    let dir = tempfile::tempdir().expect("temp dir");
    // 17 planes over ±3 zR around z0 = 12.5 mm: d0 = 300 µm, zR = 2.5 mm.
    let mut csv = String::from("# measured elsewhere\nz_mm,d_um\n");
    for i in 0..17 {
        let z = 12.5 - 7.5 + 15.0 * f64::from(i) / 16.0;
        let _ = writeln!(csv, "{z},{}", hyperbola(300.0, 2.5, 12.5, z));
    }
    let f = dir.path().join("c.csv");
    std::fs::write(&f, csv).expect("writes");
    let path = f.to_str().expect("utf-8");
    let (ok, out, err) = seampilot(&["fit-caustic", path, "--json"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).expect("JSON");
    let fit = &v["fit"];
    assert!((num(&fit["z0_mm"]) - 12.5).abs() < 1e-9, "{fit}");
    assert!((num(&fit["d0_um"]) - 300.0).abs() < 1e-6, "{fit}");
    assert!((num(&fit["rayleigh_mm"]) - 2.5).abs() < 1e-9, "{fit}");
    assert!(
        (num(&fit["m2"]) - m2(300.0, 2.5, 1064.0)).abs() < 1e-9,
        "{fit}"
    );
    assert!(v["x"].is_null() && v["iso11146_notes"].as_array().is_some_and(Vec::is_empty));
    // M² scales with 1/λ; the geometry does not change.
    let (ok, out, err) = seampilot(&["fit-caustic", path, "--wavelength-nm", "532", "--json"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).expect("JSON");
    assert!((num(&v["fit"]["m2"]) - m2(300.0, 2.5, 532.0)).abs() < 1e-9);
    let (ok, out, err) = seampilot(&["fit-caustic", path]);
    assert!(ok, "{err}");
    assert!(out.contains("d0 = 300.0 µm at z0 = 12.5000 mm"), "{out}");
}

#[test]
fn fit_caustic_per_axis_shows_astigmatism() {
    let dir = tempfile::tempdir().expect("temp dir");
    // x: 300 µm, zR 2.5 mm, waist at 10.4; y: 340 µm, zR 3.2 mm, waist at 9.8.
    let mut csv = String::from("z_mm;dx_um;dy_um\n");
    for i in 0..21 {
        let z = 2.0 + 16.0 * f64::from(i) / 20.0;
        let _ = writeln!(
            csv,
            "{z};{};{}",
            hyperbola(300.0, 2.5, 10.4, z),
            hyperbola(340.0, 3.2, 9.8, z)
        );
    }
    let f = dir.path().join("astig.csv");
    std::fs::write(&f, csv).expect("writes");
    let (ok, out, err) = seampilot(&["fit-caustic", f.to_str().expect("utf-8"), "--json"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).expect("JSON");
    assert!((num(&v["x"]["z0_mm"]) - 10.4).abs() < 1e-9, "{v}");
    assert!((num(&v["y"]["z0_mm"]) - 9.8).abs() < 1e-9, "{v}");
    assert!((num(&v["astigmatism_mm"]) - 0.6).abs() < 1e-9, "{v}");
    assert!((num(&v["x"]["m2"]) - m2(300.0, 2.5, 1064.0)).abs() < 1e-9);
    assert!((num(&v["y"]["m2"]) - m2(340.0, 3.2, 1064.0)).abs() < 1e-9);
}

#[test]
fn fit_caustic_refuses_bad_files_with_the_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (text, says) in [
        ("z,d\n1,2\n", "no `z_mm` column"),
        ("z_mm,w_um\n1,2\n", "no diameters"),
        (
            "z_mm,d_um\n1,300\n2,NaN\n",
            "line 3: d_um: `NaN` is not a finite number",
        ),
        ("z_mm,d_um\n1,300\n2,310\n", "at least 5 planes"),
        ("z_mm,d_um\n1,-3\n", "must be positive"),
    ] {
        let f = dir.path().join("bad.csv");
        std::fs::write(&f, text).expect("writes");
        let (ok, _, err) = seampilot(&["fit-caustic", f.to_str().expect("utf-8")]);
        assert!(!ok && err.contains(says), "{text:?}: {err}");
    }
}

#[test]
fn a_focus_calibration_records_every_caustic() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("laser.tool.json");
    let (ok, _, err) = seampilot(&[
        "calibrate-focus",
        "--scenario",
        "paper",
        "--method",
        "paper",
        "--seed",
        "5",
        "--skip-sensor",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(ok, "{err}");
    let t = ToolFile::load(&out).expect("loads");
    let c = t.calibration.expect("a record");
    assert!(c.caustics.len() >= 5, "{}", c.caustics.len());
    for rec in &c.caustics {
        assert!(rec.planes.len() >= 10, "{}", rec.orientation);
        let f = &rec.fit;
        for p in &rec.planes {
            // The fitted plane, worked out from the fit's own parameters.
            let want = (f.d0_um.powi(2) + (f.theta_scan_mrad * (p.s_mm - f.s0_mm)).powi(2)).sqrt();
            assert!((p.fit_d_um - want).abs() < 1e-9);
            // Measured and fitted agree to the analyzer's noise (a few %).
            assert!((p.d_um / p.fit_d_um - 1.0).abs() < 0.1, "{p:?}");
        }
        let axes = rec.axes.expect("both axes fit");
        // The simulated beam is round: its waists coincide to the noise.
        assert!(
            axes.astigmatism_mm().abs() < 0.5,
            "{}: {axes:?}",
            rec.orientation
        );
    }
}

/// Issue 26, case 12: what `fit-caustic` took without a word. A waist
/// outside the scan is said; an M² no beam has is refused; a file with both
/// kinds of diameter columns is refused; quoted numbers are read as the
/// quoted header is.
#[test]
fn fit_caustic_says_what_iso_11146_asks_and_refuses_what_no_beam_does() {
    let dir = tempfile::tempdir().expect("temp dir");
    let write = |name: &str, text: &str| {
        let f = dir.path().join(name);
        std::fs::write(&f, text).expect("writes");
        f
    };
    // The waist 20 mm beyond a 0…30 mm scan (d0 300 µm, zR 10 mm).
    let mut outside = String::from("z_mm,d_um\n");
    for i in 0..16 {
        let z = 2.0 * f64::from(i);
        let _ = writeln!(outside, "{z},{}", hyperbola(300.0, 10.0, 50.0, z));
    }
    let f = write("outside.csv", &outside);
    let (ok, out, err) = seampilot(&["fit-caustic", f.to_str().expect("utf-8"), "--json"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).expect("JSON");
    assert!((num(&v["fit"]["z0_mm"]) - 50.0).abs() < 1e-6, "{v}");
    let notes = v["iso11146_notes"].to_string();
    assert!(
        notes.contains("outside the scanned range 0.000 … 30.000 mm"),
        "{notes}"
    );
    // The round beam's diameters written in mm: M² ≈ 0.
    let mut mm = String::from("z_mm,d_um\n");
    for i in 0..17 {
        let z = 5.0 + 15.0 * f64::from(i) / 16.0;
        let _ = writeln!(mm, "{z},{}", hyperbola(300.0, 2.5, 12.5, z) * 1e-3);
    }
    let f = write("mm.csv", &mm);
    let (ok, _, err) = seampilot(&["fit-caustic", f.to_str().expect("utf-8")]);
    assert!(!ok && err.contains("no beam has M² below 1"), "{err}");
    // d_um beside dx_um and dy_um: which one is meant?
    let f = write("both.csv", "z_mm,d_um,dx_um,dy_um\n1,300,300,300\n");
    let (ok, _, err) = seampilot(&["fit-caustic", f.to_str().expect("utf-8")]);
    assert!(!ok && err.contains("not both"), "{err}");
    // Quoted numbers, as a spreadsheet writes them.
    let mut quoted = String::from("\"z_mm\",\"d_um\"\n");
    for i in 0..17 {
        let z = 12.5 - 7.5 + 15.0 * f64::from(i) / 16.0;
        let _ = writeln!(quoted, "\"{z}\",\"{}\"", hyperbola(300.0, 2.5, 12.5, z));
    }
    let f = write("quoted.csv", &quoted);
    let (ok, out, err) = seampilot(&["fit-caustic", f.to_str().expect("utf-8"), "--json"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).expect("JSON");
    assert!((num(&v["fit"]["d0_um"]) - 300.0).abs() < 1e-6, "{v}");
}
