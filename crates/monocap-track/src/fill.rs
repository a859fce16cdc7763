//! Gap filling after tracking: a run of unseen frames between two measured frames is replaced
//! by a cubic Hermite curve through the measured ends (tangents from the neighbouring measured
//! frames). A marker in a two-limb chain that ends in an extremity (elbow or knee between
//! shoulder and hand or hip and foot; hand or foot below elbow or knee) is interpolated in
//! the frame of the chain's other two markers wherever they are measured, so it follows them
//! through the gap: the `dropout` scene's knee, hidden for a second while the leg kicks,
//! came out 70.7 px RMSE off along an image-space curve and is 31.1 px off in the hip-foot
//! frame. Elsewhere the curve is put at a limb length interpolated between the gap's ends
//! from a neighbouring marker measured in that frame. Filled frames keep their
//! `predicted`/`occluded` state, so nothing pretends to be measured.

use crate::track::{TrackPoint, Tracks};
use monocap_core::MarkerSet;

/// Longest gap filled by default, in frames (a second at 25 fps): longer gaps are left to the
/// tracker's own carrying, which follows the neighbouring markers instead of a curve that cannot
/// know what happened.
pub const DEFAULT_MAX_GAP_FRAMES: usize = 25;

/// Fills gaps of at most `max_gap` frames in place; returns how many points were filled.
pub fn fill_gaps(tracks: &mut Tracks, set: &MarkerSet, max_gap: usize) -> usize {
    let nf = tracks.frames.len();
    let nm = tracks.markers.len().min(set.markers.len());
    let parents = set.parents();
    let measured =
        |t: &Tracks, f: usize, m: usize| t.frames[f].get(m).is_some_and(|p| p.state.is_measured());
    let mut filled = 0;
    for m in 0..nm {
        let chain = chain_frame(set, m).filter(|&(o, e)| o < nm && e < nm);
        // The marker's position in its chain's frame at frame `f`, where all three are measured.
        let local = |t: &Tracks, f: usize| {
            let (o, e) = chain?;
            if !(measured(t, f, m) && measured(t, f, o) && measured(t, f, e)) {
                return None;
            }
            to_frame(
                pos(&t.frames[f][o]),
                pos(&t.frames[f][e]),
                pos(&t.frames[f][m]),
            )
        };
        let mut f = 0;
        while f < nf {
            if measured(tracks, f, m) {
                f += 1;
                continue;
            }
            let start = f;
            while f < nf && !measured(tracks, f, m) {
                f += 1;
            }
            let end = f; // first measured frame after the gap (or nf)
            if start == 0 || end == nf || end - start > max_gap {
                continue;
            }
            let a = start - 1;
            let b = end;
            let span = (b - a) as f64;
            let Some(image) = end_tangents(
                |f| Some(pos(&tracks.frames[f][m])),
                a,
                b,
                |f| f < nf && measured(tracks, f, m),
            ) else {
                continue;
            };
            let framed = match (local(tracks, a), local(tracks, b)) {
                (Some(_), Some(_)) => end_tangents(|f| local(tracks, f), a, b, |f| f < nf),
                _ => None,
            };
            // A neighbour measured at both ends gives the limb length to keep through the gap.
            let mut nbs: Vec<usize> = set
                .neighbours(m)
                .into_iter()
                .filter(|&k| k < nm && measured(tracks, a, k) && measured(tracks, b, k))
                .collect();
            nbs.sort_by_key(|&k| (parents[m] != Some(k)) as u8);
            for g in start..end {
                let t = (g - a) as f64 / span;
                let in_chain = chain.zip(framed).and_then(|((o, e), ends)| {
                    if !(measured(tracks, g, o) && measured(tracks, g, e)) {
                        return None;
                    }
                    let l = hermite(ends, span, t);
                    from_frame(pos(&tracks.frames[g][o]), pos(&tracks.frames[g][e]), l)
                });
                let p = match in_chain {
                    Some(p) => p,
                    None => {
                        let mut p = hermite(image, span, t);
                        if let Some(&k) = nbs.iter().find(|&&k| measured(tracks, g, k)) {
                            let ka = pos(&tracks.frames[a][k]);
                            let kb = pos(&tracks.frames[b][k]);
                            let la = (image.0[0] - ka[0]).hypot(image.0[1] - ka[1]);
                            let lb = (image.2[0] - kb[0]).hypot(image.2[1] - kb[1]);
                            let len = la + (lb - la) * t;
                            let kg = pos(&tracks.frames[g][k]);
                            let dir = [p[0] - kg[0], p[1] - kg[1]];
                            let dl = dir[0].hypot(dir[1]);
                            if dl > 1e-6 {
                                p = [kg[0] + dir[0] / dl * len, kg[1] + dir[1] / dl * len];
                            }
                        }
                        p
                    }
                };
                let pt = &mut tracks.frames[g][m];
                pt.x = p[0];
                pt.y = p[1];
                filled += 1;
            }
        }
    }
    filled
}

/// The two markers whose frame carries marker `m` through a gap, when `m` is in a two-limb
/// chain ending in an extremity: a middle joint (one child, itself a leaf) goes in the frame of
/// its parent and child; an extremity goes in the frame of its grandparent and parent (when it
/// is the parent's only child). Elbows, knees, hands and feet in the built-in sets; the
/// shoulders and hips, whose chains branch, keep the image-space curve.
fn chain_frame(set: &MarkerSet, m: usize) -> Option<(usize, usize)> {
    let parents = set.parents();
    let children = |k: usize| -> Vec<usize> {
        set.limbs
            .iter()
            .filter(|l| l.parent == k)
            .map(|l| l.child)
            .collect()
    };
    let p = parents.get(m).copied().flatten()?;
    match children(m)[..] {
        [c] if children(c).is_empty() => Some((p, c)),
        [] if children(p).len() == 1 => parents[p].map(|g| (g, p)),
        _ => None,
    }
}

/// A curve's ends and tangents over a gap from `a` to `b`: (value at a, per-frame slope at a,
/// value at b, slope at b). A slope comes from the frame beyond each end where `usable`, else
/// from the chord.
type Ends = ([f64; 2], [f64; 2], [f64; 2], [f64; 2]);

/// The [`Ends`] of the curve `at` over the gap (a, b), or `None` where an end has no value.
fn end_tangents(
    at: impl Fn(usize) -> Option<[f64; 2]>,
    a: usize,
    b: usize,
    usable: impl Fn(usize) -> bool,
) -> Option<Ends> {
    let (pa, pb) = (at(a)?, at(b)?);
    let span = (b - a) as f64;
    let chord = [(pb[0] - pa[0]) / span, (pb[1] - pa[1]) / span];
    let va = match (a > 0 && usable(a - 1)).then(|| at(a - 1)).flatten() {
        Some(q) => [pa[0] - q[0], pa[1] - q[1]],
        None => chord,
    };
    let vb = match usable(b + 1).then(|| at(b + 1)).flatten() {
        Some(q) => [q[0] - pb[0], q[1] - pb[1]],
        None => chord,
    };
    Some((pa, va, pb, vb))
}

/// The cubic Hermite curve through `ends` at `t` in [0, 1] of a gap `span` frames long.
fn hermite((pa, va, pb, vb): Ends, span: f64, t: f64) -> [f64; 2] {
    let (t2, t3) = (t * t, t * t * t);
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + t;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    let mut p = [0.0; 2];
    for d in 0..2 {
        p[d] = h00 * pa[d] + h10 * span * va[d] + h01 * pb[d] + h11 * span * vb[d];
    }
    p
}

/// Point `q` in the similarity frame of the segment `o` → `e` (its length the unit, x along
/// it, y across it), or `None` for a segment too short to orient.
fn to_frame(o: [f64; 2], e: [f64; 2], q: [f64; 2]) -> Option<[f64; 2]> {
    let u = [e[0] - o[0], e[1] - o[1]];
    let d2 = u[0] * u[0] + u[1] * u[1];
    if d2 < 1.0 {
        return None;
    }
    let v = [q[0] - o[0], q[1] - o[1]];
    Some([
        (v[0] * u[0] + v[1] * u[1]) / d2,
        (u[0] * v[1] - u[1] * v[0]) / d2,
    ])
}

/// The image point at frame coordinates `l` of the segment `o` → `e` ([`to_frame`]'s inverse).
fn from_frame(o: [f64; 2], e: [f64; 2], l: [f64; 2]) -> Option<[f64; 2]> {
    let u = [e[0] - o[0], e[1] - o[1]];
    if u[0] * u[0] + u[1] * u[1] < 1.0 {
        return None;
    }
    Some([
        o[0] + l[0] * u[0] - l[1] * u[1],
        o[1] + l[0] * u[1] + l[1] * u[0],
    ])
}

fn pos(p: &TrackPoint) -> [f64; 2] {
    [p.x, p.y]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::TrackState;

    #[test]
    fn fills_a_gap_on_the_true_curve_and_keeps_states() {
        // Marker 0 (shoulder) moves on a line, marker 1 (elbow) circles it at radius 50:
        // the filled elbow must stay on the circle (limb length) and near the true angle.
        let set = MarkerSet::from_toml_str(
            "[[markers]]\nname = \"s\"\n[[markers]]\nname = \"e\"\n[[limbs]]\nparent = \"s\"\nchild = \"e\"\n",
            "t",
        )
        .unwrap();
        let truth = |f: usize| {
            let s = [100.0 + 2.0 * f as f64, 200.0];
            let a = 0.1 * f as f64;
            (s, [s[0] + 50.0 * a.cos(), s[1] + 50.0 * a.sin()])
        };
        let mut frames = Vec::new();
        for f in 0..40 {
            let (s, e) = truth(f);
            let gap = (15..25).contains(&f);
            frames.push(vec![
                TrackPoint {
                    x: s[0],
                    y: s[1],
                    state: TrackState::Tracked,
                    radius_px: None,
                },
                TrackPoint {
                    x: if gap { 0.0 } else { e[0] },
                    y: if gap { 0.0 } else { e[1] },
                    state: if gap {
                        TrackState::Occluded
                    } else {
                        TrackState::Tracked
                    },
                    radius_px: None,
                },
            ]);
        }
        let mut tracks = Tracks {
            markers: vec!["s".into(), "e".into()],
            fps: 25.0,
            frames,
        };
        assert_eq!(fill_gaps(&mut tracks, &set, 50), 10);
        for f in 15..25 {
            let p = tracks.frames[f][1];
            assert_eq!(p.state, TrackState::Occluded);
            let (s, e) = truth(f);
            let r = (p.x - s[0]).hypot(p.y - s[1]);
            assert!((r - 50.0).abs() < 1e-6, "frame {f}: r {r}");
            let err = (p.x - e[0]).hypot(p.y - e[1]);
            assert!(err < 3.0, "frame {f}: err {err}");
        }
        // Too long a gap is left alone.
        let mut t2 = tracks.clone();
        for f in 5..35 {
            t2.frames[f][1].state = TrackState::Occluded;
            t2.frames[f][1].x = 0.0;
        }
        assert_eq!(fill_gaps(&mut t2, &set, 10), 0);
    }

    /// A swinging arm: the shoulder fixed, the upper arm swinging 1.5 rad out and back
    /// within the gap, the elbow's bend opening slowly; marker `hidden` unseen over frames
    /// 10..21.
    fn swinging_arm(hidden: usize) -> (MarkerSet, Tracks, impl Fn(usize) -> [[f64; 2]; 3]) {
        let set = MarkerSet::from_toml_str(
            "[[markers]]\nname = \"s\"\n[[markers]]\nname = \"e\"\n[[markers]]\nname = \"h\"\n\
             [[limbs]]\nparent = \"s\"\nchild = \"e\"\n[[limbs]]\nparent = \"e\"\nchild = \"h\"\n",
            "t",
        )
        .unwrap();
        let truth = |f: usize| {
            let s = [200.0, 200.0];
            let th = 1.5
                * (std::f64::consts::PI * (f as f64 - 10.0) / 11.0)
                    .sin()
                    .max(0.0);
            let e = [s[0] + 60.0 * th.cos(), s[1] + 60.0 * th.sin()];
            let ph = th + 0.5 + 0.01 * f as f64;
            [s, e, [e[0] + 50.0 * ph.cos(), e[1] + 50.0 * ph.sin()]]
        };
        let frames = (0..30)
            .map(|f| {
                let gap = (10..21).contains(&f);
                truth(f)
                    .iter()
                    .enumerate()
                    .map(|(m, p)| TrackPoint {
                        x: if gap && m == hidden { 0.0 } else { p[0] },
                        y: if gap && m == hidden { 0.0 } else { p[1] },
                        state: if gap && m == hidden {
                            TrackState::Occluded
                        } else {
                            TrackState::Tracked
                        },
                        radius_px: None,
                    })
                    .collect()
            })
            .collect();
        let tracks = Tracks {
            markers: vec!["s".into(), "e".into(), "h".into()],
            fps: 25.0,
            frames,
        };
        (set, tracks, truth)
    }

    #[test]
    fn a_hidden_elbow_or_hand_follows_its_arm_through_the_gap() {
        // The arm swings out and back while the marker is unseen: no curve through the gap's
        // ends can know that (the image-space fill put the elbow 81 px off, the hand 94); in the
        // frame of the other two markers the hidden one moves only with the slow bend.
        for hidden in [1, 2] {
            let (set, mut tracks, truth) = swinging_arm(hidden);
            assert_eq!(fill_gaps(&mut tracks, &set, 25), 11);
            let mut worst = 0.0f64;
            for f in 10..21 {
                let p = tracks.frames[f][hidden];
                assert_eq!(p.state, TrackState::Occluded);
                let g = truth(f)[hidden];
                worst = worst.max((p.x - g[0]).hypot(p.y - g[1]));
            }
            assert!(worst < 0.5, "marker {hidden}: up to {worst:.2} px off");
        }
    }

    #[test]
    fn only_markers_of_a_chain_ending_in_an_extremity_get_a_frame() {
        let set = MarkerSet::full12();
        let name = |i: usize| set.markers[i].name.as_str();
        for m in 0..set.markers.len() {
            let frame = chain_frame(&set, m).map(|(o, e)| (name(o), name(e)));
            let want = match name(m) {
                "l_elbow" => Some(("l_shoulder", "l_hand")),
                "r_knee" => Some(("r_hip", "r_foot")),
                "l_hand" => Some(("l_shoulder", "l_elbow")),
                "r_foot" => Some(("r_hip", "r_knee")),
                "r_hand" => Some(("r_shoulder", "r_elbow")),
                "l_foot" => Some(("l_hip", "l_knee")),
                "r_elbow" => Some(("r_shoulder", "r_hand")),
                "l_knee" => Some(("l_hip", "l_foot")),
                _ => None,
            };
            assert_eq!(frame, want, "{}", name(m));
        }
    }

    proptest::proptest! {
        /// Any tracks: measured points and every state stay as they were, every point of a
        /// gap with measured ends and at most `max_gap` frames is filled, and nothing filled is
        /// NaN or infinite (coincident markers, which give a chain no frame, included).
        #[test]
        fn filling_keeps_what_was_measured_and_fills_every_short_gap(
            seed in proptest::collection::vec((0u8..5, 0u8..4, 0u8..4), 12 * 2..12 * 40),
            max_gap in 1usize..30,
        ) {
            let set = MarkerSet::full12();
            let nm = set.markers.len();
            let nf = seed.len() / nm;
            let frames: Vec<Vec<TrackPoint>> = seed[..nf * nm]
                .chunks(nm)
                .map(|row| {
                    row.iter()
                        .map(|&(s, x, y)| TrackPoint {
                            // Few distinct places, so markers often coincide.
                            x: 100.0 * f64::from(x),
                            y: 100.0 * f64::from(y),
                            state: TrackState::ALL[usize::from(s)],
                            radius_px: None,
                        })
                        .collect()
                })
                .collect();
            let before = Tracks {
                markers: set.markers.iter().map(|m| m.name.clone()).collect(),
                fps: 25.0,
                frames,
            };
            let mut after = before.clone();
            let filled = fill_gaps(&mut after, &set, max_gap);
            let mut expected = 0;
            for m in 0..nm {
                let mut f = 0;
                while f < nf {
                    if before.frames[f][m].state.is_measured() {
                        f += 1;
                        continue;
                    }
                    let start = f;
                    while f < nf && !before.frames[f][m].state.is_measured() {
                        f += 1;
                    }
                    if start > 0 && f < nf && f - start <= max_gap {
                        expected += f - start;
                    }
                }
            }
            proptest::prop_assert_eq!(filled, expected);
            for (a, b) in after.frames.iter().zip(&before.frames) {
                for (p, q) in a.iter().zip(b) {
                    proptest::prop_assert_eq!(p.state, q.state);
                    proptest::prop_assert!(p.x.is_finite() && p.y.is_finite(), "{:?}", p);
                    if q.state.is_measured() {
                        proptest::prop_assert_eq!((p.x, p.y), (q.x, q.y));
                    }
                }
            }
        }
    }
}
