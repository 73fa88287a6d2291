//! The rotation conventions of the controllers, to and from a rotation matrix.
//!
//! seampilot's own convention is V+'s `trans` (SPEC §1, paper eq. 1):
//! R = Rz(yaw)·Ry(pitch)·Rz(roll), Z-Y-Z intrinsic. Every exporter starts from
//! the rotation matrix of a [`Location`](crate::geometry::Location) and asks
//! this module for its controller's angles:
//!
//! | controller | numbers | matrix |
//! |---|---|---|
//! | V+ | yaw, pitch, roll (deg) | Rz(yaw)·Ry(pitch)·Rz(roll) |
//! | Stäubli VAL3 `trsf` | rx, ry, rz (deg) | Rx(rx)·Ry(ry)·Rz(rz) (X-Y-Z intrinsic) |
//! | KUKA KRL | A, B, C (deg) | Rz(A)·Ry(B)·Rx(C) (A about Z, B about Y', C about X'') |
//! | FANUC | W, P, R (deg) | Rz(R)·Ry(P)·Rx(W) (fixed axes X, then Y, then Z) |
//! | ABB RAPID | q1, q2, q3, q4 | unit quaternion, q1 = w (scalar first) |
//! | Universal Robots | rx, ry, rz (rad) | rotation vector: axis × angle |
//!
//! Ranges (what `decompose`-style functions return): the middle Tait–Bryan
//! angle in [−90, 90], the others in (−180, 180]; V+ pitch in [0, 180]; the
//! quaternion with w ≥ 0 (at w = 0 its first non-zero component positive);
//! the rotation vector's length in [0, π].
//!
//! Singularities follow SPEC §1's rule for V+: where the middle angle makes the
//! first and last axes coincide (|cos B| < 1e-12), the *last* angle is set to
//! 0 and the first takes the whole rotation. Away from it, the first angle is
//! read from the matrix and the last from the residual
//! `(R1(a)·R2(b))ᵀ·R`, so that a first angle made noisy near the singularity
//! is compensated exactly by the last one: `matrix(angles(R)) == R` to
//! rounding error everywhere (tested in `tests/export_rotations.rs`).

use nalgebra::{Matrix3, Vector3};

use crate::geometry::location::{normalize_deg, rot_x, rot_y, rot_z, zyz_angles};

/// Below this |cos(middle angle)| a Tait–Bryan decomposition is singular and
/// the last angle is set to 0 (the same threshold as V+'s Z-Y-Z, SPEC §1).
const SINGULAR_COS: f64 = 1e-12;

/// V+ `trans` angles `[yaw, pitch, roll]` (deg) of `r = Rz·Ry·Rz`, pitch in [0, 180].
#[must_use]
pub fn zyz_deg(r: &Matrix3<f64>) -> [f64; 3] {
    let (a, b, c) = zyz_angles(r);
    [
        normalize_deg(a.to_degrees()),
        b.to_degrees(),
        normalize_deg(c.to_degrees()),
    ]
}

/// VAL3 `trsf` angles `[rx, ry, rz]` (deg) of `r = Rx(rx)·Ry(ry)·Rz(rz)`.
///
/// For that product r13 = sin ry, r23 = −sin rx·cos ry, r33 = cos rx·cos ry,
/// r12 = −cos ry·sin rz, r11 = cos ry·cos rz.
#[must_use]
pub fn xyz_deg(r: &Matrix3<f64>) -> [f64; 3] {
    let cb = r[(1, 2)].hypot(r[(2, 2)]);
    let b = r[(0, 2)].atan2(cb);
    let (a, c) = if cb < SINGULAR_COS {
        // R = Rx(a)·Ry(±90): its second column is Rx(a)·ŷ = (0, cos a, sin a).
        (r[(2, 1)].atan2(r[(1, 1)]), 0.0)
    } else {
        let a = (-r[(1, 2)]).atan2(r[(2, 2)]);
        // (Rx(a)·Ry(b))ᵀ·R = Rz(c): c from its upper 2×2 block.
        let rest = (rot_x(a) * rot_y(b)).transpose() * r;
        (a, rest[(1, 0)].atan2(rest[(0, 0)]))
    };
    [
        normalize_deg(a.to_degrees()),
        b.to_degrees(),
        normalize_deg(c.to_degrees()),
    ]
}

/// KRL angles `[A, B, C]` (deg) of `r = Rz(A)·Ry(B)·Rx(C)`.
///
/// For that product r31 = −sin B, r11 = cos A·cos B, r21 = sin A·cos B,
/// r32 = cos B·sin C, r33 = cos B·cos C.
#[must_use]
pub fn zyx_deg(r: &Matrix3<f64>) -> [f64; 3] {
    let cb = r[(0, 0)].hypot(r[(1, 0)]);
    let b = (-r[(2, 0)]).atan2(cb);
    let (a, c) = if cb < SINGULAR_COS {
        // R = Rz(a)·Ry(±90): its second column is Rz(a)·ŷ = (−sin a, cos a, 0).
        ((-r[(0, 1)]).atan2(r[(1, 1)]), 0.0)
    } else {
        let a = r[(1, 0)].atan2(r[(0, 0)]);
        // (Rz(a)·Ry(b))ᵀ·R = Rx(c): c from its lower 2×2 block.
        let rest = (rot_z(a) * rot_y(b)).transpose() * r;
        (a, rest[(2, 1)].atan2(rest[(1, 1)]))
    };
    [
        normalize_deg(a.to_degrees()),
        b.to_degrees(),
        normalize_deg(c.to_degrees()),
    ]
}

/// FANUC angles `[W, P, R]` (deg) of `r = Rz(R)·Ry(P)·Rx(W)`: KRL's
/// `[A, B, C]` read backwards (W = C, P = B, R = A).
#[must_use]
pub fn wpr_deg(r: &Matrix3<f64>) -> [f64; 3] {
    let [a, b, c] = zyx_deg(r);
    [c, b, a]
}

/// The unit quaternion `[w, x, y, z]` of `r` (Shepperd's method: the largest
/// of w², x², y², z² is taken from the diagonal, the others from sums and
/// differences of off-diagonal entries, so no division is ill-conditioned).
#[must_use]
pub fn quaternion_wxyz(r: &Matrix3<f64>) -> [f64; 4] {
    let (r11, r22, r33) = (r[(0, 0)], r[(1, 1)], r[(2, 2)]);
    let trace = r11 + r22 + r33;
    let q = if trace >= r11 && trace >= r22 && trace >= r33 {
        let w = 0.5 * (1.0 + trace).max(0.0).sqrt();
        let k = 0.25 / w;
        [
            w,
            k * (r[(2, 1)] - r[(1, 2)]),
            k * (r[(0, 2)] - r[(2, 0)]),
            k * (r[(1, 0)] - r[(0, 1)]),
        ]
    } else if r11 >= r22 && r11 >= r33 {
        let x = 0.5 * (1.0 + r11 - r22 - r33).max(0.0).sqrt();
        let k = 0.25 / x;
        [
            k * (r[(2, 1)] - r[(1, 2)]),
            x,
            k * (r[(0, 1)] + r[(1, 0)]),
            k * (r[(0, 2)] + r[(2, 0)]),
        ]
    } else if r22 >= r33 {
        let y = 0.5 * (1.0 - r11 + r22 - r33).max(0.0).sqrt();
        let k = 0.25 / y;
        [
            k * (r[(0, 2)] - r[(2, 0)]),
            k * (r[(0, 1)] + r[(1, 0)]),
            y,
            k * (r[(1, 2)] + r[(2, 1)]),
        ]
    } else {
        let z = 0.5 * (1.0 - r11 - r22 + r33).max(0.0).sqrt();
        let k = 0.25 / z;
        [
            k * (r[(1, 0)] - r[(0, 1)]),
            k * (r[(0, 2)] + r[(2, 0)]),
            k * (r[(1, 2)] + r[(2, 1)]),
            z,
        ]
    };
    canonical_quaternion(q)
}

/// Unit length and w ≥ 0; at exactly w = 0 (a half turn) the first non-zero
/// component positive, so that one rotation always prints the same way.
fn canonical_quaternion(q: [f64; 4]) -> [f64; 4] {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    let q = q.map(|v| v / n);
    let lead = if q[0] == 0.0 {
        q[1..].iter().copied().find(|v| *v != 0.0).unwrap_or(1.0)
    } else {
        q[0]
    };
    if lead < 0.0 { q.map(|v| -v) } else { q }
}

/// The rotation vector (axis × angle, radians) of `r`, angle in [0, π]; at a
/// half turn its direction is the one [`quaternion_wxyz`] chooses.
#[must_use]
pub fn rotation_vector_rad(r: &Matrix3<f64>) -> [f64; 3] {
    let [w, x, y, z] = quaternion_wxyz(r);
    let s = (x * x + y * y + z * z).sqrt();
    if s == 0.0 {
        return [0.0; 3];
    }
    // angle = 2·atan2(|v|, w) is accurate from 0 to π, unlike acos(w) or asin(|v|).
    let k = 2.0 * s.atan2(w) / s;
    [k * x, k * y, k * z]
}

/// `Rx(rx)·Ry(ry)·Rz(rz)` from VAL3 angles (deg).
#[must_use]
pub fn from_xyz_deg(a: [f64; 3]) -> Matrix3<f64> {
    rot_x(a[0].to_radians()) * rot_y(a[1].to_radians()) * rot_z(a[2].to_radians())
}

/// `Rz(A)·Ry(B)·Rx(C)` from KRL angles (deg).
#[must_use]
pub fn from_zyx_deg(a: [f64; 3]) -> Matrix3<f64> {
    rot_z(a[0].to_radians()) * rot_y(a[1].to_radians()) * rot_x(a[2].to_radians())
}

/// `Rz(R)·Ry(P)·Rx(W)` from FANUC angles `[W, P, R]` (deg).
#[must_use]
pub fn from_wpr_deg(a: [f64; 3]) -> Matrix3<f64> {
    from_zyx_deg([a[2], a[1], a[0]])
}

/// The rotation of the quaternion `[w, x, y, z]`, normalised first; `None` if
/// it is (nearly) zero or not finite.
#[must_use]
pub fn from_quaternion_wxyz(q: [f64; 4]) -> Option<Matrix3<f64>> {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !(n > 1e-9) || !n.is_finite() {
        return None;
    }
    let [w, x, y, z] = q.map(|v| v / n);
    Some(Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    ))
}

/// The rotation of a rotation vector (radians), by Rodrigues' formula.
#[must_use]
pub fn from_rotation_vector_rad(v: [f64; 3]) -> Matrix3<f64> {
    let v = Vector3::from(v);
    let angle = v.norm();
    if angle == 0.0 {
        return Matrix3::identity();
    }
    let k = v / angle;
    let kx = Matrix3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
    Matrix3::identity() + kx * angle.sin() + kx * kx * (1.0 - angle.cos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_turns_have_the_textbook_numbers() {
        // Rz(90): KRL A = 90, FANUC R = 90, VAL3 rz = 90, q = (√½, 0, 0, √½).
        let r = rot_z(std::f64::consts::FRAC_PI_2);
        let abc = zyx_deg(&r);
        assert!((abc[0] - 90.0).abs() < 1e-12 && abc[1].abs() < 1e-12 && abc[2].abs() < 1e-12);
        assert!((wpr_deg(&r)[2] - 90.0).abs() < 1e-12);
        assert!((xyz_deg(&r)[2] - 90.0).abs() < 1e-12);
        let q = quaternion_wxyz(&r);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((q[0] - h).abs() < 1e-15 && (q[3] - h).abs() < 1e-15);
        let v = rotation_vector_rad(&r);
        assert!((v[2] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }
}
