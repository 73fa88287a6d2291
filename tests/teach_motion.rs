//! Straight moves between tool-down poses: the safety guard interpolates the
//! orientation along the line to check every joint. A tool pointing straight
//! down is often a half-turn from the world frame, where an iterative matrix
//! to quaternion conversion started at the identity cannot move; teaching a
//! bracket seam was refused mid-way ("joint 4 jumps 58°") until the guard
//! used the exact conversion.

use seampilot::backend::guard::interpolate;
use seampilot::geometry::Location;

#[test]
fn interpolation_between_half_turns_stays_between_them() {
    // Both are half-turns (trace −1): z down, x in the table's plane.
    let a = Location::trans(597.760, -71.017, -600.0, -102.295, 180.0, 0.0);
    let b = Location::from_parts(
        nalgebra::Vector3::new(597.678, -70.999, -600.0),
        nalgebra::Matrix3::new(
            0.130_555_957_202_948_33,
            0.991_440_942_284_925_9,
            0.0,
            0.991_440_942_284_925_9,
            -0.130_555_957_202_948_33,
            0.0,
            0.0,
            0.0,
            -1.0,
        ),
    );
    assert!((b.rotation().trace() + 1.0).abs() < 1e-12, "a half-turn");
    let total = a.angle_to_deg(&b);
    assert!((total - 4.8).abs() < 0.2, "{total}");
    for i in 0..=12 {
        let f = f64::from(i) / 12.0;
        let m = interpolate(&a, &b, f);
        // On the shortest rotation from a to b, evenly.
        assert!((a.angle_to_deg(&m) - f * total).abs() < 1e-6, "f = {f}");
        assert!(
            (m.angle_to_deg(&b) - (1.0 - f) * total).abs() < 1e-6,
            "f = {f}"
        );
        assert!((m.z_axis().z + 1.0).abs() < 1e-9, "z stays down at f = {f}");
    }
}
