//! The look-ahead on the move — how far past the last stored location the
//! path is queued, and the speed a look-ahead allows — and how far behind
//! the arm the stored locations are, measured while teaching: the
//! look-ahead must cover it, or the arm reaches the end of its queue and
//! stops.
//!
//! [`super::moving::PIPELINE_S`] is the delay measured in process (the
//! sensor's latency, the 16 ms position reports, the loop). Over a
//! controller line the position reports come later — behind the sensor
//! stream in the controller's output — and each waypoint takes a round trip
//! to reach the arm: over the shipped V+ program the last stored location
//! was 4–5 mm behind the reported TCP at 50 mm/s, the queue 2 mm ahead of
//! it, and a teach of the sine plate stopped 30 times for want of a
//! waypoint. [`LineLag`] measures the delay as the teach goes and the
//! look-ahead ([`lookahead_mm`]) takes it; where the seam
//! does not allow the longer look-ahead, the speed drops instead.

use super::moving::{BIN_MM, LOOKAHEAD_MARGIN_MM, MAX_DEVIATION_MM, MIN_SPEED_MM_S, PIPELINE_S};

/// How far ahead of the last stored location the path is queued at `v`
/// (mm): a margin, the bin and the distance covered while a reading travels
/// to the stored locations and a waypoint to the arm (`pipeline_s`:
/// [`PIPELINE_S`] in process, [`LineLag`] as measured) — how far the TCP is
/// ahead of the last stored location — and the braking distance at the cell's
/// acceleration, so the controller never brakes for the end of its queue.
/// Every millimetre more is extrapolated for nothing: a quadratic's miss
/// grows with its cube.
#[must_use]
pub fn lookahead_mm(v_mm_s: f64, accel_mm_s2: f64, pipeline_s: f64) -> f64 {
    LOOKAHEAD_MARGIN_MM + BIN_MM + pipeline_s * v_mm_s + v_mm_s * v_mm_s / (2.0 * accel_mm_s2)
}

/// The highest speed, at most `v_max` and at least [`MIN_SPEED_MM_S`] (or
/// `v_max` if lower), whose [`lookahead_mm`] is at most `l_mm`.
#[must_use]
pub fn speed_for_lookahead(v_max: f64, l_mm: f64, accel_mm_s2: f64, pipeline_s: f64) -> f64 {
    let floor = MIN_SPEED_MM_S.min(v_max);
    // v²/2a + pipeline·v + (margin + bin − L) = 0, the positive root.
    let c = LOOKAHEAD_MARGIN_MM + BIN_MM - l_mm;
    let b = pipeline_s;
    let a = 0.5 / accel_mm_s2;
    let disc = b * b - 4.0 * a * c;
    let v = if disc > 0.0 {
        (-b + disc.sqrt()) / (2.0 * a)
    } else {
        0.0
    };
    if v.is_nan() {
        floor
    } else {
        v.clamp(floor, v_max.max(floor))
    }
}

/// The speed at which the look-ahead keeps the queued path within
/// [`MAX_DEVIATION_MM`] of a seam of curvature `kappa` (a quadratic
/// extrapolation misses by about κ·L²/2 — less, since the fit follows the
/// curvature, so this is the safe side), at most `v_max`.
#[must_use]
pub fn speed_for_curvature(v_max: f64, kappa_per_mm: f64, accel_mm_s2: f64) -> f64 {
    speed_for_lookahead(
        v_max,
        curvature_lookahead_mm(kappa_per_mm),
        accel_mm_s2,
        PIPELINE_S,
    )
}

/// The longest look-ahead over which a straight line strays
/// [`MAX_DEVIATION_MM`] from a seam of curvature κ: κ·L²/2 (mm).
pub(super) fn curvature_lookahead_mm(kappa_per_mm: f64) -> f64 {
    if kappa_per_mm > 0.0 {
        (2.0 * MAX_DEVIATION_MM / kappa_per_mm).sqrt()
    } else {
        f64::INFINITY
    }
}

/// The measured delay relaxes back towards [`PIPELINE_S`] over about this
/// many readings (2 s of a 200 Hz stream): one slow reply must not slow the
/// whole seam, a slow line keeps it.
const RELAX_READINGS: f64 = 400.0;

/// The most the delay is taken to be (s): a line slower than this is not
/// one to teach on the move over (the look-ahead at 50 mm/s would be 27 mm).
pub const MAX_PIPELINE_S: f64 = 0.5;

/// The delay from the arm to the stored locations and back to the arm's
/// queue, as measured on the move (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineLag {
    pipeline_s: f64,
}

impl Default for LineLag {
    fn default() -> Self {
        Self {
            pipeline_s: PIPELINE_S,
        }
    }
}

impl LineLag {
    /// The delay the look-ahead should cover now (s), at least
    /// [`PIPELINE_S`].
    #[must_use]
    pub fn pipeline_s(&self) -> f64 {
        self.pipeline_s
    }

    /// One reading on the move: the latest reported TCP was `lag_mm` from
    /// the last stored location at the commanded `speed_mm_s`, and the
    /// line's round trip is `line_delay_s`. The part of the lag inside the
    /// bin and the look-ahead's margin is what [`PIPELINE_S`] already
    /// allows for in process (its worst case lies there); the rest, in time
    /// at the speed, plus the round trip, is the delay. It is held at its
    /// peak and relaxes over [`RELAX_READINGS`].
    ///
    /// In process (no line, `line_delay_s` 0) [`PIPELINE_S`] is what was
    /// measured, and it stays: at the slowest speeds a millimetre of lag is
    /// a long time, and the longer look-ahead it would give changed where
    /// a helix near the wrist's limit was taught to.
    pub fn observe(&mut self, lag_mm: f64, speed_mm_s: f64, line_delay_s: f64) {
        let relaxed = PIPELINE_S + (self.pipeline_s - PIPELINE_S) * (1.0 - 1.0 / RELAX_READINGS);
        let over_a_line = line_delay_s > 0.0;
        let seen = if over_a_line && speed_mm_s >= MIN_SPEED_MM_S && lag_mm.is_finite() {
            (lag_mm - BIN_MM - LOOKAHEAD_MARGIN_MM).max(0.0) / speed_mm_s + line_delay_s.max(0.0)
        } else {
            0.0
        };
        self.pipeline_s = relaxed.max(seen).clamp(PIPELINE_S, MAX_PIPELINE_S);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn the_speed_drops_where_the_curvature_asks_and_never_below_the_floor() {
        let a = 1000.0;
        assert!((speed_for_curvature(50.0, 0.0, a) - 50.0).abs() < 1e-12);
        let v = speed_for_curvature(50.0, 1.0 / 5.0, a);
        let l = lookahead_mm(v, a, PIPELINE_S);
        assert!(
            v < 50.0 && l * l / 10.0 <= MAX_DEVIATION_MM + 1e-9,
            "{v} mm/s, L = {l} mm"
        );
        assert!((speed_for_curvature(50.0, 10.0, a) - MIN_SPEED_MM_S).abs() < 1e-12);
        // The look-ahead covers the braking distance.
        assert!(lookahead_mm(100.0, a, PIPELINE_S) > 100.0 * 100.0 / (2.0 * a));
    }

    #[test]
    fn the_speed_for_a_lookahead_inverts_the_lookahead() {
        let a = 1000.0;
        for v in [5.0, 20.0, 50.0, 100.0, 200.0] {
            let back = speed_for_lookahead(250.0, lookahead_mm(v, a, PIPELINE_S), a, PIPELINE_S);
            assert!((back - v).abs() < 1e-9, "{v} → {back}");
        }
        assert!((speed_for_lookahead(50.0, 1e3, a, PIPELINE_S) - 50.0).abs() < 1e-12);
        assert!((speed_for_lookahead(50.0, 0.0, a, PIPELINE_S) - MIN_SPEED_MM_S).abs() < 1e-12);
        assert!((speed_for_lookahead(3.0, 0.0, a, PIPELINE_S) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn in_process_lags_leave_the_delay_at_its_floor() {
        let mut l = LineLag::default();
        // The worst in-process lag measured: 2.6 mm at 50 mm/s; and 2 mm
        // at the slowest speed. No line.
        for _ in 0..1000 {
            l.observe(2.6, 50.0, 0.0);
            l.observe(2.0, MIN_SPEED_MM_S, 0.0);
        }
        assert!((l.pipeline_s() - PIPELINE_S).abs() < 1e-12);
        // Over a line, the slow speed's lag counts.
        l.observe(2.0, MIN_SPEED_MM_S, 1e-3);
        assert!(l.pipeline_s() > PIPELINE_S);
    }

    #[test]
    fn a_slow_line_lengthens_the_look_ahead_past_what_the_arm_is_behind() {
        let mut l = LineLag::default();
        // Over the V+ program: 4.5 mm behind at 50 mm/s, 28 ms replies.
        l.observe(4.5, 50.0, 0.028);
        let expected = (4.5 - BIN_MM - LOOKAHEAD_MARGIN_MM) / 50.0 + 0.028;
        assert!((l.pipeline_s() - expected).abs() < 1e-12);
        // The queue then reaches past the arm by the braking distance and
        // the round trip's travel, worked out by hand.
        let ahead = lookahead_mm(50.0, 1000.0, l.pipeline_s());
        let arm_ahead_of_stored = 4.5 + 50.0 * 0.028;
        assert!(ahead - arm_ahead_of_stored >= 50.0 * 50.0 / 2000.0 - 1e-9);
    }

    #[test]
    fn the_delay_holds_its_peak_then_relaxes_and_stays_bounded() {
        let mut l = LineLag::default();
        l.observe(20.0, 50.0, 0.1);
        let peak = l.pipeline_s();
        l.observe(0.0, 50.0, 0.01);
        assert!(l.pipeline_s() < peak && l.pipeline_s() > 0.99 * peak);
        for _ in 0..4000 {
            l.observe(0.0, 50.0, 0.001);
        }
        assert!(l.pipeline_s() - PIPELINE_S < 1e-3 * peak + 0.001);
        l.observe(1e6, 50.0, 10.0);
        assert!((l.pipeline_s() - MAX_PIPELINE_S).abs() < 1e-12);
        // At rest the lag says nothing about the delay.
        let before = l.pipeline_s();
        l.observe(50.0, 0.0, 0.01);
        assert!(l.pipeline_s() <= before);
    }
}
