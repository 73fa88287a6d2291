//! The pendant: jog in world or tool axes (one step per press, or hold to
//! jog), the speed override (capped at the safety guard's limit), move to a
//! typed location in the calculator's syntax, the TCP location as V+ prints
//! it and the joints, the live sensor reading with its 200 Hz strip chart,
//! and the 3-D view of the cell.
//!
//! This module holds the panel's state and its layout in three columns;
//! `jog`, `move_to`, `location`, `sensor` and `cell` draw its cards.

mod cell;
mod jog;
mod location;
mod move_to;
mod sensor;

use egui::{Layout, Vec2};

use super::PanelContext;
use crate::backend::devices::MotionKind;
use crate::ui::actions::HoldJog;
use crate::ui::strip_chart::StripChart;
use crate::ui::view3d::View3d;
use cell::cell_card;
use jog::jog_card;
use location::location_card;
use move_to::{goto_card, move_card};
use sensor::sensor_card;

/// Jog steps for translations (mm).
pub const STEPS_MM: [f64; 4] = [0.01, 0.1, 1.0, 10.0];
/// Jog steps for rotations (deg), same index as [`STEPS_MM`].
pub const STEPS_DEG: [f64; 4] = [0.01, 0.1, 1.0, 5.0];
/// Axis names of the jog rows.
pub const AXES: [&str; 6] = ["X", "Y", "Z", "Rx", "Ry", "Rz"];
/// Strip-chart windows offered (s).
pub const WINDOWS_S: [(f64, &str); 4] = [
    (10.0, "10 s"),
    (60.0, "1 min"),
    (600.0, "10 min"),
    (3600.0, "1 h"),
];

/// The label of the move-to field.
pub const MOVE_TARGET_LABEL: &str = "TCP target in the world";

/// The label of a jog button: `−X`, `+Rz`, …
#[must_use]
pub fn jog_label(axis: usize, positive: bool) -> String {
    format!("{}{}", if positive { "+" } else { "\u{2212}" }, AXES[axis])
}

/// The pendant's state.
#[derive(Debug)]
pub struct PendantPanel {
    expr: String,
    expr_error: Option<(usize, String)>,
    kind: MotionKind,
    held: Option<HoldJog>,
    chart_mm: StripChart,
    chart_deg: StripChart,
    view: View3d,
    /// Show where on the table the sensor TCP calibration fits.
    show_map: bool,
    /// The map, with what it was computed for (table height, seam yaw, tool).
    map: Option<PlacementMapCache>,
}

/// A placement map and what it was computed for.
#[derive(Debug)]
struct PlacementMapCache {
    key: [f64; 8],
    points: crate::backend::tcp::preflight::PlacementMap,
    z_mm: f64,
}

impl Default for PendantPanel {
    fn default() -> Self {
        Self {
            expr: String::new(),
            expr_error: None,
            kind: MotionKind::Linear,
            held: None,
            chart_mm: StripChart::default(),
            chart_deg: StripChart::default(),
            view: View3d::default(),
            show_map: false,
            map: None,
        }
    }
}

impl PendantPanel {
    /// Draw the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let Self {
            expr,
            expr_error,
            kind,
            held,
            chart_mm,
            chart_deg,
            view,
            show_map,
            map,
        } = self;
        let total = ui.available_width();
        let gap = ui.spacing().item_spacing.x;
        let w_a = 318.0;
        let w_b = ((total - w_a - 2.0 * gap) * 0.5).max(360.0);
        let w_c = (total - w_a - w_b - 2.0 * gap).max(200.0);
        let h = ui.available_height();
        ui.horizontal_top(|ui| {
            ui.allocate_ui_with_layout(
                Vec2::new(w_a, h),
                Layout::top_down(egui::Align::Min),
                |ui| {
                    jog_card(ui, cx, held, w_a);
                    move_card(ui, cx, expr, expr_error, kind, w_a);
                    goto_card(ui, cx, w_a);
                },
            );
            ui.allocate_ui_with_layout(
                Vec2::new(w_b, h),
                Layout::top_down(egui::Align::Min),
                |ui| {
                    location_card(ui, cx, w_b);
                    sensor_card(ui, cx, chart_mm, chart_deg, w_b);
                },
            );
            ui.allocate_ui_with_layout(
                Vec2::new(w_c, h),
                Layout::top_down(egui::Align::Min),
                |ui| {
                    cell_card(ui, cx, view, show_map, map, w_c);
                },
            );
        });
    }
}
