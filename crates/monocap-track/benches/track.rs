//! Detection and tracking speed on 720x576 frames: 12 anti-aliased markers over a dim body
//! silhouette, moving periodically so tracking can loop over a pre-rendered cycle.
//!
//! `cargo bench -p monocap-track --bench track`. When `python3 -c "import cv2"` works, the
//! OpenCV baseline (threshold + connectedComponentsWithStats on the same frame) is run too.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use monocap_core::{MarkerSet, RgbImage};
use monocap_track::detect::{DetectConfig, Detector, Rect, Threshold, detect, draw_disc};
use monocap_track::label::{LabelConfig, label_init, template_for};
use monocap_track::{TrackConfig, Tracker};
use std::hint::black_box;

const W: u32 = 720;
const H: u32 = 576;
/// Frames in one motion cycle (the motion is periodic, so frame CYCLE follows frame CYCLE-1).
const CYCLE: usize = 50;

fn frame(set: &MarkerSet, f: usize) -> RgbImage {
    let mut im = RgbImage::new(W, H).unwrap();
    im.fill([6, 6, 8]);
    for y in 90..520 {
        for x in 300..420 {
            im.put(x, y, [60, 58, 55]);
        }
    }
    let tpl = template_for(set).unwrap();
    let ph = f as f64 / CYCLE as f64 * std::f64::consts::TAU;
    for (i, (p, c)) in tpl.iter().zip(set.colours()).enumerate() {
        let amp = if f == usize::MAX {
            0.0
        } else {
            12.0 + 2.0 * i as f64
        };
        let x = 360.0 + 380.0 * p[0] + amp * (ph + i as f64).sin();
        let y = 300.0 + 250.0 * p[1] + amp * (ph + 0.5 * i as f64).cos();
        draw_disc(&mut im, x, y, 6.0, c.to_array());
    }
    im
}

fn bench(c: &mut Criterion) {
    let set = MarkerSet::full12();
    // usize::MAX draws the T-pose at rest (the init frame); 0..CYCLE is the moving cycle.
    let f0 = frame(&set, usize::MAX);
    let mut g = c.benchmark_group("detect_720x576");
    g.throughput(Throughput::Elements(1));
    g.bench_function("full_frame_auto_threshold", |b| {
        b.iter(|| black_box(detect(black_box(&f0), &DetectConfig::default())))
    });
    let mut det = Detector::default();
    let mut out = Vec::new();
    g.bench_function("full_frame_fixed_threshold", |b| {
        b.iter(|| {
            out.clear();
            det.detect_rect(black_box(&f0), Rect::full(&f0), 128, 8, &mut out);
            black_box(out.len())
        })
    });
    let _ = Threshold::Auto;
    g.finish();

    // Tracking: the calibration comes from the T-pose frame; then loop over one cycle.
    let cal = label_init(&f0, 0, &set, &LabelConfig::default()).expect("label the bench T-pose");
    let frames: Vec<RgbImage> = (0..CYCLE).map(|f| frame(&set, f)).collect();
    let mut g = c.benchmark_group("track_12_markers");
    g.throughput(Throughput::Elements(1));
    for windowed in [true, false] {
        let mut tracker = Tracker::new(
            cal.clone(),
            TrackConfig {
                windowed,
                ..TrackConfig::default()
            },
        );
        let mut i = 0usize;
        let name = if windowed { "windowed" } else { "full_frame" };
        g.bench_function(name, |b| {
            b.iter(|| {
                let pts = tracker.step(&frames[i % CYCLE]);
                i += 1;
                black_box(pts[0].x)
            })
        });
        println!("{name}: search paths {:?}", tracker.stats());
        let lost = tracker.help_requests().len();
        assert_eq!(lost, 0, "the bench motion must track cleanly ({name})");
    }
    // The frame hot in cache, as it is right after decoding: the tracker's own cost.
    let mut tracker = Tracker::new(cal.clone(), TrackConfig::default());
    g.bench_function("windowed_hot_frame", |b| {
        b.iter(|| black_box(tracker.step(black_box(&f0))[0].x))
    });
    println!("windowed_hot_frame: search paths {:?}", tracker.stats());
    g.finish();
    opencv_baseline(&f0);
}

/// Runs benches/opencv_baseline.py on the same frame when OpenCV is importable.
fn opencv_baseline(frame: &RgbImage) {
    let ok = std::process::Command::new("python3")
        .args(["-c", "import cv2"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        println!("opencv baseline: skipped (python3 -c 'import cv2' failed)");
        return;
    }
    let dir = std::env::temp_dir().join(format!("monocap-track-bench-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let raw = dir.join("frame.rgb");
    if std::fs::write(&raw, frame.as_bytes()).is_err() {
        return;
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/opencv_baseline.py");
    match std::process::Command::new("python3")
        .arg(script)
        .arg(&raw)
        .arg(frame.width().to_string())
        .arg(frame.height().to_string())
        .output()
    {
        Ok(o) => print!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => println!("opencv baseline: could not run python3: {e}"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
