//! Prints what the reader finds in .x files: `cargo run -p monocap-xfile --example xinfo -- FILE…`.

use monocap_xfile::XFile;

fn main() {
    for path in std::env::args().skip(1) {
        match XFile::read(&path) {
            Err(e) => println!("{path}: ERROR {e}"),
            Ok(x) => {
                let frames = x.frames();
                let meshes = x.meshes().unwrap_or_default();
                let sets = x.animation_sets().unwrap_or_default();
                println!(
                    "{path}: {:?} templates={} objects={} frames={} meshes={} ticks={:?}",
                    x.header.encoding,
                    x.templates().count(),
                    x.all_objects().len(),
                    frames.len(),
                    meshes.len(),
                    x.ticks_per_second()
                );
                for m in &meshes {
                    println!(
                        "  mesh {:?} in {:?}: {} vertices, {} faces, {} skin weights",
                        m.name,
                        m.frame,
                        m.vertices.len(),
                        m.faces.len(),
                        m.skin_weights.len()
                    );
                }
                for s in &sets {
                    let keys: usize = s
                        .animations
                        .iter()
                        .flat_map(|a| &a.keys)
                        .map(|k| k.keys.len())
                        .sum();
                    let codes: std::collections::BTreeSet<u32> = s
                        .animations
                        .iter()
                        .flat_map(|a| &a.keys)
                        .map(|k| k.code)
                        .collect();
                    println!(
                        "  set {:?}: {} animations, {} keys, key types {:?}",
                        s.name,
                        s.animations.len(),
                        keys,
                        codes
                    );
                }
            }
        }
    }
}
