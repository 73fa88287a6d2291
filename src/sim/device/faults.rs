//! The faults a simulated controller injects, from `--fault KIND=VALUE`.

use serde::{Deserialize, Serialize};

/// The faults a server injects. All zero/`None`: a perfect line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Faults {
    /// Probability per line (each direction) of one flipped bit.
    pub corrupt: f64,
    /// Probability per line (each direction) of the line being lost.
    pub drop: f64,
    /// Every line the device sends leaves this much later (ms).
    pub delay_ms: u64,
    /// After this many commands the line goes dead (or hangs up).
    pub disconnect_after: Option<u64>,
    /// How long the line stays dead after `disconnect_after` (ms).
    pub outage_ms: u64,
    /// Press the E-stop this long after the server started (s).
    pub estop_at_s: Option<f64>,
    /// Release the enabling device this long after the server started (s).
    pub enable_off_at_s: Option<f64>,
    /// A V+ robot error (`REACTE`) in the first motion or path that runs
    /// this long after the server started, or later (s): it ends with
    /// `X id 60 robot error CODE`, the controller is faulted, the laser off.
    #[serde(default)]
    pub robot_error_at_s: Option<f64>,
    /// The V+ error number of that robot error (V+ errors are negative).
    #[serde(default = "default_robot_error_code")]
    pub robot_error_code: i32,
    /// Seed of the fault streams.
    pub seed: u64,
}

impl Default for Faults {
    fn default() -> Self {
        Self {
            corrupt: 0.0,
            drop: 0.0,
            delay_ms: 0,
            disconnect_after: None,
            outage_ms: 1500,
            estop_at_s: None,
            enable_off_at_s: None,
            robot_error_at_s: None,
            robot_error_code: default_robot_error_code(),
            seed: 1,
        }
    }
}

/// A robot error's number when none is given: a stand-in, not one V+ gives
/// a meaning to.
fn default_robot_error_code() -> i32 {
    -1000
}

/// A `--fault KIND=VALUE` that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum FaultError {
    /// Not `KIND=VALUE`.
    #[error("fault '{0}' is not KIND=VALUE")]
    Syntax(String),
    /// An unknown kind.
    #[error(
        "unknown fault kind '{0}' (corrupt, drop, delay-ms, disconnect-after, outage-ms, estop-at-s, enable-off-at-s, robot-error-at-s, robot-error-code, seed)"
    )]
    Unknown(String),
    /// A value out of range.
    #[error("fault {kind}={value}: the value must be {expected}")]
    BadValue {
        /// The kind.
        kind: String,
        /// The value given.
        value: String,
        /// What it must be.
        expected: &'static str,
    },
}

/// The longest line delay or outage a fault may ask for (ms).
pub const MAX_FAULT_MS: u64 = 60_000;
/// The latest a timed fault may strike (s): a day.
pub const MAX_FAULT_AT_S: f64 = 86_400.0;

impl Faults {
    /// Apply one `KIND=VALUE`.
    ///
    /// # Errors
    /// Syntax, unknown kind, or a value out of range.
    pub fn set(&mut self, spec: &str) -> Result<(), FaultError> {
        let (kind, value) = spec
            .split_once('=')
            .ok_or_else(|| FaultError::Syntax(spec.to_owned()))?;
        let (kind, value) = (kind.trim(), value.trim());
        let bad = |expected| FaultError::BadValue {
            kind: kind.to_owned(),
            value: value.to_owned(),
            expected,
        };
        let prob = || {
            value
                .parse::<f64>()
                .ok()
                .filter(|p| (0.0..=1.0).contains(p))
                .ok_or_else(|| bad("a probability in 0 … 1"))
        };
        let count = || value.parse::<u64>().map_err(|_| bad("a whole number ≥ 0"));
        // A delay or an outage of 2⁶⁴ ms made the controller silent for
        // ever with nothing saying why (issue 26): at most a minute, far
        // beyond every timeout of the PC's driver.
        let millis = || {
            value
                .parse::<u64>()
                .ok()
                .filter(|ms| *ms <= MAX_FAULT_MS)
                .ok_or_else(|| bad("a whole number of milliseconds, 0 … 60000"))
        };
        let time = || {
            value
                .parse::<f64>()
                .ok()
                .filter(|t| t.is_finite() && (0.0..=MAX_FAULT_AT_S).contains(t))
                .ok_or_else(|| bad("a time in seconds, 0 … 86400"))
        };
        match kind {
            "corrupt" => self.corrupt = prob()?,
            "drop" => self.drop = prob()?,
            "delay-ms" => self.delay_ms = millis()?,
            "disconnect-after" => self.disconnect_after = Some(count()?),
            "outage-ms" => self.outage_ms = millis()?,
            "estop-at-s" => self.estop_at_s = Some(time()?),
            "enable-off-at-s" => self.enable_off_at_s = Some(time()?),
            "robot-error-at-s" => self.robot_error_at_s = Some(time()?),
            "robot-error-code" => {
                self.robot_error_code = value
                    .parse::<i32>()
                    .ok()
                    .filter(|c| (-99_999..=99_999).contains(c))
                    .ok_or_else(|| bad("a whole number of at most five digits"))?;
            }
            "seed" => self.seed = count()?,
            k => return Err(FaultError::Unknown(k.to_owned())),
        }
        Ok(())
    }

    /// Faults from `KIND=VALUE` items, seeded with `seed` unless one says `seed=N`.
    ///
    /// # Errors
    /// The first item that cannot be used.
    pub fn parse<S: AsRef<str>>(specs: &[S], seed: u64) -> Result<Self, FaultError> {
        let mut f = Self {
            seed,
            ..Self::default()
        };
        for s in specs {
            f.set(s.as_ref())?;
        }
        Ok(f)
    }
}
