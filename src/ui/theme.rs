//! Light and dark themes, text sizes for a 1366×768 cell-PC screen, and the
//! status colours every panel uses (green = good, amber = attention, red =
//! fault or STOP, blue = information), so a colour means the same thing
//! wherever it appears.

use egui::{Color32, FontFamily, FontId, Stroke, TextStyle, Theme, ThemePreference};
use serde::{Deserialize, Serialize};

/// The operator's theme choice.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ThemeChoice {
    /// Light background: bright workshops.
    #[default]
    Light,
    /// Dark background.
    Dark,
}

impl ThemeChoice {
    /// The other one.
    #[must_use]
    pub fn toggled(self) -> Self {
        match self {
            Self::Light => Self::Dark,
            Self::Dark => Self::Light,
        }
    }

    /// The egui theme.
    #[must_use]
    pub fn egui(self) -> Theme {
        match self {
            Self::Light => Theme::Light,
            Self::Dark => Theme::Dark,
        }
    }
}

/// What a status colour says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Ready, valid, passed.
    Good,
    /// Needs attention (not enabled, seam lost, warning).
    Attention,
    /// Fault, error, E-stop, STOP.
    Fault,
    /// Information, busy, selected.
    Info,
    /// Not connected, not applicable.
    Idle,
}

/// The colours of one theme.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Palette {
    /// Dark mode?
    pub dark: bool,
    /// Status: good.
    pub good: Color32,
    /// Status: attention.
    pub attention: Color32,
    /// Status: fault.
    pub fault: Color32,
    /// Status: information.
    pub info: Color32,
    /// Status: idle.
    pub idle: Color32,
    /// The STOP button's fill.
    pub stop_fill: Color32,
    /// The STOP button's fill while hovered.
    pub stop_hover: Color32,
    /// Card background.
    pub card: Color32,
    /// Card border.
    pub card_stroke: Color32,
    /// The top bar's background.
    pub bar: Color32,
    /// Muted text (labels, units).
    pub muted: Color32,
    /// Strong text (values).
    pub strong: Color32,
    /// Plot and 3-D colours of x / y / z (red, green, blue as on every robot).
    pub axes: [Color32; 3],
    /// Series colours of ys, zs and ρs.
    pub series: [Color32; 3],
    /// The robot arm in the 3-D view.
    pub robot: Color32,
    /// Seams in the 3-D view.
    pub seam: Color32,
    /// Workpiece outlines in the 3-D view.
    pub workpiece: Color32,
    /// Floor grid in the 3-D view.
    pub grid: Color32,
    /// Taught path in the 3-D view.
    pub path: Color32,
}

impl Palette {
    /// The palette of a theme.
    #[must_use]
    pub fn of(theme: ThemeChoice) -> Self {
        match theme {
            ThemeChoice::Light => Self {
                dark: false,
                good: Color32::from_rgb(0x1E, 0x8E, 0x3E),
                attention: Color32::from_rgb(0xB7, 0x79, 0x00),
                fault: Color32::from_rgb(0xC6, 0x28, 0x28),
                info: Color32::from_rgb(0x15, 0x65, 0xC0),
                idle: Color32::from_rgb(0x75, 0x75, 0x75),
                stop_fill: Color32::from_rgb(0xD3, 0x2F, 0x2F),
                stop_hover: Color32::from_rgb(0xB7, 0x1C, 0x1C),
                card: Color32::from_rgb(0xFF, 0xFF, 0xFF),
                card_stroke: Color32::from_rgb(0xD5, 0xD9, 0xDE),
                bar: Color32::from_rgb(0x26, 0x32, 0x38),
                muted: Color32::from_rgb(0x5F, 0x66, 0x6D),
                strong: Color32::from_rgb(0x10, 0x14, 0x18),
                axes: [
                    Color32::from_rgb(0xD3, 0x2F, 0x2F),
                    Color32::from_rgb(0x2E, 0x8B, 0x3A),
                    Color32::from_rgb(0x1E, 0x5A, 0xC8),
                ],
                series: [
                    Color32::from_rgb(0x1F, 0x6F, 0xB4),
                    Color32::from_rgb(0xE0, 0x6C, 0x00),
                    Color32::from_rgb(0x7B, 0x4F, 0xA8),
                ],
                robot: Color32::from_rgb(0x6B, 0x74, 0x7C),
                seam: Color32::from_rgb(0xE0, 0x6C, 0x00),
                workpiece: Color32::from_rgb(0x8A, 0x95, 0xA0),
                grid: Color32::from_rgb(0xE3, 0xE6, 0xEA),
                path: Color32::from_rgb(0x7B, 0x1F, 0xA2),
            },
            ThemeChoice::Dark => Self {
                dark: true,
                good: Color32::from_rgb(0x4C, 0xC2, 0x6E),
                attention: Color32::from_rgb(0xF2, 0xB2, 0x33),
                fault: Color32::from_rgb(0xF0, 0x5A, 0x5A),
                info: Color32::from_rgb(0x5A, 0xA2, 0xFF),
                idle: Color32::from_rgb(0x9E, 0x9E, 0x9E),
                stop_fill: Color32::from_rgb(0xD3, 0x2F, 0x2F),
                stop_hover: Color32::from_rgb(0xE5, 0x48, 0x48),
                card: Color32::from_rgb(0x24, 0x27, 0x2B),
                card_stroke: Color32::from_rgb(0x3A, 0x3F, 0x45),
                bar: Color32::from_rgb(0x15, 0x18, 0x1B),
                muted: Color32::from_rgb(0xA0, 0xA7, 0xAE),
                strong: Color32::from_rgb(0xF0, 0xF2, 0xF4),
                axes: [
                    Color32::from_rgb(0xF0, 0x5A, 0x5A),
                    Color32::from_rgb(0x5C, 0xC8, 0x6A),
                    Color32::from_rgb(0x5A, 0x9A, 0xFF),
                ],
                series: [
                    Color32::from_rgb(0x5A, 0xA2, 0xFF),
                    Color32::from_rgb(0xFF, 0x9F, 0x40),
                    Color32::from_rgb(0xC0, 0x8C, 0xF0),
                ],
                robot: Color32::from_rgb(0xB0, 0xB8, 0xC0),
                seam: Color32::from_rgb(0xFF, 0x9F, 0x40),
                workpiece: Color32::from_rgb(0x70, 0x7A, 0x85),
                grid: Color32::from_rgb(0x33, 0x38, 0x3E),
                path: Color32::from_rgb(0xD0, 0x7C, 0xF0),
            },
        }
    }

    /// The colour of a status.
    #[must_use]
    pub fn status(&self, s: Status) -> Color32 {
        match s {
            Status::Good => self.good,
            Status::Attention => self.attention,
            Status::Fault => self.fault,
            Status::Info => self.info,
            Status::Idle => self.idle,
        }
    }
}

/// Apply a theme and the text sizes to the context.
pub fn apply(ctx: &egui::Context, theme: ThemeChoice) {
    ctx.set_theme(match theme {
        ThemeChoice::Light => ThemePreference::Light,
        ThemeChoice::Dark => ThemePreference::Dark,
    });
    ctx.all_styles_mut(|style| {
        use FontFamily::{Monospace, Proportional};
        style.text_styles = [
            (TextStyle::Small, FontId::new(11.5, Proportional)),
            (TextStyle::Body, FontId::new(14.0, Proportional)),
            (TextStyle::Button, FontId::new(14.0, Proportional)),
            (TextStyle::Heading, FontId::new(18.0, Proportional)),
            (TextStyle::Monospace, FontId::new(13.5, Monospace)),
        ]
        .into();
        style.spacing.item_spacing = egui::vec2(8.0, 6.0);
        style.spacing.button_padding = egui::vec2(10.0, 4.0);
        style.spacing.interact_size.y = 26.0;
    });
    for t in [ThemeChoice::Light, ThemeChoice::Dark] {
        let p = Palette::of(t);
        ctx.style_mut_of(t.egui(), |style| {
            let v = &mut style.visuals;
            v.warn_fg_color = p.attention;
            v.error_fg_color = p.fault;
            v.hyperlink_color = p.info;
            v.selection.bg_fill = p.info.gamma_multiply(if p.dark { 0.55 } else { 0.25 });
            v.selection.stroke = Stroke::new(1.0, p.info);
            if !p.dark {
                v.panel_fill = Color32::from_rgb(0xEE, 0xF0, 0xF3);
                v.window_fill = Color32::WHITE;
                // Fields and buttons stand out from the white cards.
                v.extreme_bg_color = Color32::from_rgb(0xF6, 0xF7, 0xF9);
                v.text_edit_bg_color = Some(Color32::from_rgb(0xF6, 0xF7, 0xF9));
                v.widgets.inactive.bg_stroke =
                    Stroke::new(1.0, Color32::from_rgb(0xC9, 0xCE, 0xD6));
            }
        });
    }
}
