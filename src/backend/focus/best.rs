//! The best laser-focus calibration: caustics at more orientations of the
//! assumed focus — turned about the beam (±120°) and tilted about xA and yA
//! — and one weighted least-squares estimate ([`crate::backend::tcp::lsq`])
//! of V from every caustic's waist position s0 *and* its centroid where the
//! waist crosses the plane. The centroid is first-order sensitive to the
//! focus's lateral offset (turning about the beam draws a circle of radius
//! |Vxy|) and, on the tilted caustics, to Vz (`2·Vz·sin θ` between ±θ),
//! where the waist positions see Vz only to second order.
//!
//! Unknowns: V, and as nuisances the analyzer plane's height h along its
//! normal and its centre (cx, cy) in the plane — the analyzer need not be
//! where the layout says to the micrometre.

use nalgebra::{DMatrix, Vector3};
use serde::Serialize;

use super::scan::Caustic;
use crate::backend::tcp::lsq::{self, FitOptions, LsqError};
use crate::geometry::Location;

/// The estimate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FocusEstimate {
    /// V (mm, tool frame).
    pub v_mm: [f64; 3],
    /// Its covariance (µm²).
    pub cov_v_um2: [[f64; 3]; 3],
    /// Its 1σ (µm).
    pub sigma_um: [f64; 3],
    /// The analyzer plane's offset along its normal (mm).
    pub plane_offset_mm: f64,
    /// The analyzer's centre in its plane (mm).
    pub center_mm: [f64; 2],
    /// χ² and its degrees of freedom.
    pub chi2: f64,
    /// Degrees of freedom.
    pub dof: usize,
    /// Residuals per caustic: s0 (µm) and the centroid (µm).
    pub residuals_um: Vec<[f64; 3]>,
}

/// The model's (s0, cx, cy) for the caustic at `base` with parameters
/// `p` = [V, h, cx, cy].
fn predict(base: &Location, plane: &Location, p: &[f64]) -> [f64; 3] {
    let n = plane.z_axis();
    let z = Vector3::z();
    let f0 = base.transform_point(&Vector3::new(p[0], p[1], p[2]));
    let origin = plane.position() + n * p[3];
    let s0 = (origin - f0).dot(&n) / z.dot(&n);
    let at = f0 + z * s0 - plane.position();
    [
        s0,
        at.dot(&plane.x_axis()) - p[4],
        at.dot(&plane.y_axis()) - p[5],
    ]
}

/// Estimate V from the caustics (each at its own orientation `base`).
///
/// # Errors
/// Too few caustics or orientations that do not determine V.
pub fn estimate(caustics: &[Caustic], plane: &Location) -> Result<FocusEstimate, LsqError> {
    let y: Vec<f64> = caustics
        .iter()
        .flat_map(|c| [c.fit.s0_mm, c.centroid_mm[0], c.centroid_mm[1]])
        .collect();
    let blocks: Vec<DMatrix<f64>> = caustics
        .iter()
        .map(|c| {
            // The centroid is read off its line at the fitted s0, so an error
            // of s0 moves it along the line's slope.
            let v = (c.fit.s0_sigma_um * 1e-3).powi(2).max(1e-12);
            let [sx, sy] = c.centroid_slope;
            let [ex, ey] = c.centroid_sigma_um.map(|s| (s * 1e-3).powi(2).max(1e-12));
            DMatrix::from_row_slice(
                3,
                3,
                &[
                    v,
                    sx * v,
                    sy * v,
                    sx * v,
                    ex + sx * sx * v,
                    sx * sy * v,
                    sy * v,
                    sx * sy * v,
                    ey + sy * sy * v,
                ],
            )
        })
        .collect();
    let w = lsq::whitening(&blocks)?;
    let f = |p: &[f64]| -> Vec<f64> {
        caustics
            .iter()
            .flat_map(|c| predict(&c.base, plane, p))
            .collect()
    };
    let mut opt = FitOptions::uniform(6, 1e-4);
    opt.tolerance = 1e-4;
    let fit = lsq::fit(&f, &y, &w, &[0.0; 6], &opt)?;
    let residuals_um = caustics
        .iter()
        .map(|c| {
            let m = predict(&c.base, plane, &fit.p);
            [
                (c.fit.s0_mm - m[0]) * 1e3,
                (c.centroid_mm[0] - m[1]) * 1e3,
                (c.centroid_mm[1] - m[2]) * 1e3,
            ]
        })
        .collect();
    Ok(FocusEstimate {
        v_mm: [fit.p[0], fit.p[1], fit.p[2]],
        cov_v_um2: std::array::from_fn(|i| std::array::from_fn(|j| fit.cov[(i, j)] * 1e6)),
        sigma_um: [0, 1, 2].map(|i| fit.sigma(i) * 1e3),
        plane_offset_mm: fit.p[3],
        center_mm: [fit.p[4], fit.p[5]],
        chi2: fit.chi2,
        dof: fit.dof,
        residuals_um,
    })
}
