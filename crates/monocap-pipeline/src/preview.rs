//! The overlay preview: a strip of a few frames with the markers, their names and the stick
//! figure drawn, so a person can check a take at a glance.

use monocap_core::{MarkerSet, RgbImage};
use monocap_track::Tracks;

/// Keeps a copy of a few evenly spaced frames while the video streams past.
pub struct Collector {
    wanted: Vec<usize>,
    frames: Vec<(usize, RgbImage)>,
}

impl Collector {
    /// Wants `count` frames spread over `total` (when the total is unknown, the first ones).
    pub fn new(total: u64, count: usize) -> Collector {
        let total = total as usize;
        let wanted = if total == 0 {
            (0..count).map(|i| i * 25).collect()
        } else {
            (0..count)
                .map(|i| i * total.saturating_sub(1) / count.saturating_sub(1).max(1))
                .collect()
        };
        Collector {
            wanted,
            frames: Vec::new(),
        }
    }

    /// Offers frame `index`; keeps a copy if it is one of the wanted ones.
    pub fn offer(&mut self, index: usize, image: &RgbImage) {
        if self.wanted.contains(&index) && !self.frames.iter().any(|f| f.0 == index) {
            self.frames.push((index, image.clone()));
        }
    }

    /// The PNG bytes of the strip: the kept frames at half size in rows of three, each with the
    /// tracked markers, names and limbs drawn.
    pub fn strip(&self, set: &MarkerSet, tracks: &Tracks) -> Result<Vec<u8>, String> {
        let shots: Vec<RgbImage> = self
            .frames
            .iter()
            .filter(|(i, _)| *i < tracks.frames.len())
            .map(|(i, im)| {
                let mut o = monocap_track::io::draw_overlay(im, set, &tracks.frames[*i]);
                monocap_track::io::draw_text(
                    &mut o,
                    8.0,
                    8.0,
                    &format!("frame {i}"),
                    [255, 255, 255],
                );
                half(&o)
            })
            .collect();
        let Some(first) = shots.first() else {
            return Err("no frames to preview".into());
        };
        let (w, h) = (first.width(), first.height());
        let cols = shots.len().min(3) as u32;
        let rows = shots.len().div_ceil(3) as u32;
        let mut out = RgbImage::new(w * cols, h * rows).map_err(|e| e.to_string())?;
        for (k, s) in shots.iter().enumerate() {
            let (ox, oy) = ((k as u32 % 3) * w, (k as u32 / 3) * h);
            for y in 0..s.height().min(h) {
                for x in 0..s.width().min(w) {
                    if let Some(p) = s.get(x, y) {
                        out.put(ox + x, oy + y, p);
                    }
                }
            }
        }
        let mut buf = Vec::new();
        image::ImageEncoder::write_image(
            image::codecs::png::PngEncoder::new(&mut buf),
            out.as_bytes(),
            out.width(),
            out.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| e.to_string())?;
        Ok(buf)
    }
}

/// Halves an image by averaging 2x2 blocks.
fn half(im: &RgbImage) -> RgbImage {
    let (w, h) = ((im.width() / 2).max(1), (im.height() / 2).max(1));
    let mut out = RgbImage::new(w, h).unwrap_or_else(|_| im.clone());
    for y in 0..h {
        for x in 0..w {
            let mut acc = [0u32; 3];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                if let Some(p) = im.get(2 * x + dx, 2 * y + dy) {
                    for c in 0..3 {
                        acc[c] += u32::from(p[c]);
                    }
                }
            }
            out.put(x, y, acc.map(|v| ((v + 2) / 4) as u8));
        }
    }
    out
}
