//! Local polynomial regression of 3-D points over arc length: the numerical
//! core of the curvature-aware prediction and of the smoothing.
//!
//! Around a parameter `s0`, fit `v(s) ≈ v0 + v1·(s − s0) + ½·v2·(s − s0)² + …`
//! (degree 0 … 3) by weighted least squares over the points with
//! `|s − s0| ≤ h`. The value, first and second derivatives at `s0` come
//! straight from the coefficients. Sums are accumulated in `u = (s − s0)/h`
//! so the normal equations stay well conditioned for any window.

use nalgebra::Vector3;

/// Weights of the points inside the window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// Every point counts the same (prediction: a one-sided window).
    Uniform,
    /// Tricube `(1 − |u|³)³` (smoothing: LOESS's kernel, smooth in s0).
    Tricube,
}

impl Kernel {
    /// The weight at `u = (s − s0)/h`.
    #[must_use]
    pub fn weight(self, u: f64) -> f64 {
        match self {
            Kernel::Uniform => 1.0,
            Kernel::Tricube => {
                let a = 1.0 - u.abs().powi(3);
                if a > 0.0 { a * a * a } else { 0.0 }
            }
        }
    }
}

/// A local fit evaluated at its centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalFit {
    /// The fitted value at `s0`.
    pub value: Vector3<f64>,
    /// dv/ds at `s0` (per mm).
    pub d1: Vector3<f64>,
    /// d²v/ds² at `s0` (per mm²); zero below degree 2.
    pub d2: Vector3<f64>,
    /// d³v/ds³ at `s0` (per mm³); zero below degree 3.
    pub d3: Vector3<f64>,
    /// The degree actually fitted (it drops when the window holds too few points).
    pub degree: usize,
    /// Points that carried weight.
    pub points: usize,
    /// The fitted value's variance over that of one unit-weight point,
    /// `(XᵀWX)⁻¹₀₀`; a point at `s0` has leverage `w(0)` times this.
    pub variance_factor: f64,
}

impl LocalFit {
    /// The fitted curve at `s0 + ds` (Taylor extrapolation).
    #[must_use]
    pub fn at(&self, ds: f64) -> Vector3<f64> {
        self.value + self.d1 * ds + self.d2 * (0.5 * ds * ds) + self.d3 * (ds * ds * ds / 6.0)
    }

    /// The derivative at `s0 + ds`.
    #[must_use]
    pub fn slope_at(&self, ds: f64) -> Vector3<f64> {
        self.d1 + self.d2 * ds + self.d3 * (0.5 * ds * ds)
    }

    /// Curvature at `s0` (1/mm): the part of v'' across v', over |v'|².
    #[must_use]
    pub fn curvature_per_mm(&self) -> f64 {
        let n1 = self.d1.norm_squared();
        if !(n1 > 1e-12) {
            return 0.0;
        }
        let t = self.d1 / n1.sqrt();
        let across = self.d2 - t * self.d2.dot(&t);
        across.norm() / n1
    }
}

/// Points a fit of each degree needs (degree 0 … 4).
const NEEDED: [usize; 5] = [1, 2, 4, 6, 8];

/// Fit around `s0` with half-window `h_mm` over the points `(s[i], v[i])`
/// (`s` sorted ascending), degree 0 … 4. A degree needs 1, 2, 4, 6 or 8
/// weighted points; with fewer (or a singular system) the degree drops, and
/// `None` means no point carried weight.
#[must_use]
pub fn local_fit(
    s: &[f64],
    v: &[Vector3<f64>],
    s0: f64,
    h_mm: f64,
    degree: usize,
    kernel: Kernel,
) -> Option<LocalFit> {
    if !(h_mm > 0.0) || s.len() != v.len() {
        return None;
    }
    let lo = s.partition_point(|&x| x < s0 - h_mm);
    let hi = s.partition_point(|&x| x <= s0 + h_mm);
    let mut m = [0.0_f64; 9]; // Σ w·u^k, k = 0..8
    let mut t = [Vector3::<f64>::zeros(); 5]; // Σ w·u^k·v, k = 0..4
    let mut count = 0usize;
    for i in lo..hi {
        let u = (s[i] - s0) / h_mm;
        let w = kernel.weight(u);
        if !(w > 0.0) {
            continue;
        }
        count += 1;
        let mut p = w;
        for (k, mk) in m.iter_mut().enumerate() {
            if k < 5 {
                t[k] += v[i] * p;
            }
            *mk += p;
            p *= u;
        }
    }
    if count == 0 {
        return None;
    }
    let mut d = degree.min(4);
    while d > 0 && count < NEEDED[d] {
        d -= 1;
    }
    loop {
        if let Some(c) = solve(&m, &t, d) {
            let mut e0 = [Vector3::<f64>::zeros(); 5];
            e0[0] = Vector3::x();
            let variance_factor = solve(&m, &e0, d).map_or(f64::INFINITY, |x| x[0].x);
            // c_k is the coefficient of u^k; u = (s − s0)/h, so the k-th
            // derivative is k!·c_k / h^k.
            let scale = [
                1.0,
                1.0 / h_mm,
                2.0 / (h_mm * h_mm),
                6.0 / (h_mm * h_mm * h_mm),
            ];
            return Some(LocalFit {
                variance_factor,
                value: c[0] * scale[0],
                d1: c[1] * scale[1],
                d2: c[2] * scale[2],
                d3: c[3] * scale[3],
                degree: d,
                points: count,
            });
        }
        if d == 0 {
            return None;
        }
        d -= 1;
    }
}

/// Solve the normal equations of degree `d` (Gaussian elimination with
/// partial pivoting); `None` if singular or not finite.
fn solve(m: &[f64; 9], t: &[Vector3<f64>; 5], d: usize) -> Option<[Vector3<f64>; 5]> {
    let n = d + 1;
    let mut a = [[0.0_f64; 5]; 5];
    let mut b = [Vector3::<f64>::zeros(); 5];
    for r in 0..n {
        a[r][..n].copy_from_slice(&m[r..n + r]);
        b[r] = t[r];
    }
    let scale = m[0].abs().max(1e-300);
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if !(a[piv][col].abs() > 1e-12 * scale) {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..n {
            let f = a[r][col] / a[col][col];
            for c in col..n {
                a[r][c] -= f * a[col][c];
            }
            let bc = b[col];
            b[r] -= bc * f;
        }
    }
    let mut x = [Vector3::<f64>::zeros(); 5];
    for r in (0..n).rev() {
        let mut acc = b[r];
        for c in r + 1..n {
            acc -= x[c] * a[r][c];
        }
        x[r] = acc / a[r][r];
    }
    x.iter()
        .all(|v| v.iter().all(|e| e.is_finite()))
        .then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quadratic_is_reproduced_exactly() {
        // v(s) = (s, 0.3 s², −2 + 0.1 s): degree 2 must return it exactly.
        let s: Vec<f64> = (0..20).map(|i| f64::from(i) * 0.7).collect();
        let v: Vec<Vector3<f64>> = s
            .iter()
            .map(|&x| Vector3::new(x, 0.3 * x * x, -2.0 + 0.1 * x))
            .collect();
        for kernel in [Kernel::Uniform, Kernel::Tricube] {
            let f = local_fit(&s, &v, 5.0, 4.0, 2, kernel).expect("fits");
            assert_eq!(f.degree, 2);
            assert!(
                (f.value - Vector3::new(5.0, 7.5, -1.5)).norm() < 1e-9,
                "{f:?}"
            );
            assert!((f.d1 - Vector3::new(1.0, 3.0, 0.1)).norm() < 1e-9);
            assert!((f.d2 - Vector3::new(0.0, 0.6, 0.0)).norm() < 1e-9);
            // Extrapolation one step past the last point.
            assert!((f.at(2.0) - Vector3::new(7.0, 14.7, -1.3)).norm() < 1e-9);
        }
    }

    #[test]
    fn a_circle_has_its_curvature() {
        let r = 25.0;
        let s: Vec<f64> = (0..41).map(|i| f64::from(i) * 0.5).collect();
        let v: Vec<Vector3<f64>> = s
            .iter()
            .map(|&a| Vector3::new(r * (a / r).sin(), r * (1.0 - (a / r).cos()), 0.0))
            .collect();
        let f = local_fit(&s, &v, 10.0, 3.0, 2, Kernel::Tricube).expect("fits");
        assert!((f.curvature_per_mm() - 1.0 / r).abs() < 1e-4, "{f:?}");
    }

    #[test]
    fn a_cubic_is_reproduced_exactly() {
        let s: Vec<f64> = (0..30).map(|i| f64::from(i) * 0.5).collect();
        let f = |x: f64| Vector3::new(x, 0.01 * x * x * x - 0.2 * x, 1.0);
        let v: Vec<Vector3<f64>> = s.iter().map(|&x| f(x)).collect();
        let fit = local_fit(&s, &v, 6.0, 5.0, 3, Kernel::Tricube).expect("fits");
        assert_eq!(fit.degree, 3);
        assert!((fit.value - f(6.0)).norm() < 1e-9, "{fit:?}");
        assert!((fit.d1 - Vector3::new(1.0, 0.03 * 36.0 - 0.2, 0.0)).norm() < 1e-9);
        assert!((fit.d3 - Vector3::new(0.0, 0.06, 0.0)).norm() < 1e-9);
    }

    #[test]
    fn too_few_points_lower_the_degree() {
        let s = [0.0, 1.0];
        let v = [Vector3::zeros(), Vector3::new(1.0, 2.0, 0.0)];
        let f = local_fit(&s, &v, 1.0, 5.0, 2, Kernel::Uniform).expect("a line");
        assert_eq!(f.degree, 1);
        assert!((f.at(1.0) - Vector3::new(2.0, 4.0, 0.0)).norm() < 1e-12);
        assert!(local_fit(&s, &v, 100.0, 5.0, 2, Kernel::Uniform).is_none());
    }
}
