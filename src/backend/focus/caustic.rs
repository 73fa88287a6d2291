//! The caustic and its ISO 11146 fit: `d(s)² = d0² + Θ_s²·(s − s0)²`, a
//! hyperbola in the scan position s, fitted as the parabola
//! `d² = A + B·s + C·s²` by weighted least squares
//! ([`crate::backend::tcp::lsq`]), then `s0 = −B/2C`, `d0² = A − B²/4C`,
//! `Θ_s = √C`. The scan runs along world z; a beam tilted against the plane
//! normal crosses the plane obliquely, so the divergence along the beam is
//! `Θ = Θ_s·|b·n| / |ẑ·n|`, the Rayleigh length `zR = d0/Θ` and
//! `M² = π·d0·Θ / (4λ)` (D4σ diameters, full angle).
//!
//! The analyzer's D4σ diameters along its x and y are the beam's own
//! diameter stretched by the oblique section; the stretch follows from the
//! commanded beam direction and the plane, and is divided out.

use nalgebra::{DMatrix, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::backend::devices::BeamMeasurement;
use crate::backend::procedure::CausticSummary;
use crate::backend::tcp::lsq::{self, FitOptions, LsqError};
use crate::geometry::Location;
pub use crate::model::caustic::{CausticAxes, CausticFit};

/// The analyzer's measurement plane and the beam's direction at a scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanGeometry {
    /// The measurement plane (its z = 0), world.
    pub plane: Location,
    /// The commanded beam direction (the laser tool's z axis), world.
    pub beam: Vector3<f64>,
    /// The scan direction (world z).
    pub scan: Vector3<f64>,
}

impl ScanGeometry {
    /// How much the oblique section stretches the D4σ diameter along the
    /// plane's x and y: `√(eᵀ·M·(I − b·bᵀ)·Mᵀ·e)`, `M = I − b·nᵀ/(b·n)`.
    #[must_use]
    pub fn stretch(&self) -> [f64; 2] {
        let n = self.plane.z_axis();
        let b = self.beam.normalize();
        let m = Matrix3::identity() - b * n.transpose() / b.dot(&n);
        let s = m * (Matrix3::identity() - b * b.transpose()) * m.transpose();
        let f = |e: Vector3<f64>| (e.transpose() * s * e)[(0, 0)].max(1e-12).sqrt();
        [f(self.plane.x_axis()), f(self.plane.y_axis())]
    }

    /// `|b·n| / |ẑ·n|`: divergence along the beam per divergence along the scan.
    #[must_use]
    pub fn obliquity(&self) -> f64 {
        let n = self.plane.z_axis();
        self.beam.normalize().dot(&n).abs() / self.scan.normalize().dot(&n).abs()
    }
}

/// One plane of a caustic scan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CausticPlane {
    /// Scan position: offset of the commanded focus along world z (mm).
    pub s_mm: f64,
    /// World z of the commanded focus (mm).
    pub z_mm: f64,
    /// The beam's diameter, the oblique stretch divided out, mean of x and y (µm).
    pub d_um: f64,
    /// The analyzer's raw D4σ diameters (µm).
    pub d4s_um: [f64; 2],
    /// The beam centroid in the analyzer plane (mm).
    pub centroid_mm: [f64; 2],
}

impl CausticPlane {
    /// A plane from a measurement at scan position `s_mm`.
    #[must_use]
    pub fn new(s_mm: f64, z_mm: f64, m: &BeamMeasurement, stretch: [f64; 2]) -> Self {
        let d4s_um = [m.d4s_x_um, m.d4s_y_um];
        Self {
            s_mm,
            z_mm,
            d_um: 0.5 * (d4s_um[0] / stretch[0] + d4s_um[1] / stretch[1]),
            d4s_um,
            centroid_mm: [m.centroid_x_mm, m.centroid_y_mm],
        }
    }
}

/// The noise the fit weights with.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeamNoise {
    /// Robot positioning error per axis per move, 1σ (µm).
    pub robot_um: f64,
    /// The analyzer's diameter noise per axis, 1σ (% of the diameter).
    pub diameter_pct: f64,
    /// The analyzer's centroid noise, 1σ (µm).
    pub centroid_um: f64,
}

impl CausticFit {
    /// The summary the procedure events carry.
    #[must_use]
    pub fn summary(&self) -> CausticSummary {
        CausticSummary {
            z0_mm: self.z0_mm,
            z0_sigma_mm: self.s0_sigma_um * 1e-3,
            d0_um: self.d0_um,
            theta_mrad: self.theta_mrad,
            rayleigh_mm: self.rayleigh_mm,
            m2: self.m2,
        }
    }
}

/// Why a caustic cannot be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CausticError {
    /// Too few planes.
    #[error("a caustic fit needs at least 5 planes, got {0}")]
    TooFew(usize),
    /// The diameters do not form a waist (no minimum inside, or d0² < 0).
    #[error(
        "the diameters show no waist (d² = {a:.0} + {b:.1}·s + {c:.2}·s² µm²): the focus is outside the scan"
    )]
    NoWaist {
        /// A.
        a: f64,
        /// B.
        b: f64,
        /// C.
        c: f64,
    },
    /// The least-squares fit failed.
    #[error("caustic fit: {0}")]
    Fit(#[from] LsqError),
}

/// Fit the caustic (`z_of_s` maps a scan position to the commanded focus's world z).
///
/// # Errors
/// Too few planes, no waist inside, a singular fit.
pub fn fit_caustic(
    planes: &[CausticPlane],
    geo: &ScanGeometry,
    noise: &BeamNoise,
    wavelength_nm: f64,
    z_of_s: impl Fn(f64) -> f64,
) -> Result<CausticFit, CausticError> {
    if planes.len() < 5 {
        return Err(CausticError::TooFew(planes.len()));
    }
    let y: Vec<f64> = planes.iter().map(|p| p.d_um * p.d_um).collect();
    let model = |p: &[f64]| -> Vec<f64> {
        planes
            .iter()
            .map(|pl| p[0] + p[1] * pl.s_mm + p[2] * pl.s_mm * pl.s_mm)
            .collect()
    };
    let mut opt = FitOptions::uniform(3, 1.0);
    // The model is linear: the second step only polishes rounding (µm²).
    opt.tolerance = 1e-3;
    // First unweighted (relative to d², the diameter noise is relative),
    // then weighted by the model's own σ of d² (diameter and robot noise).
    let mut w = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        y.len(),
        y.iter().map(|v| 1.0 / v.max(1.0)),
    ));
    let mut p0 = vec![0.0; 3];
    let mut fit = lsq::fit(&model, &y, &w, &p0, &opt)?;
    let rel = noise.diameter_pct * 1e-2 / 2f64.sqrt();
    let sigma_s_mm = (noise.robot_um * 1e-3).max(1e-6);
    for _ in 0..2 {
        let (a, b, c) = (fit.p[0], fit.p[1], fit.p[2]);
        let sig: Vec<f64> = planes
            .iter()
            .map(|pl| {
                let d2 = (a + b * pl.s_mm + c * pl.s_mm * pl.s_mm).max(1.0);
                // σ(d²) from the diameter noise (2·d²·rel) and from the robot's
                // error along the scan (|∂d²/∂s|·σs).
                let from_d = 2.0 * d2 * rel;
                let from_s = (b + 2.0 * c * pl.s_mm).abs() * sigma_s_mm;
                from_d.hypot(from_s).max(1e-6 * d2)
            })
            .collect();
        w = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            sig.len(),
            sig.iter().map(|s| 1.0 / s),
        ));
        p0.copy_from_slice(&fit.p);
        fit = lsq::fit(&model, &y, &w, &p0, &opt)?;
    }
    let (a, b, c) = (fit.p[0], fit.p[1], fit.p[2]);
    let d0_sq = a - b * b / (4.0 * c);
    if !(c > 0.0 && d0_sq > 0.0) {
        return Err(CausticError::NoWaist { a, b, c });
    }
    let s0 = -b / (2.0 * c);
    // Delta method: ∂s0/∂(A, B, C) = (0, −1/2C, B/2C²).
    let g = nalgebra::Vector3::new(0.0, -1.0 / (2.0 * c), b / (2.0 * c * c));
    let cov = nalgebra::Matrix3::from_fn(|i, j| fit.cov[(i, j)]);
    let s0_var = (g.transpose() * cov * g)[(0, 0)].max(0.0);
    let d0 = d0_sq.sqrt();
    let theta = c.sqrt() * geo.obliquity(); // µm per mm = mrad
    let rayleigh_mm = d0 / theta;
    let lambda_mm = wavelength_nm * 1e-6;
    let m2 = std::f64::consts::PI * (d0 * 1e-3) * (theta * 1e-3) / (4.0 * lambda_mm);
    let zr_s = d0 / c.sqrt();
    Ok(CausticFit {
        s0_mm: s0,
        s0_sigma_um: s0_var.sqrt() * 1e3,
        z0_mm: z_of_s(s0),
        d0_um: d0,
        theta_mrad: theta,
        rayleigh_mm,
        m2,
        planes: planes.len(),
        within_rayleigh: planes
            .iter()
            .filter(|p| (p.s_mm - s0).abs() <= zr_s)
            .count(),
        chi2: fit.chi2,
        theta_scan_mrad: c.sqrt(),
    })
}

/// Fit the caustic along the analyzer's x and y separately: each D4σ
/// diameter with its own oblique stretch divided out, then [`fit_caustic`].
///
/// # Errors
/// As [`fit_caustic`], for either axis.
pub fn fit_caustic_axes(
    planes: &[CausticPlane],
    geo: &ScanGeometry,
    noise: &BeamNoise,
    wavelength_nm: f64,
    z_of_s: impl Fn(f64) -> f64,
) -> Result<CausticAxes, CausticError> {
    let stretch = geo.stretch();
    let axis = |k: usize| -> Vec<CausticPlane> {
        planes
            .iter()
            .map(|p| CausticPlane {
                d_um: p.d4s_um[k] / stretch[k],
                ..*p
            })
            .collect()
    };
    Ok(CausticAxes {
        x: fit_caustic(&axis(0), geo, noise, wavelength_nm, &z_of_s)?,
        y: fit_caustic(&axis(1), geo, noise, wavelength_nm, &z_of_s)?,
    })
}

/// Where the waist crosses the plane, from the centroids.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WaistCentroid {
    /// The centroid at s0 (mm).
    pub at_mm: [f64; 2],
    /// Its 1σ (µm).
    pub sigma_um: [f64; 2],
    /// How the centroid walks with s (mm per mm).
    pub slope: [f64; 2],
}

/// The centroid where the waist crosses the plane: a weighted straight-line
/// fit of each centroid coordinate against s, evaluated at `s0`.
///
/// # Errors
/// Too few planes or a singular fit.
pub fn centroid_at(
    planes: &[CausticPlane],
    s0_mm: f64,
    geo: &ScanGeometry,
    noise: &BeamNoise,
) -> Result<WaistCentroid, LsqError> {
    let n = planes.len();
    let mut at = [0.0; 2];
    let mut sigma = [0.0; 2];
    let mut slope = [0.0; 2];
    // A tilted beam walks across the plane as the scan moves: the robot's
    // error along the scan then moves the centroid by tan(tilt) too.
    let tilt_tan = {
        let c = geo
            .beam
            .normalize()
            .dot(&geo.plane.z_axis())
            .abs()
            .clamp(1e-6, 1.0);
        (1.0 - c * c).sqrt() / c
    };
    let s_c = ((noise.robot_um * 1e-3).powi(2) * (1.0 + tilt_tan * tilt_tan)
        + (noise.centroid_um * 1e-3).powi(2))
    .sqrt()
    .max(1e-6);
    let w = DMatrix::identity(n, n) / s_c;
    for k in 0..2 {
        let y: Vec<f64> = planes.iter().map(|p| p.centroid_mm[k]).collect();
        let f = |p: &[f64]| -> Vec<f64> {
            planes
                .iter()
                .map(|pl| p[0] + p[1] * (pl.s_mm - s0_mm))
                .collect()
        };
        let fit = lsq::fit(&f, &y, &w, &[0.0, 0.0], &FitOptions::uniform(2, 1e-3))?;
        at[k] = fit.p[0];
        sigma[k] = fit.sigma(0) * 1e3;
        slope[k] = fit.p[1];
    }
    Ok(WaistCentroid {
        at_mm: at,
        sigma_um: sigma,
        slope,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(s: f64, d: f64, c: [f64; 2]) -> CausticPlane {
        let m = BeamMeasurement {
            t_s: 0.0,
            d4s_x_um: d,
            d4s_y_um: d,
            centroid_x_mm: c[0],
            centroid_y_mm: c[1],
            power_w: 100.0,
        };
        CausticPlane::new(s, s, &m, [1.0, 1.0])
    }

    #[test]
    fn exact_hyperbola_gives_its_parameters() {
        // d0 = 300 µm, zR = 2.5 mm, waist at s = 0.7 mm; the centroid walks
        // 0.2 mm per mm in x from 1.0 mm at the waist.
        let (d0, zr, s0) = (300.0, 2.5, 0.7);
        let planes: Vec<CausticPlane> = (0..17)
            .map(|i| {
                let s = s0 - 7.5 + 15.0 * f64::from(i) / 16.0;
                let d = d0 * (1.0 + ((s - s0) / zr).powi(2)).sqrt();
                plane(s, d, [1.0 + 0.2 * (s - s0), -0.3])
            })
            .collect();
        let geo = ScanGeometry {
            plane: Location::identity(),
            beam: -Vector3::z(),
            scan: Vector3::z(),
        };
        let noise = BeamNoise {
            robot_um: 50.0,
            diameter_pct: 1.0,
            centroid_um: 3.0,
        };
        let f = fit_caustic(&planes, &geo, &noise, 1064.0, |s| s).expect("fits");
        assert!((f.s0_mm - s0).abs() < 1e-9, "{f:?}");
        assert!(
            (f.d0_um - d0).abs() < 1e-6 && (f.rayleigh_mm - zr).abs() < 1e-9,
            "{f:?}"
        );
        // M² = π d0 Θ / 4λ with Θ = d0 / zR.
        let m2 = std::f64::consts::PI * 0.3 * (0.3 / 2.5) / (4.0 * 1.064e-3);
        assert!((f.m2 - m2).abs() < 1e-6, "{} vs {m2}", f.m2);
        assert!(f.s0_sigma_um > 0.0 && f.s0_sigma_um < 100.0, "{f:?}");
        let c = centroid_at(&planes, f.s0_mm, &geo, &noise).expect("line");
        assert!((c.at_mm[0] - 1.0).abs() < 1e-9 && (c.at_mm[1] + 0.3).abs() < 1e-9);
        assert!((c.slope[0] - 0.2).abs() < 1e-9);
    }

    #[test]
    fn astigmatic_beam_fitted_per_axis() {
        // x: d0 = 300 µm, zR = 2.5 mm, waist at s = +0.5; y: 330 µm, 3.0 mm,
        // waist at −0.4. Exact hyperbolas, normal incidence.
        let hyper = |d0: f64, zr: f64, s0: f64, s: f64| d0 * (1.0 + ((s - s0) / zr).powi(2)).sqrt();
        let planes: Vec<CausticPlane> = (0..21)
            .map(|i| {
                let s = -8.0 + 16.0 * f64::from(i) / 20.0;
                let m = BeamMeasurement {
                    t_s: 0.0,
                    d4s_x_um: hyper(300.0, 2.5, 0.5, s),
                    d4s_y_um: hyper(330.0, 3.0, -0.4, s),
                    centroid_x_mm: 0.0,
                    centroid_y_mm: 0.0,
                    power_w: 100.0,
                };
                CausticPlane::new(s, 100.0 + s, &m, [1.0, 1.0])
            })
            .collect();
        let geo = ScanGeometry {
            plane: Location::identity(),
            beam: -Vector3::z(),
            scan: Vector3::z(),
        };
        let noise = BeamNoise {
            robot_um: 0.0,
            diameter_pct: 1.0,
            centroid_um: 0.0,
        };
        let a = fit_caustic_axes(&planes, &geo, &noise, 1064.0, |s| 100.0 + s).expect("fits");
        assert!(
            (a.x.z0_mm - 100.5).abs() < 1e-9 && (a.y.z0_mm - 99.6).abs() < 1e-9,
            "{a:?}"
        );
        assert!((a.astigmatism_mm() - 0.9).abs() < 1e-9);
        assert!((a.x.d0_um - 300.0).abs() < 1e-6 && (a.y.rayleigh_mm - 3.0).abs() < 1e-9);
        // M² = π·d0·Θ/(4λ), Θ = d0/zR: x 0.3·0.12, y 0.33·0.11 (mm, rad).
        let m2 = |d0_mm: f64, zr_mm: f64| {
            std::f64::consts::PI * d0_mm * (d0_mm / zr_mm) / (4.0 * 1.064e-3)
        };
        assert!((a.x.m2 - m2(0.3, 2.5)).abs() < 1e-9 && (a.y.m2 - m2(0.33, 3.0)).abs() < 1e-9);
        // The fitted diameter at a plane is the hyperbola's.
        assert!((a.y.d_at_um(2.0) - hyper(330.0, 3.0, -0.4, 2.0)).abs() < 1e-6);
    }

    #[test]
    fn no_waist_inside_is_an_error() {
        // Diameters growing linearly: the parabola opens the wrong way or d0² < 0.
        let planes: Vec<CausticPlane> = (0..9)
            .map(|i| plane(f64::from(i), 2000.0 - 100.0 * f64::from(i), [0.0; 2]))
            .collect();
        let geo = ScanGeometry {
            plane: Location::identity(),
            beam: -Vector3::z(),
            scan: Vector3::z(),
        };
        let noise = BeamNoise {
            robot_um: 50.0,
            diameter_pct: 1.0,
            centroid_um: 3.0,
        };
        let e = fit_caustic(&planes, &geo, &noise, 1064.0, |s| s);
        assert!(matches!(e, Err(CausticError::NoWaist { .. })), "{e:?}");
    }

    #[test]
    fn oblique_stretch() {
        // A beam tilted 30° about the plane's y axis stretches x by 1/cos 30°.
        let b = Location::rx(180.0) * Location::ry(30.0);
        let geo = ScanGeometry {
            plane: Location::identity(),
            beam: b.z_axis(),
            scan: Vector3::z(),
        };
        let [sx, sy] = geo.stretch();
        assert!((sx - 1.0 / 30f64.to_radians().cos()).abs() < 1e-12 && (sy - 1.0).abs() < 1e-12);
        assert!((geo.obliquity() - 30f64.to_radians().cos()).abs() < 1e-12);
    }
}
