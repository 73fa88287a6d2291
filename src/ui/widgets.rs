//! Small building blocks every panel uses, so the panels look alike: cards
//! with a title, status pills, numeric read-outs with their unit, the STOP
//! button, and number formatting.

use egui::{
    Align, Color32, CornerRadius, Frame, Layout, Margin, Response, RichText, Sense, Stroke, Ui,
    Vec2,
};

use super::theme::{Palette, Status};

/// A titled card: the panels' unit of layout.
pub fn card<R>(
    ui: &mut Ui,
    palette: &Palette,
    title: &str,
    add_contents: impl FnOnce(&mut Ui) -> R,
) -> R {
    Frame::new()
        .fill(palette.card)
        .stroke(Stroke::new(1.0, palette.card_stroke))
        .corner_radius(CornerRadius::same(6))
        .inner_margin(Margin::symmetric(12, 10))
        .show(ui, |ui| {
            ui.set_width(ui.available_width());
            if !title.is_empty() {
                ui.label(
                    RichText::new(title)
                        .strong()
                        .size(15.0)
                        .color(palette.strong),
                );
                ui.add_space(2.0);
            }
            add_contents(ui)
        })
        .inner
}

/// A card of a given outer width; with `size.y > 0` also at least that tall
/// (the rest of the column when `size.y` is the available height).
pub fn card_sized<R>(
    ui: &mut Ui,
    palette: &Palette,
    title: &str,
    size: Vec2,
    add_contents: impl FnOnce(&mut Ui) -> R,
) -> R {
    let avail_h = ui.available_height();
    ui.allocate_ui_with_layout(
        Vec2::new(size.x, avail_h),
        Layout::top_down(Align::Min),
        |ui| {
            Frame::new()
                .fill(palette.card)
                .stroke(Stroke::new(1.0, palette.card_stroke))
                .corner_radius(CornerRadius::same(6))
                .inner_margin(Margin::symmetric(12, 10))
                .show(ui, |ui| {
                    ui.set_width(size.x - 26.0);
                    if size.y > 0.0 {
                        ui.set_min_height(size.y - 22.0);
                    }
                    if !title.is_empty() {
                        ui.label(
                            RichText::new(title)
                                .strong()
                                .size(15.0)
                                .color(palette.strong),
                        );
                        ui.add_space(2.0);
                    }
                    add_contents(ui)
                })
                .inner
        },
    )
    .inner
}

/// A rounded status label: a coloured dot and text on a tinted background.
pub fn pill(ui: &mut Ui, palette: &Palette, status: Status, text: &str) -> Response {
    let color = palette.status(status);
    Frame::new()
        .fill(color.gamma_multiply(if palette.dark { 0.25 } else { 0.12 }))
        .stroke(Stroke::new(1.0, color.gamma_multiply(0.7)))
        .corner_radius(CornerRadius::same(10))
        .inner_margin(Margin::symmetric(8, 2))
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.spacing_mut().item_spacing.x = 5.0;
                let (rect, _) = ui.allocate_exact_size(Vec2::splat(9.0), Sense::hover());
                ui.painter().circle_filled(rect.center(), 4.5, color);
                ui.label(RichText::new(text).color(color).strong());
            });
        })
        .response
}

/// The STOP button: red, bold, always the same size.
pub fn stop_button(ui: &mut Ui, palette: &Palette, size: Vec2) -> Response {
    let text = RichText::new("STOP")
        .strong()
        .size(18.0)
        .color(Color32::WHITE);
    ui.scope(|ui| {
        let w = &mut ui.visuals_mut().widgets;
        let edge = Stroke::new(2.0, Color32::from_rgb(0x7F, 0x0D, 0x0D));
        for (v, fill) in [
            (&mut w.inactive, palette.stop_fill),
            (&mut w.hovered, palette.stop_hover),
            (&mut w.active, palette.stop_hover),
        ] {
            v.weak_bg_fill = fill;
            v.bg_fill = fill;
            v.bg_stroke = edge;
            v.corner_radius = CornerRadius::same(6);
            v.expansion = 0.0;
        }
        ui.add(egui::Button::new(text).min_size(size))
    })
    .inner
    .on_hover_text("Stop the robot and any procedure now (Esc or Space)")
}

/// A label in the muted colour.
pub fn muted(ui: &mut Ui, palette: &Palette, text: impl Into<String>) -> Response {
    ui.label(RichText::new(text.into()).color(palette.muted))
}

/// A read-out row in a grid: label, value (monospace, right-aligned in a
/// fixed width so columns of numbers line up), unit.
pub fn readout(ui: &mut Ui, palette: &Palette, label: &str, value: &str, unit: &str) {
    ui.label(RichText::new(label).color(palette.muted));
    value_cell(ui, palette, value, 92.0);
    ui.label(RichText::new(unit).color(palette.muted));
}

/// A monospace value right-aligned in `width` points.
pub fn value_cell(ui: &mut Ui, palette: &Palette, value: &str, width: f32) {
    let h = ui.spacing().interact_size.y.min(22.0);
    ui.allocate_ui_with_layout(
        Vec2::new(width, h),
        Layout::right_to_left(Align::Center),
        |ui| {
            ui.set_width(width);
            ui.label(
                RichText::new(value)
                    .monospace()
                    .size(15.0)
                    .color(palette.strong),
            );
        },
    );
}

/// A number with `decimals` decimals; "—" when not finite. `-0.000` prints as `0.000`.
#[must_use]
pub fn num(v: f64, decimals: usize) -> String {
    if !v.is_finite() {
        return "—".to_owned();
    }
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_owned()
    } else {
        s
    }
}

/// A time of day `HH:MM:SS` (UTC) from seconds since 1970.
#[must_use]
pub fn clock_time(unix_s: f64) -> String {
    let secs = unix_s.max(0.0).floor() as u64;
    let day = secs % 86_400;
    format!("{:02}:{:02}:{:02}", day / 3600, (day / 60) % 60, day % 60)
}

#[cfg(test)]
mod tests {
    #[test]
    fn numbers_print_without_negative_zero() {
        assert_eq!(super::num(-0.0004, 3), "0.000");
        assert_eq!(super::num(-1.5, 1), "-1.5");
        assert_eq!(super::num(f64::NAN, 2), "—");
        assert_eq!(super::clock_time(1_797_170_709.7), "14:05:09");
    }
}
