//! The depth-sign runs a take lists come with the lines that flip them: pasted into a
//! sign-fixes file and re-run, each listed run takes the other sign, and the take keeps the
//! file (the three-quarter `occlusion` walk, whose far arm and stepping legs the solve is
//! unsure of in places).

mod common;

use common::run;
use monocap_pipeline::{CaptureConfig, Report};
use monocap_synth::Renderer;
use std::path::PathBuf;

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

/// The `occlusion` walk as `edit` changes it, rendered into a temporary folder and captured
/// once into its `take` folder: (the folder, the render's folder, the capture's settings, its
/// report); `None` without ../shared/data.
fn occlusion_take(
    edit: impl FnOnce(&mut monocap_synth::SceneConfig),
) -> Option<(tempfile::TempDir, PathBuf, CaptureConfig, Report)> {
    let bvh = monocap_testkit::shared_data("bvh")?;
    let mut scene = monocap_synth::scenes::scene("occlusion", "full12", &bvh).unwrap();
    edit(&mut scene.config);
    let r = Renderer::new(&scene.motion, scene.config).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let render = tmp.path().join("render");
    common::render_y4m(&r, &render);
    let cfg = CaptureConfig::new(render.join("video.y4m"), tmp.path().join("take"));
    let report = run(&cfg);
    Some((tmp, render, cfg, report))
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_listed_sign_runs_flip_with_their_own_lines() {
    let Some((tmp, _, mut cfg, first)) = occlusion_take(|_| {}) else {
        return;
    };
    let take = cfg.out.clone();
    let runs = first.stages["solve"]["low_confidence_runs"]
        .as_array()
        .unwrap()
        .clone();
    let sign_runs: Vec<&serde_json::Value> =
        runs.iter().filter(|r| r["reason"] == "sign").collect();
    assert!(!sign_runs.is_empty(), "no sign run listed: {runs:?}");
    // Every sign run, every run of a limb with a hidden marker and every second look's flip
    // carries its flip lines, for its own limb and frames; a clamped run (in the image plane)
    // does not.
    assert!(
        runs.iter().any(|r| r["reason"] == "tracking"),
        "the far side's hidden markers list no run: {runs:?}"
    );
    for run in &runs {
        let lines = run["flip"].as_array();
        if !["sign", "tracking", "flipped"]
            .iter()
            .any(|r| run["reason"] == *r)
        {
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

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn a_stand_flipped_on_a_second_look_is_listed_with_the_lines_that_turn_it_back() {
    // The occlusion walk's closing stand from a yaw of −50°: first solved with the legs
    // mirrored, turned on the solver's second look (monocap-solve's `second_look`).
    let Some((tmp, render, mut cfg, first)) = occlusion_take(|c| {
        c.camera.yaw_deg = -50.0;
        c.start_s = 5.0;
    }) else {
        return;
    };
    let take = cfg.out.clone();
    let runs = first.stages["solve"]["low_confidence_runs"]
        .as_array()
        .unwrap();
    let flipped: Vec<&serde_json::Value> =
        runs.iter().filter(|r| r["reason"] == "flipped").collect();
    assert_eq!(flipped.len(), 1, "{runs:#?}");
    let run_ = flipped[0];
    assert_eq!(run_["name"], "l_hip-l_knee", "{run_}");
    let (a, b) = (
        run_["first_frame"].as_u64().unwrap() as usize,
        run_["last_frame"].as_u64().unwrap() as usize,
    );
    let before = depth_angles(&take, "l_knee");
    let lines: Vec<String> = run_["flip"]
        .as_array()
        .expect("flip lines")
        .iter()
        .map(|l| l.as_str().unwrap().to_string())
        .collect();
    let fixes = monocap_solve::signfix::parse_sign_fixes(&lines.join("\n"), "flip").unwrap();
    assert_eq!(fixes.first().unwrap().first_frame, a, "{run_}");
    assert_eq!(fixes.last().unwrap().last_frame, b, "{run_}");
    let file = tmp.path().join("flip.csv");
    std::fs::write(&file, lines.join("\n")).unwrap();
    cfg.signs = Some(file);
    let second = run(&cfg);
    let after = depth_angles(&take, "l_knee");
    // Through the stand the thigh points away as flipped and toward once turned back, and the
    // person's choice stands: no second look is taken over it again.
    for t in a.max(70)..=b {
        assert!(
            before[t] < -15.0 && after[t] > 15.0,
            "frame {t}: {} → {}",
            before[t],
            after[t]
        );
    }
    let listed = second.stages["solve"]["low_confidence_runs"]
        .as_array()
        .unwrap();
    assert!(
        !listed.iter().any(|r| r["reason"] == "flipped"),
        "{listed:#?}"
    );
    // Told not to take a second look, the capture keeps the first reading, and says so.
    let plain = tmp.path().join("plain");
    let mut cfg = CaptureConfig::new(render.join("video.y4m"), plain.clone());
    cfg.second_look = false;
    let third = run(&cfg);
    let runs = third.stages["solve"]["low_confidence_runs"]
        .as_array()
        .unwrap();
    assert!(!runs.iter().any(|r| r["reason"] == "flipped"), "{runs:#?}");
    assert_eq!(depth_angles(&plain, "l_knee")[a..=b], after[a..=b]);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(plain.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(manifest["parameters"]["second_look"], false, "{manifest}");
}
