//! *Center on seam*: servo the TCP until the sensor reads ys = zs = ρs = 0
//! within tolerances (paper §3, "Test of the TCP calibration"; SPEC §2.1).
//!
//! Each step moves to `loc : trans(xs, ys, zs) : rx(ρs)` — the paper's
//! tracking step 3 — which puts the (real) TCP on the measured seam point with
//! its ys axis in the surface; the next reading checks it. With noise the
//! readings are averaged and the tolerances must sit above the noise of that
//! average.

use serde::{Deserialize, Serialize};

use super::cell::Cell;
use super::devices::{MoveRequest, SeamPoint};
use super::procedure::{During, ProcedureContext, ProcedureError, ProcedureEvent};
use crate::geometry::Location;

/// Parameters of center-on-seam.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CenterParams {
    /// Accept when |ys| and |zs| are below this (mm).
    pub tol_mm: f64,
    /// Accept when |ρs| is below this (deg).
    pub tol_rho_deg: f64,
    /// Readings averaged per check.
    pub samples: usize,
    /// Give up after this many corrections.
    pub max_steps: usize,
    /// TCP speed of the corrections (mm/s).
    pub speed_mm_s: f64,
    /// Correct ρs too (rotate about xs). Off for pure translations.
    pub correct_rho: bool,
}

impl Default for CenterParams {
    fn default() -> Self {
        Self {
            // Above the paper's 50 µm robot noise per move (≈ 2σ), which no
            // amount of sensor averaging removes.
            tol_mm: 0.1,
            tol_rho_deg: 2.0,
            samples: 16,
            max_steps: 12,
            speed_mm_s: 50.0,
            correct_rho: true,
        }
    }
}

/// Where center-on-seam ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Centered {
    /// The commanded TCP at the end (world).
    pub location: Location,
    /// The last (averaged) reading there.
    pub point: SeamPoint,
    /// Corrections made.
    pub steps: usize,
    /// Moves made: one per correction, more where one went through joint
    /// space.
    pub moves: usize,
}

/// Servo the active tool's TCP onto the seam.
///
/// # Errors
/// Seam lost, no convergence within `max_steps`, a refused or failed move,
/// STOP or abort.
pub fn center_on_seam(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    p: &CenterParams,
) -> Result<Centered, ProcedureError> {
    let mut loc = cell
        .robot
        .state()
        .during("reading the robot's location")?
        .tcp;
    // Moves beyond one per correction (a joint-space way has several).
    let mut extra_moves = 0;
    for step in 0..=p.max_steps {
        ctx.checkpoint()?;
        let (reading, point) = read_at(cell, ctx, p, "center on seam", loc)?;
        let Some(point) = point else {
            return Err(ProcedureError::SeamLost {
                during: format!("while centering on the seam (step {step})"),
            });
        };
        let rho_ok = !p.correct_rho || point.rho_deg.abs() <= p.tol_rho_deg;
        if point.ys_mm.abs() <= p.tol_mm && point.zs_mm.abs() <= p.tol_mm && rho_ok {
            return Ok(Centered {
                location: loc,
                point,
                steps: step,
                moves: step + extra_moves,
            });
        }
        if step == p.max_steps {
            break;
        }
        let rho = if p.correct_rho { point.rho_deg } else { 0.0 };
        let target =
            loc * Location::translation(point.xs_mm, point.ys_mm, point.zs_mm) * Location::rx(rho);
        ctx.checkpoint()?;
        match cell
            .robot
            .move_to(&MoveRequest::guided(target, p.speed_mm_s, reading))
        {
            Ok(_) => {}
            // The straight correction passes the wrist singularity (J4 and
            // J6 would swap by tens of degrees over a millimetre: seed 1's
            // placement 254 of 500): the same pose by a planned joint-space
            // way instead, on the same valid reading.
            Err(
                e @ super::devices::DeviceError::Refused(
                    super::guard::SafetyError::ConfigurationChange { .. },
                ),
            ) => {
                let state = cell.robot.state().during("reading the robot's joints")?;
                let flange = target * state.tool.inverse();
                let model = cell.robot.model().clone();
                let Some(q) =
                    crate::geometry::posture::best_solution(&model, &flange, &state.joints)
                else {
                    return Err::<Centered, _>(e).during("centering on the seam");
                };
                let params = super::motion::TransferParams::automatic(p.speed_mm_s);
                let r =
                    super::motion::transfer(cell, ctx, &target, &q, &params, "the centred pose")?;
                extra_moves += r.moves.saturating_sub(1);
            }
            // STOP and the rest as every move reports them.
            Err(e) => return Err::<Centered, _>(e).during("centering on the seam"),
        }
        loc = target;
    }
    Err(ProcedureError::Failed(format!(
        "center on seam did not settle within {} corrections (tolerance {} mm, {}°): the seam may be noisier than the tolerance allows",
        p.max_steps, p.tol_mm, p.tol_rho_deg
    )))
}

/// One averaged reading with the TCP at `tcp`, emitted as `label`, and its
/// point when valid.
fn read_at(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    p: &CenterParams,
    label: &str,
    tcp: Location,
) -> Result<(crate::backend::devices::SeamReading, Option<SeamPoint>), ProcedureError> {
    let reading = cell
        .sensor
        .read_averaged(p.samples)
        .during("reading the sensor")?;
    ctx.emit(ProcedureEvent::Reading {
        label: label.to_owned(),
        tcp,
        reading,
    });
    Ok((reading, reading.point.filter(SeamPoint::is_finite)))
}

/// Where [`align_with_seam`] left the TCP.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aligned {
    /// Centred on the seam, xs along it (world).
    pub location: Location,
    /// The turn about zs made in all (deg).
    pub yaw_deg: f64,
    /// Moves made.
    pub moves: usize,
}

/// How far each side along xs the seam's direction is measured (mm).
pub const ALIGN_REACH_MM: f64 = 10.0;
/// Below this the seam's direction is taken as found (deg).
const ALIGN_TOL_DEG: f64 = 0.5;

/// Turn the TCP about zs until xs runs along the seam, and centre it there.
/// One reading cannot see the seam's direction in the sensor's plane (ρs is
/// the surface's tilt about xs), so it is measured: at ±`ALIGN_REACH_MM`
/// along xs the seam's ys differs by `2·d·tan ψ`, ψ the seam's angle from
/// xs; the TCP turns by ψ and centres again, until |ψ| < 0.5°. An operator
/// who jogged the sensor to the seam with a yaw of up to 30° (issue 23,
/// `--from-here`) starts the calibration with xs along the seam, as SPEC
/// §2.1's procedure assumes.
///
/// # Errors
/// As [`center_on_seam`]; seam lost at either side.
pub fn align_with_seam(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    p: &CenterParams,
) -> Result<Aligned, ProcedureError> {
    let mut c = center_on_seam(cell, ctx, p)?;
    let mut moves = c.moves;
    let mut yaw_deg = 0.0;
    for _ in 0..4 {
        let mut ys = [0.0; 2];
        for (k, side) in [1.0, -1.0].into_iter().enumerate() {
            let at = c.location * Location::translation(side * ALIGN_REACH_MM, 0.0, 0.0);
            ctx.checkpoint()?;
            cell.robot
                .move_to(&MoveRequest::linear(at, p.speed_mm_s))
                .during("measuring the seam's direction")?;
            moves += 1;
            ys[k] = read_at(cell, ctx, p, "align with the seam", at)?
                .1
                .ok_or_else(|| ProcedureError::SeamLost {
                    during: format!(
                        "measuring the seam's direction {ALIGN_REACH_MM:.0} mm along xs: turn the sensor so that xs runs along the seam"
                    ),
                })?
                .ys_mm;
        }
        let psi_deg = (ys[0] - ys[1]).atan2(2.0 * ALIGN_REACH_MM).to_degrees();
        let turned = c.location * Location::rz(psi_deg);
        ctx.checkpoint()?;
        cell.robot
            .move_to(&MoveRequest::linear(turned, p.speed_mm_s))
            .during("turning xs along the seam")?;
        moves += 1;
        yaw_deg += psi_deg;
        c = center_on_seam(cell, ctx, p)?;
        moves += c.moves;
        if psi_deg.abs() < ALIGN_TOL_DEG {
            break;
        }
    }
    Ok(Aligned {
        location: c.location,
        yaw_deg,
        moves,
    })
}
