//! The live seam-sensor card: the reading, its rate and losses, and the
//! 200 Hz strip charts.

use egui::Vec2;

use crate::panels::PanelContext;
use crate::ui::strip_chart::{ChartView, StripChart, Trace};
use crate::ui::theme::Status;
use crate::ui::widgets::{card_sized, muted, num, pill, readout};

use super::WINDOWS_S;

pub(super) fn sensor_card(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    chart_mm: &mut StripChart,
    chart_deg: &mut StripChart,
    w: f32,
) {
    let p = cx.palette;
    let live = cx.live;
    card_sized(
        ui,
        &p,
        "Seam sensor",
        Vec2::new(w, ui.available_height()),
        |ui| {
            let last = live.sensor.last;
            ui.horizontal(|ui| {
                match last {
                    None => pill(ui, &p, Status::Idle, "No reading"),
                    Some(r) if r.is_valid() => pill(ui, &p, Status::Good, "Seam found"),
                    Some(_) => pill(ui, &p, Status::Attention, "Seam lost"),
                };
                let total = live.sensor.readings;
                if total > 0 {
                    muted(
                        ui,
                        &p,
                        format!(
                            "{:.0} Hz · seam lost in {:.1} % of {} readings",
                            live.sensor.rate_hz(),
                            100.0 * live.sensor.lost as f64 / total as f64,
                            total
                        ),
                    );
                }
            });
            let pt = last.and_then(|r| r.point);
            let f = |v: Option<f64>, d: usize| v.map_or_else(|| "—".to_owned(), |v| num(v, d));
            egui::Grid::new("sensor-values")
                .num_columns(6)
                .spacing([4.0, 2.0])
                .show(ui, |ui| {
                    for (i, (name, v, unit)) in [
                        ("xs", f(pt.map(|p| p.xs_mm), 3), "mm"),
                        ("ys", f(pt.map(|p| p.ys_mm), 3), "mm"),
                        ("zs", f(pt.map(|p| p.zs_mm), 3), "mm"),
                        ("ρs", f(pt.map(|p| p.rho_deg), 2), "°"),
                    ]
                    .iter()
                    .enumerate()
                    {
                        readout(ui, &p, name, v, unit);
                        if i % 2 == 1 {
                            ui.end_row();
                        }
                    }
                });
            ui.horizontal(|ui| {
                muted(ui, &p, "Window");
                for (s, name) in WINDOWS_S {
                    ui.selectable_value(&mut cx.prefs.sensor_window_s, s, name);
                }
            });
            let now = live.sensor.latest_t_s();
            let window = cx.prefs.sensor_window_s;
            let h = ((ui.available_height() - 20.0) * 0.56).max(90.0);
            chart_mm.show(
                ui,
                "sensor-mm",
                &[
                    Trace {
                        name: "ys (mm)",
                        series: &live.sensor.ys,
                        color: p.series[0],
                    },
                    Trace {
                        name: "zs (mm)",
                        series: &live.sensor.zs,
                        color: p.series[1],
                    },
                ],
                ChartView {
                    now_s: now,
                    window_s: window,
                    height: h,
                    time_label: false,
                },
            );
            let h2 = (ui.available_height() - 6.0).max(70.0);
            chart_deg.show(
                ui,
                "sensor-deg",
                &[Trace {
                    name: "ρs (°)",
                    series: &live.sensor.rho,
                    color: p.series[2],
                }],
                ChartView {
                    now_s: now,
                    window_s: window,
                    height: h2,
                    time_label: true,
                },
            );
        },
    );
}
