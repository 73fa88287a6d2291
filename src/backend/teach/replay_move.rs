//! Replay on the move (issue 14): the sensor TCP follows the taught
//! locations on one continuous motion at the replay's speed, and every
//! 200 Hz reading is judged as the stop-and-go replay judges its stops
//! (Fig. 6b), at the arc length where the robot was when it was taken — the
//! reading paired with the controller's position reports by the sensor's
//! clock. Closer to what the weld will see: the path between the locations,
//! the blends at them, the robot in motion.

use super::replay::{ReplayBounds, ReplayParams, ReplayReading};
use crate::backend::cell::Cell;
use crate::backend::devices::{PathRequest, SeamReading};
use crate::backend::procedure::{During, ProcedureContext, ProcedureError, ProcedureEvent};
use crate::backend::timing::PoseTrack;
use crate::geometry::Location;

/// Corner blend of the replayed path (mm): half the taught spacing at most
/// (the trajectory takes the smaller where the locations are closer).
const BLEND_MM: f64 = 0.5;

/// Where along the locations a pose lies: the index of the location before
/// it (advanced from `from`) and the arc length there (mm).
fn locate(locations: &[Location], arcs: &[f64], from: usize, pose: &Location) -> (usize, f64) {
    let mut i = from.min(locations.len() - 1);
    while i + 1 < locations.len() {
        let a = locations[i].position();
        let b = locations[i + 1].position();
        let d = b - a;
        let along = (pose.position() - a).dot(&d) / d.norm_squared().max(1e-12);
        if along <= 1.0 {
            let f = along.clamp(0.0, 1.0);
            return (i, arcs[i] + f * (arcs[i + 1] - arcs[i]));
        }
        i += 1;
    }
    (i, arcs[i])
}

/// Follow the locations on the move from the first (where the robot is) and
/// judge every reading; `Some(why)` when it ended early (STOP, abort, a
/// refusal), with what was read so far. The path goes in stretches: where
/// the straight way from one location to the next is refused (the wrist
/// turns over between them: teaching re-configured there), the arm stops at
/// the first, re-configures in joint space as the stop-and-go replay does
/// ([`super::replay::reconfigure_to`]), and goes on on the move from the
/// next. Over 500 placements of the whole reach, 37 replays on the move
/// were refused up front on such a turn of the wrist.
///
/// # Errors
/// A device failure that is not a refusal of the path.
pub fn follow(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    p: &ReplayParams,
    arcs: &[f64],
    bounds: &ReplayBounds,
) -> Result<(Vec<ReplayReading>, Option<String>), ProcedureError> {
    let mut readings = Vec::new();
    let last = p.locations.len().saturating_sub(1);
    let mut from = 0;
    while from < last {
        let to = stretch_end(cell, p, from);
        if to > from
            && let Some(early) =
                follow_stretch(cell, ctx, p, arcs, bounds, (from, to), &mut readings)?
        {
            return Ok((readings, Some(early)));
        }
        if to >= last {
            break;
        }
        let next = to + 1;
        match super::replay::reconfigure_to(cell, ctx, &p.locations[next], p.speed_mm_s) {
            Ok(_) => ctx.emit(ProcedureEvent::Log {
                message: format!("re-configured before location {next}"),
            }),
            Err(ProcedureError::Stopped) => {
                return Ok((
                    readings,
                    Some(format!("stopped on the way to location {next}")),
                ));
            }
            Err(e) => {
                return Ok((
                    readings,
                    Some(format!(
                        "location {next} ({}) cannot be reached on the move nor by re-configuring: {e}",
                        p.locations[next]
                    )),
                ));
            }
        }
        from = next;
    }
    Ok((readings, None))
}

/// The last location the path on the move reaches from location `from`
/// (where the arm is) before the guard would refuse the straight way to the
/// next one — checked with the guard's own checks, nothing moved. The last
/// location of all without a guard (the path is then refused, if at all,
/// when it is sent).
fn stretch_end(cell: &mut Cell, p: &ReplayParams, from: usize) -> usize {
    let last = p.locations.len().saturating_sub(1);
    let Ok(state) = cell.robot.state() else {
        return last;
    };
    let Some(limits) = cell.robot.guard_limits() else {
        return last;
    };
    let checker = crate::backend::guard::Checker::new(cell.robot.model(), limits);
    match checker.check_waypoints(
        &p.locations[from + 1..],
        p.speed_mm_s,
        (state.tcp, state.joints),
        &state,
    ) {
        Ok(_) => last,
        Err((k, _)) => from + k,
    }
}

/// One stretch on the move, locations `from` (where the arm is) to `to`:
/// its readings judged and added to `readings`; `Some(why)` when it ended
/// early.
fn follow_stretch(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    p: &ReplayParams,
    arcs: &[f64],
    bounds: &ReplayBounds,
    (from, to): (usize, usize),
    readings: &mut Vec<ReplayReading>,
) -> Result<Option<String>, ProcedureError> {
    let req = PathRequest {
        waypoints: p.locations[from + 1..=to].to_vec(),
        speed_mm_s: p.speed_mm_s,
        blend_mm: BLEND_MM,
        basis: None,
    };
    if let Err(e) = cell.robot.path(&req) {
        return match e {
            crate::backend::devices::DeviceError::Refused(_)
            | crate::backend::devices::DeviceError::Unreachable(_) => {
                Ok(Some(format!("the path on the move is refused: {e}")))
            }
            e => Err(ProcedureError::device("starting the path on the move", e)),
        };
    }
    let mut track = PoseTrack::new();
    let mut pending: Vec<SeamReading> = Vec::new();
    let mut cursor = from;
    let mut quiet = 0;
    let mut early = None;
    while quiet < 20 {
        if let Err(e) = ctx.checkpoint() {
            early = Some(format!("{e} on the move"));
            break;
        }
        pending.push(cell.sensor.read().during("reading the sensor")?);
        let reports = cell
            .robot
            .path_reports()
            .during("reading the robot's position")?;
        for pose in reports.poses {
            track.push(pose);
        }
        if reports.progress.moving {
            quiet = 0;
        } else {
            quiet += 1;
        }
        let Some(last_t) = track.samples().last().map(|q| q.t_s) else {
            continue;
        };
        let mut later = Vec::new();
        for r in pending.drain(..) {
            let Some(stamp) = r.stamp_s else {
                return Err(ProcedureError::Invalid(
                    "the sensor does not stamp its readings: replay on the move needs it".into(),
                ));
            };
            let t = p.sensor_clock.controller_time_s(stamp);
            if t > last_t {
                later.push(r);
                continue;
            }
            let Ok(pose) = track.pose_at(t) else {
                continue;
            };
            let (index, arc_mm) = locate(&p.locations, arcs, cursor, &pose);
            cursor = index;
            let judged = ReplayReading::judged(index, arc_mm, &r, bounds);
            readings.push(judged);
            ctx.emit(ProcedureEvent::Replay {
                index,
                arc_mm,
                reading: r,
                pass: judged.pass,
            });
        }
        pending = later;
    }
    if early.is_some()
        && let Err(e) = cell.robot.stop()
    {
        ctx.emit(ProcedureEvent::Log {
            message: format!("stopping the continuous motion: {e}"),
        });
    }
    Ok(early)
}
