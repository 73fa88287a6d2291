//! Smoothing of a taught path: fit and resample.
//!
//! Every stored location carries the robot's error at its stop (50 µm per
//! axis with the paper's noise) and the sensor's; averaging at a stop removes
//! only the latter. What remains is independent from stop to stop, while the
//! seam is smooth — so a local quadratic fit (LOESS, tricube weights) of the
//! positions over arc length averages it out across neighbouring stops. A
//! quadratic follows a circle's arc to third order; its bias comes from the
//! seam's fourth derivative, of order h⁴·|c⁽⁴⁾|/280 (4 µm for h = 12 mm on
//! the paper's sine plate), far below the noise it removes.
//!
//! The window: by default chosen at each point by Lepski's rule
//! ([`WINDOW_LADDER_MM`], [`LEPSKI_Z`]) — the widest whose fit agrees with
//! every narrower one within their noise, the noise estimated from the data —
//! so it is wide on gentle curves, narrow at a corner, and the narrowest on
//! exact geometry. Or fixed, or one for the whole path by generalized
//! cross-validation ([`choose_window_mm`]).
//!
//! The tangent is the derivative of a local cubic where the window is whole
//! (a quadratic's slope is biased by the third derivative); the surface
//! direction ys (measured through ρs) is fitted like the positions; z = x × y.
//! The result is resampled at a uniform spacing along the fitted curve.

use nalgebra::Vector3;

use super::TaughtPoint;
use super::fit::{Kernel, LocalFit, local_fit};
use super::predict::frame_along;
use crate::geometry::Location;

/// A window holds at least this many distinct points; it widens until it does.
pub const MIN_WINDOW_POINTS: usize = 4;
/// The half windows the local choice climbs (mm).
pub const WINDOW_LADDER_MM: [f64; 8] = [2.0, 3.0, 4.0, 6.0, 8.0, 11.0, 14.0, 20.0];
/// Lepski's rule: a wider fit must stay within this many σ (of the narrower
/// fit, 3-D) of every narrower one: the 99 % point of χ with 3 degrees of freedom.
pub const LEPSKI_Z: f64 = 4.5;
/// Median of χ² with 3 degrees of freedom.
const CHI2_3_MEDIAN: f64 = 2.366;
/// The resampled path stops this far short of the last stop (mm): that is
/// where the sensor last saw the seam, and a replay's fresh robot error
/// (50 µm per axis, so 5σ) must not put the sensor past the seam's end.
pub const END_MARGIN_MM: f64 = 0.25;

struct Columns {
    s: Vec<f64>,
    p: Vec<Vector3<f64>>,
    y: Vec<Vector3<f64>>,
    /// Points closer than this along the arc count as one when a window is
    /// judged (the end stops are a cluster, not many points).
    min_gap: f64,
    /// Distinct points a window needs.
    need: usize,
    /// Largest half window (mm).
    h_max: f64,
    /// Choose the window at each point (Lepski), else always `h_max`.
    local: bool,
    /// The stops' noise variance per axis, estimated from the data (mm²).
    sigma2: f64,
}

impl Columns {
    fn new(taught: &[TaughtPoint], h_max: f64, local: bool) -> Self {
        let s: Vec<f64> = taught.iter().map(|t| t.arc_mm).collect();
        let mut gaps: Vec<f64> = s.windows(2).map(|w| w[1] - w[0]).collect();
        gaps.sort_by(f64::total_cmp);
        let median = gaps.get(gaps.len() / 2).copied().unwrap_or(1.0);
        let mut c = Self {
            s,
            p: taught.iter().map(|t| t.location.position()).collect(),
            y: taught.iter().map(|t| t.location.y_axis()).collect(),
            min_gap: 0.25 * median,
            need: 0,
            h_max,
            local,
            sigma2: 0.0,
        };
        c.need = MIN_WINDOW_POINTS.min(c.distinct(0, c.s.len()));
        if local {
            c.sigma2 = c.noise_variance();
        }
        c
    }

    /// The noise variance per axis: residuals of the narrowest fits (no
    /// bias to speak of), each scaled by 1/(1 − its leverage), their median
    /// over that of χ² with 3 degrees of freedom (2.366) — a corner or an
    /// outlier does not move it.
    fn noise_variance(&self) -> f64 {
        let mut r: Vec<f64> = (0..self.s.len())
            .filter_map(|i| {
                let f = local_fit(
                    &self.s,
                    &self.p,
                    self.s[i],
                    self.window(self.s[i], WINDOW_LADDER_MM[0]),
                    2,
                    Kernel::Tricube,
                )?;
                let free = 1.0 - f.variance_factor;
                (free > 0.05).then(|| (self.p[i] - f.value).norm_squared() / free)
            })
            .collect();
        if r.is_empty() {
            return 0.0;
        }
        r.sort_by(f64::total_cmp);
        r[r.len() / 2] / CHI2_3_MEDIAN
    }

    /// The half window at `s0`: with `local`, the widest rung of
    /// [`WINDOW_LADDER_MM`] (up to `h_max`) whose fit agrees with every
    /// narrower one within their noise (Lepski's rule) — wide where the seam
    /// is straight or gently curved, narrow at a corner; else `h_max`.
    fn chosen_window(&self, s0: f64) -> f64 {
        if !self.local {
            return self.window(s0, self.h_max);
        }
        let sigma = self.sigma2.sqrt();
        let mut chosen = None;
        let mut narrower: Vec<(Vector3<f64>, f64)> = Vec::with_capacity(WINDOW_LADDER_MM.len());
        for h in WINDOW_LADDER_MM
            .iter()
            .copied()
            .filter(|&h| h < self.h_max)
            .chain(std::iter::once(self.h_max))
        {
            let hw = self.window(s0, h);
            let Some(f) = local_fit(&self.s, &self.p, s0, hw, 2, Kernel::Tricube) else {
                break;
            };
            let agrees = narrower
                .iter()
                .all(|(v, var)| (f.value - v).norm() <= LEPSKI_Z * sigma * var.sqrt());
            if !agrees {
                break;
            }
            narrower.push((f.value, f.variance_factor));
            chosen = Some(hw);
        }
        chosen.unwrap_or_else(|| self.window(s0, WINDOW_LADDER_MM[0]))
    }

    /// Distinct positions (clusters closer than `min_gap` count once) in `lo..hi`.
    fn distinct(&self, lo: usize, hi: usize) -> usize {
        let mut n = 0;
        let mut last = f64::NEG_INFINITY;
        for &x in &self.s[lo..hi] {
            if x - last >= self.min_gap {
                n += 1;
                last = x;
            }
        }
        n
    }

    /// The half window at `s0`: `h`, widened until it holds enough distinct points.
    fn window(&self, s0: f64, h: f64) -> f64 {
        let need = self.need;
        let mut h = h;
        for _ in 0..40 {
            // Tricube weights vanish at the edge: count points well inside.
            let lo = self.s.partition_point(|&x| x <= s0 - 0.9 * h);
            let hi = self.s.partition_point(|&x| x < s0 + 0.9 * h);
            if self.distinct(lo, hi) >= need {
                break;
            }
            h *= 1.25;
        }
        h
    }

    fn fit_position(&self, s0: f64, h: f64) -> Option<LocalFit> {
        local_fit(&self.s, &self.p, s0, self.window(s0, h), 2, Kernel::Tricube)
    }

    fn location(&self, s0: f64) -> Option<Location> {
        let hw = self.chosen_window(s0);
        let fp = local_fit(&self.s, &self.p, s0, hw, 2, Kernel::Tricube)?;
        // The tangent from a cubic where the window is whole: a quadratic's
        // slope is biased by the seam's third derivative (0.6° on the sine
        // plate at h = 12 mm). Near the ends the cubic's slope is too noisy.
        let inside = s0 - hw >= self.s[0] && s0 + hw <= self.s[self.s.len() - 1];
        let ft = if inside {
            local_fit(&self.s, &self.p, s0, hw, 3, Kernel::Tricube)?
        } else {
            fp
        };
        let fy = local_fit(&self.s, &self.y, s0, hw, 2, Kernel::Tricube)?;
        frame_along(&fp.value, &ft.d1, &fy.value)
    }

    /// Generalized cross-validation score of half window `h`:
    /// mean squared residual / (1 − mean leverage)².
    fn gcv(&self, h: f64) -> Option<f64> {
        let n = self.s.len();
        let (mut rss, mut trace) = (0.0, 0.0);
        for i in 0..n {
            let f = self.fit_position(self.s[i], h)?;
            rss += (self.p[i] - f.value).norm_squared();
            trace += f.variance_factor; // the tricube weight at u = 0 is 1
        }
        let free = 1.0 - trace / n as f64;
        (free > 0.05).then(|| rss / n as f64 / (free * free))
    }
}

/// The half windows [`choose_window_mm`] tries (mm).
pub const WINDOW_CANDIDATES_MM: [f64; 12] = [
    2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 14.0, 17.0, 20.0, 24.0,
];

/// The smoothing window the data ask for: the candidate with the least
/// generalized cross-validation score (the mean squared residual inflated by
/// the fit's degrees of freedom, an estimate of the prediction error that
/// needs no noise model). Noise-free stops get the narrowest window, noisy
/// ones a wider one, sparse ones as wide as their spacing needs.
#[must_use]
pub fn choose_window_mm(taught: &[TaughtPoint]) -> f64 {
    let c = Columns::new(taught, WINDOW_CANDIDATES_MM[0], false);
    WINDOW_CANDIDATES_MM
        .iter()
        .filter_map(|&h| c.gcv(h).map(|g| (h, g)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(WINDOW_CANDIDATES_MM[WINDOW_CANDIDATES_MM.len() / 2], |b| {
            b.0
        })
}

/// Fit the taught locations with half-window `window_mm` (0: chosen by
/// [`choose_window_mm`]) and resample the
/// fitted path every `spacing_mm` from its start to [`END_MARGIN_MM`] short
/// of its end (the last point there, the last interval possibly shorter). Returns the locations
/// with their arc length along the fitted path.
#[must_use]
pub fn smooth_and_resample(
    taught: &[TaughtPoint],
    window_mm: f64,
    local: bool,
    spacing_mm: f64,
) -> Vec<(Location, f64)> {
    if taught.len() < 2 || !(spacing_mm > 0.0) || !(window_mm >= 0.0) {
        return taught.iter().map(|t| (t.location, t.arc_mm)).collect();
    }
    let window_mm = if window_mm > 0.0 {
        window_mm
    } else {
        choose_window_mm(taught)
    };
    let c = Columns::new(taught, window_mm, local);
    let s_first = c.s[0];
    let s_last =
        (c.s[c.s.len() - 1] - END_MARGIN_MM).max(s_first + 0.5 * (c.s[c.s.len() - 1] - s_first));
    // Pass 1: the fitted curve on a fine grid of the parameter, and its length.
    let fine = (spacing_mm / 4.0).min(0.25);
    let n_fine = (((s_last - s_first) / fine).ceil() as usize).clamp(1, 2_000_000);
    let mut grid = Vec::with_capacity(n_fine + 1);
    let mut length = Vec::with_capacity(n_fine + 1);
    let mut prev: Option<Vector3<f64>> = None;
    let mut total = 0.0;
    for i in 0..=n_fine {
        let u = s_first + (s_last - s_first) * i as f64 / n_fine as f64;
        let Some(f) = c.fit_position(u, window_mm) else {
            continue;
        };
        if let Some(q) = prev {
            total += (f.value - q).norm();
        }
        prev = Some(f.value);
        grid.push(u);
        length.push(total);
    }
    if grid.len() < 2 {
        return taught.iter().map(|t| (t.location, t.arc_mm)).collect();
    }
    // Pass 2: the parameters at multiples of the spacing along the fitted
    // length, and the full fit (position, tangent, surface) there.
    let n = (total / spacing_mm).floor() as usize;
    let mut targets: Vec<f64> = (0..=n).map(|k| k as f64 * spacing_mm).collect();
    if total - n as f64 * spacing_mm > 1e-6 * spacing_mm {
        targets.push(total);
    }
    let mut out = Vec::with_capacity(targets.len());
    let mut j = 0;
    for l in targets {
        while j + 2 < length.len() && length[j + 1] < l {
            j += 1;
        }
        let (l0, l1) = (length[j], length[j + 1]);
        let f = if l1 > l0 {
            ((l - l0) / (l1 - l0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let u = grid[j] + (grid[j + 1] - grid[j]) * f;
        if let Some(loc) = c.location(u) {
            out.push((loc, l));
        }
    }
    out
}
