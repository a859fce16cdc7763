//! The thesis's two limb angles, defined once for the renderer's ground truth and the solver.

use glam::DVec3;

/// In-plane angle R1 in degrees of a limb whose child lies `(dx, dy)` pixels from its parent
/// (image y down): measured with image y up, in (-180, 180].
pub fn in_plane_deg(dx: f64, dy: f64) -> f64 {
    let a = (-dy).atan2(dx).to_degrees();
    if a <= -180.0 { a + 360.0 } else { a }
}

/// Signed out-of-plane angle R2 in degrees of a limb vector in the camera frame: positive when
/// the child is nearer the camera (camera z points toward the camera), in [-90, 90].
pub fn depth_deg(limb: DVec3) -> f64 {
    let len = limb.length();
    if len <= 0.0 {
        return 0.0;
    }
    (limb.z / len).clamp(-1.0, 1.0).asin().to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed() {
        assert_eq!(in_plane_deg(1.0, 0.0), 0.0);
        assert!((in_plane_deg(0.0, -1.0) - 90.0).abs() < 1e-12); // child above parent
        assert!((in_plane_deg(-1.0, 0.0) - 180.0).abs() < 1e-12);
        assert!((in_plane_deg(-1.0, -0.0) - 180.0).abs() < 1e-12);
        assert!((in_plane_deg(0.0, 1.0) + 90.0).abs() < 1e-12);
        assert!((depth_deg(DVec3::new(1.0, 0.0, 1.0)) - 45.0).abs() < 1e-12);
        assert!((depth_deg(DVec3::new(0.0, 1.0, -1.0)) + 45.0).abs() < 1e-12);
    }
}
