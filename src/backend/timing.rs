//! Readings tied to where the robot was (issue 14). On the move the
//! controller reports its TCP at its trajectory rate, stamped on its clock
//! ([`StampedPose`]); the sensor stamps every reading on its own clock. A
//! reading becomes a seam point in the world with the TCP *interpolated at
//! the reading's controller time* ([`PoseTrack::pose_at`], the clocks
//! related by the calibrated [`SensorClock`]).
//!
//! The clocks' offset is measured by crossing a straight seam back and
//! forth ([`fit_timing`]): the seam's world position across the crossing,
//! computed with an assumed offset, moves with the robot's velocity times
//! the offset's error — one way going out, the other coming back — so a
//! linear least-squares fit over crossings at two or more speeds gives the
//! offset and, with the crossings spread over the run, the drift.

use nalgebra::{DMatrix, DVector, Vector3};

use crate::geometry::Location;
use crate::model::timing::{SensorClock, StampedPose};

/// The controller's position reports of one continuous motion, in time order.
#[derive(Clone, Debug, Default)]
pub struct PoseTrack {
    samples: Vec<StampedPose>,
}

/// Why a pose cannot be had at a time.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrackError {
    /// The time lies before the first report or after the last: the pose
    /// would be extrapolated, which on the move is a guess.
    #[error("t = {t_s:.4} s is outside the reported positions ({from_s:.4}…{to_s:.4} s)")]
    Outside {
        /// The time asked for (controller clock).
        t_s: f64,
        /// The first report's time.
        from_s: f64,
        /// The last report's time.
        to_s: f64,
    },
    /// Fewer than two reports.
    #[error("fewer than two position reports")]
    TooFew,
}

impl PoseTrack {
    /// An empty track.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Add a report; reports out of order or repeated are dropped (the line
    /// may repeat the last one), and so are reports with numbers that are not finite.
    pub fn push(&mut self, p: StampedPose) {
        let finite = p.t_s.is_finite() && p.tcp.to_array().iter().all(|v| v.is_finite());
        if finite && self.samples.last().is_none_or(|last| p.t_s > last.t_s) {
            self.samples.push(p);
        }
    }

    /// The reports kept.
    #[must_use]
    pub fn samples(&self) -> &[StampedPose] {
        &self.samples
    }

    /// The TCP at controller time `t_s`: position by cubic Hermite
    /// interpolation (the tangents from the neighbouring reports, so a
    /// motion that accelerates between two 16 ms reports is followed to a
    /// few µm, where a straight line between them would be off by a·Δt²/8),
    /// orientation by slerp.
    ///
    /// # Errors
    /// `t_s` outside the reports, or fewer than two.
    pub fn pose_at(&self, t_s: f64) -> Result<Location, TrackError> {
        let s = &self.samples;
        if s.len() < 2 {
            return Err(TrackError::TooFew);
        }
        let (from_s, to_s) = (s[0].t_s, s[s.len() - 1].t_s);
        if !(from_s..=to_s).contains(&t_s) {
            return Err(TrackError::Outside { t_s, from_s, to_s });
        }
        let i = s.partition_point(|p| p.t_s <= t_s).clamp(1, s.len() - 1);
        let (a, b) = (&s[i - 1], &s[i]);
        let h = b.t_s - a.t_s;
        let u = (t_s - a.t_s) / h;
        let velocity = |k: usize| -> Vector3<f64> {
            let lo = k.saturating_sub(1);
            let hi = (k + 1).min(s.len() - 1);
            (s[hi].tcp.position() - s[lo].tcp.position()) / (s[hi].t_s - s[lo].t_s)
        };
        let (m0, m1) = (velocity(i - 1) * h, velocity(i) * h);
        let (u2, u3) = (u * u, u * u * u);
        let p = a.tcp.position() * (2.0 * u3 - 3.0 * u2 + 1.0)
            + m0 * (u3 - 2.0 * u2 + u)
            + b.tcp.position() * (-2.0 * u3 + 3.0 * u2)
            + m1 * (u3 - u2);
        let qa = a.tcp.quaternion();
        let qb = b.tcp.quaternion();
        let r = qa.slerp(&qb, u).to_rotation_matrix().into_inner();
        Ok(Location::from_parts(p, r))
    }

    /// The TCP's velocity at `t_s` (mm/s), from the reports around it.
    ///
    /// # Errors
    /// As [`PoseTrack::pose_at`].
    pub fn velocity_at(&self, t_s: f64) -> Result<Vector3<f64>, TrackError> {
        let dt = 1e-3;
        let s = &self.samples;
        if s.len() < 2 {
            return Err(TrackError::TooFew);
        }
        let lo = (t_s - dt).max(s[0].t_s);
        let hi = (t_s + dt).min(s[s.len() - 1].t_s);
        let (a, b) = (self.pose_at(lo)?, self.pose_at(hi)?);
        Ok((b.position() - a.position()) / (hi - lo))
    }
}

/// One reading taken crossing the timing seam, paired with the pose at the
/// controller time an *assumed* clock gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossingSample {
    /// Controller time of the pairing (s).
    pub t_s: f64,
    /// The robot's velocity then, along the direction measured (mm/s).
    pub v_mm_s: f64,
    /// The seam's world position along that direction, from the paired pose
    /// and the reading (mm).
    pub across_mm: f64,
}

/// The sensor's clock measured: the correction to add to the assumed clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimingFit {
    /// The clock measured (the assumed one corrected).
    pub clock: SensorClock,
    /// 1σ of the offset (ms).
    pub sigma_ms: f64,
    /// 1σ of the drift (ppm).
    pub drift_sigma_ppm: f64,
    /// RMS of the fit's residuals (µm): the seam's scatter once the timing is right.
    pub rms_um: f64,
    /// Readings used.
    pub samples: usize,
}

/// Why the timing cannot be fitted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TimingFitError {
    /// Too few readings, or no motion both ways.
    #[error("the timing fit needs readings crossing the seam both ways: {0}")]
    Degenerate(String),
}

/// Fit the seam's position and the clocks' error from readings crossing it
/// both ways (see the module's words). The model per reading i:
/// `across_i = y0 + v_i·(Δ + δ·t_i)`, with Δ the offset's error (s) and δ the
/// drift's (fraction); the pairing used the assumed clock, so the measured
/// clock is the assumed one with Δ and δ added.
///
/// # Errors
/// Fewer than 10 readings, or velocities that do not separate Δ from y0
/// (all one way).
pub fn fit_timing(
    assumed: SensorClock,
    samples: &[CrossingSample],
    with_drift: bool,
) -> Result<TimingFit, TimingFitError> {
    let n = samples.len();
    if n < 10 {
        return Err(TimingFitError::Degenerate(format!("{n} readings")));
    }
    let out = samples.iter().filter(|s| s.v_mm_s > 1.0).count();
    let back = samples.iter().filter(|s| s.v_mm_s < -1.0).count();
    if out < 3 || back < 3 {
        return Err(TimingFitError::Degenerate(format!(
            "{out} readings going out, {back} coming back"
        )));
    }
    let k = if with_drift { 3 } else { 2 };
    // Centre time so the offset and the drift are not correlated.
    let t_mid = samples.iter().map(|s| s.t_s).sum::<f64>() / n as f64;
    let a = DMatrix::from_fn(n, k, |i, j| match j {
        0 => 1.0,
        1 => samples[i].v_mm_s,
        _ => samples[i].v_mm_s * (samples[i].t_s - t_mid),
    });
    let y = DVector::from_iterator(n, samples.iter().map(|s| s.across_mm));
    let ata = a.transpose() * &a;
    let Some(inv) = ata.clone().try_inverse() else {
        return Err(TimingFitError::Degenerate(
            "singular normal equations".into(),
        ));
    };
    let x = &inv * a.transpose() * &y;
    let r = &y - &a * &x;
    let dof = (n - k).max(1) as f64;
    let s2 = r.norm_squared() / dof;
    let delta_mid_s = x[1];
    let drift = if with_drift { x[2] } else { 0.0 };
    let sigma_mid_s = (s2 * inv[(1, 1)]).sqrt();
    let drift_sigma = if with_drift {
        (s2 * inv[(2, 2)]).sqrt()
    } else {
        0.0
    };
    // A positive Δ: the seam was seen later than assumed, so the reading
    // was taken earlier on the controller's clock — the sensor's clock is
    // further ahead: offset + Δ. Given at the readings' middle, where the
    // fit knows it best (the drift's uncertainty grows away from it).
    let clock = SensorClock {
        offset_ms: assumed.offset_at_ms(t_mid) + delta_mid_s * 1e3,
        drift_ppm: assumed.drift_ppm + drift * 1e6,
        epoch_s: t_mid,
    };
    Ok(TimingFit {
        clock,
        sigma_ms: sigma_mid_s * 1e3,
        drift_sigma_ppm: drift_sigma * 1e6,
        rms_um: (r.norm_squared() / n as f64).sqrt() * 1e3,
        samples: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn hermite_follows_an_accelerating_motion_where_a_straight_line_would_not() {
        // x(t) = ½·a·t² with a = 1000 mm/s², reported every 16 ms.
        let mut track = PoseTrack::new();
        for k in 0..20 {
            let t = f64::from(k) * 0.016;
            track.push(StampedPose {
                t_s: t,
                tcp: Location::translation(500.0 * t * t, 0.0, 0.0),
            });
        }
        let t = 0.16 + 0.008;
        let exact = 500.0 * t * t;
        let got = track.pose_at(t).expect("inside").position().x;
        // Linear interpolation is off by a·h²/8 = 32 µm here.
        assert!((got - exact).abs() < 2e-3, "{} µm", (got - exact) * 1e3);
        assert!(matches!(
            track.pose_at(1.0),
            Err(TrackError::Outside { .. })
        ));
        // A repeated or late report is dropped.
        let n = track.samples().len();
        track.push(StampedPose {
            t_s: 0.1,
            tcp: Location::identity(),
        });
        assert_eq!(track.samples().len(), n);
        let v = track.velocity_at(0.1).expect("inside");
        assert!((v.x - 100.0).abs() < 0.1, "{}", v.x);
    }

    /// Readings of a seam at y0 crossed at ±v, paired with a clock off by
    /// `true_delta_s` (+ drift) from the assumed one, with sensor noise.
    fn crossings(true_delta_s: f64, true_drift: f64, noise_mm: f64) -> Vec<CrossingSample> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
        let noise = Normal::new(0.0, noise_mm).expect("σ");
        let mut out = Vec::new();
        let mut t = 0.0;
        for speed in [20.0, 50.0] {
            for dir in [1.0, -1.0, 1.0, -1.0] {
                let v = speed * dir;
                for _ in 0..80 {
                    t += 0.005;
                    out.push(CrossingSample {
                        t_s: t,
                        v_mm_s: v,
                        across_mm: 3.0
                            + v * (true_delta_s + true_drift * t)
                            + noise.sample(&mut rng),
                    });
                }
                t += 0.5;
            }
        }
        out
    }

    #[test]
    fn the_offset_comes_back_from_crossings_both_ways() {
        let assumed = SensorClock {
            offset_ms: 5.0,
            ..SensorClock::SAME
        };
        // 2.3 ms off, 20 µm of sensor noise.
        let fit = fit_timing(assumed, &crossings(2.3e-3, 0.0, 0.02), false).expect("fit");
        assert!(
            (fit.clock.offset_ms - 7.3).abs() < 3.0 * fit.sigma_ms,
            "{fit:?}"
        );
        assert!(fit.sigma_ms < 0.05, "{fit:?}");
        assert!((fit.rms_um - 20.0).abs() < 3.0, "{fit:?}");
        // With the drift free too, a drift of 500 ppm comes back.
        let fit = fit_timing(assumed, &crossings(2.3e-3, 500e-6, 0.02), true).expect("fit");
        assert!(
            (fit.clock.drift_ppm - 500.0).abs() < 3.0 * fit.drift_sigma_ppm,
            "{fit:?}"
        );
        // The offset is given at the readings' middle: 7.3 ms at 0, 0.5 ms more a second.
        let then_ms = 7.3 + 0.5 * fit.clock.epoch_s;
        assert!(fit.clock.epoch_s > 0.0, "{fit:?}");
        assert!(
            (fit.clock.offset_ms - then_ms).abs() < 3.0 * fit.sigma_ms,
            "{fit:?}"
        );
        // One way only cannot separate the offset from the seam's position.
        let one_way: Vec<CrossingSample> = crossings(0.0, 0.0, 0.02)
            .into_iter()
            .filter(|s| s.v_mm_s > 0.0)
            .collect();
        assert!(fit_timing(assumed, &one_way, false).is_err());
    }
}
