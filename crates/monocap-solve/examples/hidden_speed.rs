//! Times the solve, with and without the joint refinement, on a long take with more and more
//! markers hidden (a development aid: the refinement's band widens with the hidden markers'
//! image shifts): the walk's synthetic tracks (0.2 px) repeated to `--frames N` (default 3000,
//! two minutes at 25 fps), the hidden markers unseen from frame 50 to the last 50.
//! `cargo run --release -p monocap-solve --example hidden_speed [-- --frames 3000]`
#[path = "../tests/common/mod.rs"]
mod common;

use monocap_track::TrackState;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let frames: usize = args
        .iter()
        .position(|a| a == "--frames")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(3000);
    let Some(scene) = common::scene("walk", "full12", None) else {
        return;
    };
    let base = common::tracks(&scene, 0.2, 1);
    let lengths = common::init_lengths(&base, &scene.set);
    let names =
        |s: &[&str]| -> Vec<usize> { s.iter().map(|n| scene.set.find(n).unwrap()).collect() };
    // The far side first, as an actor turned three-quarter away hides it.
    let far = [
        "r_hand",
        "r_elbow",
        "r_knee",
        "r_foot",
        "r_shoulder",
        "l_hand",
        "l_elbow",
        "l_foot",
    ];
    println!(
        "| hidden markers | frames | solve s (no refinement) | solve s (refined) | refinement s | refinement ms/frame |"
    );
    println!("|---|---|---|---|---|---|");
    for k in [0usize, 2, 4, 8] {
        let hidden = names(&far[..k]);
        let mut tracks = base.clone();
        // Back and forth so the motion stays continuous at every seam.
        let cycle: Vec<_> = base
            .frames
            .iter()
            .chain(base.frames.iter().rev())
            .cloned()
            .collect();
        tracks.frames = cycle.iter().cycle().take(frames).cloned().collect();
        for (t, f) in tracks.frames.iter_mut().enumerate() {
            if t >= 50 && t + 50 < frames {
                for &m in &hidden {
                    f[m].state = TrackState::Occluded;
                }
            }
        }
        let mut times = [0.0; 2];
        for (i, refine) in [false, true].into_iter().enumerate() {
            let mut cfg = common::config(&scene);
            cfg.refine = refine;
            let start = Instant::now();
            monocap_solve::solve(&tracks, &scene.set, &lengths, &cfg).expect("solve");
            times[i] = start.elapsed().as_secs_f64();
        }
        println!(
            "| {k} | {frames} | {:.2} | {:.2} | {:.2} | {:.2} |",
            times[0],
            times[1],
            times[1] - times[0],
            1e3 * (times[1] - times[0]) / frames as f64
        );
    }
}
