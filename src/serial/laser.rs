//! The laser source over the controller line. `ARM`, `OFF` and `LASER` are
//! idempotent and retried; `FIRE` starts a pulse and is sent once: after a
//! timeout the driver asks for the laser's state instead of firing again.

use super::link::Link;
use super::protocol::{self, Request};
use crate::backend::devices::{DeviceError, Laser, LaserState};

/// The laser source behind the controller line.
#[derive(Debug)]
pub struct SerialLaser {
    link: Link,
    max_power_w: f64,
}

impl SerialLaser {
    /// The laser on `link`, with the maximum power from the controller's `INFO`.
    #[must_use]
    pub fn new(link: Link, max_power_w: f64) -> Self {
        Self { link, max_power_w }
    }
}

impl Laser for SerialLaser {
    fn max_power_w(&self) -> f64 {
        self.max_power_w
    }

    fn arm(&mut self) -> Result<(), DeviceError> {
        self.link.sh.request(&Request::Arm).map(|_| ())
    }

    fn fire(&mut self, power_w: f64, duration_s: f64) -> Result<(), DeviceError> {
        if !(power_w.is_finite() && duration_s.is_finite()) {
            return Err(DeviceError::Laser(format!(
                "fire refused: power {power_w} W, duration {duration_s} s"
            )));
        }
        match self.link.sh.request(&Request::Fire {
            power_w,
            duration_s,
        }) {
            Err(DeviceError::Timeout { after_s, .. }) => {
                // Was it received? Ask; never fire twice.
                match self.state()? {
                    LaserState::Firing { power_w: p, .. } if (p - power_w).abs() < 1e-3 => Ok(()),
                    _ => Err(DeviceError::Timeout {
                        what: format!(
                            "FIRE (the pulse did not start; not sent again) on {}",
                            self.link.port()
                        ),
                        after_s,
                    }),
                }
            }
            other => other.map(|_| ()),
        }
    }

    fn off(&mut self) -> Result<(), DeviceError> {
        self.link.sh.request(&Request::LaserOff).map(|_| ())
    }

    fn state(&mut self) -> Result<LaserState, DeviceError> {
        let fields = self.link.sh.request(&Request::LaserState)?;
        protocol::parse_laser(&fields)
            .map_err(|e| DeviceError::Protocol(format!("LASER reply: {e} on {}", self.link.port())))
    }
}
