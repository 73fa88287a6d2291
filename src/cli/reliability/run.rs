//! Running one case and judging how it ended: the process under a deadline,
//! its stderr read meanwhile, the outcome from its exit and its files; and
//! the long slow-line probe.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;

use super::cases::{Case, Stdout};
use super::{CaseResult, Outcome};

pub(super) fn teach_short_path(exe: &Path, dir: &Path) -> anyhow::Result<()> {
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

pub(super) fn run_case(exe: &Path, dir: &Path, c: &Case) -> anyhow::Result<CaseResult> {
    for (name, text) in &c.files {
        std::fs::write(dir.join(name), text)
            .with_context(|| format!("cannot write a case file: {name}"))?;
    }
    for name in &c.fifos {
        let made = Command::new("mkfifo")
            .arg(dir.join(name))
            .status()
            .with_context(|| format!("cannot make the FIFO {name} (mkfifo)"))?;
        anyhow::ensure!(made.success(), "mkfifo failed for {name}");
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
pub(super) fn slow_line(exe: &Path, root: &Path) -> anyhow::Result<CaseResult> {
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
