//! A marker read from 4:2:0 video (nearly every camera's): its measured size must not depend on
//! where it falls on the chroma grid, or the size cue reads that as depth.

mod common;

use monocap_core::RgbImage;
use monocap_track::{DetectConfig, Threshold, detect};

/// A `colour` disc of radius `r` at (`cx`, `cy`) on a dark body-grey background, each pixel
/// covered by its 8 x 8 supersampled fraction.
fn disc(cx: f64, cy: f64, r: f64, colour: [u8; 3]) -> RgbImage {
    let (w, h) = (64u32, 48u32);
    let bg = [40.0, 40.0, 40.0];
    let mut data = Vec::with_capacity((w * h * 3) as usize);
    for y in 0..h {
        for x in 0..w {
            let mut inside = 0;
            for sy in 0..8 {
                for sx in 0..8 {
                    let px = f64::from(x) + (f64::from(sx) + 0.5) / 8.0 - 0.5;
                    let py = f64::from(y) + (f64::from(sy) + 0.5) / 8.0 - 0.5;
                    inside += usize::from((px - cx).hypot(py - cy) <= r);
                }
            }
            let a = inside as f64 / 64.0;
            for c in 0..3 {
                data.push((bg[c] * (1.0 - a) + f64::from(colour[c]) * a).round() as u8);
            }
        }
    }
    RgbImage::from_vec(w, h, data).unwrap()
}

#[test]
fn a_markers_size_through_420_does_not_depend_on_the_chroma_grid() {
    let config = DetectConfig {
        threshold: Threshold::Fixed(100),
        ..DetectConfig::default()
    };
    // The palette's blue, whose brightest channel is almost all chroma, and its green, almost
    // all luma; a 3.5 px marker (the walk's at 6 m) moved over two pixels each way in half
    // steps.
    for colour in [[50u8, 110, 255], [40, 255, 70]] {
        let radii: Vec<f64> = (0..16)
            .map(|k| {
                let (x, y) = (30.0 + 0.5 * f64::from(k % 4), 24.0 + 0.5 * f64::from(k / 4));
                let mut im = disc(x, y, 3.5, colour);
                common::through_420(&mut im);
                let d = detect(&im, &config);
                assert_eq!(d.blobs.len(), 1, "{colour:?} at ({x}, {y}): {:?}", d.blobs);
                d.blobs[0].radius_px()
            })
            .collect();
        let lo = radii.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = radii.iter().copied().fold(0.0, f64::max);
        // Interpolated chroma: 0.10 px for the blue, 0.07 for the green (what the detector's
        // pixel grid itself leaves). Replicated, the blue one's swung by 0.31 px (9 %).
        assert!(hi - lo < 0.15, "{colour:?}: radii {radii:.3?}");
    }
}
