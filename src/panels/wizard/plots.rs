//! The wizards' plots: the verification like the paper's Fig. 4 (xs, ys, zs
//! against the rotation about each of the three axes, with the ±ε band) and
//! a caustic (D4σ diameters against z with the fitted hyperbola
//! d(z)² = d0² + Θ²(z − z0)² and the waist z0 marked).
//!
//! Both take plain data ([`Fig4`], [`CausticCurve`]) built from the reports
//! in one place (`super::reports`), so the plots know nothing of the
//! procedures' types.

use egui::{Color32, Sense, Stroke, Ui, Vec2, vec2};
use egui_plot::{
    FilledArea, GridInput, Line, LineStyle, MarkerShape, Plot, PlotPoints, Points, Span, VLine,
    uniform_grid_spacer,
};

use crate::ui::theme::Palette;

/// One sample of the verification (µm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fig4Point {
    /// The rotation about the axis (deg).
    pub angle_deg: f64,
    /// xs (µm).
    pub xs_um: f64,
    /// ys (µm).
    pub ys_um: f64,
    /// zs (µm).
    pub zs_um: f64,
}

/// The verification's data: per axis (xs, ys, zs) the samples, and the band.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fig4 {
    /// Samples per axis rotated about (xs, ys, zs).
    pub per_axis: [Vec<Fig4Point>; 3],
    /// The band ±ε (µm).
    pub band_um: f64,
    /// The largest rotation per axis (deg): the plots' x ranges.
    pub limits_deg: [f64; 3],
}

impl Fig4 {
    /// The largest |signal| of all samples (µm).
    #[must_use]
    pub fn max_abs_um(&self) -> f64 {
        self.per_axis
            .iter()
            .flatten()
            .map(|s| s.xs_um.abs().max(s.ys_um.abs()).max(s.zs_um.abs()))
            .fold(0.0, f64::max)
    }
}

/// Grid steps from the 1-2-5 series, labelled steps at least `label_px` apart.
fn nice_steps(g: &GridInput, label_px: f64) -> [f64; 3] {
    let per_point = g.base_step_size / 8.0;
    let want = (label_px * per_point).max(f64::MIN_POSITIVE);
    let decade = 10f64.powf(want.log10().floor());
    let large = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * decade)
        .find(|&s| s >= want)
        .unwrap_or(10.0 * decade);
    // Labelled medium steps stay on the 1-2-5 series: a large step of 5
    // is split into 1s, not 2.5s (which would print rounded).
    let mantissa = (large / decade).round();
    let medium = if (mantissa - 5.0).abs() < 1e-9 {
        large / 5.0
    } else {
        large / 2.0
    };
    [large / 10.0, medium, large]
}

/// A plot with the wizards' common settings: fixed, no interaction.
fn still_plot(id: &str, height: f32) -> Plot<'static> {
    Plot::new(id.to_owned())
        .height(height)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        .show_crosshair(false)
        .y_axis_min_width(42.0)
        .x_grid_spacer(uniform_grid_spacer(|g| nice_steps(&g, 60.0)))
        .y_grid_spacer(uniform_grid_spacer(|g| nice_steps(&g, 30.0)))
}

/// The series colours of xs, ys and zs.
#[must_use]
pub fn signal_colors(p: &Palette) -> [Color32; 3] {
    [p.series[2], p.series[0], p.series[1]]
}

/// The legend of Fig. 4, drawn as a row: the paper's markers (◦ xs, + ys,
/// • zs) and the band.
pub fn fig4_legend(ui: &mut Ui, p: &Palette, band_um: f64) {
    let c = signal_colors(p);
    ui.horizontal(|ui| {
        for (k, name) in ["xs", "ys", "zs"].iter().enumerate() {
            let (rect, _) = ui.allocate_exact_size(Vec2::splat(14.0), Sense::hover());
            let m = rect.center();
            let painter = ui.painter();
            match k {
                0 => {
                    painter.circle_stroke(m, 4.0, Stroke::new(1.5, c[0]));
                }
                1 => {
                    painter.line_segment(
                        [m - vec2(5.0, 0.0), m + vec2(5.0, 0.0)],
                        Stroke::new(2.0, c[1]),
                    );
                    painter.line_segment(
                        [m - vec2(0.0, 5.0), m + vec2(0.0, 5.0)],
                        Stroke::new(2.0, c[1]),
                    );
                }
                _ => {
                    painter.circle_filled(m, 4.0, c[2]);
                }
            }
            ui.label(format!("{name} (µm)"));
            ui.add_space(6.0);
        }
        let (rect, _) = ui.allocate_exact_size(vec2(22.0, 12.0), Sense::hover());
        ui.painter()
            .rect_filled(rect, 2.0, p.good.gamma_multiply(0.25));
        ui.painter()
            .hline(rect.x_range(), rect.top(), Stroke::new(1.0, p.good));
        ui.painter()
            .hline(rect.x_range(), rect.bottom(), Stroke::new(1.0, p.good));
        ui.label(format!("±ε = ±{band_um:.0} µm"));
    });
}

/// Fig. 4: three plots side by side, one per axis rotated about, all on the
/// same signal scale.
pub fn fig4(ui: &mut Ui, p: &Palette, id: &str, fig: &Fig4, height: f32) {
    let colors = signal_colors(p);
    let half = (fig.max_abs_um().max(fig.band_um) * 1.25).max(10.0);
    let gap = 8.0;
    let w = ((ui.available_width() - 2.0 * gap) / 3.0).max(120.0);
    ui.horizontal_top(|ui| {
        ui.spacing_mut().item_spacing.x = gap;
        for (k, axis) in ["xs", "ys", "zs"].iter().enumerate() {
            let samples = &fig.per_axis[k];
            let lim = if fig.limits_deg[k] > 0.0 {
                fig.limits_deg[k]
            } else {
                samples
                    .iter()
                    .map(|s| s.angle_deg.abs())
                    .fold(1.0, f64::max)
            };
            let x0 = -lim * 1.08;
            let x1 = lim * 1.08;
            let band = fig.band_um;
            let ok = p.good;
            let series: [Vec<[f64; 2]>; 3] = [
                samples.iter().map(|s| [s.angle_deg, s.xs_um]).collect(),
                samples.iter().map(|s| [s.angle_deg, s.ys_um]).collect(),
                samples.iter().map(|s| [s.angle_deg, s.zs_um]).collect(),
            ];
            ui.allocate_ui(vec2(w, height), |ui| {
                ui.set_width(w);
                let plot = still_plot(&format!("{id}-{axis}"), height)
                    .x_axis_label(format!("rotation about {axis} (°)"));
                let plot = if k == 0 {
                    plot.y_axis_label("signal (µm)")
                } else {
                    plot
                };
                plot.show(ui, move |pu| {
                    pu.set_plot_bounds_x(x0..=x1);
                    pu.set_plot_bounds_y(-half..=half);
                    pu.add(
                        FilledArea::new("", &[x0, x1], &[-band, -band], &[band, band])
                            .fill_color(ok.gamma_multiply(0.14))
                            .stroke(Stroke::new(1.0, ok.gamma_multiply(0.8))),
                    );
                    for (j, pts) in series.into_iter().enumerate() {
                        let name = ["xs", "ys", "zs"][j];
                        pu.line(
                            Line::new(name, PlotPoints::new(pts.clone()))
                                .color(colors[j].gamma_multiply(0.45))
                                .width(1.0),
                        );
                        let (shape, filled) = match j {
                            0 => (MarkerShape::Circle, false),
                            1 => (MarkerShape::Plus, true),
                            _ => (MarkerShape::Circle, true),
                        };
                        pu.points(
                            Points::new(name, PlotPoints::new(pts))
                                .shape(shape)
                                .filled(filled)
                                .radius(if j == 1 { 5.0 } else { 3.5 })
                                .color(colors[j]),
                        );
                    }
                });
            });
        }
    });
}

/// The fitted caustic of one orientation, along the scan (world z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveFit {
    /// World z of the commanded focus where the waist is in the plane (mm).
    pub z0_mm: f64,
    /// Waist diameter (µm).
    pub d0_um: f64,
    /// Divergence along the scan (mrad = µm per mm).
    pub theta_scan_mrad: f64,
}

impl CurveFit {
    /// d(z) = √(d0² + Θ²(z − z0)²) (µm).
    #[must_use]
    pub fn diameter_um(&self, z_mm: f64) -> f64 {
        self.d0_um.hypot(self.theta_scan_mrad * (z_mm - self.z0_mm))
    }

    /// The Rayleigh length along the scan, d0 / Θ (mm).
    #[must_use]
    pub fn rayleigh_scan_mm(&self) -> f64 {
        if self.theta_scan_mrad > 0.0 {
            self.d0_um / self.theta_scan_mrad
        } else {
            0.0
        }
    }
}

/// One caustic to plot.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CausticCurve {
    /// The orientation ("0°", "yA +24°").
    pub label: String,
    /// Measured planes: world z (mm) and D4σ diameter (µm).
    pub points: Vec<[f64; 2]>,
    /// The fit, once there is one.
    pub fit: Option<CurveFit>,
}

/// The caustic's legend, drawn as a row above the plot (a legend inside
/// would hide measured planes): the markers, the fit, z0 and the ±zR band.
fn caustic_legend(ui: &mut Ui, p: &Palette, fit: Option<&CurveFit>) {
    ui.horizontal(|ui| {
        let (rect, _) = ui.allocate_exact_size(Vec2::splat(14.0), Sense::hover());
        ui.painter().circle_filled(rect.center(), 4.0, p.series[0]);
        ui.label("measured");
        let Some(f) = fit else {
            return;
        };
        ui.add_space(8.0);
        let (rect, _) = ui.allocate_exact_size(vec2(22.0, 14.0), Sense::hover());
        ui.painter()
            .hline(rect.x_range(), rect.center().y, Stroke::new(2.0, p.fault));
        ui.label(format!(
            "fit: d0 = {:.0} µm, zR = {:.2} mm",
            f.d0_um,
            f.rayleigh_scan_mm()
        ));
        ui.add_space(8.0);
        let (rect, _) = ui.allocate_exact_size(vec2(14.0, 14.0), Sense::hover());
        let x = rect.center().x;
        for k in 0..3 {
            let y0 = rect.top() + 5.0 * k as f32;
            ui.painter().vline(
                x,
                y0..=(y0 + 3.0).min(rect.bottom()),
                Stroke::new(1.5, p.info),
            );
        }
        ui.label(format!("z0 = {:.3} mm", f.z0_mm));
        ui.add_space(8.0);
        let (rect, _) = ui.allocate_exact_size(vec2(22.0, 12.0), Sense::hover());
        ui.painter()
            .rect_filled(rect, 2.0, p.info.gamma_multiply(0.16));
        ui.label("z0 ± zR");
    });
}

/// The caustic plot: measured diameters, the fitted hyperbola, z0 and ±zR,
/// with its legend above; `height` is the plot's.
pub fn caustic(ui: &mut Ui, p: &Palette, id: &str, curve: &CausticCurve, height: f32) {
    caustic_legend(ui, p, curve.fit.as_ref());
    let (mut x0, mut x1) = curve
        .points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
            (a.min(q[0]), b.max(q[0]))
        });
    if let Some(f) = &curve.fit {
        let zr = f.rayleigh_scan_mm();
        x0 = x0.min(f.z0_mm - 3.0 * zr);
        x1 = x1.max(f.z0_mm + 3.0 * zr);
    }
    if !(x0.is_finite() && x1.is_finite()) || x1 - x0 < 1e-6 {
        x0 = -1.0;
        x1 = 1.0;
    }
    let margin = 0.04 * (x1 - x0);
    let (x0, x1) = (x0 - margin, x1 + margin);
    let d_max = curve
        .points
        .iter()
        .map(|q| q[1])
        .chain(curve.fit.map(|f| f.diameter_um(x0).max(f.diameter_um(x1))))
        .fold(0.0, f64::max)
        .max(1.0);
    let measured = curve.points.clone();
    let fit = curve.fit;
    let colors = (p.series[0], p.fault, p.info);
    still_plot(id, height)
        .x_axis_label("z of the commanded focus (mm)")
        .y_axis_label("D4σ diameter (µm)")
        .show(ui, move |pu| {
            pu.set_plot_bounds_x(x0..=x1);
            pu.set_plot_bounds_y(0.0..=d_max * 1.12);
            if let Some(f) = fit {
                let zr = f.rayleigh_scan_mm();
                pu.span(
                    Span::new("", (f.z0_mm - zr)..=(f.z0_mm + zr))
                        .fill(colors.2.gamma_multiply(0.08)),
                );
                let n = 240;
                let pts: Vec<[f64; 2]> = (0..=n)
                    .map(|i| {
                        let z = x0 + (x1 - x0) * f64::from(i) / f64::from(n);
                        [z, f.diameter_um(z)]
                    })
                    .collect();
                pu.line(
                    Line::new(
                        format!("fit: d0 {:.0} µm, zR {:.2} mm", f.d0_um, zr),
                        PlotPoints::new(pts),
                    )
                    .color(colors.1)
                    .width(2.0),
                );
                pu.vline(
                    VLine::new(format!("z0 = {:.3} mm", f.z0_mm), f.z0_mm)
                        .color(colors.2)
                        .style(LineStyle::dashed_loose())
                        .width(1.5),
                );
            }
            pu.points(
                Points::new("measured", PlotPoints::new(measured))
                    .shape(MarkerShape::Circle)
                    .filled(true)
                    .radius(3.5)
                    .color(colors.0),
            );
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fitted_hyperbola_is_d0_at_z0_and_root_two_d0_one_rayleigh_length_away() {
        let f = CurveFit {
            z0_mm: -600.9,
            d0_um: 300.0,
            theta_scan_mrad: 112.0,
        };
        assert!((f.diameter_um(-600.9) - 300.0).abs() < 1e-9);
        let zr = f.rayleigh_scan_mm();
        assert!((zr - 300.0 / 112.0).abs() < 1e-12);
        assert!((f.diameter_um(-600.9 + zr) - 300.0 * 2f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn fig4_reports_the_largest_signal_of_any_axis() {
        let mut fig = Fig4::default();
        fig.per_axis[2].push(Fig4Point {
            angle_deg: 10.0,
            xs_um: 3.0,
            ys_um: -41.0,
            zs_um: 12.0,
        });
        fig.per_axis[0].push(Fig4Point {
            angle_deg: -5.0,
            xs_um: 0.0,
            ys_um: 1.0,
            zs_um: 2.0,
        });
        assert!((fig.max_abs_um() - 41.0).abs() < 1e-12);
    }
}
