//! Verification (paper Fig. 4): center the calibrated TCP on the seam, rotate
//! it about its own xs, ys and zs axes over the allowed ranges and record
//! xs, ys, zs. With a correct TCP the real TCP stays on the seam and every
//! signal stays within ±ε; a wrong one shows as a trend with the angle.

use serde::{Deserialize, Serialize};

use super::measure::{Motion, pose_impossible, pose_label};
use crate::backend::cell::Cell;
use crate::backend::center::{CenterParams, center_on_seam};
use crate::backend::devices::MoveRequest;
use crate::backend::procedure::{Axis, ProcedureContext, ProcedureError, ProcedureEvent};

/// Settings of the verification.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerifyParams {
    /// Largest rotation about xs, ys, zs (deg).
    pub limits_deg: [f64; 3],
    /// Angles per axis, evenly over ±limit.
    pub steps: usize,
    /// Readings averaged per angle.
    pub samples: usize,
    /// The band ±ε every signal must stay in (µm).
    pub band_um: f64,
}

/// One sample of Fig. 4.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerificationSample {
    /// The axis rotated about.
    pub axis: Axis,
    /// The rotation (deg).
    pub angle_deg: f64,
    /// xs (µm).
    pub xs_um: f64,
    /// ys (µm).
    pub ys_um: f64,
    /// zs (µm).
    pub zs_um: f64,
}

/// An angle the robot refused (reach, joint limits, collision).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Skipped {
    /// The axis.
    pub axis: Axis,
    /// The angle (deg).
    pub angle_deg: f64,
    /// Why.
    pub reason: String,
}

/// The verification's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Verification {
    /// Every signal within ±band?
    pub pass: bool,
    /// The largest |xs|, |ys|, |zs| (µm).
    pub max_abs_um: [f64; 3],
    /// The band (µm).
    pub band_um: f64,
    /// Every sample.
    pub samples: Vec<VerificationSample>,
    /// Angles the robot could not take.
    pub skipped: Vec<Skipped>,
    /// Moves made.
    pub moves: usize,
    /// Cell time it took (s).
    pub time_s: f64,
}

/// Verify the active tool (which must be the calibrated one); the robot
/// ends back at the centred pose.
///
/// # Errors
/// STOP, abort, seam lost, a refused move.
pub fn verify(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    motion: &mut Motion,
    center: &CenterParams,
    p: &VerifyParams,
) -> Result<Verification, ProcedureError> {
    let t0 = cell.now_s();
    let m0 = motion.moves;
    let c = center_on_seam(cell, ctx, center)?;
    motion.moves += c.moves;
    motion.readings += (c.steps + 1) * center.samples;
    motion.at = c.location;
    let base = c.location;
    let n = p.steps.max(2);
    let mut samples = Vec::with_capacity(3 * n);
    let mut skipped = Vec::new();
    for axis in Axis::ALL {
        let limit = p.limits_deg[axis.index()];
        for i in 0..n {
            let angle = limit * (2.0 * i as f64 / (n - 1) as f64 - 1.0);
            let label = format!("verification {}", pose_label(axis, angle));
            let pose = base * axis.rotation(angle);
            // Angles the robot refuses from the centred pose (reach, joint
            // limits, a collision of the tool bodies with the plates) are
            // left out and reported.
            let req = MoveRequest::linear(pose, motion.speed_mm_s);
            if let Err(e) = cell.robot.check_move(&req) {
                if pose_impossible(&e) {
                    ctx.emit(ProcedureEvent::Log {
                        message: format!("{label} left out: {e}"),
                    });
                    skipped.push(Skipped {
                        axis,
                        angle_deg: angle,
                        reason: e.to_string(),
                    });
                    continue;
                }
                return Err(ProcedureError::device(format!("checking {label}"), e));
            }
            motion.move_to(cell, ctx, &pose, &label)?;
            let point = motion.read(cell, ctx, p.samples, &label)?;
            ctx.emit(ProcedureEvent::Verification {
                axis,
                angle_deg: angle,
                point,
            });
            samples.push(VerificationSample {
                axis,
                angle_deg: angle,
                xs_um: point.xs_mm * 1e3,
                ys_um: point.ys_mm * 1e3,
                zs_um: point.zs_mm * 1e3,
            });
        }
    }
    motion.move_to(cell, ctx, &base, "the centred pose")?;
    let max_abs_um = [
        samples.iter().map(|s| s.xs_um.abs()).fold(0.0, f64::max),
        samples.iter().map(|s| s.ys_um.abs()).fold(0.0, f64::max),
        samples.iter().map(|s| s.zs_um.abs()).fold(0.0, f64::max),
    ];
    Ok(Verification {
        pass: max_abs_um.iter().all(|m| *m <= p.band_um),
        max_abs_um,
        band_um: p.band_um,
        samples,
        skipped,
        moves: motion.moves - m0,
        time_s: cell.now_s() - t0,
    })
}
