//! Moves that are not one small straight step: leave the part along the
//! tool's −z, move in joint space to the planned joints (the configuration
//! and the turns of J4/J6 the posture chose), and come back straight. The
//! joint move is cut into pieces the guard accepts as automatic steps, and
//! the cell checks each piece's sweep for collisions with the workpieces.

use crate::backend::cell::Cell;
use crate::backend::devices::{DeviceError, MoveOrigin, MoveRequest, RobotState};
use crate::backend::guard::{Checker, SafetyError};
use crate::backend::procedure::{During, ProcedureContext, ProcedureError};
use crate::geometry::{ArmConfig, Joints, Location};

use super::joint_way::JointSpace;
use super::posture::solution_in;

/// Settings of a transfer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransferParams {
    /// How far to back off along the tool's −z before moving in joint space (mm).
    pub clearance_mm: f64,
    /// TCP speed (mm/s).
    pub speed_mm_s: f64,
    /// Longest TCP step of one piece of the joint move (mm), below the
    /// guard's automatic step.
    pub max_piece_mm: f64,
    /// Largest reorientation of one piece (deg), below the guard's limit.
    pub max_piece_deg: f64,
    /// Who asks: an operator's move to a start pose is not bound by the
    /// automatic step limits.
    pub origin: MoveOrigin,
}

impl TransferParams {
    /// A procedure's transfer at `speed_mm_s`.
    #[must_use]
    pub fn automatic(speed_mm_s: f64) -> Self {
        Self {
            clearance_mm: 50.0,
            speed_mm_s,
            max_piece_mm: 45.0,
            max_piece_deg: 35.0,
            origin: MoveOrigin::Automatic,
        }
    }
}

/// What a transfer did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransferReport {
    /// Moves made.
    pub moves: usize,
    /// The clearance used on the way out and in (mm).
    pub clearance_mm: f64,
    /// The joints at the end.
    pub joints: Joints,
}

/// Is `e` a refusal of the way (a singularity, a joint limit or a collision
/// on the straight line) rather than a cell that cannot move at all?
#[must_use]
pub fn is_way_refused(e: &DeviceError) -> bool {
    match e {
        DeviceError::Unreachable(_) | DeviceError::Collision { .. } => true,
        DeviceError::Refused(s) => matches!(
            s,
            SafetyError::PathUnreachable { .. }
                | SafetyError::NearReach { .. }
                | SafetyError::NearJointLimit { .. }
                | SafetyError::Collision { .. }
                | SafetyError::ConfigurationChange { .. }
                | SafetyError::OutsideWorkspace { .. }
                | SafetyError::SweepOutsideWorkspace { .. }
        ),
        _ => false,
    }
}

/// Move the TCP to `target` ending at the joints `target_q` (which must
/// reach it): straight back off, a joint-space way (the direct joint move,
/// or one around what the direct move would hit: [`JointSpace::way`]),
/// straight approach. Every piece is checked with the guard's checks, each
/// from where the one before ends, before the first one moves.
///
/// # Errors
/// STOP, abort, or no way the guard takes with any clearance tried.
pub fn transfer(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    target: &Location,
    target_q: &Joints,
    p: &TransferParams,
    what: &str,
) -> Result<TransferReport, ProcedureError> {
    let state = cell.robot.state().during("reading the robot's joints")?;
    let plan = plan_transfer(cell, &state, target, target_q, p, what)?;
    let mut moves = 0;
    for req in &plan.moves {
        ctx.checkpoint()?;
        cell.robot
            .move_to(req)
            .during(&format!("moving to {what} (in joint space)"))?;
        moves += 1;
    }
    let joints = cell
        .robot
        .state()
        .during("reading the robot's joints")?
        .joints;
    Ok(TransferReport {
        moves,
        clearance_mm: plan.clearance_mm,
        joints,
    })
}

/// A transfer planned and checked as a whole, not yet moved.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferPlan {
    /// The moves, in order.
    pub moves: Vec<MoveRequest>,
    /// The clearance used on the way out and in (mm).
    pub clearance_mm: f64,
}

/// Plan the transfer from `state` to `target` at `target_q`: the moves, each
/// checked with the guard's checks from where the one before ends, and the
/// first with the cell (which may know more: the simulator its parts, a
/// controller its own limits). Nothing moves.
///
/// # Errors
/// The last refusal, when no clearance gives a way the guard takes, or no
/// backed-off pose in the configuration of `target_q`; a cell that cannot
/// be asked.
pub fn plan_transfer(
    cell: &mut Cell,
    state: &RobotState,
    target: &Location,
    target_q: &Joints,
    p: &TransferParams,
    what: &str,
) -> Result<TransferPlan, ProcedureError> {
    let model = cell.robot.model().clone();
    let limits = cell.robot.guard_limits().cloned().unwrap_or_default();
    let space = JointSpace::new(&model, Checker::new(&model, &limits), state.clone());
    let tool_inv = state.tool.inverse();
    let config = ArmConfig::of(&model, target_q);
    let mut last_refusal: Option<DeviceError> = None;
    for clearance in [p.clearance_mm, p.clearance_mm / 2.0, 0.0] {
        let up_from = state.tcp * Location::translation(0.0, 0.0, -clearance);
        let up_to = *target * Location::translation(0.0, 0.0, -clearance);
        let Some(q_up) = solution_in(&model, &(up_to * tool_inv), config, target_q) else {
            continue;
        };
        // The straight back-off and approach must be straight for the arm
        // too (no joint leaving its range or jumping on the way).
        if clearance > 0.0
            && !(line_ok(&model, &tool_inv, &state.joints, &state.tcp, &up_from)
                && line_ok(&model, &tool_inv, &q_up, &up_to, target))
        {
            continue;
        }
        let from_q = if clearance > 0.0 {
            match solution_in(
                &model,
                &(up_from * tool_inv),
                ArmConfig::of(&model, &state.joints),
                &state.joints,
            ) {
                Some(q) => q,
                None => continue,
            }
        } else {
            state.joints
        };
        let way = match space.way(&from_q, &q_up, 1) {
            Ok(way) => way,
            Err(e) => {
                last_refusal = Some(DeviceError::Refused(e));
                continue;
            }
        };
        let mut plan: Vec<MoveRequest> = Vec::new();
        if clearance > 0.0 {
            plan.push(request(up_from, None, p, false));
        }
        let mut corner = from_q;
        for q in &way {
            for (tcp, qp) in joint_pieces(&model, &state.tool, &corner, q, p) {
                plan.push(request(tcp, Some(qp), p, true));
            }
            corner = *q;
        }
        if clearance > 0.0 {
            plan.push(request(*target, None, p, false));
        }
        let checked = check_all(&space, &model, &tool_inv, &state.joints, &plan)
            .map_err(DeviceError::Refused)
            .and_then(|()| check_first(cell, &plan));
        match checked {
            Ok(()) => {
                return Ok(TransferPlan {
                    moves: plan,
                    clearance_mm: clearance,
                });
            }
            Err(e) if is_way_refused(&e) => last_refusal = Some(e),
            Err(e) => return Err(ProcedureError::device(format!("moving to {what}"), e)),
        }
    }
    Err(match last_refusal {
        Some(e) => ProcedureError::device(format!("moving to {what} in joint space"), e),
        None => ProcedureError::Failed(format!(
            "no way to {what} in {config}: the backed-off pose is out of reach"
        )),
    })
}

/// Every move of `plan` checked with the guard's checks, each from the
/// joints the one before ends at (`from` first).
fn check_all(
    space: &JointSpace<'_>,
    model: &crate::geometry::RobotModel,
    tool_inv: &Location,
    from: &Joints,
    plan: &[MoveRequest],
) -> Result<(), SafetyError> {
    let mut q = *from;
    for req in plan {
        space.check(req, &q)?;
        q = match req.joints {
            Some(end) => end,
            None => model
                .inverse_nearest(&(req.target * *tool_inv), &q)
                .map_err(|reason| SafetyError::PathUnreachable {
                    at_percent: 100.0,
                    reason,
                })?,
        };
    }
    Ok(())
}

/// Does the straight TCP line from `from` (joints `q`) to `to` stay inside
/// the joint limits without a jump (sampled every 2 mm and 1°)?
fn line_ok(
    model: &crate::geometry::RobotModel,
    tool_inv: &Location,
    q: &Joints,
    from: &Location,
    to: &Location,
) -> bool {
    let n = ((from.distance_mm(to) / 2.0)
        .max(from.angle_to_deg(to))
        .ceil() as usize)
        .clamp(1, 10_000);
    let mut q = *q;
    for i in 1..=n {
        let tcp = crate::backend::guard::interpolate(from, to, i as f64 / n as f64);
        let Ok(next) = model.inverse_nearest(&(tcp * *tool_inv), &q) else {
            return false;
        };
        if (0..6).any(|j| (next[j] - q[j]).abs() > 20.0) {
            return false;
        }
        q = next;
    }
    true
}

fn request(tcp: Location, joints: Option<Joints>, p: &TransferParams, joint: bool) -> MoveRequest {
    let mut req = if joint {
        MoveRequest::to_joints(tcp, joints.unwrap_or([0.0; 6]), p.speed_mm_s)
    } else {
        MoveRequest::linear(tcp, p.speed_mm_s)
    };
    if !joint {
        req.joints = None;
    }
    req.origin = p.origin;
    req
}

/// The joint-interpolated way from `from` to `to` cut where the TCP has
/// travelled `max_piece_mm` or turned `max_piece_deg` since the last cut.
fn joint_pieces(
    model: &crate::geometry::RobotModel,
    tool: &Location,
    from: &Joints,
    to: &Joints,
    p: &TransferParams,
) -> Vec<(Location, Joints)> {
    let travel = (0..6).map(|j| (to[j] - from[j]).abs()).fold(0.0, f64::max);
    if travel < 1e-9 {
        return Vec::new();
    }
    let n = ((travel / 0.5).ceil() as usize).clamp(1, 20_000);
    let at = |f: f64| -> Joints { std::array::from_fn(|j| from[j] + (to[j] - from[j]) * f) };
    let mut out = Vec::new();
    let mut last_tcp = model.forward(from) * *tool;
    let mut prev_q = *from;
    for i in 1..=n {
        let f = i as f64 / n as f64;
        let q = at(f);
        let tcp = model.forward(&q) * *tool;
        let too_far = last_tcp.distance_mm(&tcp) > p.max_piece_mm
            || last_tcp.angle_to_deg(&tcp) > p.max_piece_deg;
        if too_far && i > 1 {
            let cut = model.forward(&prev_q) * *tool;
            out.push((cut, prev_q));
            last_tcp = cut;
        }
        prev_q = q;
    }
    out.push((model.forward(to) * *tool, *to));
    out
}

/// Check the first piece with the cell before anything moves (the cell's
/// `check_move` knows only the robot's present state; the guard's checks of
/// every piece ran before, in [`check_all`]). The guard checks each again
/// before it moves.
fn check_first(cell: &mut Cell, plan: &[MoveRequest]) -> Result<(), DeviceError> {
    match plan.first() {
        Some(first) => cell.robot.check_move(first),
        None => Ok(()),
    }
}
