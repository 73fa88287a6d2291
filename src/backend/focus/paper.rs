//! The paper's laser-focus calibration (end of §3): the beam analyzer's
//! measurement plane replaces plane S, the focus is the waist of the
//! caustic, L0, L+, L− by the move method (the scan position of the fitted
//! waist, not the smallest sample), at 0, ±θ about yA (Vx, Vz) and ±θ about
//! xA (Vy, Vz) — eq. 3 and its equivalent, the same functions as the sensor
//! calibration — then compose (eq. 4) and iterate with the same loop.
//! Both sets give Vz to second order with equal weight; their mean is used.

use super::scan::{Caustic, CausticSpec, ScanCtx, caustic, distance_mm, distance_sigma_mm};
use crate::backend::cell::Cell;
use crate::backend::procedure::{Axis, ProcedureContext, ProcedureError, ProcedureEvent};
use crate::backend::tcp::components::v_from_distances;
use crate::backend::tcp::error_table::propagate;
use crate::backend::tcp::iteration::{Iterated, StepResult, StopRule, iterate};
use crate::backend::tcp::measure::pose_label;
use crate::geometry::Location;

/// V (mm) from `[L0, L+y, L−y, L+x, L−x]`: Vx from yA, Vy from xA, Vz the
/// mean of both (NaN where a formula gives nothing).
#[must_use]
pub fn v_of_distances(theta_deg: [f64; 2], l: &[f64]) -> Vec<f64> {
    let y = v_from_distances(Axis::Y, theta_deg[1], [l[0], l[1], l[2]]);
    let x = v_from_distances(Axis::X, theta_deg[0], [l[0], l[3], l[4]]);
    let z = match (y[2], x[2]) {
        (Some(a), Some(b)) => 0.5 * (a + b),
        _ => f64::NAN,
    };
    vec![y[0].unwrap_or(f64::NAN), x[1].unwrap_or(f64::NAN), z]
}

/// Run the paper's procedure around `start` (the assumed focus over the
/// analyzer, as the operator put it).
///
/// # Errors
/// STOP, abort, a refused move, a laser or analyzer failure, no waist,
/// no convergence.
pub fn run(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    sc: &mut ScanCtx<'_>,
    start: &Location,
    assumed: &Location,
    theta_deg: [f64; 2],
    stop: &StopRule,
) -> Result<Iterated<Vec<Caustic>>, ProcedureError> {
    let plane = sc.plane;
    let e = start.z_axis();
    let mut expect: Option<(f64, f64)> = None;
    iterate(cell, ctx, assumed, stop, |cell, ctx, index, _tool| {
        sc.motion.resync(cell)?;
        let mut caustics: Vec<Caustic> = Vec::with_capacity(5);
        let plan = [
            (Axis::Y, 0.0),
            (Axis::Y, theta_deg[1]),
            (Axis::Y, -theta_deg[1]),
            (Axis::X, theta_deg[0]),
            (Axis::X, -theta_deg[0]),
        ];
        for (k, (axis, angle)) in plan.into_iter().enumerate() {
            ctx.emit(ProcedureEvent::Progress {
                fraction: ((index - 1) * 5 + k) as f64 / (stop.max_iterations * 5) as f64,
                message: format!("iteration {index}: caustic at {}", pose_label(axis, angle)),
            });
            let mut angles = [0.0; 3];
            angles[axis.index()] = angle;
            let spec = CausticSpec {
                base: *start * axis.rotation(angle),
                orientation: pose_label(axis, angle),
                angles_deg: angles,
                iteration: index,
                expect: if k == 0 {
                    expect
                } else {
                    Some((caustics[0].fit.s0_mm, caustics[0].fit.rayleigh_mm))
                },
            };
            caustics.push(caustic(cell, ctx, sc, &spec)?);
        }
        sc.motion.move_to(cell, ctx, start, "the start pose")?;
        let l: Vec<f64> = caustics
            .iter()
            .map(|c| distance_mm(c, &plane, &e))
            .collect();
        let sl: Vec<f64> = caustics
            .iter()
            .map(|c| distance_sigma_mm(c, &plane, &e))
            .collect();
        let v = v_of_distances(theta_deg, &l);
        let f = |m: &[f64]| v_of_distances(theta_deg, m);
        let sigma = propagate(&f, &l, &sl);
        if v.iter().any(|x| !x.is_finite()) {
            return Err(ProcedureError::Failed(format!(
                "the caustics gave no finite V ({v:?})"
            )));
        }
        expect = Some((caustics[0].fit.s0_mm, caustics[0].fit.rayleigh_mm));
        Ok(StepResult {
            v_mm: [v[0], v[1], v[2]],
            sigma_mm: std::array::from_fn(|i| sigma[i].unwrap_or(f64::NAN)),
            detail: caustics,
        })
    })
}
