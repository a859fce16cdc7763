//! A capture's outputs load in real importers. One render of the bundled walk (2 s, Y4M) is
//! encoded to H.264 MP4 with the ffmpeg CLI and captured once with the built binary; then:
//! assimp loads take.x, take.bvh and take.glb with the take's joints plus what assimp adds and
//! one animation as long as the take; the Khronos glTF validator finds no error in take.glb;
//! Blender's importers give every joint the world rotation monocap's own FK of take.bvh gives
//! it; and `monocap apply` onto a real character (assimp's BCN_Epileptic.X) keeps that file's
//! meshes and bones and adds one animation. Tools and shared data come through monocap-testkit:
//! skipped with a note when absent, a failure under MONOCAP_REQUIRE_TOOLS=1.

use monocap_core::Motion;
use monocap_core::glam::DQuat;
use monocap_core::rotation::angle_between;
use monocap_testkit::{assimp, blender, gltf_validator, have_tool, run};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Seconds of the walk rendered: long enough for real motion, short for CI's two cores.
const CLIP_SECONDS: &str = "2";
/// The issue's tolerance for world rotations read back from Blender.
const ROTATION_TOL_DEG: f64 = 0.5;
/// Relative tolerance on durations: assimp's dump prints 7 significant digits and glTF key
/// times are f32.
const DURATION_REL_TOL: f64 = 1e-5;
/// A walk must turn some joint at least this far from rest in the frames checked, or the
/// Blender comparison would prove little.
const MIN_LARGEST_ROTATION_DEG: f64 = 10.0;
/// World rotations between take.glb's keys: the per-joint key tolerance (0.5°) adds up along a
/// chain; a cubic file Blender plays without its tangents is off by 10° and more.
const BETWEEN_KEYS_TOL_DEG: f64 = 1.5;
/// `monocap capture` exit code for "written, but the take needs correction" (see cli.rs).
const EXIT_NEEDS_CORRECTION: i32 = 3;

/// The one capture every test here reads.
struct Take {
    /// The take folder (take.x, take.bvh, take.glb, …).
    dir: PathBuf,
    /// take.bvh read back with monocap's reader: the reference skeleton and motion.
    motion: Motion,
}

fn monocap(args: &[&Path]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_monocap"))
        .args(args)
        .output()
        .expect("run monocap")
}

fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Renders, encodes and captures once per test process; `None` when ffmpeg is absent.
fn take() -> Option<&'static Take> {
    static TAKE: OnceLock<Option<Take>> = OnceLock::new();
    TAKE.get_or_init(|| {
        if !have_tool("ffmpeg", "-version") {
            return None;
        }
        let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("importers");
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap_or_else(|e| panic!("{}: {e}", root.display()));
        let render = root.join("R");
        let take = root.join("T");
        let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample_walk.bvh");
        let o = Command::new(env!("CARGO_BIN_EXE_monocap"))
            .arg("--quiet")
            .arg("synth")
            .arg(&sample)
            .arg("--out")
            .arg(&render)
            .args(["--no-png", "--start", "0.2", "--duration", CLIP_SECONDS])
            .output()
            .expect("run monocap synth");
        assert!(o.status.success(), "{}", text(&o));
        let mp4 = render.join("video.mp4");
        run(Command::new("ffmpeg")
            .args(["-loglevel", "error", "-y", "-i"])
            .arg(render.join("video.y4m"))
            .args(["-c:v", "libx264", "-pix_fmt", "yuv420p"])
            .arg(&mp4));
        let o = monocap(&[
            Path::new("--quiet"),
            Path::new("capture"),
            &mp4,
            Path::new("--out"),
            &take,
        ]);
        assert!(
            matches!(o.status.code(), Some(0) | Some(EXIT_NEEDS_CORRECTION)),
            "capture: {}",
            text(&o)
        );
        let motion = monocap_bvh::read(&take.join("take.bvh")).unwrap_or_else(|e| panic!("{e}"));
        assert!(motion.frames.len() > 1, "a take of several frames");
        Some(Take { dir: take, motion })
    })
    .as_ref()
}

fn assert_duration(what: &str, got_s: f64, m: &Motion) {
    // assimp reports the last key's time: (frames − 1) / fps.
    let expected = m.duration();
    let rel = (got_s - expected).abs() / expected;
    assert!(
        rel < DURATION_REL_TOL,
        "{what}: assimp duration {got_s} s, expected {} frames at {} fps = {expected} s",
        m.frames.len(),
        m.fps()
    );
}

#[test]
fn assimp_loads_take_x_bvh_and_glb() {
    let Some(t) = take() else { return };
    if !have_tool("assimp", "version") {
        return;
    }
    let m = &t.motion;
    let n = m.skeleton.len();
    let ends: Vec<String> = m
        .skeleton
        .joints()
        .iter()
        .filter(|j| j.end_site.is_some())
        .map(|j| format!("EndSite_{}", j.name))
        .collect();
    for (file, extra) in [
        // .x: the scene frame "<take>_scene" above the joints, and the body mesh's frame.
        ("take.x", 2),
        // BVH: assimp makes a node per joint and one "EndSite_<joint>" per End Site.
        ("take.bvh", ends.len()),
        // glTF: the skinned mesh's node, and the "ROOT" assimp adds above two root nodes.
        ("take.glb", 2),
    ] {
        let v = assimp::view(&t.dir.join(file));
        eprintln!("{file}: assimp info:\n{}", v.info.text);
        assert_eq!(v.nodes, n + extra, "{file}: nodes");
        assert_eq!(v.node_names.len(), n + extra, "{file}: dumped nodes");
        for j in m.skeleton.joints() {
            assert!(v.node_names.contains(&j.name), "{file}: no node {}", j.name);
        }
        match file {
            "take.bvh" => {
                for e in &ends {
                    assert!(v.node_names.contains(e), "{file}: no node {e}");
                }
            }
            "take.glb" => assert_eq!(v.node_names[0], "ROOT"),
            _ => assert!(v.node_names[0].ends_with("_scene"), "{:?}", v.node_names),
        }
        assert_eq!(v.animations, 1, "{file}: animations");
        // assimp merges a joint's tracks into one channel per animated node.
        assert_eq!(v.channels, n, "{file}: channels");
        assert_duration(file, v.duration_s(), m);
    }
}

#[test]
fn gltf_validator_finds_no_error_in_take_glb() {
    let Some(t) = take() else { return };
    let Some(report) = gltf_validator::validate(&t.dir.join("take.glb")) else {
        return;
    };
    gltf_validator::print_summary(&report, "take.glb");
    let issues = &report["issues"];
    assert_eq!(issues["numErrors"], 0, "{:#}", issues["messages"]);
    assert_eq!(report["info"]["animationCount"], 1);
}

/// Frames at which take.glb has a rotation key, per joint name (read with the gltf crate).
/// take.glb (LINEAR, the default) keeps only the key frames the split reduction chose (within
/// the take's key tolerance); between keys an importer interpolates, so only keyed values are
/// exact, and the rows between keys are within the tolerance along the chain.
fn glb_rotation_keys(file: &Path, fps: f64) -> HashMap<String, HashSet<usize>> {
    let g = gltf::Gltf::open(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let blob = g.blob.as_deref().expect("a BIN chunk");
    let anim = g.document.animations().next().expect("an animation");
    let mut keys: HashMap<String, HashSet<usize>> = HashMap::new();
    for ch in anim.channels() {
        if ch.target().property() != gltf::animation::Property::Rotation {
            continue;
        }
        let name = ch.target().node().name().unwrap_or_default().to_string();
        let times = ch.reader(|_| Some(blob)).read_inputs().expect("key times");
        keys.entry(name)
            .or_default()
            .extend(times.map(|t| (f64::from(t) * fps).round() as usize));
    }
    keys
}

/// Blender's world rotation of every joint at a few frames against monocap's FK of take.bvh.
/// For take.glb a row is exact only where the joint and all its ancestors have a key at that
/// frame; those rows must agree within the tolerance, the others (interpolated by Blender
/// between reduced keys) are reported. Returns (exact rows, worst exact, worst interpolated).
fn blender_matches_fk(kind: &str) -> Option<(usize, f64, f64)> {
    let t = take()?;
    if !have_tool("blender", "--version") {
        return None;
    }
    let m = &t.motion;
    let s = &m.skeleton;
    let last = m.frames.len() - 1;
    let fps = m.fps().round();
    assert!((m.fps() - fps).abs() < 1e-6, "an integer frame rate");
    let file = t.dir.join(format!("take.{kind}"));
    // Whether joint j's world rotation at frame f is stored exactly in the file.
    let exact: Box<dyn Fn(usize, usize) -> bool> = if kind == "glb" {
        let keys = glb_rotation_keys(&file, fps);
        Box::new(move |j: usize, f: usize| {
            let mut k = Some(j);
            while let Some(i) = k {
                if !keys
                    .get(&s.joint(i).name)
                    .is_some_and(|set| set.contains(&f))
                {
                    return false;
                }
                k = s.joint(i).parent;
            }
            true
        })
    } else {
        Box::new(|_, _| true)
    };
    // The ends, and in each half of the take the inner frame where the most joints are exact
    // (ties: the one nearest the middle of that half).
    let best = |range: std::ops::Range<usize>| {
        let mid = (range.start + range.end) / 2;
        range
            .max_by_key(|&f| {
                let n = (0..s.len()).filter(|&j| exact(j, f)).count();
                (n, std::cmp::Reverse(f.abs_diff(mid)))
            })
            .unwrap_or(0)
    };
    let frames = [0, best(1..last / 2), best(last / 2..last), last];
    let rows = blender::pose(kind, &file, &frames, fps as u32);
    assert_eq!(
        rows.len(),
        s.len() * frames.len(),
        "{kind}: one row per joint and frame"
    );
    // Both importers turn the files' +Y up into Blender's +Z up: +90° about x.
    let a = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
    let (mut n_exact, mut worst_exact, mut worst_between, mut largest) =
        (0, 0.0f64, 0.0f64, 0.0f64);
    for r in &rows {
        let j = s
            .find(&r.bone)
            .unwrap_or_else(|| panic!("{kind}: Blender bone {} is no joint", r.bone));
        let w = s.world_transforms(&m.frames[r.frame])[j];
        let expected = a * w.rotation * a.inverse();
        let deg = angle_between(expected, r.rotation).to_degrees();
        if !exact(j, r.frame) {
            worst_between = worst_between.max(deg);
            continue;
        }
        n_exact += 1;
        worst_exact = worst_exact.max(deg);
        largest = largest.max(angle_between(w.rotation, DQuat::IDENTITY).to_degrees());
        assert!(
            deg < ROTATION_TOL_DEG,
            "take.{kind} in Blender: frame {} {}: rotation off by {deg}°",
            r.frame,
            r.bone
        );
    }
    eprintln!(
        "take.{kind} in Blender: {} joints × frames {frames:?}: {n_exact} keyed rows, worst \
         {worst_exact:.2e}°; {} rows between keys, worst {worst_between:.2}°; largest world \
         rotation checked {largest:.1}°",
        s.len(),
        rows.len() - n_exact
    );
    // Most rows must be exact checks, on a take that really moves.
    assert!(2 * n_exact > rows.len(), "{kind}: too few keyed rows");
    // Between keys Blender slerps like monocap's reduction did: each joint stays within the
    // 0.5° key tolerance, and a world rotation sums that along its chain (0.43° measured).
    assert!(
        worst_between < BETWEEN_KEYS_TOL_DEG,
        "take.{kind} in Blender: {worst_between}° between keys"
    );
    assert!(largest > MIN_LARGEST_ROTATION_DEG, "the take hardly moves");
    Some((n_exact, worst_exact, worst_between))
}

#[test]
fn blender_imports_take_bvh_with_monocaps_world_rotations() {
    blender_matches_fk("bvh");
}

#[test]
fn blender_imports_take_glb_with_monocaps_world_rotations() {
    blender_matches_fk("glb");
}

#[test]
fn assimp_loads_the_take_applied_to_a_real_character() {
    let Some(t) = take() else { return };
    let Some(x) = monocap_testkit::shared_data("x") else {
        return;
    };
    if !have_tool("assimp", "version") {
        return;
    }
    let character = x.join("BCN_Epileptic.X");
    let out = t.dir.join("bcn.x");
    let o = monocap(&[
        Path::new("--quiet"),
        Path::new("apply"),
        &t.dir,
        Path::new("--character"),
        &character,
        Path::new("--out"),
        &out,
    ]);
    assert!(o.status.success(), "apply: {}", text(&o));
    let before = assimp::view(&character);
    let after = assimp::view(&out);
    eprintln!("bcn.x: assimp info:\n{}", after.info.text);
    assert_eq!(after.meshes, before.meshes, "meshes");
    assert_eq!(after.bones, before.bones, "bones");
    assert_eq!(after.nodes, before.nodes, "nodes");
    assert_eq!(
        after.animations,
        before.animations + 1,
        "one more animation"
    );
    // The added animation is the last one and lasts as long as the take.
    let added = after.dump.animations.last().expect("an animation");
    assert_duration("bcn.x", added.duration_s(), &t.motion);
}
