//! Marker detection: a brightness threshold (at least one channel above it), run-based
//! 8-connected component labelling, and per-blob statistics (area, bounding box, intensity-weighted
//! sub-pixel centroid, brightness-robust chroma, second moments for merged-blob detection), and
//! the split of a blob of touching markers of different colours ([`split_by_colour`]).
//!
//! ```
//! use monocap_core::RgbImage;
//! use monocap_track::detect::{detect, DetectConfig};
//! let mut im = RgbImage::new(32, 32).unwrap();
//! for y in 10..13 { for x in 20..23 { im.put(x, y, [255, 40, 30]); } }
//! let d = detect(&im, &DetectConfig::default());
//! assert_eq!(d.blobs.len(), 1);
//! assert!((d.blobs[0].x - 21.0).abs() < 1e-9 && (d.blobs[0].y - 11.0).abs() < 1e-9);
//! ```

use monocap_core::RgbImage;

/// Lowest threshold the automatic choice may return: the renderer's body silhouette stays well
/// under 100 and sensor noise adds a few levels, so anything below would pick up the body.
pub const AUTO_THRESHOLD_MIN: u8 = 90;
/// Highest automatic threshold: fluorescent markers saturate one channel near 250, and blurred
/// markers lose about a third of their peak, so the cut must stay well under that.
pub const AUTO_THRESHOLD_MAX: u8 = 160;
/// Threshold used when the histogram has nothing to split (an all-black frame).
pub const DEFAULT_THRESHOLD: u8 = 128;
/// Smallest blob (pixels) kept before the expected marker size is known: single-pixel noise out.
pub const MIN_AREA_ABSOLUTE: u32 = 3;
/// The histogram samples every `AUTO_SAMPLE_STEP`-th pixel of every `AUTO_SAMPLE_STEP`-th row:
/// enough samples for the two Otsu splits at a sixteenth of the cost.
pub const AUTO_SAMPLE_STEP: usize = 4;
/// A blob bigger than this many expected marker areas is taken as two or more merged markers.
pub const MERGE_AREA_RATIO: f64 = 1.6;
/// A blob this elongated (major/minor axis) and bigger than [`MERGE_AREA_RATIO_ELONGATED`]
/// marker areas is also taken as merged (two discs touching side by side).
pub const MERGE_ELONGATION: f64 = 1.45;
/// Area ratio that, with [`MERGE_ELONGATION`], marks a merged blob.
pub const MERGE_AREA_RATIO_ELONGATED: f64 = 1.25;
/// A blob rounder than this is one marker up to [`MERGE_ROUND_AREA_RATIO`] expected areas:
/// two equal discs whose union reaches [`MERGE_AREA_RATIO`] lie a radius apart, which makes
/// their blob sqrt(1 + 1) ≈ 1.41 times longer than wide, while a single marker nearer the
/// camera than the others (a close camera's hand or elbow) stays round. At 2.5 m from a
/// 320x240 camera, an elbow 1.7 areas big was taken for two markers, and a knee leaving the
/// frame shared its blob from 220 px away (the elbow read 12–15 px off, at the split).
pub const MERGE_ROUND_ELONGATION: f64 = 1.2;
/// Largest area ratio of a round blob still taken as one marker: a marker 1.5 times nearer
/// than the typical one (three markers clustered in a round blob cover more).
pub const MERGE_ROUND_AREA_RATIO: f64 = 2.25;

/// How the brightness threshold is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Threshold {
    /// From the frame's histogram of the per-pixel maximum channel (two Otsu splits, clamped).
    Auto,
    /// A pixel is foreground when its maximum channel is strictly above this value.
    Fixed(u8),
}

/// Detection settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectConfig {
    /// How the threshold is chosen.
    pub threshold: Threshold,
    /// Blobs smaller than this many pixels are dropped as noise.
    pub min_area: u32,
}

impl Default for DetectConfig {
    fn default() -> Self {
        Self {
            threshold: Threshold::Auto,
            min_area: MIN_AREA_ABSOLUTE,
        }
    }
}

/// A half-open pixel rectangle `[x0, x1) x [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl Rect {
    /// The whole image.
    pub fn full(image: &RgbImage) -> Rect {
        Rect {
            x0: 0,
            y0: 0,
            x1: image.width(),
            y1: image.height(),
        }
    }

    /// A square of half-size `r` around (cx, cy), clipped to a `w` x `h` image; `None` if empty.
    pub fn around(cx: f64, cy: f64, r: f64, w: u32, h: u32) -> Option<Rect> {
        let x0 = (cx - r).floor().max(0.0);
        let y0 = (cy - r).floor().max(0.0);
        let x1 = (cx + r).ceil().min(w as f64 - 1.0) + 1.0;
        let y1 = (cy + r).ceil().min(h as f64 - 1.0) + 1.0;
        if !(x1 > x0 && y1 > y0) {
            return None;
        }
        Some(Rect {
            x0: x0 as u32,
            y0: y0 as u32,
            x1: x1 as u32,
            y1: y1 as u32,
        })
    }

    /// True when the two rectangles share at least one pixel.
    pub fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    /// The smallest rectangle holding both.
    pub fn union(&self, o: &Rect) -> Rect {
        Rect {
            x0: self.x0.min(o.x0),
            y0: self.y0.min(o.y0),
            x1: self.x1.max(o.x1),
            y1: self.y1.max(o.y1),
        }
    }

    /// Number of pixels.
    pub fn area(&self) -> u64 {
        u64::from(self.x1.saturating_sub(self.x0)) * u64::from(self.y1.saturating_sub(self.y0))
    }
}

/// One connected bright region.
#[derive(Clone, Debug, PartialEq)]
pub struct Blob {
    /// Intensity-weighted centroid, x (pixels, centre of the top-left pixel at 0).
    pub x: f64,
    /// Intensity-weighted centroid, y.
    pub y: f64,
    /// Number of pixels above the threshold.
    pub area: u32,
    /// Bounding box of those pixels.
    pub bbox: Rect,
    /// Sum of the weights (maximum channel minus threshold): the blob's brightness mass.
    pub mass: f64,
    /// Weighted mean colour (0..255 per channel).
    pub rgb: [f32; 3],
    /// Brightness-robust chroma: opponent colour axes divided by the maximum channel.
    pub chroma: [f32; 2],
    /// Unweighted second central moments (xx, yy, xy) of the pixel positions.
    pub moments: [f64; 3],
    /// The same weighted like the centroid: a pixel just above the threshold weighs 0.5 and the
    /// brightest the most, so unlike the pixel count's they change nearly smoothly as the blob
    /// moves by a fraction of a pixel.
    pub weighted_moments: [f64; 3],
    /// True when the blob touches the border of the searched rectangle that is not the image's
    /// border: it may continue outside, so its statistics are incomplete.
    pub cut: bool,
    /// True for one colour's part of a blob of touching markers ([`split_by_colour`]): part of
    /// its outline is another marker's, so its size says little.
    pub split: bool,
}

/// Variances along the major and minor axes of second moments (xx, yy, xy): their eigenvalues.
fn axis_variances([a, b, c]: [f64; 3]) -> (f64, f64) {
    let tr = a + b;
    let det = a * b - c * c;
    let disc = (tr * tr / 4.0 - det).max(0.0).sqrt();
    (tr / 2.0 + disc, tr / 2.0 - disc)
}

impl Blob {
    /// Variances along the major and minor axes: the eigenvalues of the second moments.
    fn axis_variances(&self) -> (f64, f64) {
        axis_variances(self.moments)
    }

    /// Major/minor axis ratio from the second moments (1 for a disc).
    pub fn elongation(&self) -> f64 {
        let (l1, l2) = self.axis_variances();
        (l1 / l2.max(1e-6)).sqrt()
    }

    /// Radius (px) of the disc whose second moment across the blob's minor axis is the blob's,
    /// from the intensity-weighted moments: the pixel count's jump as the blob moves by a
    /// fraction of a pixel (a still 4 px marker read 0.91–1.01 of its size depending on where
    /// it fell on the grid; weighted, 0.905 for every marker). Motion blur stretches a marker's
    /// image along its path and widens it across far less (2 px of blur on a 5 px disc: 6 %).
    /// A uniform disc of radius r has variance r²/4 along any axis; pixels add 1/12. The
    /// weights (brightness above the threshold) make it read 5–10 % small, alike for all
    /// markers of a take, so the solver's per-marker calibration takes it out.
    pub fn radius_px(&self) -> f64 {
        2.0 * (axis_variances(self.weighted_moments).1 - 1.0 / 12.0)
            .max(0.0)
            .sqrt()
    }

    /// How many markers this blob probably holds, given one marker's expected area in pixels:
    /// 1 for a single marker, 2+ for markers merged by touching.
    pub fn marker_count(&self, expected_area: f64) -> usize {
        if expected_area <= 0.0 {
            return 1;
        }
        let ratio = f64::from(self.area) / expected_area;
        let elongation = self.elongation();
        let round_single = elongation < MERGE_ROUND_ELONGATION && ratio <= MERGE_ROUND_AREA_RATIO;
        if (ratio > MERGE_AREA_RATIO && !round_single)
            || (ratio > MERGE_AREA_RATIO_ELONGATED && elongation > MERGE_ELONGATION)
        {
            (ratio.round() as usize).clamp(2, 4)
        } else {
            1
        }
    }

    /// Hue angle in degrees (0 = red, 120 = green, 240 = blue).
    pub fn hue_deg(&self) -> f64 {
        let h = f64::from(self.chroma[1])
            .atan2(f64::from(self.chroma[0]))
            .to_degrees();
        if h < 0.0 { h + 360.0 } else { h }
    }
}

/// The brightness-robust chroma of an RGB colour: opponent axes (red-cyan, green-blue) divided
/// by the maximum channel, so a marker dimmed by distance or blur keeps the same value.
pub fn chroma_of(rgb: [f32; 3]) -> [f32; 2] {
    let m = rgb[0].max(rgb[1]).max(rgb[2]).max(1.0);
    let a = rgb[0] - 0.5 * (rgb[1] + rgb[2]);
    let b = 0.866_025_4 * (rgb[1] - rgb[2]);
    [a / m, b / m]
}

/// The result of detecting one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Detection {
    /// The threshold used.
    pub threshold: u8,
    /// The blobs, in raster order of their first pixel.
    pub blobs: Vec<Blob>,
}

/// Detects blobs over the whole frame.
pub fn detect(image: &RgbImage, config: &DetectConfig) -> Detection {
    let threshold = match config.threshold {
        Threshold::Fixed(t) => t,
        Threshold::Auto => auto_threshold(image),
    };
    let mut det = Detector::default();
    let mut blobs = Vec::new();
    det.detect_rect(
        image,
        Rect::full(image),
        threshold,
        config.min_area,
        &mut blobs,
    );
    Detection { threshold, blobs }
}

/// The automatic threshold: Otsu on the subsampled histogram of the per-pixel maximum channel
/// splits background from body, a second Otsu above that split separates body from markers;
/// the result is clamped to [`AUTO_THRESHOLD_MIN`]..=[`AUTO_THRESHOLD_MAX`].
pub fn auto_threshold(image: &RgbImage) -> u8 {
    let mut hist = [0u64; 256];
    let w = image.width() as usize;
    for y in (0..image.height() as usize).step_by(AUTO_SAMPLE_STEP) {
        let row = image.row(y as u32);
        for x in (0..w).step_by(AUTO_SAMPLE_STEP) {
            let p = &row[x * 3..x * 3 + 3];
            hist[usize::from(p[0].max(p[1]).max(p[2]))] += 1;
        }
    }
    let Some(t1) = otsu(&hist, 0) else {
        return DEFAULT_THRESHOLD;
    };
    let t = otsu(&hist, usize::from(t1) + 1).unwrap_or(t1);
    t.clamp(AUTO_THRESHOLD_MIN, AUTO_THRESHOLD_MAX)
}

/// Otsu's threshold over `hist[from..]`: the value `t` maximising the between-class variance of
/// `(from..=t)` against `(t+1..)`; `None` when fewer than two values are populated.
fn otsu(hist: &[u64; 256], from: usize) -> Option<u8> {
    let total: u64 = hist[from..].iter().sum();
    let sum: f64 = (from..256).map(|i| i as f64 * hist[i] as f64).sum();
    if total == 0 {
        return None;
    }
    let (mut w0, mut s0) = (0u64, 0f64);
    let mut best = (-1.0f64, None);
    for t in from..255 {
        w0 += hist[t];
        s0 += t as f64 * hist[t] as f64;
        let w1 = total - w0;
        if w0 == 0 || w1 == 0 {
            continue;
        }
        let m0 = s0 / w0 as f64;
        let m1 = (sum - s0) / w1 as f64;
        let v = w0 as f64 * w1 as f64 * (m0 - m1) * (m0 - m1);
        if v > best.0 {
            best = (v, Some(t as u8));
        }
    }
    best.1
}

/// One horizontal run of foreground pixels.
#[derive(Clone, Copy, Debug)]
struct Run {
    y: u32,
    x0: u32,
    x1: u32,
}

/// Reusable scratch buffers, so detecting many windows per frame allocates nothing.
#[derive(Default, Debug)]
pub struct Detector {
    runs: Vec<Run>,
    parent: Vec<u32>,
    slot: Vec<u32>,
    acc: Vec<Acc>,
}

#[derive(Clone, Copy, Default, Debug)]
struct Acc {
    n: u32,
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
    w: f64,
    wx: f64,
    wy: f64,
    wr: f64,
    wg: f64,
    wb: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    syy: f64,
    sxy: f64,
    wxx: f64,
    wyy: f64,
    wxy: f64,
}

/// Pixels per chunk in the fast skip over dark pixels (96 bytes: six SSE registers, one
/// horizontal reduction); the row's tail is skipped as one shorter chunk.
const SKIP_CHUNK_PX: usize = 32;

impl Detector {
    fn find(&mut self, mut i: u32) -> u32 {
        while self.parent[i as usize] != i {
            let p = self.parent[i as usize];
            self.parent[i as usize] = self.parent[p as usize];
            i = p;
        }
        i
    }

    fn union(&mut self, a: u32, b: u32) {
        let ra = self.find(a);
        let rb = self.find(b);
        if ra != rb {
            // Lower index is the root, so a blob's root is its first run (raster order).
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.parent[hi as usize] = lo;
        }
    }

    /// Detects blobs inside `rect` (clipped to the image) whose maximum channel is above
    /// `threshold`, appending those of at least `min_area` pixels to `out`.
    pub fn detect_rect(
        &mut self,
        image: &RgbImage,
        rect: Rect,
        threshold: u8,
        min_area: u32,
        out: &mut Vec<Blob>,
    ) {
        let rect = Rect {
            x0: rect.x0.min(image.width()),
            y0: rect.y0.min(image.height()),
            x1: rect.x1.min(image.width()),
            y1: rect.y1.min(image.height()),
        };
        if rect.area() == 0 {
            return;
        }
        self.runs.clear();
        self.parent.clear();
        let mut prev_start = 0usize;
        let mut prev_end = 0usize;
        for y in rect.y0..rect.y1 {
            let row = &image.row(y)[rect.x0 as usize * 3..rect.x1 as usize * 3];
            let row_start = self.runs.len();
            extract_runs(row, threshold, rect.x0, y, &mut self.runs);
            let row_end = self.runs.len();
            for i in row_start..row_end {
                self.parent.push(i as u32);
            }
            // Join with overlapping runs of the previous row (8-connectivity: diagonal counts).
            let mut j = prev_start;
            for i in row_start..row_end {
                let r = self.runs[i];
                while j < prev_end && self.runs[j].x1 < r.x0 {
                    j += 1;
                }
                let mut k = j;
                while k < prev_end && self.runs[k].x0 <= r.x1 {
                    self.union(i as u32, k as u32);
                    k += 1;
                }
            }
            prev_start = row_start;
            prev_end = row_end;
        }
        let n = self.runs.len();
        if n == 0 {
            return;
        }
        self.slot.clear();
        self.slot.resize(n, u32::MAX);
        self.acc.clear();
        let t = f64::from(threshold);
        for i in 0..n {
            let root = self.find(i as u32) as usize;
            if self.slot[root] == u32::MAX {
                self.slot[root] = self.acc.len() as u32;
                self.acc.push(Acc::empty());
            }
            let r = self.runs[i];
            let a = &mut self.acc[self.slot[root] as usize];
            a.n += r.x1 - r.x0;
            a.x0 = a.x0.min(r.x0);
            a.x1 = a.x1.max(r.x1);
            a.y0 = a.y0.min(r.y);
            a.y1 = a.y1.max(r.y + 1);
            let row = image.row(r.y);
            for x in r.x0..r.x1 {
                a.add(x, r.y, &row[x as usize * 3..x as usize * 3 + 3], t);
            }
        }
        for a in &self.acc {
            if a.n >= min_area.max(1) {
                out.push(a.blob(rect, image));
            }
        }
    }
}

impl Acc {
    /// No pixels yet: the bounding box starts inverted so the first pixel sets it.
    fn empty() -> Acc {
        Acc {
            x0: u32::MAX,
            y0: u32::MAX,
            ..Acc::default()
        }
    }

    /// Adds one pixel at (x, y) of colour `p`, weighted by how far its brightest channel rises
    /// above the threshold `t` (+0.5, so a pixel just above the cut still counts a little: it
    /// is inside the marker).
    #[inline]
    fn add(&mut self, x: u32, y: u32, p: &[u8], t: f64) {
        let (pr, pg, pb) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
        let w = pr.max(pg).max(pb) - t + 0.5;
        let (xf, yf) = (f64::from(x), f64::from(y));
        self.w += w;
        self.wx += w * xf;
        self.wy += w * yf;
        self.wr += w * pr;
        self.wg += w * pg;
        self.wb += w * pb;
        self.sx += xf;
        self.sy += yf;
        self.sxx += xf * xf;
        self.syy += yf * yf;
        self.sxy += xf * yf;
        self.wxx += w * xf * xf;
        self.wyy += w * yf * yf;
        self.wxy += w * xf * yf;
    }

    /// The blob these sums describe, found in `rect` of `image`.
    fn blob(&self, rect: Rect, image: &RgbImage) -> Blob {
        let nf = f64::from(self.n);
        let mx = self.sx / nf;
        let my = self.sy / nf;
        let rgb = [
            (self.wr / self.w) as f32,
            (self.wg / self.w) as f32,
            (self.wb / self.w) as f32,
        ];
        let cut = (self.x0 == rect.x0 && rect.x0 > 0)
            || (self.y0 == rect.y0 && rect.y0 > 0)
            || (self.x1 == rect.x1 && rect.x1 < image.width())
            || (self.y1 == rect.y1 && rect.y1 < image.height());
        Blob {
            x: self.wx / self.w,
            y: self.wy / self.w,
            area: self.n,
            bbox: Rect {
                x0: self.x0,
                y0: self.y0,
                x1: self.x1,
                y1: self.y1,
            },
            mass: self.w,
            rgb,
            chroma: chroma_of(rgb),
            moments: [
                self.sxx / nf - mx * mx,
                self.syy / nf - my * my,
                self.sxy / nf - mx * my,
            ],
            weighted_moments: {
                let (cx, cy) = (self.wx / self.w, self.wy / self.w);
                [
                    self.wxx / self.w - cx * cx,
                    self.wyy / self.w - cy * cy,
                    self.wxy / self.w - cx * cy,
                ]
            },
            cut,
            split: false,
        }
    }
}

/// Splits a blob of touching markers of different colours into one blob per marker: the
/// blob's own pixels (the 8-connected piece of its bounding box that is the blob, not pieces of
/// others reaching into the box) go to the class `classify` gives their colour (pixels of no
/// class, such as the mixed edge where two markers touch, to none), and each 8-connected piece
/// of one class with at least `min_area` pixels becomes a blob (two red markers either side of
/// a green one stay two). `None` unless that gives two or more pieces covering at least half
/// the blob. Detection labels by brightness alone, so a hand resting against the hip's marker
/// made one blob of two markers whose mixed colour matched neither, and the hip was lost for
/// as long as the hand stayed there. The pieces come in the order of [`Blob`]s' bounding boxes
/// (top row, then left column), whichever search found the blob.
pub fn split_by_colour(
    image: &RgbImage,
    blob: &Blob,
    threshold: u8,
    min_area: u32,
    classify: impl Fn([f32; 2]) -> Option<usize>,
) -> Option<Vec<Blob>> {
    let b = blob.bbox;
    let (x1, y1) = (b.x1.min(image.width()), b.y1.min(image.height()));
    if x1 <= b.x0 || y1 <= b.y0 {
        return None;
    }
    let (w, h) = ((x1 - b.x0) as usize, (y1 - b.y0) as usize);
    let pixel = |i: usize| {
        let (x, y) = (b.x0 + (i % w) as u32, b.y0 + (i / w) as u32);
        let row = image.row(y);
        (x, y, &row[x as usize * 3..x as usize * 3 + 3])
    };
    let lit: Vec<bool> = (0..w * h)
        .map(|i| {
            let p = pixel(i).2;
            p[0].max(p[1]).max(p[2]) > threshold
        })
        .collect();
    // The blob is the piece of lit pixels with its own area that spans its whole box.
    let own = pieces(w, h, |i| lit[i].then_some(0))
        .into_iter()
        .find(|piece| {
            let (mut lo_x, mut lo_y, mut hi_x, mut hi_y) = (w, h, 0, 0);
            for &i in piece {
                (lo_x, lo_y) = (lo_x.min(i % w), lo_y.min(i / w));
                (hi_x, hi_y) = (hi_x.max(i % w), hi_y.max(i / w));
            }
            piece.len() == blob.area as usize && (lo_x, lo_y, hi_x, hi_y) == (0, 0, w - 1, h - 1)
        })?;
    let mut class = vec![None; w * h];
    for &i in &own {
        let p = pixel(i).2;
        class[i] = classify(chroma_of([
            f32::from(p[0]),
            f32::from(p[1]),
            f32::from(p[2]),
        ]));
    }
    let t = f64::from(threshold);
    let mut parts: Vec<Blob> = pieces(w, h, |i| class[i])
        .into_iter()
        .filter(|piece| piece.len() >= min_area.max(1) as usize)
        .map(|piece| {
            let mut a = Acc::empty();
            for i in piece {
                let (x, y, p) = pixel(i);
                a.n += 1;
                (a.x0, a.x1) = (a.x0.min(x), a.x1.max(x + 1));
                (a.y0, a.y1) = (a.y0.min(y), a.y1.max(y + 1));
                a.add(x, y, p, t);
            }
            Blob {
                cut: blob.cut,
                split: true,
                ..a.blob(Rect::full(image), image)
            }
        })
        .collect();
    let covered: u32 = parts.iter().map(|p| p.area).sum();
    if parts.len() < 2 || 2 * covered < blob.area {
        return None;
    }
    parts.sort_by_key(|p| (p.bbox.y0, p.bbox.x0, p.bbox.y1, p.bbox.x1, p.area));
    Some(parts)
}

/// The 8-connected pieces of a `w` x `h` grid where `label(i)` is the same `Some` value
/// (pixels `i` in row-major order; `None` belongs to no piece).
fn pieces<L: PartialEq + Copy>(
    w: usize,
    h: usize,
    label: impl Fn(usize) -> Option<L>,
) -> Vec<Vec<usize>> {
    let mut seen = vec![false; w * h];
    let mut out = Vec::new();
    for start in 0..w * h {
        let Some(l) = label(start).filter(|_| !seen[start]) else {
            continue;
        };
        seen[start] = true;
        let mut piece = vec![start];
        let mut k = 0;
        while k < piece.len() {
            let (x, y) = (piece[k] % w, piece[k] / w);
            k += 1;
            for ny in y.saturating_sub(1)..(y + 2).min(h) {
                for nx in x.saturating_sub(1)..(x + 2).min(w) {
                    let j = ny * w + nx;
                    if !seen[j] && label(j) == Some(l) {
                        seen[j] = true;
                        piece.push(j);
                    }
                }
            }
        }
        out.push(piece);
    }
    out
}

/// Appends the runs of pixels whose maximum channel is above `t` in one row segment.
#[inline]
fn extract_runs(row: &[u8], t: u8, x_offset: u32, y: u32, runs: &mut Vec<Run>) {
    let npx = row.len() / 3;
    let mut x = 0usize;
    let mut start: Option<usize> = None;
    while x < npx {
        // Fast skip: a whole chunk of dark pixels while no run is open (the common case).
        if start.is_none() {
            let end = (x + SKIP_CHUNK_PX).min(npx);
            let chunk = &row[x * 3..end * 3];
            if chunk.iter().fold(0u8, |m, &b| m.max(b)) <= t {
                x = end;
                continue;
            }
        }
        let p = &row[x * 3..x * 3 + 3];
        let on = p[0].max(p[1]).max(p[2]) > t;
        match (on, start) {
            (true, None) => start = Some(x),
            (false, Some(s)) => {
                runs.push(Run {
                    y,
                    x0: x_offset + s as u32,
                    x1: x_offset + x as u32,
                });
                start = None;
            }
            _ => {}
        }
        x += 1;
    }
    if let Some(s) = start {
        runs.push(Run {
            y,
            x0: x_offset + s as u32,
            x1: x_offset + npx as u32,
        });
    }
}

/// Test helper and renderer-free fixture: draws an anti-aliased disc of colour `rgb` at (cx, cy)
/// with radius `r`, blending over what is there by exact-ish pixel coverage (16x16 supersampling).
pub fn draw_disc(image: &mut RgbImage, cx: f64, cy: f64, r: f64, rgb: [u8; 3]) {
    const SS: usize = 16;
    let x0 = (cx - r - 1.0).floor().max(0.0) as u32;
    let y0 = (cy - r - 1.0).floor().max(0.0) as u32;
    let x1 = ((cx + r + 1.0).ceil().max(0.0) as u32).min(image.width().saturating_sub(1));
    let y1 = ((cy + r + 1.0).ceil().max(0.0) as u32).min(image.height().saturating_sub(1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let mut hit = 0usize;
            for sy in 0..SS {
                for sx in 0..SS {
                    let px = f64::from(x) - 0.5 + (sx as f64 + 0.5) / SS as f64;
                    let py = f64::from(y) - 0.5 + (sy as f64 + 0.5) / SS as f64;
                    if (px - cx).powi(2) + (py - cy).powi(2) <= r * r {
                        hit += 1;
                    }
                }
            }
            if hit == 0 {
                continue;
            }
            let c = hit as f64 / (SS * SS) as f64;
            let Some(old) = image.get(x, y) else { continue };
            let mut px = [0u8; 3];
            for k in 0..3 {
                px[k] = (c * f64::from(rgb[k]) + (1.0 - c) * f64::from(old[k])).round() as u8;
            }
            image.put(x, y, px);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn subpixel_centroid_of_antialiased_discs() {
        // Ground truth is where we drew the discs; RMSE must be well under the 0.25 px target.
        let mut seed = 7u64;
        let mut se = 0.0;
        let mut n = 0;
        for _ in 0..40 {
            let mut im = RgbImage::new(64, 64).unwrap();
            im.fill([20, 20, 20]);
            let cx = 20.0 + 20.0 * lcg(&mut seed);
            let cy = 20.0 + 20.0 * lcg(&mut seed);
            let r = 3.0 + 5.0 * lcg(&mut seed);
            draw_disc(&mut im, cx, cy, r, [50, 110, 255]);
            let d = detect(&im, &DetectConfig::default());
            assert_eq!(d.blobs.len(), 1, "r={r}");
            let b = &d.blobs[0];
            se += (b.x - cx).powi(2) + (b.y - cy).powi(2);
            n += 1;
        }
        let rmse = (se / n as f64).sqrt();
        assert!(rmse < 0.1, "rmse {rmse}");
    }

    #[test]
    fn a_blobs_radius_is_its_width_even_blurred_and_a_hidden_part_narrows_it() {
        let white = [240u8, 240, 240];
        let one = |draw: &dyn Fn(&mut RgbImage)| {
            let mut im = RgbImage::new(80, 64).unwrap();
            im.fill([20, 20, 20]);
            draw(&mut im);
            let d = detect(&im, &DetectConfig::default());
            assert_eq!(d.blobs.len(), 1, "{:?}", d.blobs);
            d.blobs[0].clone()
        };
        let whole = one(&|im| draw_disc(im, 30.3, 30.6, 5.0, white));
        assert!((whole.radius_px() - 5.0).abs() < 0.3, "{whole:?}");
        // The radius follows the disc's size: a 6 px disc reads 1.5 times a 4 px one.
        let (small, big) = (
            one(&|im| draw_disc(im, 30.3, 30.6, 4.0, white)),
            one(&|im| draw_disc(im, 30.3, 30.6, 6.0, white)),
        );
        let ratio = big.radius_px() / small.radius_px();
        assert!((ratio - 1.5).abs() < 0.05, "{ratio}");
        // Motion blur of 2 px, about the longest the tracker reads radii for (elongation 1.2):
        // 6 % wider than the disc.
        let blurred = one(&|im| {
            for k in 0..=4 {
                draw_disc(im, 29.3 + 0.5 * k as f64, 30.6, 5.0, white);
            }
        });
        assert!((1.1..1.2).contains(&blurred.elongation()), "{blurred:?}");
        let wider = blurred.radius_px() / whole.radius_px() - 1.0;
        assert!((0.0..0.07).contains(&wider), "{wider}");
        // A disc partly hidden behind a straight edge reads narrower: what the tracker's
        // roundness limit is for.
        let cut = one(&|im| {
            draw_disc(im, 30.3, 30.6, 5.0, white);
            for y in 20..42 {
                for x in 33..40 {
                    im.put(x, y, [20, 20, 20]);
                }
            }
        });
        assert!(cut.radius_px() < 0.9 * whole.radius_px(), "{cut:?}");
        assert!(cut.elongation() > 1.2, "{cut:?}");
    }

    #[test]
    fn touching_markers_of_two_colours_split_into_one_blob_each() {
        let (green, red, blue) = ([38u8, 243, 67], [243u8, 38, 28], [40u8, 60, 250]);
        let chroma = |c: [u8; 3]| chroma_of(c.map(f32::from));
        let classes = [chroma(green), chroma(red), chroma(blue)];
        let classify = |c: [f32; 2]| {
            classes
                .iter()
                .position(|k| (k[0] - c[0]).hypot(k[1] - c[1]) < 0.33)
        };
        let dark = || {
            let mut im = RgbImage::new(80, 64).unwrap();
            im.fill([20, 20, 20]);
            im
        };
        let biggest = |d: &Detection| d.blobs.iter().max_by_key(|b| b.area).unwrap().clone();
        // A red disc partly over a green one (drawn second, it hides part of the green): one
        // blob by brightness, whose mixed colour is neither's.
        let mut im = dark();
        draw_disc(&mut im, 28.0, 30.0, 5.0, green);
        draw_disc(&mut im, 36.0, 31.0, 5.0, red);
        let d = detect(&im, &DetectConfig::default());
        assert_eq!(d.blobs.len(), 1);
        assert!(classify(d.blobs[0].chroma).is_none(), "{:?}", d.blobs[0]);
        let parts = split_by_colour(&im, &d.blobs[0], d.threshold, 4, classify).expect("split");
        assert_eq!(parts.len(), 2, "{parts:?}");
        assert!(parts.iter().all(|p| p.split) && !d.blobs[0].split);
        // The red disc is whole; the green one's visible part has its centroid pulled away
        // from the red, left of its centre.
        let (g, r) = (&parts[0], &parts[1]);
        assert!((r.x - 36.0).hypot(r.y - 31.0) < 0.5, "{r:?}");
        assert!(
            g.x < 27.8 && g.x > 26.0 && (g.y - 30.0).abs() < 0.6,
            "{g:?}"
        );
        // Other markers inside the merged blob's bounding box are not its pixels: a blue one
        // and a separate green one in the corners of an L-shaped red-and-green blob.
        let mut im = dark();
        draw_disc(&mut im, 20.0, 20.0, 5.0, red);
        draw_disc(&mut im, 27.0, 20.0, 5.0, green);
        draw_disc(&mut im, 20.0, 27.0, 5.0, red);
        draw_disc(&mut im, 20.0, 34.0, 5.0, red);
        draw_disc(&mut im, 28.5, 37.0, 2.0, blue);
        draw_disc(&mut im, 29.0, 31.0, 2.5, green);
        let d = detect(&im, &DetectConfig::default());
        assert_eq!(d.blobs.len(), 3, "{:?}", d.blobs);
        let l = biggest(&d);
        assert!(l.bbox.x1 > 30 && l.bbox.y1 > 38, "{l:?}");
        let parts = split_by_colour(&im, &l, d.threshold, 4, classify).expect("split");
        assert_eq!(parts.len(), 2, "{parts:?}");
        assert!(
            parts.iter().all(|p| classify(p.chroma) != Some(2)),
            "{parts:?}"
        );
        let g = parts
            .iter()
            .find(|p| classify(p.chroma) == Some(0))
            .unwrap();
        assert!(
            g.x > 27.0 && g.x < 29.0 && (g.y - 20.0).abs() < 1.0,
            "{g:?}"
        );
        // Two red markers either side of a green one stay two red blobs.
        let mut im = dark();
        draw_disc(&mut im, 21.0, 30.0, 5.0, red);
        draw_disc(&mut im, 30.0, 30.0, 5.0, green);
        draw_disc(&mut im, 39.0, 30.0, 5.0, red);
        let d = detect(&im, &DetectConfig::default());
        assert_eq!(d.blobs.len(), 1);
        let parts = split_by_colour(&im, &d.blobs[0], d.threshold, 4, classify).expect("split");
        assert_eq!(parts.len(), 3, "{parts:?}");
        assert!(
            (parts[0].x - 21.0).abs() < 1.0 && (parts[2].x - 39.0).abs() < 1.0,
            "{parts:?}"
        );
        // One colour only: nothing to split.
        let mut one = dark();
        draw_disc(&mut one, 30.0, 30.0, 5.0, green);
        let d = detect(&one, &DetectConfig::default());
        assert!(split_by_colour(&one, &d.blobs[0], d.threshold, 4, classify).is_none());
    }

    #[test]
    fn eight_connectivity_and_u_shapes() {
        let mut im = RgbImage::new(10, 10).unwrap();
        // A diagonal line is one blob under 8-connectivity.
        for i in 0..5 {
            im.put(i, i, [255, 255, 255]);
        }
        // A U shape whose arms join only at the bottom: one blob (needs union across runs).
        for y in 0..5 {
            im.put(6, y, [200, 0, 0]);
            im.put(9, y, [200, 0, 0]);
        }
        for x in 6..10 {
            im.put(x, 5, [200, 0, 0]);
        }
        let d = detect(
            &im,
            &DetectConfig {
                threshold: Threshold::Fixed(100),
                min_area: 1,
            },
        );
        assert_eq!(d.blobs.len(), 2, "{:?}", d.blobs);
        let u = d.blobs.iter().find(|b| b.area == 14).expect("U blob");
        assert_eq!(
            u.bbox,
            Rect {
                x0: 6,
                y0: 0,
                x1: 10,
                y1: 6
            }
        );
    }

    #[test]
    fn threshold_splits_body_from_markers_and_noise_filter() {
        let mut im = RgbImage::new(120, 120).unwrap();
        im.fill([5, 5, 5]);
        for y in 20..110 {
            for x in 40..80 {
                im.put(x, y, [70, 70, 70]);
            }
        }
        draw_disc(&mut im, 60.0, 50.0, 5.0, [255, 40, 30]);
        draw_disc(&mut im, 10.0, 10.0, 5.0, [40, 255, 70]);
        im.put(100, 100, [255, 255, 255]); // one hot pixel
        let t = auto_threshold(&im);
        assert!(
            (AUTO_THRESHOLD_MIN..=AUTO_THRESHOLD_MAX).contains(&t),
            "{t}"
        );
        let d = detect(&im, &DetectConfig::default());
        assert_eq!(d.blobs.len(), 2, "threshold {t}: {:?}", d.blobs);
        let red = d.blobs.iter().find(|b| b.hue_deg() < 20.0).expect("red");
        assert!((red.x - 60.0).abs() < 0.15 && (red.y - 50.0).abs() < 0.15);
        let green = d
            .blobs
            .iter()
            .find(|b| (100.0..150.0).contains(&b.hue_deg()));
        assert!(green.is_some());
    }

    #[test]
    fn chroma_is_brightness_robust() {
        let a = chroma_of([255.0, 60.0, 210.0]);
        let b = chroma_of([128.0, 30.0, 105.0]);
        assert!((a[0] - b[0]).abs() < 0.01 && (a[1] - b[1]).abs() < 0.01);
        let grey = chroma_of([200.0, 200.0, 200.0]);
        assert!(grey[0].abs() < 1e-6 && grey[1].abs() < 1e-6);
    }

    #[test]
    fn a_round_blob_of_a_nearer_marker_is_one_marker() {
        // Radius 5 is the typical marker; 6.5 (1.7 areas) is one nearer the camera, and two
        // discs of 5 a radius apart cover about as much but are long.
        let mut im = RgbImage::new(100, 40).unwrap();
        draw_disc(&mut im, 15.0, 20.0, 5.0, [255, 40, 30]);
        draw_disc(&mut im, 40.0, 20.0, 6.5, [255, 40, 30]);
        draw_disc(&mut im, 70.0, 20.0, 5.0, [255, 40, 30]);
        draw_disc(&mut im, 75.5, 20.0, 5.0, [255, 40, 30]);
        let d = detect(&im, &DetectConfig::default());
        assert_eq!(d.blobs.len(), 3, "{:?}", d.blobs);
        let at = |x: f64| d.blobs.iter().find(|b| (b.x - x).abs() < 4.0).unwrap();
        let expected = f64::from(at(15.0).area);
        let (near, pair) = (at(40.0), at(72.75));
        let ratio = |b: &Blob| f64::from(b.area) / expected;
        assert!(ratio(near) > MERGE_AREA_RATIO, "{}", ratio(near));
        assert!(ratio(pair) > MERGE_AREA_RATIO, "{}", ratio(pair));
        assert_eq!(near.marker_count(expected), 1);
        assert_eq!(pair.marker_count(expected), 2);
    }

    #[test]
    fn merged_blob_is_recognised_and_window_cut_flagged() {
        let mut im = RgbImage::new(80, 40).unwrap();
        draw_disc(&mut im, 30.0, 20.0, 5.0, [255, 40, 30]);
        draw_disc(&mut im, 39.0, 20.0, 5.0, [255, 40, 30]);
        draw_disc(&mut im, 65.0, 20.0, 5.0, [255, 40, 30]);
        let d = detect(&im, &DetectConfig::default());
        assert_eq!(d.blobs.len(), 2);
        let single = d.blobs.iter().find(|b| b.x > 60.0).unwrap();
        let expected = f64::from(single.area);
        let merged = d.blobs.iter().find(|b| b.x < 60.0).unwrap();
        assert_eq!(merged.marker_count(expected), 2);
        assert_eq!(single.marker_count(expected), 1);
        let mut det = Detector::default();
        let mut out = Vec::new();
        let win = Rect {
            x0: 55,
            y0: 0,
            x1: 66,
            y1: 40,
        };
        det.detect_rect(&im, win, 128, 1, &mut out);
        assert_eq!(out.len(), 1);
        assert!(out[0].cut);
    }
}
