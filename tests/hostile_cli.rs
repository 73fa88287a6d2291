//! Hostile input and hostile conditions on the command line (issue 17): every
//! case ends in a clear error or a good result, never a panic (exit 101), an
//! abort (134), a runaway or a file destroyed. Each case is bounded: a
//! runaway would show as the test's own timeout.
//!
//! `SEAMPILOT_BIN` runs the cases against another binary (e.g. one built
//! before the fixes, to see them fail).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> PathBuf {
    std::env::var_os("SEAMPILOT_BIN").map_or_else(
        || PathBuf::from(env!("CARGO_BIN_EXE_seampilot")),
        PathBuf::from,
    )
}

/// Run with a deadline: a runaway fails the test instead of hanging it.
/// (The output is drained meanwhile, so a long message cannot block the child.)
fn run_in(dir: &Path, args: &[&str], limit: Duration) -> Output {
    let child = Command::new(bin())
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("seampilot runs");
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || tx.send(child.wait_with_output()));
    if let Ok(out) = rx.recv_timeout(limit) {
        out.expect("output")
    } else {
        let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
        let shown: Vec<String> = args.iter().map(|a| a.chars().take(80).collect()).collect();
        panic!("runaway: {shown:?} still running after {limit:?}");
    }
}

fn run(dir: &Path, args: &[&str]) -> Output {
    run_in(dir, args, Duration::from_secs(20))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A clear error: exit 1, one `seampilot:` message containing `needle`, no
/// panic, no Rust debug text.
fn clear_error(o: &Output, needle: &str) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "exit {:?}: {e}", o.status);
    assert!(e.contains("seampilot: "), "{e}");
    assert!(e.contains(needle), "expected {needle:?} in: {e}");
    for bad in [
        "panicked",
        "$__serde",
        "None",
        "Some(",
        "overflowed its stack",
    ] {
        assert!(!e.contains(bad), "{bad:?} in: {e}");
    }
    e
}

const TOOL: &str = include_str!("golden/input.tool.json");

/// A small cell of its own (not a shipped scenario): `workpieces` are
/// `[[workpiece]]` tables, `extra` goes before them.
fn scenario(extra: &str, workpieces: &str) -> String {
    format!(
        "seed = 1\n[sensor_tool]\nassumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]\ntrue = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]\n{extra}\n{workpieces}"
    )
}

const LINE: &str =
    "[[workpiece]]\nkind = \"line\"\nframe = [600.0, 0.0, -600.0, 0.0, 0.0, 0.0]\nlength = 100.0\n";

/// `sense` on a scenario written to `s.toml`.
fn sense(dir: &Path, text: &str) -> Output {
    std::fs::write(dir.join("s.toml"), text).expect("write");
    run(
        dir,
        &[
            "sense",
            "--scenario",
            "s.toml",
            "--at",
            "trans(600,0,-600,0,180,0)",
        ],
    )
}

// 1. Data destroyed with exit 0 -----------------------------------------

#[test]
fn out_over_an_input_is_refused_and_the_input_kept() {
    let d = tempfile::tempdir().expect("tempdir");
    std::fs::write(d.path().join("cal.tool.json"), TOOL).expect("write");
    let o = run(
        d.path(),
        &[
            "teach",
            "--scenario",
            "sine",
            "--sensor-tool",
            "cal.tool.json",
            "--out",
            "cal.tool.json",
            "--force",
        ],
    );
    clear_error(&o, "sensor tool file");
    let kept = std::fs::read_to_string(d.path().join("cal.tool.json")).expect("read");
    assert_eq!(kept, TOOL);

    std::fs::write(d.path().join("j.jsonl"), "journal\n").expect("write");
    let o = run(
        d.path(),
        &[
            "recover",
            "--journal",
            "j.jsonl",
            "--out",
            "./j.jsonl",
            "--force",
        ],
    );
    clear_error(&o, "journal");
    let kept = std::fs::read_to_string(d.path().join("j.jsonl")).expect("read");
    assert_eq!(kept, "journal\n");

    let o = run(
        d.path(),
        &[
            "export",
            "--format",
            "krl",
            "cal.tool.json",
            "-o",
            "cal.tool.json",
            "--force",
        ],
    );
    clear_error(&o, "input file");
    let o = run(
        d.path(),
        &[
            "import",
            "--format",
            "json",
            "cal.tool.json",
            "-o",
            "cal.tool.json",
            "--force",
        ],
    );
    clear_error(&o, "controller file");
    // The scenario file is an input too; a shipped scenario's name is not a file.
    std::fs::write(d.path().join("cell.toml"), scenario("", LINE)).expect("write");
    let o = run(
        d.path(),
        &[
            "calibrate-tcp",
            "--scenario",
            "cell.toml",
            "--out",
            "cell.toml",
            "--force",
        ],
    );
    clear_error(&o, "scenario file");
    assert_eq!(
        std::fs::read_to_string(d.path().join("cell.toml")).expect("read"),
        scenario("", LINE)
    );
    assert_eq!(
        std::fs::read_to_string(d.path().join("cal.tool.json")).expect("read"),
        TOOL
    );
}

#[test]
fn out_on_a_device_node_is_refused() {
    let d = tempfile::tempdir().expect("tempdir");
    std::fs::write(d.path().join("cal.tool.json"), TOOL).expect("write");
    for args in [
        &[
            "export",
            "--format",
            "krl",
            "cal.tool.json",
            "-o",
            "/dev/null",
            "--force",
        ][..],
        &[
            "import",
            "--format",
            "json",
            "cal.tool.json",
            "-o",
            "/dev/null",
            "--force",
        ][..],
        &[
            "calibrate-tcp",
            "--scenario",
            "paper",
            "--out",
            "/dev/null",
            "--force",
        ][..],
    ] {
        let o = run(d.path(), args);
        clear_error(&o, "not a regular file");
    }
    assert!(Path::new("/dev/null").exists());
}

#[test]
fn an_existing_output_needs_force() {
    let d = tempfile::tempdir().expect("tempdir");
    std::fs::write(d.path().join("cal.tool.json"), TOOL).expect("write");
    std::fs::write(d.path().join("old.src"), "keep me").expect("write");
    let export = [
        "export",
        "--format",
        "krl",
        "cal.tool.json",
        "-o",
        "old.src",
    ];
    let e = clear_error(&run(d.path(), &export), "--force");
    assert!(e.contains("old.src"), "{e}");
    assert_eq!(
        std::fs::read_to_string(d.path().join("old.src")).expect("read"),
        "keep me"
    );
    for args in [
        &[
            "import",
            "--format",
            "json",
            "cal.tool.json",
            "-o",
            "old.src",
        ][..],
        &["recover", "--journal", "cal.tool.json", "--out", "old.src"][..],
        &["teach", "--scenario", "sine", "--out", "old.src"][..],
        &["calibrate-tcp", "--scenario", "paper", "--out", "old.src"][..],
        &["calibrate-focus", "--scenario", "paper", "--out", "old.src"][..],
    ] {
        let o = run(d.path(), args);
        clear_error(&o, "refusing to replace an existing file");
    }
    assert_eq!(
        std::fs::read_to_string(d.path().join("old.src")).expect("read"),
        "keep me"
    );
    let mut forced = export.to_vec();
    forced.push("--force");
    let o = run(d.path(), &forced);
    assert!(o.status.success(), "{}", stderr(&o));
    let new = std::fs::read_to_string(d.path().join("old.src")).expect("read");
    assert!(new.contains("TOOL_DATA"), "{new}");
    // Written through a temporary beside it, and nothing left over.
    let names: Vec<_> = std::fs::read_dir(d.path())
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.ends_with("tmp~")), "{names:?}");
}

// 3. Panics --------------------------------------------------------------

#[test]
fn a_polyline_that_doubles_back_is_refused_not_a_panic() {
    let d = tempfile::tempdir().expect("tempdir");
    let wp = "[[workpiece]]\nkind = \"polyline\"\nframe = [600.0, 0.0, -600.0, 0.0, 0.0, 0.0]\npoints = [[0, 0], [50, 0], [49, 0]]\ncorner_radius = 5\n";
    let e = clear_error(
        &sense(d.path(), &scenario("", wp)),
        "doubles back at point 2",
    );
    assert!(e.contains("workpiece[1].corner_radius"), "{e}");
    let big = "[[workpiece]]\nkind = \"polyline\"\nframe = [600.0, 0.0, -600.0, 0.0, 0.0, 0.0]\npoints = [[0, 0], [50, 0], [50, 50]]\ncorner_radius = 1000\n";
    clear_error(&sense(d.path(), &scenario("", big)), "does not fit");
}

#[test]
fn a_closed_pipe_and_a_full_device_end_with_a_message() {
    let d = tempfile::tempdir().expect("tempdir");
    // The reading end is closed before the process starts: its first write fails.
    let (reader, writer) = std::io::pipe().expect("pipe");
    drop(reader);
    let o = Command::new(bin())
        .args(["error-table"])
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .expect("runs");
    let e = clear_error(&o, "broken pipe");
    assert!(e.contains("standard output"), "{e}");

    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    let o = Command::new(bin())
        .args(["loc", "trans(600,0,-600,0,180,0)"])
        .current_dir(d.path())
        .stdout(full)
        .stderr(Stdio::piped())
        .output()
        .expect("runs");
    clear_error(&o, "No space left on device");
}

// 4. Runaways ------------------------------------------------------------

#[test]
fn huge_lengths_and_files_are_refused_before_any_work() {
    let d = tempfile::tempdir().expect("tempdir");
    let t0 = Instant::now();
    for (wp, needle) in [
        (LINE.replace("100.0", "1e308"), "larger than a welding cell allows"),
        (LINE.replace("100.0", "1e7"), "at most 3000"),
        (
            "[[workpiece]]\nkind = \"helix\"\nframe = [600.0, 0.0, -600.0, 0.0, 0.0, 0.0]\nradius = 1e9\nlead = 5\nlength = 100\n".to_owned(),
            "workpiece[1].radius",
        ),
    ] {
        clear_error(&sense(d.path(), &scenario("", &wp)), needle);
    }
    let e = clear_error(
        &sense(d.path(), &scenario("[robot]\nmodel = \"/dev/zero\"", LINE)),
        "not a regular file",
    );
    assert!(e.contains("robot.model"), "{e}");
    clear_error(
        &run(
            d.path(),
            &["loc", "joints(0,-90,90,0,0,0)", "--robot", "/dev/zero"],
        ),
        "not a regular file",
    );
    // Every other input too: tools, paths, journals, parameters, controller files.
    for args in [
        &["teach", "--scenario", "sine", "--sensor-tool", "/dev/zero"][..],
        &[
            "replay",
            "--scenario",
            "sine",
            "--sensor-tool",
            "true",
            "--path",
            "/dev/zero",
        ][..],
        &["recover", "--journal", "/dev/zero"][..],
        &[
            "calibrate-tcp",
            "--scenario",
            "paper",
            "--params",
            "/dev/zero",
        ][..],
        &["export", "--format", "krl", "/dev/zero"][..],
        &[
            "import",
            "--format",
            "rapid",
            "/dev/zero",
            "-o",
            "t.tool.json",
        ][..],
    ] {
        let e = stderr(&run(d.path(), args));
        assert!(
            e.contains("larger than 4096 KiB") || e.contains("not a regular file"),
            "{args:?}: {e}"
        );
    }
    // 5 MB of workpieces: refused by its size, not parsed for minutes.
    let many = LINE.repeat(5_000_000 / LINE.len());
    clear_error(&sense(d.path(), &scenario("", &many)), "too large");
    // 40 workpieces: more than a cell holds.
    let mut forty = String::new();
    for i in 0..40 {
        forty.push_str(&LINE.replace("0.0, -600.0", &format!("{}.0, -600.0", i * 20)));
    }
    clear_error(&sense(d.path(), &scenario("", &forty)), "at most 32");
    assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let d = tempfile::tempdir().expect("tempdir");
    let deep = format!("{}trans(600){}", "(".repeat(7500), ")".repeat(7500));
    let o = run(d.path(), &["loc", &deep]);
    clear_error(&o, "nested more than");
    let minus = format!("trans({}1)", "-".repeat(100_000));
    clear_error(&run(d.path(), &["loc", &minus]), "nested more than");
    let frame = format!("{}trans(0,0,250){}", "(".repeat(8000), ")".repeat(8000));
    let text = scenario("", LINE).replace(
        "assumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]",
        &format!("assumed = \"{frame}\""),
    );
    let e = clear_error(&sense(d.path(), &text), "sensor_tool.assumed");
    assert!(
        e.len() < 600,
        "the message quotes all of the expression: {e}"
    );
}

#[test]
fn counts_that_would_run_for_days_are_refused() {
    let d = tempfile::tempdir().expect("tempdir");
    let o = run(
        d.path(),
        &[
            "calibrate-tcp",
            "--scenario",
            "paper",
            "--samples",
            "1000000000",
        ],
    );
    clear_error(&o, "samples_per_pose = 1000000000: expected 1 … 200");
    let o = run(
        d.path(),
        &[
            "calibrate-tcp",
            "--scenario",
            "paper",
            "--method",
            "paper",
            "--max-iterations",
            "1000000",
        ],
    );
    clear_error(&o, "at most 100");
}

// 5. Silently accepted nonsense ---------------------------------------------

#[test]
fn nonsense_cells_are_refused_with_the_key_and_line() {
    let d = tempfile::tempdir().expect("tempdir");
    let cases: Vec<(String, &str, &str)> = vec![
        (
            scenario(
                "",
                &LINE.replace("600.0, 0.0, -600.0", "5000.0, 0.0, -600.0"),
            ),
            "out of reach",
            "workpiece[1]",
        ),
        (
            scenario("", &LINE.replace("600.0, 0.0, -600.0", "0.0, 0.0, 0.0")),
            "inside the robot",
            "workpiece[1]",
        ),
        (
            scenario("", &format!("{LINE}{LINE}")),
            "overlaps workpiece 1",
            "workpiece[2]",
        ),
        (
            scenario(
                "[safety]\nworkspace_min_mm = [1000.0, -1000.0, -700.0]\nworkspace_max_mm = [-1000.0, 1000.0, 1100.0]",
                LINE,
            ),
            "minimum must lie below its maximum",
            "line 6",
        ),
        (
            scenario("[safety]\nmax_speed_mm_s = 0.0", LINE),
            "safety.max_speed_mm_s",
            "line 6",
        ),
        (
            scenario("[robot]\naccel_mm_s2 = -1.0", LINE),
            "robot.accel_mm_s2",
            "line 6",
        ),
        (
            scenario("[sensor]\nrate_hz = 1e9", LINE),
            "sensor.rate_hz",
            "line 6",
        ),
        (
            scenario("[robot]\nsettle_s = 1e6", LINE),
            "1e6 is larger than a welding cell allows",
            "line 6",
        ),
        (
            scenario("", LINE).replace(
                "assumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]",
                "assumed = \"trans(1e308*10, 0, 250)\"",
            ),
            "not finite",
            "sensor_tool.assumed",
        ),
        (
            scenario("", &LINE.replace("length = 100.0", "length = \"long\"")),
            "workpiece[1].length",
            "line 9",
        ),
    ];
    for (text, what, where_) in cases {
        let e = clear_error(&sense(d.path(), &text), what);
        assert!(e.contains(where_), "expected {where_:?} in: {e}");
    }
    clear_error(
        &run(d.path(), &["loc", "trans(1e999)"]),
        "not a finite number",
    );
    clear_error(
        &run(d.path(), &["loc", "trans(1e308):trans(1e308)"]),
        "not a finite location",
    );
}

// 7. Exit codes ----------------------------------------------------------

#[test]
fn replay_exit_codes_follow_the_verdict() {
    let d = tempfile::tempdir().expect("tempdir");
    let o = run(
        d.path(),
        &[
            "teach",
            "--scenario",
            "sine",
            "--sensor-tool",
            "true",
            "--max-length-mm",
            "8",
            "--out",
            "p.path.json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let replay = |offset: Option<&str>| {
        let mut a = vec![
            "replay",
            "--scenario",
            "sine",
            "--sensor-tool",
            "true",
            "--path",
            "p.path.json",
        ];
        if let Some(o) = offset {
            a.extend(["--offset-mm", o]);
        }
        run(d.path(), &a)
    };
    assert_eq!(replay(None).status.code(), Some(0));
    let fail = replay(Some("0,3,0"));
    assert_eq!(fail.status.code(), Some(3), "{}", stderr(&fail));
    assert!(stderr(&fail).contains("replay: fail"), "{}", stderr(&fail));
    // zs points into the surface: 30 mm above the part the seam is out of view.
    let lost = replay(Some("0,0,-30"));
    assert_eq!(lost.status.code(), Some(5), "{}", stderr(&lost));
    assert!(stderr(&lost).contains("seam lost"), "{}", stderr(&lost));
    // 30 mm into the part the laser nozzle would pass within the guard's
    // clearance of the plate: refused before anything moves, naming both.
    let into = replay(Some("0,0,30"));
    assert_eq!(into.status.code(), Some(1), "{}", stderr(&into));
    let e = stderr(&into);
    assert!(
        e.contains("laser nozzle") && e.contains("sine plate") && e.contains("keep-out"),
        "{e}"
    );
}

// 6. Messages ------------------------------------------------------------

#[test]
fn an_unreachable_start_names_its_target_once() {
    let d = tempfile::tempdir().expect("tempdir");
    let far = "[start]\nteach = [900.0, 0.0, -700.0, 0.0, 180.0, 0.0]\n[[workpiece]]\nkind = \"line\"\nframe = [900.0, 0.0, -700.0, 0.0, 0.0, 0.0]\nlength = 100.0\n";
    std::fs::write(d.path().join("far.toml"), scenario("", far)).expect("write");
    let o = run(
        d.path(),
        &["teach", "--scenario", "far.toml", "--sensor-tool", "true"],
    );
    let e = clear_error(&o, "teach start");
    assert_eq!(
        e.matches("900.000 0.000 -700.000").count(),
        1,
        "the target twice: {e}"
    );
}

// The campaign ---------------------------------------------------------------

#[test]
fn the_reliability_campaign_has_no_bad_outcome() {
    let d = tempfile::tempdir().expect("tempdir");
    let o = run_in(d.path(), &["reliability", "--json"], Duration::from_mins(2));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let cases = v.as_array().expect("cases");
    assert!(cases.len() >= 30, "{}", cases.len());
    for c in cases {
        assert_eq!(c["pass"], true, "{c}");
    }
}
