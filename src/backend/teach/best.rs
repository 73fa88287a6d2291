//! The best method: one robot stop per stored location.
//!
//! At each stop the sensor TCP is already where the next seam point is
//! predicted ([`super::predict`]); the (averaged) reading there gives the seam
//! point, `pose : trans(xs,ys,zs) : rx(ρs)`, which is stored at once — the robot
//! never moves to it, it moves on to the next prediction. The paper's loc5
//! move carries no measurement, so dropping it halves the stops at the same Δ.
//!
//! Adaptive Δ: the next step is the one that turns the tangent by
//! `max_turn_deg` at the fitted curvature, within [min, max], growing by at
//! most 1.5× per step and starting from the minimum. The curvature ahead is
//! not known yet: where the seam bends more than the last stops said (a
//! corner), the reading misses the prediction — by more than
//! [`MISS_REJECT_MM`], and that stop is not stored but retried at half the
//! step. A lost seam is retried at half the step too (the end is found by
//! bisection) before it counts as the seam's end.

use super::TeachEnd;
use super::predict::{frame_along, predict_next, stored_location, straight_next};
use super::session::{Finish, Session};
use super::smooth::END_MARGIN_MM;
use crate::backend::center::Centered;
use crate::backend::devices::{SeamPoint, SeamReading};
use crate::geometry::Location;

/// A reading that misses the prediction by more than this (|ys, zs|, mm),
/// and by more than [`MISS_REJECT_SIGMAS`] times the recent misses' RMS, is
/// retried at half the step. 0.3 mm is 3σ of a miss with the paper's noise at
/// Δ = 1 mm (a stop's 64 µm per axis plus the prediction's own), so about one
/// stop in a hundred is retried for nothing, while a 12 mm corner entered at
/// 4 mm (a miss of κΔ²/2 = 0.7 mm) is caught.
pub const MISS_REJECT_MM: f64 = 0.3;
/// At long steps the prediction itself is noisier: a miss must also stand
/// out this many times from the RMS of the recent ones.
pub const MISS_REJECT_SIGMAS: f64 = 3.0;
/// The window the end stops are sized for when it is chosen from the data
/// afterwards (mm): what the paper's noise leads to.
pub const AUTO_WINDOW_GUESS_MM: f64 = 14.0;
/// Largest growth of Δ from one step to the next.
pub const MAX_GROWTH: f64 = 1.5;

/// The next adaptive step: the tangent turns by `max_turn_rad` at
/// curvature `kappa`, growth limited, within bounds.
#[must_use]
pub fn next_step_mm(
    step_mm: f64,
    kappa_per_mm: f64,
    max_turn_rad: f64,
    bounds_mm: (f64, f64),
) -> f64 {
    let by_curvature = max_turn_rad / kappa_per_mm.max(1e-9);
    by_curvature
        .min(step_mm * MAX_GROWTH)
        .clamp(bounds_mm.0, bounds_mm.1)
}

/// The best method's loop, from a centered start, with the end stops.
pub(crate) fn run(s: &mut Session<'_>, start: &Centered) -> Finish {
    let p = s.params;
    let o = &p.options;
    // The end stops stand in for the half window the fit lacks at an end:
    // about h/Δ stops' worth, at most `end_stops`.
    let ends = if o.smooth {
        let h = if o.smooth_window_mm > 0.0 {
            o.smooth_window_mm
        } else {
            AUTO_WINDOW_GUESS_MM
        };
        o.end_stops.min((h / p.step_mm).round() as usize)
    } else {
        0
    };
    let mut basis = SeamReading::valid(s.cell.now_s(), start.point);
    let finish = match run_inner(s, start, &mut basis, ends) {
        Ok(never) => match never {},
        Err(f) => f,
    };
    match finish {
        Finish::End {
            reason: TeachEnd::SeamLost | TeachEnd::LengthLimit | TeachEnd::Unreachable,
            ..
        } if ends > 1 && !s.off_seam => match end_stops(s, &mut basis, ends, END_MARGIN_MM) {
            // The end stops stop where the seam does; their own end is not news.
            Ok(())
            | Err(Finish::End {
                reason: TeachEnd::SeamLost | TeachEnd::Unreachable,
                ..
            }) => finish,
            Err(other) => other,
        },
        f => f,
    }
}

/// `count − 1` more stops at the last location (`back_mm` behind it along
/// xs), offset by ±`end_step_mm` across the seam in turn: each move brings a
/// fresh robot error, and the sensor measures the same stretch of seam each
/// time. These are the points the smoothing lacks at an end of the path,
/// where it has one side only. Across, not along, and at the end of the seam
/// [`END_MARGIN_MM`] behind the last location (which can lie within
/// micrometres of the seam's end), so that the robot's error does not put
/// the sensor past it. They are stored at the last location's arc length.
fn end_stops(
    s: &mut Session<'_>,
    basis: &mut SeamReading,
    count: usize,
    back_mm: f64,
) -> Result<(), Finish> {
    let o = &s.params.options;
    let (eps, samples) = (o.end_step_mm, o.samples.max(1));
    let Some(anchor) = s
        .taught
        .last()
        .map(|t| t.location * Location::translation(-back_mm, 0.0, 0.0))
    else {
        return Ok(());
    };
    for j in 1..count {
        let side = if j % 2 == 1 { 1.0 } else { -1.0 };
        let target = anchor * Location::translation(0.0, side * eps, 0.0);
        s.move_to(target, *basis, "an end stop")?;
        let reading = s.read(samples, &target)?;
        let Some(point) = reading.point.filter(SeamPoint::is_finite) else {
            break;
        };
        let measured = target * point.as_location();
        let location = frame_along(&measured.position(), &anchor.x_axis(), &measured.y_axis())
            .unwrap_or(measured);
        s.store(location, point, 0.0)?;
        *basis = reading;
    }
    Ok(())
}

fn run_inner(
    s: &mut Session<'_>,
    start: &Centered,
    basis: &mut SeamReading,
    ends: usize,
) -> Result<std::convert::Infallible, Finish> {
    let p = s.params;
    let o = &p.options;
    let samples = o.samples.max(1);
    // The start: the seam point measured at the centered location.
    s.store(start.location * start.point.as_location(), start.point, 0.0)?;
    if ends > 1 {
        end_stops(s, basis, ends, 0.0)?;
    }
    let mut step = if o.adapt { p.min_step_mm } else { p.step_mm };
    let bounds = (p.min_step_mm, p.max_step_mm);
    // Mean square of the recent misses (mm²), for the rejection rule.
    let mut miss2 = (MISS_REJECT_MM / MISS_REJECT_SIGMAS).powi(2);
    loop {
        if let Some(f) = s.length_reached() {
            return Err(f);
        }
        let target = if o.predict {
            predict_next(&s.taught, step, o.predict_window_mm)
        } else {
            straight_next(&s.taught, step)
        };
        let Some(mut target) = target else {
            return Err(Finish::end(TeachEnd::SeamLost, "nothing to continue from"));
        };
        if let Err(refused) = s.move_to(target, *basis, "moving to the next seam pose") {
            // Near a joint limit a noisy tilt can push the predicted pose out
            // of reach: keep the last orientation there (the sensor still
            // sees the seam within its incidence limit) before giving up —
            // a small step from the last stop, so only while the arm is
            // still there (a manoeuvre refused part way leaves it in joint
            // space, hundreds of millimetres off: issue 23's "automatic step
            // of 904 mm").
            let last = s.taught.last().map(|t| t.location).filter(|_| !s.off_seam);
            let fallback = last.map(|l| Location::from_parts(target.position(), *l.rotation()));
            match (refused, fallback) {
                (
                    Finish::End {
                        reason: TeachEnd::Unreachable,
                        ..
                    },
                    Some(f),
                ) if !f.approx_eq(&target, 1e-9, 1e-9) => {
                    // The last orientation, else the prediction or it tilted
                    // by a few degrees (`super::reach`), as the guard would
                    // take them from here; else the last orientation's own
                    // refusal (and its re-configuration).
                    let to = s.reachable_by_tilt(&[f, target], *basis).unwrap_or(f);
                    s.move_to(
                        to,
                        *basis,
                        "moving to the next seam pose (last orientation)",
                    )?;
                    target = to;
                }
                (e, _) => return Err(e),
            }
        }
        let reading = s.read(samples, &target)?;
        let Some(point) = reading.point.filter(SeamPoint::is_finite) else {
            if o.adapt && step * 0.5 >= p.min_step_mm * (1.0 - 1e-9) {
                step *= 0.5;
                continue;
            }
            return Err(Finish::end(
                TeachEnd::SeamLost,
                format!(
                    "seam lost {step:.3} mm past the last location, {:.1} mm along the taught path",
                    s.arc_mm()
                ),
            ));
        };
        let half = step * 0.5 >= p.min_step_mm * (1.0 - 1e-9);
        let miss = point.ys_mm.hypot(point.zs_mm);
        let limit = MISS_REJECT_MM.max(MISS_REJECT_SIGMAS * miss2.sqrt());
        if o.adapt && half && miss > limit {
            step *= 0.5;
            *basis = reading;
            continue;
        }
        miss2 = 0.9 * miss2 + 0.1 * miss * miss;
        let measured = target * point.as_location();
        let window = o.predict_window_mm.max(3.5 * step);
        let stored = stored_location(&s.taught, &measured, o.predict, window);
        s.store(stored.location, point, step)?;
        *basis = reading;
        if o.adapt {
            step = next_step_mm(
                step,
                stored.curvature_per_mm,
                o.max_turn_deg.to_radians(),
                bounds,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_follows_the_curvature_within_bounds() {
        let turn = 4f64.to_radians();
        // Radius 25 mm: 4° of turn is 1.75 mm.
        let d = next_step_mm(2.0, 1.0 / 25.0, turn, (0.25, 3.0));
        assert!((d - 25.0 * turn).abs() < 1e-12, "{d}");
        // Straight: grows by 1.5× per step, up to the bound.
        assert!((next_step_mm(1.0, 0.0, turn, (0.25, 3.0)) - 1.5).abs() < 1e-12);
        assert!((next_step_mm(2.5, 0.0, turn, (0.25, 3.0)) - 3.0).abs() < 1e-12);
        // Never below the minimum.
        assert!((next_step_mm(0.3, 1.0, turn, (0.25, 3.0)) - 0.25).abs() < 1e-12);
    }
}
