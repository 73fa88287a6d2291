//! Workpieces and their seams, in the workpiece's own frame: the product
//! surface is the frame's z = 0 plane with its normal along +z (for the helix,
//! a cylinder touching that plane along the frame's x axis).
//!
//! Every seam is a curve `c(u)` with a unit tangent and the surface's outward
//! unit normal at each point. A dense polyline of samples (with cumulative arc
//! length) serves nearest-point queries, arc-length lookup and drawing.

use nalgebra::{Vector2, Vector3};

use crate::geometry::Location;

/// Spacing of the cached samples along the curve parameter (mm).
const SAMPLE_STEP_MM: f64 = 0.5;

/// A point of a seam curve, in the workpiece frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    /// Position (mm).
    pub p: Vector3<f64>,
    /// Unit tangent, direction of increasing parameter.
    pub t: Vector3<f64>,
    /// Unit outward normal of the product surface (⟂ t).
    pub n: Vector3<f64>,
}

/// The shape of a workpiece's seam.
#[derive(Clone, Debug, PartialEq)]
pub enum SeamShape {
    /// Two plates with a straight butt seam along x, from −length/2 to +length/2;
    /// the surface is `z = A·sin(2πx/λ)·cos(2πy/λ)` (A = 0: flat).
    CalibrationPlates {
        /// Seam length (mm).
        length: f64,
        /// Width of each plate (mm).
        width: f64,
        /// Unevenness amplitude A (mm).
        unevenness: f64,
        /// Unevenness wavelength λ (mm).
        unevenness_wavelength: f64,
    },
    /// A straight seam along x from 0 to `length`.
    Line {
        /// Length (mm).
        length: f64,
    },
    /// An arc starting at the origin along +x, turning toward +y (angle > 0) or −y.
    Arc {
        /// Radius (mm).
        radius: f64,
        /// Swept angle (deg), signed.
        angle_deg: f64,
    },
    /// `y = amplitude·sin(2πx / wavelength)`, 0 ≤ x ≤ length.
    Sine {
        /// Length along x (mm).
        length: f64,
        /// Amplitude (mm).
        amplitude: f64,
        /// Wavelength (mm).
        wavelength: f64,
    },
    /// Straight segments through `points` (in the z = 0 plane) with corners
    /// rounded at `corner_radius`.
    Polyline {
        /// The corner points (mm).
        points: Vec<[f64; 2]>,
        /// Fillet radius at each inner corner (mm).
        corner_radius: f64,
    },
    /// A helix on a cylinder of `radius` whose axis is parallel to x at
    /// z = −radius (the cylinder touches z = 0 along the x axis), advancing
    /// `lead` along x per turn, starting at angle `start_deg` from the top.
    Helix {
        /// Cylinder radius (mm).
        radius: f64,
        /// Advance along the axis per turn (mm).
        lead: f64,
        /// Seam length (arc length, mm).
        length: f64,
        /// Start angle around the axis from the top (deg).
        start_deg: f64,
    },
}

/// A polyline segment or fillet, for [`SeamShape::Polyline`].
#[derive(Clone, Debug, PartialEq)]
enum Piece {
    Straight {
        from: Vector2<f64>,
        dir: Vector2<f64>,
        len: f64,
    },
    Fillet {
        center: Vector2<f64>,
        radius: f64,
        start_angle: f64,
        sweep: f64,
    },
}

impl Piece {
    fn len(&self) -> f64 {
        match self {
            Piece::Straight { len, .. } => *len,
            Piece::Fillet { radius, sweep, .. } => radius * sweep.abs(),
        }
    }

    fn eval(&self, s: f64) -> (Vector2<f64>, Vector2<f64>) {
        match self {
            Piece::Straight { from, dir, .. } => (from + dir * s, *dir),
            Piece::Fillet {
                center,
                radius,
                start_angle,
                sweep,
            } => {
                let sign = sweep.signum();
                let a = start_angle + sign * s / radius;
                let p = center + Vector2::new(a.cos(), a.sin()) * *radius;
                let t = Vector2::new(-a.sin(), a.cos()) * sign;
                (p, t)
            }
        }
    }
}

/// A workpiece placed in the world.
#[derive(Clone, Debug)]
pub struct Workpiece {
    /// A name for reports ("calibration plates", "sine plate", …).
    pub name: String,
    /// World → workpiece frame.
    pub frame: Location,
    /// The seam's shape.
    pub shape: SeamShape,
    /// Arc-length intervals (mm from the seam's start) where the seam is
    /// missing (a gap): the sensor reports *seam lost* there.
    pub gaps_mm: Vec<[f64; 2]>,
    pieces: Vec<Piece>,
    /// Samples of the parameter, position (local) and cumulative arc length.
    samples: Vec<(f64, Vector3<f64>, f64)>,
    u_range: (f64, f64),
    /// The plate under a planar seam: the seam's bounding box, widened by
    /// [`PLATE_MARGIN_MM`] (local x, y).
    plate: ([f64; 2], [f64; 2]),
}

/// How deep below its surface a part's body reaches, for collisions (mm).
pub const BODY_DEPTH_MM: f64 = 50.0;

/// A planar seam's plate extends this far beyond the seam's bounding box (mm).
const PLATE_MARGIN_MM: f64 = 40.0;

impl Workpiece {
    /// Build a workpiece; the shape's numbers must already be validated.
    #[must_use]
    pub fn new(name: String, frame: Location, shape: SeamShape, gaps_mm: Vec<[f64; 2]>) -> Self {
        let pieces = match &shape {
            SeamShape::Polyline {
                points,
                corner_radius,
            } => polyline_pieces(points, *corner_radius),
            _ => Vec::new(),
        };
        let mut w = Self {
            name,
            frame,
            shape,
            gaps_mm,
            pieces,
            samples: Vec::new(),
            u_range: (0.0, 0.0),
            plate: ([0.0; 2], [0.0; 2]),
        };
        w.u_range = w.compute_u_range();
        w.samples = w.compute_samples();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for s in &w.samples {
            for i in 0..2 {
                lo[i] = lo[i].min(s.1[i] - PLATE_MARGIN_MM);
                hi[i] = hi[i].max(s.1[i] + PLATE_MARGIN_MM);
            }
        }
        w.plate = (lo, hi);
        w
    }

    fn compute_u_range(&self) -> (f64, f64) {
        match &self.shape {
            SeamShape::CalibrationPlates { length, .. } => (-0.5 * length, 0.5 * length),
            SeamShape::Line { length }
            | SeamShape::Sine { length, .. }
            | SeamShape::Helix { length, .. } => (0.0, *length),
            SeamShape::Arc { radius, angle_deg } => (0.0, radius * angle_deg.to_radians().abs()),
            SeamShape::Polyline { .. } => (0.0, self.pieces.iter().map(Piece::len).sum()),
        }
    }

    fn compute_samples(&self) -> Vec<(f64, Vector3<f64>, f64)> {
        let (u0, u1) = self.u_range;
        let n = (((u1 - u0) / SAMPLE_STEP_MM).ceil() as usize).max(1);
        let mut out = Vec::with_capacity(n + 1);
        let mut arc = 0.0;
        let mut prev: Option<Vector3<f64>> = None;
        for i in 0..=n {
            let u = u0 + (u1 - u0) * i as f64 / n as f64;
            let p = self.eval_local(u).p;
            if let Some(q) = prev {
                arc += (p - q).norm();
            }
            prev = Some(p);
            out.push((u, p, arc));
        }
        out
    }

    /// The parameter range of the seam.
    #[must_use]
    pub fn u_range(&self) -> (f64, f64) {
        self.u_range
    }

    /// Total seam length (mm).
    #[must_use]
    pub fn seam_length_mm(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.2)
    }

    /// Arc length from the start to parameter `u` (mm).
    #[must_use]
    pub fn arc_at(&self, u: f64) -> f64 {
        let (u0, u1) = self.u_range;
        if self.samples.len() < 2 || u1 <= u0 {
            return 0.0;
        }
        let f = ((u - u0) / (u1 - u0)).clamp(0.0, 1.0) * (self.samples.len() - 1) as f64;
        let i = (f.floor() as usize).min(self.samples.len() - 2);
        let w = f - i as f64;
        self.samples[i].2 * (1.0 - w) + self.samples[i + 1].2 * w
    }

    /// Is the seam present at parameter `u` (inside the range, not in a gap)?
    #[must_use]
    pub fn seam_present(&self, u: f64) -> bool {
        let (u0, u1) = self.u_range;
        if u < u0 || u > u1 {
            return false;
        }
        if self.gaps_mm.is_empty() {
            return true;
        }
        let a = self.arc_at(u);
        !self.gaps_mm.iter().any(|g| a >= g[0] && a <= g[1])
    }

    /// The seam point at parameter `u`, in the workpiece frame.
    #[must_use]
    pub fn eval_local(&self, u: f64) -> CurvePoint {
        match &self.shape {
            SeamShape::CalibrationPlates {
                unevenness,
                unevenness_wavelength,
                ..
            } => {
                let k = std::f64::consts::TAU / unevenness_wavelength.max(1e-9);
                let (s, c) = (k * u).sin_cos();
                let h = unevenness * s;
                // ∂h/∂x at y = 0; ∂h/∂y = 0 on the seam (cos term has zero slope there).
                let hx = unevenness * k * c;
                CurvePoint {
                    p: Vector3::new(u, 0.0, h),
                    t: Vector3::new(1.0, 0.0, hx).normalize(),
                    n: Vector3::new(-hx, 0.0, 1.0).normalize(),
                }
            }
            SeamShape::Line { .. } => CurvePoint {
                p: Vector3::new(u, 0.0, 0.0),
                t: Vector3::x(),
                n: Vector3::z(),
            },
            SeamShape::Arc { radius, angle_deg } => {
                let sign = if *angle_deg < 0.0 { -1.0 } else { 1.0 };
                let a = u / radius;
                CurvePoint {
                    p: Vector3::new(radius * a.sin(), sign * radius * (1.0 - a.cos()), 0.0),
                    t: Vector3::new(a.cos(), sign * a.sin(), 0.0),
                    n: Vector3::z(),
                }
            }
            SeamShape::Sine {
                amplitude,
                wavelength,
                ..
            } => {
                let k = std::f64::consts::TAU / wavelength;
                let (s, c) = (k * u).sin_cos();
                CurvePoint {
                    p: Vector3::new(u, amplitude * s, 0.0),
                    t: Vector3::new(1.0, amplitude * k * c, 0.0).normalize(),
                    n: Vector3::z(),
                }
            }
            SeamShape::Polyline { .. } => {
                let mut s = u;
                let last = self.pieces.len().saturating_sub(1);
                for (i, piece) in self.pieces.iter().enumerate() {
                    let len = piece.len();
                    if s <= len || i == last {
                        let (p, t) = piece.eval(s);
                        return CurvePoint {
                            p: Vector3::new(p.x, p.y, 0.0),
                            t: Vector3::new(t.x, t.y, 0.0),
                            n: Vector3::z(),
                        };
                    }
                    s -= len;
                }
                CurvePoint {
                    p: Vector3::zeros(),
                    t: Vector3::x(),
                    n: Vector3::z(),
                }
            }
            SeamShape::Helix {
                radius,
                lead,
                start_deg,
                ..
            } => {
                let c = lead / std::f64::consts::TAU;
                let m = (radius * radius + c * c).sqrt();
                let phi = start_deg.to_radians() + u / m;
                let (s, co) = phi.sin_cos();
                CurvePoint {
                    p: Vector3::new(
                        c * (phi - start_deg.to_radians()),
                        radius * s,
                        radius * co - radius,
                    ),
                    t: Vector3::new(c, radius * co, -radius * s) / m,
                    n: Vector3::new(0.0, s, co),
                }
            }
        }
    }

    /// The seam point at parameter `u`, in the world.
    #[must_use]
    pub fn eval_world(&self, u: f64) -> CurvePoint {
        let l = self.eval_local(u);
        CurvePoint {
            p: self.frame.transform_point(&l.p),
            t: self.frame.transform_vector(&l.t),
            n: self.frame.transform_vector(&l.n),
        }
    }

    /// The cached samples: (parameter, local point, arc length).
    #[must_use]
    pub fn samples(&self) -> &[(f64, Vector3<f64>, f64)] {
        &self.samples
    }

    /// The seam as a world polyline, every `step_mm` or so (for drawing).
    #[must_use]
    pub fn world_polyline(&self, step_mm: f64) -> Vec<Vector3<f64>> {
        let every = ((step_mm / SAMPLE_STEP_MM).round() as usize).max(1);
        let mut v: Vec<Vector3<f64>> = self
            .samples
            .iter()
            .step_by(every)
            .map(|s| self.frame.transform_point(&s.1))
            .collect();
        if let Some(last) = self.samples.last() {
            v.push(self.frame.transform_point(&last.1));
        }
        v
    }

    /// The parameter of the seam point nearest to `p_world`, refined to
    /// sub-micrometre precision, or `None` for a degenerate seam.
    #[must_use]
    pub fn nearest_u(&self, p_world: &Vector3<f64>) -> Option<f64> {
        let p = self.frame.inverse_transform_point(p_world);
        let (mut best_i, mut best_d) = (0usize, f64::INFINITY);
        for (i, s) in self.samples.iter().enumerate() {
            let d = (s.1 - p).norm_squared();
            if d < best_d {
                best_d = d;
                best_i = i;
            }
        }
        let lo = self.samples.get(best_i.saturating_sub(1))?.0;
        let hi = self
            .samples
            .get((best_i + 1).min(self.samples.len() - 1))?
            .0;
        // Golden-section search of |c(u) − p|² on the bracketing interval.
        let f = |u: f64| (self.eval_local(u).p - p).norm_squared();
        let (mut a, mut b) = (lo, hi);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let mut x1 = b - g * (b - a);
        let mut x2 = a + g * (b - a);
        let (mut f1, mut f2) = (f(x1), f(x2));
        for _ in 0..60 {
            if f1 < f2 {
                b = x2;
                x2 = x1;
                f2 = f1;
                x1 = b - g * (b - a);
                f1 = f(x1);
            } else {
                a = x1;
                x1 = x2;
                f1 = f2;
                x2 = a + g * (b - a);
                f2 = f(x2);
            }
            if b - a < 1e-9 {
                break;
            }
        }
        Some(0.5 * (a + b))
    }

    /// The volume [`Self::height_above_surface`] calls inside (the body of
    /// the part, [`BODY_DEPTH_MM`] deep below its surface) as the PC's guard
    /// is told it: a box round the plates or the plate under a planar seam,
    /// a cylinder round a helix's. It holds the simulator's volume, so what
    /// the guard lets pass cannot collide here but for the tools' error.
    #[must_use]
    pub fn keep_out(&self) -> crate::model::KeepOut {
        use crate::model::KeepOutShape;
        let shape = match &self.shape {
            SeamShape::CalibrationPlates {
                length,
                width,
                unevenness,
                ..
            } => KeepOutShape::Box {
                min_mm: [-0.5 * length, -width, -BODY_DEPTH_MM - unevenness.abs()],
                max_mm: [0.5 * length, *width, unevenness.abs()],
            },
            SeamShape::Helix { radius, .. } => {
                let (u0, u1) = self.u_range;
                let x_end = self.eval_local(u1).p.x.max(self.eval_local(u0).p.x);
                return crate::model::KeepOut {
                    name: self.name.clone(),
                    frame: self.frame * Location::translation(0.0, 0.0, -radius),
                    shape: KeepOutShape::Cylinder {
                        radius_mm: *radius,
                        x_min_mm: -20.0,
                        x_max_mm: x_end + 20.0,
                    },
                };
            }
            _ => {
                let (lo, hi) = self.plate;
                KeepOutShape::Box {
                    min_mm: [lo[0], lo[1], -BODY_DEPTH_MM],
                    max_mm: [hi[0], hi[1], 0.0],
                }
            }
        };
        crate::model::KeepOut {
            name: self.name.clone(),
            frame: self.frame,
            shape,
        }
    }

    /// Signed height of a local point above the product surface (mm), where
    /// the surface lies under it; `None` outside the workpiece's footprint.
    #[must_use]
    pub fn height_above_surface(&self, p_local: &Vector3<f64>) -> Option<f64> {
        match &self.shape {
            SeamShape::CalibrationPlates {
                length,
                width,
                unevenness,
                unevenness_wavelength,
            } => {
                let k = std::f64::consts::TAU / unevenness_wavelength.max(1e-9);
                let h = unevenness * (k * p_local.x).sin() * (k * p_local.y).cos();
                (p_local.x.abs() <= 0.5 * length && p_local.y.abs() <= *width)
                    .then_some(p_local.z - h)
            }
            SeamShape::Helix { radius, .. } => {
                let (u0, u1) = self.u_range;
                let x_end = self.eval_local(u1).p.x.max(self.eval_local(u0).p.x);
                let r = (p_local.y * p_local.y + (p_local.z + radius).powi(2)).sqrt();
                (p_local.x >= -20.0 && p_local.x <= x_end + 20.0).then_some(r - radius)
            }
            _ => {
                // A plate under the seam: its bounding box with a margin.
                let (lo, hi) = self.plate;
                (p_local.x >= lo[0]
                    && p_local.x <= hi[0]
                    && p_local.y >= lo[1]
                    && p_local.y <= hi[1])
                    .then_some(p_local.z)
            }
        }
    }
}

/// Whether corners rounded at `r` fit the polyline through `points`: each
/// fillet takes `r·tan(|turn|/2)` of both segments beside its corner, and
/// the two fillets of a segment must not take more than its length (a
/// polyline that doubles back needs an endless fillet).
///
/// # Errors
/// The first corner (1-based point number) whose fillet does not fit, and why.
pub fn polyline_corners_fit(points: &[[f64; 2]], r: f64) -> Result<(), String> {
    if r == 0.0 || points.len() < 3 {
        return Ok(());
    }
    let pts: Vec<Vector2<f64>> = points.iter().map(|p| Vector2::new(p[0], p[1])).collect();
    // The length each corner takes from its two segments (0 at the ends).
    let mut take = vec![0.0; pts.len()];
    for i in 1..pts.len() - 1 {
        let d1 = (pts[i] - pts[i - 1]).normalize();
        let d2 = (pts[i + 1] - pts[i]).normalize();
        let angle = (d1.x * d2.y - d1.y * d2.x).atan2(d1.dot(&d2).clamp(-1.0, 1.0));
        take[i] = r * (angle.abs() / 2.0).tan();
        if !take[i].is_finite() || angle.abs().to_degrees() > 179.0 {
            return Err(format!(
                "the polyline doubles back at point {} (turns {:.1}°): no corner radius fits",
                i + 1,
                angle.abs().to_degrees()
            ));
        }
    }
    for i in 1..pts.len() {
        let len = (pts[i] - pts[i - 1]).norm();
        let need = take[i - 1] + take[i];
        if need > len + 1e-9 {
            return Err(format!(
                "a corner radius of {r} mm does not fit: the fillets at points {} and {} need {need:.1} mm of the {len:.1} mm segment between them",
                i,
                i + 1
            ));
        }
    }
    Ok(())
}

/// Segments and fillets through `points` with corners rounded at `r`.
fn polyline_pieces(points: &[[f64; 2]], r: f64) -> Vec<Piece> {
    let pts: Vec<Vector2<f64>> = points.iter().map(|p| Vector2::new(p[0], p[1])).collect();
    let mut pieces = Vec::new();
    if pts.len() < 2 {
        return pieces;
    }
    let mut cursor = pts[0];
    for i in 1..pts.len() {
        let a = pts[i - 1];
        let b = pts[i];
        let dir = (b - a).normalize();
        if i + 1 < pts.len() {
            let c = pts[i + 1];
            let dir2 = (c - b).normalize();
            let turn = dir.x * dir2.y - dir.y * dir2.x;
            let cos = dir.dot(&dir2).clamp(-1.0, 1.0);
            let angle = turn.atan2(cos); // signed turning angle
            let tangent_len = r * (angle.abs() / 2.0).tan();
            let end = b - dir * tangent_len;
            let len = (end - cursor).norm();
            if len > 0.0 {
                pieces.push(Piece::Straight {
                    from: cursor,
                    dir,
                    len,
                });
            }
            if angle.abs() > 1e-12 && r > 0.0 {
                let normal = Vector2::new(-dir.y, dir.x) * angle.signum();
                let center = end + normal * r;
                let start_angle = (end - center).y.atan2((end - center).x);
                pieces.push(Piece::Fillet {
                    center,
                    radius: r,
                    start_angle,
                    sweep: angle,
                });
            }
            cursor = b + dir2 * tangent_len;
        } else {
            let len = (b - cursor).norm();
            pieces.push(Piece::Straight {
                from: cursor,
                dir,
                len,
            });
        }
    }
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_that_do_not_fit_are_named() {
        let back = [[0.0, 0.0], [50.0, 0.0], [49.0, 0.0]];
        let e = polyline_corners_fit(&back, 5.0).expect_err("doubles back");
        assert!(e.contains("doubles back at point 2"), "{e}");
        polyline_corners_fit(&back, 0.0).expect("a sharp reversal needs no fillet");
        let square = [[0.0, 0.0], [50.0, 0.0], [50.0, 50.0], [0.0, 50.0]];
        polyline_corners_fit(&square, 25.0).expect("two 25 mm fillets on 50 mm");
        let e = polyline_corners_fit(&square, 1000.0).expect_err("too large");
        assert!(e.contains("corner radius of 1000 mm"), "{e}");
    }

    #[test]
    fn polyline_fillet_joins_smoothly() {
        let w = Workpiece::new(
            "L".into(),
            Location::identity(),
            SeamShape::Polyline {
                points: vec![[0.0, 0.0], [50.0, 0.0], [50.0, 50.0]],
                corner_radius: 10.0,
            },
            vec![],
        );
        // 40 straight + quarter circle of radius 10 + 40 straight.
        let expect = 80.0 + 10.0 * std::f64::consts::FRAC_PI_2;
        let (_, u1) = w.u_range();
        assert!((u1 - expect).abs() < 1e-9, "{u1}");
        let end = w.eval_local(u1);
        assert!(
            (end.p - Vector3::new(50.0, 50.0, 0.0)).norm() < 1e-9,
            "{:?}",
            end.p
        );
        assert!((end.t - Vector3::y()).norm() < 1e-9);
    }
}
