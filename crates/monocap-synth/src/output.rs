//! Writing a render to disk: frames (PNG and/or Y4M), the ground-truth CSVs and scene.json.
//! Every file is written under a temporary name and renamed into place when complete.

use crate::{Renderer, SynthError};
use monocap_core::MarkerSet;
use monocap_core::angles::{depth_deg, in_plane_deg};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Which frame files to write.
#[derive(Clone, Debug)]
pub struct OutputOptions {
    /// A PNG per frame under `frames/frame_00000.png`.
    pub png: bool,
    /// `video.y4m` (4:4:4, so marker colours are not smeared by chroma subsampling).
    pub y4m: bool,
    /// Encoded videos made through the ffmpeg child-process route (needs ffmpeg on PATH).
    pub encoded: Vec<Encoded>,
}

/// A compressed video the renderer can write beside its frames, named `video.<suffix>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoded {
    /// `video.mp4`: H.264 High profile with B-frames (libx264's defaults), what phones record.
    H264Mp4,
    /// `video_hevc.mp4`: HEVC (libx265), what iPhones record.
    HevcMp4,
    /// `video_mjpeg.avi`: Motion-JPEG AVI, what webcams write.
    MjpegAvi,
    /// `video_dv.avi`: PAL DV in AVI, the thesis's camcorder format (720x576 at 25 fps only).
    DvAvi,
}

impl Encoded {
    /// Parses `mp4`, `hevc`, `mjpeg` or `dv`.
    pub fn parse(s: &str) -> Option<Encoded> {
        Some(match s {
            "mp4" | "h264" => Encoded::H264Mp4,
            "hevc" | "h265" => Encoded::HevcMp4,
            "mjpeg" | "avi" => Encoded::MjpegAvi,
            "dv" => Encoded::DvAvi,
            _ => return None,
        })
    }

    /// The file name inside the render folder.
    pub fn file_name(self) -> &'static str {
        match self {
            Encoded::H264Mp4 => "video.mp4",
            Encoded::HevcMp4 => "video_hevc.mp4",
            Encoded::MjpegAvi => "video_mjpeg.avi",
            Encoded::DvAvi => "video_dv.avi",
        }
    }

    fn format(self) -> monocap_video::FfmpegFormat {
        use monocap_video::FfmpegFormat as F;
        match self {
            // Near-transparent quality: the tests compare decodes against ffmpeg's, and marker
            // edges should survive for tracking accuracy.
            Encoded::H264Mp4 => F::H264Mp4 { crf: 16 },
            Encoded::HevcMp4 => F::HevcMp4 { crf: 18 },
            Encoded::MjpegAvi => F::MjpegAvi { quality: 3 },
            Encoded::DvAvi => F::DvAvi,
        }
    }
}

impl Default for OutputOptions {
    fn default() -> Self {
        OutputOptions {
            png: true,
            y4m: true,
            encoded: Vec::new(),
        }
    }
}

/// What a finished render wrote.
#[derive(Clone, Debug)]
pub struct RenderSummary {
    /// Frames rendered.
    pub frames: usize,
    /// The files written, in the order they were finished.
    pub files: Vec<PathBuf>,
}

/// Serialises a marker set for scene.json: names, joints, colours, limbs by name.
pub fn serialize_marker_set<S: serde::Serializer>(
    set: &MarkerSet,
    s: S,
) -> Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct M<'a> {
        name: &'a str,
        joints: &'a [String],
        colour: Option<String>,
    }
    #[derive(Serialize)]
    struct L<'a> {
        parent: &'a str,
        child: &'a str,
    }
    #[derive(Serialize)]
    struct Set<'a> {
        name: &'a str,
        markers: Vec<M<'a>>,
        limbs: Vec<L<'a>>,
    }
    Set {
        name: &set.name,
        markers: set
            .markers
            .iter()
            .map(|m| M {
                name: &m.name,
                joints: &m.joints,
                colour: m.colour.map(|c| c.name()),
            })
            .collect(),
        limbs: set
            .limbs
            .iter()
            .map(|l| L {
                parent: &set.markers[l.parent].name,
                child: &set.markers[l.child].name,
            })
            .collect(),
    }
    .serialize(s)
}

/// Writes `bytes` to `path` atomically (see [`monocap_core::fsutil::write_atomic`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SynthError> {
    monocap_core::fsutil::write_atomic(path, bytes).map_err(|source| SynthError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Formats a float for CSV with fixed decimals and no negative zero.
fn num(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// Renders every frame of `renderer` into `dir` and writes the ground truth beside them;
/// `progress(done, total)` is called after each frame.
pub fn write_render(
    renderer: &Renderer,
    dir: &Path,
    options: &OutputOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RenderSummary, SynthError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| SynthError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let frames_dir = dir.join("frames");
    if options.png {
        std::fs::create_dir_all(&frames_dir).map_err(io(&frames_dir))?;
    }
    let cfg = renderer.config();
    let fps = fps_rational(cfg.fps);
    let y4m_path = dir.join("video.y4m");
    let mut y4m = if options.y4m {
        Some(
            monocap_video::Y4mWriter::with_chroma(
                &y4m_path,
                cfg.width,
                cfg.height,
                fps,
                monocap_video::Chroma::C444,
            )
            .map_err(|e| SynthError::Read(e.to_string()))?,
        )
    } else {
        None
    };
    let mut encoders = Vec::new();
    for e in &options.encoded {
        let path = dir.join(e.file_name());
        let w = monocap_video::FfmpegWriter::new(&path, cfg.width, cfg.height, fps, e.format())
            .map_err(|err| SynthError::Read(err.to_string()))?;
        encoders.push((w, path));
    }
    let set = renderer.marker_set();
    let mut tracks = String::from("frame,time_s,marker,x,y,visible\n");
    let mut joints = String::from("frame,time_s,joint,x,y,z\n");
    let mut angles = String::from("frame,limb,parent,child,in_plane_deg,depth_deg\n");
    let mut image = monocap_core::RgbImage::new(cfg.width, cfg.height)?;
    let mut scratch = crate::Scratch::default();
    let total = renderer.frame_count();
    let mut files = Vec::new();
    for i in 0..total {
        let truth = renderer.render_into(i, &mut image, &mut scratch);
        let t = num(truth.time_s, 6);
        for (m, mt) in set.markers.iter().zip(&truth.markers) {
            let _ = writeln!(
                tracks,
                "{i},{t},{},{},{},{}",
                m.name,
                num(mt.x, 4),
                num(mt.y, 4),
                num(mt.visible, 3)
            );
            let p = mt.position_cam;
            let _ = writeln!(
                joints,
                "{i},{t},{},{},{},{}",
                m.name,
                num(p.x, 6),
                num(p.y, 6),
                num(p.z, 6)
            );
        }
        for (k, l) in set.limbs.iter().enumerate() {
            let (a, b) = (&truth.markers[l.parent], &truth.markers[l.child]);
            let _ = writeln!(
                angles,
                "{i},{k},{},{},{},{}",
                set.markers[l.parent].name,
                set.markers[l.child].name,
                num(in_plane_deg(b.x - a.x, b.y - a.y), 4),
                num(depth_deg(b.position_cam - a.position_cam), 4)
            );
        }
        if options.png {
            let path = frames_dir.join(format!("frame_{i:05}.png"));
            let mut buf = Vec::new();
            image::codecs::png::PngEncoder::new_with_quality(
                &mut buf,
                image::codecs::png::CompressionType::Fast,
                image::codecs::png::FilterType::Sub,
            )
            .write_image(
                image.as_bytes(),
                cfg.width,
                cfg.height,
                image::ExtendedColorType::Rgb8,
            )
            .map_err(|e| SynthError::Read(format!("{}: {e}", path.display())))?;
            write_atomic(&path, &buf)?;
        }
        if let Some(w) = y4m.as_mut() {
            w.write_frame(&image)
                .map_err(|e| SynthError::Read(e.to_string()))?;
        }
        for (w, _) in encoders.iter_mut() {
            w.write_frame(&image)
                .map_err(|e| SynthError::Read(e.to_string()))?;
        }
        progress(i + 1, total);
    }
    if let Some(w) = y4m {
        w.finish().map_err(|e| SynthError::Read(e.to_string()))?;
        files.push(y4m_path);
    }
    for (w, path) in encoders {
        w.finish().map_err(|e| SynthError::Read(e.to_string()))?;
        files.push(path);
    }
    if options.png {
        files.push(frames_dir);
    }
    for (name, text) in [
        ("gt_tracks.csv", &tracks),
        ("gt_joints.csv", &joints),
        ("gt_angles.csv", &angles),
    ] {
        let p = dir.join(name);
        write_atomic(&p, text.as_bytes())?;
        files.push(p);
    }
    let scene = scene_json(renderer);
    let p = dir.join("scene.json");
    write_atomic(&p, scene.as_bytes())?;
    files.push(p);
    Ok(RenderSummary {
        frames: total,
        files,
    })
}

use image::ImageEncoder as _;

/// The frame rate as an exact fraction (25 → 25/1, 29.97 → 30000/1001).
pub fn fps_rational(fps: f64) -> monocap_video::Rational {
    if (fps - fps.round()).abs() < 1e-9 {
        monocap_video::Rational::new(fps.round() as u32, 1)
    } else {
        monocap_video::Rational::new((fps * 1001.0).round() as u32, 1001)
    }
}

/// scene.json: every parameter of the render, the camera, the scale and the marker colours.
pub fn scene_json(renderer: &Renderer) -> String {
    #[derive(Serialize)]
    struct Scene<'a> {
        generator: String,
        config: &'a crate::SceneConfig,
        camera: &'a crate::Camera,
        units_to_metres: f64,
        frame_count: usize,
        init_frames: usize,
        colours: Vec<String>,
    }
    let cfg = renderer.config();
    let s = Scene {
        generator: format!("monocap-synth {}", env!("CARGO_PKG_VERSION")),
        config: cfg,
        camera: renderer.camera(),
        units_to_metres: renderer.scale(),
        frame_count: renderer.frame_count(),
        init_frames: (cfg.init_s * cfg.fps).round() as usize,
        colours: renderer.colours().iter().map(|c| c.name()).collect(),
    };
    serde_json::to_string_pretty(&s).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}
