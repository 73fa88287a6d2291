//! The controller line's counters: what happened on it so far.

use std::sync::atomic::{AtomicU64, Ordering};

use serde::{Deserialize, Serialize};

/// What happened on the line so far.
#[derive(Debug, Default)]
pub struct LinkStats {
    pub(super) lines_in: AtomicU64,
    pub(super) lines_out: AtomicU64,
    pub(super) bad_lines: AtomicU64,
    pub(super) malformed: AtomicU64,
    pub(super) overlong: AtomicU64,
    pub(super) stale_replies: AtomicU64,
    pub(super) timeouts: AtomicU64,
    pub(super) retries: AtomicU64,
    pub(super) samples: AtomicU64,
    pub(super) sample_gaps: AtomicU64,
    pub(super) samples_overflowed: AtomicU64,
    pub(super) samples_flushed: AtomicU64,
    pub(super) positions: AtomicU64,
    pub(super) positions_overflowed: AtomicU64,
    pub(super) positions_flushed: AtomicU64,
    pub(super) heartbeats_missed: AtomicU64,
    pub(super) stops_sent: AtomicU64,
    pub(super) unclaimed_motion_ends: AtomicU64,
    pub(super) path_restarts: AtomicU64,
    pub(super) disconnects: AtomicU64,
    pub(super) reconnects: AtomicU64,
    pub(super) reconnect_attempts: AtomicU64,
}

/// A snapshot of [`LinkStats`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LinkCounters {
    /// Lines received.
    pub lines_in: u64,
    /// Lines sent.
    pub lines_out: u64,
    /// Lines with a bad CRC, bad bytes or no checksum (discarded).
    pub bad_lines: u64,
    /// Lines with a good CRC that did not parse (discarded).
    pub malformed: u64,
    /// Over-long lines (discarded).
    pub overlong: u64,
    /// Replies with no request waiting (late, or a sequence mismatch).
    pub stale_replies: u64,
    /// Requests that got no reply in time.
    pub timeouts: u64,
    /// Idempotent requests sent again.
    pub retries: u64,
    /// Sensor samples received.
    pub samples: u64,
    /// Samples missing between stamps (lost on the line).
    pub sample_gaps: u64,
    /// Samples dropped because nobody read them (the buffer was full).
    pub samples_overflowed: u64,
    /// Samples discarded at a motion's end (taken before standstill).
    pub samples_flushed: u64,
    /// Position reports received (continuous motion).
    pub positions: u64,
    /// Position reports dropped because nobody took them (the buffer was full).
    pub positions_overflowed: u64,
    /// Position reports of an earlier motion discarded when a path started.
    pub positions_flushed: u64,
    /// Heartbeats without a reply.
    pub heartbeats_missed: u64,
    /// STOP lines sent.
    pub stops_sent: u64,
    /// Motion ends nobody waited for.
    pub unclaimed_motion_ends: u64,
    /// A path's `D` that was a pause: waypoints that came while it ended
    /// started it again under the same id.
    #[serde(default)]
    pub path_restarts: u64,
    /// Times the line failed.
    pub disconnects: u64,
    /// Times it was opened again.
    pub reconnects: u64,
    /// Attempts to open it again.
    pub reconnect_attempts: u64,
}

impl LinkStats {
    /// One more of `counter`.
    pub(super) fn bump(counter: &AtomicU64) {
        counter.fetch_add(1, Ordering::Relaxed);
    }

    /// One more request without a reply.
    pub(in crate::serial) fn count_timeout(&self) {
        Self::bump(&self.timeouts);
    }

    /// One more request sent again.
    pub(in crate::serial) fn count_retry(&self) {
        Self::bump(&self.retries);
    }

    /// One more path that went on after its `D`.
    pub(in crate::serial) fn count_path_restart(&self) {
        Self::bump(&self.path_restarts);
    }

    /// The counters now.
    #[must_use]
    pub fn snapshot(&self) -> LinkCounters {
        let g = |c: &AtomicU64| c.load(Ordering::Relaxed);
        LinkCounters {
            lines_in: g(&self.lines_in),
            lines_out: g(&self.lines_out),
            bad_lines: g(&self.bad_lines),
            malformed: g(&self.malformed),
            overlong: g(&self.overlong),
            stale_replies: g(&self.stale_replies),
            timeouts: g(&self.timeouts),
            retries: g(&self.retries),
            samples: g(&self.samples),
            sample_gaps: g(&self.sample_gaps),
            samples_overflowed: g(&self.samples_overflowed),
            samples_flushed: g(&self.samples_flushed),
            positions: g(&self.positions),
            positions_overflowed: g(&self.positions_overflowed),
            positions_flushed: g(&self.positions_flushed),
            heartbeats_missed: g(&self.heartbeats_missed),
            stops_sent: g(&self.stops_sent),
            unclaimed_motion_ends: g(&self.unclaimed_motion_ends),
            path_restarts: g(&self.path_restarts),
            disconnects: g(&self.disconnects),
            reconnects: g(&self.reconnects),
            reconnect_attempts: g(&self.reconnect_attempts),
        }
    }
}
