//! The one motion planner every procedure uses (sensor TCP and laser-focus
//! calibration, center on seam, teaching, replay, the pendant's move-to).
//!
//! - [`posture`]: one arm configuration (and the turns of J4/J6) for a whole
//!   plan, chosen before the first move for the largest worst-case margin
//!   from the joint limits and the wrist singularity.
//! - [`transfer`]: moves that are not one small straight step — back off
//!   along the tool, move in joint space to the planned joints, come back.
//! - [`joint_way`]: the joint-space way of a transfer, around the ceiling,
//!   the floor and the cell's parts where the direct joint move would hit them.
//! - [`preflight`] here: the whole plan checked before the robot moves; an
//!   impossible placement is refused with the reason and a way out ("move the
//!   part about 80 mm toward the robot").

pub mod joint_way;
pub mod posture;
pub mod transfer;

use serde::{Deserialize, Serialize};

pub use joint_way::JointSpace;
pub use posture::{
    COMFORT_DEG, Chain, MIN_MARGIN_DEG, PostureError, PosturePlan, best_solution, plan_posture,
    plan_posture_in_place, plan_posture_keeping, solution_in,
};
pub use transfer::{
    TransferParams, TransferPlan, TransferReport, is_way_refused, plan_transfer, transfer,
};

use crate::geometry::{Joints, Location, RobotModel};

/// What the pre-flight check found for a plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Preflight {
    /// The posture the plan will hold.
    pub plan: PosturePlan,
    /// What was adapted to fit the placement (a reduced tilt, the other
    /// sign…), in words, for the report.
    pub adaptations: Vec<String>,
}

impl Preflight {
    /// One line for the operator: ready, and how comfortably.
    #[must_use]
    pub fn summary(&self) -> String {
        let m = &self.plan.margin;
        format!(
            "ready: {} over all {} poses, worst margin {:.1}° (J{}), |q5| ≥ {:.1}°{}",
            self.plan.config,
            self.plan.joints.len(),
            m.joint_deg,
            m.joint,
            m.wrist_deg,
            if self.plan.comfortable() {
                ""
            } else {
                " — tight: the placement is near the edge of the arm's room"
            }
        )
    }
}

/// A plan refused before anything moved.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("not possible here: {what}: {reason}{}", way_out.as_ref().map(|w| format!("; {w}")).unwrap_or_default())]
pub struct PreflightError {
    /// The procedure's pose set, e.g. "the +28° tilt about yA".
    pub what: String,
    /// Why no posture reaches it.
    pub reason: PostureError,
    /// A way out, when moving the part would make it possible.
    pub way_out: Option<String>,
}

/// Check the whole pose set before the robot moves: the posture, or the
/// reason with a way out. `label` names pose `i` for the message.
///
/// # Errors
/// [`PreflightError`] when no posture reaches every pose.
pub fn preflight(
    model: &RobotModel,
    tool: &Location,
    poses: &[Location],
    reference: &Joints,
    chain: Chain,
    label: &dyn Fn(usize) -> String,
) -> Result<Preflight, Box<PreflightError>> {
    match plan_posture(model, tool, poses, reference, chain) {
        Ok(plan) => Ok(Preflight {
            plan,
            adaptations: Vec::new(),
        }),
        Err(reason) => Err(Box::new(PreflightError {
            what: label(reason.pose_index()),
            way_out: way_out(model, tool, poses, reference, chain),
            reason,
        })),
    }
}

/// Check that every pose of a plan keeps the TCP inside the workspace box
/// of `limits` — the scans' ends below a part included — before anything
/// moves (issue 23: a focus scan was planned below the floor and refused
/// after the laser was armed). The way out says how far to move the part.
///
/// # Errors
/// The first pose outside, named by `label`.
pub fn inside_workspace(
    limits: &crate::model::SafetyLimits,
    poses: &[Location],
    label: &dyn Fn(usize) -> String,
) -> Result<(), Box<PreflightError>> {
    for (index, p) in poses.iter().enumerate() {
        let v = p.position();
        for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
            let (min_mm, max_mm) = (limits.workspace_min_mm[k], limits.workspace_max_mm[k]);
            if v[k] < min_mm || v[k] > max_mm {
                let (by, dir) = if v[k] < min_mm {
                    (min_mm - v[k], if k == 2 { "up" } else { "inward" })
                } else {
                    (v[k] - max_mm, if k == 2 { "down" } else { "inward" })
                };
                return Err(Box::new(PreflightError {
                    what: label(index),
                    reason: PostureError::OutsideWorkspace {
                        index,
                        axis,
                        value_mm: v[k],
                        min_mm,
                        max_mm,
                    },
                    way_out: Some(format!(
                        "move the part about {:.0} mm {dir} (along {axis})",
                        (by + 5.0).ceil()
                    )),
                }));
            }
        }
    }
    Ok(())
}

/// The smallest move of the whole pose set (the part) that makes it
/// reachable — comfortably if possible — in words.
#[must_use]
pub fn way_out(
    model: &RobotModel,
    tool: &Location,
    poses: &[Location],
    reference: &Joints,
    chain: Chain,
) -> Option<String> {
    let centre = poses
        .iter()
        .map(Location::position)
        .fold(nalgebra::Vector3::zeros(), |a, p| a + p)
        / poses.len().max(1) as f64;
    let radial = nalgebra::Vector3::new(centre.x, centre.y, 0.0);
    let out = if radial.norm() > 1e-6 {
        radial.normalize()
    } else {
        nalgebra::Vector3::x()
    };
    let left = nalgebra::Vector3::z().cross(&out);
    let dirs = [
        ("toward the robot", -out),
        ("away from the robot", out),
        ("up", nalgebra::Vector3::z()),
        ("down", -nalgebra::Vector3::z()),
        ("to the robot's left", left),
        ("to the robot's right", -left),
    ];
    let mut feasible: Option<(f64, &str)> = None;
    for dist in [25.0, 50.0, 80.0, 120.0, 160.0, 200.0, 300.0] {
        for (name, d) in &dirs {
            let shifted: Vec<Location> = poses
                .iter()
                .map(|p| p.shift(d.x * dist, d.y * dist, d.z * dist))
                .collect();
            if let Ok(plan) = plan_posture(model, tool, &shifted, reference, chain) {
                if plan.comfortable() {
                    return Some(format!("move the part about {dist:.0} mm {name}"));
                }
                if feasible.is_none() {
                    feasible = Some((dist, name));
                }
            }
        }
    }
    feasible.map(|(dist, name)| {
        format!("move the part about {dist:.0} mm {name} (it will still be tight there)")
    })
}

/// The speed of the operator's moves to a pose on the command line and in
/// headless runs (mm/s); the GUI moves at the pendant's speed, the
/// operator's preference.
pub const OPERATOR_SPEED_MM_S: f64 = 100.0;

/// The operator putting a tool's TCP at `target` directly on a cell (the CLI,
/// the screenshots, the reliability campaigns): that tool made active, then
/// the joint move [`operator_move`] plans, at [`OPERATOR_SPEED_MM_S`].
///
/// # Errors
/// The tool cannot be set, or the move is refused or fails.
pub fn position_tool(
    cell: &mut crate::backend::cell::Cell,
    kind: crate::model::ToolKind,
    target: crate::geometry::Location,
) -> Result<(), crate::backend::devices::DeviceError> {
    cell.use_tool(kind)?;
    for req in operator_way(
        cell,
        target,
        OPERATOR_SPEED_MM_S,
        crate::backend::devices::MotionKind::Joint,
    )? {
        cell.robot.move_to(&req)?;
    }
    Ok(())
}

/// The operator's move to a pose planned as a whole: the joint move
/// [`operator_move`] chooses when the guard takes its whole sweep; where that
/// sweep would leave the workspace or enter a part, a joint-space way around
/// it ([`JointSpace::way`]), as joint moves from corner to corner — each
/// checked with the guard's checks before the first one moves. A straight
/// move is the one request.
///
/// # Errors
/// The robot's state cannot be read, or no way is found: the direct move's
/// refusal.
pub fn operator_way(
    cell: &mut crate::backend::cell::Cell,
    target: crate::geometry::Location,
    speed_mm_s: f64,
    kind: crate::backend::devices::MotionKind,
) -> Result<Vec<crate::backend::devices::MoveRequest>, crate::backend::devices::DeviceError> {
    use crate::backend::devices::{DeviceError, MoveOrigin, MoveRequest};
    let req = operator_move(cell, target, speed_mm_s, kind);
    let (Some(q_end), Some(limits)) = (req.joints, cell.robot.guard_limits().cloned()) else {
        return Ok(vec![req]);
    };
    let state = cell.robot.state()?;
    let model = cell.robot.model().clone();
    let space = JointSpace::new(
        &model,
        crate::backend::guard::Checker::new(&model, &limits),
        state.clone(),
    );
    if let Err(e) = space
        .check(&req, &state.joints)
        .map_err(DeviceError::Refused)
    {
        // Only a refused way is planned around (not a speed, a fault, …).
        if !is_way_refused(&e) {
            return Err(e);
        }
    } else {
        return Ok(vec![req]);
    }
    let way = space
        .way(&state.joints, &q_end, 1)
        .map_err(DeviceError::Refused)?;
    let last = way.len().saturating_sub(1);
    Ok(way
        .iter()
        .enumerate()
        .map(|(i, q)| {
            // The last corner is the target itself (its joints reach it).
            let tcp = if i == last { target } else { space.tcp(q) };
            let mut r = MoveRequest::to_joints(tcp, *q, speed_mm_s);
            r.origin = MoveOrigin::Operator;
            r
        })
        .collect())
}

/// The operator's move to a pose (the pendant's move-to, the CLI's and the
/// wizards' positioning): a joint move ends in the nearest configuration when
/// that leaves every joint ≥ 10° from its limits and |q5| ≥ 10°, else in the
/// posture with the most room at the target (the largest margin from the
/// joint limits and the wrist singularity) — so the procedure that follows
/// starts with room to work, and the arm does not swing for nothing.
pub fn operator_move(
    cell: &mut crate::backend::cell::Cell,
    target: crate::geometry::Location,
    speed_mm_s: f64,
    kind: crate::backend::devices::MotionKind,
) -> crate::backend::devices::MoveRequest {
    let mut req = crate::backend::devices::MoveRequest::operator(target, speed_mm_s, kind);
    if kind == crate::backend::devices::MotionKind::Joint
        && let Ok(state) = cell.robot.state()
    {
        let model = cell.robot.model();
        let flange = target * state.tool.inverse();
        // The nearest configuration if it has room to work; else the one
        // with the most room (a needless change of configuration would
        // swing the arm through the cell).
        let near = model
            .inverse_nearest(&flange, &state.joints)
            .ok()
            .filter(|q| crate::geometry::Margin::of(model, q).score_deg() >= COMFORT_DEG);
        req.joints = near.or_else(|| best_solution(model, &flange, &state.joints));
    }
    req
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_placement_beyond_reach_is_refused_with_a_way_back_in() {
        let model = RobotModel::rx90();
        let tool = Location::translation(0.0, 0.0, 250.0);
        // The plates 1000 mm out at table height: the +28° tilts are beyond
        // the arm; pulled toward the robot they fit.
        let base = Location::trans(1000.0, 0.0, -300.0, 0.0, 180.0, 0.0);
        let poses = [base, base * Location::ry(28.0), base * Location::ry(-28.0)];
        let err = preflight(&model, &tool, &poses, &[0.0; 6], Chain::Star, &|i| {
            format!("pose {i}")
        })
        .expect_err("out of reach");
        let w = err.way_out.clone().expect("a way out");
        assert!(w.contains("toward the robot"), "{err}");
        // The way out is real: shifted by what it says, the set is reachable.
        let mm: f64 = w
            .split_whitespace()
            .find_map(|t| t.parse().ok())
            .expect("a distance");
        let shifted: Vec<Location> = poses.iter().map(|p| p.shift(-mm, 0.0, 0.0)).collect();
        assert!(plan_posture(&model, &tool, &shifted, &[0.0; 6], Chain::Star).is_ok());
    }
}
