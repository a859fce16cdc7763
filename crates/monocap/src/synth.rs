//! `monocap synth`: render a marker video with ground truth.

use crate::{Failure, finite_f64, finite_in, positive_f64, progress};
use clap::Args;
use monocap_core::Motion;
use monocap_core::fsutil::same_file;
use monocap_core::{MarkerSet, RigMap};
use monocap_synth::output::{Encoded, OutputOptions, write_render};
use monocap_synth::{CameraConfig, Distractor, Dropout, Renderer, SceneConfig, SynthError, scenes};
use std::path::{Path, PathBuf};

/// Options of `monocap synth`.
#[derive(Args, Debug)]
pub struct SynthArgs {
    /// The motion to render (BVH). With --scene, the folder of the CMU BVH files instead.
    pub bvh: PathBuf,
    /// Output folder (frames/, video.y4m, gt_tracks.csv, gt_joints.csv, gt_angles.csv, scene.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Render one of the named test scenes (walk, hop, arms, fast, occlusion, crossing, dropout,
    /// distractor, noise_blur); BVH is then the folder holding the CMU files.
    #[arg(long)]
    pub scene: Option<String>,
    /// Marker set: full12, upper7, or a .toml file.
    #[arg(long, default_value = "full12")]
    pub markers: String,
    /// Marker-to-joint map (.toml) for a rig the built-in maps do not know.
    #[arg(long)]
    pub rig: Option<PathBuf>,
    /// Image width in pixels.
    #[arg(long, default_value_t = 720, value_parser = clap::value_parser!(u32).range(16..=8192))]
    pub width: u32,
    /// Image height in pixels.
    #[arg(
        long = "image-height",
        default_value_t = 576,
        value_parser = clap::value_parser!(u32).range(16..=8192)
    )]
    pub image_height: u32,
    /// Output frames per second.
    #[arg(long, default_value_t = 25.0, value_parser = finite_in(monocap_synth::FPS_RANGE))]
    pub fps: f64,
    /// Start of the window in the motion, seconds.
    #[arg(long, default_value_t = 0.0, value_parser = finite_f64)]
    pub start: f64,
    /// Length of the window after the init pose, seconds (default: to the end).
    #[arg(long, value_parser = positive_f64)]
    pub duration: Option<f64>,
    /// Camera yaw offset from straight in front of the actor, degrees.
    #[arg(
        long,
        default_value_t = 0.0,
        allow_hyphen_values = true,
        value_parser = finite_in(monocap_synth::YAW_RANGE_DEG)
    )]
    pub yaw: f64,
    /// Camera elevation, degrees.
    #[arg(
        long,
        default_value_t = 0.0,
        allow_hyphen_values = true,
        value_parser = finite_in(monocap_synth::ELEVATION_RANGE_DEG)
    )]
    pub elevation: f64,
    /// Vertical field of view, degrees.
    #[arg(long, default_value_t = monocap_synth::DEFAULT_FOV_DEG, value_parser = finite_f64)]
    pub fov: f64,
    /// Camera distance in metres (default: auto-fit, the actor fills ~70% of the height).
    #[arg(long, value_parser = finite_f64)]
    pub distance: Option<f64>,
    /// Marker radius in metres.
    #[arg(
        long,
        default_value_t = monocap_synth::DEFAULT_MARKER_RADIUS_M,
        value_parser = finite_f64
    )]
    pub marker_radius: f64,
    /// The actor's height in metres (the skeleton is scaled to it).
    #[arg(long, default_value_t = 1.75, value_parser = finite_f64)]
    pub height: f64,
    /// Sensor noise standard deviation in 8-bit levels.
    #[arg(long, default_value_t = 0.0, value_parser = finite_f64)]
    pub noise: f64,
    /// Motion blur: sub-frames averaged per frame.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub blur: u32,
    /// A distractor light: X,Y,RADIUS in pixels (repeatable).
    #[arg(long, value_name = "X,Y,R")]
    pub distractor: Vec<String>,
    /// Force a dropout: MARKER:FIRST-LAST frames (repeatable).
    #[arg(long, value_name = "MARKER:FIRST-LAST")]
    pub dropout: Vec<String>,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Do not write PNG frames.
    #[arg(long)]
    pub no_png: bool,
    /// Do not write video.y4m.
    #[arg(long)]
    pub no_y4m: bool,
    /// Also encode through ffmpeg: mp4 (H.264), hevc, mjpeg (AVI) or dv (PAL DV AVI);
    /// repeatable or comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "FORMAT")]
    pub video: Vec<String>,
    /// Overwrite files in an existing output folder.
    #[arg(long)]
    pub force: bool,
}

/// Loads a marker set by built-in name or from a TOML file.
pub fn load_marker_set(spec: &str) -> Result<MarkerSet, Failure> {
    if spec.ends_with(".toml") || Path::new(spec).is_file() {
        let bytes = std::fs::read(spec)
            .map_err(|e| Failure::input(format!("{spec}: cannot read marker set: {e}")))?;
        MarkerSet::from_toml_bytes(&bytes, spec).map_err(Failure::input)
    } else {
        MarkerSet::builtin_by_name(spec).map_err(Failure::input)
    }
}

fn parse_distractor(s: &str) -> Result<Distractor, Failure> {
    let v: Vec<f64> = s
        .split(',')
        .map(finite_f64)
        .collect::<Result<_, _>>()
        .map_err(|e| {
            Failure::input(format!(
                "--distractor {s:?}: expected X,Y,RADIUS finite numbers ({e})"
            ))
        })?;
    if v.len() != 3 || v[2] <= 0.0 {
        return Err(Failure::input(format!(
            "--distractor {s:?}: expected X,Y,RADIUS with a positive radius"
        )));
    }
    Ok(Distractor {
        x: v[0],
        y: v[1],
        radius_px: v[2],
        colour: [255, 250, 235],
        first_frame: 0,
        last_frame: usize::MAX,
    })
}

fn parse_dropout(s: &str) -> Result<Dropout, Failure> {
    let bad = || {
        Failure::input(format!(
            "--dropout {s:?}: expected MARKER:FIRST-LAST, e.g. l_hand:40-49"
        ))
    };
    let (marker, range) = s.split_once(':').ok_or_else(bad)?;
    let (a, b) = range.split_once('-').ok_or_else(bad)?;
    let first: usize = a.trim().parse().map_err(|_| bad())?;
    let last: usize = b.trim().parse().map_err(|_| bad())?;
    if last < first {
        return Err(bad());
    }
    Ok(Dropout {
        marker: marker.trim().to_string(),
        first_frame: first,
        last_frame: last,
    })
}

/// The command-line flag behind a renderer setting, for messages.
fn flag_for(setting: &str) -> String {
    match setting {
        "resolution" => "--width/--image-height".into(),
        "marker radius" => "--marker-radius".into(),
        "fps" | "fov" | "distance" | "duration" | "height" | "noise" | "blur" | "dropout"
        | "start" | "yaw" | "elevation" | "distractor" => format!("--{setting}"),
        other => format!("scene setting {other}"),
    }
}

/// A renderer error as a bad-input failure naming the flag or `source` (the motion).
pub fn render_failure(e: SynthError, source: &str) -> Failure {
    match e {
        SynthError::Config { name, message } => {
            Failure::input(format!("{}: {message}", flag_for(name)))
        }
        SynthError::Motion(m) => Failure::input(format!("{source}: {m}")),
        SynthError::Core(c) => Failure::input(format!("{source}: {c}")),
        other => Failure::input(other),
    }
}

/// Refuses a duration that runs past the end of the motion (the render would hold its last
/// pose, and `1e9` would take days), saying how much motion there is.
pub fn check_duration(motion: &Motion, cfg: &SceneConfig, source: &str) -> Result<(), Failure> {
    let Some(d) = cfg.duration_s else {
        return Ok(());
    };
    if !(0.0..=motion.duration()).contains(&cfg.start_s) {
        return Ok(()); // the renderer names the bad start
    }
    let left = monocap_synth::motion_left_s(motion, cfg);
    // Frames are whole, so half a frame past the end still ends on the last pose.
    if d <= left + 0.5 / cfg.fps {
        return Ok(());
    }
    let most = (left * 100.0).floor() / 100.0;
    Err(Failure::input(format!(
        "--duration {d}: {source} has only {most:.2} s of motion after its start at {:.2} s \
         (it is {:.2} s long); give --duration {most:.2} or less, or leave it out to render \
         to the end",
        cfg.start_s,
        motion.duration()
    )))
}

/// Refuses a render whose output would replace one of its own `inputs`: a file of `names` in
/// `out`, or anything under `out/frames` (`--force` overwrites a render, never its input).
fn check_inputs_not_written<'a>(
    out: &Path,
    names: &[&str],
    inputs: impl Iterator<Item = &'a Path>,
) -> Result<(), Failure> {
    let frames = out.join("frames").canonicalize().ok();
    for input in inputs.filter(|p| p.is_file()) {
        let under_frames = frames
            .as_ref()
            .zip(input.canonicalize().ok())
            .is_some_and(|(f, i)| i.starts_with(f));
        let replaced = names.iter().any(|n| same_file(input, &out.join(n)));
        if replaced || under_frames {
            return Err(Failure::input(format!(
                "{} is an input of this render and --out {} would overwrite it; monocap never \
                 modifies its input, render to another folder",
                input.display(),
                out.display()
            )));
        }
    }
    Ok(())
}

/// Refuses to write into a folder that already holds a render unless `force`.
pub fn check_out_dir(out: &Path, marker_file: &str, force: bool) -> Result<(), Failure> {
    if out.join(marker_file).exists() && !force {
        return Err(Failure::input(format!(
            "{} already holds {marker_file}; pass --force to overwrite it",
            out.display()
        )));
    }
    Ok(())
}

/// Runs `monocap synth`.
pub fn run(a: SynthArgs, quiet: bool) -> Result<(), Failure> {
    check_out_dir(&a.out, "scene.json", a.force)?;
    let (motion, mut cfg) = match &a.scene {
        Some(name) => {
            let s = scenes::scene(name, &a.markers, &a.bvh).map_err(Failure::input)?;
            (s.motion, s.config)
        }
        None => {
            let motion = monocap_bvh::read(&a.bvh).map_err(Failure::input)?;
            let rig = match &a.rig {
                Some(p) => {
                    let bytes = std::fs::read(p).map_err(|e| {
                        Failure::input(format!("{}: cannot read rig map: {e}", p.display()))
                    })?;
                    Some(
                        RigMap::from_toml_bytes(&bytes, &p.display().to_string())
                            .map_err(Failure::input)?,
                    )
                }
                None => None,
            };
            let cfg = SceneConfig {
                width: a.width,
                height: a.image_height,
                fps: a.fps,
                start_s: a.start,
                duration_s: a.duration,
                marker_set: load_marker_set(&a.markers)?,
                rig,
                marker_radius_m: a.marker_radius,
                camera: CameraConfig {
                    yaw_deg: a.yaw,
                    elevation_deg: a.elevation,
                    fov_deg: a.fov,
                    distance_m: a.distance,
                },
                actor_height_m: a.height,
                noise_sigma: a.noise,
                blur_subframes: a.blur,
                distractors: a
                    .distractor
                    .iter()
                    .map(|s| parse_distractor(s))
                    .collect::<Result<_, _>>()?,
                dropouts: a
                    .dropout
                    .iter()
                    .map(|s| parse_dropout(s))
                    .collect::<Result<_, _>>()?,
                seed: a.seed,
                ..SceneConfig::default()
            };
            (motion, cfg)
        }
    };
    if let Some(d) = a.duration.filter(|_| a.scene.is_some()) {
        cfg.duration_s = Some(d);
    }
    let source = match &a.scene {
        Some(name) => format!("the {name} scene (from {})", a.bvh.display()),
        None => a.bvh.display().to_string(),
    };
    check_duration(&motion, &cfg, &source)?;
    let renderer = Renderer::new(&motion, cfg).map_err(|e| render_failure(e, &source))?;
    let bar = progress::frames_bar("render", renderer.frame_count() as u64, quiet);
    let encoded = a
        .video
        .iter()
        .map(|v| {
            Encoded::parse(v).ok_or_else(|| {
                Failure::input(format!("--video {v:?}: expected mp4, hevc, mjpeg or dv"))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut written: Vec<&str> = vec![
        "video.y4m",
        "gt_tracks.csv",
        "gt_joints.csv",
        "gt_angles.csv",
        "scene.json",
    ];
    written.extend(encoded.iter().map(|e| e.file_name()));
    let markers_file = Path::new(&a.markers);
    let inputs = [Some(a.bvh.as_path()), a.rig.as_deref(), Some(markers_file)];
    check_inputs_not_written(&a.out, &written, inputs.into_iter().flatten())?;
    let opts = OutputOptions {
        png: !a.no_png,
        y4m: !a.no_y4m,
        encoded,
    };
    let summary = write_render(&renderer, &a.out, &opts, &mut |done, _| {
        bar.set_position(done as u64)
    })
    .map_err(|e| match e {
        SynthError::Io { .. } => Failure::io(e),
        e => Failure::input(e),
    })?;
    bar.finish_and_clear();
    if !quiet {
        println!(
            "rendered {} frames ({}x{} @ {} fps, {} markers) into {}",
            summary.frames,
            renderer.config().width,
            renderer.config().height,
            renderer.config().fps,
            renderer.marker_set().markers.len(),
            a.out.display()
        );
        for f in &summary.files {
            println!("  {}", f.display());
        }
    }
    Ok(())
}
