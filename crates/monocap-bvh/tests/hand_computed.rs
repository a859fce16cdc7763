//! A tiny hand-written BVH whose world positions were worked out on paper: proves the channel
//! order convention (intrinsic product in CHANNELS order, column vectors) independently of the
//! code, plus the lenient layouts real files use.

mod common;

use monocap_core::glam::DVec3;

/// Close enough for values that are exact on paper (only sin/cos rounding remains).
const EXACT: f64 = 1e-12;

// Root at (10, 20, 30) turned by Zrotation 90 then Xrotation 90 (R = Rz(90)·Rx(90)).
// `arm` has offset (0, 1, 0) and a Zposition channel of 0.5; its rotation channels list
// Y, X, Z with Y = 90, X = 0, Z = 90 (local R = Ry(90)·Rz(90)); its End Site is (1, 0, 0).
//
// By hand, with Rx(90): y→z, z→−y; Rz(90): x→y, y→−x, z→z; Ry(90): x→−z, z→x, y→y:
//   R·(0,1,0)   = Rz·(0,0,1) = (0,0,1)      (the other order Rx·Rz would give (−1,0,0))
//   R·(0,0,0.5) = Rz·(0,−0.5,0) = (0.5,0,0)
//   arm origin  = (10,20,30) + (0,0,1) + (0.5,0,0) = (10.5, 20, 31)
//   arm local · (1,0,0) = Ry·Rz·x = Ry·y = (0,1,0)  (the other order Rz·Ry would give (0,0,−1))
//   end site    = arm origin + R·(0,1,0) = (10.5, 20, 32)
const TEXT: &str = "HIERARCHY
ROOT root
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT arm
  {
    OFFSET 0 1 0
    CHANNELS 4 Yrotation Xrotation Zposition Zrotation
    End Site
    {
      OFFSET 1 0 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.1
10 20 30 90 90 0 90 0 0.5 90
0 0 0 0 0 0 0 0 0 0
";

fn close(a: DVec3, b: DVec3) -> bool {
    (a - b).length() < EXACT
}

#[test]
fn world_positions_match_the_paper() {
    let m = monocap_bvh::parse(TEXT, "hand.bvh").unwrap_or_else(|e| panic!("{e}"));
    let s = &m.skeleton;
    assert_eq!(m.frames.len(), 2);
    let w = s.world_transforms(&m.frames[0]);
    assert!(
        close(w[0].position, DVec3::new(10.0, 20.0, 30.0)),
        "{:?}",
        w[0].position
    );
    assert!(
        close(w[1].position, DVec3::new(10.5, 20.0, 31.0)),
        "{:?}",
        w[1].position
    );
    let end = s.end_site_positions(&w)[0].1;
    assert!(close(end, DVec3::new(10.5, 20.0, 32.0)), "{end:?}");
    assert_eq!(m.frames[0].translations[1], DVec3::new(0.0, 0.0, 0.5));

    // Frame 1 is the rest pose: arm straight above the root, end site one unit along x.
    let w = s.world_transforms(&m.frames[1]);
    assert!(close(w[1].position, DVec3::new(0.0, 1.0, 0.0)));
    assert!(close(
        s.end_site_positions(&w)[0].1,
        DVec3::new(1.0, 1.0, 0.0)
    ));

    // And the same numbers survive the writer.
    let again = monocap_bvh::parse(&monocap_bvh::write(&m), "again.bvh").unwrap();
    common::assert_same_motion(&m, &again, "hand.bvh");
}

#[test]
fn lenient_layouts_read_the_same() {
    // CRLF, tabs, unindented CHANNELS and OFFSET (as in CMU 131), extra spaces, lower-case
    // keywords, labels with attached or spaced colons, braces on the name line, trailing
    // blank lines.
    let messy = "HIERARCHY\r\nROOT root {\r\n\tOFFSET   0 0 0\r\nCHANNELS 6 Xposition Yposition \
                 Zposition Zrotation Xrotation Yrotation   \r\n\tJOINT arm\r\n\t{\r\nOFFSET 0 1 0\r\n\
                 CHANNELS 4 Yrotation Xrotation Zposition Zrotation\n\t\tend site\t{ OFFSET 1 0 0 }\r\n\
                 \t}\r\n}\r\nMOTION\r\nFrames:    2\r\nFrame Time :0.1\r\n\t10 20 30 90\t90 0 90 0 \
                 0.5 90 \r\n0 0 0 0 0 0 0 0 0 0\r\n\r\n\r\n";
    let a = monocap_bvh::parse(TEXT, "hand.bvh").unwrap();
    let b = monocap_bvh::parse(messy, "messy.bvh").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a, b);
    let compact = TEXT
        .replace("Frames: 2", "Frames:2")
        .replace("Frame Time: 0.1", "Frame Time:0.1");
    assert_eq!(monocap_bvh::parse(&compact, "c.bvh").unwrap(), a);
}

#[test]
fn joint_names_with_spaces_and_no_channels() {
    let text = "HIERARCHY\nROOT my root\n{\nOFFSET 1 2 3\nCHANNELS 0\nJOINT left arm {\nOFFSET 0 0 1\n\
                CHANNELS 1 Zrotation\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.5\n90\n";
    let m = monocap_bvh::parse(text, "names.bvh").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.skeleton.joint(0).name, "my root");
    assert_eq!(m.skeleton.joint(1).name, "left arm");
    assert!(m.skeleton.joint(0).channels.is_empty());
    let w = m.skeleton.world_positions(&m.frames[0]);
    assert!(close(w[1], DVec3::new(1.0, 2.0, 4.0)));
    let again = monocap_bvh::parse(&monocap_bvh::write(&m), "again.bvh").unwrap();
    assert_eq!(again, m);
}

#[test]
fn fewer_rotation_channels_are_projected() {
    use monocap_core::rotation::{EulerOrder, angle_between, euler_to_quat};
    // A joint with only `Zrotation`: writing Rz(30°)·Rx(20°) keeps the 30° and loses the 20°
    // (the documented projection); a pure Rz comes back exactly.
    let text = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n}\nMOTION\nFrames: 2\n\
                Frame Time: 0.5\n0\n0\n";
    let mut m = monocap_bvh::parse(text, "z.bvh").unwrap();
    let (z, x) = (30f64.to_radians(), 20f64.to_radians());
    m.frames[0].rotations[0] = euler_to_quat(EulerOrder::Zxy, [z, x, 0.0]);
    m.frames[1].rotations[0] = euler_to_quat(EulerOrder::Zxy, [-z, 0.0, 0.0]);
    let out = monocap_bvh::write(&m);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(&lines[lines.len() - 2..], ["30", "-30"]);
    let back = monocap_bvh::parse(&out, "z2.bvh").unwrap();
    let rz = |a: f64| euler_to_quat(EulerOrder::Zxy, [a, 0.0, 0.0]);
    assert!(angle_between(back.frames[0].rotations[0], rz(z)) < 1e-12);
    assert!(angle_between(back.frames[1].rotations[0], m.frames[1].rotations[0]) < 1e-12);
}

#[test]
fn frame_time_is_written_exactly() {
    // Decision: the frame time is written in shortest round-trip form, so it comes back
    // bit-identical. (CMU's `.0083333` for 1/120 s is 4e-6 relative off: 4 ms after 1000 s.)
    let mut m = monocap_bvh::parse(TEXT, "hand.bvh").unwrap();
    for ft in [1.0 / 120.0, 1.0 / 30.0, 1.0 / 29.97, 0.0083333, 1e-5] {
        m.frame_time = ft;
        let back = monocap_bvh::parse(&monocap_bvh::write(&m), "ft.bvh").unwrap();
        assert_eq!(back.frame_time, ft);
    }
}

#[test]
fn write_to_replaces_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.bvh");
    let m = monocap_bvh::parse(TEXT, "hand.bvh").unwrap();
    std::fs::write(&path, "old contents").unwrap();
    monocap_bvh::write_to(&path, &m).unwrap();
    assert_eq!(
        monocap_bvh::read(&path).unwrap(),
        monocap_bvh::parse(&monocap_bvh::write(&m), "x").unwrap()
    );
    // Only the file itself is left in the folder: no temporary file stays behind.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, [std::ffi::OsString::from("out.bvh")]);
    // A folder that does not exist gives an error that names the path.
    let bad = dir.path().join("missing/out.bvh");
    let err = monocap_bvh::write_to(&bad, &m).unwrap_err();
    assert!(err.to_string().contains("missing/out.bvh"), "{err}");
    assert_eq!(err.line(), None);
    let err = monocap_bvh::read(&bad).unwrap_err();
    assert!(
        err.to_string()
            .starts_with(&format!("{}: cannot read", bad.display())),
        "{err}"
    );
}

#[test]
fn values_follow_channels_declaration_order() {
    // The root's CHANNELS line comes after its child's block, so the child's value is first on
    // the motion line: child Zrotation 90, then root Xposition 5.
    let text = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nJOINT c\n{\nOFFSET 1 0 0\nCHANNELS 1 Zrotation\n\
                End Site\n{\nOFFSET 1 0 0\n}\n}\nCHANNELS 1 Xposition\n}\nMOTION\nFrames: 1\n\
                Frame Time: 1\n90 5\n";
    let m = monocap_bvh::parse(text, "late.bvh").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.frames[0].translations[0], DVec3::new(5.0, 0.0, 0.0));
    let w = m.skeleton.world_transforms(&m.frames[0]);
    // Child at (6, 0, 0), turned 90° about z: its end site at (6, 1, 0).
    assert!(close(
        m.skeleton.end_site_positions(&w)[0].1,
        DVec3::new(6.0, 1.0, 0.0)
    ));
    let again = monocap_bvh::parse(&monocap_bvh::write(&m), "again.bvh").unwrap();
    assert_eq!(again, m);
}
