//! `seampilot reliability`: the hostile-input campaign of issue 17. Each case
//! runs this very binary as a careless or unlucky user would — broken
//! scenario files, `--out` at odd targets, a closed pipe, a full device,
//! runaway sizes, deep nesting, optionally a slow serial line — under a
//! deadline, and judges how it ended: `ok`, `clear error`, or one of the
//! outcomes that must never happen: `panic`, `abort`, `hang`, `data lost`,
//! `unclear error`. The table goes into `docs/reliability.md`.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;
use serde::Serialize;

/// Arguments of `seampilot reliability`.
#[derive(Debug, Args)]
pub struct ReliabilityArgs {
    /// Also the long probes: calibrate-tcp over a pty whose every line comes
    /// 100 ms late (about a minute), judged on finishing and on never being
    /// silent for more than 10 s.
    #[arg(long)]
    pub slow: bool,
    /// Print every case as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Run the cases against another seampilot binary (e.g. an older
    /// build, to compare); default: this one.
    #[arg(long, value_name = "PATH")]
    pub binary: Option<PathBuf>,
}

/// How a case ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Exit 0 (or the documented verdict code) and the files as they should be.
    Ok,
    /// A non-zero exit with one `seampilot:` message, nothing destroyed.
    ClearError,
    /// A non-zero exit whose message shows Rust internals or is missing.
    UnclearError,
    /// Exit 101.
    Panic,
    /// Killed by a signal (stack overflow, out of memory).
    Abort,
    /// Still running at the deadline (killed).
    Hang,
    /// A file that had to survive was changed or removed.
    DataLost,
    /// Exit 0 on input that must be refused (silently accepted nonsense).
    Accepted,
    /// Exit 0 where a failing verdict needs its own code.
    WrongExit,
}

impl Outcome {
    fn label(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::ClearError => "clear error",
            Self::UnclearError => "unclear error",
            Self::Panic => "panic",
            Self::Abort => "abort",
            Self::Hang => "hang",
            Self::DataLost => "data lost",
            Self::Accepted => "accepted nonsense",
            Self::WrongExit => "wrong exit code",
        }
    }
}

/// Where the case's standard output goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stdout {
    Piped,
    /// A pipe whose reading end is closed before the process starts.
    ClosedPipe,
    /// `/dev/full`: every write fails with "no space left".
    Full,
}

/// One case: files to write, the command line, what it must not destroy.
struct Case {
    name: &'static str,
    files: Vec<(&'static str, String)>,
    args: Vec<String>,
    keep: Vec<&'static str>,
    stdout: Stdout,
    /// The exit code that counts as `ok` (0, or a replay verdict's code);
    /// `None`: the input must be refused with a clear error.
    ok_code: Option<i32>,
    limit: Duration,
}

fn case(name: &'static str, files: &[(&'static str, String)], args: &[&str]) -> Case {
    Case {
        name,
        files: files.to_vec(),
        args: args.iter().map(|a| (*a).to_owned()).collect(),
        keep: files.iter().map(|f| f.0).collect(),
        stdout: Stdout::Piped,
        ok_code: None,
        limit: Duration::from_secs(30),
    }
}

/// One case's result.
#[derive(Clone, Debug, Serialize)]
pub struct CaseResult {
    /// What was probed.
    pub case: String,
    /// How it ended.
    pub outcome: Outcome,
    /// It ended as it must: refused clearly, or the expected exit code.
    pub pass: bool,
    /// The exit code, if it exited.
    pub code: Option<i32>,
    /// The wall time (s).
    pub seconds: f64,
    /// The first line of the message on stderr (shortened).
    pub message: String,
}

const TOOL: &str = r#"{
  "schema": "seampilot.tool",
  "version": 1,
  "name": "sensor calibrated",
  "kind": "sensor",
  "trans": [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]
}
"#;

const LINE: &str =
    "[[workpiece]]\nkind = \"line\"\nframe = [600.0, 0.0, -600.0, 0.0, 0.0, 0.0]\nlength = 100.0\n";

/// A small cell of the campaign's own.
fn scenario(extra: &str, workpieces: &str) -> String {
    format!(
        "seed = 1\n[sensor_tool]\nassumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]\ntrue = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]\n{extra}\n{workpieces}"
    )
}

fn sense_case(name: &'static str, text: String) -> Case {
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
fn cases() -> Vec<Case> {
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
            super::exit::REPLAY_FAIL,
        ),
        (
            "replay displaced 30 mm up (seam lost → exit 5)",
            "0,0,30",
            super::exit::REPLAY_SEAM_LOST,
        ),
    ] {
        let mut c = case(name, &[], &[]);
        c.args = teach_then(offset);
        c.ok_code = Some(i32::from(code));
        v.push(c);
    }
    v
}

/// Run `seampilot reliability`.
///
/// # Errors
/// A case ended in an outcome other than `ok` or `clear error`, or the
/// campaign could not run.
pub fn run(args: &ReliabilityArgs) -> anyhow::Result<()> {
    let exe = match &args.binary {
        Some(b) => b
            .canonicalize()
            .with_context(|| format!("no such binary: {}", b.display()))?,
        None => std::env::current_exe().context("cannot find this program's own binary")?,
    };
    let root = std::env::temp_dir().join(format!("seampilot-reliability-{}", std::process::id()));
    std::fs::create_dir_all(&root)
        .with_context(|| format!("cannot make the campaign's folder: {}", root.display()))?;
    let mut results = Vec::new();
    for (i, c) in cases().iter().enumerate() {
        let dir = root.join(i.to_string());
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot make a case folder: {}", dir.display()))?;
        if c.args.first().is_some_and(|a| a == "replay") {
            teach_short_path(&exe, &dir)?;
        }
        results.push(run_case(&exe, &dir, c)?);
    }
    if args.slow {
        results.push(slow_line(&exe, &root)?);
    }
    let _ = std::fs::remove_dir_all(&root);
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&results)?)?;
    } else {
        outln!("| case | outcome | as it must | exit | s | message |")?;
        outln!("|---|---|---|---|---|---|")?;
        for r in &results {
            outln!(
                "| {} | {} | {} | {} | {:.2} | {} |",
                r.case,
                r.outcome.label(),
                if r.pass { "yes" } else { "**no**" },
                r.code.map_or_else(|| "—".to_owned(), |c| c.to_string()),
                r.seconds,
                r.message.replace('|', "\\|")
            )?;
        }
    }
    let bad: Vec<&CaseResult> = results.iter().filter(|r| !r.pass).collect();
    anyhow::ensure!(
        bad.is_empty(),
        "{} of {} cases ended badly: {}",
        bad.len(),
        results.len(),
        bad.iter()
            .map(|r| format!("{} ({})", r.case, r.outcome.label()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

fn teach_short_path(exe: &Path, dir: &Path) -> anyhow::Result<()> {
    let out = Command::new(exe)
        .args([
            "teach",
            "--scenario",
            "sine",
            "--sensor-tool",
            "true",
            "--max-length-mm",
            "8",
            "--out",
            "p.path.json",
        ])
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .context("cannot run the teach before the replay cases")?;
    anyhow::ensure!(
        out.status.success(),
        "the teach before the replay cases failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(())
}

fn run_case(exe: &Path, dir: &Path, c: &Case) -> anyhow::Result<CaseResult> {
    for (name, text) in &c.files {
        std::fs::write(dir.join(name), text)
            .with_context(|| format!("cannot write a case file: {name}"))?;
    }
    let stdout = match c.stdout {
        Stdout::Piped => Stdio::null(),
        Stdout::ClosedPipe => {
            let (reader, writer) = std::io::pipe().context("cannot make a pipe")?;
            drop(reader);
            Stdio::from(writer)
        }
        Stdout::Full => Stdio::from(
            std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .context("cannot open /dev/full")?,
        ),
    };
    let t0 = Instant::now();
    let child = Command::new(exe)
        .args(&c.args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("cannot run {}", exe.display()))?;
    let (status, stderr) = wait_with_deadline(child, c.limit)?;
    let seconds = t0.elapsed().as_secs_f64();
    let lost = c.files.iter().any(|(name, text)| {
        c.keep.contains(name) && std::fs::read_to_string(dir.join(name)).ok().as_ref() != Some(text)
    });
    let code = status.and_then(|s| s.code());
    let outcome = judge(status.is_none(), code, c.ok_code, &stderr, lost);
    Ok(CaseResult {
        case: c.name.to_owned(),
        outcome,
        pass: passes(outcome, c.ok_code),
        code,
        seconds,
        message: first_message(&stderr),
    })
}

/// Whether `outcome` is what a case expecting `ok_code` must end in.
fn passes(outcome: Outcome, ok_code: Option<i32>) -> bool {
    match ok_code {
        None => outcome == Outcome::ClearError,
        Some(_) => outcome == Outcome::Ok,
    }
}

/// The outcome from how the process ended.
fn judge(hung: bool, code: Option<i32>, ok_code: Option<i32>, stderr: &str, lost: bool) -> Outcome {
    if hung {
        return Outcome::Hang;
    }
    if lost {
        return Outcome::DataLost;
    }
    match code {
        None => Outcome::Abort,
        Some(101) => Outcome::Panic,
        Some(c) if Some(c) == ok_code => Outcome::Ok,
        Some(0) if ok_code.is_none() => Outcome::Accepted,
        Some(0) => Outcome::WrongExit,
        Some(_) => {
            let clear = stderr.contains("seampilot: ")
                && ["panicked", "$__serde", "None", "Some(", "overflowed"]
                    .iter()
                    .all(|bad| !stderr.contains(bad));
            if clear {
                Outcome::ClearError
            } else {
                Outcome::UnclearError
            }
        }
    }
}

/// Wait for `child` until `limit`, reading its stderr meanwhile; kill it at
/// the deadline (`None` status: it hung).
fn wait_with_deadline(
    mut child: Child,
    limit: Duration,
) -> anyhow::Result<(Option<std::process::ExitStatus>, String)> {
    let mut err = child.stderr.take().context("no stderr")?;
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut err, &mut s);
        s
    });
    let end = Instant::now() + limit;
    let status = loop {
        if let Some(s) = child.try_wait()? {
            break Some(s);
        }
        if Instant::now() >= end {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let stderr = reader.join().unwrap_or_default();
    Ok((status, stderr))
}

/// The error's line on stderr, shortened for a table.
fn first_message(stderr: &str) -> String {
    // The calculator's message is the expression, a caret, then `error: …`.
    let line = stderr
        .lines()
        .rev()
        .find(|l| l.starts_with("error: ") || l.starts_with("seampilot: "))
        .unwrap_or("");
    let mut s: String = line.chars().take(140).collect();
    if s.len() < line.len() {
        s.push('…');
    }
    s
}

/// The long probe: calibrate-tcp over a pty whose every line comes 100 ms
/// late. It must finish, and never be silent on stderr for more than 10 s.
fn slow_line(exe: &Path, root: &Path) -> anyhow::Result<CaseResult> {
    let name = "calibrate-tcp over a line 100 ms late (never silent > 10 s)";
    let mut device = Command::new(exe)
        .args([
            "sim-device",
            "--scenario",
            "paper",
            "--fault",
            "delay-ms=100",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .context("cannot start sim-device")?;
    let mut first = String::new();
    // Kept open to the end: sim-device goes on printing (its analyzer's port).
    let mut device_out = BufReader::new(device.stdout.take().context("no stdout")?);
    device_out
        .read_line(&mut first)
        .context("sim-device printed nothing")?;
    let port = first
        .trim()
        .strip_prefix("device: ")
        .map(PathBuf::from)
        .context("sim-device did not name its device")?;
    let t0 = Instant::now();
    let mut child = Command::new(exe)
        .args(["calibrate-tcp", "--scenario", "paper", "--port"])
        .arg(&port)
        .current_dir(root)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .context("cannot start calibrate-tcp")?;
    let err = child.stderr.take().context("no stderr")?;
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            let _ = tx.send((Instant::now(), line));
        }
    });
    let limit = Duration::from_mins(10);
    let mut last_line = t0;
    let mut longest_quiet = Duration::ZERO;
    let mut lines = Vec::new();
    let status = loop {
        while let Ok((t, l)) = rx.try_recv() {
            longest_quiet = longest_quiet.max(t.duration_since(last_line));
            last_line = t;
            lines.push(l);
        }
        if let Some(s) = child.try_wait()? {
            break Some(s);
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let _ = device.kill();
    let _ = device.wait();
    drop(device_out);
    let stderr = lines.join("\n");
    let code = status.and_then(|s| s.code());
    let mut outcome = judge(status.is_none(), code, Some(0), &stderr, false);
    if outcome == Outcome::Ok && longest_quiet > Duration::from_secs(10) {
        outcome = Outcome::Hang;
    }
    Ok(CaseResult {
        case: name.to_owned(),
        outcome,
        pass: passes(outcome, Some(0)),
        code,
        seconds: t0.elapsed().as_secs_f64(),
        message: format!(
            "{} stderr lines, longest silence {:.1} s{}",
            lines.len(),
            longest_quiet.as_secs_f64(),
            if first_message(&stderr).is_empty() {
                String::new()
            } else {
                format!("; {}", first_message(&stderr))
            }
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcomes_are_judged_from_how_the_process_ended() {
        let refuse = None;
        assert_eq!(judge(true, None, refuse, "", false), Outcome::Hang);
        assert_eq!(judge(false, None, refuse, "", false), Outcome::Abort);
        assert_eq!(judge(false, Some(101), refuse, "", false), Outcome::Panic);
        assert_eq!(judge(false, Some(0), Some(0), "", true), Outcome::DataLost);
        assert_eq!(judge(false, Some(0), refuse, "", false), Outcome::Accepted);
        assert_eq!(
            judge(false, Some(0), Some(3), "", false),
            Outcome::WrongExit
        );
        let fail = "seampilot: replay: fail";
        assert_eq!(judge(false, Some(3), Some(3), fail, false), Outcome::Ok);
        let e = judge(
            false,
            Some(1),
            refuse,
            "seampilot: invalid scenario: x",
            false,
        );
        assert_eq!(e, Outcome::ClearError);
        assert!(passes(e, refuse));
        assert!(!passes(e, Some(0)), "a clear error where a result was due");
        let serde = "seampilot: key `a.$__serde_spanned_private_value`";
        assert_eq!(
            judge(false, Some(1), refuse, serde, false),
            Outcome::UnclearError
        );
    }
}
