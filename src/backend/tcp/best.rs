//! The best method: one weighted least-squares estimate of V from every ys
//! and zs reading over a planned pose set, with the seam's line as nuisance
//! unknowns (its lateral position, its height — the plate's — and its two
//! direction slopes, so a plate placed off-axis and tilted costs nothing).
//!
//! Each pose's two readings share the robot's positioning error, so their
//! covariance is `Δs²/n·I + Δr²·G·Gᵀ` (G: how ys, zs move with the TCP); the
//! estimate whitens with it and reports the covariance of V. A pose whose
//! whitened residual is improbably large (χ² with 2 degrees of freedom
//! beyond `reject_chi2`) is flagged as a bad measurement and left out.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::lsq::{self, FitOptions, LsqError};
use super::measure::Observation;
use super::planner::{NoiseModel, UNKNOWNS, predict, reading_covariance};
use crate::geometry::Location;

/// A pose left out as a bad measurement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Flagged {
    /// Index of the pose in the observation list.
    pub index: usize,
    /// Its whitened residual norm² (χ², 2 degrees of freedom).
    pub chi2: f64,
    /// Its residual (ys, zs) against the final estimate (µm).
    pub residual_um: [f64; 2],
}

/// The least-squares estimate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BestEstimate {
    /// V (mm, tool frame).
    pub v_mm: [f64; 3],
    /// Covariance of V (µm²).
    pub cov_v_um2: [[f64; 3]; 3],
    /// 1σ of V (µm).
    pub sigma_um: [f64; 3],
    /// The seam line in the centred frame: lateral offset y0, height z0 (mm).
    pub seam_offset_mm: [f64; 2],
    /// … and its slopes (dy/dx, dz/dx).
    pub seam_slope: [f64; 2],
    /// χ² of the accepted poses and its degrees of freedom.
    pub chi2: f64,
    /// Degrees of freedom of `chi2`.
    pub dof: usize,
    /// Poses used.
    pub poses_used: usize,
    /// Poses left out as bad measurements.
    pub flagged: Vec<Flagged>,
    /// Residuals (ys, zs) of every pose (µm), flagged ones included.
    pub residuals_um: Vec<[f64; 2]>,
}

/// χ² (2 degrees of freedom) beyond which a pose is flagged: p = 10⁻⁴.
pub const DEFAULT_REJECT_CHI2: f64 = 18.42;

/// Estimate V from the observations (poses around `base`, whose x axis runs
/// roughly along the seam).
///
/// # Errors
/// Too few good poses, or poses that do not determine V.
pub fn estimate(
    base: &Location,
    obs: &[Observation],
    noise: &NoiseModel,
    reject_chi2: f64,
) -> Result<BestEstimate, LsqError> {
    let mut used: Vec<usize> = (0..obs.len()).collect();
    let mut flagged: Vec<Flagged> = Vec::new();
    let mut p0 = [0.0; UNKNOWNS];
    loop {
        let fit = fit_poses(base, obs, &used, noise, &p0)?;
        let chi2_pose: Vec<f64> = (0..used.len())
            .map(|k| fit.whitened[2 * k].powi(2) + fit.whitened[2 * k + 1].powi(2))
            .collect();
        let worst = chi2_pose
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(k, c)| (k, *c));
        // Leave out at most a sixth of the poses, one at a time.
        match worst {
            Some((k, c)) if c > reject_chi2 && flagged.len() < obs.len() / 6 => {
                let index = used.remove(k);
                let r = residual_um(base, &obs[index], &fit.p, noise.alpha_deg);
                flagged.push(Flagged {
                    index,
                    chi2: c,
                    residual_um: r,
                });
                p0.copy_from_slice(&fit.p);
            }
            _ => {
                // Residuals against the final fit, the flagged poses' included.
                for f in &mut flagged {
                    f.residual_um = residual_um(base, &obs[f.index], &fit.p, noise.alpha_deg);
                }
                let cov_v_um2: [[f64; 3]; 3] =
                    std::array::from_fn(|i| std::array::from_fn(|j| fit.cov[(i, j)] * 1e6));
                return Ok(BestEstimate {
                    v_mm: [fit.p[0], fit.p[1], fit.p[2]],
                    sigma_um: [0, 1, 2].map(|i| fit.sigma(i) * 1e3),
                    cov_v_um2,
                    seam_offset_mm: [fit.p[3], fit.p[4]],
                    seam_slope: [fit.p[5], fit.p[6]],
                    chi2: fit.chi2,
                    dof: fit.dof,
                    poses_used: used.len(),
                    flagged,
                    residuals_um: obs
                        .iter()
                        .map(|o| residual_um(base, o, &fit.p, noise.alpha_deg))
                        .collect(),
                });
            }
        }
    }
}

fn residual_um(base: &Location, o: &Observation, p: &[f64], alpha_deg: f64) -> [f64; 2] {
    let m = predict(base, &o.pose, p, alpha_deg);
    [(o.point.ys_mm - m[0]) * 1e3, (o.point.zs_mm - m[1]) * 1e3]
}

fn fit_poses(
    base: &Location,
    obs: &[Observation],
    used: &[usize],
    noise: &NoiseModel,
    p0: &[f64; UNKNOWNS],
) -> Result<lsq::Fit, LsqError> {
    let y: Vec<f64> = used
        .iter()
        .flat_map(|&k| [obs[k].point.ys_mm, obs[k].point.zs_mm])
        .collect();
    // Weights from the nominal geometry (they hardly change with V).
    let blocks: Vec<DMatrix<f64>> = used
        .iter()
        .map(|&k| {
            let c = reading_covariance(base, &obs[k].pose, &[0.0; UNKNOWNS], noise);
            DMatrix::from_iterator(2, 2, c.iter().copied())
        })
        .collect();
    let w = lsq::whitening(&blocks)?;
    let f = |p: &[f64]| -> Vec<f64> {
        used.iter()
            .flat_map(|&k| predict(base, &obs[k].pose, p, noise.alpha_deg))
            .collect()
    };
    let mut opt = FitOptions::uniform(UNKNOWNS, 1e-4);
    opt.step[5] = 1e-6;
    opt.step[6] = 1e-6;
    opt.tolerance = 1e-4;
    lsq::fit(&f, &y, &w, p0, &opt)
}
