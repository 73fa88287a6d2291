//! The campaign's catalogue: every hostile-input case, with the files it
//! writes, its command line, what it must not destroy and how it must end.

use std::time::Duration;

/// Where the case's standard output goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Stdout {
    Piped,
    /// A pipe whose reading end is closed before the process starts.
    ClosedPipe,
    /// `/dev/full`: every write fails with "no space left".
    Full,
}

/// One case: files to write, the command line, what it must not destroy.
pub(super) struct Case {
    pub(super) name: &'static str,
    pub(super) files: Vec<(&'static str, String)>,
    pub(super) args: Vec<String>,
    pub(super) keep: Vec<&'static str>,
    /// Names made as FIFOs (nobody writes to them) before the run.
    pub(super) fifos: Vec<&'static str>,
    pub(super) stdout: Stdout,
    /// The exit code that counts as `ok` (0, or a replay verdict's code);
    /// `None`: the input must be refused with a clear error.
    pub(super) ok_code: Option<i32>,
    pub(super) limit: Duration,
}

pub(super) fn case(name: &'static str, files: &[(&'static str, String)], args: &[&str]) -> Case {
    Case {
        name,
        files: files.to_vec(),
        args: args.iter().map(|a| (*a).to_owned()).collect(),
        keep: files.iter().map(|f| f.0).collect(),
        fifos: Vec::new(),
        stdout: Stdout::Piped,
        ok_code: None,
        limit: Duration::from_secs(30),
    }
}

const TOOL: &str = r#"{
  "schema": "seampilot.tool",
  "version": 1,
  "name": "sensor calibrated",
  "kind": "sensor",
  "trans": [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]
}
"#;

pub(super) const LINE: &str =
    "[[workpiece]]\nkind = \"line\"\nframe = [600.0, 0.0, -600.0, 0.0, 0.0, 0.0]\nlength = 100.0\n";

/// A small cell of the campaign's own.
pub(super) fn scenario(extra: &str, workpieces: &str) -> String {
    format!(
        "seed = 1\n[sensor_tool]\nassumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]\ntrue = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]\n{extra}\n{workpieces}"
    )
}

pub(super) fn sense_case(name: &'static str, text: String) -> Case {
    case(
        name,
        &[("s.toml", text)],
        &[
            "sense",
            "--scenario",
            "s.toml",
            "--at",
            "trans(600,0,-600,0,180,0)",
        ],
    )
}

fn polyline(points: &str, radius: &str) -> String {
    format!(
        "[[workpiece]]\nkind = \"polyline\"\nframe = [600.0, 0.0, -600.0, 0.0, 0.0, 0.0]\npoints = {points}\ncorner_radius = {radius}\n"
    )
}

#[allow(clippy::too_many_lines)] // one table of cases, read top to bottom
pub(super) fn cases() -> Vec<Case> {
    let tool = || ("cal.tool.json", TOOL.to_owned());
    let mut v = vec![
        case(
            "teach --out over its --sensor-tool",
            &[tool()],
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
        ),
        case(
            "recover --out over its --journal",
            &[("j.jsonl", "journal\n".into())],
            &[
                "recover",
                "--journal",
                "j.jsonl",
                "--out",
                "j.jsonl",
                "--force",
            ],
        ),
        case(
            "export -o over its input",
            &[tool()],
            &[
                "export",
                "--format",
                "krl",
                "cal.tool.json",
                "-o",
                "cal.tool.json",
                "--force",
            ],
        ),
        case(
            "import -o /dev/null (a device node)",
            &[tool()],
            &[
                "import",
                "--format",
                "json",
                "cal.tool.json",
                "-o",
                "/dev/null",
                "--force",
            ],
        ),
        case(
            "calibrate-tcp --out an existing file, no --force",
            &[("old.tool.json", TOOL.to_owned())],
            &[
                "calibrate-tcp",
                "--scenario",
                "paper",
                "--out",
                "old.tool.json",
            ],
        ),
        case(
            "teach --out an existing file, no --force",
            &[("old.path.json", "{}".into())],
            &["teach", "--scenario", "sine", "--out", "old.path.json"],
        ),
        case(
            "export -o an existing file, no --force",
            &[tool(), ("old.src", "keep".into())],
            &[
                "export",
                "--format",
                "krl",
                "cal.tool.json",
                "-o",
                "old.src",
            ],
        ),
        case(
            "export -o a folder",
            &[tool()],
            &["export", "--format", "krl", "cal.tool.json", "-o", "."],
        ),
        sense_case(
            "polyline doubling back, corner_radius 5",
            scenario("", &polyline("[[0, 0], [50, 0], [49, 0]]", "5")),
        ),
        sense_case(
            "corner_radius 1000 on 50 mm segments",
            scenario("", &polyline("[[0, 0], [50, 0], [50, 50]]", "1000")),
        ),
        sense_case(
            "length = 1e308",
            scenario("", &LINE.replace("100.0", "1e308")),
        ),
        sense_case(
            "length = 1e7 mm",
            scenario("", &LINE.replace("100.0", "1e7")),
        ),
        sense_case(
            "[robot] model = \"/dev/zero\"",
            scenario("[robot]\nmodel = \"/dev/zero\"", LINE),
        ),
        sense_case(
            "5 MB of workpieces",
            scenario("", &LINE.repeat(5_000_000 / LINE.len())),
        ),
        sense_case(
            "8000 parentheses in a frame string",
            scenario("", LINE).replace(
                "assumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]",
                &format!(
                    "assumed = \"{}trans(0,0,250){}\"",
                    "(".repeat(8000),
                    ")".repeat(8000)
                ),
            ),
        ),
        sense_case(
            "100 000 `[` in a scenario",
            format!(
                "seed = 1\nx = {}{}",
                "[".repeat(100_000),
                "]".repeat(100_000)
            ),
        ),
        sense_case(
            "workpiece at x = 5000 mm",
            scenario(
                "",
                &LINE.replace("600.0, 0.0, -600.0", "5000.0, 0.0, -600.0"),
            ),
        ),
        sense_case(
            "workpiece at the world origin",
            scenario("", &LINE.replace("600.0, 0.0, -600.0", "0.0, 0.0, 0.0")),
        ),
        sense_case(
            "two overlapping workpieces",
            scenario("", &format!("{LINE}{LINE}")),
        ),
        sense_case(
            "workspace min > max",
            scenario(
                "[safety]\nworkspace_min_mm = [1000.0, -1000.0, -700.0]\nworkspace_max_mm = [-1000.0, 1000.0, 1100.0]",
                LINE,
            ),
        ),
        sense_case(
            "sensor rate_hz = 1e9 (a stream nobody reads)",
            scenario("[sensor]\nrate_hz = 1e9", LINE),
        ),
        sense_case(
            "robot settle_s = 1e6 (a real-time run that never ends)",
            scenario("[robot]\nsettle_s = 1e6", LINE),
        ),
        sense_case(
            "max_speed_mm_s = 0",
            scenario("[safety]\nmax_speed_mm_s = 0.0", LINE),
        ),
        sense_case(
            "frame string trans(1e308*10, …)",
            scenario("", LINE).replace(
                "assumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]",
                "assumed = \"trans(1e308*10, 0, 250)\"",
            ),
        ),
        sense_case(
            "a string where a workpiece length goes",
            scenario("", &LINE.replace("length = 100.0", "length = \"long\"")),
        ),
        case(
            "teach --sensor-tool /dev/zero",
            &[],
            &["teach", "--scenario", "sine", "--sensor-tool", "/dev/zero"],
        ),
        case(
            "recover --journal /dev/zero",
            &[],
            &["recover", "--journal", "/dev/zero"],
        ),
        case(
            "import /dev/zero",
            &[],
            &[
                "import",
                "--format",
                "rapid",
                "/dev/zero",
                "-o",
                "t.tool.json",
            ],
        ),
        case(
            "calibrate-tcp --samples 1000000000",
            &[],
            &[
                "calibrate-tcp",
                "--scenario",
                "paper",
                "--samples",
                "1000000000",
            ],
        ),
        case("loc 'trans(1e999)'", &[], &["loc", "trans(1e999)"]),
        case(
            "loc with 7500 nested parentheses",
            &[],
            &[
                "loc",
                &format!("{}trans(600){}", "(".repeat(7500), ")".repeat(7500)),
            ],
        ),
    ];
    let mut control = sense_case("a good scenario (control)", scenario("", LINE));
    control.ok_code = Some(0);
    v.push(control);
    let mut closed = case(
        "error-table into a pipe already closed",
        &[],
        &["error-table"],
    );
    closed.stdout = Stdout::ClosedPipe;
    v.push(closed);
    let mut full = case(
        "loc … > /dev/full",
        &[],
        &["loc", "trans(600,0,-600,0,180,0)"],
    );
    full.stdout = Stdout::Full;
    v.push(full);
    // Replay verdicts: teach a short path, then replay it displaced.
    let teach_then = |offset: &str| -> Vec<String> {
        [
            "replay",
            "--scenario",
            "sine",
            "--sensor-tool",
            "true",
            "--path",
            "p.path.json",
            "--offset-mm",
            offset,
        ]
        .iter()
        .map(|s| (*s).to_owned())
        .collect()
    };
    for (name, offset, code) in [
        (
            "replay displaced 3 mm sideways (FAIL → exit 3)",
            "0,3,0",
            crate::cli::exit::REPLAY_FAIL,
        ),
        (
            // zs points into the surface: −30 is 30 mm above the part.
            "replay displaced 30 mm up (seam lost → exit 5)",
            "0,0,-30",
            crate::cli::exit::REPLAY_SEAM_LOST,
        ),
        (
            // 30 mm into the part: the laser nozzle would pass 1.4 mm over
            // the plate, inside the guard's 2 mm keep-out clearance.
            "replay displaced 30 mm into the part (refused before it moves → exit 1)",
            "0,0,30",
            crate::cli::exit::ERROR,
        ),
    ] {
        let mut c = case(name, &[], &[]);
        c.args = teach_then(offset);
        c.ok_code = Some(i32::from(code));
        v.push(c);
    }
    v.extend(super::round2::cases());
    v
}
