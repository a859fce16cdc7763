//! CPU-time speed check for detection and tracking (the figures in track-bench.md): on a shared
//! machine wall-clock benches are noisy, so this counts the process's own CPU time from
//! /proc/self/stat (Linux) around many iterations, beside the wall time.
//!
//! `cargo run -p monocap-track --release --example speed`

use monocap_core::{MarkerSet, RgbImage};
use monocap_track::detect::{DetectConfig, Detector, Rect, detect, draw_disc};
use monocap_track::label::{LabelConfig, label_init, template_for};
use monocap_track::{TrackConfig, Tracker};
use std::hint::black_box;
use std::time::Instant;

const W: u32 = 720;
const H: u32 = 576;
const CYCLE: usize = 50;

fn frame(set: &MarkerSet, f: Option<usize>) -> RgbImage {
    let mut im = RgbImage::new(W, H).unwrap();
    im.fill([6, 6, 8]);
    for y in 90..520 {
        for x in 300..420 {
            im.put(x, y, [60, 58, 55]);
        }
    }
    let tpl = template_for(set).unwrap();
    for (i, (p, c)) in tpl.iter().zip(set.colours()).enumerate() {
        let (amp, ph) = match f {
            None => (0.0, 0.0),
            Some(f) => (
                12.0 + 2.0 * i as f64,
                f as f64 / CYCLE as f64 * std::f64::consts::TAU,
            ),
        };
        let x = 360.0 + 380.0 * p[0] + amp * (ph + i as f64).sin();
        let y = 300.0 + 250.0 * p[1] + amp * (ph + 0.5 * i as f64).cos();
        draw_disc(&mut im, x, y, 6.0, c.to_array());
    }
    im
}

/// User + system CPU seconds of this process (Linux), or `None` elsewhere.
fn cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0) // USER_HZ is 100 on Linux
}

fn measure(name: &str, iters: usize, mut f: impl FnMut(usize)) {
    for i in 0..iters / 10 {
        f(i);
    }
    let (c0, t0) = (cpu_s(), Instant::now());
    for i in 0..iters {
        f(i);
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_s().zip(c0).map(|(a, b)| a - b);
    match cpu {
        Some(c) if c > 0.0 => println!(
            "{name}: {:.0} frames/s by CPU time ({:.1} us/frame), {:.0} frames/s by wall time",
            iters as f64 / c,
            c / iters as f64 * 1e6,
            iters as f64 / wall
        ),
        _ => println!("{name}: {:.0} frames/s by wall time", iters as f64 / wall),
    }
}

fn main() {
    let set = MarkerSet::full12();
    let f0 = frame(&set, None);
    let frames: Vec<RgbImage> = (0..CYCLE).map(|f| frame(&set, Some(f))).collect();
    measure("detect full frame, auto threshold", 20_000, |_| {
        black_box(detect(black_box(&f0), &DetectConfig::default()));
    });
    let mut det = Detector::default();
    let mut out = Vec::new();
    measure("detect full frame, fixed threshold", 40_000, |_| {
        out.clear();
        det.detect_rect(black_box(&f0), Rect::full(&f0), 128, 8, &mut out);
        black_box(out.len());
    });
    let cal = label_init(&f0, 0, &set, &LabelConfig::default()).expect("label");
    let mut t = Tracker::new(cal.clone(), TrackConfig::default());
    measure("track 12 markers, windowed, hot frame", 200_000, |_| {
        black_box(t.step(black_box(&f0))[0].x);
    });
    let mut t = Tracker::new(cal.clone(), TrackConfig::default());
    measure(
        "track 12 markers, windowed, 50-frame moving cycle (cold cache)",
        100_000,
        |i| {
            black_box(t.step(&frames[i % CYCLE])[0].x);
        },
    );
    println!("  search paths {:?}", t.stats());
    let mut t = Tracker::new(
        cal,
        TrackConfig {
            windowed: false,
            ..TrackConfig::default()
        },
    );
    measure(
        "track 12 markers, full-frame search, moving cycle",
        20_000,
        |i| {
            black_box(t.step(&frames[i % CYCLE])[0].x);
        },
    );
}
