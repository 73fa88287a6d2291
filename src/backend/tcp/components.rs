//! The paper's eq. 3 and its equivalents for rotations about xA and zA, the
//! distances of the measure method (eq. 5 about yA, eq. 6 about zA with the
//! xs term off the plate), and the composition of the tool (eq. 4).
//!
//! Derivation (written out in `docs/tcp-calibration.md`): the assumed TCP is
//! rotated by ±θ about one of its own axes, so the real TCP moves to
//! `R(θ)·V` in the assumed frame. `L` is its distance from the plane S
//! measured along a fixed direction `e` of the unrotated frame (zA for the
//! plate, yA for the virtual plane through the seam):
//!
//! `L(θ) = h − e·(R(θ)·V)`, with `e·(R(θ)·V) = s·V₁·sin θ + V₂·cos θ`
//!
//! where V₁ is the first-order and V₂ the second-order component:
//!
//! | axis | e  | V₁ | V₂ | s  |
//! |------|----|----|----|----|
//! | yA   | zA | Vx | Vz | −1 |
//! | xA   | zA | Vy | Vz | +1 |
//! | zA   | yA | Vx | Vy | +1 |
//!
//! Hence `V₁ = s·(L− − L+) / (2 sin θ)` and `V₂ = (L+ + L− − 2·L0) / (2 − 2 cos θ)`;
//! for yA this is eq. 3 exactly.

use serde::{Deserialize, Serialize};

use crate::backend::procedure::Axis;
use crate::geometry::Location;

/// How L0, L+ and L− are obtained (paper §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LMethod {
    /// Travel along world z (or across the seam) until the sensor reads zero.
    Move,
    /// Derive the distance from the readings at the pose (eq. 5, eq. 6).
    Measure,
}

impl LMethod {
    /// "move" / "measure".
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Move => "move",
            Self::Measure => "measure",
        }
    }
}

/// Which components a rotation about `axis` determines, and how.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisGeometry {
    /// The component obtained to first order (`sin θ`).
    pub first: Axis,
    /// The component obtained to second order (`1 − cos θ`).
    pub second: Axis,
    /// The direction of the unrotated frame along which L is measured.
    pub along: Axis,
    /// The sign `s` in `e·(R(θ)·V) = s·V₁·sin θ + V₂·cos θ`.
    pub sign: f64,
}

/// The geometry of a rotation about `axis` of the assumed TCP.
#[must_use]
pub fn geometry(axis: Axis) -> AxisGeometry {
    match axis {
        Axis::Y => AxisGeometry {
            first: Axis::X,
            second: Axis::Z,
            along: Axis::Z,
            sign: -1.0,
        },
        Axis::X => AxisGeometry {
            first: Axis::Y,
            second: Axis::Z,
            along: Axis::Z,
            sign: 1.0,
        },
        Axis::Z => AxisGeometry {
            first: Axis::X,
            second: Axis::Y,
            along: Axis::Y,
            sign: 1.0,
        },
    }
}

/// The components of V (mm) from L0, L+, L− (mm) after rotations of ±θ about
/// `axis`: eq. 3 for yA and its equivalents for xA and zA. The component the
/// rotation cannot see is `None`.
#[must_use]
pub fn v_from_distances(axis: Axis, theta_deg: f64, l_mm: [f64; 3]) -> [Option<f64>; 3] {
    let g = geometry(axis);
    let t = theta_deg.to_radians();
    let [l0, lp, lm] = l_mm;
    let mut v = [None; 3];
    v[g.first.index()] = Some(g.sign * (lm - lp) / (2.0 * t.sin()));
    v[g.second.index()] = Some((lp + lm - 2.0 * l0) / (2.0 - 2.0 * t.cos()));
    v
}

/// The seam point of a reading as a vector (xs, ys, zs) in the sensor frame,
/// with xs = zs / tan α as the controller computes it.
#[must_use]
pub fn reading_vector(ys_mm: f64, zs_mm: f64, alpha_deg: f64) -> [f64; 3] {
    [zs_mm / alpha_deg.to_radians().tan(), ys_mm, zs_mm]
}

/// Eq. 5: the height of the real TCP above plane S from zs, after a rotation
/// of `theta_deg` about yA (`L = zs·sin(α − θ) / sin α`; θ = 0 gives L0 = zs0).
#[must_use]
pub fn eq5_distance(zs_mm: f64, theta_deg: f64, alpha_deg: f64) -> f64 {
    let a = alpha_deg.to_radians();
    zs_mm * (a - theta_deg.to_radians()).sin() / a.sin()
}

/// Eq. 6: the lateral distance of the real TCP from the seam after a rotation
/// of `theta_deg` about zA: `L = ys·cos θ`, plus `xs·sin θ` when `xs_term`
/// (eq. 6 is exact only with the real TCP on the plate, where xs = 0).
#[must_use]
pub fn eq6_distance(ys_mm: f64, zs_mm: f64, theta_deg: f64, alpha_deg: f64, xs_term: bool) -> f64 {
    let t = theta_deg.to_radians();
    let xs = if xs_term {
        reading_vector(ys_mm, zs_mm, alpha_deg)[0]
    } else {
        0.0
    };
    ys_mm * t.cos() + xs * t.sin()
}

/// The distance L of the real TCP from plane S derived from a reading taken
/// after a rotation of `theta_deg` about `axis`: eq. 5 (yA), eq. 6 (zA) and,
/// for xA (which the paper leaves out), the same geometry:
/// `L = ys·sin θ + zs·cos θ` — the seam point's component along `e` in the
/// unrotated frame.
#[must_use]
pub fn distance_from_reading(
    axis: Axis,
    ys_mm: f64,
    zs_mm: f64,
    theta_deg: f64,
    alpha_deg: f64,
    xs_term: bool,
) -> f64 {
    match axis {
        Axis::Y => eq5_distance(zs_mm, theta_deg, alpha_deg),
        Axis::Z => eq6_distance(ys_mm, zs_mm, theta_deg, alpha_deg, xs_term),
        Axis::X => {
            let t = theta_deg.to_radians();
            ys_mm * t.sin() + zs_mm * t.cos()
        }
    }
}

/// The reading the move method drives to zero: zs when tilting the sensor
/// over the plate (xA, yA), ys when turning it about zA.
#[must_use]
pub fn move_signal(axis: Axis, ys_mm: f64, zs_mm: f64) -> f64 {
    match axis {
        Axis::X | Axis::Y => zs_mm,
        Axis::Z => ys_mm,
    }
}

/// How the move-method signal changes per mm of travel toward plane S
/// (derived in the docs; exact for a flat plate): yA `sin α / sin(α − θ)`,
/// xA `cos θ`, zA `1 / cos θ`.
#[must_use]
pub fn move_sensitivity(axis: Axis, theta_deg: f64, alpha_deg: f64) -> f64 {
    let t = theta_deg.to_radians();
    let a = alpha_deg.to_radians();
    match axis {
        Axis::Y => a.sin() / (a - t).sin(),
        Axis::X => t.cos(),
        Axis::Z => 1.0 / t.cos(),
    }
}

/// Eq. 4: `TOOL' = TOOL : trans(Vx, Vy, Vz, 0, 0, 0)`.
#[must_use]
pub fn compose(tool: &Location, v_mm: [f64; 3]) -> Location {
    *tool * Location::translation(v_mm[0], v_mm[1], v_mm[2])
}

/// The translation from `from` to `to`, in `from`'s frame (mm): the V that
/// eq. 4 would need to turn one tool into the other.
#[must_use]
pub fn offset_in_tool(from: &Location, to: &Location) -> [f64; 3] {
    let p = from.inverse_transform_point(&to.position());
    [p.x, p.y, p.z]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// L(θ) = h − e·(R(θ)V) evaluated with real rotation matrices.
    fn distances(axis: Axis, theta: f64, v: [f64; 3], h: f64) -> [f64; 3] {
        let g = geometry(axis);
        let vv = nalgebra::Vector3::new(v[0], v[1], v[2]);
        let l = |t: f64| {
            let r = axis.rotation(t).rotation() * vv;
            h - r[g.along.index()]
        };
        [l(0.0), l(theta), l(-theta)]
    }

    #[test]
    fn equivalents_invert_the_geometry() {
        let v = [0.8, -0.5, 1.2];
        for axis in Axis::ALL {
            for theta in [18.0, 28.0, 35.0] {
                let got = v_from_distances(axis, theta, distances(axis, theta, v, 3.7));
                let g = geometry(axis);
                for c in [g.first, g.second] {
                    let x = got[c.index()].expect("determined");
                    assert!(
                        (x - v[c.index()]).abs() < 1e-12,
                        "{axis:?} {theta}: {got:?}"
                    );
                }
                let missing = Axis::ALL
                    .into_iter()
                    .find(|c| *c != g.first && *c != g.second)
                    .expect("one left");
                assert!(got[missing.index()].is_none());
            }
        }
    }

    #[test]
    fn eq3_is_the_papers() {
        // Eq. 3 verbatim: Vx = (L+ − L−) / (2 sin θ), Vz = (L− + L+ − 2 L0) / (2 − 2 cos θ).
        let (l0, lp, lm, th) = (1.0_f64, 1.3_f64, 0.4_f64, 28.0_f64.to_radians());
        let v = v_from_distances(Axis::Y, 28.0, [l0, lp, lm]);
        assert!((v[0].expect("x") - (lp - lm) / (2.0 * th.sin())).abs() < 1e-15);
        assert!((v[2].expect("z") - (lm + lp - 2.0 * l0) / (2.0 - 2.0 * th.cos())).abs() < 1e-15);
    }

    #[test]
    fn eq5_equals_the_general_projection() {
        for theta in [-28.0_f64, 0.0, 18.0, 28.0] {
            let r = reading_vector(0.3, 1.7, 50.0);
            let t = theta.to_radians();
            // z component of Ry(θ)·r in the unrotated frame.
            let general = -r[0] * t.sin() + r[2] * t.cos();
            assert!((eq5_distance(1.7, theta, 50.0) - general).abs() < 1e-12);
        }
    }
}
