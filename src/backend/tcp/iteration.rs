//! The paper's iteration (§3): determine V, compose the tool (eq. 4), repeat
//! until every |Vi| < `ε_stop` or a maximum number of iterations, keeping the
//! whole history. Shared by the sensor and the laser-focus calibrations.
//!
//! With noise a correction can never fall below its own scatter, so a
//! component also counts as settled when |Vi| is below `noise_floor_sigmas`
//! times its predicted σ (0 switches that off and leaves the paper's rule).

use serde::{Deserialize, Serialize};

use super::components::compose;
use crate::backend::cell::Cell;
use crate::backend::procedure::{During, ProcedureContext, ProcedureError, ProcedureEvent};
use crate::geometry::Location;

/// When the iteration stops.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StopRule {
    /// Stop when every |Vi| is below this (µm).
    pub eps_stop_um: f64,
    /// … or below this many predicted σ of that component (0: paper's rule only).
    pub noise_floor_sigmas: f64,
    /// Give up after this many iterations.
    pub max_iterations: usize,
}

impl StopRule {
    /// The threshold for component `i` given its predicted σ (µm).
    #[must_use]
    pub fn threshold_um(&self, sigma_um: f64) -> f64 {
        self.eps_stop_um.max(self.noise_floor_sigmas * sigma_um)
    }
}

/// What one iteration determined.
#[derive(Clone, Debug, PartialEq)]
pub struct StepResult<D> {
    /// The correction V (mm, in the tool's frame).
    pub v_mm: [f64; 3],
    /// Its predicted 1σ (mm).
    pub sigma_mm: [f64; 3],
    /// Whatever the caller wants to keep (the rotation sets, the caustics).
    pub detail: D,
}

/// One iteration of the history.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IterationRecord<D> {
    /// 1-based.
    pub index: usize,
    /// The tool it measured with (`[x, y, z, yaw, pitch, roll]`).
    pub tool: [f64; 6],
    /// The correction V (µm).
    #[serde(rename = "V_um")]
    pub v_um: [f64; 3],
    /// Its predicted 1σ (µm).
    pub sigma_um: [f64; 3],
    /// Every |Vi| below its threshold?
    pub settled: bool,
    /// The measurements behind it.
    pub detail: D,
}

/// The iteration's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Iterated<D> {
    /// The calibrated tool (the last V composed in).
    pub tool: Location,
    /// Every iteration.
    pub history: Vec<IterationRecord<D>>,
}

/// Run the iteration from `start_tool`. Each pass makes the current tool the
/// robot's active tool, calls `step`, composes its V into the tool (eq. 4)
/// and emits [`ProcedureEvent::Iteration`].
///
/// # Errors
/// Whatever `step` returns, or [`ProcedureError::NoConvergence`] after
/// `max_iterations` — the whole history is logged first.
pub fn iterate<D>(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    start_tool: &Location,
    rule: &StopRule,
    mut step: impl FnMut(
        &mut Cell,
        &mut dyn ProcedureContext,
        usize,
        &Location,
    ) -> Result<StepResult<D>, ProcedureError>,
) -> Result<Iterated<D>, ProcedureError> {
    if rule.max_iterations == 0 {
        return Err(ProcedureError::Invalid(
            "at least one iteration is needed".into(),
        ));
    }
    let mut tool = *start_tool;
    let mut history: Vec<IterationRecord<D>> = Vec::new();
    for index in 1..=rule.max_iterations {
        ctx.checkpoint()?;
        cell.robot
            .set_tool(&tool)
            .during("setting the tool to measure with")?;
        let r = step(cell, ctx, index, &tool)?;
        let v_um = r.v_mm.map(|v| v * 1e3);
        let sigma_um = r.sigma_mm.map(|s| s * 1e3);
        let settled = (0..3).all(|i| v_um[i].abs() < rule.threshold_um(sigma_um[i]));
        ctx.emit(ProcedureEvent::Iteration { index, v_um });
        history.push(IterationRecord {
            index,
            tool: tool.to_array(),
            v_um,
            sigma_um,
            settled,
            detail: r.detail,
        });
        tool = compose(&tool, r.v_mm);
        if settled {
            return Ok(Iterated { tool, history });
        }
    }
    let lines: Vec<String> = history
        .iter()
        .map(|h| {
            format!(
                "  iteration {}: V = ({:.1}, {:.1}, {:.1}) µm",
                h.index, h.v_um[0], h.v_um[1], h.v_um[2]
            )
        })
        .collect();
    ctx.emit(ProcedureEvent::Log {
        message: format!(
            "no convergence after {} iterations (stop at {:.1} µm):\n{}",
            rule.max_iterations,
            rule.eps_stop_um,
            lines.join("\n")
        ),
    });
    let last = history.last().map_or([0.0; 3], |h| h.v_um);
    Err(ProcedureError::NoConvergence {
        iterations: rule.max_iterations,
        last_v_um: last,
        eps_um: rule.eps_stop_um,
    })
}
