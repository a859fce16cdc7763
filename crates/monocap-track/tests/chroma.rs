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

/// `im` through 8-bit BT.601 4:2:0 with its chroma sited as cameras and H.264's default site
/// it (each sample on the left pixel of its pair, midway down: a 1-2-1 mean across about the
/// even pixel, the two rows averaged), read back as `read_as` says.
fn through_left_sited_420(im: &mut RgbImage, read_as: monocap_video::yuv::Siting) {
    use monocap_video::yuv::{Chroma, Matrix, Planes, rgb_to_planes};
    let (w, h) = (im.width() as usize, im.height() as usize);
    let full = rgb_to_planes(im, Chroma::C444).expect("to 4:4:4");
    let (cw, ch) = (w.div_ceil(2), h.div_ceil(2));
    let mut buf = full[..w * h].to_vec();
    for k in 1..3 {
        let plane = &full[k * w * h..(k + 1) * w * h];
        let at = |x: usize, y: usize| u32::from(plane[y.min(h - 1) * w + x.min(w - 1)]);
        for i in 0..ch {
            for j in 0..cw {
                let across = |y: usize| {
                    at((2 * j).saturating_sub(1), y) + 2 * at(2 * j, y) + at(2 * j + 1, y)
                };
                buf.push(((across(2 * i) + across(2 * i + 1) + 4) / 8) as u8);
            }
        }
    }
    *im = Planes::packed(
        &buf,
        (w as u32, h as u32),
        Chroma::C420,
        false,
        Matrix::Bt601,
    )
    .sited(read_as)
    .to_rgb()
    .expect("from 4:2:0");
}

#[test]
fn a_marker_from_left_sited_chroma_is_found_where_it_is() {
    use monocap_video::yuv::Siting;
    let config = DetectConfig {
        threshold: Threshold::Fixed(100),
        ..DetectConfig::default()
    };
    // The palette's blue (almost all chroma), over two pixels each way in quarter steps.
    let colour = [50u8, 110, 255];
    let mean_dx = |read_as: Siting| -> f64 {
        let mut sum = 0.0;
        for k in 0..16 {
            let (x, y) = (
                30.0 + 0.25 * f64::from(k % 8),
                24.0 + 0.5 * f64::from(k / 8),
            );
            let mut im = disc(x, y, 3.5, colour);
            through_left_sited_420(&mut im, read_as);
            let d = detect(&im, &config);
            assert_eq!(d.blobs.len(), 1, "at ({x}, {y}): {:?}", d.blobs);
            sum += d.blobs[0].x - x;
        }
        sum / 16.0
    };
    let (left, centre) = (mean_dx(Siting::LEFT), mean_dx(Siting::CENTRE));
    // Read where it was sited: 0.000 px. Read midway, as every source was before: the colour,
    // and the marker with it, lands 0.27 px to the right.
    assert!(left.abs() < 0.05, "read left: {left:.3} px");
    assert!(
        centre > 0.15,
        "read midway: {centre:.3} px (the test no longer shows the shift)"
    );
}
