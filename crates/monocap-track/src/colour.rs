//! Colour classes: learned from the init frame's blobs (the thesis's training phase) or fixed by
//! the user, then used to classify every later blob (the testing phase).

use crate::detect::{Blob, chroma_of};
use monocap_core::Colour;

/// Two init blobs whose chroma differ by less than this belong to one class. The palette's
/// closest pair (red/pink) is 0.67 apart and anti-aliased edges shift a blob's mean by < 0.1.
pub const CLASS_MERGE_DISTANCE: f32 = 0.3;
/// A blob farther than this from every class centre is of no known colour (a white lamp, a
/// reflection); half the palette's closest spacing.
pub const CLASS_MAX_DISTANCE: f32 = 0.33;

/// The colour classes of a take: one centre per class in the chroma plane of
/// [`chroma_of`], with a representative RGB for drawing.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourClasses {
    /// Class centres (chroma).
    pub centres: Vec<[f32; 2]>,
    /// A representative colour of each class.
    pub rgb: Vec<[u8; 3]>,
}

impl ColourClasses {
    /// Learns classes from blobs by agglomerative clustering: start with one cluster per blob
    /// and merge the closest pair while they are within [`CLASS_MERGE_DISTANCE`].
    pub fn learn(blobs: &[&Blob]) -> ColourClasses {
        // (sum chroma, sum rgb, count)
        let mut clusters: Vec<([f32; 2], [f32; 3], f32)> =
            blobs.iter().map(|b| (b.chroma, b.rgb, 1.0)).collect();
        loop {
            let mut best: Option<(f32, usize, usize)> = None;
            for i in 0..clusters.len() {
                for j in i + 1..clusters.len() {
                    let ci = centre(&clusters[i]);
                    let cj = centre(&clusters[j]);
                    let d = dist(ci, cj);
                    if d < CLASS_MERGE_DISTANCE && best.is_none_or(|b| d < b.0) {
                        best = Some((d, i, j));
                    }
                }
            }
            let Some((_, i, j)) = best else { break };
            let cj = clusters.remove(j);
            let ci = &mut clusters[i];
            for k in 0..2 {
                ci.0[k] += cj.0[k];
            }
            for k in 0..3 {
                ci.1[k] += cj.1[k];
            }
            ci.2 += cj.2;
        }
        ColourClasses {
            centres: clusters.iter().map(centre).collect(),
            rgb: clusters
                .iter()
                .map(|c| c.1.map(|v| (v / c.2).round().clamp(0.0, 255.0) as u8))
                .collect(),
        }
    }

    /// Classes from colours the user fixed (duplicates collapse into one class).
    pub fn from_colours(colours: &[Colour]) -> ColourClasses {
        let mut out = ColourClasses {
            centres: Vec::new(),
            rgb: Vec::new(),
        };
        for c in colours {
            let ch = chroma_of(c.to_array().map(f32::from));
            if out
                .centres
                .iter()
                .all(|&e| dist(e, ch) >= CLASS_MERGE_DISTANCE)
            {
                out.centres.push(ch);
                out.rgb.push(c.to_array());
            }
        }
        out
    }

    /// Number of classes.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// True when there are no classes.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// The nearest class to a chroma and its distance, if within [`CLASS_MAX_DISTANCE`].
    pub fn classify(&self, chroma: [f32; 2]) -> Option<(usize, f32)> {
        self.centres
            .iter()
            .enumerate()
            .map(|(i, &c)| (i, dist(c, chroma)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|&(_, d)| d <= CLASS_MAX_DISTANCE)
    }

    /// Distance of a chroma from class `class`'s centre (infinite for an unknown class).
    pub fn distance(&self, class: usize, chroma: [f32; 2]) -> f32 {
        self.centres
            .get(class)
            .map_or(f32::INFINITY, |&c| dist(c, chroma))
    }
}

fn centre(c: &([f32; 2], [f32; 3], f32)) -> [f32; 2] {
    [c.0[0] / c.2, c.0[1] / c.2]
}

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::detect::{DetectConfig, detect, draw_disc};
    use monocap_core::{PALETTE, RgbImage};

    #[test]
    fn learns_palette_classes_and_classifies_dim_blobs() {
        let mut im = RgbImage::new(200, 60).unwrap();
        im.fill([10, 10, 10]);
        for (k, (_, c)) in PALETTE.iter().enumerate() {
            draw_disc(&mut im, 20.0 + 35.0 * k as f64, 15.0, 5.0, c.to_array());
            draw_disc(&mut im, 20.0 + 35.0 * k as f64, 40.0, 4.0, c.to_array());
        }
        let d = detect(&im, &DetectConfig::default());
        assert_eq!(d.blobs.len(), 10);
        let refs: Vec<&Blob> = d.blobs.iter().collect();
        let cls = ColourClasses::learn(&refs);
        assert_eq!(cls.len(), 5, "{cls:?}");
        // A half-bright pink still classifies as the pink class; white is no class.
        let pink = cls
            .classify(chroma_of(PALETTE[3].1.to_array().map(f32::from)))
            .unwrap()
            .0;
        assert_eq!(
            cls.classify(chroma_of([128.0, 30.0, 105.0])).unwrap().0,
            pink
        );
        assert!(cls.classify(chroma_of([250.0, 250.0, 245.0])).is_none());
        let fixed = ColourClasses::from_colours(&[PALETTE[0].1, PALETTE[0].1, PALETTE[2].1]);
        assert_eq!(fixed.len(), 2);
    }
}
