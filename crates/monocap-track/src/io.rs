//! tracks.csv (`frame,time_s,marker,x,y,state,radius_px`) read and write, the JSON summary of per-marker
//! state counts, and an overlay drawer (marker names and the stick figure) for a person to check.

use crate::TrackError;
use crate::track::{TrackPoint, TrackState, Tracks};
use monocap_core::{MarkerSet, RgbImage};
use std::fmt::Write as _;
use std::path::Path;

/// The header line of tracks.csv (`radius_px` is empty where the marker had no blob of its own).
pub const TRACKS_HEADER: &str = "frame,time_s,marker,x,y,state,radius_px";
/// The header of tracks.csv files written before the radius column, still read.
pub const TRACKS_HEADER_V1: &str = "frame,time_s,marker,x,y,state";
/// Most frames a tracks.csv may claim: a day at 120 fps, far beyond any take.
pub const MAX_FRAMES: usize = 10_368_000;

/// tracks.csv as text: one row per marker per frame, frames in order, markers in set order.
pub fn tracks_to_csv(tracks: &Tracks) -> String {
    let mut s = String::with_capacity(tracks.frames.len() * tracks.markers.len() * 40 + 64);
    s.push_str(TRACKS_HEADER);
    s.push('\n');
    for (f, pts) in tracks.frames.iter().enumerate() {
        let time = f as f64 / tracks.fps;
        for (m, p) in pts.iter().enumerate() {
            let name = tracks.markers.get(m).map_or("?", String::as_str);
            let _ = write!(
                s,
                "{f},{time:.6},{name},{:.4},{:.4},{},",
                p.x,
                p.y,
                p.state.as_str()
            );
            if let Some(r) = p.radius_px {
                let _ = write!(s, "{r:.4}");
            }
            s.push('\n');
        }
    }
    s
}

/// Parses tracks.csv text; `source` names the file in errors. The frame rate is recovered
/// from the last row's `time_s` (rounded to 1/1000 fps; 25 when there is only frame 0).
pub fn tracks_from_csv(text: &str, source: &str) -> Result<Tracks, TrackError> {
    let err = |line: usize, message: String| TrackError::Parse {
        path: source.into(),
        line,
        message,
    };
    let mut lines = text.lines().enumerate();
    let columns = match lines.next() {
        Some((_, h)) if h.trim() == TRACKS_HEADER => 7,
        Some((_, h)) if h.trim() == TRACKS_HEADER_V1 => 6,
        Some((_, h)) => {
            return Err(err(
                1,
                format!("expected header {TRACKS_HEADER:?}, got {h:?}"),
            ));
        }
        None => return Err(err(1, "empty file".into())),
    };
    let mut markers: Vec<String> = Vec::new();
    let mut frames: Vec<Vec<TrackPoint>> = Vec::new();
    let mut fps_from: Option<(usize, f64)> = None;
    for (i, line) in lines {
        let ln = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let cols: Vec<&str> = line.split(',').map(str::trim).collect();
        if cols.len() != columns {
            return Err(err(
                ln,
                format!("expected {columns} columns, got {}", cols.len()),
            ));
        }
        let frame: usize = cols[0]
            .parse()
            .map_err(|_| err(ln, format!("frame {:?} is not a whole number", cols[0])))?;
        if frame >= MAX_FRAMES {
            return Err(err(
                ln,
                format!("frame {frame} is beyond the limit {MAX_FRAMES}"),
            ));
        }
        let num = |k: usize, what: &str| -> Result<f64, TrackError> {
            cols[k]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(ln, format!("{what} {:?} is not a finite number", cols[k])))
        };
        let time = num(1, "time_s")?;
        let x = num(3, "x")?;
        let y = num(4, "y")?;
        let state = TrackState::parse(cols[5])
            .ok_or_else(|| err(ln, format!("unknown state {:?}", cols[5])))?;
        let radius_px = match cols.get(6) {
            None | Some(&"") => None,
            Some(c) => {
                let r = num(6, "radius_px")?;
                if r <= 0.0 {
                    return Err(err(ln, format!("radius_px {c:?} is not positive")));
                }
                Some(r)
            }
        };
        let name = cols[2];
        let m = match markers.iter().position(|n| n == name) {
            Some(m) => m,
            None => {
                if frame > 0 || frames.len() > 1 {
                    return Err(err(
                        ln,
                        format!("marker {name:?} does not appear in frame 0"),
                    ));
                }
                markers.push(name.to_string());
                markers.len() - 1
            }
        };
        if frame > frames.len() {
            return Err(err(
                ln,
                format!(
                    "frame {frame} follows frame {} (frames must be consecutive)",
                    frames.len().saturating_sub(1)
                ),
            ));
        }
        if frame == frames.len() {
            frames.push(Vec::new());
        }
        let row = &mut frames[frame];
        if m != row.len() {
            return Err(err(
                ln,
                format!("marker {name:?} out of order in frame {frame}"),
            ));
        }
        row.push(TrackPoint {
            x,
            y,
            state,
            radius_px,
        });
        if frame > 0 {
            fps_from = Some((frame, time));
        }
    }
    for (f, row) in frames.iter().enumerate() {
        if row.len() != markers.len() {
            return Err(err(
                0,
                format!("frame {f} has {} of {} markers", row.len(), markers.len()),
            ));
        }
    }
    let fps = match fps_from {
        Some((f, t)) if t > 0.0 => ((f as f64 / t) * 1000.0).round() / 1000.0,
        Some(_) => return Err(err(0, "time_s does not increase with the frame".into())),
        None => 25.0,
    };
    Ok(Tracks {
        markers,
        fps,
        frames,
    })
}

/// Writes tracks.csv.
pub fn write_tracks_csv(tracks: &Tracks, path: &Path) -> Result<(), TrackError> {
    std::fs::write(path, tracks_to_csv(tracks)).map_err(|source| TrackError::Io {
        path: path.into(),
        source,
    })
}

/// Reads tracks.csv.
pub fn read_tracks_csv(path: &Path) -> Result<Tracks, TrackError> {
    let text = std::fs::read_to_string(path).map_err(|source| TrackError::Io {
        path: path.into(),
        source,
    })?;
    tracks_from_csv(&text, &path.display().to_string())
}

/// Per-marker counts of each state: `{"frames": N, "fps": f, "markers": {"l_hand": {"tracked": …}}}`.
pub fn summary_json(tracks: &Tracks) -> serde_json::Value {
    let mut markers = serde_json::Map::new();
    for (m, name) in tracks.markers.iter().enumerate() {
        let mut counts = serde_json::Map::new();
        for s in TrackState::ALL {
            let c = tracks
                .frames
                .iter()
                .filter(|f| f.get(m).is_some_and(|p| p.state == s))
                .count();
            counts.insert(s.as_str().into(), c.into());
        }
        markers.insert(name.clone(), counts.into());
    }
    serde_json::json!({ "frames": tracks.frames.len(), "fps": tracks.fps, "markers": markers })
}

/// Writes the JSON summary.
pub fn write_summary_json(tracks: &Tracks, path: &Path) -> Result<(), TrackError> {
    let text = serde_json::to_string_pretty(&summary_json(tracks)).unwrap_or_default();
    std::fs::write(path, text).map_err(|source| TrackError::Io {
        path: path.into(),
        source,
    })
}

/// Writes an RGB image as PNG.
pub fn write_png(image: &RgbImage, path: &Path) -> Result<(), TrackError> {
    image::save_buffer_with_format(
        path,
        image.as_bytes(),
        image.width(),
        image.height(),
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| TrackError::Image {
        path: path.into(),
        message: e.to_string(),
    })
}

/// Draws one frame's points over the image: limbs as lines, each marker as a circle coloured by
/// its state (white tracked, yellow predicted, orange occluded, red lost, cyan manual) and its name.
pub fn draw_overlay(image: &RgbImage, set: &MarkerSet, points: &[TrackPoint]) -> RgbImage {
    let mut im = image.clone();
    for l in &set.limbs {
        if let (Some(a), Some(b)) = (points.get(l.parent), points.get(l.child)) {
            draw_line(&mut im, a.x, a.y, b.x, b.y, [160, 160, 160]);
        }
    }
    for (m, p) in points.iter().enumerate() {
        let c = match p.state {
            TrackState::Tracked => [255, 255, 255],
            TrackState::Predicted => [255, 255, 0],
            TrackState::Occluded => [255, 140, 0],
            TrackState::Lost => [255, 0, 0],
            TrackState::Manual => [0, 255, 255],
        };
        draw_circle(&mut im, p.x, p.y, 7.0, c);
        if let Some(mk) = set.markers.get(m) {
            draw_text(&mut im, p.x + 9.0, p.y - 5.0, &mk.name, c);
        }
    }
    im
}

/// Writes [`draw_overlay`] as a PNG.
pub fn write_overlay_png(
    image: &RgbImage,
    set: &MarkerSet,
    points: &[TrackPoint],
    path: &Path,
) -> Result<(), TrackError> {
    write_png(&draw_overlay(image, set, points), path)
}

/// Draws a line (one pixel wide, clipped).
pub fn draw_line(im: &mut RgbImage, x0: f64, y0: f64, x1: f64, y1: f64, c: [u8; 3]) {
    let steps = (x1 - x0).abs().max((y1 - y0).abs()).ceil().min(20_000.0) as usize + 1;
    for s in 0..=steps {
        let t = s as f64 / steps as f64;
        put(im, x0 + (x1 - x0) * t, y0 + (y1 - y0) * t, c);
    }
}

/// Draws a circle outline (clipped).
pub fn draw_circle(im: &mut RgbImage, cx: f64, cy: f64, r: f64, c: [u8; 3]) {
    let steps = ((r * 8.0).ceil() as usize).clamp(8, 4096);
    for s in 0..steps {
        let a = s as f64 / steps as f64 * std::f64::consts::TAU;
        put(im, cx + r * a.cos(), cy + r * a.sin(), c);
    }
}

fn put(im: &mut RgbImage, x: f64, y: f64, c: [u8; 3]) {
    let (xi, yi) = (x.round(), y.round());
    if xi >= 0.0 && yi >= 0.0 && xi < f64::from(im.width()) && yi < f64::from(im.height()) {
        im.put(xi as u32, yi as u32, c);
    }
}

/// A 3x5 bitmap font (rows top to bottom, 3 bits each) for names; letters draw upper case.
const FONT: &[(char, &str)] = &[
    ('A', "010101111101101"),
    ('B', "110101110101110"),
    ('C', "011100100100011"),
    ('D', "110101101101110"),
    ('E', "111100110100111"),
    ('F', "111100110100100"),
    ('G', "011100101101011"),
    ('H', "101101111101101"),
    ('I', "111010010010111"),
    ('J', "001001001101010"),
    ('K', "101101110101101"),
    ('L', "100100100100111"),
    ('M', "101111111101101"),
    ('N', "110101101101101"),
    ('O', "010101101101010"),
    ('P', "110101110100100"),
    ('Q', "010101101110011"),
    ('R', "110101110101101"),
    ('S', "011100010001110"),
    ('T', "111010010010010"),
    ('U', "101101101101111"),
    ('V', "101101101101010"),
    ('W', "101101111111101"),
    ('X', "101101010101101"),
    ('Y', "101101010010010"),
    ('Z', "111001010100111"),
    ('0', "111101101101111"),
    ('1', "010110010010111"),
    ('2', "110001010100111"),
    ('3', "110001010001110"),
    ('4', "101101111001001"),
    ('5', "111100110001110"),
    ('6', "011100111101111"),
    ('7', "111001010010010"),
    ('8', "111101111101111"),
    ('9', "111101111001110"),
    ('_', "000000000000111"),
    ('-', "000000111000000"),
    ('.', "000000000000010"),
    ('#', "101111101111101"),
    ('?', "110001010000010"),
];

/// Draws text with the built-in 3x5 font at twice its size, top-left at (x, y).
pub fn draw_text(im: &mut RgbImage, x: f64, y: f64, text: &str, c: [u8; 3]) {
    const SCALE: f64 = 2.0;
    let mut cx = x;
    for ch in text.chars() {
        let up = ch.to_ascii_uppercase();
        if let Some((_, bits)) = FONT.iter().find(|(k, _)| *k == up) {
            for (i, b) in bits.bytes().enumerate() {
                if b == b'1' {
                    let gx = (i % 3) as f64;
                    let gy = (i / 3) as f64;
                    for dy in 0..SCALE as usize {
                        for dx in 0..SCALE as usize {
                            put(
                                im,
                                cx + gx * SCALE + dx as f64,
                                y + gy * SCALE + dy as f64,
                                c,
                            );
                        }
                    }
                }
            }
        }
        cx += 4.0 * SCALE;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Tracks {
        Tracks {
            markers: vec!["a".into(), "b".into()],
            fps: 29.97,
            frames: (0..5)
                .map(|f| {
                    vec![
                        TrackPoint {
                            x: f as f64 + 0.125,
                            y: 2.5,
                            state: TrackState::Tracked,
                            radius_px: Some(5.0 + 0.25 * f as f64),
                        },
                        TrackPoint {
                            x: 7.0,
                            y: f as f64 * 0.5,
                            state: if f == 3 {
                                TrackState::Occluded
                            } else {
                                TrackState::Manual
                            },
                            radius_px: None,
                        },
                    ]
                })
                .collect(),
        }
    }

    #[test]
    fn csv_round_trip_and_header() {
        let t = sample();
        let text = tracks_to_csv(&t);
        assert!(
            text.starts_with(
                "frame,time_s,marker,x,y,state,radius_px\n0,0.000000,a,0.1250,2.5000,tracked,5.0000\n\
                 0,0.000000,b,7.0000,0.0000,manual,\n"
            ),
            "{text}"
        );
        assert!(text.contains("\n1,0.033367,a,"), "{text}");
        let back = tracks_from_csv(&text, "t.csv").unwrap();
        assert_eq!(back, t);
        let e = tracks_from_csv(&text.replace("occluded", "hidden"), "t.csv")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:9:") && e.contains("hidden"), "{e}");
        let e = tracks_from_csv("frame,x\n", "h.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("h.csv:1"), "{e}");
        let e = tracks_from_csv(
            &text.replace("0,0.000000,a,0.1250", "0,0.000000,a,nan"),
            "n.csv",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("n.csv:2") && e.contains("finite"), "{e}");
        let e = tracks_from_csv(&text.replace("tracked,5.0000", "tracked,-1"), "r.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("r.csv:2") && e.contains("radius_px"), "{e}");
    }

    #[test]
    fn tracks_written_before_the_radius_column_still_read() {
        let mut t = sample();
        let old: String = tracks_to_csv(&t)
            .lines()
            .map(|l| format!("{}\n", &l[..l.rfind(',').unwrap()]))
            .collect();
        assert!(old.starts_with("frame,time_s,marker,x,y,state\n"), "{old}");
        for p in t.frames.iter_mut().flatten() {
            p.radius_px = None;
        }
        assert_eq!(tracks_from_csv(&old, "old.csv").unwrap(), t);
        let e = tracks_from_csv(&old.replace("tracked\n", "tracked,5\n"), "mixed.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("mixed.csv:2") && e.contains("6 columns"), "{e}");
    }

    #[test]
    fn summary_counts_states() {
        let s = summary_json(&sample());
        assert_eq!(s["markers"]["b"]["occluded"], 1);
        assert_eq!(s["markers"]["b"]["manual"], 4);
        assert_eq!(s["markers"]["a"]["tracked"], 5);
        assert_eq!(s["frames"], 5);
    }

    #[test]
    fn overlay_draws_names_and_writes_png() {
        let set = MarkerSet::upper7();
        let im = RgbImage::new(100, 80).unwrap();
        let pts: Vec<TrackPoint> = (0..7)
            .map(|i| TrackPoint {
                x: 10.0 + 10.0 * i as f64,
                y: 40.0,
                state: TrackState::Tracked,
                radius_px: None,
            })
            .collect();
        let o = draw_overlay(&im, &set, &pts);
        let lit = o.as_bytes().chunks(3).filter(|p| p[0] > 0).count();
        assert!(lit > 100, "{lit}");
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("o.png");
        write_overlay_png(&im, &set, &pts, &p).unwrap();
        let back = image::open(&p).unwrap().to_rgb8();
        assert_eq!(back.as_raw(), o.as_bytes());
    }
}
