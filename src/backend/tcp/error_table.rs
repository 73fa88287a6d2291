//! Error propagation (paper eq. 7) and Table 1.
//!
//! `ΔVi = √(Σ (∂Vi/∂m)² σm²)` over the measured quantities m of one rotation
//! set. The partial derivatives are taken numerically through the very
//! functions the paper procedure computes V with ([`super::components`]):
//! the distances of eq. 5 / eq. 6 from the readings, then eq. 3 or its
//! equivalents. Two noise models:
//!
//! * [`ErrorModel::Paper`] — the paper's: every measured quantity (zs, ys for
//!   the measure method, L for the move method) carries
//!   ε = √(Δr² + Δs²). This reproduces Table 1 (with the zA columns in the
//!   order the geometry gives them).
//! * [`ErrorModel::Separate`] — what the simulator (and a real cell) does: the
//!   robot's error Δr displaces the TCP, so it adds to L one to one, and the
//!   sensor's Δs (÷ √samples) enters through the readings. The move and the
//!   measure method then differ only in the pose where the reading is taken.
//!   This is the σ the paper procedure predicts for itself.

use serde::{Deserialize, Serialize};

use super::components::{LMethod, distance_from_reading, v_from_distances};
use crate::backend::procedure::Axis;

/// How measurement errors are modelled in eq. 7.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ErrorModel {
    /// ε = √(Δr² + Δs²) on every measured quantity (the paper's Table 1).
    #[default]
    Paper,
    /// Δr on the distance, Δs / √samples on each reading.
    Separate,
}

/// The inputs of eq. 7.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ErrorTableParams {
    /// Triangulation angle α of the sensor (deg).
    pub alpha_deg: f64,
    /// Rotation angles θ about xA, yA, zA (deg).
    pub theta_deg: [f64; 3],
    /// Robot positioning error Δr (µm).
    pub robot_um: f64,
    /// Sensor error Δs on ys and zs (µm).
    pub sensor_um: f64,
    /// Readings averaged per pose (divides Δs by √samples; [`ErrorModel::Separate`] only).
    pub samples: usize,
    /// Use eq. 6 with the xs term (off the plate) instead of the paper's eq. 6.
    pub xs_term: bool,
    /// The noise model.
    pub model: ErrorModel,
}

impl Default for ErrorTableParams {
    fn default() -> Self {
        Self {
            alpha_deg: 50.0,
            // The angles Table 1's numbers follow from (SPEC §2.1).
            theta_deg: [18.0, 28.0, 35.0],
            robot_um: 50.0,
            sensor_um: 40.0,
            samples: 1,
            xs_term: false,
            model: ErrorModel::Paper,
        }
    }
}

impl ErrorTableParams {
    /// ε = √(Δr² + Δs²) (µm).
    #[must_use]
    pub fn epsilon_um(&self) -> f64 {
        self.robot_um.hypot(self.sensor_um)
    }
}

/// One row of Table 1: the errors of V from one rotation axis and method.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorRow {
    /// The axis rotated about.
    pub axis: Axis,
    /// Move or measure method.
    pub method: LMethod,
    /// The rotation angle θ (deg).
    pub theta_deg: f64,
    /// `ΔVx` (µm); `None` where the rotation does not give Vx or the method does not apply.
    #[serde(rename = "dVx_um")]
    pub d_vx_um: Option<f64>,
    /// `ΔVy` (µm).
    #[serde(rename = "dVy_um")]
    pub d_vy_um: Option<f64>,
    /// `ΔVz` (µm).
    #[serde(rename = "dVz_um")]
    pub d_vz_um: Option<f64>,
}

impl ErrorRow {
    /// ΔV as an array.
    #[must_use]
    pub fn errors_um(&self) -> [Option<f64>; 3] {
        [self.d_vx_um, self.d_vy_um, self.d_vz_um]
    }
}

/// Does the paper give this method for this axis? (Table 1: "n.a." for xA measure.)
#[must_use]
pub fn method_applies(axis: Axis, method: LMethod) -> bool {
    !(axis == Axis::X && method == LMethod::Measure)
}

/// The numeric Jacobian of `f` at `x` (central differences with step `h`).
/// Rows are the outputs, columns the inputs.
#[must_use]
pub fn jacobian(f: &dyn Fn(&[f64]) -> Vec<f64>, x: &[f64], h: f64) -> Vec<Vec<f64>> {
    let n = x.len();
    let m = f(x).len();
    let mut jac = vec![vec![0.0; n]; m];
    let mut xp = x.to_vec();
    for j in 0..n {
        xp[j] = x[j] + h;
        let fp = f(&xp);
        xp[j] = x[j] - h;
        let fm = f(&xp);
        xp[j] = x[j];
        for i in 0..m {
            jac[i][j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    jac
}

/// Gaussian propagation of independent errors `sigma` on the inputs of `f`
/// (eq. 7): the 1σ of each output. Outputs that are NaN at `x` (not
/// determined) give `None`.
#[must_use]
pub fn propagate(f: &dyn Fn(&[f64]) -> Vec<f64>, x: &[f64], sigma: &[f64]) -> Vec<Option<f64>> {
    let y = f(x);
    let jac = jacobian(f, x, 1e-3);
    y.iter()
        .zip(&jac)
        .map(|(yi, row)| {
            yi.is_finite().then(|| {
                row.iter()
                    .zip(sigma)
                    .map(|(d, s)| (d * s).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
        })
        .collect()
}

/// V (mm, NaN where not determined) from the inputs of one rotation set:
/// `[ys0, zs0, r0, ys+, zs+, r+, ys−, zs−, r−]` — the readings at 0, +θ, −θ
/// and the TCP's displacement r along the measured direction at each pose;
/// `L = r + distance(reading)`. The move method reads at the zero crossing,
/// so its L is the travel (carried in r) plus the residual distance.
fn v_of_inputs(axis: Axis, theta_deg: f64, alpha_deg: f64, xs_term: bool, m: &[f64]) -> Vec<f64> {
    let angles = [0.0, theta_deg, -theta_deg];
    let l: [f64; 3] = std::array::from_fn(|j| {
        let (ys, zs, r) = (m[3 * j], m[3 * j + 1], m[3 * j + 2]);
        r + distance_from_reading(axis, ys, zs, angles[j], alpha_deg, xs_term)
    });
    v_from_distances(axis, theta_deg, l)
        .iter()
        .map(|c| c.unwrap_or(f64::NAN))
        .collect()
}

/// One row of the table (eq. 7) for a rotation axis and method.
#[must_use]
pub fn error_row(p: &ErrorTableParams, axis: Axis, method: LMethod) -> ErrorRow {
    let theta = p.theta_deg[axis.index()];
    let mut row = ErrorRow {
        axis,
        method,
        theta_deg: theta,
        d_vx_um: None,
        d_vy_um: None,
        d_vz_um: None,
    };
    if !method_applies(axis, method) {
        return row;
    }
    let eps = p.epsilon_um();
    let s_eff = p.sensor_um / (p.samples.max(1) as f64).sqrt();
    // (σ of each reading, σ of the displacement r) per pose.
    let (s_reading, s_r) = match (p.model, method) {
        (ErrorModel::Paper, LMethod::Measure) => (eps, 0.0),
        (ErrorModel::Paper, LMethod::Move) => (0.0, eps),
        (ErrorModel::Separate, _) => (s_eff, p.robot_um),
    };
    let sigma: Vec<f64> = (0..3).flat_map(|_| [s_reading, s_reading, s_r]).collect();
    let f = |m: &[f64]| v_of_inputs(axis, theta, p.alpha_deg, p.xs_term, m);
    let out = propagate(&f, &[0.0; 9], &sigma);
    row.d_vx_um = out[0];
    row.d_vy_um = out[1];
    row.d_vz_um = out[2];
    row
}

/// Table 1: every axis and method, in the paper's order (yA, xA, zA; move, measure).
#[must_use]
pub fn error_table(p: &ErrorTableParams) -> Vec<ErrorRow> {
    let mut rows = Vec::with_capacity(6);
    for axis in [Axis::Y, Axis::X, Axis::Z] {
        for method in [LMethod::Move, LMethod::Measure] {
            rows.push(error_row(p, axis, method));
        }
    }
    rows
}

/// For each component, the row with the least predicted error (the paper's
/// choice, made here on the table as the geometry gives it).
#[must_use]
pub fn best_rows(rows: &[ErrorRow]) -> [Option<ErrorRow>; 3] {
    std::array::from_fn(|i| {
        rows.iter()
            .filter_map(|r| r.errors_um()[i].map(|e| (e, *r)))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, r)| r)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn move_rows_follow_closed_forms() {
        let p = ErrorTableParams::default();
        let eps = p.epsilon_um();
        let r = error_row(&p, Axis::Y, LMethod::Move);
        let t = 28f64.to_radians();
        let dvx = eps / (2f64.sqrt() * t.sin());
        let dvz = eps * 6f64.sqrt() / (2.0 - 2.0 * t.cos());
        assert!((r.d_vx_um.expect("x") - dvx).abs() < 1e-6);
        assert!((r.d_vz_um.expect("z") - dvz).abs() < 1e-6);
        assert!(r.d_vy_um.is_none());
    }

    #[test]
    fn choice_with_the_corrected_table() {
        let rows = error_table(&ErrorTableParams::default());
        let best = best_rows(&rows);
        let pick = |i: usize| best[i].map(|r| (r.axis, r.method)).expect("row");
        assert_eq!(pick(0), (Axis::Z, LMethod::Measure));
        assert_eq!(pick(1), (Axis::X, LMethod::Move));
        assert_eq!(pick(2), (Axis::Y, LMethod::Measure));
    }
}
