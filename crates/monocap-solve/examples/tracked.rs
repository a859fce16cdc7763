//! The solver through the real tracker on the rendered scenes (a development aid):
//! `cargo run --release -p monocap-solve --example tracked [-- SCENE...] [--no-floor] [--no-refine]
//! [--no-size-cue]` (default scenes: walk, walk2, hop, arms, occlusion).
#[path = "../tests/common/mod.rs"]
mod common;
fn main() {
    let no_floor = std::env::args().any(|a| a == "--no-floor");
    let no_refine = std::env::args().any(|a| a == "--no-refine");
    let no_size = std::env::args().any(|a| a == "--no-size-cue");
    println!(
        "| scene | frames | in-plane MAE ° | depth MAE ° | sign ok | dir median ° | dir p90 ° | MPJPE mm |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let named: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let default = ["walk", "walk2", "hop", "arms", "occlusion"].map(String::from);
    for name in if named.is_empty() {
        &default[..]
    } else {
        &named[..]
    } {
        let Some(scene) = common::scene(name, "full12", None) else {
            return;
        };
        let (tracks, lengths) = common::tracked(&scene);
        let mut cfg = common::config(&scene);
        cfg.floor_contact = !no_floor;
        cfg.refine = !no_refine;
        cfg.size_cue = !no_size;
        let sol = monocap_solve::solve(&tracks, &scene.set, &lengths, &cfg).expect("solve");
        let m = common::evaluate(&scene, &sol, common::init_frames(&scene));
        println!("| {name} | {} | {} |", tracks.frames.len(), m.cells());
    }
}
