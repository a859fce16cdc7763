//! The real CMU files in ../shared/data/bvh: parse with hand-checked counts, round-trip through
//! the writer, and keep every bone length constant under forward kinematics.

mod common;

use common::assert_same_motion;
use monocap_core::Channel::*;
use monocap_core::Motion;
use monocap_testkit::shared_data;

/// Expectations read from the files with grep/awk (not from the parser):
/// `grep -c -E 'ROOT|JOINT'`, `grep -c 'End Site'`, `grep Frames`, `grep 'Frame Time'`, the
/// values per motion line (`awk '{print NF}'`), and the first three values of the first and
/// last motion lines (the root position).
struct Expect {
    file: &'static str,
    joints: usize,
    end_sites: usize,
    frames: usize,
    frame_time: f64,
    values_per_line: usize,
    first_root: [f64; 3],
    last_root: [f64; 3],
    /// Joints whose CHANNELS read `Zrotation Xrotation Yrotation` (the rest read ZYX).
    zxy_joints: &'static [&'static str],
}

const ARMS_ZXY: &[&str] = &[
    "LeftShoulder",
    "LeftElbow",
    "LeftWrist",
    "lhand",
    "LFingers",
    "LThumb",
    "RightShoulder",
    "RightElbow",
    "RightWrist",
    "rhand",
    "RFingers",
    "RThumb",
];

const FILES: [Expect; 4] = [
    Expect {
        file: "cmu_01_01.bvh",
        joints: 31,
        end_sites: 7,
        frames: 2752,
        frame_time: 0.0083333,
        values_per_line: 96,
        first_root: [9.3722, 17.8693, -17.3198],
        last_root: [8.8787, 17.8124, 38.5426],
        zxy_joints: &[],
    },
    Expect {
        file: "cmu_01_03.bvh",
        joints: 31,
        end_sites: 7,
        frames: 4511,
        frame_time: 0.0083333,
        values_per_line: 96,
        first_root: [-0.8085, 17.8049, 18.3516],
        last_root: [-6.7526, 17.7515, 12.6285],
        zxy_joints: &[],
    },
    Expect {
        file: "cmu_131_01.bvh",
        joints: 31,
        end_sites: 7,
        frames: 994,
        frame_time: 0.0083333,
        values_per_line: 96,
        first_root: [5.2300, 16.9002, -33.8986],
        last_root: [2.2348, 16.0803, 11.9624],
        zxy_joints: ARMS_ZXY,
    },
    Expect {
        file: "cmu_131_02.bvh",
        joints: 31,
        end_sites: 7,
        frames: 1247,
        frame_time: 0.0083333,
        values_per_line: 96,
        first_root: [4.8105, 17.0973, -20.3817],
        last_root: [4.4944, 16.8827, 9.3666],
        zxy_joints: ARMS_ZXY,
    },
];

fn load(e: &Expect) -> Option<Motion> {
    let dir = shared_data("bvh")?;
    Some(monocap_bvh::read(&dir.join(e.file)).unwrap_or_else(|err| panic!("{err}")))
}

#[test]
fn shared_files_parse_with_hand_checked_counts() {
    let Some(dir) = shared_data("bvh") else {
        return;
    };
    // Every .bvh in the folder must be covered by the table, so a new file cannot slip by.
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .expect("read the data folder")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".bvh"))
        .collect();
    names.sort();
    let mut table: Vec<&str> = FILES.iter().map(|e| e.file).collect();
    table.sort();
    assert_eq!(names, table);

    for e in &FILES {
        let m = load(e).expect("folder present");
        let s = &m.skeleton;
        assert_eq!(s.len(), e.joints, "{}", e.file);
        let ends = s.joints().iter().filter(|j| j.end_site.is_some()).count();
        assert_eq!(ends, e.end_sites, "{}", e.file);
        assert_eq!(m.frames.len(), e.frames, "{}", e.file);
        assert_eq!(m.frame_time, e.frame_time, "{}", e.file);
        assert_eq!(s.channel_count(), e.values_per_line, "{}", e.file);
        assert_eq!(s.joint(0).name, "Hips");
        assert_eq!(
            s.joint(0).channels,
            [
                Xposition, Yposition, Zposition, Zrotation, Yrotation, Xrotation
            ]
        );
        for j in &s.joints()[1..] {
            let want = if e.zxy_joints.contains(&j.name.as_str()) {
                [Zrotation, Xrotation, Yrotation]
            } else {
                [Zrotation, Yrotation, Xrotation]
            };
            assert_eq!(j.channels, want, "{} joint {}", e.file, j.name);
        }
        let first = m.frames[0].translations[0];
        let last = m.frames[e.frames - 1].translations[0];
        for k in 0..3 {
            assert_eq!(first[k], e.first_root[k], "{}", e.file);
            assert_eq!(last[k], e.last_root[k], "{}", e.file);
        }
        for p in &m.frames {
            assert!(p.rotations.iter().all(|q| (q.length() - 1.0).abs() < 1e-12));
            // Only the root has position channels.
            assert!(
                p.translations[1..]
                    .iter()
                    .all(|t| *t == monocap_core::glam::DVec3::ZERO)
            );
        }
    }
}

#[test]
fn first_joints_of_cmu_01_01_match_the_text() {
    // Lines 2-13 of cmu_01_01.bvh: Hips, LHipJoint (offset 0 0 0), LeftUpLeg
    // (OFFSET 1.36306 -1.79463 0.83929), and the first End Site (line 28: 0 -0 1.18966 under
    // LeftToeBase).
    let Some(m) = load(&FILES[0]) else { return };
    let s = &m.skeleton;
    assert_eq!(s.joint(1).name, "LHipJoint");
    assert_eq!(s.joint(1).parent, Some(0));
    assert_eq!(s.joint(2).name, "LeftUpLeg");
    assert_eq!(s.joint(2).parent, Some(1));
    assert_eq!(s.joint(2).offset.to_array(), [1.36306, -1.79463, 0.83929]);
    let toe = s.find("LeftToeBase").expect("LeftToeBase");
    assert_eq!(
        s.joint(toe).end_site.map(|e| e.to_array()),
        Some([0.0, 0.0, 1.18966])
    );
    assert_eq!(
        s.find("RHipJoint").map(|j| s.joint(j).parent),
        Some(Some(0))
    );
}

#[test]
fn shared_files_round_trip() {
    for e in &FILES {
        let Some(m) = load(e) else { return };
        let text = monocap_bvh::write(&m);
        let again =
            monocap_bvh::parse(&text, "rewritten.bvh").unwrap_or_else(|err| panic!("{err}"));
        let (deg, pos) = assert_same_motion(&m, &again, e.file);
        eprintln!(
            "{}: round trip worst rotation {deg:.2e}°, position {pos:.2e}",
            e.file
        );
    }
}

#[test]
fn bone_lengths_are_constant() {
    /// Distances are compared to |offset| within this relative error (plus the same amount of
    /// the skeleton's scale for zero-length bones): FK in f64 adds only rounding noise.
    const REL_TOL: f64 = 1e-9;
    for e in &FILES {
        let Some(m) = load(e) else { return };
        let s = &m.skeleton;
        let scale = s
            .joints()
            .iter()
            .map(|j| j.offset.length())
            .fold(0.0, f64::max);
        let mut checked = 0usize;
        for pose in &m.frames {
            let w = s.world_transforms(pose);
            for (i, j) in s.joints().iter().enumerate() {
                let Some(p) = j.parent else { continue };
                let d = (w[i].position - w[p].position).length();
                let want = j.offset.length();
                assert!(
                    (d - want).abs() <= REL_TOL * want.max(scale * 1e-3),
                    "{}: bone {}→{} is {d}, offset {want}",
                    e.file,
                    s.joint(p).name,
                    j.name
                );
                checked += 1;
            }
            for (i, end) in s.end_site_positions(&w) {
                let d = (end - w[i].position).length();
                let want = s.joint(i).end_site.map_or(0.0, |e| e.length());
                assert!((d - want).abs() <= REL_TOL * want.max(scale * 1e-3));
                checked += 1;
            }
        }
        assert_eq!(checked, e.frames * (e.joints - 1 + e.end_sites));
    }
}
