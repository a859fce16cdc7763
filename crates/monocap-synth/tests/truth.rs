//! The renderer's ground truth agrees with its pixels: every later accuracy figure rests on it.

use monocap_synth::{Renderer, scenes};

/// Chroma (max - min channel): zero on the grey body and background, proportional to marker
/// coverage at anti-aliased edges, so it is the right weight for a marker's pixel centroid.
fn chroma(p: &[u8]) -> f64 {
    f64::from(*p.iter().max().unwrap() - *p.iter().min().unwrap())
}

fn renderer(scene: &str, set: &str, seconds: f64) -> Option<Renderer> {
    let dir = monocap_testkit::shared_data("bvh")?;
    let s = scenes::scene(scene, set, &dir).unwrap();
    let mut cfg = s.config;
    cfg.duration_s = Some(seconds);
    Some(Renderer::new(&s.motion, cfg).unwrap())
}

#[test]
fn marker_pixels_sit_at_the_ground_truth() {
    for (scene, set) in [
        ("walk", "full12"),
        ("arms", "upper7"),
        ("occlusion", "full12"),
    ] {
        let Some(r) = renderer(scene, set, 2.5) else {
            return;
        };
        let radius_px = 12i64;
        let mut checked = 0;
        let mut worst: f64 = 0.0;
        for i in (0..r.frame_count()).step_by(2) {
            let f = r.render(i);
            let ms = &f.truth.markers;
            for (k, m) in ms.iter().enumerate() {
                if m.visible < 0.999 {
                    continue;
                }
                // Only markers with no other marker nearby in the image, so the window is theirs.
                let isolated = ms.iter().enumerate().all(|(j, o)| {
                    j == k
                        || (o.x - m.x).hypot(o.y - m.y) > 2.5 * radius_px as f64
                        || o.visible == 0.0
                });
                if !isolated {
                    continue;
                }
                let (mut sw, mut sx, mut sy) = (0.0, 0.0, 0.0);
                for y in (m.y.round() as i64 - radius_px)..=(m.y.round() as i64 + radius_px) {
                    for x in (m.x.round() as i64 - radius_px)..=(m.x.round() as i64 + radius_px) {
                        if let Some(p) = f.image.get(x as u32, y as u32) {
                            let w = chroma(&p);
                            sw += w;
                            sx += w * x as f64;
                            sy += w * y as f64;
                        }
                    }
                }
                assert!(sw > 0.0, "{scene} frame {i} marker {k}: no pixels");
                let err = (sx / sw - m.x).hypot(sy / sw - m.y);
                worst = worst.max(err);
                assert!(
                    err < 0.1,
                    "{scene} frame {i} marker {k}: centroid {err:.3} px from truth"
                );
                checked += 1;
            }
        }
        assert!(checked > 50, "{scene}: only {checked} markers checked");
        eprintln!("{scene}/{set}: {checked} markers, worst centroid error {worst:.4} px");
    }
}

#[test]
fn invisible_markers_are_really_absent_and_tpose_shows_all() {
    let Some(r) = renderer("dropout", "full12", 3.0) else {
        return;
    };
    let fps = r.config().fps as usize;
    let mut absent_checked = 0;
    for i in 0..r.frame_count() {
        let f = r.render(i);
        let ms = &f.truth.markers;
        if i < fps {
            for (k, m) in ms.iter().enumerate() {
                assert!(
                    m.visible > 0.999,
                    "T-pose frame {i}: marker {k} visible {}",
                    m.visible
                );
            }
        }
        for (k, m) in ms.iter().enumerate() {
            if m.visible > 0.0 {
                continue;
            }
            let colour = r.colours()[k].to_array();
            let others_near = ms
                .iter()
                .enumerate()
                .any(|(j, o)| j != k && o.visible > 0.0 && (o.x - m.x).hypot(o.y - m.y) < 25.0);
            if others_near || !(0.0..720.0).contains(&m.x) || !(0.0..576.0).contains(&m.y) {
                continue;
            }
            // No pixel near the marker's centre shows its colour.
            for y in (m.y as i64 - 6)..=(m.y as i64 + 6) {
                for x in (m.x as i64 - 6)..=(m.x as i64 + 6) {
                    if let Some(p) = f.image.get(x as u32, y as u32) {
                        let like = p
                            .iter()
                            .zip(colour)
                            .all(|(a, b)| (i32::from(*a) - i32::from(b)).abs() < 60);
                        assert!(
                            !like && chroma(&p) < 1.0,
                            "frame {i} marker {k}: pixel {p:?} at ({x},{y})"
                        );
                    }
                }
            }
            absent_checked += 1;
        }
    }
    // The scene forces a 10- and a 25-frame dropout (35 marker-frames; a few lie next to
    // another marker and are skipped).
    assert!(
        absent_checked >= 30,
        "only {absent_checked} absent marker-frames checked"
    );
}

#[test]
fn occlusion_scene_hides_markers_behind_the_body() {
    let Some(r) = renderer("occlusion", "full12", 3.0) else {
        return;
    };
    let (w, h) = (f64::from(r.config().width), f64::from(r.config().height));
    let mut hidden = 0;
    for i in 0..r.frame_count() {
        for (m, mk) in r
            .render(i)
            .truth
            .markers
            .iter()
            .zip(&r.marker_set().markers)
        {
            // The whole walk stays in the image: a marker outside it is not occluded, and a
            // scene that lets the walker leave tests leaving the frame instead.
            assert!(
                (0.0..w).contains(&m.x) && (0.0..h).contains(&m.y),
                "frame {i}: {} at ({:.0}, {:.0}) is outside the {w}x{h} image",
                mk.name,
                m.x,
                m.y
            );
            if m.visible < 0.5 {
                hidden += 1;
            }
        }
    }
    assert!(
        hidden > 100,
        "the three-quarter walk hid only {hidden} marker-frames behind the body"
    );
}

#[test]
fn renders_are_reproducible_and_noise_follows_the_seed() {
    let Some(dir) = monocap_testkit::shared_data("bvh") else {
        return;
    };
    let s = scenes::scene("noise_blur", "full12", &dir).unwrap();
    let mut cfg = s.config.clone();
    cfg.duration_s = Some(0.5);
    let a = Renderer::new(&s.motion, cfg.clone())
        .unwrap()
        .render(20)
        .image;
    let b = Renderer::new(&s.motion, cfg.clone())
        .unwrap()
        .render(20)
        .image;
    assert_eq!(a, b);
    cfg.seed = 99;
    let c = Renderer::new(&s.motion, cfg).unwrap().render(20).image;
    assert_ne!(a, c);
}
