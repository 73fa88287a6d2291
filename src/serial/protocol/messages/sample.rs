//! The compact sensor sample the controller streams.

use super::super::ProtocolError;

/// One sensor sample in its compact form: ys, zs in µm, ρs in 0.01°.
/// xs is not sent: the PC computes it as zs / tan α (paper §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sample {
    /// The controller's sample counter, modulo 256 (gaps are dropped samples).
    pub counter: u8,
    /// `(ys µm, zs µm, ρs 0.01°)`, or `None` for *seam lost*.
    pub value: Option<(i16, i16, i16)>,
}

impl Sample {
    /// A sample from a reading (mm, deg); values outside the format's range
    /// ([`SAMPLE_RANGE_MM`]) or not finite become *seam lost*.
    #[must_use]
    pub fn from_mm(counter: u8, point: Option<(f64, f64, f64)>) -> Self {
        let to_i16 = |v: f64, scale: f64| -> Option<i16> {
            let x = (v * scale).round();
            (x.is_finite() && x.abs() <= f64::from(i16::MAX)).then_some(x as i16)
        };
        let value = point.and_then(|(ys, zs, rho)| {
            Some((
                to_i16(ys, 1000.0)?,
                to_i16(zs, 1000.0)?,
                to_i16(rho, 100.0)?,
            ))
        });
        Self { counter, value }
    }

    /// `(ys mm, zs mm, ρs deg)`, or `None` for *seam lost*.
    #[must_use]
    pub fn to_mm(&self) -> Option<(f64, f64, f64)> {
        self.value.map(|(y, z, r)| {
            (
                f64::from(y) / 1000.0,
                f64::from(z) / 1000.0,
                f64::from(r) / 100.0,
            )
        })
    }

    /// The body: `S` + counter (2 hex) + ys, zs, ρs (4 hex each, two's
    /// complement), or `S` + counter + `L` for *seam lost*.
    #[must_use]
    pub fn encode(&self) -> String {
        match self.value {
            Some((y, z, r)) => format!(
                "S{:02X}{:04X}{:04X}{:04X}",
                self.counter,
                y.cast_unsigned(),
                z.cast_unsigned(),
                r.cast_unsigned()
            ),
            None => format!("S{:02X}L", self.counter),
        }
    }

    pub(super) fn decode(body: &str) -> Result<Self, ProtocolError> {
        let bad = || ProtocolError::BadField {
            field: "sample",
            text: body.to_owned(),
        };
        let hex = |s: &str| -> Result<u16, ProtocolError> {
            if s.bytes().all(|b| b.is_ascii_hexdigit()) {
                u16::from_str_radix(s, 16).map_err(|_| bad())
            } else {
                Err(bad())
            }
        };
        let t = body.strip_prefix('S').ok_or_else(bad)?;
        match t.len() {
            3 if t.ends_with('L') => Ok(Self {
                counter: hex(&t[..2])? as u8,
                value: None,
            }),
            14 => Ok(Self {
                counter: hex(&t[..2])? as u8,
                value: Some((
                    hex(&t[2..6])?.cast_signed(),
                    hex(&t[6..10])?.cast_signed(),
                    hex(&t[10..14])?.cast_signed(),
                )),
            }),
            _ => Err(bad()),
        }
    }
}
