//! Judging a placement independently of the run: is it *comfortable*
//! (the arm has room for the procedure there), and — for a teach that ended
//! *Unreachable* — does the true seam really leave the arm's reach?
//!
//! - The whole reach: the procedure's start pose and ±30° tilts about each
//!   axis of its TCP fit one posture (`Chain::Star`) with every joint ≥ 10°
//!   from its limits and |q5| ≥ 10° (`PosturePlan::comfortable`).
//! - The front box (the old sweep's rule): the procedure's nominal pose set,
//!   the paper's or the best method's full tilts about the centred pose.
//! - A teach or a replay, either volume: the true seam's frames every 5 mm in
//!   one posture followed along the seam (`Chain::Sequence`).

use super::{Job, Procedure};
use crate::backend::focus::FocusParams;
use crate::backend::motion::{Chain, MIN_MARGIN_DEG, best_solution, plan_posture};
use crate::backend::tcp::{TcpParams, preflight};
use crate::backend::teach::TeachReport;
use crate::geometry::{Location, Margin};
use crate::sim::Scenario;
use crate::sim::workpiece::Workpiece;

/// READY, the arm straight up: the reference that breaks ties.
const READY: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];
/// The tilt about each TCP axis that a comfortable start pose has room for
/// (deg).
pub const COMFORT_TILT_DEG: f64 = 30.0;

/// The seam a teach at this scenario follows.
pub fn teach_workpiece(sc: &Scenario) -> Option<&Workpiece> {
    sc.start
        .teach_workpiece
        .and_then(|i| sc.workpieces.get(i))
        .or_else(|| sc.workpieces.first())
}

/// The true seam's frames every 5 mm.
fn seam_frames(sc: &Scenario) -> Option<Vec<Location>> {
    let w = teach_workpiece(sc)?;
    let (u0, u1) = w.u_range();
    #[allow(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        clippy::cast_precision_loss
    )] // a seam is at most bounds::MAX_LENGTH_MM long
    let n = ((w.seam_length_mm() / 5.0).ceil().max(1.0)) as usize;
    #[allow(clippy::cast_precision_loss)]
    let frames = (0..=n)
        .map(|i| {
            let c = w.eval_world(u0 + (u1 - u0) * i as f64 / n as f64);
            crate::sim::seam_frame(&c.p, &c.t, &c.n)
        })
        .collect();
    Some(frames)
}

/// Is the placement comfortable for `job`? `whole_reach` picks the rule for
/// the calibrations (the ±30° tilts, or the front box's nominal pose sets).
#[must_use]
pub fn comfortable(sc: &Scenario, job: Job, whole_reach: bool) -> bool {
    let layout = crate::sim::layout_of(sc);
    let model = &sc.robot.model;
    let t = COMFORT_TILT_DEG;
    let (poses, tool, chain) = match job.procedure {
        Procedure::Teach | Procedure::Replay => {
            let Some(frames) = seam_frames(sc) else {
                return false;
            };
            (frames, sc.sensor_tool.assumed, Chain::Sequence)
        }
        Procedure::Tcp | Procedure::Timing => {
            let Some(base) = layout.calibration_start else {
                return false;
            };
            let angles = if whole_reach || job.procedure == Procedure::Timing {
                [t, t, t]
            } else if job.method == super::Method::Paper {
                TcpParams::default().theta_deg
            } else {
                TcpParams::default().plan.limits_deg
            };
            (
                preflight::pose_set(&base, angles),
                sc.sensor_tool.assumed,
                Chain::Star,
            )
        }
        Procedure::Focus => {
            let Some(base) = layout.focus_start else {
                return false;
            };
            let angles = if whole_reach {
                [t, t, t]
            } else {
                let f = FocusParams::default().theta_deg;
                [f[0], f[1], 0.0]
            };
            (
                preflight::pose_set(&base, angles),
                sc.laser_tool.assumed,
                Chain::Star,
            )
        }
    };
    plan_posture(model, &tool, &poses, &READY, chain).is_ok_and(|p| p.comfortable())
}

/// Does the true seam, a few millimetres past the last taught location,
/// lie outside the guard's workspace box, or where no configuration of the
/// arm reaches it with the planner's least margin of 1° from every limit and
/// from q5 = 0 (the simulator's truth)?
#[must_use]
pub fn beyond_reach(sc: &Scenario, r: &TeachReport) -> bool {
    let (Some(w), Some(last)) = (teach_workpiece(sc), r.raw.last()) else {
        return false;
    };
    let Some(u_last) = w.nearest_u(&last.location.position()) else {
        return false;
    };
    let (u0, u1) = w.u_range();
    let per_mm = (u1 - u0) / w.seam_length_mm().max(1e-9);
    let model = &sc.robot.model;
    let tool_inv = sc.sensor_tool.assumed.inverse();
    // Any of the next 2…8 mm of seam out of every configuration's reach —
    // in its true frame, or turned by the few degrees a taught frame's
    // orientation is uncertain by (the sensor's ρ noise is 3°): with a
    // 250 mm tool, 3° moves the wrist by 13 mm, so a seam point whose
    // nearby frames fall out of reach is at its edge for a sensor that must
    // look at it from its own estimate.
    [2.0, 4.0, 6.0, 8.0].iter().any(|d| {
        let u = (u_last + d * per_mm).min(u1);
        let c = w.eval_world(u);
        // The seam leaving the guard's workspace box (a part set low and
        // tilted dips below the floor): no pose reaches it that the guard
        // would take.
        let (lo, hi) = (sc.safety.workspace_min_mm, sc.safety.workspace_max_mm);
        if (0..3).any(|k| c.p[k] < lo[k] || c.p[k] > hi[k]) {
            return true;
        }
        let frame = crate::sim::seam_frame(&c.p, &c.t, &c.n);
        let turned = [
            Location::identity(),
            Location::rx(EDGE_TILT_DEG),
            Location::rx(-EDGE_TILT_DEG),
            Location::ry(EDGE_TILT_DEG),
            Location::ry(-EDGE_TILT_DEG),
        ];
        turned.iter().any(|t| {
            best_solution(model, &(frame * *t * tool_inv), &READY)
                .is_none_or(|q| Margin::of(model, &q).score_deg() < MIN_MARGIN_DEG)
        })
    })
}

/// The orientation uncertainty of a taught frame the edge of reach allows
/// for (deg).
const EDGE_TILT_DEG: f64 = 3.0;
