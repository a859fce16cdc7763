//! Rasterising the scene: the body as depth-tested grey capsules, markers as emissive spheres
//! with anti-aliased edges, composited front to back so that overlapping markers are exact.

use crate::camera::Camera;
use monocap_core::glam::DVec3;

/// Background grey of the dim room: dark, but not zero so that noise has somewhere to go.
pub const BACKGROUND: u8 = 12;
/// Brightest grey of the body silhouette; far below the markers' saturated channels so that a
/// threshold separates them, as in the thesis's dark-room set-up.
pub const BODY_GREY: f32 = 72.0;

/// A body segment in camera space and on screen.
#[derive(Clone, Copy, Debug)]
pub struct Capsule {
    /// Endpoints in the camera frame (metres).
    pub a: DVec3,
    /// Second endpoint.
    pub b: DVec3,
    /// Radius in metres.
    pub radius: f64,
    // Screen-space form, f32 for the per-pixel loop.
    ua: f32,
    va: f32,
    ub: f32,
    vb: f32,
    da: f32,
    db: f32,
    ra: f32,
    rb: f32,
    /// Pixel bounding box (inclusive, clipped to the image).
    pub bbox: Option<[u32; 4]>,
}

impl Capsule {
    /// Projects a segment; segments that reach behind the camera are dropped (bbox None).
    pub fn new(camera: &Camera, a: DVec3, b: DVec3, radius: f64) -> Capsule {
        let mut c = Capsule {
            a,
            b,
            radius,
            ua: 0.0,
            va: 0.0,
            ub: 0.0,
            vb: 0.0,
            da: 0.0,
            db: 0.0,
            ra: 0.0,
            rb: 0.0,
            bbox: None,
        };
        let near = 0.05 + radius;
        if -a.z < near || -b.z < near {
            return c;
        }
        let (Some(pa), Some(pb)) = (camera.project(a), camera.project(b)) else {
            return c;
        };
        let f = camera.focal_px;
        c.ua = pa.0 as f32;
        c.va = pa.1 as f32;
        c.ub = pb.0 as f32;
        c.vb = pb.1 as f32;
        c.da = -a.z as f32;
        c.db = -b.z as f32;
        c.ra = (f * radius / -a.z) as f32;
        c.rb = (f * radius / -b.z) as f32;
        let r = c.ra.max(c.rb) + 1.0;
        let x0 = (c.ua.min(c.ub) - r).floor();
        let x1 = (c.ua.max(c.ub) + r).ceil();
        let y0 = (c.va.min(c.vb) - r).floor();
        let y1 = (c.va.max(c.vb) + r).ceil();
        let (w, h) = (camera.width as f32, camera.height as f32);
        if x1 < 0.0 || y1 < 0.0 || x0 >= w || y0 >= h {
            return c;
        }
        c.bbox = Some([
            x0.max(0.0) as u32,
            y0.max(0.0) as u32,
            x1.min(w - 1.0) as u32,
            y1.min(h - 1.0) as u32,
        ]);
        c
    }

    /// Depth (metres along -z) of the capsule's front surface at pixel (x, y), and how squarely
    /// it faces the camera there (1 on the axis, 0 at the silhouette); `None` if not covered.
    #[inline]
    pub fn hit(&self, x: f32, y: f32) -> Option<(f32, f32)> {
        let (dx, dy) = (self.ub - self.ua, self.vb - self.va);
        let len2 = dx * dx + dy * dy;
        let (px, py) = (x - self.ua, y - self.va);
        let t = if len2 > 1e-6 {
            ((px * dx + py * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (ex, ey) = (px - t * dx, py - t * dy);
        let d2 = ex * ex + ey * ey;
        let r = self.ra + t * (self.rb - self.ra);
        let r2 = r * r;
        if d2 >= r2 {
            return None;
        }
        let n = (1.0 - d2 / r2).sqrt();
        let depth = self.da + t * (self.db - self.da) - self.radius as f32 * n;
        Some((depth, n))
    }

    /// True when the 3-D point lies within `margin` of the capsule's surface or inside it.
    pub fn embeds(&self, p: DVec3, margin: f64) -> bool {
        let ab = self.b - self.a;
        let t = if ab.length_squared() > 1e-12 {
            ((p - self.a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p - (self.a + ab * t)).length() < self.radius + margin
    }

    fn contains_px(&self, x: u32, y: u32) -> bool {
        match self.bbox {
            Some([x0, y0, x1, y1]) => x >= x0 && x <= x1 && y >= y0 && y <= y1,
            None => false,
        }
    }
}

/// A marker sphere to draw this frame.
#[derive(Clone, Copy, Debug)]
pub struct Sphere {
    /// Centre in the camera frame.
    pub centre: DVec3,
    /// Radius in metres.
    pub radius: f64,
    /// Emissive colour.
    pub colour: [u8; 3],
    /// Bit i set: capsule i never hides this sphere (the segments the marker sits on).
    pub own_segments: u128,
}

/// Reusable per-frame buffers, so rendering a frame allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    depth: Vec<f32>,
    base: Vec<u8>,
    alpha: Vec<f32>,
    touched: Vec<usize>,
}

impl Scratch {
    fn reset(&mut self, n: usize) {
        if self.depth.len() != n {
            self.depth = vec![f32::INFINITY; n];
            self.base = vec![BACKGROUND; n];
            self.alpha = vec![0.0; n];
        } else {
            self.depth.fill(f32::INFINITY);
            self.base.fill(BACKGROUND);
        }
        for &i in &self.touched {
            self.alpha[i] = 0.0;
        }
        self.touched.clear();
    }
}

/// Draws the body into `rgb` (which must be width*height*3 bytes) and fills the depth buffer.
pub fn draw_body(camera: &Camera, capsules: &[Capsule], rgb: &mut [u8], scratch: &mut Scratch) {
    let w = camera.width as usize;
    let n = w * camera.height as usize;
    scratch.reset(n);
    rgb.fill(BACKGROUND);
    for c in capsules {
        let Some([x0, y0, x1, y1]) = c.bbox else {
            continue;
        };
        for y in y0..=y1 {
            let row = y as usize * w;
            for x in x0..=x1 {
                if let Some((depth, facing)) = c.hit(x as f32, y as f32) {
                    let i = row + x as usize;
                    if depth < scratch.depth[i] {
                        scratch.depth[i] = depth;
                        let g = (BODY_GREY * (0.45 + 0.55 * facing) + 0.5) as u8;
                        scratch.base[i] = g;
                        rgb[3 * i..3 * i + 3].fill(g);
                    }
                }
            }
        }
    }
}

/// Draws marker spheres over the body, nearest first, and returns for each the fraction of its
/// disc that ended up drawn (0 = absent). `capsules` hide a marker unless they embed it or are
/// among its `own_segments` (the limbs a marker sits on must not hide it); `skip[k]` leaves marker k out (forced dropouts).
pub fn draw_markers(
    camera: &Camera,
    capsules: &[Capsule],
    spheres: &[Sphere],
    skip: &[bool],
    rgb: &mut [u8],
    scratch: &mut Scratch,
) -> Vec<f64> {
    let w = camera.width as usize;
    let f = camera.focal_px;
    let mut visible = vec![0.0; spheres.len()];
    let mut order: Vec<usize> = (0..spheres.len()).collect();
    order.sort_by(|&a, &b| spheres[b].centre.z.total_cmp(&spheres[a].centre.z));
    for k in order {
        let s = spheres[k];
        let dist = s.centre.length();
        if skip[k] || -s.centre.z < s.radius + 0.05 || dist <= s.radius {
            continue;
        }
        let Some((u, v)) = camera.project(s.centre) else {
            continue;
        };
        let dir = s.centre / dist;
        let alpha = (s.radius / dist).asin();
        // Pixels per radian at this direction: the edge ramp is one pixel wide.
        let px_per_rad = f / (-dir.z);
        let reach = f * alpha.tan() / (-dir.z) + 2.0;
        let occluders: Vec<&Capsule> = capsules
            .iter()
            .enumerate()
            .filter(|(i, c)| {
                let own = *i < 128 && s.own_segments & (1u128 << i) != 0;
                c.bbox.is_some() && !own && !c.embeds(s.centre, s.radius)
            })
            .map(|(_, c)| c)
            .collect();
        let x0 = (u - reach).floor() as i64;
        let x1 = (u + reach).ceil() as i64;
        let y0 = (v - reach).floor() as i64;
        let y1 = (v + reach).ceil() as i64;
        let (mut total, mut drawn) = (0.0f64, 0.0f64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let ray = camera.ray(x as f64, y as f64);
                let beta = ray.cross(dir).length().atan2(ray.dot(dir));
                let cov = (0.5 + (alpha - beta) * px_per_rad).clamp(0.0, 1.0);
                if cov <= 0.0 {
                    continue;
                }
                total += cov;
                if x < 0 || y < 0 || x >= camera.width as i64 || y >= camera.height as i64 {
                    continue;
                }
                let (xu, yu) = (x as u32, y as u32);
                let centrality = (1.0 - (beta / alpha).min(1.0).powi(2)).sqrt();
                let depth = (-s.centre.z - s.radius * centrality) as f32;
                let hidden = occluders.iter().any(|c| {
                    c.contains_px(xu, yu)
                        && c.hit(x as f32, y as f32).is_some_and(|(d, _)| d < depth)
                });
                if hidden {
                    continue;
                }
                let i = y as usize * w + x as usize;
                let a_before = scratch.alpha[i];
                let eff = cov as f32 * (1.0 - a_before);
                if eff <= 0.0 {
                    continue;
                }
                if a_before == 0.0 {
                    scratch.touched.push(i);
                }
                scratch.alpha[i] = a_before + eff;
                drawn += f64::from(eff);
                // Fluorescent markers glow a little brighter in the middle (radially symmetric,
                // so the intensity-weighted centroid stays at the projected centre).
                let glow = 0.85 + 0.15 * centrality as f32;
                let base = f32::from(scratch.base[i]);
                for c in 0..3 {
                    let p = &mut rgb[3 * i + c];
                    let target = f32::from(s.colour[c]) * glow;
                    *p = (f32::from(*p) + eff * (target - base))
                        .round()
                        .clamp(0.0, 255.0) as u8;
                }
            }
        }
        visible[k] = if total > 0.0 {
            (drawn / total).min(1.0)
        } else {
            0.0
        };
    }
    visible
}

/// Draws a flat bright disc (a distractor light) at pixel (u, v) with an anti-aliased edge.
pub fn draw_disc(camera: &Camera, u: f64, v: f64, radius: f64, colour: [u8; 3], rgb: &mut [u8]) {
    let w = camera.width as i64;
    let h = camera.height as i64;
    let r = radius + 1.0;
    for y in ((v - r).floor() as i64).max(0)..=((v + r).ceil() as i64).min(h - 1) {
        for x in ((u - r).floor() as i64).max(0)..=((u + r).ceil() as i64).min(w - 1) {
            let d = ((x as f64 - u).powi(2) + (y as f64 - v).powi(2)).sqrt();
            let cov = (radius + 0.5 - d).clamp(0.0, 1.0) as f32;
            if cov > 0.0 {
                let i = (y * w + x) as usize * 3;
                for c in 0..3 {
                    let p = &mut rgb[i + c];
                    *p = (f32::from(*p) * (1.0 - cov) + f32::from(colour[c]) * cov).round() as u8;
                }
            }
        }
    }
}
