//! Small image snapshots of the calibration wizards' building blocks, rendered
//! with wgpu and compared pixel by pixel with the defaults' tight thresholds:
//! the step illustrations, the stepper, the Fig. 4 verification plot and the
//! caustic plot. Their data are fixed by hand (formulas, not a calibration
//! run), so a change in the procedures does not move a pixel here.
//! `UPDATE_SNAPSHOTS=1 cargo test --test gui_wizard_snapshots` rewrites them.

use egui_kittest::Harness;
use seampilot::panels::wizard::plots::{self, CausticCurve, CurveFit, Fig4, Fig4Point};
use seampilot::panels::wizard::{Mark, StepItem, illustrate, stepper};
use seampilot::ui::theme::{self, Palette, ThemeChoice};

fn harness(size: [f32; 2], ui: impl FnMut(&mut egui::Ui) + 'static) -> Harness<'static> {
    Harness::builder()
        .with_size(egui::Vec2::from(size))
        .with_theme(egui::Theme::Light)
        .with_context_setup(|ctx| theme::apply(ctx, ThemeChoice::Light))
        .wgpu()
        .build_ui(ui)
}

#[test]
fn step_illustrations() {
    let p = Palette::of(ThemeChoice::Light);
    let s = egui::vec2(320.0, 180.0);
    let mut h = harness([1650.0, 380.0], move |ui| {
        ui.horizontal(|ui| {
            illustrate::seam_positioning(ui, &p, s);
            illustrate::center_on_seam(ui, &p, s);
            illustrate::rotation(ui, &p, s, [0.0, 28.0, 0.0]);
            illustrate::rotation(ui, &p, s, [-18.0, 0.0, 0.0]);
            illustrate::rotation(ui, &p, s, [0.0, 0.0, 35.0]);
        });
        ui.horizontal(|ui| {
            illustrate::tcp_vector(ui, &p, s, [808.0, -485.0, 1198.0]);
            illustrate::rotations(ui, &p, s);
            illustrate::analyzer_positioning(ui, &p, s);
            illustrate::caustic_scan(ui, &p, s, 17, Some(5));
            illustrate::beam_waist(ui, &p, s);
        });
        ui.horizontal(|ui| {
            illustrate::tool_file(
                ui,
                &p,
                egui::vec2(200.0, 120.0),
                "sensor-calibrated.tool.json",
            );
            illustrate::laser_hazard(ui, 90.0);
        });
    });
    h.run();
    h.snapshot("wizard_illustrations");
}

#[test]
fn stepper_marks_every_state() {
    let p = Palette::of(ThemeChoice::Light);
    let items = vec![
        StepItem {
            title: "Position the sensor",
            note: "At the calibration seam".into(),
            mark: Mark::Done,
            enabled: true,
        },
        StepItem {
            title: "Center on seam",
            note: "Centering…".into(),
            mark: Mark::Busy,
            enabled: true,
        },
        StepItem {
            title: "Measure",
            note: "Confirm the start position".into(),
            mark: Mark::Attention,
            enabled: true,
        },
        StepItem {
            title: "Result",
            note: "V, the error table, σ".into(),
            mark: Mark::Next,
            enabled: true,
        },
        StepItem {
            title: "Verification (Fig. 4)",
            note: "Outside ±323 µm".into(),
            mark: Mark::Failed,
            enabled: true,
        },
        StepItem {
            title: "Accept and save",
            note: "Set the tool in the cell".into(),
            mark: Mark::Todo,
            enabled: false,
        },
    ];
    let mut h = harness([250.0, 330.0], move |ui| {
        stepper(ui, &p, &items, 2);
    });
    h.run();
    h.snapshot("wizard_stepper");
}

#[test]
fn fig4_plot_of_a_slightly_wrong_tcp() {
    // A TCP 40 µm off along zs: rotating about xs and ys swings the real TCP
    // off the seam by V·sin θ (hand-worked, no noise).
    let v_um = [0.0, 0.0, 40.0];
    let mut fig = Fig4 {
        band_um: 120.0,
        limits_deg: [18.0, 28.0, 35.0],
        ..Fig4::default()
    };
    for k in 0..3 {
        for i in 0..7 {
            let lim = fig.limits_deg[k];
            let a = lim * (f64::from(i) / 3.0 - 1.0);
            let s = a.to_radians().sin();
            let c = a.to_radians().cos();
            let (xs, ys, zs) = match k {
                0 => (0.0, -v_um[2] * s, v_um[2] * (1.0 - c)),
                1 => (v_um[2] * s, 0.0, v_um[2] * (1.0 - c)),
                _ => (0.0, 0.0, 0.0),
            };
            fig.per_axis[k].push(Fig4Point {
                angle_deg: a,
                xs_um: xs,
                ys_um: ys,
                zs_um: zs,
            });
        }
    }
    let p = Palette::of(ThemeChoice::Light);
    let mut h = harness([900.0, 270.0], move |ui| {
        plots::fig4_legend(ui, &p, fig.band_um);
        plots::fig4(ui, &p, "fig4", &fig, 230.0);
    });
    h.run();
    h.snapshot("wizard_fig4");
}

#[test]
fn caustic_plot_with_its_fit() {
    // d(z)² = d0² + Θ²(z − z0)²: 300 µm, 112 mrad, waist at −600.9 mm; 17
    // planes over ±3 zR with a fixed ±1 % wiggle.
    let fit = CurveFit {
        z0_mm: -600.9,
        d0_um: 300.0,
        theta_scan_mrad: 112.0,
    };
    let zr = fit.rayleigh_scan_mm();
    let points = (0..17)
        .map(|i| {
            let z = fit.z0_mm + zr * 3.0 * (f64::from(i) / 8.0 - 1.0);
            let wiggle = if i % 2 == 0 { 1.01 } else { 0.99 };
            [z, fit.diameter_um(z) * wiggle]
        })
        .collect();
    let curve = CausticCurve {
        label: "0°".into(),
        points,
        fit: Some(fit),
    };
    let p = Palette::of(ThemeChoice::Light);
    let mut h = harness([640.0, 300.0], move |ui| {
        plots::caustic(ui, &p, "caustic", &curve, 250.0);
    });
    h.run();
    h.snapshot("wizard_caustic");
}
