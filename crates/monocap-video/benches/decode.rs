//! Decode throughput on one thread: Y4M 720x576, and H.264 High-profile MP4 (720x576 and 1080p)
//! next to `ffmpeg -threads 1 -i X -f rawvideo -pix_fmt rgb24 -` on the same file.
//!
//! Run: `cargo bench -p monocap-video --bench decode` (add `--features fast-alloc` for the
//! allocator the `monocap` binary uses). Inputs are made in a temp folder with the crate's own
//! writers (the MP4s need ffmpeg with libx264; those parts are skipped without it). The
//! `planes_only` rows read the same MP4 through `Mp4Reader::next_planes` (no RGB conversion),
//! for consumers that need only luma and chroma.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use monocap_core::RgbImage;
use monocap_video::mp4::Mp4Open;
use monocap_video::{FfmpegFormat, FfmpegWriter, Mp4Reader, Rational, Y4mWriter, open};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Frames per benchmark clip: enough for stable timing, small enough to make quickly.
const FRAMES: u32 = 100;

fn frame(w: u32, h: u32, i: u32) -> RgbImage {
    // Moving gradients plus noise-like texture so the encoder has real work to do.
    let mut img = RgbImage::new(w, h).expect("size");
    let data = img.as_bytes_mut();
    for y in 0..h {
        for x in 0..w {
            let k = ((y * w + x) * 3) as usize;
            let t = x
                .wrapping_mul(2654435761)
                .wrapping_add(y.wrapping_mul(40503))
                >> 28;
            data[k] = ((x + i * 3) % 256) as u8;
            data[k + 1] = ((y + i) % 256) as u8;
            data[k + 2] = (((x ^ y) + t) % 256) as u8;
        }
    }
    img
}

fn make_y4m(dir: &Path, w: u32, h: u32) -> PathBuf {
    let p = dir.join(format!("bench_{w}x{h}.y4m"));
    let mut wr = Y4mWriter::new(&p, w, h, Rational::new(25, 1)).expect("writer");
    for i in 0..FRAMES {
        wr.write_frame(&frame(w, h, i)).expect("write");
    }
    wr.finish().expect("finish");
    p
}

fn make_mp4(dir: &Path, w: u32, h: u32) -> Option<PathBuf> {
    let p = dir.join(format!("bench_{w}x{h}.mp4"));
    let mut wr = FfmpegWriter::new(
        &p,
        w,
        h,
        Rational::new(25, 1),
        FfmpegFormat::H264Mp4 { crf: 20 },
    )
    .ok()?;
    for i in 0..FRAMES {
        wr.write_frame(&frame(w, h, i)).ok()?;
    }
    wr.finish().ok()?;
    Some(p)
}

fn decode_count(path: &Path) -> u64 {
    let mut src = open(path).expect("open");
    let mut n = 0;
    while let Some(f) = src.next_frame().expect("decode") {
        std::hint::black_box(&f.image);
        n += 1;
    }
    n
}

fn decode_planes(path: &Path) -> u64 {
    let Ok(Mp4Open::Reader(mut r)) = Mp4Reader::open(path) else {
        panic!("{} is not read by the built-in MP4 decoder", path.display());
    };
    let mut n = 0;
    while let Some(p) = r.next_planes().expect("decode") {
        std::hint::black_box(&p);
        n += 1;
    }
    n
}

/// ffmpeg's single-thread decode to rgb24, written straight to /dev/null like the command in
/// BENCHMARKS.md (collecting its output through a pipe into memory would charge ffmpeg for
/// copying 600 MB per 1080p iteration, which made it look slower than it is).
fn ffmpeg_decode(path: &Path) -> bool {
    Command::new("ffmpeg")
        .args(["-v", "error", "-nostdin", "-threads", "1", "-i"])
        .arg(path)
        .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .expect("ffmpeg")
        .success()
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("tempdir");
    let y4m = make_y4m(dir.path(), 720, 576);
    let mut g = c.benchmark_group("decode");
    g.sample_size(10);
    g.throughput(Throughput::Elements(u64::from(FRAMES)));
    g.bench_function("y4m_720x576_rgb", |b| b.iter(|| decode_count(&y4m)));
    let has_ffmpeg = monocap_video::FfmpegLocation::Auto.find().is_some();
    for (w, h) in [(720u32, 576u32), (1920, 1080)] {
        let Some(mp4) = make_mp4(dir.path(), w, h) else {
            eprintln!("skipping H.264 {w}x{h}: ffmpeg with libx264 not available");
            continue;
        };
        let src = open(&mp4).expect("open mp4");
        let decoder = src.info().decoder.clone();
        drop(src);
        g.bench_function(format!("h264_{w}x{h}_monocap ({decoder})"), |b| {
            b.iter(|| decode_count(&mp4))
        });
        g.bench_function(format!("h264_{w}x{h}_monocap_planes_only"), |b| {
            b.iter(|| decode_planes(&mp4))
        });
        if has_ffmpeg {
            g.bench_function(format!("h264_{w}x{h}_ffmpeg_threads1_rgb24"), |b| {
                b.iter(|| ffmpeg_decode(&mp4))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
