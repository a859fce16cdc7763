//! Quick speed check (no benchmark harness): times parsing and writing the largest shared CMU
//! file. Run with `cargo run --release -p monocap-bvh --example parse_speed [file.bvh]`.

use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let path = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/bvh/cmu_01_03.bvh")
        });
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("cannot read {}: {e}", path.display());
            std::process::exit(1);
        }
    };
    /// Repetitions; the best time is reported, to keep other processes' noise out.
    const RUNS: usize = 5;
    let mut best_parse = f64::INFINITY;
    let mut best_write = f64::INFINITY;
    let mut frames = 0;
    for _ in 0..RUNS {
        let t = Instant::now();
        let motion = match monocap_bvh::parse(&text, &path.display().to_string()) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        };
        best_parse = best_parse.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let out = monocap_bvh::write(&motion);
        best_write = best_write.min(t.elapsed().as_secs_f64());
        frames = motion.frames.len();
        std::hint::black_box(out);
    }
    let mb = text.len() as f64 / 1e6;
    println!(
        "{}: {frames} frames, {mb:.1} MB: parse {:.1} ms ({:.0} MB/s), write {:.1} ms (best of {RUNS})",
        path.display(),
        best_parse * 1e3,
        mb / best_parse,
        best_write * 1e3
    );
}
