//! Clean 720x576 render speed on one core (target ≥ 500 frames/s), on the bundled walk clip.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use monocap_synth::{Renderer, SceneConfig, Scratch};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let clip = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample_walk.bvh");
    let motion = monocap_bvh::read(&clip).expect("bundled sample");
    for set in ["full12", "upper7"] {
        let cfg = SceneConfig {
            marker_set: monocap_core::MarkerSet::builtin_by_name(set).unwrap(),
            start_s: 0.2,
            duration_s: Some(3.5),
            ..SceneConfig::default()
        };
        let r = Renderer::new(&motion, cfg).unwrap();
        let mut image = monocap_core::RgbImage::new(720, 576).unwrap();
        let mut scratch = Scratch::default();
        let mut g = c.benchmark_group(format!("render_720x576_{set}"));
        g.throughput(Throughput::Elements(1));
        let mut i = 0;
        g.bench_function("frame", |b| {
            b.iter(|| {
                i = (i + 1) % r.frame_count();
                r.render_into(i, &mut image, &mut scratch)
            })
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
