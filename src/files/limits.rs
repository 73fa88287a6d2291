//! One numeric-range policy for what an operator or a file sets: a speed, a
//! spacing, a count, a time. Every reader (`--params` files, command-line
//! options, the GUI's fields through the procedures' `validate`) checks its
//! numbers here, so that a value no cell can run — a speed of 1e-9 mm/s
//! that prints progress for ever, a spacing of 1e-9 mm that allocates a
//! path of 10¹¹ points, a count of 10⁹ runs — is refused with its name and
//! the range, before anything moves (issue 26).

/// The slowest TCP speed a procedure asks for (mm/s). A robot moves a tool
/// slower only when jogged; a taught path of 200 mm then takes 7 minutes.
pub const MIN_SPEED_MM_S: f64 = 0.5;
/// The fastest (mm/s): the safety guard's limit on any speed
/// (`backend::guard::MAX_SPEED_MM_S` is this).
pub const MAX_SPEED_MM_S: f64 = 5000.0;
/// The finest spacing of a resampled path (mm): 20 points per millimetre,
/// far below the sensor's own resolution along the seam.
pub const MIN_SPACING_MM: f64 = 0.05;
/// The coarsest spacing (mm).
pub const MAX_SPACING_MM: f64 = 50.0;
/// The most runs of one Monte Carlo study.
pub const MAX_RUNS: usize = 100_000;

/// `v` within `lo … hi` (and finite); else a message that names `name`,
/// the value and the range, with `unit`.
///
/// # Errors
/// The message.
pub fn within(name: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, String> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(format!(
            "{name} = {}: expected {lo} … {hi}{unit}, what a welding cell can run",
            short(v)
        ))
    }
}

/// A number as a message shows it: `1e300`, `1e-9`, not 300 digits.
#[must_use]
pub fn short(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A TCP speed (mm/s) within [`MIN_SPEED_MM_S`] … [`MAX_SPEED_MM_S`].
///
/// # Errors
/// As [`within`].
pub fn speed_mm_s(name: &str, v: f64) -> Result<f64, String> {
    within(name, v, MIN_SPEED_MM_S, MAX_SPEED_MM_S, "mm/s")
}

/// A count within `1 … max`.
///
/// # Errors
/// The message, with the name and the range.
pub fn count(name: &str, v: usize, max: usize) -> Result<usize, String> {
    if (1..=max).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{name} = {v}: expected 1 … {max}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_outside_names_itself_and_the_range() {
        assert_eq!(speed_mm_s("speed", 50.0), Ok(50.0));
        for bad in [1e-9, 0.0, -1.0, f64::NAN, f64::INFINITY, 1e9] {
            let m = speed_mm_s("--speed-mm-s", bad).expect_err("refused");
            assert!(m.starts_with("--speed-mm-s = "), "{m}");
            assert!(m.contains("0.5 … 5000 mm/s"), "{m}");
        }
        assert!(
            speed_mm_s("v", 1e-300)
                .expect_err("tiny")
                .starts_with("v = 1e-300: "),
            "short"
        );
        assert_eq!(short(1e300), "1e300");
        assert_eq!(short(12.5), "12.5");
        assert!(count("runs", 0, 10).is_err());
        assert!(count("runs", 11, 10).is_err());
        assert_eq!(count("runs", 10, 10), Ok(10));
    }
}
