//! Helpers shared by the integration tests.
#![allow(dead_code)]

use monocap_core::Motion;
use monocap_core::glam::DVec3;
use monocap_core::rotation::angle_between;

/// Rotations must survive write→read within this many degrees (the brief's tolerance).
pub const ROTATION_TOL_DEG: f64 = 1e-6;
/// World positions must survive write→read within this many skeleton units.
pub const POSITION_TOL: f64 = 1e-6;

/// Asserts that `b` is `a` after a write→read round trip: same hierarchy and frame time,
/// rotations and world positions (every joint and end site, every frame) within tolerance.
/// Returns the worst rotation error (degrees) and the worst position error.
pub fn assert_same_motion(a: &Motion, b: &Motion, what: &str) -> (f64, f64) {
    assert_eq!(a.skeleton, b.skeleton, "{what}: hierarchy differs");
    assert_eq!(a.frame_time, b.frame_time, "{what}: frame time differs");
    assert_eq!(
        a.frames.len(),
        b.frames.len(),
        "{what}: frame count differs"
    );
    let mut worst_deg = 0.0f64;
    let mut worst_pos = 0.0f64;
    for (f, (pa, pb)) in a.frames.iter().zip(&b.frames).enumerate() {
        for (j, (qa, qb)) in pa.rotations.iter().zip(&pb.rotations).enumerate() {
            let d = angle_between(*qa, *qb).to_degrees();
            worst_deg = worst_deg.max(d);
            assert!(
                d < ROTATION_TOL_DEG,
                "{what}: frame {f} joint {j} rotation off by {d}°"
            );
        }
        let wa = a.skeleton.world_transforms(pa);
        let wb = b.skeleton.world_transforms(pb);
        let ea = a.skeleton.end_site_positions(&wa);
        let eb = b.skeleton.end_site_positions(&wb);
        let pos_a = wa.iter().map(|w| w.position).chain(ea.iter().map(|e| e.1));
        let pos_b: Vec<DVec3> = wb
            .iter()
            .map(|w| w.position)
            .chain(eb.iter().map(|e| e.1))
            .collect();
        for (j, (xa, xb)) in pos_a.zip(&pos_b).enumerate() {
            let d = (xa - *xb).length();
            worst_pos = worst_pos.max(d);
            assert!(d < POSITION_TOL, "{what}: frame {f} point {j} moved by {d}");
        }
    }
    (worst_deg, worst_pos)
}
