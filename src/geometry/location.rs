//! The V+ location algebra (SPEC §1): a *location* is the rigid transform from
//! the world (or a parent frame) to a frame, composed with `:` (here `*`).
//!
//! `trans(x, y, z, yaw, pitch, roll) = Transl(x,y,z) · Rz(yaw) · Ry(pitch) · Rz(roll)`
//! — Z-Y-Z Euler angles, intrinsic, exactly as the paper's eq. (1) and the V+
//! robot language define them. Millimetres and degrees at every interface;
//! radians only inside this module's arithmetic.

use std::fmt;
use std::ops::Mul;

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

/// Below this value of `sin(pitch)` the Z-Y-Z decomposition is treated as
/// singular and `roll` is set to 0 (SPEC §1). The resulting error in the
/// rotation matrix is of the order of this number, far below any printed digit.
const SINGULAR_SIN_PITCH: f64 = 1e-12;
/// Below this value of `sin(pitch)` (but above [`SINGULAR_SIN_PITCH`]) the
/// sum/difference of yaw and roll is taken from the well-conditioned 2×2 block
/// so that `trans(decompose(a)) == a` holds to rounding error near the
/// singularity too.
const NEAR_SINGULAR_SIN_PITCH: f64 = 1e-3;
/// Points closer than this (mm) are coincident for [`Location::frame`].
const FRAME_MIN_DISTANCE_MM: f64 = 1e-6;

/// A rigid transform (rotation + translation), in millimetres.
///
/// `a * b` is V+'s `a : b` — `b` expressed in `a`'s frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Location {
    iso: IsometryMatrix3<f64>,
}

/// Why [`Location::frame`] cannot build a frame.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FrameError {
    /// The first two points coincide, so there is no x direction.
    #[error("frame: points 1 and 2 coincide ({distance_mm:.6} mm apart); no x direction")]
    Coincident {
        /// Distance between the two points.
        distance_mm: f64,
    },
    /// The third point lies on the line through the first two, so there is no plane.
    #[error(
        "frame: points 1, 2 and 3 are collinear (point 3 is {distance_mm:.6} mm from the line); no xy-plane"
    )]
    Collinear {
        /// Distance of point 3 from the line through points 1 and 2.
        distance_mm: f64,
    },
}

/// The six numbers of a location as V+ prints them: mm and degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose6 {
    /// Position x (mm).
    pub x: f64,
    /// Position y (mm).
    pub y: f64,
    /// Position z (mm).
    pub z: f64,
    /// Rotation about z (deg), in (−180, 180].
    pub yaw: f64,
    /// Rotation about the new y (deg), in [0, 180].
    pub pitch: f64,
    /// Rotation about the new z (deg), in (−180, 180].
    pub roll: f64,
}

impl Pose6 {
    /// As an array `[x, y, z, yaw, pitch, roll]`.
    #[must_use]
    pub fn to_array(self) -> [f64; 6] {
        [self.x, self.y, self.z, self.yaw, self.pitch, self.roll]
    }
}

impl Default for Location {
    fn default() -> Self {
        Self::identity()
    }
}

impl Location {
    /// The identity (`NULL` in V+).
    #[must_use]
    pub fn identity() -> Self {
        Self {
            iso: IsometryMatrix3::identity(),
        }
    }

    /// `trans(x, y, z, yaw, pitch, roll)`: mm and degrees, Z-Y-Z intrinsic (paper eq. 1).
    #[must_use]
    pub fn trans(x: f64, y: f64, z: f64, yaw_deg: f64, pitch_deg: f64, roll_deg: f64) -> Self {
        let r = rot_z(yaw_deg.to_radians())
            * rot_y(pitch_deg.to_radians())
            * rot_z(roll_deg.to_radians());
        Self::from_parts(Vector3::new(x, y, z), r)
    }

    /// `trans(a[0], .., a[5])`.
    #[must_use]
    pub fn from_array(a: [f64; 6]) -> Self {
        Self::trans(a[0], a[1], a[2], a[3], a[4], a[5])
    }

    /// A pure translation `trans(x, y, z)`.
    #[must_use]
    pub fn translation(x: f64, y: f64, z: f64) -> Self {
        Self::from_parts(Vector3::new(x, y, z), Matrix3::identity())
    }

    /// A pure rotation about the frame's own x axis (`RX` in V+).
    #[must_use]
    pub fn rx(theta_deg: f64) -> Self {
        Self::from_parts(Vector3::zeros(), rot_x(theta_deg.to_radians()))
    }

    /// A pure rotation about the frame's own y axis (`RY` in V+).
    #[must_use]
    pub fn ry(theta_deg: f64) -> Self {
        Self::from_parts(Vector3::zeros(), rot_y(theta_deg.to_radians()))
    }

    /// A pure rotation about the frame's own z axis (`RZ` in V+).
    #[must_use]
    pub fn rz(theta_deg: f64) -> Self {
        Self::from_parts(Vector3::zeros(), rot_z(theta_deg.to_radians()))
    }

    /// Build from a position (mm) and a rotation matrix (assumed orthonormal).
    #[must_use]
    pub fn from_parts(position_mm: Vector3<f64>, rotation: Matrix3<f64>) -> Self {
        Self {
            iso: IsometryMatrix3::from_parts(
                Translation3::from(position_mm),
                Rotation3::from_matrix_unchecked(rotation),
            ),
        }
    }

    /// `inverse(a)`.
    #[must_use]
    pub fn inverse(&self) -> Self {
        Self {
            iso: self.iso.inverse(),
        }
    }

    /// `shift(a by dx, dy, dz)`: translate along the *world* axes; orientation unchanged.
    #[must_use]
    pub fn shift(&self, dx: f64, dy: f64, dz: f64) -> Self {
        Self::from_parts(self.position() + Vector3::new(dx, dy, dz), *self.rotation())
    }

    /// `frame(l1, l2, l3, l4)` — only the positions matter:
    /// x̂ = unit(p2 − p1); ẑ = unit(x̂ × (p3 − p1)); ŷ = ẑ × x̂; origin = p4.
    /// The paper's tracking step 5 calls `frame(loc1, loc3, loc4, loc3)`.
    ///
    /// # Errors
    /// Coincident points 1 and 2, or point 3 on the line through them.
    pub fn frame(l1: &Self, l2: &Self, l3: &Self, l4: &Self) -> Result<Self, FrameError> {
        Self::frame_from_points(
            &l1.position(),
            &l2.position(),
            &l3.position(),
            &l4.position(),
        )
    }

    /// [`Location::frame`] on bare points (mm).
    ///
    /// # Errors
    /// As [`Location::frame`].
    pub fn frame_from_points(
        p1: &Vector3<f64>,
        p2: &Vector3<f64>,
        p3: &Vector3<f64>,
        p4: &Vector3<f64>,
    ) -> Result<Self, FrameError> {
        let d12 = p2 - p1;
        let distance_mm = d12.norm();
        if !(distance_mm >= FRAME_MIN_DISTANCE_MM) {
            return Err(FrameError::Coincident { distance_mm });
        }
        let x = d12 / distance_mm;
        let zc = x.cross(&(p3 - p1));
        let off_line_mm = zc.norm();
        if !(off_line_mm >= FRAME_MIN_DISTANCE_MM) {
            return Err(FrameError::Collinear {
                distance_mm: off_line_mm,
            });
        }
        let z = zc / off_line_mm;
        let y = z.cross(&x);
        Ok(Self::from_parts(*p4, Matrix3::from_columns(&[x, y, z])))
    }

    /// The position of the frame's origin (mm).
    #[must_use]
    pub fn position(&self) -> Vector3<f64> {
        self.iso.translation.vector
    }

    /// The rotation matrix; its columns are the frame's axes in the parent frame.
    #[must_use]
    pub fn rotation(&self) -> &Matrix3<f64> {
        self.iso.rotation.matrix()
    }

    /// The orientation as a unit quaternion, converted exactly (Shepperd's
    /// method on the orthonormal matrix). Not `UnitQuaternion::from_matrix`:
    /// that one iterates from the identity and stays there for a rotation
    /// of 180° — a tool pointing straight down at some azimuths — which put
    /// the simulated continuous motion's TCP upside down (issue 23, cell 4).
    #[must_use]
    pub fn quaternion(&self) -> nalgebra::UnitQuaternion<f64> {
        nalgebra::UnitQuaternion::from_rotation_matrix(&self.iso.rotation)
    }

    /// The frame's x axis in the parent frame.
    #[must_use]
    pub fn x_axis(&self) -> Vector3<f64> {
        self.rotation().column(0).into_owned()
    }

    /// The frame's y axis in the parent frame.
    #[must_use]
    pub fn y_axis(&self) -> Vector3<f64> {
        self.rotation().column(1).into_owned()
    }

    /// The frame's z axis in the parent frame.
    #[must_use]
    pub fn z_axis(&self) -> Vector3<f64> {
        self.rotation().column(2).into_owned()
    }

    /// The underlying nalgebra isometry.
    #[must_use]
    pub fn isometry(&self) -> &IsometryMatrix3<f64> {
        &self.iso
    }

    /// Map a point given in this frame to the parent frame.
    #[must_use]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation() * p + self.position()
    }

    /// Map a direction given in this frame to the parent frame.
    #[must_use]
    pub fn transform_vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.rotation() * v
    }

    /// A point of the parent frame, expressed in this frame.
    #[must_use]
    pub fn inverse_transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation().transpose() * (p - self.position())
    }

    /// `decompose(a)` → `(x, y, z, yaw, pitch, roll)`, mm and degrees, with
    /// pitch ∈ [0, 180] and yaw, roll ∈ (−180, 180]. At pitch ≈ 0, roll = 0 and
    /// yaw = atan2(r21, r11); at pitch ≈ 180, roll = 0 and yaw = atan2(−r12, r22).
    #[must_use]
    pub fn decompose(&self) -> Pose6 {
        let p = self.position();
        let (yaw, pitch, roll) = zyz_angles(self.rotation());
        Pose6 {
            x: p.x,
            y: p.y,
            z: p.z,
            yaw: normalize_deg(yaw.to_degrees()),
            pitch: pitch.to_degrees(),
            roll: normalize_deg(roll.to_degrees()),
        }
    }

    /// `decompose` as an array `[x, y, z, yaw, pitch, roll]`.
    #[must_use]
    pub fn to_array(&self) -> [f64; 6] {
        self.decompose().to_array()
    }

    /// Distance between the origins (mm).
    #[must_use]
    pub fn distance_mm(&self, other: &Self) -> f64 {
        (self.position() - other.position()).norm()
    }

    /// Angle of the rotation between the two orientations (deg).
    #[must_use]
    pub fn angle_to_deg(&self, other: &Self) -> f64 {
        let r = self.rotation().transpose() * other.rotation();
        let c = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
        c.acos().to_degrees()
    }

    /// True when both the positions and the rotation matrices agree within
    /// `tol_mm` and `tol_rot` (matrix entries).
    #[must_use]
    pub fn approx_eq(&self, other: &Self, tol_mm: f64, tol_rot: f64) -> bool {
        let dp = (self.position() - other.position()).amax();
        let dr = (self.rotation() - other.rotation()).amax();
        dp <= tol_mm && dr <= tol_rot
    }

    /// True when every number is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.position().iter().all(|v| v.is_finite())
            && self.rotation().iter().all(|v| v.is_finite())
    }
}

impl Mul for Location {
    type Output = Location;
    /// V+'s compound `a : b`.
    fn mul(self, rhs: Location) -> Location {
        Location {
            iso: self.iso * rhs.iso,
        }
    }
}

impl Mul<&Location> for &Location {
    type Output = Location;
    fn mul(self, rhs: &Location) -> Location {
        Location {
            iso: self.iso * rhs.iso,
        }
    }
}

impl fmt::Display for Location {
    /// Printed like a V+ `WHERE`: `X Y Z y p r`, three decimals.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.decompose().fmt(f)
    }
}

impl fmt::Display for Pose6 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:.3} {:.3} {:.3} {:.3} {:.3} {:.3}",
            clean_zero(self.x),
            clean_zero(self.y),
            clean_zero(self.z),
            clean_zero(self.yaw),
            clean_zero(self.pitch),
            clean_zero(self.roll)
        )
    }
}

impl Serialize for Location {
    /// Serialized as `[x, y, z, yaw, pitch, roll]` (mm, deg), the `trans` arguments.
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_array().serialize(s)
    }
}

impl<'de> Deserialize<'de> for Location {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let a = <[f64; 6]>::deserialize(d)?;
        if a.iter().any(|v| !v.is_finite()) {
            return Err(serde::de::Error::custom(
                "a location needs six finite numbers [x, y, z, yaw, pitch, roll]",
            ));
        }
        Ok(Location::from_array(a))
    }
}

/// Avoid printing `-0.000` for values that round to zero.
fn clean_zero(v: f64) -> f64 {
    if v.abs() < 0.0005 { 0.0 } else { v }
}

/// Map an angle to (−180, 180].
#[must_use]
pub fn normalize_deg(a: f64) -> f64 {
    // The common case (one turn off at most) without the slow floating-point remainder.
    if a > -180.0 && a <= 180.0 {
        return a;
    }
    if a > 180.0 && a <= 540.0 {
        return a - 360.0;
    }
    if a <= -180.0 && a > -540.0 {
        return a + 360.0;
    }
    let mut v = a % 360.0;
    if v <= -180.0 {
        v += 360.0;
    } else if v > 180.0 {
        v -= 360.0;
    }
    v
}

/// Rotation about x by `t` radians.
#[must_use]
pub fn rot_x(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by `t` radians.
#[must_use]
pub fn rot_y(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by `t` radians.
#[must_use]
pub fn rot_z(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Z-Y-Z Euler angles (radians) of `r = Rz(a)·Ry(b)·Rz(c)`, b ∈ [0, π],
/// with the singularity rules of SPEC §1.
///
/// For `r = Rz(a)Ry(b)Rz(c)`: r13 = ca·sb, r23 = sa·sb, r33 = cb,
/// r31 = −sb·cc, r32 = sb·sc.
#[must_use]
pub fn zyz_angles(r: &Matrix3<f64>) -> (f64, f64, f64) {
    let sb = r[(0, 2)].hypot(r[(1, 2)]);
    let b = sb.atan2(r[(2, 2)]);
    if sb < SINGULAR_SIN_PITCH {
        return if r[(2, 2)] > 0.0 {
            // R = Rz(a + c): yaw takes it all.
            (r[(1, 0)].atan2(r[(0, 0)]), b, 0.0)
        } else {
            // R = Rz(a)·Ry(π)·Rz(c) with c = 0: r12 = −sin a, r22 = cos a.
            ((-r[(0, 1)]).atan2(r[(1, 1)]), b, 0.0)
        };
    }
    let a = r[(1, 2)].atan2(r[(0, 2)]);
    let c = if sb < NEAR_SINGULAR_SIN_PITCH {
        // The third row/column are tiny and noisy here; take the sum (or
        // difference) of yaw and roll from the upper 2×2 block instead:
        // r11 + r22 = (1 + cb)·cos(a + c), r21 − r12 = (1 + cb)·sin(a + c),
        // r11 − r22 = (cb − 1)·cos(a − c), r21 + r12 = (cb − 1)·sin(a − c).
        if r[(2, 2)] > 0.0 {
            let sum = (r[(1, 0)] - r[(0, 1)]).atan2(r[(0, 0)] + r[(1, 1)]);
            sum - a
        } else {
            let diff = (-(r[(1, 0)] + r[(0, 1)])).atan2(-(r[(0, 0)] - r[(1, 1)]));
            a - diff
        }
    } else {
        r[(2, 1)].atan2(-r[(2, 0)])
    };
    (a, b, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trans_is_zyz_intrinsic() {
        // trans(0,0,0, 90, 90, 0): Rz(90)·Ry(90) maps the z axis to world +y.
        let l = Location::trans(0.0, 0.0, 0.0, 90.0, 90.0, 0.0);
        let z = l.z_axis();
        assert!((z - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
        // and x to world -z (Ry(90) takes x to -z, Rz leaves z alone).
        assert!((l.x_axis() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    }

    #[test]
    fn decompose_singularities_follow_the_spec() {
        let l = Location::trans(1.0, 2.0, 3.0, 30.0, 0.0, 40.0);
        let d = l.decompose();
        assert!((d.yaw - 70.0).abs() < 1e-9 && d.roll == 0.0 && d.pitch.abs() < 1e-9);
        let l = Location::trans(1.0, 2.0, 3.0, 30.0, 180.0, 40.0);
        let d = l.decompose();
        assert!((d.yaw - (-10.0)).abs() < 1e-9, "{d:?}");
        assert!(d.roll == 0.0 && (d.pitch - 180.0).abs() < 1e-9);
        assert!(Location::from_array(d.to_array()).approx_eq(&l, 1e-12, 1e-12));
    }

    #[test]
    fn frame_degenerate_is_an_error() {
        let a = Location::translation(1.0, 1.0, 1.0);
        let b = Location::translation(2.0, 2.0, 2.0);
        let c = Location::translation(3.0, 3.0, 3.0);
        assert!(matches!(
            Location::frame(&a, &a, &b, &a),
            Err(FrameError::Coincident { .. })
        ));
        assert!(matches!(
            Location::frame(&a, &b, &c, &a),
            Err(FrameError::Collinear { .. })
        ));
    }

    #[test]
    fn display_is_vplus_where() {
        let l = Location::trans(604.187, 56.152, 570.727, 42.991, 104.348, 51.261);
        assert_eq!(
            l.to_string(),
            "604.187 56.152 570.727 42.991 104.348 51.261"
        );
        assert_eq!(
            Location::trans(-0.0001, 0.0, 0.0, 0.0, 0.0, 0.0).to_string(),
            "0.000 0.000 0.000 0.000 0.000 0.000"
        );
    }

    #[test]
    fn the_quaternion_of_a_tool_pointing_down_is_its_rotation_exactly() {
        // Straight down at azimuth -45°: 180° from the identity.
        for yaw in [-45.0, 0.0, 30.0, 135.0, 150.0] {
            let l = Location::trans(424.3, -424.3, -200.0, yaw, 180.0, 0.0);
            let back = l.quaternion().to_rotation_matrix().into_inner();
            assert!((back - l.rotation()).norm() < 1e-12, "yaw {yaw}");
        }
    }
}
