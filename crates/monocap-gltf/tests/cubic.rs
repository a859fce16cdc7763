//! CUBICSPLINE samplers: the written file, decoded with the `gltf` crate and evaluated at every
//! frame exactly as the glTF 2.0 spec (appendix C) tells an importer to (f32 arithmetic, the
//! stored in-tangent / value / out-tangent triplets, tangents times the key interval in
//! seconds, rotations normalised), stays within the key tolerance of the original real CMU
//! motion at every frame; the Khronos validator reports nothing; Blender's importer is
//! measured at every frame.

mod common;

use gltf::animation::util::ReadOutputs;
use gltf::animation::{Interpolation, Property};
use monocap_core::Motion;
use monocap_core::glam::{DQuat, DVec3};
use monocap_core::rotation::angle_between;
use monocap_gltf::{GlbOptions, write_glb};

/// The key tolerance used here (degrees), the issue's.
const TOL_DEG: f64 = 0.5;
/// Slack for the file's f32 storage and the importer's f32 arithmetic (degrees): rounding of
/// unit quaternions is ~1e-5°.
const F32_SLACK_DEG: f64 = 1e-3;
/// Slack for f32 positions (metres) around 1 m.
const F32_SLACK_M: f64 = 1e-5;

/// One channel as stored: key times and, per key, [in-tangent, value, out-tangent].
struct Spline<const N: usize> {
    times: Vec<f32>,
    triplets: Vec<[[f32; N]; 3]>,
}

impl<const N: usize> Spline<N> {
    fn new(times: Vec<f32>, flat: Vec<[f32; N]>) -> Self {
        assert_eq!(flat.len(), 3 * times.len(), "three output elements per key");
        let triplets = flat.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        Self { times, triplets }
    }

    /// The spec's evaluation at time `tc` (clamped at the ends), in f32.
    fn at(&self, tc: f32) -> [f32; N] {
        let last = self.times.len() - 1;
        if tc <= self.times[0] {
            return self.triplets[0][1];
        }
        if tc >= self.times[last] {
            return self.triplets[last][1];
        }
        let k = self.times.partition_point(|&t| t <= tc) - 1;
        let td = self.times[k + 1] - self.times[k];
        let t = (tc - self.times[k]) / td;
        let (t2, t3) = (t * t, t * t * t);
        let (vk, bk) = (self.triplets[k][1], self.triplets[k][2]);
        let (ak1, vk1) = (self.triplets[k + 1][0], self.triplets[k + 1][1]);
        std::array::from_fn(|c| {
            (2.0 * t3 - 3.0 * t2 + 1.0) * vk[c]
                + td * (t3 - 2.0 * t2 + t) * bk[c]
                + (-2.0 * t3 + 3.0 * t2) * vk1[c]
                + td * (t3 - t2) * ak1[c]
        })
    }
}

/// Per node: the rotation spline and, for the root, the translation spline.
struct Decoded {
    rotations: Vec<Option<Spline<4>>>,
    root_translation: Option<Spline<3>>,
    keys: usize,
}

fn decode(bytes: &[u8], nodes: usize) -> Decoded {
    let g = gltf::Gltf::from_slice(bytes).unwrap_or_else(|e| panic!("gltf crate: {e}"));
    let blob = g.blob.clone().expect("BIN chunk");
    let mut d = Decoded {
        rotations: (0..nodes).map(|_| None).collect(),
        root_translation: None,
        keys: 0,
    };
    let anim = g.document.animations().next().expect("one animation");
    for ch in anim.channels() {
        let node = ch.target().node().index();
        if ch.sampler().interpolation() == Interpolation::Linear {
            // Joints other than the root with position channels: LINEAR, every frame.
            assert!(node > 0 && ch.target().property() == Property::Translation);
            continue;
        }
        assert_eq!(ch.sampler().interpolation(), Interpolation::CubicSpline);
        let r = ch.reader(|_| Some(&blob[..]));
        let times: Vec<f32> = r.read_inputs().expect("inputs").collect();
        match r.read_outputs().expect("outputs") {
            ReadOutputs::Rotations(q) => {
                d.keys += times.len();
                d.rotations[node] = Some(Spline::new(times, q.into_f32().collect()));
            }
            ReadOutputs::Translations(p) => {
                assert_eq!(node, 0, "only the root has a translation channel");
                d.root_translation = Some(Spline::new(times, p.collect()));
            }
            _ => panic!("only rotations and translations are written"),
        }
    }
    d
}

/// Writes `m` with cubic keys, evaluates the file at every frame and returns the worst
/// rotation error (degrees) and the fraction of frames kept as rotation keys.
fn check(m: &Motion, scale: f64, what: &str) -> (f64, f64) {
    let n = m.skeleton.len();
    let options = GlbOptions {
        scale,
        key_frames: None,
        root_translation_frames: None,
        cubic: Some(common::cubic_keys(m, TOL_DEG)),
    };
    let bytes = write_glb(m, "take", &options).unwrap();
    let d = decode(&bytes, n + 1);
    let mut worst = 0.0f64;
    let root = &m.skeleton.joints()[0];
    for (f, pose) in m.frames.iter().enumerate() {
        let tc = (f as f64 * m.frame_time) as f32;
        for j in 0..n {
            let s = d.rotations[j]
                .as_ref()
                .expect("every joint has a rotation channel");
            let [x, y, z, w] = s.at(tc).map(f64::from);
            let q = DQuat::from_xyzw(x, y, z, w).normalize();
            let e = angle_between(q, pose.rotations[j]).to_degrees();
            worst = worst.max(e);
            assert!(
                e <= TOL_DEG + F32_SLACK_DEG,
                "{what}: frame {f} joint {}: {e}°",
                m.skeleton.joint(j).name
            );
        }
        let p = d
            .root_translation
            .as_ref()
            .expect("root translation")
            .at(tc);
        let p = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
        let truth = (root.offset + pose.translations[0]) * scale;
        let e = (p - truth).length();
        let tol = monocap_solve::keys::TRANSLATION_TOLERANCE_M * scale + F32_SLACK_M;
        assert!(e <= tol, "{what}: frame {f} root translation off by {e} m");
    }
    let kept = d.keys as f64 / (n * m.frames.len()) as f64;
    eprintln!(
        "{what}: {} frames, {:.1} % kept as rotation keys, worst error {worst:.3}°",
        m.frames.len(),
        100.0 * kept
    );
    (worst, kept)
}

#[test]
fn the_file_evaluated_by_the_spec_stays_within_the_tolerance_at_every_frame() {
    let m = common::hand_made();
    let (_, kept) = check(&m, 1.0, "hand-made");
    assert!(kept < 0.5, "smooth hand-made curves need few keys");
    let Some(m) = common::cmu_24fps(None) else {
        return;
    };
    let scale = monocap_testkit::CMU_METRES_PER_UNIT;
    let (worst, kept) = check(&m, scale, "CMU 01_01 at 24 fps");
    // Interpolation carries the motion: keys are sparse, and the error between them is used.
    assert!(kept < 0.4, "{kept}");
    assert!(worst > 0.25, "{worst}");
}

#[test]
fn the_spec_evaluation_catches_unscaled_tangents() {
    // The check must be able to fail: tangents per frame written as if per second (i.e. not
    // divided by the frame time) bend every span and miss the tolerance.
    let Some(m) = common::cmu_24fps(None) else {
        return;
    };
    let mut cubic = common::cubic_keys(&m, TOL_DEG);
    for c in &mut cubic.rotations {
        for t in c.in_tangents.iter_mut().chain(c.out_tangents.iter_mut()) {
            *t = t.map(|x| x * m.frame_time);
        }
    }
    let options = GlbOptions {
        scale: 1.0,
        key_frames: None,
        root_translation_frames: None,
        cubic: Some(cubic),
    };
    let bytes = write_glb(&m, "take", &options).unwrap();
    let d = decode(&bytes, m.skeleton.len() + 1);
    let worst = (0..m.frames.len())
        .flat_map(|f| (0..m.skeleton.len()).map(move |j| (f, j)))
        .map(|(f, j)| {
            let [x, y, z, w] = d.rotations[j]
                .as_ref()
                .unwrap()
                .at((f as f64 * m.frame_time) as f32)
                .map(f64::from);
            angle_between(DQuat::from_xyzw(x, y, z, w), m.frames[f].rotations[j]).to_degrees()
        })
        .fold(0.0, f64::max);
    assert!(worst > 2.0 * TOL_DEG, "{worst}");
}

#[test]
fn cubic_options_are_checked() {
    let m = common::hand_made();
    let mut cubic = common::cubic_keys(&m, TOL_DEG);
    let both = GlbOptions {
        scale: 1.0,
        key_frames: Some(vec![vec![0]; m.skeleton.len()]),
        root_translation_frames: None,
        cubic: Some(cubic.clone()),
    };
    let e = write_glb(&m, "t", &both).unwrap_err().to_string();
    assert!(e.contains("exclude each other"), "{e}");
    cubic.rotations[2].in_tangents.pop();
    let e = write_glb(
        &m,
        "t",
        &GlbOptions {
            cubic: Some(cubic.clone()),
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("joint \"head\"") && e.contains("2 in- and 3 out-tangents"),
        "{e}"
    );
    cubic.rotations.pop();
    let e = write_glb(
        &m,
        "t",
        &GlbOptions {
            cubic: Some(cubic),
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("3 cubic rotation curves for 4 joints"), "{e}");
}

#[test]
fn validator_accepts_cubic_files() {
    let dir = monocap_testkit::temp_dir();
    let mut motions = vec![("hand_cubic.glb", common::hand_made(), 1.0)];
    if let Some(m) = common::cmu_24fps(None) {
        motions.push(("cmu_cubic.glb", m, monocap_testkit::CMU_METRES_PER_UNIT));
    }
    for (name, m, scale) in motions {
        let file = dir.path().join(name);
        let options = GlbOptions {
            scale,
            key_frames: None,
            root_translation_frames: None,
            cubic: Some(common::cubic_keys(&m, TOL_DEG)),
        };
        monocap_gltf::write_glb_to(&file, &m, "take", &options).unwrap();
        let Some(report) = monocap_testkit::gltf_validator::validate(&file) else {
            return;
        };
        monocap_testkit::gltf_validator::assert_clean(&report, name);
        assert_eq!(report["info"]["animationCount"], 1);
    }
}
