//! The second hostile-input probe's cases (issue 26) that end in a file, a
//! pipe or an exit code: `report` under the output policy, inputs that are
//! FIFOs or endless devices, a caustic too large to fit, non-ASCII
//! controller files, and `--help` with nowhere to write.
//! (History races and hostile report fields need threads or a data folder:
//! `tests/history.rs` and `tests/report.rs`.)

use std::fmt::Write as _;

use super::cases::{Case, LINE, Stdout, case, scenario, sense_case};

/// A calibrated sensor tool: what `report` reports on.
const CALIBRATED: &str = r#"{
  "schema": "seampilot.tool",
  "version": 1,
  "name": "sensor calibrated",
  "kind": "sensor",
  "trans": [0.0, 0.0, 250.0, 0.0, 0.0, 0.0],
  "calibration": {
    "method": "sensor-tcp/best",
    "sigma_um": [20.0, 20.0, 30.0],
    "date": "2026-12-12T09:00:00Z",
    "assumed": [0.0, 0.0, 250.0, 0.0, 0.0, 0.0],
    "cell": "paper"
  }
}
"#;

/// A KRL tool definition right after a byte-order mark, and an accented
/// comment (it panicked: the name before `=` sliced by a byte index).
const KRL_BOM: &str =
    "\u{feff}TOOL_DATA[1]={X 1.5,Y 0,Z 100,A 0,B 0,C 0}\n; outil de soudage é 日\n";

/// A caustic of `n` planes, a waist at 25 mm over 0…50 mm.
fn caustic(n: usize) -> String {
    let mut s = String::from("z_mm,d_um\n");
    for i in 0..n {
        let z = 50.0 * i as f64 / (n - 1) as f64;
        let d = (300.0_f64.powi(2) + (10.0 * (z - 25.0)).powi(2)).sqrt();
        let _ = writeln!(s, "{z:.4},{d:.3}");
    }
    s
}

#[allow(clippy::too_many_lines)] // one table of cases, read top to bottom
pub(super) fn cases() -> Vec<Case> {
    let rec = || ("t.tool.json", CALIBRATED.to_owned());
    let mut v = vec![
        case(
            "report -o over its record (with --force)",
            &[rec()],
            &["report", "t.tool.json", "-o", "t.tool.json", "--force"],
        ),
        case(
            "report -o an existing file, no --force",
            &[rec(), ("old.html", "kept\n".into())],
            &["report", "t.tool.json", "-o", "old.html"],
        ),
        case(
            "report -o /dev/null (a device node)",
            &[rec()],
            &["report", "t.tool.json", "-o", "/dev/null", "--force"],
        ),
        case(
            "report /dev/zero",
            &[],
            &["report", "/dev/zero", "-o", "r.html"],
        ),
        case("fit-caustic /dev/zero", &[], &["fit-caustic", "/dev/zero"]),
        case(
            "fit-caustic on 20 000 planes",
            &[("c.csv", caustic(20_000))],
            &["fit-caustic", "c.csv"],
        ),
    ];
    let mut good = case(
        "fit-caustic on 40 planes (control)",
        &[("c.csv", caustic(40))],
        &["fit-caustic", "c.csv"],
    );
    good.ok_code = Some(0);
    v.push(good);
    let mut krl = case(
        "import KRL with a BOM before the name",
        &[("t.src", KRL_BOM.to_owned())],
        &["import", "--format", "krl", "t.src", "-o", "k.tool.json"],
    );
    krl.ok_code = Some(0);
    v.push(krl);
    for (name, fifo, args) in [
        (
            "export a FIFO",
            "in.tool.json",
            &["export", "--format", "krl", "in.tool.json"][..],
        ),
        (
            "import a FIFO",
            "in.src",
            &["import", "--format", "krl", "in.src", "-o", "k.tool.json"][..],
        ),
        (
            "report a FIFO",
            "in.tool.json",
            &["report", "in.tool.json", "-o", "r.html"][..],
        ),
        (
            "fit-caustic a FIFO",
            "in.csv",
            &["fit-caustic", "in.csv"][..],
        ),
        (
            "--scenario a FIFO",
            "s.toml",
            &[
                "sense",
                "--scenario",
                "s.toml",
                "--at",
                "trans(600,0,-600,0,180,0)",
            ][..],
        ),
        (
            "teach --sensor-tool a FIFO",
            "in.tool.json",
            &[
                "teach",
                "--scenario",
                "sine",
                "--sensor-tool",
                "in.tool.json",
                "--out",
                "p.path.json",
            ][..],
        ),
    ] {
        let mut c = case(name, &[], args);
        c.fifos.push(fifo);
        v.push(c);
    }
    // Numbers no cell can run: refused with their name and range.
    for (name, args) in [
        (
            "teach --spacing-mm 1e-9",
            &[
                "teach",
                "--scenario",
                "sine",
                "--sensor-tool",
                "true",
                "--spacing-mm",
                "1e-9",
            ][..],
        ),
        (
            "teach on the move at 1e-9 mm/s",
            &[
                "teach",
                "--scenario",
                "sine",
                "--sensor-tool",
                "true",
                "--method",
                "move",
                "--speed-mm-s",
                "1e-9",
            ][..],
        ),
        (
            "calibrate-timing --speeds 1e-9,1e-9",
            &[
                "calibrate-timing",
                "--scenario",
                "sine",
                "--sensor-tool",
                "true",
                "--speeds-mm-s",
                "1e-9,1e-9",
            ][..],
        ),
        (
            "monte-carlo --runs 1000000000",
            &[
                "monte-carlo",
                "--scenario",
                "paper",
                "--procedure",
                "tcp",
                "--runs",
                "1000000000",
            ][..],
        ),
        (
            "sim-device --speed 1e-300",
            &[
                "sim-device",
                "--scenario",
                "paper",
                "--speed",
                "1e-300",
                "--max-s",
                "1",
            ][..],
        ),
        (
            "sim-device --watchdog-ms inf",
            &[
                "sim-device",
                "--scenario",
                "paper",
                "--watchdog-ms",
                "inf",
                "--max-s",
                "1",
            ][..],
        ),
        (
            "sim-device --fault delay-ms=18446744073709551615",
            &[
                "sim-device",
                "--scenario",
                "paper",
                "--fault",
                "delay-ms=18446744073709551615",
                "--max-s",
                "1",
            ][..],
        ),
        (
            "calibrate-tcp --params with plan.max_tilt_deg 1e300",
            &["calibrate-tcp", "--scenario", "paper", "--params", "p.json"][..],
        ),
        (
            "calibrate-focus --params with max_laser_on_s 1e300",
            &[
                "calibrate-focus",
                "--scenario",
                "paper",
                "--skip-sensor",
                "--params",
                "f.json",
            ][..],
        ),
        (
            "calibrate-focus --params with scan.range_rayleigh 1e300",
            &[
                "calibrate-focus",
                "--scenario",
                "paper",
                "--skip-sensor",
                "--params",
                "r.json",
            ][..],
        ),
    ] {
        let files: &[(&'static str, String)] = &[
            ("p.json", r#"{"plan": {"max_tilt_deg": 1e300}}"#.into()),
            ("f.json", r#"{"max_laser_on_s": 1e300}"#.into()),
            ("r.json", r#"{"scan": {"range_rayleigh": 1e300}}"#.into()),
        ];
        v.push(case(name, files, args));
    }
    for (name, extra) in [
        ("noise.robot_um = 1e308", "[noise]\nrobot_um = 1e308\n"),
        ("laser.m2 = inf", "[laser]\nm2 = inf\n"),
        ("robot.accel_mm_s2 = 1e-9", "[robot]\naccel_mm_s2 = 1e-9\n"),
        ("sensor.rate_hz = 1e-6", "[sensor]\nrate_hz = 1e-6\n"),
        (
            "beam analyzer at 1e308 mm",
            "[beam_analyzer]\nframe = [1e308, 0.0, -600.0, 0.0, 0.0, 0.0]\n",
        ),
        (
            "laser tool turned by 1e308°",
            "[laser_tool]\nassumed = [0.0, 60.0, 300.0, 1e308, 0.0, 0.0]\ntrue = [0.0, 60.0, 300.0, 0.0, 0.0, 0.0]\n",
        ),
    ] {
        v.push(sense_case(name, scenario(extra, LINE)));
    }
    // Tool files every later command can load, and nothing the importers
    // would refuse: the same bounds on both sides.
    let far = CALIBRATED.replace(
        "[0.0, 0.0, 250.0, 0.0, 0.0, 0.0],\n  \"calibration\"",
        "[0.0, 0.0, 5001.0, 0.0, 0.0, 0.0],\n  \"calibration\"",
    );
    let huge = CALIBRATED.replace(
        "[0.0, 0.0, 250.0, 0.0, 0.0, 0.0],\n  \"calibration\"",
        "[1e308, 0.0, 250.0, 0.0, 0.0, 0.0],\n  \"calibration\"",
    );
    for (name, file, args) in [
        (
            "import --name ''",
            ("t.src", KRL_BOM.to_owned()),
            &[
                "import",
                "--format",
                "krl",
                "t.src",
                "-o",
                "k.tool.json",
                "--name",
                "",
            ][..],
        ),
        (
            "import --name with a newline",
            ("t.src", KRL_BOM.to_owned()),
            &[
                "import",
                "--format",
                "krl",
                "t.src",
                "-o",
                "k.tool.json",
                "--name",
                "a\nb",
            ][..],
        ),
        (
            "import --format json, trans 1e308",
            ("t.tool.json", huge),
            &[
                "import",
                "--format",
                "json",
                "t.tool.json",
                "-o",
                "k.tool.json",
            ][..],
        ),
        (
            "export a tool 5001 mm from the flange",
            ("t.tool.json", far),
            &["export", "--format", "vplus", "t.tool.json"][..],
        ),
    ] {
        v.push(case(name, &[file], args));
    }
    for (name, args) in [
        ("--version > /dev/full", &["--version"][..]),
        ("--help > /dev/full", &["--help"][..]),
    ] {
        let mut c = case(name, &[], args);
        c.stdout = Stdout::Full;
        v.push(c);
    }
    v
}
