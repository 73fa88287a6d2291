//! The calibration-wizard skeleton both wizards are built on: the steps as
//! an enum and their navigation ([`skeleton`]: [`WizardStep`], [`Nav`],
//! [`Do`], [`Wizard`], the frame), the stepper down the left ([`stepper`]),
//! the one accept-and-save path ([`accept`]), the shared cards and tables
//! ([`cards`]), the pre-flight line ([`preflight`]), and the illustrations,
//! plots and report readers. The run a wizard started is followed by
//! [`crate::ui::run::RunTracker`], as the teach and replay panels follow
//! theirs.

pub mod accept;
pub mod cards;
pub mod illustrate;
pub mod plots;
pub mod preflight;
pub mod reports;
pub mod skeleton;
pub mod stepper;

pub use accept::{Acceptance, CalibrationReport, CalibrationSpec, REPORT_DIALOG, record_and_save};
pub use cards::{
    at_pose, cell_name, confirm_positioned, failure, go_to, iteration_grid, notice, now_rfc3339,
    run_progress, swatch, tool_grid, um_row,
};
pub use preflight::PreflightLine;
pub(crate) use skeleton::wizard_steps;
pub use skeleton::{Do, Nav, STEPS_WIDTH, Wizard, WizardStep, column, frame, step_header};
pub use stepper::{Mark, StepItem, step_label, stepper};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::procedure::ConfirmKind;
    use crate::ui::run::PhaseKey;

    super::wizard_steps! {
        /// Three steps to test the skeleton with.
        enum Three {
            One => "First",
            Two => "Second",
            Last => "Third",
        }
    }

    #[test]
    fn step_labels_name_the_step_and_its_number() {
        assert_eq!(step_label(2, "Center on seam"), "Step 2: Center on seam");
        assert_eq!(Three::Two.label(), "Step 2: Second");
    }

    #[test]
    fn the_steps_are_the_enum_in_order_and_navigation_stops_at_the_ends() {
        assert_eq!(Three::ALL, &[Three::One, Three::Two, Three::Last]);
        assert_eq!(STEPS, ["First", "Second", "Third"]);
        assert_eq!(Three::first(), Three::One);
        assert_eq!(Three::One.next(), Three::Two);
        assert_eq!(Three::Last.next(), Three::Last, "the last stays the last");
        assert_eq!(Three::Two.back(), Three::One);
        assert_eq!(Three::One.back(), Three::One, "the first stays the first");
        assert_eq!(Three::Last.number(), 3);
        for (i, s) in Three::ALL.iter().enumerate() {
            assert_eq!(s.index(), i);
            assert_eq!(s.title(), STEPS[i]);
        }
    }

    #[test]
    fn the_shown_step_follows_the_run_only_when_its_phase_changes() {
        let mut nav = Nav::<Three>::default();
        assert_eq!(nav.shown(), Three::One);
        let to = |k: PhaseKey| match k {
            PhaseKey::Idle => None,
            PhaseKey::Done => Some(Three::Last),
            _ => Some(Three::Two),
        };
        assert!(
            nav.follow(PhaseKey::Idle, to),
            "the first phase is a change"
        );
        assert_eq!(nav.shown(), Three::One, "idle shows nothing new");
        assert!(nav.follow(PhaseKey::Awaiting(ConfirmKind::Positioned), to));
        assert_eq!(nav.shown(), Three::Two);
        // The operator looks elsewhere: the same phase does not pull back.
        nav.show(Three::One);
        assert!(!nav.follow(PhaseKey::Awaiting(ConfirmKind::Positioned), to));
        assert_eq!(nav.shown(), Three::One);
        assert!(nav.follow(PhaseKey::Done, to));
        assert_eq!(nav.shown(), Three::Last);
        // A restart forgets the phase: the next frame follows it again.
        nav.restart(Three::One);
        assert!(nav.follow(PhaseKey::Done, to));
        assert_eq!(nav.shown(), Three::Last);
    }
}
