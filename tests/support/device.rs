//! `seampilot sim-device` as a child process: a simulated controller on a
//! pty (its first line names the port, its second the beam analyzer's when
//! asked for), killed when dropped.
#![allow(dead_code)] // each test crate uses a part

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

/// A running `seampilot sim-device`.
pub struct SimDevice {
    child: Child,
    /// The controller's pty.
    pub port: String,
}

impl SimDevice {
    /// On `scenario`, for at most 120 s: longer than any test runs on a
    /// loaded machine (it is killed when dropped).
    pub fn start(scenario: &str) -> Self {
        Self::start_with(scenario, &["--max-s", "120"], false).0
    }

    /// With more `sim-device` options; with `analyzer`, also the analyzer's
    /// port (its second line: only for a scenario with an analyzer).
    pub fn start_with(scenario: &str, options: &[&str], analyzer: bool) -> (Self, Option<String>) {
        let mut child = Command::new(env!("CARGO_BIN_EXE_seampilot"))
            .args(["sim-device", "--scenario", scenario])
            .args(options)
            .stdout(Stdio::piped())
            .spawn()
            .expect("sim-device starts");
        let mut stdout = BufReader::new(child.stdout.take().expect("stdout"));
        let mut first = String::new();
        stdout.read_line(&mut first).expect("first line");
        let port = first
            .trim()
            .strip_prefix("device: ")
            .unwrap_or_else(|| panic!("first line: {first}"))
            .to_owned();
        let analyzer = analyzer.then(|| {
            let mut second = String::new();
            stdout.read_line(&mut second).expect("second line");
            second
                .trim()
                .strip_prefix("analyzer: ")
                .unwrap_or_else(|| panic!("second line: {second}"))
                .to_owned()
        });
        // The rest (the counters at the end) is not needed; keep reading so
        // the child never blocks on a full pipe.
        std::thread::spawn(move || {
            let mut sink = String::new();
            while stdout.read_line(&mut sink).is_ok_and(|n| n > 0) {
                sink.clear();
            }
        });
        (Self { child, port }, analyzer)
    }
}

impl Drop for SimDevice {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
