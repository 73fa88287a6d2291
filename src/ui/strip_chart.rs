//! A live strip chart: the last `window` seconds of one or more time series,
//! newest at the right edge (t = 0), decimated to the plot's pixel columns
//! before plotting so that an hour of 200 Hz samples costs no more per frame
//! than ten seconds do.

use egui::Color32;
use egui_plot::{GridInput, Legend, Line, Plot, PlotPoints, uniform_grid_spacer};

use super::decimate::MinMaxSeries;

/// One series of a chart.
#[derive(Clone, Copy, Debug)]
pub struct Trace<'a> {
    /// The legend's name, with its unit.
    pub name: &'a str,
    /// The samples.
    pub series: &'a MinMaxSeries,
    /// Its colour.
    pub color: Color32,
}

/// Which span a chart shows and how.
#[derive(Clone, Copy, Debug)]
pub struct ChartView {
    /// The newest time stamp (s); `None` shows an empty chart.
    pub now_s: Option<f64>,
    /// The span shown, ending at `now_s` (s).
    pub window_s: f64,
    /// Height (points).
    pub height: f32,
    /// Label the time axis (the lowest chart of a stack).
    pub time_label: bool,
}

/// A strip chart's reusable buffers.
#[derive(Debug, Default)]
pub struct StripChart {
    scratch: Vec<[f64; 2]>,
}

impl StripChart {
    /// Show the traces over `[now − window, now]` (s).
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        id: &str,
        traces: &[Trace<'_>],
        view: ChartView,
    ) -> egui::Response {
        let Self { scratch } = self;
        let ChartView {
            now_s,
            window_s,
            height,
            time_label,
        } = view;
        let columns = (ui.available_width() * ui.ctx().pixels_per_point()).max(16.0) as usize;
        let mut lines = Vec::with_capacity(traces.len());
        let mut y_range: Option<(f64, f64)> = None;
        if let Some(now) = now_s {
            let t0 = now - window_s;
            for tr in traces {
                tr.series.decimate(t0, now, columns, scratch);
                let pts: Vec<[f64; 2]> = scratch.iter().map(|p| [p[0] - now, p[1]]).collect();
                if let Some((lo, hi)) = tr.series.value_range(t0, now) {
                    y_range = Some(y_range.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
                }
                lines.push(
                    Line::new(tr.name, PlotPoints::new(pts))
                        .color(tr.color)
                        .width(1.5),
                );
            }
        }
        // At least ±0.05 around the data, so sensor noise does not fill the chart.
        let (y0, y1) = y_range.map_or((-1.0, 1.0), |(lo, hi)| {
            let mid = 0.5 * (lo + hi);
            let half = (0.5 * (hi - lo)).max(0.05) * 1.1;
            (mid - half, mid + half)
        });
        let mut plot = Plot::new(id)
            .height(height)
            .legend(Legend::default().position(egui_plot::Corner::LeftTop))
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .allow_boxed_zoom(false)
            .allow_double_click_reset(false)
            .y_axis_min_width(40.0)
            .x_grid_spacer(uniform_grid_spacer(|g| nice_steps(&g, 70.0)))
            .y_grid_spacer(uniform_grid_spacer(|g| nice_steps(&g, 26.0)));
        if time_label {
            plot = plot.x_axis_label("t (s)");
        }
        plot.show(ui, move |plot_ui| {
            plot_ui.set_plot_bounds_x(-window_s..=0.0);
            plot_ui.set_plot_bounds_y(y0..=y1);
            for line in lines {
                plot_ui.line(line);
            }
        })
        .response
    }
}

/// Grid steps from the 1-2-5 series, the largest (labelled) at least
/// `label_px` points apart: small, medium and large steps.
fn nice_steps(g: &GridInput, label_px: f64) -> [f64; 3] {
    // egui_plot's base step is the span of its minimum grid spacing (8 points).
    let per_point = g.base_step_size / 8.0;
    let want = (label_px * per_point).max(f64::MIN_POSITIVE);
    let decade = 10f64.powf(want.log10().floor());
    let large = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * decade)
        .find(|&s| s >= want)
        .unwrap_or(10.0 * decade);
    [large / 10.0, large / 2.0, large]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_steps_follow_1_2_5_and_keep_labels_apart() {
        // 10 s over 400 points: 0.025 s per point; 70 points = 1.75 s → 2 s.
        let g = GridInput {
            bounds: (-10.0, 0.0),
            base_step_size: 8.0 * 0.025,
        };
        let [small, medium, large] = nice_steps(&g, 70.0);
        assert!((large - 2.0).abs() < 1e-12, "{large}");
        assert!((medium - 1.0).abs() < 1e-12 && (small - 0.2).abs() < 1e-12);
        // An hour over 400 points: 9 s per point → 630 s → 1000 s.
        let g = GridInput {
            bounds: (-3600.0, 0.0),
            base_step_size: 8.0 * 9.0,
        };
        assert!((nice_steps(&g, 70.0)[2] - 1000.0).abs() < 1e-9);
    }
}
