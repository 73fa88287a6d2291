//! The beam analyzer on its own line, served by the simulated analyzer over
//! in-process pipes: measurements through its codec, errors mapped back to
//! the device errors, and the line re-opened after the analyzer hung up.

mod support {
    pub mod scenarios;
}

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use seampilot::backend::cell::RealClock;
use seampilot::backend::devices::{BeamAnalyzer, DeviceError};
use seampilot::backend::devices::{MotionKind, MoveRequest};
use seampilot::backend::{Cell, ToolKind};
use seampilot::serial::{AnalyzerTimings, Connector, Halves, SerialAnalyzer};
use seampilot::sim::device::serve_analyzer;
use seampilot::sim::{Scenario, SimCell, TimeMode};

const PORT: &str = "/dev/ttyANALYZER";

/// Each connect starts a new simulated analyzer on fresh pipes; the flags
/// let the test hang one up.
struct Analyzers {
    sim: SimCell,
    stops: Arc<Mutex<Vec<Arc<AtomicBool>>>>,
}

impl Connector for Analyzers {
    fn port(&self) -> &str {
        PORT
    }
    fn connect(&mut self) -> std::io::Result<Halves> {
        let (pc_r, dev_w) = std::io::pipe()?;
        let (dev_r, pc_w) = std::io::pipe()?;
        let stop = Arc::new(AtomicBool::new(false));
        self.stops.lock().expect("flags").push(Arc::clone(&stop));
        let sim = self.sim.clone();
        std::thread::spawn(move || {
            let _ = serve_analyzer(&sim, (Box::new(dev_r), Box::new(dev_w)), &stop);
        });
        Ok((Box::new(pc_r), Box::new(pc_w)))
    }
}

fn exact() -> Scenario {
    support::scenarios::exact_paper()
}

fn over_the_analyzer(cell: &mut Cell) {
    let focus = cell.layout.focus_start.expect("analyzer");
    cell.use_tool(ToolKind::Laser).expect("tool");
    cell.robot
        .move_to(&MoveRequest::operator(focus, 100.0, MotionKind::Joint))
        .expect("moves");
}

#[test]
fn measurements_errors_and_a_reconnect() {
    let sim = SimCell::new(exact(), TimeMode::Virtual);
    let mut cell = sim.cell();
    over_the_analyzer(&mut cell);
    let flags = Arc::new(Mutex::new(Vec::<Arc<AtomicBool>>::new()));
    let conn = Analyzers {
        sim: sim.clone(),
        stops: Arc::clone(&flags),
    };
    let mut analyzer = SerialAnalyzer::open(
        Box::new(conn),
        AnalyzerTimings {
            reply_timeout_s: 0.5,
            reconnect_initial_s: 0.0,
            ..AnalyzerTimings::default()
        },
        Arc::new(RealClock::new(1.0)),
    )
    .expect("INFO answered");
    let local = cell.analyzer().expect("analyzer").info();
    assert!((analyzer.info().rated_power_w - local.rated_power_w).abs() < 0.005);
    // No beam yet: the analyzer's ERR 1 is the device's NoBeam.
    assert!(matches!(analyzer.measure(), Err(DeviceError::NoBeam)));
    let laser = cell.laser().expect("laser");
    laser.arm().expect("arm");
    laser.fire(0.5 * local.rated_power_w, 5.0).expect("fire");
    let serial = analyzer.measure().expect("beam");
    let direct = cell.analyzer().expect("analyzer").measure().expect("beam");
    assert!((serial.diameter_um() - direct.diameter_um()).abs() <= 0.05 + 1e-9);
    // The analyzer hangs up: the next request reports it, naming the port;
    // the one after re-opens the line and measures again.
    flags.lock().expect("flags")[0].store(true, Ordering::SeqCst);
    let e = analyzer.measure().expect_err("hung up");
    assert!(e.to_string().ends_with(PORT), "{e}");
    let again = analyzer.measure().expect("re-opened");
    assert!((again.diameter_um() - direct.diameter_um()).abs() <= 0.05 + 1e-9);
    assert_eq!(flags.lock().expect("flags").len(), 2);
    assert_eq!(analyzer.bad_sentences, 0);
}
