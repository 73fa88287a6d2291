//! Curvature-aware prediction of the next seam pose, and the orientation of
//! each stored location, from a local quadratic fit of the last taught
//! locations over their arc length ([`super::fit`]).
//!
//! The paper moves along the current xs (`loc1:trans(Δ,0,0,0,0,0)`), so on a
//! curve the sensor arrives κΔ²/2 beside the seam and the stored x axis is the
//! chord, lagging the tangent by κΔ/2. Here the fit through the last
//! locations is extrapolated by Δ: position `c(s+Δ)`, tangent `c'(s+Δ)`, and
//! the surface direction ys (measured through ρs at every stop) extrapolated
//! linearly, so the sensor arrives on the seam with xs along it and zs along
//! the normal — on a helix too, where the normal turns.

use nalgebra::{Matrix3, Vector3};

use super::TaughtPoint;
use super::fit::{Kernel, local_fit};
use crate::geometry::Location;

/// Below this arc span the fit's tangent is noise (90 µm of noise over a
/// 1 mm chord tilts it by 5°): the orientation is carried over instead.
pub const MIN_FIT_SPAN_MM: f64 = 4.0;

/// The step from `prev` to `next` along `prev`'s xs (mm), never negative:
/// the arc length of the taught path grows by it, so noise across the seam
/// does not lengthen the path and the arc never runs backwards.
#[must_use]
pub fn step_along(prev: &Location, next: &Location) -> f64 {
    (next.position() - prev.position())
        .dot(&prev.x_axis())
        .max(0.0)
}

/// The frame with x along `t`, y along the part of `y_hint` across `t`, and
/// z = x × y (toward the product), at `origin`. `None` if `t` and `y_hint`
/// are (nearly) parallel or not finite.
#[must_use]
pub fn frame_along(
    origin: &Vector3<f64>,
    t: &Vector3<f64>,
    y_hint: &Vector3<f64>,
) -> Option<Location> {
    let x = t.try_normalize(1e-12)?;
    let y = (y_hint - x * y_hint.dot(&x)).try_normalize(1e-9)?;
    let z = x.cross(&y);
    let loc = Location::from_parts(*origin, Matrix3::from_columns(&[x, y, z]));
    loc.is_finite().then_some(loc)
}

/// The stretch of `taught` within `window_mm` of the last arc length, but at
/// least `min_points` long (if there are that many).
fn tail(taught: &[TaughtPoint], window_mm: f64, min_points: usize) -> &[TaughtPoint] {
    let Some(last) = taught.last() else {
        return taught;
    };
    let from = taught.partition_point(|t| t.arc_mm < last.arc_mm - window_mm);
    &taught[from.min(taught.len().saturating_sub(min_points))..]
}

/// Distinct arc positions in a stretch: points closer than `gap_mm` to the
/// last counted one (the end stops' cluster) count once. A quadratic needs
/// four distinct points, not four points of which three coincide.
fn distinct(pts: &[TaughtPoint], gap_mm: f64) -> usize {
    let mut n = 0;
    let mut last = f64::NEG_INFINITY;
    for t in pts {
        if t.arc_mm - last >= gap_mm {
            n += 1;
            last = t.arc_mm;
        }
    }
    n
}

/// The degree a stretch supports: 2 with four distinct points, 1 with two.
fn degree_for(pts: &[TaughtPoint], gap_mm: f64) -> usize {
    degree_of(distinct(pts, gap_mm))
}

fn degree_of(distinct_points: usize) -> usize {
    match distinct_points {
        0 | 1 => 0,
        2 | 3 => 1,
        _ => 2,
    }
}

/// Columns of a stretch: arc lengths, positions, ys axes.
fn columns(pts: &[TaughtPoint]) -> (Vec<f64>, Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let s = pts.iter().map(|t| t.arc_mm).collect();
    let p = pts.iter().map(|t| t.location.position()).collect();
    let y = pts.iter().map(|t| t.location.y_axis()).collect();
    (s, p, y)
}

/// The paper's step 2 from the last stored location: `last : trans(Δ,0,0,0,0,0)`.
#[must_use]
pub fn straight_next(taught: &[TaughtPoint], step_mm: f64) -> Option<Location> {
    taught
        .last()
        .map(|t| super::steps::loc2(&t.location, step_mm))
}

/// The predicted sensor TCP pose Δ further along the seam: on the fitted
/// curve, xs along its tangent, ys along the extrapolated surface direction.
/// Falls back to the straight step while fewer than two locations exist.
#[must_use]
pub fn predict_next(taught: &[TaughtPoint], step_mm: f64, window_mm: f64) -> Option<Location> {
    predict_over(
        taught,
        step_mm,
        window_mm.max(3.5 * step_mm),
        0.5 * step_mm,
        MIN_FIT_SPAN_MM,
    )
}

/// Below this arc span a prediction from dense locations (on the move,
/// every [`super::moving::BIN_MM`]) takes its direction from a line fitted
/// through them rather than from the start's xs (mm): 30 µm of noise over
/// 2 points a millimetre tilts it by 2°, the start's xs lags the seam by its
/// whole turn since the start.
pub const MIN_LINE_SPAN_MM: f64 = 1.0;

/// The predicted sensor TCP pose `ahead_mm` further along the seam, for a
/// look-ahead much longer than the spacing of the locations (on the move):
/// a quadratic over exactly the last `window_mm`, locations `spacing_mm`
/// apart counting as distinct — where [`predict_next`], made for stops Δ
/// apart, would stretch its window to 3.5 times the look-ahead (a quadratic
/// over 50 mm of a seam curving at 25 mm radius) and count only the
/// locations half a look-ahead apart (so drop to a line). Below
/// [`MIN_FIT_SPAN_MM`] the direction is a fitted line's from
/// [`MIN_LINE_SPAN_MM`] on.
#[must_use]
pub fn predict_ahead(
    taught: &[TaughtPoint],
    ahead_mm: f64,
    window_mm: f64,
    spacing_mm: f64,
) -> Option<Location> {
    predict_over(
        taught,
        ahead_mm,
        window_mm,
        0.5 * spacing_mm,
        MIN_LINE_SPAN_MM,
    )
}

/// The prediction `step_mm` ahead from a fit over the last `window_mm`,
/// locations closer than `gap_mm` counting once for its degree: a quadratic
/// from [`MIN_FIT_SPAN_MM`] of span, a line from `line_span_mm`, the
/// straight step before.
fn predict_over(
    taught: &[TaughtPoint],
    step_mm: f64,
    window_mm: f64,
    gap_mm: f64,
    line_span_mm: f64,
) -> Option<Location> {
    let last = taught.last()?;
    if taught.len() < 2 {
        return straight_next(taught, step_mm);
    }
    let pts = tail(taught, window_mm, 3);
    let span = last.arc_mm - pts[0].arc_mm;
    if span < MIN_FIT_SPAN_MM.min(line_span_mm) {
        return straight_next(taught, step_mm);
    }
    let most = if span < MIN_FIT_SPAN_MM { 1 } else { 2 };
    let degree = degree_for(pts, gap_mm).min(most);
    if degree == 0 {
        return straight_next(taught, step_mm);
    }
    let (s, p, y) = columns(pts);
    let h = (last.arc_mm - s[0]).max(1e-6) * (1.0 + 1e-9);
    let Some(fp) = local_fit(&s, &p, last.arc_mm, h, degree, Kernel::Uniform) else {
        return straight_next(taught, step_mm);
    };
    let fy = local_fit(&s, &y, last.arc_mm, h, 1, Kernel::Uniform);
    if fp.degree == 0 {
        return straight_next(taught, step_mm);
    }
    let speed = fp.d1.norm().max(1e-9);
    // The fit's parameter is the taught arc length (steps projected on xs),
    // nearly the seam's: |c'| ≈ 1; Δ is a distance along the seam.
    let ds = step_mm / speed;
    let origin = fp.at(ds);
    let tangent = fp.slope_at(ds);
    let y_hint = fy.map_or_else(|| last.location.y_axis(), |f| f.at(ds));
    frame_along(&origin, &tangent, &y_hint).or_else(|| straight_next(taught, step_mm))
}

/// The orientation a waypoint `ahead_mm` past the last location is given
/// on the move: its tangent from a straight line fitted over the last
/// `window_mm` of locations, turned on by the curvature of a quadratic over
/// the last `curvature_window_mm` (a line's slope is the tangent at the
/// window's mean arc s̄; turned by κ·(`s_last` − s̄ + ahead) about the binormal
/// it is the tangent ahead); its y toward the fitted ys.
///
/// Not the position's prediction ([`predict_ahead`]), whose quadratic's slope
/// at its end is 5–15 times as sensitive to the newest locations: every
/// measured point carries the sensor tool's error turned with the flange,
/// so an orientation that follows the newest points closes a loop (turn →
/// point moved by the tool's error times the turn → turn), and with 0.8 mm
/// of tool error that loop gained more than 1 ([`super::moving`]). The
/// slope of a line over 16 mm moves by 0.18/mm of a point's error, the
/// curvature term by 0.3–0.5/mm more. `None` below [`MIN_FIT_SPAN_MM`].
#[must_use]
pub fn orientation_ahead(
    taught: &[TaughtPoint],
    ahead_mm: f64,
    window_mm: f64,
    curvature_window_mm: f64,
) -> Option<Matrix3<f64>> {
    let last = taught.last()?;
    let pts = tail(taught, window_mm, 3);
    let span = last.arc_mm - pts.first()?.arc_mm;
    if span < MIN_FIT_SPAN_MM {
        return None;
    }
    let (s, p, y) = columns(pts);
    let h = span * (1.0 + 1e-9);
    let line = local_fit(&s, &p, last.arc_mm, h, 1, Kernel::Uniform).filter(|f| f.degree == 1)?;
    let mean_s = s.iter().sum::<f64>() / s.len() as f64;
    let speed = line.d1.norm().max(1e-9);
    let lag = last.arc_mm - mean_s + ahead_mm / speed;
    let bend = {
        let q = tail(taught, curvature_window_mm, 4);
        let q_span = last.arc_mm - q.first().map_or(last.arc_mm, |t| t.arc_mm);
        if q_span < 2.0 * MIN_FIT_SPAN_MM {
            Vector3::zeros()
        } else {
            let (qs, qp, _) = columns(q);
            local_fit(
                &qs,
                &qp,
                last.arc_mm,
                q_span * (1.0 + 1e-9),
                2,
                Kernel::Uniform,
            )
            .filter(|f| f.degree == 2)
            .map_or_else(Vector3::zeros, |f| f.d2)
        }
    };
    // Turned about the binormal by the curvature times the lag (a rotation,
    // not c′ + c″·lag, which falls short by 3° over a 32° turn).
    let t0 = line.d1 / speed;
    let kappa = (bend - t0 * bend.dot(&t0)) / (speed * speed);
    let tangent = match nalgebra::Unit::try_new(t0.cross(&kappa), 1e-12) {
        Some(axis) => nalgebra::Rotation3::from_axis_angle(&axis, kappa.norm() * lag) * t0,
        None => t0,
    };
    let y_hint = local_fit(&s, &y, last.arc_mm, h, 1, Kernel::Uniform)
        .map_or_else(|| last.location.y_axis(), |f| f.at(ahead_mm / speed));
    frame_along(&last.location.position(), &tangent, &y_hint).map(|f| *f.rotation())
}

/// The seam's shape at its last location, from a cubic over the last
/// stretch: what decides how far ahead a quadratic can be trusted.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SeamShape {
    /// Curvature κ = |c″ across the tangent| (1/mm); 0 until the fit has
    /// a cubic's points over [`MIN_FIT_SPAN_MM`].
    pub curvature_per_mm: f64,
    /// |c‴| (1/mm²): c‴ = κ′·N + κτ·B − κ²·T, the curvature growing or
    /// shrinking, the osculating plane turning (torsion) and the tangent
    /// turning. As estimated, noise included, so a speed set for it errs on
    /// the slow side. A quadratic extrapolated by L misses by about
    /// |c‴|·L³/6 from it (more when fitted over a window behind:
    /// [`extrapolation_miss_mm`]); a straight line by κ·L²/2.
    pub change_per_mm2: f64,
    /// The noise of that estimate, per component across the seam:
    /// 317.5·σ/(√n·W³) for n locations over W, σ per axis (1/mm²).
    pub change_noise_per_mm2: f64,
    /// The scatter of one location about the cubic (mm, 3-D RMS).
    pub noise_mm: f64,
}

impl SeamShape {
    /// The shape with |c‴| freed of its estimate's noise (the unbiased
    /// estimate of |c‴|², two components): for choosing a fit window, where
    /// a straight seam's noisy |c‴| would otherwise pass for a bend and
    /// shorten the window, and the waypoints would wander with the noise.
    #[must_use]
    pub fn unbiased(&self) -> Self {
        let c = self.change_per_mm2;
        let sd = self.change_noise_per_mm2;
        Self {
            change_per_mm2: (c * c - 2.0 * sd * sd).max(0.0).sqrt(),
            ..*self
        }
    }
}

/// The error of a quadratic fitted by least squares to a pure cubic `s³`
/// over `[−W, 0]` (uniform, dense), extrapolated to `s = L` (mm³): only the
/// cubic's Legendre part `(2/5)·P₃(u)` is left, u = 1 + 2L/W, so
/// `e = (W/2)³·(u³ − 0.6·u)` — 6.8·L³ at W = 2L, the Taylor remainder's L³
/// only as W → 0.
#[must_use]
pub fn cubic_extrapolation_mm3(ahead_mm: f64, window_mm: f64) -> f64 {
    let u = 1.0 + 2.0 * ahead_mm / window_mm;
    (0.5 * window_mm).powi(3) * (u * u * u - 0.6 * u)
}

/// The variance of a quadratic fitted to `n` dense points over `[−W, 0]`,
/// extrapolated to `L`, over one point's: `(1 + 3u² + 5·P₂(u)²)/n`,
/// u = 1 + 2L/W (Legendre polynomials are orthogonal over the window).
#[must_use]
pub fn extrapolation_variance_factor(ahead_mm: f64, window_mm: f64, spacing_mm: f64) -> f64 {
    let u = 1.0 + 2.0 * ahead_mm / window_mm;
    let p2 = 0.5 * (3.0 * u * u - 1.0);
    let n = (window_mm / spacing_mm).max(3.0);
    (1.0 + 3.0 * u * u + 5.0 * p2 * p2) / n
}

/// How far [`predict_ahead`] over `window_mm` of locations `spacing_mm`
/// apart is expected to miss the seam `ahead_mm` on (mm): the bias of the
/// seam's third derivative, `|c‴|·e(L, W)/6` ([`cubic_extrapolation_mm3`]),
/// plus twice the noise of the extrapolated point.
#[must_use]
pub fn extrapolation_miss_mm(
    shape: &SeamShape,
    ahead_mm: f64,
    window_mm: f64,
    spacing_mm: f64,
) -> f64 {
    let bias = shape.change_per_mm2 * cubic_extrapolation_mm3(ahead_mm, window_mm) / 6.0;
    let noise =
        shape.noise_mm * extrapolation_variance_factor(ahead_mm, window_mm, spacing_mm).sqrt();
    bias + 2.0 * noise
}

/// The fit windows [`best_window`] chooses from (mm): from
/// [`MIN_FIT_SPAN_MM`] to twice the 16 mm the move method judges the seam's
/// shape over — a window much longer than the stretch its shape was seen
/// on would reach back past bends it never saw (with 48 and 64 mm the sine
/// plate's waypoints ran out of the guard's limits).
pub const AHEAD_WINDOWS_MM: [f64; 11] =
    [4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0, 20.0, 24.0, 32.0];

/// The window of [`AHEAD_WINDOWS_MM`] with the least
/// [`extrapolation_miss_mm`] `ahead_mm` on for a seam of this `shape`, and
/// that miss: short where the seam's curvature changes, long where it does
/// not and only the noise counts.
#[must_use]
pub fn best_window(shape: &SeamShape, ahead_mm: f64, spacing_mm: f64) -> (f64, f64) {
    let longest = AHEAD_WINDOWS_MM[AHEAD_WINDOWS_MM.len() - 1];
    AHEAD_WINDOWS_MM
        .iter()
        .map(|&w| (w, extrapolation_miss_mm(shape, ahead_mm, w, spacing_mm)))
        .fold((longest, f64::INFINITY), |best, c| {
            if c.1 < best.1 { c } else { best }
        })
}

/// The [`SeamShape`] over the last `window_mm` of `taught`.
#[must_use]
pub fn seam_shape(taught: &[TaughtPoint], window_mm: f64) -> SeamShape {
    let Some(last) = taught.last() else {
        return SeamShape::default();
    };
    let pts = tail(taught, window_mm, 3);
    let fit_span = last.arc_mm - pts[0].arc_mm;
    if fit_span < MIN_FIT_SPAN_MM {
        return SeamShape::default();
    }
    let (s, p, _) = columns(pts);
    let h = fit_span.max(1e-6) * (1.0 + 1e-9);
    let Some(f) = local_fit(&s, &p, last.arc_mm, h, 3, Kernel::Uniform) else {
        return SeamShape::default();
    };
    let n1 = f.d1.norm_squared();
    if f.degree < 2 || !(n1 > 1e-12) {
        return SeamShape::default();
    }
    // Per unit arc of the seam: the parameter is the taught arc, |c′| ≈ 1.
    let t = f.d1 / n1.sqrt();
    let across = |v: Vector3<f64>| (v - t * v.dot(&t)).norm();
    let squares: f64 = s
        .iter()
        .zip(&p)
        .map(|(si, pi)| (f.at(si - last.arc_mm) - pi).norm_squared())
        .sum();
    let free = pts.len().saturating_sub(f.degree + 1).max(1);
    let noise_mm = (squares / free as f64).sqrt();
    // All of c‴, along the tangent too: fitted over a window behind, the
    // quadratic's error is the stretch's c‴ times e(L, W)/6, and its part
    // along the tangent there (−κ²·T) is across the seam L further on.
    let change_per_mm2 = if f.degree >= 3 {
        f.d3.norm() / (n1 * n1.sqrt())
    } else {
        0.0
    };
    // The scatter is across the seam, not along it: two axes of the three.
    let sigma = noise_mm / std::f64::consts::SQRT_2;
    SeamShape {
        curvature_per_mm: across(f.d2) / n1,
        change_per_mm2,
        change_noise_per_mm2: 317.5 * sigma / ((pts.len() as f64).sqrt() * fit_span.powi(3)),
        noise_mm,
    }
}

/// A location to store, and the seam's curvature there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stored {
    /// The location: origin on the measured seam point, x along the tangent,
    /// y in the surface, z toward the product.
    pub location: Location,
    /// Curvature of the fit at the new point (1/mm); 0 when unknown.
    pub curvature_per_mm: f64,
}

/// The location to store for the seam point measured as `measured`
/// (`pose : trans(xs,ys,zs) : rx(ρs)`, so its ys lies in the surface).
/// Tangent: the derivative of a local fit through the last locations and this
/// one when `fit_tangent`, else the chord from the previous location (the
/// paper's frame). With `fit_tangent`, the previous location's xs is kept
/// while the locations span less than [`MIN_FIT_SPAN_MM`]. The curvature
/// comes from the fit either way.
#[must_use]
pub fn stored_location(
    taught: &[TaughtPoint],
    measured: &Location,
    fit_tangent: bool,
    window_mm: f64,
) -> Stored {
    let origin = measured.position();
    let y_hint = measured.y_axis();
    let Some(prev) = taught.last() else {
        return Stored {
            location: *measured,
            curvature_per_mm: 0.0,
        };
    };
    let new_arc = prev.arc_mm + step_along(&prev.location, measured);
    let pts = tail(taught, window_mm, 3);
    let step = new_arc - prev.arc_mm;
    // This new point counts too.
    let degree = degree_of(distinct(pts, 0.5 * step) + 1);
    let (mut s, mut p, _) = columns(pts);
    s.push(new_arc);
    p.push(origin);
    let h = (new_arc - s[0]).max(1e-6) * (1.0 + 1e-9);
    let fit = local_fit(&s, &p, new_arc, h, degree, Kernel::Uniform);
    let curvature_per_mm = fit
        .filter(|f| f.degree == 2)
        .map_or(0.0, |f| f.curvature_per_mm());
    let chord = origin - prev.location.position();
    let tangent = match fit {
        _ if fit_tangent && new_arc - s[0] < MIN_FIT_SPAN_MM => prev.location.x_axis(),
        Some(f) if fit_tangent && f.degree >= 1 => f.d1,
        _ => chord,
    };
    let location = frame_along(&origin, &tangent, &y_hint)
        .or_else(|| frame_along(&origin, &measured.x_axis(), &y_hint))
        .unwrap_or(*measured);
    Stored {
        location,
        curvature_per_mm,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::devices::SeamPoint;

    /// Locations `step` mm of arc apart along `c(arc)`, with x along its
    /// tangent (a finite difference) and y toward `y_hint(arc)`.
    fn along(
        c: &dyn Fn(f64) -> Vector3<f64>,
        y_hint: &dyn Fn(f64) -> Vector3<f64>,
        step: f64,
        length: f64,
    ) -> Vec<TaughtPoint> {
        let n = (length / step).round() as usize;
        (0..=n)
            .map(|i| {
                let arc = i as f64 * step;
                let t = c(arc + 1e-4) - c(arc - 1e-4);
                let location = frame_along(&c(arc), &t, &y_hint(arc)).expect("a frame");
                TaughtPoint {
                    index: i,
                    location,
                    point: SeamPoint {
                        xs_mm: 0.0,
                        ys_mm: 0.0,
                        zs_mm: 0.0,
                        rho_deg: 0.0,
                    },
                    arc_mm: arc,
                    step_mm: step,
                    t_s: 0.0,
                }
            })
            .collect()
    }

    fn circle(r: f64) -> impl Fn(f64) -> Vector3<f64> {
        move |s: f64| Vector3::new(r * (s / r).sin(), r * (1.0 - (s / r).cos()), 0.0)
    }

    /// The shipped helix: radius 20 mm, c = lead/2π = 10 mm (κ = 0.04,
    /// τ = 0.02 /mm), by arc length.
    fn helix(s: f64) -> Vector3<f64> {
        let (r, c) = (20.0_f64, 10.0_f64);
        let phi = s / (r * r + c * c).sqrt();
        Vector3::new(r * phi.cos(), r * phi.sin(), c * phi)
    }

    /// The distance from `p` to the curve `c` (sampled finely).
    fn distance_to(c: &dyn Fn(f64) -> Vector3<f64>, p: &Vector3<f64>, upto: f64) -> f64 {
        (0..=(upto * 100.0) as usize)
            .map(|i| (c(i as f64 * 0.01) - p).norm())
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn a_quadratics_miss_from_a_cubic_extrapolated_is_its_legendre_remainder() {
        for (l, w) in [(9.0, 10.0), (14.0, 28.0), (4.0, 16.0)] {
            let s: Vec<f64> = (0..=(w / 0.05) as usize)
                .map(|i| -w + i as f64 * 0.05)
                .collect();
            let v: Vec<Vector3<f64>> = s
                .iter()
                .map(|x| Vector3::new(0.0, x * x * x, 0.0))
                .collect();
            let f = local_fit(&s, &v, 0.0, w * (1.0 + 1e-9), 2, Kernel::Uniform).expect("fits");
            let miss = l * l * l - f.at(l).y;
            let model = cubic_extrapolation_mm3(l, w);
            assert!(
                (miss / model - 1.0).abs() < 0.02,
                "L {l}, W {w}: {miss} against {model}"
            );
        }
        // 6.8·L³ at W = 2L, against the Taylor remainder's L³.
        assert!((cubic_extrapolation_mm3(5.0, 10.0) / 125.0 - 6.8).abs() < 1e-12);
    }

    #[test]
    fn the_noise_factor_of_the_extrapolated_point_is_the_fits() {
        for (l, w) in [(5.0, 10.0), (9.0, 10.0), (10.0, 24.0)] {
            let s: Vec<f64> = (0..=(10.0 * w) as usize)
                .map(|i| -w + i as f64 * 0.1)
                .collect();
            let v = vec![Vector3::zeros(); s.len()];
            // The same fit, centred where it is extrapolated to.
            let f = local_fit(&s, &v, l, (w + l) * (1.0 + 1e-9), 2, Kernel::Uniform).expect("fits");
            let model = extrapolation_variance_factor(l, w, 0.1);
            assert!(
                (model / f.variance_factor - 1.0).abs() < 0.1,
                "L {l}, W {w}: {model} against {}",
                f.variance_factor
            );
        }
    }

    #[test]
    fn the_shape_finds_the_third_derivative_of_a_circle_and_of_the_helix() {
        // A circle's c‴ is its tangent turning, −κ²·T.
        let r = 25.0;
        let c = circle(r);
        let pts = along(&c, &|s| c(s) - Vector3::new(0.0, r, 0.0), 0.5, 30.0);
        let sh = seam_shape(&pts, 16.0);
        assert!((sh.curvature_per_mm - 1.0 / r).abs() < 2.5e-3, "{sh:?}");
        assert!(
            (sh.change_per_mm2 / (r * r).recip() - 1.0).abs() < 0.02,
            "{sh:?}"
        );
        // (A cubic leaves a circle's fourth derivative, 1 µm over 16 mm.)
        assert!(sh.noise_mm < 2e-3, "{sh:?}");
        // The helix's: κ·(τ·B − κ·T), |c‴| = κ·√(κ² + τ²).
        let radial = |s: f64| {
            let p = helix(s);
            Vector3::new(p.x, p.y, 0.0)
        };
        let pts = along(&helix, &radial, 0.5, 30.0);
        let sh = seam_shape(&pts, 16.0);
        assert!((sh.curvature_per_mm - 0.04).abs() < 2e-3, "{sh:?}");
        let change = 0.04 * (0.04_f64.powi(2) + 0.02_f64.powi(2)).sqrt();
        assert!((sh.change_per_mm2 / change - 1.0).abs() < 0.05, "{sh:?}");
        // Exact geometry: the estimate's noise (317.5·σ/(√n·W³)) is the
        // cubic's misfit only, and freeing |c‴| of it changes nothing; an
        // |c‴| no larger than its noise alone gives is none.
        assert!(sh.change_noise_per_mm2 < 2e-5, "{sh:?}");
        let noisy = SeamShape {
            change_per_mm2: 2f64.sqrt() * 3e-4,
            change_noise_per_mm2: 3e-4,
            ..sh
        };
        assert!(noisy.unbiased().change_per_mm2 < 1e-9);
        assert!((sh.unbiased().change_per_mm2 / sh.change_per_mm2 - 1.0).abs() < 1e-3);
        // Too little seam for a cubic: nothing known.
        assert_eq!(seam_shape(&pts[..6], 16.0), SeamShape::default());
    }

    #[test]
    fn far_ahead_of_dense_locations_the_move_prediction_stays_on_the_seam() {
        // 13 mm of the helix taught every 0.5 mm, predicted 9 mm on (the
        // look-ahead at 50 mm/s as it was, 3 mm + 0.06 s·v + v²/2a plus a
        // waypoint): the stops' rule counts locations Δ/2 = 4.5 mm apart as
        // one, fits a line and misses by millimetres; a quadratic over the
        // last 10 mm does not.
        let radial = |s: f64| {
            let p = helix(s);
            Vector3::new(p.x, p.y, 0.0)
        };
        let pts = along(&helix, &radial, 0.5, 13.0);
        let stops = predict_next(&pts, 9.0, 14.5).expect("a pose");
        let dense = predict_ahead(&pts, 9.0, 10.0, 0.5).expect("a pose");
        let off_stops = distance_to(&helix, &stops.position(), 30.0);
        let off_dense = distance_to(&helix, &dense.position(), 30.0);
        assert!(off_stops > 1.0, "{off_stops} mm");
        assert!(
            off_dense < 0.6 && off_stops > 4.0 * off_dense,
            "{off_dense} mm against {off_stops} mm"
        );
        // And its xs is along the seam there.
        let t = (helix(22.0 + 1e-4) - helix(22.0 - 1e-4)).normalize();
        let along = dense.x_axis().dot(&t);
        assert!(
            along > 8f64.to_radians().cos(),
            "{}°",
            along.acos().to_degrees()
        );
        // Below MIN_FIT_SPAN_MM the locations carry the start's xs
        // (`stored_location`); the move's prediction takes a fitted line's
        // direction instead.
        let start = *pts[0].location.rotation();
        let first: Vec<TaughtPoint> = pts[..6]
            .iter()
            .map(|t| TaughtPoint {
                location: Location::from_parts(t.location.position(), start),
                ..*t
            })
            .collect();
        let short = predict_ahead(&first, 3.0, 10.0, 0.5).expect("a pose");
        let carried = predict_next(&first, 3.0, 10.0).expect("a pose");
        let truth = helix(5.5);
        assert!(
            (short.position() - truth).norm() < (carried.position() - truth).norm(),
            "{short} {carried}"
        );
    }

    #[test]
    fn the_orientation_ahead_is_the_seams_there_and_barely_moved_by_the_newest_point() {
        // A circle of 25 mm taught every 0.5 mm over 30 mm, the orientation
        // 6 mm past its last location: along the circle's tangent there
        // (the line over 16 mm alone lags it by 8 + 6 mm of turn, 32°).
        let r = 25.0;
        let c = circle(r);
        let up = |_: f64| Vector3::new(0.0, 0.0, 1.0);
        let y = |s: f64| up(s).cross(&(c(s + 1e-4) - c(s - 1e-4)));
        let pts = along(&c, &y, 0.5, 30.0);
        let rot = orientation_ahead(&pts, 6.0, 16.0, 24.0).expect("a frame");
        let t = (c(36.0 + 1e-4) - c(36.0 - 1e-4)).normalize();
        let off_deg = rot.column(0).dot(&t).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(off_deg < 1.0, "{off_deg}°");
        // The newest location moved 0.1 mm across the seam (a tool's error
        // turned with the flange): the orientation turns by less than
        // 0.35 × 0.1 rad, where the position's quadratic over 8 mm, 6 mm
        // ahead, turns 8 times as much — the loop that ran away.
        let mut moved = pts.clone();
        let last = moved.last_mut().expect("a point");
        let n = last.location.y_axis();
        last.location = Location::from_parts(
            last.location.position() + 0.1 * n,
            *last.location.rotation(),
        );
        let turned = |a: &Matrix3<f64>, b: &Matrix3<f64>| {
            a.column(0).dot(&b.column(0)).clamp(-1.0, 1.0).acos()
        };
        let o = turned(
            &rot,
            &orientation_ahead(&moved, 6.0, 16.0, 24.0).expect("a frame"),
        );
        let p = turned(
            predict_ahead(&pts, 6.0, 8.0, 0.5)
                .expect("a pose")
                .rotation(),
            predict_ahead(&moved, 6.0, 8.0, 0.5)
                .expect("a pose")
                .rotation(),
        );
        assert!(o < 0.35 * 0.1, "{o} rad");
        assert!(p > 8.0 * o, "{p} rad against {o} rad");
        // Too short a stretch for a line: none.
        assert!(orientation_ahead(&pts[..6], 6.0, 16.0, 24.0).is_none());
    }
}
