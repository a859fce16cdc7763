//! `monocap-bench`: the speed and tracking-quality benchmark of `monocap capture` that the
//! capture issue asks for, in one run on the same files:
//!
//! 1. renders the scene suite with monocap-synth (Y4M 4:4:4 + ground truth) and encodes each
//!    render as a 720x576 25 fps H.264 High MP4 (libx264, B-frames) with the ffmpeg CLI;
//! 2. times the release `monocap capture` end-to-end on a longer walk clip, MP4 and Y4M, on one
//!    core (`taskset -c 0`) and on two (`taskset -c 0,1`), best of N runs, with report.json's
//!    time per stage;
//! 3. times the OpenCV baseline (`benches/opencv_pipeline.py`) on the same MP4;
//! 4. scores both against the renderer's ground truth over the suite (identity errors, lost,
//!    missed, RMSE) with `monocap_pipeline::evaluate`;
//! 5. measures peak RSS (`/usr/bin/time -v`) of a long 1080p capture and of
//!    `monocap inspect --decode-all` on it.
//!
//! Every figure is printed with the command that produced it, and a Markdown summary is
//! written to `--markdown`. Run from anywhere:
//! `cargo build --release -p monocap -p monocap-bench && target/release/monocap-bench`.

use anyhow::{Context, Result, bail};
use clap::Parser;
use monocap_pipeline::evaluate::{self, AngleScore, JointScore, TrackScore};
use monocap_synth::output::{OutputOptions, fps_rational, write_render};
use monocap_synth::{Renderer, SceneConfig, scenes};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// The scene suite of monocap-synth, in the order the tables print it.
const SCENES: [&str; 9] = [
    "walk",
    "hop",
    "arms",
    "fast",
    "occlusion",
    "crossing",
    "dropout",
    "distractor",
    "noise_blur",
];

/// libx264 quality of the benchmark MP4s: 18 is visually transparent, what a user keeps from a
/// camcorder; the profile is forced to High and B-frames on so the decoder does the real work.
/// ffmpeg's scaler sites the chroma midway between the pixels it covers, and the stream says
/// so (unsaid, H.264 means left).
const X264_ARGS: [&str; 14] = [
    "-chroma_sample_location",
    "center",
    "-c:v",
    "libx264",
    "-profile:v",
    "high",
    "-bf",
    "3",
    "-crf",
    "18",
    "-preset",
    "medium",
    "-pix_fmt",
    "yuv420p",
];

/// The long 1080p clip is encoded faster (veryfast keeps High profile, CABAC and 3 B-frames);
/// crf 20 gives a camcorder-like bit rate at 1080p.
const X264_LONG_ARGS: [&str; 8] = [
    "-profile:v",
    "high",
    "-bf",
    "3",
    "-preset",
    "veryfast",
    "-g",
    "250",
];

/// Command-line options.
#[derive(Parser, Debug)]
#[command(about = "Speed/quality benchmark of monocap capture against an OpenCV baseline")]
struct Args {
    /// Working folder for renders, videos and takes (relative to the workspace root).
    #[arg(long, default_value = "target/capture-bench")]
    work: PathBuf,
    /// The monocap binary to time (relative to the workspace root).
    #[arg(long, default_value = "target/release/monocap")]
    monocap: PathBuf,
    /// Runs per timing; the best is reported (the machine is shared, timings are noisy).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Seconds of walking (after the 1.5 s init) in the timing clip.
    #[arg(long, default_value_t = 12.0)]
    timing_seconds: f64,
    /// Scenes to score (comma-separated); default the whole suite.
    #[arg(long, value_delimiter = ',')]
    scenes: Vec<String>,
    /// Frames (at least) of the long 1080p clip for the peak-RSS run; 15000 = 10 min at 25 fps.
    #[arg(long, default_value_t = 15000)]
    long_frames: usize,
    /// Seconds of walking rendered at 1080p; the clip is played forward and back and looped.
    #[arg(long, default_value_t = 8.5)]
    long_source_seconds: f64,
    /// Skip the long 1080p memory runs.
    #[arg(long)]
    skip_long: bool,
    /// Skip the timing runs (quality only).
    #[arg(long)]
    skip_timing: bool,
    /// Skip re-rendering when the files are already in the work folder.
    #[arg(long)]
    reuse: bool,
    /// Write the Markdown summary here too.
    #[arg(long)]
    markdown: Option<PathBuf>,
}

/// The workspace root (commands run from here, so the printed commands can be pasted).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A command line as text, for printing beside the figure it produced.
fn shell(cmd: &[String]) -> String {
    cmd.iter()
        .map(|a| {
            if a.contains(' ') || a.contains('|') {
                format!("'{a}'")
            } else {
                a.clone()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// What one run of a child process gave.
struct Run {
    wall_s: f64,
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Runs `cmd` from the workspace root and times it (wall clock, process start included).
fn run(cmd: &[String]) -> Result<Run> {
    let t = Instant::now();
    let out = Command::new(&cmd[0])
        .args(&cmd[1..])
        .current_dir(root())
        .stdin(Stdio::null())
        .output()
        .with_context(|| format!("run {}", shell(cmd)))?;
    Ok(Run {
        wall_s: t.elapsed().as_secs_f64(),
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    })
}

/// Runs a command that must succeed.
fn run_ok(cmd: &[String]) -> Result<Run> {
    let r = run(cmd)?;
    if r.code != Some(0) {
        bail!("{} failed ({:?}): {}", shell(cmd), r.code, r.stderr.trim());
    }
    Ok(r)
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

/// The ffmpeg command line that converts `input` to `output` with `args` (quiet, overwriting).
fn ffmpeg_convert(input: &Path, args: &[&str], output: &Path) -> Vec<String> {
    let mut cmd = s(&[
        "ffmpeg",
        "-hide_banner",
        "-nostdin",
        "-v",
        "error",
        "-y",
        "-i",
    ]);
    cmd.push(p(input));
    cmd.extend(s(args));
    cmd.push(p(output));
    cmd
}

fn p(path: &Path) -> String {
    path.display().to_string()
}

/// One shell line's output, for the machine description.
fn sh(line: &str) -> String {
    run(&s(&["sh", "-c", line]))
        .map(|r| r.stdout.trim_end().to_string())
        .unwrap_or_else(|e| format!("({e})"))
}

/// A rendered scene on disk.
struct Clip {
    name: String,
    dir: PathBuf,
    frames: usize,
    /// The init pose and the blend out of it, left out of the solve's scores (as the solver's
    /// accuracy examples do).
    skip_frames: usize,
    markers: monocap_core::MarkerSet,
}

impl Clip {
    fn y4m(&self) -> PathBuf {
        self.dir.join("video.y4m")
    }
    fn mp4(&self) -> PathBuf {
        self.dir.join("video.mp4")
    }
    /// The same picture as 4:2:0 Y4M, the layout ffmpeg and x264 pipelines hand over.
    fn y4m420(&self) -> PathBuf {
        self.dir.join("video420.y4m")
    }
    fn truth(&self) -> PathBuf {
        self.dir.join("gt_tracks.csv")
    }
}

/// Renders `config` of `scene` into `dir` (Y4M + truth) and encodes the MP4.
fn render_clip(
    name: &str,
    scene: &scenes::Scene,
    config: SceneConfig,
    dir: &Path,
    reuse: bool,
    log: &mut String,
) -> Result<Clip> {
    let abs = root().join(dir);
    let renderer = Renderer::new(&scene.motion, config)?;
    let frames = renderer.frame_count();
    let c = renderer.config();
    let clip = Clip {
        name: name.to_string(),
        dir: dir.to_path_buf(),
        frames,
        skip_frames: ((c.init_s + c.blend_s) * c.fps).round() as usize,
        markers: c.marker_set.clone(),
    };
    if reuse && abs.join("video.mp4").exists() && abs.join("gt_tracks.csv").exists() {
        return Ok(clip);
    }
    let t = Instant::now();
    write_render(
        &renderer,
        &abs,
        &OutputOptions {
            png: false,
            y4m: true,
            // The MP4 is encoded below with the bench's own, printed, libx264 arguments.
            ..OutputOptions::default()
        },
        &mut |_, _| {},
    )?;
    let render_s = t.elapsed().as_secs_f64();
    let cmd = ffmpeg_convert(&clip.y4m(), &X264_ARGS, &clip.mp4());
    let enc = run_ok(&cmd)?;
    let line = format!(
        "render {name}: {frames} frames {}x{} in {render_s:.1} s ({:.0} frames/s, monocap_synth::output::write_render); encode {:.1} s: {}",
        renderer.config().width,
        renderer.config().height,
        frames as f64 / render_s,
        enc.wall_s,
        shell(&cmd)
    );
    println!("{line}");
    let _ = writeln!(log, "{line}");
    Ok(clip)
}

/// The parts of report.json the bench reads.
struct CaptureReport {
    frames: usize,
    total_s: f64,
    stages: Vec<(String, f64)>,
}

fn read_report(take: &Path) -> Result<CaptureReport> {
    let path = root().join(take).join("report.json");
    let text = std::fs::read_to_string(&path).with_context(|| p(&path))?;
    let v: serde_json::Value = serde_json::from_str(&text).with_context(|| p(&path))?;
    let stages = v["stage_times"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|st| {
                    (
                        st["stage"].as_str().unwrap_or("?").to_string(),
                        st["seconds"].as_f64().unwrap_or(f64::NAN),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    Ok(CaptureReport {
        frames: v["frames"].as_u64().unwrap_or(0) as usize,
        total_s: v["total_s"].as_f64().unwrap_or(f64::NAN),
        stages,
    })
}

/// `taskset -c CORES monocap capture VIDEO --out TAKE --force --quiet`.
fn capture_cmd(a: &Args, cores: &str, video: &Path, take: &Path) -> Vec<String> {
    let mut c = s(&["taskset", "-c", cores]);
    c.push(p(&a.monocap));
    c.push("capture".into());
    c.push(p(video));
    c.extend(s(&["--out"]));
    c.push(p(take));
    c.extend(s(&["--force", "--quiet"]));
    c
}

/// A capture ran to a written take: exit 0, or 3 (written, but the tracker asks for help).
fn capture_ok(r: &Run) -> bool {
    matches!(r.code, Some(0) | Some(3))
}

fn opencv_cmd(cores: &str, threads: usize, clip: &Clip, out: &Path) -> Vec<String> {
    let mut c = s(&[
        "taskset",
        "-c",
        cores,
        "python3",
        "benches/opencv_pipeline.py",
    ]);
    c.push(p(&clip.mp4()));
    c.push("--truth".into());
    c.push(p(&clip.truth()));
    c.push("--out".into());
    c.push(p(out));
    c.push("--threads".into());
    c.push(threads.to_string());
    c
}

/// Best of `n` runs of `cmd`; `check` says whether a run counts.
fn best_of(n: usize, cmd: &[String], check: impl Fn(&Run) -> bool) -> Result<(Run, Vec<f64>)> {
    let mut best: Option<Run> = None;
    let mut all = Vec::new();
    for _ in 0..n.max(1) {
        let r = run(cmd)?;
        if !check(&r) {
            bail!("{} failed ({:?}): {}", shell(cmd), r.code, r.stderr.trim());
        }
        all.push(r.wall_s);
        if best.as_ref().is_none_or(|b| r.wall_s < b.wall_s) {
            best = Some(r);
        }
    }
    Ok((best.expect("at least one run"), all))
}

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.2}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Scores a tracks CSV (monocap's or the baseline's) against a clip's truth.
fn score(tracks_csv: &Path, clip: &Clip) -> Result<TrackScore> {
    let tracks = monocap_track::io::read_tracks_csv(&root().join(tracks_csv))?;
    let truth = evaluate::read_truth_tracks(&root().join(clip.truth()), &tracks.markers)?;
    Ok(evaluate::score_tracks(&tracks, &truth))
}

/// A take's solve against a clip's truth: its angles.csv and joints.csv against the render's
/// gt_angles.csv and gt_joints.csv, after the init pose and blend.
fn solve_score(take: &Path, clip: &Clip) -> Result<(AngleScore, JointScore)> {
    let (take, truth) = (root().join(take), root().join(&clip.dir));
    let angles = evaluate::score_angles(
        &evaluate::read_angles(&take.join("angles.csv"))?,
        &evaluate::read_angles(&truth.join("gt_angles.csv"))?,
        clip.skip_frames,
    );
    let joints = evaluate::score_joints(
        &evaluate::read_joints(&take.join("joints.csv"))?,
        &evaluate::read_joints(&truth.join("gt_joints.csv"))?,
        &clip.markers,
        clip.skip_frames,
    );
    Ok((angles, joints))
}

fn solve_cell(r: &Result<(AngleScore, JointScore)>) -> String {
    match r {
        Ok((a, j)) => format!(
            "{:.2} / {:.2} / {} / {:.2} / {:.2} / {:.1}",
            a.in_plane_mae_deg,
            a.depth_mae_deg,
            // No limb-frame 15° out of the image plane (the crossing hands): nothing to score.
            if a.sign_compared > 0 {
                format!("{:.1} %", 100.0 * a.sign_correct)
            } else {
                "–".into()
            },
            j.direction_median_deg,
            j.direction_p90_deg,
            j.mpjpe_mm
        ),
        Err(e) => format!("failed: {}", e.to_string().lines().next().unwrap_or("")),
    }
}

fn score_cell(r: &Result<TrackScore>) -> String {
    match r {
        Ok(s) => format!(
            "{} / {} / {} / {:.2}",
            s.identity_errors, s.lost, s.missed_visible, s.rmse_px
        ),
        Err(e) => format!("failed: {}", e.to_string().lines().next().unwrap_or("")),
    }
}

/// Peak RSS (MiB) and elapsed seconds from `/usr/bin/time -v` output.
fn time_v(stderr: &str) -> (Option<f64>, Option<String>) {
    let mut rss = None;
    let mut wall = None;
    for line in stderr.lines() {
        let l = line.trim();
        if let Some(v) = l.strip_prefix("Maximum resident set size (kbytes):") {
            rss = v.trim().parse::<f64>().ok().map(|k| k / 1024.0);
        }
        if let Some(v) = l.strip_prefix("Elapsed (wall clock) time (h:mm:ss or m:ss):") {
            wall = Some(v.trim().to_string());
        }
    }
    (rss, wall)
}

fn main() -> Result<()> {
    let a = Args::parse();
    let mut md = String::new();
    let started = Instant::now();
    let work = a.work.clone();
    std::fs::create_dir_all(root().join(&work))?;
    if !root().join(&a.monocap).exists() {
        bail!(
            "{} not found: build it first with `cargo build --release -p monocap`",
            p(&a.monocap)
        );
    }

    // Machine.
    let _ = writeln!(md, "## Machine\n\n```");
    for line in [
        "nproc",
        "lscpu | grep -v ^Flags | head -n 15",
        "grep MemTotal /proc/meminfo",
        "ffmpeg -version | head -n 1",
        "python3 -c 'import cv2; print(\"opencv\", cv2.__version__)'",
        "date -u",
    ] {
        let out = sh(line);
        println!("$ {line}\n{out}");
        let _ = writeln!(md, "$ {line}\n{out}");
    }
    let _ = writeln!(md, "```\n");
    let opencv = run(&s(&["python3", "-c", "import cv2"]))
        .map(|r| r.code == Some(0))
        .unwrap_or(false);
    if !opencv {
        let note = "NOTE: `python3 -c \"import cv2\"` fails: the OpenCV baseline is skipped (pip install opencv-python-headless).";
        println!("{note}");
        let _ = writeln!(md, "{note}\n");
    }

    let bvh_dir = root().join("../shared/data/bvh");
    if !bvh_dir.is_dir() {
        bail!(
            "{} is absent: the scene suite needs the CMU BVH files",
            p(&bvh_dir)
        );
    }

    // 1. Renders.
    let mut log = String::new();
    let walk = scenes::scene("walk", "full12", &bvh_dir)?;
    let timing = {
        let mut cfg = walk.config.clone();
        cfg.duration_s = Some(a.timing_seconds);
        render_clip(
            "timing-walk",
            &walk,
            cfg,
            &work.join("timing"),
            a.reuse,
            &mut log,
        )?
    };
    let names: Vec<String> = if a.scenes.is_empty() {
        SCENES.iter().map(|s| s.to_string()).collect()
    } else {
        a.scenes.clone()
    };
    let mut clips = Vec::new();
    for name in &names {
        let sc = scenes::scene(name, "full12", &bvh_dir)?;
        let cfg = sc.config.clone();
        clips.push(render_clip(
            name,
            &sc,
            cfg,
            &work.join("scenes").join(name),
            a.reuse,
            &mut log,
        )?);
    }
    let _ = writeln!(md, "## Renders\n\n```\n{log}```\n");

    // 2-3. Timings.
    if !a.skip_timing {
        let _ = writeln!(
            md,
            "## Speed: `{}` ({} frames, 720x576, 25 fps), best of {} runs\n",
            timing.name, timing.frames, a.repeats
        );
        let _ = writeln!(
            md,
            "| program | input | cores | best wall s | frames/s (wall) | all runs s | command |\n| --- | --- | --- | --- | --- | --- | --- |"
        );
        let mut stage_md = String::new();
        let mut mc_mp4_best: Option<f64> = None;
        let mut mc_mp4_tracking: Option<f64> = None;
        if !(a.reuse && root().join(timing.y4m420()).exists()) {
            let cmd = ffmpeg_convert(&timing.y4m(), &["-pix_fmt", "yuv420p"], &timing.y4m420());
            run_ok(&cmd)?;
            let line = format!("4:2:0 Y4M for timing: {}", shell(&cmd));
            println!("{line}");
            let _ = writeln!(log, "{line}");
        }
        for (label, video) in [
            ("MP4 H.264", timing.mp4()),
            ("Y4M 4:4:4", timing.y4m()),
            ("Y4M 4:2:0", timing.y4m420()),
        ] {
            for cores in ["0", "0,1"] {
                let slug: String = label
                    .to_lowercase()
                    .chars()
                    .filter(char::is_ascii_alphanumeric)
                    .collect();
                let take = work
                    .join("takes")
                    .join(format!("timing-{slug}-{}", cores.replace(',', "")));
                let cmd = capture_cmd(&a, cores, &video, &take);
                let (best, all) = best_of(a.repeats, &cmd, capture_ok)?;
                // The take of the last run is on disk; its report.json gives the stages.
                let rep = read_report(&take)?;
                let fps = timing.frames as f64 / best.wall_s;
                if label.starts_with("MP4") && cores == "0" {
                    mc_mp4_best = Some(best.wall_s);
                }
                let ncores = cores.split(',').count();
                println!(
                    "monocap capture {label}, {ncores} core(s): best {:.2} s = {fps:.1} frames/s (runs {}; exit {:?})\n  $ {}",
                    best.wall_s,
                    list(&all),
                    best.code,
                    shell(&cmd)
                );
                let _ = writeln!(
                    md,
                    "| monocap capture | {label} | {ncores} | {:.2} | {fps:.1} | {} | `{}` |",
                    best.wall_s,
                    list(&all),
                    shell(&cmd)
                );
                // The part of the run the OpenCV baseline also does: decode, label, track,
                // fill, write tracks.csv (everything before the solver).
                let tracking_s: f64 = rep
                    .stages
                    .iter()
                    .filter(|(st, _)| !matches!(st.as_str(), "solve" | "keys" | "export"))
                    .map(|(_, sec)| sec)
                    .sum();
                if label.starts_with("MP4") && cores == "0" {
                    mc_mp4_tracking = Some(tracking_s);
                }
                let _ = writeln!(
                    stage_md,
                    "| {label} | {ncores} | {} | {:.2} | {:.0} | {} |",
                    rep.frames,
                    rep.total_s,
                    rep.frames as f64 / tracking_s.max(1e-9),
                    rep.stages
                        .iter()
                        .map(|(st, sec)| format!(
                            "{st} {:.2} s ({:.2} ms/f)",
                            sec,
                            1000.0 * sec / rep.frames.max(1) as f64
                        ))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
        if opencv {
            for (cores, threads) in [("0", 1usize), ("0,1", 2usize)] {
                let out = work.join("opencv").join(format!("timing-{threads}.csv"));
                std::fs::create_dir_all(root().join(work.join("opencv")))?;
                let cmd = opencv_cmd(cores, threads, &timing, &out);
                let (best, all) = best_of(a.repeats, &cmd, |r| r.code == Some(0))?;
                let inner: serde_json::Value =
                    serde_json::from_str(best.stdout.trim()).unwrap_or_default();
                let inner_fps = inner["frames_per_second"].as_f64().unwrap_or(f64::NAN);
                let fps = timing.frames as f64 / best.wall_s;
                println!(
                    "OpenCV baseline MP4, {threads} core(s): best {:.2} s = {fps:.1} frames/s wall ({inner_fps:.1} frames/s without Python start-up; runs {})\n  $ {}",
                    best.wall_s,
                    list(&all),
                    shell(&cmd)
                );
                let _ = writeln!(
                    md,
                    "| OpenCV baseline (Python) | MP4 H.264 | {threads} | {:.2} | {fps:.1} ({inner_fps:.1} without start-up) | {} | `{}` |",
                    best.wall_s,
                    list(&all),
                    shell(&cmd)
                );
                if threads == 1
                    && let Some(m) = mc_mp4_best
                {
                    let line = format!(
                        "monocap vs OpenCV, MP4, one core, end-to-end: {:.2}x (OpenCV wall / monocap wall)",
                        best.wall_s / m
                    );
                    println!("{line}");
                    let _ = writeln!(stage_md, "\n{line}");
                }
                if threads == 1
                    && let (Some(m), Some(secs)) = (mc_mp4_tracking, inner["seconds"].as_f64())
                {
                    let line = format!(
                        "tracking part only (monocap open..write stages {m:.2} s vs the baseline's own loop {secs:.2} s, both without process start-up): {:.1}x",
                        secs / m
                    );
                    println!("{line}");
                    let _ = writeln!(stage_md, "\n{line}");
                }
            }
        }
        let _ = writeln!(
            md,
            "\nTime per stage (report.json `stage_times` of the last run of each row; `track` includes decoding, which runs on its own thread ahead of the tracker):\n\n| input | cores | frames | report total_s | frames/s of the tracking part (open..write) | stages |\n| --- | --- | --- | --- | --- | --- |\n{stage_md}"
        );
    }

    // 4. Quality over the suite.
    let _ = writeln!(
        md,
        "## Tracking quality over the scene suite (full12, against the renderer's ground truth)\n\nCells: identity errors / lost / visible-but-not-measured (marker-frames) / RMSE px, from `monocap_pipeline::evaluate::score_tracks`.\n\n| scene | frames | monocap MP4 | monocap Y4M | OpenCV MP4 |\n| --- | --- | --- | --- | --- |"
    );
    println!(
        "\nscene | frames | monocap MP4 | monocap Y4M | OpenCV MP4   (id errors / lost / missed visible / RMSE px)"
    );
    let mut totals = [[0usize; 3]; 3];
    let mut example_cmds = Vec::new();
    let mut solve_rows = Vec::new();
    for clip in &clips {
        let mut cells = Vec::new();
        let mut solved = Vec::new();
        for (i, video) in [clip.mp4(), clip.y4m()].into_iter().enumerate() {
            let take = work.join("takes").join(format!(
                "{}-{}",
                clip.name,
                if i == 0 { "mp4" } else { "y4m" }
            ));
            let cmd = capture_cmd(&a, "0,1", &video, &take);
            let r = run(&cmd)?;
            let sc = if capture_ok(&r) {
                solved.push(solve_cell(&solve_score(&take, clip)));
                score(&take.join("tracks.csv"), clip)
            } else {
                solved.push("capture failed".into());
                Err(anyhow::anyhow!(
                    "exit {:?}: {}",
                    r.code,
                    r.stderr.lines().next().unwrap_or("")
                ))
            };
            if clip.name == "walk" {
                example_cmds.push(shell(&cmd));
            }
            cells.push(sc);
        }
        if opencv {
            let out = work.join("opencv").join(format!("{}.csv", clip.name));
            std::fs::create_dir_all(root().join(work.join("opencv")))?;
            let cmd = opencv_cmd("0,1", 1, clip, &out);
            let r = run(&cmd)?;
            if clip.name == "walk" {
                example_cmds.push(shell(&cmd));
            }
            cells.push(if r.code == Some(0) {
                score(&out, clip)
            } else {
                Err(anyhow::anyhow!("exit {:?}: {}", r.code, r.stderr.trim()))
            });
        }
        for (k, c) in cells.iter().enumerate() {
            if let Ok(s) = c {
                totals[k][0] += s.identity_errors;
                totals[k][1] += s.lost;
                totals[k][2] += s.missed_visible;
            }
        }
        solve_rows.push(format!(
            "| {} | {} | {} | {} |",
            clip.name,
            clip.frames - clip.skip_frames.min(clip.frames),
            solved[0],
            solved[1]
        ));
        let row: Vec<String> = cells.iter().map(score_cell).collect();
        let opencv_cell = row.get(2).cloned().unwrap_or_else(|| "skipped".into());
        println!(
            "{} | {} | {} | {} | {}",
            clip.name, clip.frames, row[0], row[1], opencv_cell
        );
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            clip.name, clip.frames, row[0], row[1], opencv_cell
        );
    }
    let tot = |t: [usize; 3]| format!("{} / {} / {}", t[0], t[1], t[2]);
    println!(
        "total | | {} | {} | {}",
        tot(totals[0]),
        tot(totals[1]),
        if opencv {
            tot(totals[2])
        } else {
            "skipped".into()
        }
    );
    let _ = writeln!(
        md,
        "| **total** | {} | {} | {} | {} |\n\nCommands (walk shown; the others differ only in the scene folder):\n",
        clips.iter().map(|c| c.frames).sum::<usize>(),
        tot(totals[0]),
        tot(totals[1]),
        if opencv {
            tot(totals[2])
        } else {
            "skipped".into()
        }
    );
    for c in &example_cmds {
        println!("  $ {c}");
        let _ = writeln!(md, "    {c}");
    }
    let _ = writeln!(md);
    let head = "## Solve accuracy over the scene suite (the same takes, against the renderer's ground truth)\n\nCells: in-plane MAE ° / depth MAE ° / depth sign right (true |depth| > 15°) / 3-D direction error median ° / p90 ° / root-aligned MPJPE mm, from `monocap_pipeline::evaluate::score_angles` and `score_joints` on the take's angles.csv and joints.csv, after the init pose and blend; #5's targets are ≤ 1.5 / ≤ 6 / ≥ 90 % / ≤ 8 / ≤ 20 / ≤ 40.\n\n| scene | frames scored | monocap MP4 | monocap Y4M |\n| --- | --- | --- | --- |";
    println!(
        "\n{}",
        head.lines()
            .next()
            .unwrap_or_default()
            .trim_start_matches("## ")
    );
    let _ = writeln!(md, "{head}");
    for r in &solve_rows {
        println!("{r}");
        let _ = writeln!(md, "{r}");
    }
    let _ = writeln!(md);

    // 5. Memory on a long 1080p clip.
    if !a.skip_long {
        long_memory(&a, &walk, &mut md)?;
    }

    let _ = writeln!(
        md,
        "Bench wall time: {:.0} s.",
        started.elapsed().as_secs_f64()
    );
    let summary = root().join(&work).join("capture-bench.md");
    std::fs::write(&summary, &md)?;
    println!("\nMarkdown summary: {}", p(&summary));
    if let Some(m) = &a.markdown {
        std::fs::write(m, &md)?;
        println!("also written to {}", p(m));
    }
    Ok(())
}

/// Renders the walk at 1920x1080, encodes it forward then backward (so the loop seams are
/// continuous: the clip starts and ends on the init T-pose), loops that with ffmpeg
/// `-stream_loop … -c copy` to at least `long_frames` frames, and measures peak RSS of
/// `monocap capture` and `monocap inspect --decode-all` on it.
fn long_memory(a: &Args, walk: &scenes::Scene, md: &mut String) -> Result<()> {
    let dir = a.work.join("long");
    std::fs::create_dir_all(root().join(&dir))?;
    let mut cfg = walk.config.clone();
    cfg.width = 1920;
    cfg.height = 1080;
    cfg.duration_s = Some(a.long_source_seconds);
    let renderer = Renderer::new(&walk.motion, cfg)?;
    let n = renderer.frame_count();
    let cycle_len = 2 * n - 2;
    let cycle = dir.join("cycle.mp4");
    let t = Instant::now();
    if !(a.reuse && root().join(&cycle).exists()) {
        let mut w = monocap_video::FfmpegWriter::with_args(
            root().join(&cycle),
            1920,
            1080,
            fps_rational(renderer.config().fps),
            monocap_video::FfmpegFormat::H264Mp4 { crf: 20 },
            &X264_LONG_ARGS,
            &monocap_video::FfmpegLocation::Auto,
        )?;
        let mut image = monocap_core::RgbImage::new(1920, 1080)?;
        let mut scratch = monocap_synth::Scratch::default();
        for i in (0..n).chain((1..n - 1).rev()) {
            renderer.render_into(i, &mut image, &mut scratch);
            w.write_frame(&image)?;
        }
        w.finish()?;
    }
    let loops = a.long_frames.div_ceil(cycle_len).max(1);
    let long = dir.join("long1080.mp4");
    let mut cmd = s(&[
        "ffmpeg",
        "-hide_banner",
        "-nostdin",
        "-v",
        "error",
        "-y",
        "-stream_loop",
    ]);
    cmd.push((loops - 1).to_string());
    cmd.push("-i".into());
    cmd.push(p(&cycle));
    cmd.extend(s(&["-c", "copy"]));
    cmd.push(p(&long));
    if !(a.reuse && root().join(&long).exists()) {
        run_ok(&cmd)?;
    }
    let frames = loops * cycle_len;
    let line = format!(
        "long clip: {n} frames of walk rendered at 1920x1080 and encoded forward+backward ({cycle_len} frames, FfmpegWriter libx264 crf 20 {}) in {:.0} s, looped {loops}x: {frames} frames = {:.1} min at 25 fps\n  $ {}",
        X264_LONG_ARGS.join(" "),
        t.elapsed().as_secs_f64(),
        frames as f64 / 25.0 / 60.0,
        shell(&cmd)
    );
    println!("{line}");
    let _ = writeln!(
        md,
        "## Memory: long 1080p clip\n\n```\n{line}\n```\n\n| command | frames | peak RSS MiB | elapsed | exit |\n| --- | --- | --- | --- | --- |"
    );
    let take = dir.join("take");
    let short_take = dir.join("take-cycle");
    let mut runs: Vec<(Vec<String>, usize)> = Vec::new();
    let with_time = |c: Vec<String>| {
        let mut v = s(&["/usr/bin/time", "-v"]);
        v.extend(c);
        v
    };
    runs.push((
        with_time(capture_cmd(a, "0,1", &cycle, &short_take)),
        cycle_len,
    ));
    runs.push((with_time(capture_cmd(a, "0,1", &long, &take)), frames));
    for video in [&cycle, &long] {
        let mut c = s(&["taskset", "-c", "0,1"]);
        c.push(p(&a.monocap));
        c.extend(s(&["inspect", "--decode-all", "--quiet"]));
        c.push(p(video));
        let f = if video == &cycle { cycle_len } else { frames };
        runs.push((with_time(c), f));
    }
    for (cmd, f) in runs {
        let r = run(&cmd)?;
        let (rss, wall) = time_v(&r.stderr);
        let rss_s = rss.map_or("?".into(), |v| format!("{v:.1}"));
        let wall_s = wall.unwrap_or_else(|| format!("{:.1} s", r.wall_s));
        println!(
            "peak RSS {rss_s} MiB, {f} frames, elapsed {wall_s}, exit {:?}\n  $ {}",
            r.code,
            shell(&cmd)
        );
        if let Some(line) = r.stdout.lines().find(|l| l.starts_with("decoded:")) {
            println!("  {line}");
        }
        let _ = writeln!(
            md,
            "| `{}` | {f} | {rss_s} | {wall_s} | {:?} |",
            shell(&cmd),
            r.code
        );
    }
    let _ = writeln!(md);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The peak-RSS parser reads the real `/usr/bin/time -v` output, not a hand-made sample.
    #[test]
    fn time_v_parses_real_output() {
        if !Path::new("/usr/bin/time").exists() {
            println!("skipped: /usr/bin/time is absent");
            return;
        }
        let r = run(&s(&["/usr/bin/time", "-v", "true"])).expect("run /usr/bin/time");
        let (rss, wall) = time_v(&r.stderr);
        let rss = rss.expect("Maximum resident set size line");
        assert!(rss > 0.1 && rss < 100.0, "peak RSS of `true`: {rss} MiB");
        assert!(wall.is_some(), "elapsed line in {:?}", r.stderr);
    }

    /// The OpenCV baseline writes a file monocap's tracks.csv reader accepts, and on the first
    /// frame (initialised from the truth, snapped to blobs) it sits on the true markers.
    #[test]
    fn baseline_writes_tracks_csv() {
        let bvh_dir = root().join("../shared/data/bvh");
        let have = |c: &[&str]| run(&s(c)).map(|r| r.code == Some(0)).unwrap_or(false);
        if !bvh_dir.is_dir()
            || !have(&["python3", "-c", "import cv2"])
            || !have(&["ffmpeg", "-version"])
        {
            println!("skipped: needs ../shared/data/bvh, python3 with cv2, and ffmpeg");
            return;
        }
        let tmp = std::env::temp_dir().join(format!("monocap-bench-test-{}", std::process::id()));
        let walk = scenes::scene("walk", "full12", &bvh_dir).expect("walk scene");
        let mut cfg = walk.config.clone();
        cfg.duration_s = Some(0.5);
        let mut log = String::new();
        let clip = render_clip("walk", &walk, cfg, &tmp, false, &mut log).expect("render");
        let out = tmp.join("opencv.csv");
        let cmd = opencv_cmd("0,1", 1, &clip, &out);
        let r = run(&cmd).expect("run the baseline");
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        let tracks = monocap_track::io::read_tracks_csv(&out).expect("tracks.csv layout");
        assert_eq!(tracks.frames.len(), clip.frames);
        assert_eq!(tracks.markers.len(), 12);
        let truth = evaluate::read_truth_tracks(&clip.truth(), &tracks.markers).expect("truth");
        for (k, p) in tracks.frames[0].iter().enumerate() {
            let g = truth[0][k];
            let e = (p.x - g.x).hypot(p.y - g.y);
            assert!(e < 1.0, "{}: frame 0 is {e:.2} px off", tracks.markers[k]);
        }
        let _ = std::fs::remove_dir_all(&tmp);
    }
}
