//! Judging a run: whether its error is a clear one, and whether the PC's
//! journal agrees with what the controller executed.

use crate::backend::devices::DeviceError;
use crate::backend::procedure::ProcedureError;
use crate::geometry::Location;
use crate::sim::device::MotionRecord;

/// Sort a procedure's error into a clear category, or `None` if it is not clear.
pub(super) fn classify(e: &ProcedureError, port: &str) -> Option<&'static str> {
    match e {
        ProcedureError::Device { source, .. } => classify_device(source, port),
        ProcedureError::Stopped => Some("stopped"),
        ProcedureError::SeamLost { .. } => Some("seam lost"),
        _ => None,
    }
}

/// A device error is clear when it is a typed cell state (E-stop, not
/// enabled, fault, stopped) or a link error whose message ends with the port.
pub(super) fn classify_device(e: &DeviceError, port: &str) -> Option<&'static str> {
    let names_port = e.to_string().ends_with(port);
    match e {
        DeviceError::Timeout { .. } if names_port => Some("timeout"),
        DeviceError::Disconnected { .. } if names_port => Some("disconnected"),
        DeviceError::Unavailable { .. } if names_port => Some("unavailable"),
        DeviceError::Protocol(_) if names_port => Some("protocol"),
        DeviceError::EStop => Some("e-stop"),
        DeviceError::NotEnabled => Some("not enabled"),
        DeviceError::Refused(crate::backend::guard::SafetyError::NotEnabled {
            estop: true,
            ..
        }) => Some("refused: e-stop"),
        DeviceError::Refused(crate::backend::guard::SafetyError::NotEnabled { .. }) => {
            Some("refused: not enabled")
        }
        DeviceError::Stopped => Some("stopped"),
        DeviceError::Fault(_) => Some("fault"),
        _ => None,
    }
}

/// Is `pc` (targets of the moves the PC saw succeed) a subsequence of the
/// motions the controller completed, each executed once?
pub(super) fn journal_intact(pc: &[Location], device: &[MotionRecord]) -> bool {
    let mut it = device.iter().filter(|r| r.done == Some(true));
    pc.iter().all(|t| {
        // The controller got the target with four decimals.
        it.by_ref()
            .any(|r| Location::from_array(r.target).approx_eq(t, 1e-3, 1e-5))
    })
}
