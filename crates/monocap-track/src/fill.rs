//! Gap filling after tracking: a run of unseen frames between two measured frames is replaced
//! by a cubic Hermite curve through the measured ends (tangents from the neighbouring measured
//! frames), then put at a limb length interpolated between the gap's ends from a neighbouring
//! marker measured in that frame. Filled frames keep their `predicted`/`occluded` state, so
//! nothing pretends to be measured.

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
            let pa = pos(&tracks.frames[a][m]);
            let pb = pos(&tracks.frames[b][m]);
            let span = (b - a) as f64;
            let chord = [(pb[0] - pa[0]) / span, (pb[1] - pa[1]) / span];
            let va = if a > 0 && measured(tracks, a - 1, m) {
                let q = pos(&tracks.frames[a - 1][m]);
                [pa[0] - q[0], pa[1] - q[1]]
            } else {
                chord
            };
            let vb = if b + 1 < nf && measured(tracks, b + 1, m) {
                let q = pos(&tracks.frames[b + 1][m]);
                [q[0] - pb[0], q[1] - pb[1]]
            } else {
                chord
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
                let (t2, t3) = (t * t, t * t * t);
                let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
                let h10 = t3 - 2.0 * t2 + t;
                let h01 = -2.0 * t3 + 3.0 * t2;
                let h11 = t3 - t2;
                let mut p = [0.0; 2];
                for d in 0..2 {
                    p[d] = h00 * pa[d] + h10 * span * va[d] + h01 * pb[d] + h11 * span * vb[d];
                }
                if let Some(&k) = nbs.iter().find(|&&k| measured(tracks, g, k)) {
                    let ka = pos(&tracks.frames[a][k]);
                    let kb = pos(&tracks.frames[b][k]);
                    let la = (pa[0] - ka[0]).hypot(pa[1] - ka[1]);
                    let lb = (pb[0] - kb[0]).hypot(pb[1] - kb[1]);
                    let len = la + (lb - la) * t;
                    let kg = pos(&tracks.frames[g][k]);
                    let dir = [p[0] - kg[0], p[1] - kg[1]];
                    let dl = dir[0].hypot(dir[1]);
                    if dl > 1e-6 {
                        p = [kg[0] + dir[0] / dl * len, kg[1] + dir[1] / dl * len];
                    }
                }
                let pt = &mut tracks.frames[g][m];
                pt.x = p[0];
                pt.y = p[1];
                filled += 1;
            }
        }
    }
    filled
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
}
