//! Laser safety inside the procedure. The high-power laser is armed only
//! after the operator confirmed it (stating the power), only at a power the
//! beam analyzer is rated for and the source can give, and fired only in
//! pulses of bounded length, one per measurement, within a total budget;
//! the pulse is over before the robot moves again. Any error — abort, a
//! fault, a lost link — goes through `procedure::run_safely`, which switches
//! the laser off before anything else happens.

use serde::Serialize;

use crate::backend::cell::Cell;
use crate::backend::devices::{BeamMeasurement, LaserState};
use crate::backend::procedure::{
    ConfirmKind, ConfirmRequest, During, ProcedureContext, ProcedureError,
};

/// The limits of one procedure's use of the laser.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LaserLimits {
    /// Power of every pulse (W).
    pub power_w: f64,
    /// Length of every pulse (s): one analyzer frame and a margin.
    pub pulse_s: f64,
    /// The most emission time the procedure may use in total (s).
    pub max_on_s: f64,
}

/// An armed laser with its accounting.
#[derive(Debug)]
pub struct LaserSession {
    limits: LaserLimits,
    /// Emission time used (s).
    pub on_s: f64,
    /// Pulses fired.
    pub pulses: usize,
}

impl LaserSession {
    /// Check the limits against the analyzer and the source, ask the operator
    /// (`ConfirmKind::ArmLaser`, stating the power), then arm.
    ///
    /// # Errors
    /// No laser or analyzer, a power above either rating, a pulse that is not
    /// positive, the operator declining, STOP or abort, a failing arm.
    pub fn arm(
        cell: &mut Cell,
        ctx: &mut dyn ProcedureContext,
        limits: LaserLimits,
    ) -> Result<Self, ProcedureError> {
        let rated_w = cell
            .analyzer()
            .during("checking the beam analyzer")?
            .info()
            .rated_power_w;
        let max_w = cell.laser().during("checking the laser")?.max_power_w();
        if !(limits.power_w > 0.0 && limits.power_w <= rated_w) {
            return Err(ProcedureError::Invalid(format!(
                "laser power {} W: the beam analyzer is rated for {rated_w} W",
                limits.power_w
            )));
        }
        if limits.power_w > max_w {
            return Err(ProcedureError::Invalid(format!(
                "laser power {} W: the source gives at most {max_w} W",
                limits.power_w
            )));
        }
        if !(limits.pulse_s > 0.0 && limits.pulse_s <= 1.0) {
            return Err(ProcedureError::Invalid(format!(
                "pulse length {} s: expected 0 < t ≤ 1 s",
                limits.pulse_s
            )));
        }
        ctx.confirm(ConfirmRequest {
            kind: ConfirmKind::ArmLaser,
            message: format!(
                "Arm the laser: pulses of {:.0} W for {:.2} s each into the beam analyzer (rated {:.0} W), at most {:.0} s in total. Laser safety: enclosure closed, eyewear on.",
                limits.power_w, limits.pulse_s, rated_w, limits.max_on_s
            ),
        })?;
        ctx.checkpoint()?;
        cell.laser()
            .during("arming the laser")?
            .arm()
            .during("arming the laser")?;
        Ok(Self {
            limits,
            on_s: 0.0,
            pulses: 0,
        })
    }

    /// One pulse and the analyzer's measurement during it; returns once the
    /// pulse is over.
    ///
    /// # Errors
    /// The budget used up, STOP or abort, a laser or analyzer failure
    /// (no beam, saturated, beam outside the area, link lost).
    pub fn shot(
        &mut self,
        cell: &mut Cell,
        ctx: &mut dyn ProcedureContext,
        what: &str,
    ) -> Result<BeamMeasurement, ProcedureError> {
        ctx.checkpoint()?;
        if self.on_s + self.limits.pulse_s > self.limits.max_on_s + 1e-9 {
            return Err(ProcedureError::Failed(format!(
                "laser budget: {:.1} s used of {:.1} s before {what}",
                self.on_s, self.limits.max_on_s
            )));
        }
        cell.laser()
            .during("firing the laser")?
            .fire(self.limits.power_w, self.limits.pulse_s)
            .during(&format!("firing the laser at {what}"))?;
        self.on_s += self.limits.pulse_s;
        self.pulses += 1;
        let m = cell
            .analyzer()
            .during("measuring the beam")?
            .measure()
            .during(&format!("measuring the beam at {what}"))?;
        // Let the pulse end before anything moves.
        let state = cell
            .laser()
            .during("reading the laser")?
            .state()
            .during("reading the laser")?;
        if let LaserState::Firing { remaining_s, .. } = state {
            cell.clock
                .wait(remaining_s.clamp(0.0, self.limits.pulse_s), &cell.stop);
        }
        let stopped = cell.stop.is_raised();
        let laser = cell.laser().during("reading the laser")?;
        if stopped {
            laser.off().during("switching the laser off")?;
            return Err(ProcedureError::Stopped);
        }
        if matches!(
            laser.state().during("reading the laser")?,
            LaserState::Firing { .. }
        ) {
            laser.off().during("switching the laser off")?;
            return Err(ProcedureError::Failed(format!(
                "the laser was still emitting after its {:.2} s pulse at {what}; switched off",
                self.limits.pulse_s
            )));
        }
        let finite = [m.d4s_x_um, m.d4s_y_um, m.centroid_x_mm, m.centroid_y_mm]
            .iter()
            .all(|v| v.is_finite());
        if !finite || !(m.d4s_x_um > 0.0 && m.d4s_y_um > 0.0) {
            return Err(ProcedureError::Failed(format!(
                "the beam analyzer gave an invalid measurement at {what}: {m:?}"
            )));
        }
        Ok(m)
    }
}
