//! The ffmpeg child-process route: decoding anything ffmpeg reads (rawvideo rgb24 over a pipe)
//! and writing MP4 (H.264), MJPEG AVI and DV AVI for tests and the renderer.
//!
//! ffmpeg's stderr is drained on its own thread (so a chatty ffmpeg never blocks) and quoted in
//! errors; when ffmpeg dies, its stdout closes and the reader sees the end instead of hanging.

use crate::VideoError;
use crate::field::FieldOrder;
use crate::source::{Frame, FrameSource, Rational, VideoInfo};
use crate::y4m::partial_name;
use crate::yuv::{Chroma, Matrix, Planes, Siting};
use monocap_core::RgbImage;
use monocap_core::image::MAX_DIMENSION;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::{Arc, Mutex};

/// A forward seek of at most this many frames reads through them instead of restarting ffmpeg.
const SEEK_READ_AHEAD: u64 = 8;
/// Bytes of ffmpeg's stderr kept for error messages (the tail is where the reason is).
const STDERR_KEEP: usize = 4096;

/// Where to find ffmpeg.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum FfmpegLocation {
    /// `ffmpeg` on PATH, if any.
    #[default]
    Auto,
    /// This executable.
    Path(PathBuf),
    /// Never use ffmpeg (as on a machine without it).
    Disabled,
}

fn on_path(name: &str) -> Option<PathBuf> {
    let paths = std::env::var_os("PATH")?;
    std::env::split_paths(&paths)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

impl FfmpegLocation {
    /// The ffmpeg executable, if one is available.
    pub fn find(&self) -> Option<PathBuf> {
        match self {
            FfmpegLocation::Auto => on_path("ffmpeg"),
            FfmpegLocation::Path(p) => p.is_file().then(|| p.clone()),
            FfmpegLocation::Disabled => None,
        }
    }
}

/// ffprobe next to `ffmpeg`, else on PATH.
fn ffprobe_for(ffmpeg: &Path) -> Option<PathBuf> {
    let sibling = ffmpeg.with_file_name("ffprobe");
    if sibling.is_file() {
        Some(sibling)
    } else {
        on_path("ffprobe")
    }
}

/// Collects the tail of a child's stderr on a background thread.
struct StderrTail {
    buf: Arc<Mutex<Vec<u8>>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl StderrTail {
    fn spawn(mut stderr: impl Read + Send + 'static) -> Self {
        let buf = Arc::new(Mutex::new(Vec::new()));
        let b = Arc::clone(&buf);
        let thread = std::thread::spawn(move || {
            let mut chunk = [0u8; 4096];
            while let Ok(n) = stderr.read(&mut chunk) {
                if n == 0 {
                    break;
                }
                if let Ok(mut v) = b.lock() {
                    v.extend_from_slice(&chunk[..n]);
                    if v.len() > STDERR_KEEP {
                        let cut = v.len() - STDERR_KEEP;
                        v.drain(..cut);
                    }
                }
            }
        });
        Self {
            buf,
            thread: Some(thread),
        }
    }

    /// Waits for the stream to close and returns the text.
    fn finish(&mut self) -> String {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        self.text()
    }

    fn text(&self) -> String {
        let v = self.buf.lock().map(|v| v.clone()).unwrap_or_default();
        String::from_utf8_lossy(&v).trim().to_string()
    }
}

/// What ffprobe says about the first video stream.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ProbeInfo {
    /// Container names, e.g. "mov,mp4,m4a,3gp,3g2,mj2".
    pub format_name: String,
    /// Codec, e.g. "h264".
    pub codec_name: String,
    /// Codec profile, e.g. "High".
    pub profile: String,
    /// Coded width (before rotation).
    pub width: u32,
    /// Coded height (before rotation).
    pub height: u32,
    /// Frame rate.
    pub fps: Rational,
    /// Frame count when the container states it.
    pub frames: Option<u64>,
    /// Pixel format, e.g. "yuv420p".
    pub pix_fmt: String,
    /// "tv" (limited), "pc" (full) or "unknown".
    pub color_range: String,
    /// Colour matrix, e.g. "bt709", or "unknown".
    pub color_space: String,
    /// Chroma siting, e.g. "left", "center", "topleft", or "unspecified".
    pub chroma_location: String,
    /// "progressive", "tt", "tb", ... when known.
    pub field_order: String,
    /// Clockwise rotation to display (0, 90, 180, 270).
    pub rotation: u32,
    /// Whether any video stream exists.
    pub has_video: bool,
}

fn parse_rate(s: &str) -> Option<Rational> {
    let (n, d) = s.split_once('/')?;
    let (n, d): (u32, u32) = (n.trim().parse().ok()?, d.trim().parse().ok()?);
    let r = Rational::new(n, d);
    r.is_valid().then_some(r)
}

/// Runs ffprobe on `path`.
pub fn probe(path: &Path, ffmpeg: &Path) -> Result<ProbeInfo, VideoError> {
    let Some(ffprobe) = ffprobe_for(ffmpeg) else {
        return Err(VideoError::Ffmpeg {
            path: path.to_path_buf(),
            status: "ffprobe not found next to ffmpeg or on PATH".into(),
            stderr: String::new(),
        });
    };
    let out = Command::new(&ffprobe)
        .args(["-v", "error", "-select_streams", "v:0", "-show_entries"])
        .arg(
            "stream=codec_name,profile,width,height,r_frame_rate,avg_frame_rate,nb_frames,\
             pix_fmt,color_range,color_space,chroma_location,field_order:\
             stream_side_data=rotation:\
             stream_tags=rotate:format=format_name",
        )
        .args(["-of", "default=noprint_wrappers=1"])
        .arg(path)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| VideoError::io(path, format!("run {}", ffprobe.display()), e))?;
    if !out.status.success() {
        return Err(VideoError::Ffmpeg {
            path: path.to_path_buf(),
            status: format!("ffprobe {}", out.status),
            stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        });
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let mut p = ProbeInfo::default();
    let mut avg = None;
    let mut rotation: Option<i64> = None;
    for line in text.lines() {
        let Some((k, v)) = line.split_once('=') else {
            continue;
        };
        let v = v.trim();
        match k {
            "format_name" => p.format_name = v.into(),
            "codec_name" => {
                p.codec_name = v.into();
                p.has_video = true;
            }
            "profile" => p.profile = v.into(),
            "width" => p.width = v.parse().unwrap_or(0),
            "height" => p.height = v.parse().unwrap_or(0),
            "r_frame_rate" => p.fps = parse_rate(v).unwrap_or(p.fps),
            "avg_frame_rate" => avg = parse_rate(v),
            "nb_frames" => p.frames = v.parse().ok(),
            "pix_fmt" => p.pix_fmt = v.into(),
            "color_range" => p.color_range = v.into(),
            "color_space" => p.color_space = v.into(),
            "chroma_location" => p.chroma_location = v.into(),
            "field_order" => p.field_order = v.into(),
            "rotation" => rotation = v.parse::<f64>().ok().map(|r| r.round() as i64),
            // Older files carry rotation as a clockwise tag; side data wins when both exist.
            "TAG:rotate" if rotation.is_none() => {
                rotation = v.parse::<i64>().ok().map(|r| -r);
            }
            _ => {}
        }
    }
    if !p.fps.is_valid() {
        p.fps = avg.unwrap_or(Rational::new(25, 1));
    }
    if p.frames.is_none() && p.has_video {
        // Containers such as Matroska store no frame count: count the packets (demuxing only,
        // no decoding), so seeking and progress still know the length.
        p.frames = count_packets(&ffprobe, path);
    }
    // ffprobe's display-matrix rotation is counter-clockwise; store clockwise degrees.
    p.rotation = rotation.map(|r| (-r).rem_euclid(360) as u32).unwrap_or(0);
    Ok(p)
}

/// Video packets in `path` as counted by ffprobe, `None` when it cannot tell.
fn count_packets(ffprobe: &Path, path: &Path) -> Option<u64> {
    let out = Command::new(ffprobe)
        .args(["-v", "error", "-select_streams", "v:0", "-count_packets"])
        .args(["-show_entries", "stream=nb_read_packets", "-of", "csv=p=0"])
        .arg(path)
        .stdin(Stdio::null())
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    String::from_utf8_lossy(&out.stdout).trim().parse().ok()
}

/// ffprobe's format name for a file it can read, `None` when it cannot.
pub(crate) fn probe_format_name(path: &Path, ffmpeg: &Path) -> Option<String> {
    let p = probe(path, ffmpeg).ok()?;
    (!p.format_name.is_empty() && p.has_video).then(|| {
        format!(
            "{} with {} video",
            p.format_name.split(',').next().unwrap_or(""),
            p.codec_name
        )
    })
}

/// How ffmpeg hands frames over: planar 8-bit YUV in the stream's own subsampling, which this
/// crate's [`crate::yuv`] turns into RGB as it does for every reader (so subsampled chroma is
/// interpolated the same way everywhere, from where ffprobe's `chroma_location` sites it;
/// ffmpeg's own rgb24 output replicates it), or RGB8 for everything else (RGB, palette, grey
/// sources).
#[derive(Debug, Clone, Copy, PartialEq)]
struct PipeLayout {
    /// `None` for RGB8.
    chroma: Option<Chroma>,
    full_range: bool,
    matrix: Matrix,
    siting: Siting,
}

impl PipeLayout {
    /// From ffprobe's pixel format, range, matrix and chroma siting.
    fn of(p: &ProbeInfo) -> PipeLayout {
        let f = p.pix_fmt.as_str();
        let packed = ["yuyv", "uyvy", "yvyu"].iter().any(|k| f.starts_with(k));
        let yuv = f.starts_with("yuv") && !f.starts_with("yuva") || f.starts_with("nv") || packed;
        let chroma = if !yuv {
            None
        } else if f.contains("420") || f.starts_with("nv12") || f.starts_with("nv21") {
            Some(Chroma::C420)
        } else if f.contains("422") || f.starts_with("nv16") {
            Some(Chroma::C422)
        } else {
            // 4:4:4, and the layouts `yuv` has no filter for (4:1:1 from NTSC DV, 4:1:0,
            // 4:4:0): ffmpeg's scaler brings those to 4:4:4, interpolating as it goes.
            Some(Chroma::C444)
        };
        let matrix = match p.color_space.as_str() {
            "bt709" => Matrix::Bt709,
            "bt2020nc" | "bt2020c" => Matrix::Bt2020,
            _ => Matrix::Bt601,
        };
        PipeLayout {
            chroma,
            full_range: f.starts_with("yuvj") || p.color_range == "pc",
            matrix,
            // ffmpeg turns the planes for display before they reach the pipe.
            siting: Siting::from_ffprobe(&p.chroma_location)
                .turned(p.rotation, (p.width, p.height)),
        }
    }

    /// The `-pix_fmt` to ask ffmpeg for: the same range family, so it converts nothing but the
    /// bit depth and the plane layout.
    fn pix_fmt(&self, probed: &str) -> &'static str {
        let j = probed.starts_with("yuvj");
        match (self.chroma, j) {
            (None, _) => "rgb24",
            (Some(Chroma::C420), false) => "yuv420p",
            (Some(Chroma::C420), true) => "yuvj420p",
            (Some(Chroma::C422), false) => "yuv422p",
            (Some(Chroma::C422), true) => "yuvj422p",
            (Some(_), false) => "yuv444p",
            (Some(_), true) => "yuvj444p",
        }
    }

    /// Bytes of one `w` x `h` frame on the pipe.
    fn frame_len(&self, w: u32, h: u32) -> usize {
        match self.chroma {
            Some(c) => c.frame_bytes(w, h) as usize,
            None => w as usize * h as usize * 3,
        }
    }
}

/// Decodes any file ffmpeg reads, as frames over a pipe ([`PipeLayout`]).
pub struct FfmpegReader {
    path: PathBuf,
    ffmpeg: PathBuf,
    info: VideoInfo,
    child: Option<(Child, ChildStdout, StderrTail)>,
    next_index: u64,
    layout: PipeLayout,
    pix_fmt: &'static str,
    frame_len: usize,
    ended: bool,
}

impl FfmpegReader {
    /// Probes `path` and starts decoding; `found` names what was detected, for messages.
    pub fn open(path: &Path, ffmpeg: &Path, found: &str) -> Result<Self, VideoError> {
        let p = probe(path, ffmpeg)?;
        if !p.has_video {
            return Err(VideoError::NoVideoTrack {
                path: path.to_path_buf(),
                detail: format!("ffprobe found no video stream in this {found} file"),
            });
        }
        let (mut w, mut h) = (p.width, p.height);
        if p.rotation % 180 == 90 {
            std::mem::swap(&mut w, &mut h);
        }
        if w == 0 || h == 0 || w > MAX_DIMENSION || h > MAX_DIMENSION {
            return Err(VideoError::Dimensions {
                path: path.to_path_buf(),
                width: w.into(),
                height: h.into(),
            });
        }
        let codec = if p.profile.is_empty() || p.profile == "unknown" {
            format!("{} {}", p.codec_name, p.pix_fmt)
        } else {
            format!("{} {} {}", p.codec_name, p.profile, p.pix_fmt)
        };
        let info = VideoInfo {
            width: w,
            height: h,
            fps: p.fps,
            frame_count: p.frames,
            container: p.format_name.clone(),
            codec,
            decoder: format!("ffmpeg ({})", ffmpeg.display()),
            rotation: p.rotation,
            notes: Vec::new(),
            field_order: FieldOrder::from_ffprobe(&p.field_order),
        };
        let layout = PipeLayout::of(&p);
        let mut r = Self {
            path: path.to_path_buf(),
            ffmpeg: ffmpeg.to_path_buf(),
            info,
            child: None,
            next_index: 0,
            layout,
            pix_fmt: layout.pix_fmt(&p.pix_fmt),
            frame_len: layout.frame_len(w, h),
            ended: false,
        };
        r.start()?;
        Ok(r)
    }

    fn start(&mut self) -> Result<(), VideoError> {
        self.start_at(0)
    }

    /// (Re)starts ffmpeg so that its first output frame is display frame `first`: the select
    /// filter drops earlier frames by their decoded index before any colour conversion or
    /// piping, which is exact for every container and much cheaper than reading them here.
    fn start_at(&mut self, first: u64) -> Result<(), VideoError> {
        self.stop();
        let mut cmd = Command::new(&self.ffmpeg);
        cmd.args(["-hide_banner", "-nostdin", "-v", "error", "-i"])
            .arg(&self.path)
            .args(["-map", "0:v:0"]);
        if first > 0 {
            cmd.arg("-vf").arg(format!("select=gte(n\\,{first})"));
        }
        let mut child = cmd
            .args(["-f", "rawvideo", "-pix_fmt", self.pix_fmt, "-"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| VideoError::io(&self.path, format!("run {}", self.ffmpeg.display()), e))?;
        let (Some(stdout), Some(stderr)) = (child.stdout.take(), child.stderr.take()) else {
            let _ = child.kill();
            let _ = child.wait();
            return Err(VideoError::Ffmpeg {
                path: self.path.clone(),
                status: "could not open pipes to ffmpeg".into(),
                stderr: String::new(),
            });
        };
        self.child = Some((child, stdout, StderrTail::spawn(stderr)));
        self.next_index = first;
        self.ended = false;
        Ok(())
    }

    fn stop(&mut self) {
        if let Some((mut child, stdout, mut tail)) = self.child.take() {
            drop(stdout);
            let _ = child.kill();
            let _ = child.wait();
            tail.finish();
        }
    }

    /// Ends the child and turns a failed exit into an error quoting ffmpeg's stderr.
    fn finish_child(&mut self) -> Result<(), VideoError> {
        if let Some((mut child, stdout, mut tail)) = self.child.take() {
            drop(stdout);
            let status = child
                .wait()
                .map_err(|e| VideoError::io(&self.path, "wait for ffmpeg", e))?;
            let stderr = tail.finish();
            if !status.success() {
                return Err(VideoError::Ffmpeg {
                    path: self.path.clone(),
                    status: format!("{status} after {} frames", self.next_index),
                    stderr,
                });
            }
        }
        Ok(())
    }
}

impl FrameSource for FfmpegReader {
    fn info(&self) -> &VideoInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, VideoError> {
        if self.ended {
            return Ok(None);
        }
        let Some((_, stdout, _)) = self.child.as_mut() else {
            return Ok(None);
        };
        let mut buf = vec![0u8; self.frame_len];
        let mut got = 0usize;
        while got < buf.len() {
            match stdout.read(&mut buf[got..]) {
                Ok(0) => break,
                Ok(n) => got += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    return Err(VideoError::io(
                        &self.path,
                        format!("read frame {} from ffmpeg", self.next_index),
                        e,
                    ));
                }
            }
        }
        if got < buf.len() {
            self.ended = true;
            self.finish_child()?;
            if got > 0 {
                return Err(VideoError::TruncatedFrame {
                    path: self.path.clone(),
                    index: self.next_index,
                    got: got as u64,
                    expected: buf.len() as u64,
                });
            }
            return Ok(None);
        }
        let index = self.next_index;
        self.next_index += 1;
        let (w, h) = (self.info.width, self.info.height);
        let image = match self.layout.chroma {
            None => RgbImage::from_vec(w, h, buf).map_err(|e| e.to_string()),
            Some(chroma) => {
                let (full, matrix) = (self.layout.full_range, self.layout.matrix);
                Planes::packed(&buf, (w, h), chroma, full, matrix)
                    .sited(self.layout.siting)
                    .to_rgb()
            }
        }
        .map_err(|e| VideoError::CorruptFrame {
            path: self.path.clone(),
            index,
            message: e.to_string(),
        })?;
        Ok(Some(Frame {
            index,
            time_s: self.info.time_of(index),
            image,
            luma: None,
        }))
    }

    fn seek(&mut self, index: u64) -> Result<(), VideoError> {
        if let Some(count) = self.info.frame_count
            && index > count
        {
            return Err(VideoError::SeekOutOfRange {
                path: self.path.clone(),
                index,
                count,
            });
        }
        // Forward within a few frames: read them; otherwise restart at the frame.
        if index < self.next_index
            || index > self.next_index + SEEK_READ_AHEAD
            || self.child.is_none()
        {
            self.start_at(index)?;
        }
        while self.next_index < index {
            if self.next_frame()?.is_none() {
                return Err(VideoError::SeekOutOfRange {
                    path: self.path.clone(),
                    index,
                    count: self.next_index,
                });
            }
        }
        Ok(())
    }
}

impl Drop for FfmpegReader {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Files [`FfmpegWriter`] can make.
#[derive(Debug, Clone, PartialEq)]
pub enum FfmpegFormat {
    /// MP4 with H.264 from libx264 (High profile, B-frames: libx264's defaults), yuv420p.
    H264Mp4 {
        /// libx264 constant-rate factor (0 = lossless, 18 = visually transparent).
        crf: u8,
    },
    /// AVI with Motion-JPEG, standard Huffman tables, full-range yuvj420p.
    MjpegAvi {
        /// ffmpeg `-q:v` quality (2 = best .. 31 = worst).
        quality: u8,
    },
    /// AVI with DV (dvvideo), PAL 720x576 25 fps 4:2:0, the thesis camera's format.
    DvAvi,
    /// MP4 with HEVC from libx265, yuv420p.
    HevcMp4 {
        /// libx265 constant-rate factor.
        crf: u8,
    },
}

impl FfmpegFormat {
    fn args(&self) -> Vec<String> {
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        match self {
            FfmpegFormat::H264Mp4 { crf } => {
                // ffmpeg's scaler puts each chroma sample midway between the pixels it
                // covers; without the flag the stream would say left (H.264's default).
                let mut a = s(&["-c:v", "libx264", "-pix_fmt", "yuv420p"]);
                a.extend(s(&["-chroma_sample_location", "center", "-crf"]));
                a.push(crf.to_string());
                a.extend(s(&["-f", "mp4"]));
                a
            }
            FfmpegFormat::MjpegAvi { quality } => {
                let mut a = s(&[
                    "-c:v", "mjpeg", "-pix_fmt", "yuvj420p", "-huffman", "default",
                ]);
                a.extend(s(&["-q:v", &quality.to_string(), "-f", "avi"]));
                a
            }
            FfmpegFormat::DvAvi => s(&["-c:v", "dvvideo", "-pix_fmt", "yuv420p", "-f", "avi"]),
            FfmpegFormat::HevcMp4 { crf } => {
                // Sited midway by ffmpeg's scaler, and said so (as for H.264).
                let mut a = s(&["-c:v", "libx265", "-pix_fmt", "yuv420p"]);
                a.extend(s(&["-chroma_sample_location", "center", "-x265-params"]));
                a.push("log-level=error".into());
                a.extend(s(&[
                    "-crf",
                    &crf.to_string(),
                    "-tag:v",
                    "hvc1",
                    "-f",
                    "mp4",
                ]));
                a
            }
        }
    }
}

/// Writes video through an ffmpeg child process fed RGB frames on stdin. The file appears under
/// its final name only when [`FfmpegWriter::finish`] succeeds.
pub struct FfmpegWriter {
    path: PathBuf,
    tmp: PathBuf,
    child: Option<(Child, ChildStdin, StderrTail)>,
    width: u32,
    height: u32,
    frames: u64,
}

impl FfmpegWriter {
    /// Starts ffmpeg (found with [`FfmpegLocation::Auto`]) writing `format` to `path`.
    pub fn new(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        fps: Rational,
        format: FfmpegFormat,
    ) -> Result<Self, VideoError> {
        Self::with_args(path, width, height, fps, format, &[], &FfmpegLocation::Auto)
    }

    /// Like [`FfmpegWriter::new`], with extra encoder arguments (placed before the output).
    pub fn with_args(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        fps: Rational,
        format: FfmpegFormat,
        extra: &[&str],
        location: &FfmpegLocation,
    ) -> Result<Self, VideoError> {
        let path = path.as_ref().to_path_buf();
        crate::writers::check_size(&path, width, height)?;
        if !fps.is_valid() {
            return Err(VideoError::Write {
                path,
                message: format!("frame rate {}/{} is not usable", fps.num, fps.den),
            });
        }
        if format == FfmpegFormat::DvAvi
            && (width != 720 || height != 576 || fps.reduced() != Rational::new(25, 1))
        {
            return Err(VideoError::Write {
                path,
                message: format!("PAL DV is 720x576 at 25 fps; got {width}x{height} at {fps}"),
            });
        }
        let Some(ffmpeg) = location.find() else {
            return Err(VideoError::NeedsFfmpeg {
                path,
                format: format!("{format:?} output"),
            });
        };
        let tmp = partial_name(&path);
        let mut child = Command::new(&ffmpeg)
            .args(["-hide_banner", "-nostdin", "-v", "error", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-s"])
            .arg(format!("{width}x{height}"))
            .arg("-framerate")
            .arg(format!("{}/{}", fps.num, fps.den))
            .args(["-i", "-"])
            .args(format.args())
            .args(extra)
            .arg(&tmp)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| VideoError::io(&path, format!("run {}", ffmpeg.display()), e))?;
        let (Some(stdin), Some(stderr)) = (child.stdin.take(), child.stderr.take()) else {
            let _ = child.kill();
            let _ = child.wait();
            return Err(VideoError::Ffmpeg {
                path,
                status: "could not open pipes to ffmpeg".into(),
                stderr: String::new(),
            });
        };
        Ok(Self {
            path,
            tmp,
            child: Some((child, stdin, StderrTail::spawn(stderr))),
            width,
            height,
            frames: 0,
        })
    }

    /// Sends one frame to the encoder.
    pub fn write_frame(&mut self, img: &RgbImage) -> Result<(), VideoError> {
        crate::writers::check_frame(&self.path, self.frames, img, self.width, self.height)?;
        let Some((_, stdin, tail)) = self.child.as_mut() else {
            return Err(VideoError::Write {
                path: self.path.clone(),
                message: "writer already finished".into(),
            });
        };
        if let Err(e) = stdin.write_all(img.as_bytes()) {
            let stderr = tail.text();
            return Err(VideoError::Ffmpeg {
                path: self.path.clone(),
                status: format!("writing frame {} failed: {e}", self.frames),
                stderr,
            });
        }
        self.frames += 1;
        Ok(())
    }

    /// Closes ffmpeg's input, waits for it and renames the file; returns the frames written.
    pub fn finish(mut self) -> Result<u64, VideoError> {
        let Some((mut child, stdin, mut tail)) = self.child.take() else {
            return Ok(self.frames);
        };
        drop(stdin);
        let status = child
            .wait()
            .map_err(|e| VideoError::io(&self.path, "wait for ffmpeg", e))?;
        let stderr = tail.finish();
        if !status.success() {
            let _ = std::fs::remove_file(&self.tmp);
            return Err(VideoError::Ffmpeg {
                path: self.path.clone(),
                status: status.to_string(),
                stderr,
            });
        }
        std::fs::rename(&self.tmp, &self.path)
            .map_err(|e| VideoError::io(&self.path, "rename from .partial", e))?;
        Ok(self.frames)
    }
}

impl Drop for FfmpegWriter {
    fn drop(&mut self) {
        if let Some((mut child, stdin, mut tail)) = self.child.take() {
            drop(stdin);
            let _ = child.kill();
            let _ = child.wait();
            tail.finish();
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pipe_carries_planar_yuv_in_the_streams_subsampling() {
        let layout = |pix_fmt: &str, range: &str, space: &str| {
            let p = ProbeInfo {
                pix_fmt: pix_fmt.into(),
                color_range: range.into(),
                color_space: space.into(),
                ..ProbeInfo::default()
            };
            let l = PipeLayout::of(&p);
            (l.chroma, l.pix_fmt(pix_fmt), l.full_range, l.matrix)
        };
        use Chroma::*;
        let limited = |c, f| (Some(c), f, false, Matrix::Bt601);
        assert_eq!(layout("yuv420p", "tv", "unknown"), limited(C420, "yuv420p"));
        assert_eq!(
            layout("yuv420p10le", "tv", "unknown"),
            limited(C420, "yuv420p")
        );
        assert_eq!(
            layout("nv12", "unknown", "unknown"),
            limited(C420, "yuv420p")
        );
        assert_eq!(
            layout("yuyv422", "unknown", "unknown"),
            limited(C422, "yuv422p")
        );
        assert_eq!(layout("yuv411p", "tv", "unknown"), limited(C444, "yuv444p"));
        assert_eq!(
            layout("yuvj422p", "pc", "unknown"),
            (Some(C422), "yuvj422p", true, Matrix::Bt601)
        );
        assert_eq!(
            layout("yuv420p", "pc", "bt709"),
            (Some(C420), "yuv420p", true, Matrix::Bt709)
        );
        // RGB, palette and grey sources come as RGB8, untouched.
        for f in ["bgr24", "rgb24", "pal8", "gray", "gbrp", "yuva420p"] {
            assert_eq!(layout(f, "unknown", "unknown").1, "rgb24", "{f}");
        }
    }
}
