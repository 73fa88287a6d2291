//! The calibration wizards' screenshots: both calibrations run for real on
//! the seeded simulator (virtual time) by clicking through the wizards as an
//! operator would, then the result, the verification (Fig. 4), the arming
//! step and the caustic plot are rendered. Called by
//! [`super::screenshots::render_all`] after the other panels.

use std::time::{Duration, Instant};

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;

use super::SeamPilotApp;
use super::screenshots::ScreenshotError;
use crate::backend::procedure::ConfirmKind;
use crate::panels::Panel;
use crate::panels::focus_wizard::{self, ARM_LABEL, CHECKS};
use crate::panels::tcp_wizard;
use crate::panels::wizard::step_label;
use crate::runtime::ProcedureKind;

type App = Harness<'static, SeamPilotApp>;

/// Step until `done` holds (the backend's thread runs meanwhile).
fn wait(
    h: &mut App,
    what: &str,
    done: impl Fn(&SeamPilotApp) -> bool,
) -> Result<(), ScreenshotError> {
    let end = Instant::now() + Duration::from_mins(1);
    loop {
        h.step();
        if done(h.state()) {
            h.run_steps(3);
            return Ok(());
        }
        if Instant::now() > end {
            return Err(ScreenshotError::NotSettled(what.to_owned()));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Idle: no command left and a snapshot after it.
fn idle(a: &SeamPilotApp) -> bool {
    a.backend().pending_commands() == 0 && a.live().snapshot.is_some() && !a.live().busy()
}

fn awaiting(a: &SeamPilotApp, kind: ConfirmKind) -> bool {
    a.live()
        .procedure
        .as_ref()
        .and_then(|p| p.awaiting.as_ref())
        .is_some_and(|r| r.kind == kind)
}

fn finished(a: &SeamPilotApp, kind: ProcedureKind) -> bool {
    a.live()
        .procedure
        .as_ref()
        .is_some_and(|p| p.kind == kind && !p.running)
}

/// Click a button by its label, and let the click land.
fn click(h: &mut App, label: &str) -> Result<(), ScreenshotError> {
    let node = h
        .query_by_role_and_label(Role::Button, label)
        .ok_or_else(|| ScreenshotError::NotSettled(format!("no button \"{label}\"")))?;
    node.click();
    h.run_steps(2);
    Ok(())
}

/// Run both calibrations through their wizards and render
/// `tcp-position.png` (step 1 at the seam), `tcp-wizard.png` (the result), `tcp-verification.png` (Fig. 4),
/// `focus-position.png` (step 1 at the analyzer), `focus-arm.png` (the
/// arming step), `focus-wizard.png` (the result with
/// the sensor-to-laser transform), `focus-caustic.png`, and
/// `tools-calibrated.png` (the tools panel after both were accepted).
///
/// # Errors
/// A step did not settle, a button is missing, rendering or writing failed.
pub fn render(
    h: &mut App,
    shoot: &mut dyn FnMut(&mut App, &str) -> Result<(), ScreenshotError>,
) -> Result<(), ScreenshotError> {
    // The pointer rests on an empty part of the wizard's card, so that no
    // widget shows hovered and no tooltip opens.
    let mut shoot = |h: &mut App, name: &str| {
        h.event(egui::Event::PointerMoved(egui::pos2(1000.0, 715.0)));
        h.run_steps(2);
        shoot(h, name)
    };
    // The sensor TCP: to the seam, centre, measure (best), accept.
    h.state_mut().prefs_mut().panel = Panel::TcpWizard;
    h.run_steps(2);
    click(h, "Go to the calibration seam")?;
    wait(h, "the move to the seam", idle)?;
    shoot(h, "tcp-position")?;
    click(h, "Next: center on seam")?;
    click(h, "Center on seam")?;
    wait(h, "center on seam", |a| {
        finished(a, ProcedureKind::CenterOnSeam) && idle(a)
    })?;
    click(h, "Next: measure")?;
    click(h, "Start calibration")?;
    wait(h, "the position question", |a| {
        awaiting(a, ConfirmKind::Positioned)
    })?;
    click(h, "Yes, the sensor is over the seam")?;
    wait(h, "the sensor TCP calibration", |a| {
        finished(a, tcp_wizard::PROCEDURE) && idle(a)
    })?;
    click(h, "Accept this tool")?;
    wait(h, "the accepted sensor tool", idle)?;
    shoot(h, "tcp-wizard")?;
    click(h, &step_label(5, tcp_wizard::STEPS[4]))?;
    shoot(h, "tcp-verification")?;
    // The laser focus: to the analyzer, start, confirm, arm, accept.
    h.state_mut().prefs_mut().panel = Panel::FocusWizard;
    h.run_steps(2);
    click(h, "Go to the beam analyzer")?;
    wait(h, "the move to the analyzer", idle)?;
    shoot(h, "focus-position")?;
    click(h, "Start focus calibration")?;
    wait(h, "the position question", |a| {
        awaiting(a, ConfirmKind::Positioned)
    })?;
    click(h, "Yes, the focus is over the analyzer")?;
    wait(h, "the arming question", |a| {
        awaiting(a, ConfirmKind::ArmLaser)
    })?;
    for c in CHECKS {
        let node = h
            .query_by_label(c)
            .ok_or_else(|| ScreenshotError::NotSettled(format!("no check \"{c}\"")))?;
        node.click();
        h.run_steps(2);
    }
    shoot(h, "focus-arm")?;
    let power_w = crate::backend::focus::FocusParams::default().power_w;
    click(h, &format!("{ARM_LABEL} at {power_w:.0} W"))?;
    wait(h, "the focus calibration", |a| {
        finished(a, focus_wizard::PROCEDURE) && idle(a)
    })?;
    click(h, "Accept this tool")?;
    wait(h, "the accepted laser tool", idle)?;
    shoot(h, "focus-wizard")?;
    click(h, &step_label(5, focus_wizard::STEPS[4]))?;
    shoot(h, "focus-caustic")?;
    // The tools panel with both calibrated tools accepted.
    h.state_mut().prefs_mut().panel = Panel::Tools;
    h.run_steps(2);
    shoot(h, "tools-calibrated")?;
    Ok(())
}
