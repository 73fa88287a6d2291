//! Validating one `[[workpiece]]` table: its kind, the keys that kind takes
//! (any other is refused by name), each size within the cell, and its gaps.

use toml::Spanned;

use super::file::WorkpieceSpec;
use super::parse::Ctx;
use super::parse::ScenarioError;
use crate::sim::bounds;
use crate::sim::workpiece::{SeamShape, Workpiece, polyline_corners_fit};

impl Ctx<'_> {
    pub(super) fn workpiece(
        &self,
        i: usize,
        w: &Spanned<WorkpieceSpec>,
    ) -> Result<Workpiece, ScenarioError> {
        let table_span = Some(w.span());
        let w = w.get_ref();
        let k = |name: &str| format!("workpiece[{}].{name}", i + 1);
        let kind = w.kind.get_ref().as_str();
        let frame = self.frame(&w.frame, &k("frame"))?;

        // Which keys each kind takes; any other shape key is an error.
        let allowed: &[&str] = match kind {
            "calibration_plates" => &["length", "width", "unevenness_um", "unevenness_wavelength"],
            "line" => &["length"],
            "arc" => &["radius", "angle_deg"],
            "sine" => &["length", "amplitude", "wavelength"],
            "polyline" => &["points", "corner_radius"],
            "helix" => &["radius", "lead", "length", "start_deg"],
            other => {
                return Err(self.err(
                    Some(w.kind.span()),
                    &k("kind"),
                    format!(
                        "unknown workpiece kind \"{other}\" (expected calibration_plates, line, arc, sine, polyline or helix)"
                    ),
                ));
            }
        };
        let present: [(&str, Option<std::ops::Range<usize>>); 12] = [
            ("length", w.length.as_ref().map(Spanned::span)),
            ("width", w.width.as_ref().map(Spanned::span)),
            ("unevenness_um", w.unevenness_um.as_ref().map(Spanned::span)),
            (
                "unevenness_wavelength",
                w.unevenness_wavelength.as_ref().map(Spanned::span),
            ),
            ("radius", w.radius.as_ref().map(Spanned::span)),
            ("angle_deg", w.angle_deg.as_ref().map(Spanned::span)),
            ("amplitude", w.amplitude.as_ref().map(Spanned::span)),
            ("wavelength", w.wavelength.as_ref().map(Spanned::span)),
            ("points", w.points.as_ref().map(Spanned::span)),
            ("corner_radius", w.corner_radius.as_ref().map(Spanned::span)),
            ("lead", w.lead.as_ref().map(Spanned::span)),
            ("start_deg", w.start_deg.as_ref().map(Spanned::span)),
        ];
        for (name, span) in &present {
            if let Some(span) = span
                && !allowed.contains(name)
            {
                return Err(self.err(
                    Some(span.clone()),
                    &k(name),
                    format!(
                        "does not apply to a workpiece of kind \"{kind}\" (it takes: {})",
                        allowed.join(", ")
                    ),
                ));
            }
        }
        let req = |v: &Option<Spanned<f64>>,
                   name: &str|
         -> Result<(f64, std::ops::Range<usize>), ScenarioError> {
            v.as_ref().map(|s| (*s.get_ref(), s.span())).ok_or_else(|| {
                self.err(
                    table_span.clone(),
                    &k(name),
                    format!("missing: a workpiece of kind \"{kind}\" needs it"),
                )
            })
        };
        // Required, positive and within the cell: a length along the seam,
        // or a size (radius, lead, wavelength).
        let bounded =
            |v: &Option<Spanned<f64>>, name: &str, max: f64| -> Result<f64, ScenarioError> {
                let (x, span) = req(v, name)?;
                self.bounded(x, Some(span), &k(name), max)
            };
        let length = |v: &Option<Spanned<f64>>| bounded(v, "length", bounds::MAX_LENGTH_MM);
        let size = |v: &Option<Spanned<f64>>, name: &str| bounded(v, name, bounds::MAX_SIZE_MM);
        let opt =
            |v: &Option<Spanned<f64>>, default: f64| v.as_ref().map_or(default, |s| *s.get_ref());

        let shape = match kind {
            "calibration_plates" => SeamShape::CalibrationPlates {
                length: match &w.length {
                    Some(_) => length(&w.length)?,
                    None => 300.0,
                },
                width: match &w.width {
                    Some(_) => size(&w.width, "width")?,
                    None => 100.0,
                },
                unevenness: match &w.unevenness_um {
                    Some(s) => {
                        let v =
                            self.non_negative(*s.get_ref(), Some(s.span()), &k("unevenness_um"))?;
                        if v > bounds::MAX_UNEVENNESS_UM {
                            return Err(self.err(
                                Some(s.span()),
                                &k("unevenness_um"),
                                format!(
                                    "{v} is larger than a welding cell allows (at most {})",
                                    bounds::MAX_UNEVENNESS_UM
                                ),
                            ));
                        }
                        v
                    }
                    None => 0.0,
                } * 1e-3,
                unevenness_wavelength: match &w.unevenness_wavelength {
                    Some(s) => {
                        let v = size(&w.unevenness_wavelength, "unevenness_wavelength")?;
                        self.min_wavelength(v, s.span(), &k("unevenness_wavelength"))?
                    }
                    None => 150.0,
                },
            },
            "line" => SeamShape::Line {
                length: length(&w.length)?,
            },
            "arc" => {
                let (angle_deg, span) = req(&w.angle_deg, "angle_deg")?;
                if !(angle_deg.abs() > 0.0 && angle_deg.abs() <= 350.0) {
                    return Err(self.err(
                        Some(span),
                        &k("angle_deg"),
                        format!("expected a swept angle 0 < |a| ≤ 350°, got {angle_deg}"),
                    ));
                }
                let radius = size(&w.radius, "radius")?;
                let arc_mm = radius * angle_deg.abs().to_radians();
                if arc_mm > bounds::MAX_LENGTH_MM {
                    return Err(self.err(
                        Some(span),
                        &k("angle_deg"),
                        format!(
                            "the arc is {arc_mm:.0} mm long, longer than a welding cell allows (at most {} mm)",
                            bounds::MAX_LENGTH_MM
                        ),
                    ));
                }
                SeamShape::Arc { radius, angle_deg }
            }
            "sine" => {
                let (amplitude, span) = req(&w.amplitude, "amplitude")?;
                if !(amplitude.abs() <= bounds::MAX_SIZE_MM) {
                    return Err(self.err(
                        Some(span),
                        &k("amplitude"),
                        format!(
                            "expected a finite number of at most ±{} mm, got {amplitude}",
                            bounds::MAX_SIZE_MM
                        ),
                    ));
                }
                let wavelength = size(&w.wavelength, "wavelength")?;
                if let Some(s) = &w.wavelength {
                    self.min_wavelength(wavelength, s.span(), &k("wavelength"))?;
                }
                SeamShape::Sine {
                    length: length(&w.length)?,
                    amplitude,
                    wavelength,
                }
            }
            "polyline" => {
                let pts = w.points.as_ref().ok_or_else(|| {
                    self.err(
                        table_span.clone(),
                        &k("points"),
                        "missing: a polyline needs at least two points [[x, y], ...]",
                    )
                })?;
                let points = pts.get_ref().clone();
                if points.len() < 2 || points.len() > bounds::MAX_POINTS {
                    return Err(self.err(
                        Some(pts.span()),
                        &k("points"),
                        format!(
                            "expected 2 to {} points [[x, y], ...], got {}",
                            bounds::MAX_POINTS,
                            points.len()
                        ),
                    ));
                }
                if let Some(c) = points
                    .iter()
                    .flatten()
                    .find(|c| !(c.abs() <= bounds::MAX_SIZE_MM))
                {
                    return Err(self.err(
                        Some(pts.span()),
                        &k("points"),
                        format!(
                            "a coordinate of {c} mm: expected finite numbers within ±{} mm",
                            bounds::MAX_SIZE_MM
                        ),
                    ));
                }
                let total_mm: f64 = points
                    .windows(2)
                    .map(|p| (p[0][0] - p[1][0]).hypot(p[0][1] - p[1][1]))
                    .sum();
                if total_mm > bounds::MAX_LENGTH_MM {
                    return Err(self.err(
                        Some(pts.span()),
                        &k("points"),
                        format!(
                            "the polyline is {total_mm:.0} mm long, longer than a welding cell allows (at most {} mm)",
                            bounds::MAX_LENGTH_MM
                        ),
                    ));
                }
                for pair in points.windows(2) {
                    if (pair[0][0] - pair[1][0]).hypot(pair[0][1] - pair[1][1]) < 1e-6 {
                        return Err(self.err(
                            Some(pts.span()),
                            &k("points"),
                            "two consecutive points coincide",
                        ));
                    }
                }
                let corner_radius = match &w.corner_radius {
                    Some(s) => {
                        let r =
                            self.non_negative(*s.get_ref(), Some(s.span()), &k("corner_radius"))?;
                        polyline_corners_fit(&points, r)
                            .map_err(|m| self.err(Some(s.span()), &k("corner_radius"), m))?;
                        r
                    }
                    None => 0.0,
                };
                SeamShape::Polyline {
                    points,
                    corner_radius,
                }
            }
            "helix" => SeamShape::Helix {
                radius: size(&w.radius, "radius")?,
                lead: size(&w.lead, "lead")?,
                length: length(&w.length)?,
                start_deg: match &w.start_deg {
                    Some(s) if !s.get_ref().is_finite() => {
                        return Err(self.err(
                            Some(s.span()),
                            &k("start_deg"),
                            "expected a finite number",
                        ));
                    }
                    _ => opt(&w.start_deg, 0.0),
                },
            },
            _ => unreachable!("kinds are checked above"),
        };
        if w.gaps.len() > bounds::MAX_POINTS {
            return Err(self.err(
                table_span.clone(),
                &k("gaps"),
                format!("{} gaps, at most {}", w.gaps.len(), bounds::MAX_POINTS),
            ));
        }
        for g in &w.gaps {
            if !(g[0] < g[1]) || !g[0].is_finite() || !g[1].is_finite() {
                return Err(self.err(
                    table_span.clone(),
                    &k("gaps"),
                    format!("a gap [from, to] needs from < to, got {g:?}"),
                ));
            }
        }
        let name = w.name.clone().unwrap_or_else(|| kind.replace('_', " "));
        Ok(Workpiece::new(name, frame, shape, w.gaps.clone()))
    }
}
