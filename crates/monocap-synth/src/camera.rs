//! The pinhole camera of the renderer, in monocap's camera frame (x right, y up, z toward the
//! camera, metres) and image convention (x right, y down, top-left pixel centre at (0, 0)).

use monocap_core::glam::{DMat3, DVec3};
use serde::Serialize;

/// A pinhole camera: where it is in the world, how it is turned, and its intrinsics.
#[derive(Clone, Debug, Serialize)]
pub struct Camera {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length in pixels (square pixels).
    pub focal_px: f64,
    /// Principal point x: the image centre, `(width - 1) / 2`.
    pub cx: f64,
    /// Principal point y: `(height - 1) / 2`.
    pub cy: f64,
    /// Camera centre in world coordinates (the motion's units scaled to metres).
    pub position: DVec3,
    /// Columns are the camera's x, y, z axes in world coordinates.
    pub axes: DMat3,
}

impl Camera {
    /// A camera at `position` looking at `target` with world +y up.
    pub fn look_at(
        width: u32,
        height: u32,
        fov_y_deg: f64,
        position: DVec3,
        target: DVec3,
    ) -> Self {
        let z = (position - target).normalize();
        let x = DVec3::Y.cross(z).normalize();
        let y = z.cross(x);
        let focal_px = 0.5 * f64::from(height) / (0.5 * fov_y_deg.to_radians()).tan();
        Camera {
            width,
            height,
            focal_px,
            cx: 0.5 * (f64::from(width) - 1.0),
            cy: 0.5 * (f64::from(height) - 1.0),
            position,
            axes: DMat3::from_cols(x, y, z),
        }
    }

    /// World point to camera frame (z toward the camera, so visible points have z < 0).
    pub fn to_camera(&self, world: DVec3) -> DVec3 {
        self.axes.transpose() * (world - self.position)
    }

    /// Camera-frame point to pixel coordinates; `None` behind the camera.
    pub fn project(&self, p: DVec3) -> Option<(f64, f64)> {
        if p.z >= -1e-6 {
            return None;
        }
        let inv = 1.0 / -p.z;
        Some((
            self.cx + self.focal_px * p.x * inv,
            self.cy - self.focal_px * p.y * inv,
        ))
    }

    /// The unit ray (camera frame) through pixel (u, v).
    pub fn ray(&self, u: f64, v: f64) -> DVec3 {
        DVec3::new(
            (u - self.cx) / self.focal_px,
            -(v - self.cy) / self.focal_px,
            -1.0,
        )
        .normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projects_centre_and_axes() {
        let c = Camera::look_at(
            720,
            576,
            40.0,
            DVec3::new(0.0, 1.0, 5.0),
            DVec3::new(0.0, 1.0, 0.0),
        );
        let p = c.to_camera(DVec3::new(0.0, 1.0, 0.0));
        assert!((p - DVec3::new(0.0, 0.0, -5.0)).length() < 1e-12);
        let (u, v) = c.project(p).unwrap();
        assert!((u - 359.5).abs() < 1e-9 && (v - 287.5).abs() < 1e-9);
        // A point to the world's +x (the actor's left when facing +z) lands right of centre,
        // a point above lands above (smaller v).
        let (u, _) = c.project(c.to_camera(DVec3::new(0.5, 1.0, 0.0))).unwrap();
        assert!(u > 359.5);
        let (_, v) = c.project(c.to_camera(DVec3::new(0.0, 1.5, 0.0))).unwrap();
        assert!(v < 287.5);
        // The ray through a projected point points back at it.
        let q = c.to_camera(DVec3::new(0.3, 1.4, -0.2));
        let (u, v) = c.project(q).unwrap();
        assert!(c.ray(u, v).angle_between(q) < 1e-9);
        assert!(c.project(DVec3::new(0.0, 0.0, 1.0)).is_none());
    }
}
