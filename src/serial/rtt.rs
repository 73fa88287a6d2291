//! The reply timeout of a serial line, adapted to the reply time the line
//! actually has. A cell PC also runs other programs: under load the
//! controller's replies take longer to reach us than on an idle PC, and a
//! fixed timeout then fails every request. As TCP does (RFC 6298, Jacobson
//! and Karels), we keep a smoothed reply time and its variation, wait
//! `smoothed + 4 × variation` (at least half the configured timeout more
//! than the smoothed time), double the wait after each timeout, and keep
//! it all within safe bounds: never below the configured timeout (an idle
//! line answers within it) and never above a ceiling (a dead line is still
//! noticed within seconds).

/// A smoothed reply time and the timeout it implies.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplyTimer {
    /// The smoothed reply time (s), once a reply was seen.
    smoothed_s: Option<f64>,
    /// The smoothed mean deviation of the reply time (s).
    variation_s: f64,
    /// Timeouts in a row since the last reply (each doubles the wait).
    backoff: u32,
    /// The shortest timeout (s): the configured one.
    min_s: f64,
    /// The longest timeout (s).
    max_s: f64,
}

impl ReplyTimer {
    /// A timer that waits `min_s` until it has seen replies, and never more
    /// than `max_s` (raised to `min_s` if lower).
    #[must_use]
    pub fn new(min_s: f64, max_s: f64) -> Self {
        let min_s = if min_s.is_finite() && min_s > 0.0 {
            min_s
        } else {
            0.3
        };
        Self {
            smoothed_s: None,
            variation_s: 0.0,
            backoff: 0,
            min_s,
            max_s: if max_s.is_finite() {
                max_s.max(min_s)
            } else {
                min_s
            },
        }
    }

    /// A reply came `reply_s` after its request (RFC 6298 §2).
    pub fn reply(&mut self, reply_s: f64) {
        if !(reply_s.is_finite() && reply_s >= 0.0) {
            return;
        }
        match self.smoothed_s {
            None => {
                self.smoothed_s = Some(reply_s);
                self.variation_s = reply_s / 2.0;
            }
            Some(s) => {
                self.variation_s = 0.75 * self.variation_s + 0.25 * (s - reply_s).abs();
                self.smoothed_s = Some(0.875 * s + 0.125 * reply_s);
            }
        }
        self.backoff = 0;
    }

    /// A request got no reply in time: wait twice as long next time.
    pub fn timed_out(&mut self) {
        self.backoff = (self.backoff + 1).min(16);
    }

    /// How long to wait for the next reply (s).
    #[must_use]
    pub fn timeout_s(&self) -> f64 {
        // The margin is at least half the configured timeout: a line whose
        // replies come steadily late (variation → 0) still gets slack.
        let base = self.smoothed_s.map_or(self.min_s, |s| {
            s + (4.0 * self.variation_s).max(0.5 * self.min_s)
        });
        (base.max(self.min_s) * f64::from(1_u32 << self.backoff)).min(self.max_s)
    }

    /// The smoothed reply time (s), once a reply was seen.
    #[must_use]
    pub fn smoothed_s(&self) -> Option<f64> {
        self.smoothed_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_idle_line_keeps_the_configured_timeout() {
        let mut t = ReplyTimer::new(0.3, 3.0);
        assert!((t.timeout_s() - 0.3).abs() < 1e-12);
        for _ in 0..50 {
            t.reply(0.004);
        }
        assert!((t.timeout_s() - 0.3).abs() < 1e-12, "{}", t.timeout_s());
    }

    #[test]
    fn a_slow_line_gets_a_longer_wait_within_the_ceiling() {
        let mut t = ReplyTimer::new(0.3, 3.0);
        // A loaded PC: replies after 0.4 … 0.6 s.
        for i in 0..40 {
            t.reply(0.4 + 0.2 * f64::from(i % 2));
        }
        let w = t.timeout_s();
        assert!(w > 0.6 && w < 1.2, "{w}");
        t.timed_out();
        assert!((t.timeout_s() - 2.0 * w).abs() < 1e-9);
        for _ in 0..10 {
            t.timed_out();
        }
        assert!((t.timeout_s() - 3.0).abs() < 1e-12, "capped");
        t.reply(0.5);
        assert!(t.timeout_s() < 1.2, "a reply ends the backoff");
    }

    #[test]
    fn nonsense_is_ignored() {
        let mut t = ReplyTimer::new(f64::NAN, f64::INFINITY);
        t.reply(f64::NAN);
        t.reply(-1.0);
        assert!((t.timeout_s() - 0.3).abs() < 1e-12);
        assert_eq!(t.smoothed_s(), None);
    }
}
