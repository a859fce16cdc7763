//! The solver through the real tracker on the rendered scenes (a development aid):
//! `cargo run --release -p monocap-solve --example tracked [-- --no-floor]`.
#[path = "../tests/common/mod.rs"]
mod common;
fn main() {
    let no_floor = std::env::args().any(|a| a == "--no-floor");
    println!(
        "| scene | frames | in-plane MAE ° | depth MAE ° | sign ok | dir median ° | dir p90 ° | MPJPE mm |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for name in ["walk", "walk2", "hop", "arms", "occlusion"] {
        let Some(scene) = common::scene(name, "full12", None) else {
            return;
        };
        let r = &scene.renderer;
        let images: Vec<_> = (0..r.frame_count()).map(|i| r.render(i).image).collect();
        let cal = monocap_track::label_init(&images[0], 0, &scene.set, &Default::default())
            .expect("label");
        let run = monocap_track::track_all(
            images.iter(),
            &cal,
            &monocap_track::TrackConfig {
                fps: r.config().fps,
                ..Default::default()
            },
            &[],
        )
        .expect("track");
        let mut cfg = common::config(&scene);
        cfg.floor_contact = !no_floor;
        let sol = monocap_solve::solve(&run.tracks, &scene.set, &cal.limb_lengths_px, &cfg)
            .expect("solve");
        let m = common::evaluate(&scene, &sol, common::init_frames(&scene));
        println!(
            "| {name} | {} | {:.2} | {:.2} | {:.1} % of {} | {:.2} | {:.2} | {:.1} |",
            run.tracks.frames.len(),
            m.in_plane_mae,
            m.depth_mae,
            100.0 * m.sign_ok,
            m.sign_frames,
            m.dir_median,
            m.dir_p90,
            m.mpjpe_mm
        );
    }
}
