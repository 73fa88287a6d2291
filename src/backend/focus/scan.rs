//! Caustic scans: at one orientation of the assumed focus, move it along
//! world z through the analyzer's plane, one laser pulse and measurement per
//! plane, and fit the caustic. The first scan of a procedure is preceded by
//! a coarse search; every fine scan is re-centred until the waist lies in
//! its middle with at least 5 planes within one Rayleigh length
//! (ISO 11146: ≥ 10 planes, half of them within zR; 17 over ±3 zR here).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::caustic::{
    BeamNoise, CausticAxes, CausticError, CausticFit, CausticPlane, ScanGeometry, centroid_at,
    fit_caustic, fit_caustic_axes,
};
use super::laser::LaserSession;
use crate::backend::cell::Cell;
use crate::backend::procedure::{ProcedureContext, ProcedureError, ProcedureEvent};
use crate::backend::tcp::measure::Motion;
use crate::geometry::Location;

/// How the caustics are scanned.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ScanParams {
    /// Planes of a fine scan (≥ 10).
    pub planes: usize,
    /// Half range of a fine scan in Rayleigh lengths.
    pub range_rayleigh: f64,
    /// Planes of the coarse search.
    pub coarse_planes: usize,
    /// Half range of the coarse search (mm).
    pub coarse_range_mm: f64,
    /// How often the coarse search may move on when the waist is not inside.
    pub coarse_extensions: usize,
    /// Re-centrings of a fine scan at most.
    pub max_rescans: usize,
}

impl Default for ScanParams {
    fn default() -> Self {
        Self {
            planes: 17,
            range_rayleigh: 3.0,
            coarse_planes: 9,
            coarse_range_mm: 8.0,
            coarse_extensions: 3,
            max_rescans: 2,
        }
    }
}

/// One measured caustic.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Caustic {
    /// Which orientation ("0°", "yA +28°", "zA +120°").
    pub orientation: String,
    /// Rotations about the assumed focus's x, y, z (deg).
    pub angles_deg: [f64; 3],
    /// The calibration iteration it belongs to (1-based).
    pub iteration: usize,
    /// The orientation's pose of the assumed focus at s = 0 (world).
    pub base: Location,
    /// Every plane of the final fine scan.
    pub planes: Vec<CausticPlane>,
    /// Its fit.
    pub fit: CausticFit,
    /// The centroid where the waist crosses the plane (mm).
    pub centroid_mm: [f64; 2],
    /// Its 1σ (µm).
    pub centroid_sigma_um: [f64; 2],
    /// How the centroid walks with s (mm per mm).
    pub centroid_slope: [f64; 2],
    /// Planes measured for it, coarse search and rescans included.
    pub planes_measured: usize,
    /// The fit along the analyzer's x and y separately (astigmatism), when
    /// both axes show a waist.
    pub axes: Option<CausticAxes>,
}

/// What a scan needs besides the cell.
pub struct ScanCtx<'a> {
    /// The moves.
    pub motion: &'a mut Motion,
    /// The armed laser.
    pub laser: &'a mut LaserSession,
    /// The analyzer plane (world).
    pub plane: Location,
    /// The noise model.
    pub noise: BeamNoise,
    /// Wavelength (nm).
    pub wavelength_nm: f64,
    /// Scan settings.
    pub params: ScanParams,
}

fn fit_error(orientation: &str, e: &CausticError) -> ProcedureError {
    ProcedureError::Failed(format!("caustic at {orientation}: {e}"))
}

/// Measure planes at the scan positions `s_mm` (in order).
fn planes_at(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    sc: &mut ScanCtx<'_>,
    base: &Location,
    orientation: &str,
    s_mm: &[f64],
) -> Result<Vec<CausticPlane>, ProcedureError> {
    let geo = geometry(sc, base);
    let stretch = geo.stretch();
    let mut out = Vec::with_capacity(s_mm.len());
    for &s in s_mm {
        let pose = base.shift(0.0, 0.0, s);
        let what = format!("{orientation}, z {s:+.3} mm");
        sc.motion.move_to(cell, ctx, &pose, &what)?;
        let m = sc.laser.shot(cell, ctx, &what)?;
        ctx.emit(ProcedureEvent::Caustic {
            orientation: orientation.to_owned(),
            z_mm: pose.position().z,
            measurement: m,
        });
        out.push(CausticPlane::new(s, pose.position().z, &m, stretch));
    }
    Ok(out)
}

fn geometry(sc: &ScanCtx<'_>, base: &Location) -> ScanGeometry {
    ScanGeometry {
        plane: sc.plane,
        beam: base.z_axis(),
        scan: Vector3::z(),
    }
}

fn spread(center: f64, half: f64, n: usize) -> Vec<f64> {
    let n = n.max(2);
    (0..n)
        .map(|i| center + half * (2.0 * i as f64 / (n - 1) as f64 - 1.0))
        .collect()
}

/// Coarse search for the waist around s = 0: scan, fit; if the fit shows
/// no waist inside, move the window toward the smaller diameters. Returns
/// the waist position and the Rayleigh length along the scan (mm).
fn locate(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    sc: &mut ScanCtx<'_>,
    base: &Location,
    orientation: &str,
    measured: &mut usize,
) -> Result<(f64, f64), ProcedureError> {
    let p = sc.params;
    let mut center = 0.0;
    for attempt in 0..=p.coarse_extensions {
        let s = spread(center, p.coarse_range_mm, p.coarse_planes);
        let planes = planes_at(cell, ctx, sc, base, orientation, &s)?;
        *measured += planes.len();
        let geo = geometry(sc, base);
        let fit = fit_caustic(&planes, &geo, &sc.noise, sc.wavelength_nm, |x| x);
        if let Ok(f) = fit
            && (f.s0_mm - center).abs() <= p.coarse_range_mm
        {
            return Ok((f.s0_mm, f.rayleigh_mm / geo.obliquity()));
        }
        let smallest = planes
            .iter()
            .min_by(|a, b| a.d_um.total_cmp(&b.d_um))
            .map_or(center, |pl| pl.s_mm);
        let step = if smallest >= center { 1.0 } else { -1.0 } * 1.5 * p.coarse_range_mm;
        center += step;
        ctx.emit(ProcedureEvent::Log {
            message: format!(
                "{orientation}: no waist within the coarse scan {} (attempt {}), moving the search by {step:+.1} mm",
                if attempt == 0 { "at the start" } else { "" },
                attempt + 1
            ),
        });
    }
    Err(ProcedureError::Failed(format!(
        "caustic at {orientation}: no beam waist found within ±{:.0} mm of the assumed focus",
        p.coarse_range_mm * (1.0 + 1.5 * p.coarse_extensions as f64)
    )))
}

/// Which caustic to scan.
#[derive(Clone, Debug, PartialEq)]
pub struct CausticSpec {
    /// The orientation's pose of the assumed focus at s = 0 (world).
    pub base: Location,
    /// Its name ("0°", "yA +28°").
    pub orientation: String,
    /// Rotations about the assumed focus's x, y, z (deg).
    pub angles_deg: [f64; 3],
    /// The calibration iteration (1-based).
    pub iteration: usize,
    /// Expected waist position and Rayleigh length along the scan (mm);
    /// `None` runs the coarse search first.
    pub expect: Option<(f64, f64)>,
}

/// Scan and fit one caustic.
///
/// # Errors
/// STOP, abort, a refused move, a laser or analyzer failure, no waist.
pub fn caustic(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    sc: &mut ScanCtx<'_>,
    spec: &CausticSpec,
) -> Result<Caustic, ProcedureError> {
    let (base, orientation) = (&spec.base, spec.orientation.as_str());
    let mut measured = 0;
    let (mut center, mut zr) = match spec.expect {
        Some(e) => e,
        None => locate(cell, ctx, sc, base, orientation, &mut measured)?,
    };
    let p = sc.params;
    let geo = geometry(sc, base);
    let mut rescan = 0;
    loop {
        let s = spread(center, p.range_rayleigh * zr, p.planes);
        let planes = planes_at(cell, ctx, sc, base, orientation, &s)?;
        measured += planes.len();
        let fit = fit_caustic(&planes, &geo, &sc.noise, sc.wavelength_nm, |x| {
            base.position().z + x
        })
        .map_err(|e| fit_error(orientation, &e))?;
        let zr_s = fit.rayleigh_mm / geo.obliquity();
        let centred = (fit.s0_mm - center).abs() <= 0.5 * zr_s;
        let well_sampled = fit.within_rayleigh >= 5;
        if (centred && well_sampled) || rescan >= p.max_rescans {
            if !well_sampled {
                return Err(ProcedureError::Failed(format!(
                    "caustic at {orientation}: only {} planes within one Rayleigh length of the waist after {} rescans",
                    fit.within_rayleigh, p.max_rescans
                )));
            }
            let wc = centroid_at(&planes, fit.s0_mm, &geo, &sc.noise)
                .map_err(|e| fit_error(orientation, &CausticError::Fit(e)))?;
            ctx.emit(ProcedureEvent::CausticFit {
                orientation: orientation.to_owned(),
                fit: fit.summary(),
            });
            let axes = fit_caustic_axes(&planes, &geo, &sc.noise, sc.wavelength_nm, |x| {
                base.position().z + x
            })
            .ok();
            return Ok(Caustic {
                orientation: orientation.to_owned(),
                angles_deg: spec.angles_deg,
                iteration: spec.iteration,
                base: *base,
                planes,
                fit,
                centroid_mm: wc.at_mm,
                centroid_sigma_um: wc.sigma_um,
                centroid_slope: wc.slope,
                planes_measured: measured,
                axes,
            });
        }
        center = fit.s0_mm;
        zr = zr_s;
        rescan += 1;
    }
}

/// L of a caustic in the paper's sense: the distance of the real focus from
/// the plane along `e` (the unrotated beam direction), positive ahead:
/// `L = s0·(ẑ·n)/(e·n)`.
#[must_use]
pub fn distance_mm(c: &Caustic, plane: &Location, e: &Vector3<f64>) -> f64 {
    let n = plane.z_axis();
    c.fit.s0_mm * Vector3::z().dot(&n) / e.dot(&n)
}

/// Its 1σ (mm).
#[must_use]
pub fn distance_sigma_mm(c: &Caustic, plane: &Location, e: &Vector3<f64>) -> f64 {
    let n = plane.z_axis();
    (c.fit.s0_sigma_um * 1e-3 * Vector3::z().dot(&n) / e.dot(&n)).abs()
}

/// The tool file keeps every measured caustic with its planes.
impl crate::files::tool::CausticRecord {
    /// The record of a measured caustic.
    #[must_use]
    pub fn of(c: &Caustic) -> Self {
        Self {
            orientation: c.orientation.clone(),
            angles_deg: c.angles_deg,
            iteration: c.iteration,
            fit: c.fit,
            axes: c.axes,
            planes: c
                .planes
                .iter()
                .map(|p| crate::files::tool::PlaneRecord {
                    s_mm: p.s_mm,
                    z_mm: p.z_mm,
                    d4s_um: p.d4s_um,
                    d_um: p.d_um,
                    fit_d_um: c.fit.d_at_um(p.s_mm),
                    centroid_mm: p.centroid_mm,
                })
                .collect(),
        }
    }
}
