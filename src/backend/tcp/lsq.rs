//! Weighted nonlinear least squares (Gauss–Newton) with the covariance of the
//! estimate and whitened residuals: the estimator behind the best TCP
//! method, the best focus method and the caustic fit.
//!
//! Observations `y` with a known covariance `C` (block diagonal: one block
//! per pose, since the readings at one pose share the robot's error) are
//! whitened by `W = L⁻¹` (`C = L·Lᵀ`), so that `W·(y − f(p))` has unit
//! variance. Each step solves the linearised problem by SVD; a parameter the
//! observations cannot determine is reported, not guessed.

use nalgebra::{DMatrix, DVector};

/// Why a fit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LsqError {
    /// Fewer observations than unknowns.
    #[error("{observations} observations cannot determine {unknowns} unknowns")]
    TooFew {
        /// Observations.
        observations: usize,
        /// Unknowns.
        unknowns: usize,
    },
    /// The observations do not determine every unknown (a singular normal matrix).
    #[error(
        "the observations do not determine the unknowns (condition number {condition:.3e}): the poses are too alike"
    )]
    Singular {
        /// Ratio of the largest to the smallest singular value of the whitened Jacobian.
        condition: f64,
    },
    /// A covariance block is not positive definite, or a number is not finite.
    #[error("invalid input to the fit: {0}")]
    Invalid(String),
    /// Gauss–Newton did not settle.
    #[error("the fit did not converge in {iterations} iterations (last step {step:.3e})")]
    NoConvergence {
        /// Iterations run.
        iterations: usize,
        /// Norm of the last step.
        step: f64,
    },
}

/// The result of a fit.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// The estimated parameters.
    pub p: Vec<f64>,
    /// Their covariance (from the stated observation covariance).
    pub cov: DMatrix<f64>,
    /// The whitened residuals `W·(y − f(p))`, unit variance if the model holds.
    pub whitened: Vec<f64>,
    /// Σ whitened², χ² with `dof` degrees of freedom if the model holds.
    pub chi2: f64,
    /// Observations − unknowns.
    pub dof: usize,
    /// Gauss–Newton iterations used.
    pub iterations: usize,
}

impl Fit {
    /// 1σ of parameter `i`.
    #[must_use]
    pub fn sigma(&self, i: usize) -> f64 {
        self.cov[(i, i)].max(0.0).sqrt()
    }
}

/// The whitening matrix of a block-diagonal covariance: each block `C_k`
/// (in observation order) becomes `L_k⁻¹` with `C_k = L_k·L_kᵀ`.
///
/// # Errors
/// A block that is not positive definite.
pub fn whitening(blocks: &[DMatrix<f64>]) -> Result<DMatrix<f64>, LsqError> {
    let m: usize = blocks.iter().map(DMatrix::nrows).sum();
    let mut w = DMatrix::zeros(m, m);
    let mut at = 0;
    for (k, c) in blocks.iter().enumerate() {
        let n = c.nrows();
        let chol = c.clone().cholesky().ok_or_else(|| {
            LsqError::Invalid(format!("covariance block {k} is not positive definite"))
        })?;
        let l_inv = chol
            .l()
            .try_inverse()
            .ok_or_else(|| LsqError::Invalid(format!("covariance block {k} is singular")))?;
        w.view_mut((at, at), (n, n)).copy_from(&l_inv);
        at += n;
    }
    Ok(w)
}

/// The numeric Jacobian of `f` at `p` (central differences, step `h` per parameter).
fn jacobian(f: &dyn Fn(&[f64]) -> Vec<f64>, p: &[f64], h: &[f64], m: usize) -> DMatrix<f64> {
    let n = p.len();
    let mut j = DMatrix::zeros(m, n);
    let mut q = p.to_vec();
    for c in 0..n {
        q[c] = p[c] + h[c];
        let fp = f(&q);
        q[c] = p[c] - h[c];
        let fm = f(&q);
        q[c] = p[c];
        for r in 0..m {
            j[(r, c)] = (fp[r] - fm[r]) / (2.0 * h[c]);
        }
    }
    j
}

/// Options of [`fit`].
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    /// Finite-difference step per parameter (in the parameter's unit).
    pub step: Vec<f64>,
    /// Stop when every parameter changes by less than its step × this.
    pub tolerance: f64,
    /// Largest number of Gauss–Newton iterations.
    pub max_iterations: usize,
    /// Refuse a fit whose whitened Jacobian is worse conditioned than this.
    pub max_condition: f64,
}

impl FitOptions {
    /// Steps of `step` for each of `n` parameters, tolerance 1e-6, 50 iterations.
    #[must_use]
    pub fn uniform(n: usize, step: f64) -> Self {
        Self {
            step: vec![step; n],
            tolerance: 1e-6,
            max_iterations: 50,
            max_condition: 1e12,
        }
    }
}

/// Fit `f(p) ≈ y` with whitening `w` from `p0`.
///
/// # Errors
/// Too few observations, a singular problem, non-finite numbers, no convergence.
pub fn fit(
    f: &dyn Fn(&[f64]) -> Vec<f64>,
    y: &[f64],
    w: &DMatrix<f64>,
    p0: &[f64],
    opt: &FitOptions,
) -> Result<Fit, LsqError> {
    let (m, n) = (y.len(), p0.len());
    if m < n {
        return Err(LsqError::TooFew {
            observations: m,
            unknowns: n,
        });
    }
    if w.nrows() != m || w.ncols() != m || opt.step.len() != n {
        return Err(LsqError::Invalid(format!(
            "{m} observations, a {}×{} whitening matrix, {} steps for {n} unknowns",
            w.nrows(),
            w.ncols(),
            opt.step.len()
        )));
    }
    let yv = DVector::from_column_slice(y);
    let residual = |p: &[f64]| -> Result<DVector<f64>, LsqError> {
        let fp = f(p);
        if fp.len() != m || fp.iter().any(|v| !v.is_finite()) {
            return Err(LsqError::Invalid(
                "the model gave a non-finite prediction".into(),
            ));
        }
        Ok(&yv - DVector::from_vec(fp))
    };
    let mut p = p0.to_vec();
    let mut last_step = f64::INFINITY;
    for it in 1..=opt.max_iterations {
        let r = residual(&p)?;
        let jw = w * jacobian(f, &p, &opt.step, m);
        let rw = w * r;
        let svd = jw.clone().svd(true, true);
        let smax = svd.singular_values.max();
        let smin = svd.singular_values.min();
        if !(smin > 0.0) || smax / smin > opt.max_condition {
            return Err(LsqError::Singular {
                condition: if smin > 0.0 {
                    smax / smin
                } else {
                    f64::INFINITY
                },
            });
        }
        let delta = svd
            .solve(&rw, 0.0)
            .map_err(|e| LsqError::Invalid(e.to_owned()))?;
        for (pi, d) in p.iter_mut().zip(delta.iter()) {
            *pi += d;
        }
        last_step = delta.norm();
        let small = delta
            .iter()
            .zip(&opt.step)
            .all(|(d, h)| d.abs() <= h * opt.tolerance);
        if small {
            let r = residual(&p)?;
            let jw = w * jacobian(f, &p, &opt.step, m);
            let normal = jw.transpose() * &jw;
            let cov = normal.try_inverse().ok_or(LsqError::Singular {
                condition: f64::INFINITY,
            })?;
            let whitened = (w * r).iter().copied().collect::<Vec<_>>();
            let chi2 = whitened.iter().map(|v| v * v).sum();
            return Ok(Fit {
                p,
                cov,
                whitened,
                chi2,
                dof: m - n,
                iterations: it,
            });
        }
    }
    Err(LsqError::NoConvergence {
        iterations: opt.max_iterations,
        step: last_step,
    })
}

/// The covariance of the estimate a fit would have at `p` (the inverse
/// Fisher information), without any observations: for planning.
///
/// # Errors
/// A singular problem.
pub fn predicted_covariance(
    f: &dyn Fn(&[f64]) -> Vec<f64>,
    w: &DMatrix<f64>,
    p: &[f64],
    step: &[f64],
) -> Result<DMatrix<f64>, LsqError> {
    let m = w.nrows();
    let jw = w * jacobian(f, p, step, m);
    (jw.transpose() * &jw)
        .try_inverse()
        .ok_or(LsqError::Singular {
            condition: f64::INFINITY,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_fit_matches_closed_form() {
        // y = a + b x with unit weights: the textbook formulas.
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0];
        let ys = [1.1, 2.9, 5.2, 7.1, 8.8];
        let f = |p: &[f64]| xs.iter().map(|x| p[0] + p[1] * x).collect::<Vec<_>>();
        let w = DMatrix::identity(5, 5);
        let r = fit(&f, &ys, &w, &[0.0, 0.0], &FitOptions::uniform(2, 1e-3)).expect("fits");
        let n = 5.0;
        let sx: f64 = xs.iter().sum();
        let sy: f64 = ys.iter().sum();
        let sxx: f64 = xs.iter().map(|x| x * x).sum();
        let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| x * y).sum();
        let b = (n * sxy - sx * sy) / (n * sxx - sx * sx);
        let a = (sy - b * sx) / n;
        assert!(
            (r.p[0] - a).abs() < 1e-9 && (r.p[1] - b).abs() < 1e-9,
            "{:?}",
            r.p
        );
        // var(b) = n / (n Σx² − (Σx)²) for unit variance.
        assert!((r.cov[(1, 1)] - n / (n * sxx - sx * sx)).abs() < 1e-9);
    }

    #[test]
    fn singular_problems_are_reported() {
        let f = |p: &[f64]| vec![p[0] + p[1], p[0] + p[1], p[0] + p[1]];
        let w = DMatrix::identity(3, 3);
        let e = fit(
            &f,
            &[1.0, 1.0, 1.0],
            &w,
            &[0.0, 0.0],
            &FitOptions::uniform(2, 1e-3),
        );
        assert!(matches!(e, Err(LsqError::Singular { .. })), "{e:?}");
    }
}
