//! A caustic's ISO 11146 fit as data: what the focus calibration computes
//! (`crate::backend::focus::caustic`), the tool file stores and the reports show.

use serde::{Deserialize, Serialize};

/// The ISO 11146 fit of one caustic.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CausticFit {
    /// Scan position of the waist (mm).
    pub s0_mm: f64,
    /// Its 1σ (µm).
    pub s0_sigma_um: f64,
    /// World z of the commanded focus when the waist is in the plane (mm).
    pub z0_mm: f64,
    /// Waist diameter d0 (D4σ, µm).
    pub d0_um: f64,
    /// Full divergence angle Θ along the beam (mrad).
    pub theta_mrad: f64,
    /// Rayleigh length zR = d0 / Θ (mm).
    pub rayleigh_mm: f64,
    /// Beam quality M² = π·d0·Θ / (4λ).
    pub m2: f64,
    /// Planes used.
    pub planes: usize,
    /// Planes within one Rayleigh length of the waist.
    pub within_rayleigh: usize,
    /// χ² of the fit with its degrees of freedom.
    pub chi2: f64,
    /// Divergence along the scan `Θ_s = √C` (mrad = µm per mm): with s0 and
    /// d0 it gives the fitted diameter at any scan position.
    #[serde(default)]
    pub theta_scan_mrad: f64,
}

/// The caustic fitted along the analyzer's x and y separately (ISO 11146's
/// principal axes when the beam is aligned with them): an astigmatic beam has
/// its waists at different positions, or different M².
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CausticAxes {
    /// From the x diameters.
    pub x: CausticFit,
    /// From the y diameters.
    pub y: CausticFit,
}

impl CausticFit {
    /// The fitted diameter at scan position `s_mm`:
    /// `√(d0² + (Θ_s·(s − s0))²)` (µm).
    #[must_use]
    pub fn d_at_um(&self, s_mm: f64) -> f64 {
        self.d0_um.hypot(self.theta_scan_mrad * (s_mm - self.s0_mm))
    }
}

impl CausticAxes {
    /// The astigmatic waist separation z0x − z0y (mm).
    #[must_use]
    pub fn astigmatism_mm(&self) -> f64 {
        self.x.z0_mm - self.y.z0_mm
    }
}
