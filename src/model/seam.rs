//! The seam as the sensor and the taught path speak of it: a seam point in
//! the sensor frame (SPEC §1), and why teaching ended.

use serde::{Deserialize, Serialize};

use crate::geometry::Location;

/// A seam position measured by the sensor, in the sensor frame (SPEC §1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeamPoint {
    /// Along the seam; computed as zs / tan α by the controller (mm).
    pub xs_mm: f64,
    /// Across the seam (mm).
    pub ys_mm: f64,
    /// Toward the product, along the sensor's optical axis (mm).
    pub zs_mm: f64,
    /// Rotation about xs between ys and the product surface (deg); after
    /// `loc : rx(ρs)` the sensor reads 0.
    pub rho_deg: f64,
}

impl SeamPoint {
    /// The seam point as a location in the sensor frame:
    /// `trans(xs, ys, zs) : rx(ρs)` (the paper's tracking step 3).
    #[must_use]
    pub fn as_location(&self) -> Location {
        Location::translation(self.xs_mm, self.ys_mm, self.zs_mm) * Location::rx(self.rho_deg)
    }

    /// Every number finite?
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.xs_mm.is_finite()
            && self.ys_mm.is_finite()
            && self.zs_mm.is_finite()
            && self.rho_deg.is_finite()
    }
}

/// Why teaching ended (every one of them keeps what was taught).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TeachEnd {
    /// The sensor lost the seam: its end, or a gap in it.
    SeamLost,
    /// The length limit was reached.
    LengthLimit,
    /// The operator pressed STOP.
    Stopped,
    /// The operator aborted.
    Aborted,
    /// The next location cannot be reached: out of reach, a joint limit, or
    /// beyond the guard's limits for automatic motion.
    Unreachable,
    /// The journal could not be written; teaching stopped so that nothing
    /// taught goes unrecorded.
    JournalFailed,
}

impl TeachEnd {
    /// A short phrase for reports.
    #[must_use]
    pub fn describe(self) -> &'static str {
        match self {
            TeachEnd::SeamLost => "seam lost (end of the seam, or a gap)",
            TeachEnd::LengthLimit => "length limit reached",
            TeachEnd::Stopped => "stopped by the operator",
            TeachEnd::Aborted => "aborted by the operator",
            TeachEnd::Unreachable => "the next location cannot be reached",
            TeachEnd::JournalFailed => "the journal could not be written",
        }
    }
}
