//! Cross-check against a real importer: Blender's BVH importer (which honours each joint's
//! Euler order) computed the world positions in tests/data/blender_*.csv with
//! tests/data/blender_fk.py (Blender 3.4.1, `rotate_mode='NATIVE'`, no axis conversion).
//! Our forward kinematics must agree. When Blender is installed (CI installs it), the writer's
//! output is also fed to it live.
//!
//! six_orders.bvh (hand-built by a short script, random values) has one joint per Euler order
//! and position channels on a non-root joint (`e`). Its OFFSET is zero on purpose: for
//! position channels Blender *replaces* the offset (missing axes become 0) while monocap-core
//! *adds* them to it (`Skeleton::world_transforms`); with a zero offset both agree, and the
//! adding convention itself is pinned by tests/hand_computed.rs.

mod common;

use monocap_core::Motion;
use std::path::{Path, PathBuf};

/// Blender computes in f32 and the script prints 6 decimals; positions here are below 60 units,
/// so f32 rounding through a 7-joint chain stays well under this.
const BLENDER_TOL: f64 = 2e-4;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// (frame, joint name, position) rows of a CSV written by blender_fk.py.
fn blender_rows(csv: &Path) -> Vec<(usize, String, [f64; 3])> {
    let text = std::fs::read_to_string(csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 5, "{l}");
            let n = |s: &str| s.parse::<f64>().unwrap();
            (
                f[0].parse().unwrap(),
                f[1].to_string(),
                [n(f[2]), n(f[3]), n(f[4])],
            )
        })
        .collect()
}

/// Compares every row with our FK; returns the worst distance.
fn compare(m: &Motion, rows: &[(usize, String, [f64; 3])], what: &str) -> f64 {
    let s = &m.skeleton;
    let mut worst = 0.0f64;
    for (frame, name, p) in rows {
        let j = s
            .find(name)
            .unwrap_or_else(|| panic!("{what}: no joint {name}"));
        let ours = s.world_positions(&m.frames[*frame])[j];
        let d = (ours - monocap_core::glam::DVec3::from_array(*p)).length();
        worst = worst.max(d);
        assert!(
            d < BLENDER_TOL,
            "{what}: frame {frame} {name}: ours {ours:?}, Blender {p:?}"
        );
    }
    worst
}

#[test]
fn six_orders_match_blender() {
    let m = monocap_bvh::read(&data("six_orders.bvh")).unwrap_or_else(|e| panic!("{e}"));
    let rows = blender_rows(&data("blender_six_orders.csv"));
    assert_eq!(rows.len(), 4 * 7);
    let worst = compare(&m, &rows, "six_orders.bvh");
    eprintln!("six_orders.bvh: worst distance to Blender {worst:.2e}");
}

#[test]
fn cmu_131_matches_blender() {
    let Some(dir) = monocap_testkit::shared_data("bvh") else {
        return;
    };
    let m = monocap_bvh::read(&dir.join("cmu_131_01.bvh")).unwrap_or_else(|e| panic!("{e}"));
    let rows = blender_rows(&data("blender_cmu_131_01.csv"));
    assert_eq!(rows.len(), 5 * 31);
    let worst = compare(&m, &rows, "cmu_131_01.bvh");
    eprintln!("cmu_131_01.bvh: worst distance to Blender {worst:.2e}");
}

#[test]
fn blender_reads_our_output_live() {
    if !monocap_testkit::have_tool("blender", "--version") {
        return;
    }
    // Re-write six_orders.bvh with our writer and let Blender read that file.
    let m = monocap_bvh::read(&data("six_orders.bvh")).unwrap();
    let dir = monocap_testkit::temp_dir();
    let bvh = dir.path().join("ours.bvh");
    let csv = dir.path().join("ours.csv");
    monocap_bvh::write_to(&bvh, &m).unwrap();
    monocap_testkit::blender::run_script(
        &data("blender_fk.py"),
        [bvh.as_os_str(), csv.as_os_str(), "0,1,2,3".as_ref()],
    );
    let rows = blender_rows(&csv);
    assert_eq!(rows.len(), 4 * 7);
    let worst = compare(&m, &rows, "ours.bvh");
    eprintln!("our writer's file in Blender: worst distance {worst:.2e}");
}
