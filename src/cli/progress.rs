//! A headless run that takes long says so: every few seconds a line on
//! stderr with the time so far, the procedure's step and its latest
//! progress, and how long the cell has been silent, so a slow serial line
//! reports its state instead of going quiet.

use std::time::{Duration, Instant};

use crate::backend::ProcedureEvent;

/// How often a running procedure prints its state (headless, verbose).
pub const PROGRESS_EVERY: Duration = Duration::from_secs(5);

/// What a running procedure has said, and when to say it again.
#[derive(Debug)]
pub struct ProgressLine {
    every: Duration,
    started: Instant,
    last_line: Instant,
    last_event: Instant,
    step: Option<String>,
    latest: Option<String>,
    fraction: Option<f64>,
    events: usize,
}

impl ProgressLine {
    /// Start the clock at `now`; a line is due every `every`.
    #[must_use]
    pub fn new(now: Instant, every: Duration) -> Self {
        Self {
            every,
            started: now,
            last_line: now,
            last_event: now,
            step: None,
            latest: None,
            fraction: None,
            events: 0,
        }
    }

    /// The procedure said something at `now`.
    pub fn event(&mut self, now: Instant, e: &ProcedureEvent) {
        self.last_event = now;
        self.events += 1;
        match e {
            ProcedureEvent::Step { index, total, name } => {
                self.step = Some(format!("step {index}/{total} {name}"));
                self.latest = None;
                self.fraction = None;
                // The step's own line was just printed.
                self.last_line = now;
            }
            ProcedureEvent::Progress { fraction, message } => {
                self.fraction = Some(*fraction);
                self.latest = Some(message.clone());
            }
            ProcedureEvent::Log { message } => self.latest = Some(message.clone()),
            _ => {}
        }
    }

    /// The state line, if one is due at `now`.
    pub fn due(&mut self, now: Instant) -> Option<String> {
        if now.duration_since(self.last_line) < self.every {
            return None;
        }
        self.last_line = now;
        let mut parts = vec![format!(
            "… {:.0} s",
            now.duration_since(self.started).as_secs_f64()
        )];
        parts.extend(self.step.clone());
        if let Some(f) = self.fraction {
            parts.push(format!("{:.0} %", 100.0 * f));
        }
        parts.extend(self.latest.clone());
        let quiet = now.duration_since(self.last_event);
        if quiet >= self.every {
            parts.push(format!(
                "no word from the cell for {:.0} s (a slow or stalled line)",
                quiet.as_secs_f64()
            ));
        }
        Some(parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_run_reports_its_state_and_its_silence() {
        let t0 = Instant::now();
        let s = Duration::from_secs;
        let mut p = ProgressLine::new(t0, s(5));
        assert_eq!(p.due(t0 + s(1)), None);
        p.event(
            t0 + s(1),
            &ProcedureEvent::Step {
                index: 2,
                total: 4,
                name: "yA rotations".into(),
            },
        );
        p.event(
            t0 + s(3),
            &ProcedureEvent::Progress {
                fraction: 0.25,
                message: "yA +28°, move method".into(),
            },
        );
        assert_eq!(
            p.due(t0 + s(6)).as_deref(),
            Some("… 6 s, step 2/4 yA rotations, 25 %, yA +28°, move method")
        );
        assert_eq!(p.due(t0 + s(8)), None, "not again before 5 s");
        let quiet = p.due(t0 + s(12)).expect("due");
        assert!(
            quiet.ends_with("no word from the cell for 9 s (a slow or stalled line)"),
            "{quiet}"
        );
    }
}
