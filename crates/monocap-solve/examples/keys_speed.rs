//! Times the cubic key-frame reduction (`keys::reduce` with [`KeyMethod::Cubic`] at 0.5°) on
//! the true CMU walk and the solved walk (the clips of tests/outputs.rs), and the true walk
//! played forward and back to the capture's 325 frames and to a 10-minute take (15 000 frames,
//! to see that the cost grows linearly), printing CPU and wall ms per call and the keys per
//! joint as a percentage of the frames.
//!
//! `cargo run --release -p monocap-solve --example keys_speed [-- --runs 20]`

#[path = "../tests/common/mod.rs"]
mod common;

use monocap_core::Motion;
use monocap_solve::{KeyMethod, keys, solve};
use std::time::Instant;

/// Tolerance of the timed reduction (degrees): the capture's default.
const TOL_DEG: f64 = 0.5;

/// CPU seconds of this process (all threads), from /proc/self/stat (utime + stime, in clock
/// ticks of 1/100 s); `None` off Linux.
fn cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = s.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn time(what: &str, m: &Motion, runs: usize) {
    let n = m.frames.len();
    let nj = m.skeleton.len();
    let mut walls = Vec::with_capacity(runs);
    let c0 = cpu_s();
    let mut k = None;
    for _ in 0..runs {
        let w0 = Instant::now();
        k = Some(keys::reduce(m, TOL_DEG, KeyMethod::Cubic));
        walls.push(w0.elapsed().as_secs_f64());
    }
    let cpu = match (c0, cpu_s()) {
        (Some(a), Some(b)) => (b - a) / runs as f64,
        _ => f64::NAN,
    };
    let Some(k) = k else {
        return;
    };
    walls.sort_by(f64::total_cmp);
    let total: usize = k.joints.iter().map(|j| j.frames.len()).sum();
    // The machine is shared: the fastest call is the least disturbed one.
    println!(
        "{what}: {n} frames × {nj} joints: cpu {:.2} ms per call ({:.1} µs per joint), \
         wall min {:.2} ms, median {:.2} ms; keys {:.2} % of joint-frames",
        cpu * 1e3,
        cpu * 1e6 / nj as f64,
        walls[0] * 1e3,
        walls[walls.len() / 2] * 1e3,
        100.0 * total as f64 / (nj * n) as f64
    );
    let stats = k.stats(m);
    println!(
        "  most keys on one joint {:.1} % of frames; error mean {:.4}°, max {:.4}°",
        stats
            .iter()
            .map(|s| 100.0 * s.keys as f64 / n as f64)
            .fold(0.0, f64::max),
        stats.iter().map(|s| s.mean_error_deg).sum::<f64>() / stats.len().max(1) as f64,
        stats.iter().map(|s| s.max_error_deg).fold(0.0, f64::max)
    );
    let line: Vec<String> = stats
        .iter()
        .map(|s| format!("{} {:.1}", s.joint, 100.0 * s.keys as f64 / n as f64))
        .collect();
    println!("  keys % per joint: {}", line.join(", "));
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs = args
        .iter()
        .position(|a| a == "--runs")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse::<usize>().ok())
        .unwrap_or(20)
        .max(1);
    // The clips of tests/outputs.rs: the true walk over 3 s, the solved walk over 1.5 s.
    let Some(scene) = common::scene("walk", "full12", Some(3.0)) else {
        eprintln!("no ../shared/data/bvh: nothing to time");
        return;
    };
    let r = &scene.renderer;
    let fps = r.config().fps;
    let truth = Motion {
        skeleton: r.skeleton().clone(),
        frame_time: 1.0 / fps,
        frames: (0..r.frame_count())
            .map(|i| r.pose_at(i as f64 / fps))
            .collect(),
    };
    time("true walk", &truth, runs);
    if let Some(scene) = common::scene("walk", "full12", Some(1.5)) {
        let tracks = common::tracks(&scene, 0.2, 5);
        let lengths = common::init_lengths(&tracks, &scene.set);
        match solve(&tracks, &scene.set, &lengths, &common::config(&scene)) {
            Ok(sol) => time("solved walk", &sol.motion, runs),
            Err(e) => eprintln!("solve failed: {e}"),
        }
    }
    // The capture's clip length (325 frames) and a 10-minute take (15 000 frames at 25 fps):
    // the true walk played forward and back (each turn is a kink, which costs a key).
    let pingpong = |len: usize| Motion {
        frames: truth
            .frames
            .iter()
            .chain(truth.frames.iter().rev())
            .cycle()
            .take(len)
            .cloned()
            .collect(),
        ..truth.clone()
    };
    time("true walk, forward and back", &pingpong(325), runs);
    time("true walk, forward and back", &pingpong(15_000), 3);
}
