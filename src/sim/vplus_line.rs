//! Faults on the PC's line to the controller program (`super::vplus`), and
//! the controller's record of the motions it started: what the fault
//! campaign (`super::device::campaign`) needs to run against the program as
//! it runs against the Rust emulator.
//!
//! A fault is applied to a whole line, as `super::device` applies it: a
//! line lost, or one bit of it flipped, with a seeded probability per line
//! in each direction. The PC's CRC catches a flipped bit on the way in; the
//! program's (`sp.line`) on the way out.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Faults on the PC's line. All zero: a perfect line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LineFaults {
    /// Probability per line (each direction) of one flipped bit.
    pub corrupt: f64,
    /// Probability per line (each direction) of the line being lost.
    pub drop: f64,
    /// Seed of the fault streams.
    pub seed: u64,
}

impl LineFaults {
    /// No fault at all.
    #[must_use]
    pub fn none(&self) -> bool {
        self.corrupt <= 0.0 && self.drop <= 0.0
    }
}

/// What the faults did so far.
#[derive(Debug, Default)]
pub struct LineFaultCounters {
    /// Lines from the PC with a bit flipped.
    pub corrupted_in: AtomicU64,
    /// Lines to the PC with a bit flipped.
    pub corrupted_out: AtomicU64,
    /// Lines from the PC lost.
    pub dropped_in: AtomicU64,
    /// Lines to the PC lost.
    pub dropped_out: AtomicU64,
}

impl LineFaultCounters {
    /// Every line a fault struck, both ways.
    #[must_use]
    pub fn struck(&self) -> (u64, u64) {
        let g = |c: &AtomicU64| c.load(Ordering::Relaxed);
        (
            g(&self.corrupted_in) + g(&self.corrupted_out),
            g(&self.dropped_in) + g(&self.dropped_out),
        )
    }
}

/// Which way a [`FaultyLine`] carries lines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Way {
    /// PC to controller.
    In,
    /// Controller to PC.
    Out,
}

/// One direction of the line: bytes in, whole lines out, with the faults.
pub(super) struct FaultyLine {
    faults: LineFaults,
    way: Way,
    rng: ChaCha8Rng,
    partial: Vec<u8>,
    counters: Arc<LineFaultCounters>,
}

impl FaultyLine {
    pub(super) fn new(faults: LineFaults, way: Way, counters: Arc<LineFaultCounters>) -> Self {
        let stream = match way {
            Way::In => 0x0D0D_0011,
            Way::Out => 0x0D0D_0012,
        };
        Self {
            faults,
            way,
            rng: ChaCha8Rng::seed_from_u64(faults.seed ^ stream),
            partial: Vec::new(),
            counters,
        }
    }

    /// `bytes` as they arrive: what goes on, a line at a time once its LF
    /// has come (all of it at once on a line without faults).
    pub(super) fn pass(&mut self, bytes: &[u8]) -> Vec<u8> {
        if self.faults.none() {
            return bytes.to_vec();
        }
        let mut out = Vec::with_capacity(bytes.len());
        for &b in bytes {
            self.partial.push(b);
            if b != b'\n' {
                continue;
            }
            let mut line = std::mem::take(&mut self.partial);
            let (dropped, corrupted) = match self.way {
                Way::In => (&self.counters.dropped_in, &self.counters.corrupted_in),
                Way::Out => (&self.counters.dropped_out, &self.counters.corrupted_out),
            };
            if self.faults.drop > 0.0 && self.rng.random_bool(self.faults.drop.min(1.0)) {
                dropped.fetch_add(1, Ordering::Relaxed);
                continue;
            }
            if self.faults.corrupt > 0.0 && self.rng.random_bool(self.faults.corrupt.min(1.0)) {
                // Not the line's end: a flipped LF would merge two lines,
                // which the emulator's faults never do either.
                let body = line.len().saturating_sub(2).max(1);
                let i = self.rng.random_range(0..body);
                line[i] ^= 1 << self.rng.random_range(0..7);
                corrupted.fetch_add(1, Ordering::Relaxed);
            }
            out.extend_from_slice(&line);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_perfect_line_passes_every_byte_at_once() {
        let c = Arc::new(LineFaultCounters::default());
        let mut l = FaultyLine::new(LineFaults::default(), Way::In, c);
        assert_eq!(l.pass(b"1 HB*1234\r"), b"1 HB*1234\r".to_vec());
    }

    #[test]
    fn faults_strike_whole_lines_at_about_their_rate() {
        let c = Arc::new(LineFaultCounters::default());
        let faults = LineFaults {
            corrupt: 0.1,
            drop: 0.1,
            seed: 7,
        };
        let mut l = FaultyLine::new(faults, Way::Out, Arc::clone(&c));
        let line = b"12 OK 1 0 0 -*ABCD\r\n";
        let mut passed = Vec::new();
        for _ in 0..2000 {
            // Split in two writes: a line is judged when its LF has come.
            passed.extend(l.pass(&line[..5]));
            passed.extend(l.pass(&line[5..]));
        }
        // A flipped bit can make an LF inside a line (`*` is LF with bit 5):
        // the lines are counted by their CR LF, which no flip makes.
        let lines: Vec<&[u8]> = passed
            .windows(2)
            .enumerate()
            .filter(|(_, w)| *w == b"\r\n")
            .map(|(i, _)| i + 2)
            .scan(0, |from, end| {
                let l = &passed[*from..end];
                *from = end;
                Some(l)
            })
            .collect();
        let dropped = c.dropped_out.load(Ordering::Relaxed);
        let corrupted = c.corrupted_out.load(Ordering::Relaxed);
        assert_eq!(lines.len() as u64, 2000 - dropped);
        assert!((150..250).contains(&dropped), "{dropped}");
        assert!((130..230).contains(&corrupted), "{corrupted}");
        let differ = lines.iter().filter(|l| **l != &line[..]).count() as u64;
        assert_eq!(differ, corrupted);
        // Each line keeps its end.
        assert!(lines.iter().all(|l| l.ends_with(b"\r\n")));
    }
}
