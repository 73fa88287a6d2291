//! The pre-flight line a wizard shows before its start button: the
//! calibration's whole pose set checked from where the robot is now, as the
//! procedure checks it before its first move, recomputed only when the TCP
//! or the method changed.

use crate::backend::cell::ToolKind;
use crate::geometry::Location;
use crate::ui::theme::Palette;

/// The pre-flight check a wizard shows before its start button: the
/// calibration's whole pose set from where the robot is now, as the
/// procedure checks it before its first move — ready (the posture, its
/// margin, what it will fit) or not possible here, and the way out.
#[derive(Debug)]
pub struct PreflightLine {
    at: Location,
    key: (ToolKind, crate::backend::tcp::TcpMethod),
    ready: bool,
    text: String,
}

impl PreflightLine {
    /// Recompute `slot` when the robot's TCP (of `tool`) or the method moved
    /// since it was computed. `angles` are the tilts about xA, yA, zA;
    /// `depth_mm` the scan depth at every pose (the focus's caustics).
    pub fn refresh(
        slot: &mut Option<Self>,
        live: &crate::ui::live::LiveState,
        tool: ToolKind,
        method: crate::backend::tcp::TcpMethod,
        angles: [f64; 3],
        depth_mm: f64,
    ) {
        let (Some(snap), Some(conn)) = (live.snapshot.as_ref(), live.connection()) else {
            return;
        };
        let t = conn.tools.get(tool);
        let tcp = snap.robot.flange * t;
        if slot
            .as_ref()
            .is_some_and(|l| l.key == (tool, method) && l.at.approx_eq(&tcp, 0.05, 1e-3))
        {
            return;
        }
        let (ready, text) = match crate::backend::tcp::preflight::fit_with_depth(
            &conn.model,
            &t,
            &tcp,
            &snap.robot.joints,
            angles,
            method,
            depth_mm,
        ) {
            Ok((_, pre)) => {
                let mut text = format!("Pre-flight: {}", pre.summary());
                for a in &pre.adaptations {
                    text.push('\n');
                    text.push_str(a);
                }
                (true, text)
            }
            Err(e) => (false, format!("Pre-flight: {e}")),
        };
        *slot = Some(Self {
            at: tcp,
            key: (tool, method),
            ready,
            text,
        });
    }

    /// Show it: muted when ready, in the attention colour when not.
    pub fn show(&self, ui: &mut egui::Ui, p: &Palette) {
        ui.add_space(4.0);
        ui.label(
            egui::RichText::new(&self.text)
                .color(if self.ready { p.muted } else { p.attention })
                .size(12.5),
        );
    }
}
