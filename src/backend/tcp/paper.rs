//! The paper's procedure (§3): per component the rotation axis and method
//! with the least predicted error (by Table 1 as the geometry gives it),
//! eq. 3 and its equivalents, compose (eq. 4), iterate.
//!
//! Each iteration: move the current assumed TCP to the last centred pose,
//! center on the seam, then measure the rotation sets the choice needs —
//! with the defaults xA by the move method (Vy), yA by the measure method
//! (Vz) and zA by the measure method (Vx).

use serde::{Deserialize, Serialize};

use super::components::LMethod;
use super::error_table::{
    ErrorModel, ErrorRow, ErrorTableParams, best_rows, error_row, error_table,
};
use super::iteration::{Iterated, StepResult, StopRule, iterate};
use super::measure::{
    MeasureSettings, Motion, RotationSet, SetSpec, pose_out_of_reach, rotation_set,
};
use crate::backend::cell::Cell;
use crate::backend::center::{CenterParams, center_on_seam};
use crate::backend::procedure::{Axis, ProcedureContext, ProcedureError, ProcedureEvent};
use crate::geometry::Location;

/// Which rotation and method gives each component.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ComponentChoice {
    /// The component.
    pub component: Axis,
    /// The axis rotated about.
    pub axis: Axis,
    /// The method.
    pub method: LMethod,
}

/// The paper method's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct PaperSettings {
    /// θ about xA, yA, zA (deg).
    pub theta_deg: [f64; 3],
    /// Robot and sensor errors for the choice and the prediction (µm).
    pub robot_um: f64,
    /// Sensor error (µm).
    pub sensor_um: f64,
    /// Measurement settings.
    pub measure: MeasureSettings,
    /// Centering.
    pub center: CenterParams,
    /// When to stop.
    pub stop: StopRule,
}

/// The choice per component and the table it was made on.
#[must_use]
pub fn choose(s: &PaperSettings) -> (Vec<ErrorRow>, [ComponentChoice; 3]) {
    let table = error_table(&ErrorTableParams {
        alpha_deg: s.measure.alpha_deg,
        theta_deg: s.theta_deg,
        robot_um: s.robot_um,
        sensor_um: s.sensor_um,
        samples: 1,
        xs_term: false,
        model: ErrorModel::Paper,
    });
    let best = best_rows(&table);
    let choice = std::array::from_fn(|i| {
        let r = best[i].unwrap_or(ErrorRow {
            axis: Axis::Y,
            method: LMethod::Measure,
            theta_deg: 0.0,
            d_vx_um: None,
            d_vy_um: None,
            d_vz_um: None,
        });
        ComponentChoice {
            component: Axis::ALL[i],
            axis: r.axis,
            method: r.method,
        }
    });
    (table, choice)
}

/// The σ (mm) the chosen sets give each component: eq. 7 with the robot's
/// and the sensor's errors where they really act ([`ErrorModel::Separate`]).
#[must_use]
pub fn predicted_sigma_mm(s: &PaperSettings, choice: &[ComponentChoice; 3]) -> [f64; 3] {
    let p = ErrorTableParams {
        alpha_deg: s.measure.alpha_deg,
        theta_deg: s.theta_deg,
        robot_um: s.robot_um,
        sensor_um: s.sensor_um,
        samples: s.measure.samples,
        xs_term: s.measure.xs_term,
        model: ErrorModel::Separate,
    };
    std::array::from_fn(|i| {
        error_row(&p, choice[i].axis, choice[i].method).errors_um()[i].unwrap_or(f64::NAN) * 1e-3
    })
}

/// Steps a tilt narrows by where this iteration's pose set is out of reach (deg).
pub const NARROW_STEP_DEG: f64 = 2.0;
/// The narrowest tilt, as a share of the planned one: the pre-flight's floor.
pub const NARROWEST_SHARE: f64 = 0.5;

/// A rotation set at ±`theta_deg` about `axis`, narrowed by
/// [`NARROW_STEP_DEG`] (down to [`NARROWEST_SHARE`] of it) where a pose is
/// out of reach. The pre-flight plans the start's pose set, where the first
/// centring will put it and 3 mm around; this iteration's centred pose can
/// still be turned a degree or two more (the centring's ρs noise, a new
/// tool): at the edge of reach that left a tilt 1–4 mm out of reach part way
/// (seed 1, placements 57, 92, 258, 422, 491 of 500). Eq. 3 takes the angle
/// used: each iteration measures its sets afresh.
fn narrowing(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    motion: &mut Motion,
    base: &Location,
    planned: SetSpec,
    measure: &MeasureSettings,
) -> Result<RotationSet, ProcedureError> {
    let mut spec = planned;
    loop {
        match rotation_set(cell, ctx, motion, base, spec, measure) {
            Err(e)
                if pose_out_of_reach(&e)
                    && spec.theta_deg - NARROW_STEP_DEG
                        >= NARROWEST_SHARE * planned.theta_deg - 1e-9 =>
            {
                spec.theta_deg -= NARROW_STEP_DEG;
                ctx.emit(ProcedureEvent::Log {
                    message: format!(
                        "rotations about {}A narrowed to ±{:.0}° in this iteration: {e}",
                        spec.axis.name(),
                        spec.theta_deg
                    ),
                });
                motion.resync(cell)?;
                motion.move_to(cell, ctx, base, "the centred pose")?;
            }
            other => return other,
        }
    }
}

/// Run the paper's procedure from the robot's current pose with `assumed` as
/// the first tool.
///
/// # Errors
/// STOP, abort, seam lost, a refused move, a search that does not settle,
/// no convergence.
pub fn run(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    motion: &mut Motion,
    assumed: &Location,
    s: &PaperSettings,
) -> Result<(Iterated<Vec<RotationSet>>, [ComponentChoice; 3]), ProcedureError> {
    let (_, choice) = choose(s);
    let sigma_mm = predicted_sigma_mm(s, &choice);
    // The distinct sets to measure.
    let mut sets: Vec<(Axis, LMethod)> = Vec::new();
    for c in &choice {
        if !sets.contains(&(c.axis, c.method)) {
            sets.push((c.axis, c.method));
        }
    }
    sets.sort_by_key(|(axis, m)| (*m == LMethod::Measure, axis.index()));
    let mut base = motion.at;
    let it = iterate(cell, ctx, assumed, &s.stop, |cell, ctx, index, _tool| {
        motion.resync(cell)?;
        ctx.emit(ProcedureEvent::Progress {
            fraction: (index - 1) as f64 / s.stop.max_iterations as f64,
            message: format!("iteration {index}: center on seam"),
        });
        motion.move_to(cell, ctx, &base, "the seam")?;
        let c = center_on_seam(cell, ctx, &s.center)?;
        motion.moves += c.moves;
        motion.readings += (c.steps + 1) * s.center.samples;
        motion.at = c.location;
        base = c.location;
        let mut done: Vec<RotationSet> = Vec::with_capacity(sets.len());
        for &(axis, method) in &sets {
            ctx.emit(ProcedureEvent::Progress {
                fraction: (index - 1) as f64 / s.stop.max_iterations as f64,
                message: format!(
                    "iteration {index}: rotations about {}A, {} method",
                    axis.name(),
                    method.name()
                ),
            });
            let spec = SetSpec {
                axis,
                method,
                theta_deg: s.theta_deg[axis.index()],
            };
            done.push(narrowing(cell, ctx, motion, &base, spec, &s.measure)?);
        }
        motion.move_to(cell, ctx, &base, "the centred pose")?;
        let v_mm: [f64; 3] = std::array::from_fn(|i| {
            done.iter()
                .find(|r| r.axis == choice[i].axis && r.method == choice[i].method)
                .and_then(|r| r.v_mm[i])
                .unwrap_or(f64::NAN)
        });
        if v_mm.iter().any(|v| !v.is_finite()) {
            return Err(ProcedureError::Failed(format!(
                "the rotation sets gave no finite V ({v_mm:?})"
            )));
        }
        Ok(StepResult {
            v_mm,
            sigma_mm,
            detail: done,
        })
    })?;
    Ok((it, choice))
}
