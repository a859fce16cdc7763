//! The synthetic marker-video renderer: real motion capture in, a marker video with exact ground
//! truth out. Every accuracy test of monocap stands on it, the way the thesis used Maya renders.
//!
//! The central types are [`SceneConfig`] (what to render), [`Renderer`] (poses, camera and
//! rasteriser for one scene) and [`FrameTruth`] (where every marker really is):
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use monocap_synth::{Renderer, SceneConfig};
//! let motion = monocap_bvh::read("walk.bvh".as_ref())?;
//! let renderer = Renderer::new(&motion, SceneConfig::default())?;
//! let frame = renderer.render(30);
//! println!("l_hand at {:.2}, {:.2}", frame.truth.markers[0].x, frame.truth.markers[0].y);
//! # Ok(()) }
//! ```

pub mod actor;
pub mod camera;
pub mod output;
pub mod raster;
pub mod scenes;

pub use camera::Camera;
pub use raster::Scratch;

use actor::Timeline;
use monocap_core::glam::{DQuat, DVec3};
use monocap_core::{Colour, MarkerSet, Motion, Pose, RgbImage, RigMap, Skeleton};
use raster::{Capsule, Sphere};
use serde::Serialize;

/// Errors of the renderer.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// The markers cannot be placed on this motion's skeleton, or a core value was refused.
    #[error(transparent)]
    Core(#[from] monocap_core::CoreError),
    /// A configuration value is out of range.
    #[error("scene setting {name}: {message}")]
    Config {
        /// The setting's name.
        name: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// The motion has no frames or the time window falls outside it.
    #[error("motion: {0}")]
    Motion(String),
    /// A scene name that does not exist.
    #[error(
        "unknown scene {0:?}; scenes are {list}, {held_out}",
        list = scenes::NAMES.join(", "),
        held_out = scenes::HELD_OUT.join(", ")
    )]
    UnknownScene(String),
    /// Reading a motion file failed.
    #[error("{0}")]
    Read(String),
    /// Writing an output failed.
    #[error("{path}: {source}")]
    Io {
        /// The file being written.
        path: std::path::PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// How the camera is placed relative to the actor.
#[derive(Clone, Debug, Serialize)]
pub struct CameraConfig {
    /// Turn the camera this many degrees about the actor (0 = straight in front, 90 = the
    /// actor's left side). The init T-pose always faces the camera.
    pub yaw_deg: f64,
    /// Raise the camera this many degrees above the actor's mid height, looking down.
    pub elevation_deg: f64,
    /// Vertical field of view in degrees.
    pub fov_deg: f64,
    /// Distance in metres from the actor's centre; `None` = auto-fit (see [`AUTO_FIT_FILL`]).
    pub distance_m: Option<f64>,
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig {
            yaw_deg: 0.0,
            elevation_deg: 0.0,
            fov_deg: DEFAULT_FOV_DEG,
            distance_m: None,
        }
    }
}

/// A bright spot that is not a marker (a lamp, a reflection) for robustness tests.
#[derive(Clone, Debug, Serialize)]
pub struct Distractor {
    /// Pixel x of the centre.
    pub x: f64,
    /// Pixel y of the centre.
    pub y: f64,
    /// Radius in pixels.
    pub radius_px: f64,
    /// Its colour.
    pub colour: [u8; 3],
    /// First frame shown.
    pub first_frame: usize,
    /// Last frame shown (inclusive).
    pub last_frame: usize,
}

/// A forced dropout: the marker is not drawn in these frames (turned from the light).
#[derive(Clone, Debug, Serialize)]
pub struct Dropout {
    /// Marker name.
    pub marker: String,
    /// First frame missing.
    pub first_frame: usize,
    /// Last frame missing (inclusive).
    pub last_frame: usize,
}

/// Fast sideways moves of the whole actor along the camera's x axis, for fast-motion tests:
/// the sideways offset passes through each waypoint (output time s, offset m), easing in and
/// out between them (velocity ∝ sin², so the peak speed is twice the mean of each move).
#[derive(Clone, Debug, Serialize)]
pub struct Dash {
    /// (time s, offset m) in increasing time; before the first and after the last the offset
    /// holds.
    pub waypoints: Vec<(f64, f64)>,
}

/// Vertical field of view of the default camera: a typical camcorder at its wide end.
pub const DEFAULT_FOV_DEG: f64 = 40.0;
/// Auto-fit places the camera so that the T-pose fills this fraction of the image height.
pub const AUTO_FIT_FILL: f64 = 0.7;
/// Markers are spheres of this radius (3 cm: a ping-pong-ball-sized fluorescent marker).
pub const DEFAULT_MARKER_RADIUS_M: f64 = 0.03;
/// Sub-frames of motion blur cover this fraction of the frame interval (a 180° shutter).
pub const SHUTTER_FRACTION: f64 = 0.5;
/// Longest render accepted, in seconds after the init pose: an hour is 90,000 frames at
/// 25 fps; more is a typo (`1e9`), and preparing it alone (the auto-fit visits every frame)
/// would run for hours.
pub const MAX_DURATION_S: f64 = 3600.0;
/// Output frame rates accepted: 1 to 1000 fps, the rates the Y4M reader accepts back.
pub const FPS_RANGE: std::ops::RangeInclusive<f64> = 1.0..=1000.0;
/// Camera yaw accepted, degrees (a full turn either way).
pub const YAW_RANGE_DEG: std::ops::RangeInclusive<f64> = -360.0..=360.0;
/// Camera elevation accepted, degrees: short of straight down or up, where the camera's
/// up direction is undefined.
pub const ELEVATION_RANGE_DEG: std::ops::RangeInclusive<f64> = -89.0..=89.0;
/// Largest distractor position or radius accepted, pixels (the largest image is 8192 wide).
pub const MAX_DISTRACTOR_PX: f64 = 1e5;

/// Seconds of `motion` after `config.start_s` at the config's playback speed: the longest
/// `duration_s` that renders motion rather than its last pose held still.
pub fn motion_left_s(motion: &Motion, config: &SceneConfig) -> f64 {
    (motion.duration() - config.start_s) / config.time_scale
}

/// Everything that decides a render; written to scene.json.
#[derive(Clone, Debug, Serialize)]
pub struct SceneConfig {
    /// Image width in pixels (default 720, PAL DV).
    pub width: u32,
    /// Image height in pixels (default 576).
    pub height: u32,
    /// Output frames per second (default 25).
    pub fps: f64,
    /// Where in the source motion to start (s).
    pub start_s: f64,
    /// How much motion to render after the init pose (s); `None` = to the end.
    pub duration_s: Option<f64>,
    /// Seconds of T-pose at the start (the init pose the tracker labels).
    pub init_s: f64,
    /// Seconds of blend from the T-pose into the motion.
    pub blend_s: f64,
    /// Playback speed of the motion.
    pub time_scale: f64,
    /// The markers the actor wears.
    #[serde(serialize_with = "output::serialize_marker_set")]
    pub marker_set: MarkerSet,
    /// Where they sit on a skeleton the built-in maps do not know.
    #[serde(skip)]
    pub rig: Option<RigMap>,
    /// Colours per marker, overriding the set's (e.g. both hands the same colour).
    #[serde(skip)]
    pub colours: Option<Vec<Colour>>,
    /// Marker sphere radius in metres.
    pub marker_radius_m: f64,
    /// Camera placement.
    pub camera: CameraConfig,
    /// The actor is scaled to this height in metres.
    pub actor_height_m: f64,
    /// Standard deviation of Gaussian sensor noise, in 8-bit levels.
    pub noise_sigma: f64,
    /// Sub-frames averaged per frame for motion blur (1 = none).
    pub blur_subframes: u32,
    /// Bright spots that are not markers.
    pub distractors: Vec<Distractor>,
    /// Forced dropouts.
    pub dropouts: Vec<Dropout>,
    /// A fast sideways dash of the actor.
    pub dash: Option<Dash>,
    /// Seed of the noise, so each render is reproducible.
    pub seed: u64,
}

impl Default for SceneConfig {
    fn default() -> Self {
        SceneConfig {
            width: 720,
            height: 576,
            fps: 25.0,
            start_s: 0.0,
            duration_s: None,
            init_s: 1.0,
            blend_s: 0.5,
            time_scale: 1.0,
            marker_set: MarkerSet::full12(),
            rig: None,
            colours: None,
            marker_radius_m: DEFAULT_MARKER_RADIUS_M,
            camera: CameraConfig::default(),
            actor_height_m: 1.75,
            noise_sigma: 0.0,
            blur_subframes: 1,
            distractors: Vec::new(),
            dropouts: Vec::new(),
            dash: None,
            seed: 1,
        }
    }
}

/// Where one marker really is in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarkerTruth {
    /// Pixel x of the projected centre (OpenCV convention).
    pub x: f64,
    /// Pixel y of the projected centre.
    pub y: f64,
    /// Fraction of the marker's disc actually drawn: 0 = absent, 1 = fully visible.
    pub visible: f64,
    /// Centre in the camera frame, metres.
    pub position_cam: DVec3,
}

/// The ground truth of one frame, markers in the marker set's order.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameTruth {
    /// Frame index from 0.
    pub frame: usize,
    /// `frame / fps`.
    pub time_s: f64,
    /// One entry per marker.
    pub markers: Vec<MarkerTruth>,
}

/// A rendered frame and its truth.
#[derive(Clone, Debug)]
pub struct RenderedFrame {
    /// The pixels.
    pub image: RgbImage,
    /// Where the markers are.
    pub truth: FrameTruth,
}

/// A scene ready to render any frame, in any order.
#[derive(Clone, Debug)]
pub struct Renderer {
    config: SceneConfig,
    timeline: Timeline,
    sites: Vec<Vec<usize>>,
    colours: Vec<Colour>,
    camera: Camera,
    segments: Vec<(usize, Option<DVec3>, usize, f64)>,
    frame_count: usize,
    scale: f64,
    noise_table: Vec<i16>,
    own_segments: Vec<u128>,
}

impl Renderer {
    /// Prepares a scene: scales the actor, builds the T-pose and the camera.
    pub fn new(motion: &Motion, config: SceneConfig) -> Result<Renderer, SynthError> {
        check_config(&config)?;
        if motion.frames.is_empty() {
            return Err(SynthError::Motion("the motion has no frames".into()));
        }
        if !(0.0..=motion.duration()).contains(&config.start_s) {
            return Err(SynthError::Config {
                name: "start",
                message: format!(
                    "{:.3} s is outside the motion (0 to {:.3} s)",
                    config.start_s,
                    motion.duration()
                ),
            });
        }
        let sites = config
            .marker_set
            .resolve(&motion.skeleton, config.rig.as_ref())?;
        let colours = match &config.colours {
            Some(c) if c.len() == config.marker_set.markers.len() => c.clone(),
            Some(c) => {
                return Err(SynthError::Config {
                    name: "colours",
                    message: format!(
                        "{} colours for {} markers",
                        c.len(),
                        config.marker_set.markers.len()
                    ),
                });
            }
            None => config.marker_set.colours(),
        };

        // Scale to metres from the T-pose height.
        let rest_t = actor::tpose(&motion.skeleton, &config.marker_set, &sites);
        let units_height = actor::pose_height(&motion.skeleton, &rest_t);
        if units_height <= 0.0 || !units_height.is_finite() {
            return Err(SynthError::Motion("the skeleton has no height".into()));
        }
        let scale = config.actor_height_m / units_height;
        let skeleton = motion.skeleton.scaled(scale);
        let motion_m = Motion {
            skeleton: skeleton.clone(),
            frame_time: motion.frame_time,
            frames: motion
                .frames
                .iter()
                .map(|p| Pose {
                    translations: p.translations.iter().map(|t| *t * scale).collect(),
                    rotations: p.rotations.clone(),
                })
                .collect(),
        };

        // The T-pose stands where the motion starts, facing the camera.
        let start_pose = motion_m.sample(config.start_s);
        let facing = actor::facing(&start_pose);
        let yaw = DQuat::from_rotation_y(config.camera.yaw_deg.to_radians());
        let to_camera = yaw * facing;
        let mut tpose = actor::tpose(&skeleton, &config.marker_set, &sites);
        tpose.rotations[0] = actor::yaw_to(to_camera) * tpose.rotations[0];
        let (lo_motion, _) = actor::vertical_extent(&skeleton, &start_pose);
        tpose.translations[0] = start_pose.translations[0];
        let (lo_t, hi_t) = actor::vertical_extent(&skeleton, &tpose);
        tpose.translations[0].y += lo_motion - lo_t;
        let root = tpose.translations[0] + skeleton.joint(0).offset;
        let centre = DVec3::new(root.x, lo_motion + 0.5 * (hi_t - lo_t), root.z);

        let total_s = config.init_s
            + config
                .duration_s
                .unwrap_or_else(|| motion_left_s(&motion_m, &config));
        let frame_count = (total_s * config.fps).round().max(1.0) as usize;

        let timeline = Timeline {
            motion: motion_m,
            tpose,
            init_s: config.init_s,
            blend_s: config.blend_s,
            start_s: config.start_s,
            time_scale: config.time_scale,
        };

        let elevation = config.camera.elevation_deg.to_radians();
        let view_dir = (to_camera * elevation.cos() + DVec3::Y * elevation.sin()).normalize();
        let fov = config.camera.fov_deg.to_radians();
        let fit = config.actor_height_m / (AUTO_FIT_FILL * 2.0 * (0.5 * fov).tan());
        // Auto-fit: the T-pose fills AUTO_FIT_FILL of the height, moved back by however far
        // the actor comes toward the camera during the take, so nobody walks into the lens.
        let distance = match config.camera.distance_m {
            Some(d) => d,
            None => {
                let root0 = timeline.tpose.translations[0];
                let approach = (0..frame_count)
                    .map(|i| {
                        let p = timeline.pose_at(i as f64 / config.fps);
                        (p.translations[0] - root0).dot(view_dir)
                    })
                    .fold(0.0, f64::max);
                fit + approach
            }
        };
        let camera = Camera::look_at(
            config.width,
            config.height,
            config.camera.fov_deg,
            centre + view_dir * distance,
            centre,
        );

        let segments = body_segments(&skeleton);
        let own_segments = own_segments(&skeleton, &segments, &sites);
        let noise_table = noise_table(config.noise_sigma);
        Ok(Renderer {
            config,
            timeline,
            sites,
            colours,
            camera,
            segments,
            frame_count,
            scale,
            noise_table,
            own_segments,
        })
    }

    /// Number of output frames.
    pub fn frame_count(&self) -> usize {
        self.frame_count
    }

    /// The configuration this renderer was built with.
    pub fn config(&self) -> &SceneConfig {
        &self.config
    }

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The marker set (its order is the order of every per-marker table).
    pub fn marker_set(&self) -> &MarkerSet {
        &self.config.marker_set
    }

    /// The colour of each marker.
    pub fn colours(&self) -> &[Colour] {
        &self.colours
    }

    /// Skeleton units → metres.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The skeleton in metres.
    pub fn skeleton(&self) -> &Skeleton {
        &self.timeline.motion.skeleton
    }

    /// The pose shown at output time `t` (seconds), including the dash.
    pub fn pose_at(&self, t: f64) -> Pose {
        let mut pose = self.timeline.pose_at(t);
        if let Some(d) = &self.config.dash {
            pose.translations[0] += self.camera.axes.x_axis * dash_offset(d, t);
        }
        pose
    }

    /// World positions of the markers at output time `t`.
    pub fn marker_world(&self, t: f64) -> Vec<DVec3> {
        let world = self.skeleton().world_positions(&self.pose_at(t));
        monocap_core::markers::marker_positions(&world, &self.sites)
    }

    /// Renders frame `index` with fresh buffers.
    pub fn render(&self, index: usize) -> RenderedFrame {
        let mut scratch = Scratch::default();
        let mut image = RgbImage::new(self.config.width, self.config.height)
            .expect("dimensions checked in Renderer::new");
        let truth = self.render_into(index, &mut image, &mut scratch);
        RenderedFrame { image, truth }
    }

    /// Renders frame `index` into `image` reusing `scratch`; returns the ground truth.
    pub fn render_into(
        &self,
        index: usize,
        image: &mut RgbImage,
        scratch: &mut Scratch,
    ) -> FrameTruth {
        let t = index as f64 / self.config.fps;
        let n = self.config.blur_subframes.max(1);
        let truth = if n == 1 {
            self.draw(t, index, image.as_bytes_mut(), scratch)
        } else {
            let mut acc = vec![0u16; image.as_bytes().len()];
            let mut sub = vec![0u8; image.as_bytes().len()];
            let shutter = SHUTTER_FRACTION / self.config.fps;
            let mut vis = vec![0.0; self.config.marker_set.markers.len()];
            for k in 0..n {
                let ts = t + shutter * ((f64::from(k) + 0.5) / f64::from(n) - 0.5);
                let tr = self.draw(ts, index, &mut sub, scratch);
                for (v, m) in vis.iter_mut().zip(&tr.markers) {
                    *v += m.visible / f64::from(n);
                }
                for (a, s) in acc.iter_mut().zip(&sub) {
                    *a += u16::from(*s);
                }
            }
            let half = (n / 2) as u16;
            for (p, a) in image.as_bytes_mut().iter_mut().zip(&acc) {
                *p = ((*a + half) / n as u16) as u8;
            }
            // Positions at the frame time itself: the centre of the shutter interval.
            let mut truth = self.truth_at(t, index);
            for (m, v) in truth.markers.iter_mut().zip(vis) {
                m.visible = v;
            }
            truth
        };
        if self.config.noise_sigma > 0.0 {
            self.add_noise(index, image.as_bytes_mut());
        }
        truth
    }

    /// Ground-truth positions at time `t` (visibility left at 0: only drawing decides it).
    fn truth_at(&self, t: f64, index: usize) -> FrameTruth {
        let markers = self
            .marker_world(t)
            .into_iter()
            .map(|w| {
                let c = self.camera.to_camera(w);
                let (x, y) = self.camera.project(c).unwrap_or((f64::NAN, f64::NAN));
                MarkerTruth {
                    x,
                    y,
                    visible: 0.0,
                    position_cam: c,
                }
            })
            .collect();
        FrameTruth {
            frame: index,
            time_s: index as f64 / self.config.fps,
            markers,
        }
    }

    fn draw(&self, t: f64, index: usize, rgb: &mut [u8], scratch: &mut Scratch) -> FrameTruth {
        let pose = self.pose_at(t);
        let world = self.skeleton().world_transforms(&pose);
        let capsules: Vec<Capsule> = self
            .segments
            .iter()
            .map(|&(a, end, b, r)| {
                let pa = world[a].position;
                let pb = match end {
                    Some(e) => world[a].position + world[a].rotation * e,
                    None => world[b].position,
                };
                Capsule::new(
                    &self.camera,
                    self.camera.to_camera(pa),
                    self.camera.to_camera(pb),
                    r,
                )
            })
            .collect();
        raster::draw_body(&self.camera, &capsules, rgb, scratch);
        let mut truth = self.truth_at(t, index);
        truth.frame = index;
        truth.time_s = index as f64 / self.config.fps;
        let spheres: Vec<Sphere> = truth
            .markers
            .iter()
            .zip(&self.colours)
            .zip(&self.own_segments)
            .map(|((m, c), own)| Sphere {
                centre: m.position_cam,
                radius: self.config.marker_radius_m,
                colour: c.to_array(),
                own_segments: *own,
            })
            .collect();
        let skip: Vec<bool> =
            self.config
                .marker_set
                .markers
                .iter()
                .map(|m| {
                    self.config.dropouts.iter().any(|d| {
                        d.marker == m.name && index >= d.first_frame && index <= d.last_frame
                    })
                })
                .collect();
        let vis = raster::draw_markers(&self.camera, &capsules, &spheres, &skip, rgb, scratch);
        for (m, v) in truth.markers.iter_mut().zip(vis) {
            m.visible = v;
        }
        for d in &self.config.distractors {
            if index >= d.first_frame && index <= d.last_frame {
                raster::draw_disc(&self.camera, d.x, d.y, d.radius_px, d.colour, rgb);
            }
        }
        truth
    }

    fn add_noise(&self, index: usize, rgb: &mut [u8]) {
        // xorshift64* seeded per frame: reproducible whatever order frames are rendered in.
        let mut s = self.config.seed ^ (index as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        if s == 0 {
            s = 1;
        }
        let mask = self.noise_table.len() - 1;
        for p in rgb.iter_mut() {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            let r = s.wrapping_mul(0x2545_F491_4F6C_DD1D);
            let n = self.noise_table[(r >> 40) as usize & mask];
            *p = (i16::from(*p) + n).clamp(0, 255) as u8;
        }
    }
}

/// Sideways offset (m) of the dash at output time `t`.
fn dash_offset(d: &Dash, t: f64) -> f64 {
    // Integral of a sin² velocity: 0 → 1 with zero velocity at both ends.
    let ramp = |u: f64| {
        let u = u.clamp(0.0, 1.0);
        u - (2.0 * std::f64::consts::PI * u).sin() / (2.0 * std::f64::consts::PI)
    };
    let w = &d.waypoints;
    let Some(first) = w.first() else {
        return 0.0;
    };
    if t <= first.0 {
        return first.1;
    }
    for pair in w.windows(2) {
        let ((t0, x0), (t1, x1)) = (pair[0], pair[1]);
        if t <= t1 {
            let u = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
            return x0 + (x1 - x0) * ramp(u);
        }
    }
    w[w.len() - 1].1
}

/// 2^16 Gaussian samples (Box–Muller on a fixed grid) so that noise costs a table look-up.
fn noise_table(sigma: f64) -> Vec<i16> {
    let n = 1usize << 16;
    if sigma <= 0.0 {
        return vec![0; n];
    }
    (0..n)
        .map(|i| {
            // Inverse normal CDF by bisection on erf-free Φ via tanh approximation is overkill;
            // Box–Muller with stratified uniforms gives an exact-enough bell curve.
            let u1 = (i as f64 + 0.5) / n as f64;
            let u2 = ((i * 40503) % n) as f64 / n as f64;
            let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
            (z * sigma).round().clamp(-255.0, 255.0) as i16
        })
        .collect()
}

fn check_config(c: &SceneConfig) -> Result<(), SynthError> {
    let bad = |name, message: String| Err(SynthError::Config { name, message });
    // `contains` is false for NaN, so every check below also refuses NaN.
    let positive = |v: f64| v > 0.0 && v.is_finite();
    if !(16..=8192).contains(&c.width) || !(16..=8192).contains(&c.height) {
        return bad(
            "resolution",
            format!("{}x{} is outside 16..=8192", c.width, c.height),
        );
    }
    if !FPS_RANGE.contains(&c.fps) {
        return bad("fps", format!("{} is outside 1..=1000", c.fps));
    }
    if !YAW_RANGE_DEG.contains(&c.camera.yaw_deg) {
        let yaw = c.camera.yaw_deg;
        return bad("yaw", format!("{yaw} degrees is outside -360..=360"));
    }
    if !ELEVATION_RANGE_DEG.contains(&c.camera.elevation_deg) {
        let e = c.camera.elevation_deg;
        return bad("elevation", format!("{e} degrees is outside -89..=89"));
    }
    if !(1.0..170.0).contains(&c.camera.fov_deg) {
        return bad(
            "fov",
            format!("{} degrees is outside [1, 170)", c.camera.fov_deg),
        );
    }
    if let Some(d) = c.camera.distance_m.filter(|d| !(0.1..1e4).contains(d)) {
        return bad("distance", format!("{d} m is outside [0.1, 10000)"));
    }
    if let Some(d) = c.duration_s.filter(|d| !positive(*d)) {
        return bad("duration", format!("{d} s must be positive"));
    }
    if let Some(d) = c.duration_s.filter(|d| *d > MAX_DURATION_S) {
        return bad(
            "duration",
            format!("{d} s is longer than the most a render may be ({MAX_DURATION_S} s)"),
        );
    }
    let px = |v: f64| v.abs() <= MAX_DISTRACTOR_PX; // false for NaN
    if let Some(d) = c
        .distractors
        .iter()
        .find(|d| !px(d.x) || !px(d.y) || !positive(d.radius_px) || !px(d.radius_px))
    {
        return bad(
            "distractor",
            format!(
                "{},{},{} must be finite, within ±{MAX_DISTRACTOR_PX} px, with a positive radius",
                d.x, d.y, d.radius_px
            ),
        );
    }
    if !(0.001..0.5).contains(&c.marker_radius_m) {
        return bad(
            "marker radius",
            format!("{} m is outside [0.001, 0.5)", c.marker_radius_m),
        );
    }
    if !(0.2..5.0).contains(&c.actor_height_m) {
        return bad(
            "height",
            format!("{} m is outside [0.2, 5)", c.actor_height_m),
        );
    }
    if !positive(c.time_scale)
        || !(0.0..1e4).contains(&c.init_s)
        || !(0.0..1e4).contains(&c.blend_s)
    {
        return bad(
            "timing",
            "time scale must be positive, init and blend non-negative".into(),
        );
    }
    if !(0.0..=100.0).contains(&c.noise_sigma) {
        return bad(
            "noise",
            format!("sigma {} is outside 0..=100", c.noise_sigma),
        );
    }
    if !(1..=64).contains(&c.blur_subframes) {
        return bad(
            "blur",
            format!("{} sub-frames is outside 1..=64", c.blur_subframes),
        );
    }
    for d in &c.dropouts {
        if c.marker_set.find(&d.marker).is_none() {
            return bad("dropout", format!("unknown marker {:?}", d.marker));
        }
    }
    Ok(())
}

/// Radius in metres of the body segment that starts at a joint called `name`: a rough adult
/// build, chosen from the CMU joint names (upper arm 5 cm, thigh 7 cm, torso 12 cm, ...).
fn segment_radius(name: &str) -> f64 {
    let n = name.to_ascii_lowercase();
    let has = |s: &str| n.contains(s);
    if has("head") {
        0.10
    } else if has("neck") {
        0.055
    } else if has("finger") || has("thumb") || has("hand") || has("wrist") {
        0.035
    } else if has("forearm") || has("elbow") {
        0.04
    } else if has("collar") || has("clav") || has("arm") || has("shoulder") {
        0.05
    } else if has("toe") {
        0.035
    } else if has("foot") || has("ankle") {
        0.04
    } else if has("hipjoint") {
        0.08
    } else if has("upleg") || has("thigh") || (has("hip") && !has("hips")) {
        0.07
    } else if has("leg") || has("knee") || has("shin") {
        0.055
    } else if has("spine") || has("back") || has("chest") || has("hips") || has("pelvis") {
        0.12
    } else {
        0.06
    }
}

/// Per marker, the body segments it sits on and that therefore never hide it: those that
/// start or end at one of its joints, and those starting at a child of one (a foot marker on
/// the ankle is not hidden by its own toes, a wrist marker not by its own hand).
fn own_segments(
    skeleton: &Skeleton,
    segments: &[(usize, Option<DVec3>, usize, f64)],
    sites: &[Vec<usize>],
) -> Vec<u128> {
    sites
        .iter()
        .map(|site| {
            let mut mask = 0u128;
            for (i, &(a, end, b, _)) in segments.iter().enumerate().take(128) {
                let parent_of_a = skeleton.joint(a).parent;
                let touches = site.contains(&a)
                    || (end.is_none() && site.contains(&b))
                    || parent_of_a.is_some_and(|p| site.contains(&p));
                if touches {
                    mask |= 1u128 << i;
                }
            }
            mask
        })
        .collect()
}

/// Capsule segments of the body: (joint, end-site offset or None, child joint, radius).
fn body_segments(skeleton: &Skeleton) -> Vec<(usize, Option<DVec3>, usize, f64)> {
    /// Segments shorter than this (e.g. CMU's zero-length LHipJoint) draw nothing useful.
    const MIN_SEGMENT_M: f64 = 0.01;
    let mut out = Vec::new();
    for (i, j) in skeleton.joints().iter().enumerate() {
        if let Some(p) = j.parent.filter(|_| j.offset.length() >= MIN_SEGMENT_M) {
            out.push((p, None, i, segment_radius(&skeleton.joint(p).name)));
        }
        if let Some(e) = j.end_site.filter(|e| e.length() >= MIN_SEGMENT_M) {
            out.push((i, Some(e), i, segment_radius(&j.name)));
        }
    }
    out
}
