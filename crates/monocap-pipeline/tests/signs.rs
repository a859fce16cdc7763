//! The depth-sign runs a take lists come with the lines that flip them: pasted into a
//! sign-fixes file and re-run, each listed run takes the other sign, and the take keeps the
//! file (the three-quarter `occlusion` walk, whose far arm and stepping legs the solve is
//! unsure of in places).

mod common;

use common::run;
use monocap_pipeline::CaptureConfig;
use monocap_synth::Renderer;

/// The depth angle (degrees, + toward the camera) per frame of the limb ending at `child`, from
/// angles.csv.
fn depth_angles(take: &std::path::Path, child: &str) -> Vec<f64> {
    std::fs::read_to_string(take.join("angles.csv"))
        .unwrap()
        .lines()
        .filter(|l| l.split(',').nth(3) == Some(child))
        .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap())
        .collect()
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_listed_sign_runs_flip_with_their_own_lines() {
    let Some(bvh) = monocap_testkit::shared_data("bvh") else {
        return;
    };
    let scene = monocap_synth::scenes::scene("occlusion", "full12", &bvh).unwrap();
    let r = Renderer::new(&scene.motion, scene.config).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let render = tmp.path().join("render");
    common::render_y4m(&r, &render);
    let take = tmp.path().join("take");
    let mut cfg = CaptureConfig::new(render.join("video.y4m"), take.clone());
    let first = run(&cfg);
    let runs = first.stages["solve"]["low_confidence_runs"]
        .as_array()
        .unwrap()
        .clone();
    let sign_runs: Vec<&serde_json::Value> =
        runs.iter().filter(|r| r["reason"] == "sign").collect();
    assert!(!sign_runs.is_empty(), "no sign run listed: {runs:?}");
    // Every sign run carries its flip lines, for its own limb and frames; no other run does.
    for run in &runs {
        let lines = run["flip"].as_array();
        if run["reason"] != "sign" {
            assert!(lines.is_none(), "{run}");
            continue;
        }
        let lines = lines.unwrap();
        assert!(!lines.is_empty(), "{run}");
        let text = lines
            .iter()
            .map(|l| l.as_str().unwrap().to_string())
            .collect::<Vec<_>>()
            .join("\n");
        let fixes = monocap_solve::signfix::parse_sign_fixes(&text, "flip").unwrap();
        let (a, b) = (
            run["first_frame"].as_u64().unwrap() as usize,
            run["last_frame"].as_u64().unwrap() as usize,
        );
        assert_eq!(fixes.first().unwrap().first_frame, a, "{run}");
        assert_eq!(fixes.last().unwrap().last_frame, b, "{run}");
        assert!(fixes.iter().all(|f| f.limb == run["name"]), "{run}");
    }
    // The longest sign run of a limb of the arms or legs (not a link between the body's trees,
    // such as hip to shoulder, whose sign only says how the torso leans), flipped by pasting
    // its lines.
    let chosen = sign_runs
        .iter()
        .filter(|r| {
            let name = r["name"].as_str().unwrap();
            ["_hand", "_elbow", "_knee", "_foot"]
                .iter()
                .any(|end| name.ends_with(end))
        })
        .max_by_key(|r| r["last_frame"].as_u64().unwrap() - r["first_frame"].as_u64().unwrap())
        .unwrap_or_else(|| panic!("no arm or leg among the sign runs: {sign_runs:#?}"));
    let child = chosen["name"]
        .as_str()
        .unwrap()
        .split('-')
        .nth(1)
        .unwrap()
        .to_string();
    let before = depth_angles(&take, &child);
    let lines: Vec<String> = chosen["flip"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap().to_string())
        .collect();
    let file = tmp.path().join("flip.csv");
    let text = lines.join("\n");
    std::fs::write(&file, &text).unwrap();
    cfg.signs = Some(file);
    let second = run(&cfg);
    assert_eq!(second.stages["solve"]["sign_fixes"], lines.len());
    let after = depth_angles(&take, &child);
    let (a, b) = (
        chosen["first_frame"].as_u64().unwrap() as usize,
        chosen["last_frame"].as_u64().unwrap() as usize,
    );
    // The run's frames out of the image plane swing toward the other side. (Under perspective
    // the two solutions of an off-centre limb are not mirror images in the depth angle: both
    // can lean the same way, and where they are close the refinement's smooth depths keep the
    // flipped frames near their neighbours; so the test is that every such frame moves toward
    // the other side, and most by more than 10°. The left forearm's run over frames 62–99 of
    // the occlusion walk: 30 of 34 by more than 10°, the other four by 3–10°; since the floor
    // is fitted to seen stances that run is no longer listed, and the left thigh's over
    // frames 30–43 is chosen: 14 of 14 by more than 10°.)
    let mut swung = 0;
    let mut toward = 0;
    let mut out_of_plane = 0;
    for t in a..=b {
        if before[t].abs() > 10.0 {
            out_of_plane += 1;
            let moved = (after[t] - before[t]) * before[t].signum();
            toward += usize::from(moved < -2.0);
            swung += usize::from(moved < -10.0);
        }
    }
    assert!(out_of_plane > 0, "the run never leaves the image plane");
    eprintln!(
        "{child} {a}..={b}: {swung} of {out_of_plane} frames out of the plane swung > 10°, {toward} toward"
    );
    let what = format!("{child} {a}..={b}: {before:?} → {after:?}");
    assert_eq!(toward, out_of_plane, "{what}");
    assert!(
        5 * swung >= 4 * out_of_plane,
        "{swung} of {out_of_plane}: {what}"
    );
    assert_eq!(
        std::fs::read_to_string(take.join("signs.csv")).unwrap(),
        text
    );
    // A forced sign is no longer in doubt: the flipped run is not listed again.
    let listed = second.stages["solve"]["low_confidence_runs"]
        .as_array()
        .unwrap()
        .iter()
        .any(|r| {
            r["reason"] == "sign"
                && r["name"] == chosen["name"]
                && r["first_frame"].as_u64() <= Some(b as u64)
                && r["last_frame"].as_u64() >= Some(a as u64)
        });
    assert!(!listed, "the flipped run is listed again");
}
