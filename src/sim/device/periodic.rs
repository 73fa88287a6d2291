//! The device's periodic threads: the ticker (heartbeat watchdog, scheduled
//! faults, status events) and the sensor stream.

use std::sync::atomic::Ordering;
use std::thread;
use std::time::{Duration, Instant};

use rand::Rng;
use rand_distr::StandardNormal;

use super::Ctl;
use super::stats::bump;
use crate::backend::cell::StopSignal;
use crate::serial::protocol::{Incoming, Sample, code};
use crate::sim::{SimWorld, lock, sensor};

impl Ctl {
    /// The ticker: heartbeat watchdog, scheduled faults, status events.
    pub(super) fn run_ticker(&self) {
        let mut last_sent: Option<(bool, bool, Option<String>)> = None;
        let (mut estop_done, mut enable_done) = (false, false);
        let watchdog = Duration::from_secs_f64(self.cfg.watchdog_ms.max(1.0) / 1000.0);
        while !self.shutdown.load(Ordering::SeqCst) {
            let t = self.started.elapsed().as_secs_f64();
            if let Some(at) = self.cfg.faults.estop_at_s
                && !estop_done
                && t >= at
            {
                estop_done = true;
                self.sim.set_estop(true);
                self.halt(code::ESTOP);
            }
            if let Some(at) = self.cfg.faults.enable_off_at_s
                && !enable_done
                && t >= at
            {
                enable_done = true;
                self.sim.set_enabled(false);
                self.halt(code::NOT_ENABLED);
            }
            if lock(&self.last_rx).elapsed() > watchdog && self.halt(code::HEARTBEAT) {
                bump(&self.stats.watchdog_trips);
            }
            let s = self.sim.world().status.clone();
            let key = (s.enabled, s.estop, s.fault.clone());
            if last_sent.as_ref() != Some(&key) {
                last_sent = Some(key);
                self.out.send(&Incoming::Status(self.status()));
            }
            thread::sleep(Duration::from_millis(2));
        }
    }

    /// The sensor stream: one compact sample line per period.
    pub(super) fn run_stream(&self) {
        let never = StopSignal::new();
        let clock = self.sim.clock();
        let sensor_period_s = 1.0 / self.sim.scenario().sensor.info.rate_hz;
        let mut counter: u8 = 0;
        let mut next = Instant::now();
        while !self.shutdown.load(Ordering::SeqCst) {
            let hz = *lock(&self.stream_hz);
            if !(hz > 0.0) {
                thread::sleep(Duration::from_millis(5));
                next = Instant::now();
                continue;
            }
            // One sensor period of cell time passes per sample: instantly on
            // a virtual clock, by sleeping on a real one.
            clock.wait(sensor_period_s, &never);
            next += Duration::from_secs_f64(1.0 / hz);
            let now = Instant::now();
            if next > now {
                thread::sleep(next - now);
            } else if now - next > Duration::from_millis(50) {
                next = now;
            }
            if self.line.dead() {
                continue;
            }
            self.out.send_with(|| {
                let point = noisy_reading(&mut self.sim.world());
                let s = Sample::from_mm(counter, point);
                counter = counter.wrapping_add(1);
                Some(s.encode())
            });
            bump(&self.stats.samples_sent);
        }
    }
}

/// One reading as the simulated sensor takes it (the same model and noise
/// as `SimSensor::read`, without its wait): `(ys, zs, ρs)` or `None` when
/// the seam is lost.
fn noisy_reading(w: &mut SimWorld) -> Option<(f64, f64, f64)> {
    w.readings += 1;
    let exact = sensor::exact_reading(w)?;
    let noise = w.scenario.noise;
    let s_mm = noise.sensor_um * 1e-3;
    let rng = &mut w.sensor_rng;
    let mut draw = |s: f64| -> f64 {
        let z: f64 = rng.sample(StandardNormal);
        z * s
    };
    let ys = exact.ys_mm + draw(s_mm);
    let zs = exact.zs_mm + draw(s_mm);
    let rho = exact.rho_deg + draw(noise.rho_deg);
    Some((ys, zs, rho))
}
