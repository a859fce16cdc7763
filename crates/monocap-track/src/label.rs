//! Init-pose labelling: the actor stands in a T-pose facing the camera; each marker name is
//! assigned to a blob by fitting a T-pose template (scale + translation, least squares) and a
//! global assignment, for `full12`, `upper7` and user sets (placed by name keywords and, for
//! markers no keyword names, through the limb graph). The actor's left is the image's right.

use crate::TrackError;
use crate::assign::{INFEASIBLE, hungarian};
use crate::colour::{CLASS_MAX_DISTANCE, ColourClasses};
use crate::detect::{Blob, DetectConfig, Detection, Threshold, chroma_of, detect};
use monocap_core::{MarkerSet, RgbImage};
use std::path::Path;

/// Blobs smaller than this fraction of the median marker area are noise (a marker seen at an
/// angle or half-occluded still keeps well over a quarter of its area).
pub const MIN_AREA_FRACTION: f64 = 0.25;
/// A labelled blob may sit this far (in template metres, ~a forearm's third) from where the
/// fitted template puts its marker; farther means the pose is not the expected T-pose.
pub const LABEL_TOLERANCE_M: f64 = 0.17;
/// Fit iterations (assignment, then least-squares refit); the fit settles in two or three.
const FIT_ITERATIONS: usize = 6;

/// Everything the tracker learns from the init frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// The marker set; every per-marker table uses its order.
    pub marker_set: MarkerSet,
    /// The colour classes seen (or fixed by the user).
    pub classes: ColourClasses,
    /// The colour class of each marker.
    pub marker_class: Vec<usize>,
    /// Each marker's position in the init frame (pixels).
    pub init_positions: Vec<[f64; 2]>,
    /// Each marker's blob area in the init frame (pixels), the size the noise filter scales by.
    pub marker_area: Vec<f64>,
    /// Length of each limb of `marker_set.limbs` in the init frame (pixels); the solver needs
    /// these for depth.
    pub limb_lengths_px: Vec<f64>,
    /// Index of the init frame.
    pub frame: usize,
    /// The detection threshold chosen on the init frame.
    pub threshold: u8,
    /// Frame size.
    pub width: u32,
    /// Frame height.
    pub height: u32,
}

impl Calibration {
    /// The median init marker area (pixels).
    pub fn median_area(&self) -> f64 {
        median(&self.marker_area)
    }

    /// Checks that the per-marker tables match the marker set (a calibration built by hand or
    /// loaded from elsewhere); [`label_init`] always returns a consistent one.
    pub fn check(&self) -> Result<(), TrackError> {
        let n = self.marker_set.markers.len();
        let bad = |what: &str, len: usize, want: usize| {
            TrackError::Invalid(format!(
                "calibration of marker set {:?}: {what} has {len} entries, expected {want}",
                self.marker_set.name
            ))
        };
        if self.marker_class.len() != n {
            return Err(bad("marker_class", self.marker_class.len(), n));
        }
        if self.init_positions.len() != n {
            return Err(bad("init_positions", self.init_positions.len(), n));
        }
        if self.marker_area.len() != n {
            return Err(bad("marker_area", self.marker_area.len(), n));
        }
        let limbs = self.marker_set.limbs.len();
        if self.limb_lengths_px.len() != limbs {
            return Err(bad("limb_lengths_px", self.limb_lengths_px.len(), limbs));
        }
        if let Some(&c) = self.marker_class.iter().find(|&&c| c >= self.classes.len()) {
            return Err(TrackError::Invalid(format!(
                "calibration: colour class {c} does not exist ({} classes)",
                self.classes.len()
            )));
        }
        if self
            .marker_set
            .limbs
            .iter()
            .any(|l| l.parent >= n || l.child >= n)
        {
            return Err(TrackError::Invalid(
                "calibration: a limb names a marker outside the set".into(),
            ));
        }
        if self.init_positions.iter().flatten().any(|v| !v.is_finite()) {
            return Err(TrackError::Invalid(
                "calibration: an init position is not finite".into(),
            ));
        }
        Ok(())
    }

    /// The calibration as JSON text (calibration.json of a take folder), so later stages and
    /// re-tracking can reuse it without the init frame.
    pub fn to_json(&self) -> String {
        let file = CalibrationFile {
            marker_set: SetFile {
                name: self.marker_set.name.clone(),
                markers: self
                    .marker_set
                    .markers
                    .iter()
                    .map(|m| MarkerFile {
                        name: m.name.clone(),
                        joints: m.joints.clone(),
                        colour: m.colour.map(|c| c.to_array()),
                    })
                    .collect(),
                limbs: self
                    .marker_set
                    .limbs
                    .iter()
                    .map(|l| [l.parent, l.child])
                    .collect(),
            },
            class_centres: self.classes.centres.clone(),
            class_rgb: self.classes.rgb.clone(),
            marker_class: self.marker_class.clone(),
            init_positions: self.init_positions.clone(),
            marker_area: self.marker_area.clone(),
            limb_lengths_px: self.limb_lengths_px.clone(),
            frame: self.frame,
            threshold: self.threshold,
            width: self.width,
            height: self.height,
        };
        serde_json::to_string_pretty(&file).unwrap_or_default()
    }

    /// Reads [`Calibration::to_json`] text back; `source` names the file in errors. The result
    /// is checked with [`Calibration::check`].
    pub fn from_json(text: &str, source: &str) -> Result<Calibration, TrackError> {
        let f: CalibrationFile = serde_json::from_str(text).map_err(|e| TrackError::Parse {
            path: source.into(),
            line: e.line(),
            message: e.to_string(),
        })?;
        let n = f.marker_set.markers.len();
        let mut limbs = Vec::new();
        for [p, c] in f.marker_set.limbs {
            if p >= n || c >= n {
                return Err(TrackError::Invalid(format!(
                    "{source}: limb {p} -> {c} names a marker outside the {n} markers"
                )));
            }
            limbs.push(monocap_core::Limb {
                parent: p,
                child: c,
            });
        }
        let marker_set = MarkerSet {
            name: f.marker_set.name,
            markers: f
                .marker_set
                .markers
                .into_iter()
                .map(|m| monocap_core::Marker {
                    name: m.name,
                    joints: m.joints,
                    colour: m.colour.map(|[r, g, b]| monocap_core::Colour::rgb(r, g, b)),
                })
                .collect(),
            limbs,
        };
        marker_set
            .check_forest()
            .map_err(|e| TrackError::Invalid(format!("{source}: {e}")))?;
        if f.class_centres.len() != f.class_rgb.len() {
            return Err(TrackError::Invalid(format!(
                "{source}: {} class centres but {} class colours",
                f.class_centres.len(),
                f.class_rgb.len()
            )));
        }
        let cal = Calibration {
            marker_set,
            classes: ColourClasses {
                centres: f.class_centres,
                rgb: f.class_rgb,
            },
            marker_class: f.marker_class,
            init_positions: f.init_positions,
            marker_area: f.marker_area,
            limb_lengths_px: f.limb_lengths_px,
            frame: f.frame,
            threshold: f.threshold,
            width: f.width,
            height: f.height,
        };
        cal.check()?;
        Ok(cal)
    }

    /// The noise filter's minimum blob area for this take.
    pub fn min_area(&self) -> u32 {
        ((self.median_area() * MIN_AREA_FRACTION).floor() as u32)
            .max(crate::detect::MIN_AREA_ABSOLUTE)
    }
}

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct CalibrationFile {
    marker_set: SetFile,
    class_centres: Vec<[f32; 2]>,
    class_rgb: Vec<[u8; 3]>,
    marker_class: Vec<usize>,
    init_positions: Vec<[f64; 2]>,
    marker_area: Vec<f64>,
    limb_lengths_px: Vec<f64>,
    frame: usize,
    threshold: u8,
    width: u32,
    height: u32,
}

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SetFile {
    name: String,
    markers: Vec<MarkerFile>,
    limbs: Vec<[usize; 2]>,
}

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct MarkerFile {
    name: String,
    #[serde(default)]
    joints: Vec<String>,
    #[serde(default)]
    colour: Option<[u8; 3]>,
}

/// Where a marker sits in the canonical T-pose facing the camera, in metres: x toward the
/// image's right (the actor's left), y down, origin between the hips.
pub fn template_position(name: &str) -> Option<[f64; 2]> {
    let n = name.to_ascii_lowercase();
    let side = if n.starts_with("l_")
        || n.starts_with("left")
        || n.ends_with("_l")
        || n.contains("left")
    {
        1.0
    } else if n.starts_with("r_")
        || n.starts_with("right")
        || n.ends_with("_r")
        || n.contains("right")
    {
        -1.0
    } else {
        0.0
    };
    let has = |k: &[&str]| k.iter().any(|w| n.contains(w));
    let (x, y) = if has(&["hand", "wrist", "finger"]) {
        (0.72, -0.50)
    } else if has(&["elbow", "forearm"]) {
        (0.45, -0.50)
    } else if has(&["shoulder", "arm", "clav", "collar"]) {
        (0.18, -0.50)
    } else if has(&["knee", "shin", "leg"]) && !has(&["upleg", "upper"]) {
        (0.10, 0.45)
    } else if has(&["foot", "ankle", "toe", "heel"]) {
        (0.10, 0.88)
    } else if has(&["hip", "thigh", "upleg", "pelvis", "root", "waist"]) {
        (0.10, 0.0)
    } else if has(&["head", "forehead"]) {
        (0.0, -0.78)
    } else if has(&["neck", "chest", "spine", "torso", "sternum", "back"]) {
        (0.0, -0.45)
    } else {
        return None;
    };
    Some([x * side, y])
}

/// Template positions for every marker of a set: by keyword, then through the limb graph for
/// markers whose names say nothing (placed one typical segment beyond their parent, continuing
/// the grandparent → parent direction). `Err` lists the markers that could not be placed.
pub fn template_for(set: &MarkerSet) -> Result<Vec<[f64; 2]>, TrackError> {
    let n = set.markers.len();
    let mut pos: Vec<Option<[f64; 2]>> = set
        .markers
        .iter()
        .map(|m| template_position(&m.name))
        .collect();
    let parents = set.parents();
    for _ in 0..n {
        for i in 0..n {
            if pos[i].is_some() {
                continue;
            }
            let Some(p) = parents[i] else { continue };
            let Some(pp) = pos[p] else { continue };
            let dir = parents[p]
                .and_then(|g| pos[g])
                .map(|g| [pp[0] - g[0], pp[1] - g[1]])
                .filter(|d| d[0].hypot(d[1]) > 1e-9)
                .unwrap_or([0.0, 1.0]);
            let len = dir[0].hypot(dir[1]);
            // A typical segment (0.27 m, upper arm / forearm) along the parent's direction.
            pos[i] = Some([pp[0] + dir[0] / len * 0.27, pp[1] + dir[1] / len * 0.27]);
        }
    }
    let missing: Vec<&str> = (0..n)
        .filter(|&i| pos[i].is_none())
        .map(|i| set.markers[i].name.as_str())
        .collect();
    if !missing.is_empty() {
        return Err(TrackError::Label {
            message: format!(
                "marker set {:?}: cannot place {} in the T-pose template (names say no body part \
                 and no parent limb leads to a placed marker)",
                set.name,
                missing.join(", ")
            ),
        });
    }
    Ok(pos.into_iter().flatten().collect())
}

/// Options for [`label_init`].
#[derive(Clone, Debug, Default)]
pub struct LabelConfig {
    /// Threshold for the init frame (automatic by default).
    pub threshold: Option<u8>,
    /// Where to write the annotated init frame when labelling fails.
    pub annotate_on_failure: Option<std::path::PathBuf>,
}

/// Labels the init frame (index `frame`): detects, learns colour classes, fits the T-pose and
/// returns the calibration. On failure the error lists the blobs found and where, and an
/// annotated PNG is written if [`LabelConfig::annotate_on_failure`] is set.
pub fn label_init(
    image: &RgbImage,
    frame: usize,
    set: &MarkerSet,
    config: &LabelConfig,
) -> Result<Calibration, TrackError> {
    let det = detect(
        image,
        &DetectConfig {
            threshold: config.threshold.map_or(Threshold::Auto, Threshold::Fixed),
            min_area: crate::detect::MIN_AREA_ABSOLUTE,
        },
    );
    let result = label_detection(&det, image, frame, set);
    if let (Err(_), Some(path)) = (&result, &config.annotate_on_failure) {
        write_init_annotation(image, &det.blobs, &[], set, path)?;
    }
    result
}

fn label_detection(
    det: &Detection,
    image: &RgbImage,
    frame: usize,
    set: &MarkerSet,
) -> Result<Calibration, TrackError> {
    let n = set.markers.len();
    let template = template_for(set)?;
    let describe = |blobs: &[&Blob]| -> String {
        blobs
            .iter()
            .enumerate()
            .map(|(i, b)| {
                format!(
                    "#{i} at ({:.1}, {:.1}) area {} colour rgb({:.0},{:.0},{:.0})",
                    b.x, b.y, b.area, b.rgb[0], b.rgb[1], b.rgb[2]
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    // Noise filter relative to the marker size: the median of the n largest blobs.
    let mut areas: Vec<f64> = det.blobs.iter().map(|b| f64::from(b.area)).collect();
    areas.sort_by(|a, b| b.total_cmp(a));
    areas.truncate(n);
    let med = median(&areas);
    let blobs: Vec<&Blob> = det
        .blobs
        .iter()
        .filter(|b| f64::from(b.area) >= med * MIN_AREA_FRACTION)
        .collect();
    if blobs.len() < n {
        return Err(TrackError::Label {
            message: format!(
                "marker set {:?} has {n} markers but the init frame (threshold {}) shows {} \
                 blob(s): {}",
                set.name,
                det.threshold,
                blobs.len(),
                describe(&blobs)
            ),
        });
    }
    let fixed: Vec<Option<[f32; 2]>> = set
        .markers
        .iter()
        .map(|m| m.colour.map(|c| chroma_of(c.to_array().map(f32::from))))
        .collect();
    // Initial fit: match the spread of the n biggest blobs to the template's spread.
    let mut biggest = blobs.clone();
    biggest.sort_by_key(|b| std::cmp::Reverse(b.area));
    biggest.truncate(n);
    let (bm, bs) = centre_spread(biggest.iter().map(|b| [b.x, b.y]));
    let (tm, ts) = centre_spread(template.iter().copied());
    let mut s = [bs / ts.max(1e-9); 2];
    let mut t = [bm[0] - s[0] * tm[0], bm[1] - s[1] * tm[1]];
    let m = blobs.len();
    let mut assignment = vec![0usize; n];
    for iter in 0..FIT_ITERATIONS {
        let mut cost = vec![0.0; n * m];
        for i in 0..n {
            let px = s[0] * template[i][0] + t[0];
            let py = s[1] * template[i][1] + t[1];
            for (j, b) in blobs.iter().enumerate() {
                let mut c = (b.x - px).powi(2) + (b.y - py).powi(2);
                if let Some(fc) = fixed[i] {
                    let d = ((b.chroma[0] - fc[0]).powi(2) + (b.chroma[1] - fc[1]).powi(2)).sqrt();
                    if d > CLASS_MAX_DISTANCE {
                        c += INFEASIBLE;
                    }
                }
                cost[i * m + j] = c;
            }
        }
        assignment = hungarian(&cost, n, m);
        // Refit scale and translation by least squares on the pairs; anisotropic once the fit
        // has settled and the template spans both axes (the actor's proportions differ).
        let pairs: Vec<([f64; 2], [f64; 2])> = (0..n)
            .map(|i| {
                (
                    template[i],
                    [blobs[assignment[i]].x, blobs[assignment[i]].y],
                )
            })
            .collect();
        let spread = |k: usize| {
            let lo = template.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
            let hi = template
                .iter()
                .map(|p| p[k])
                .fold(f64::NEG_INFINITY, f64::max);
            hi - lo
        };
        if iter >= 2 && spread(0) > 0.3 && spread(1) > 0.3 {
            for k in 0..2 {
                let (sk, tk) = fit_1d(pairs.iter().map(|(a, b)| (a[k], b[k])));
                s[k] = sk;
                t[k] = tk;
            }
        } else {
            let (sc, tr) = fit_iso(&pairs);
            s = [sc, sc];
            t = tr;
        }
    }
    let scale = (s[0].abs() + s[1].abs()) / 2.0;
    let tol = LABEL_TOLERANCE_M * scale;
    let mut bad = Vec::new();
    for i in 0..n {
        let b = blobs[assignment[i]];
        let px = s[0] * template[i][0] + t[0];
        let py = s[1] * template[i][1] + t[1];
        let r = (b.x - px).hypot(b.y - py);
        let colour_bad = fixed[i].is_some_and(|fc| {
            ((b.chroma[0] - fc[0]).powi(2) + (b.chroma[1] - fc[1]).powi(2)).sqrt()
                > CLASS_MAX_DISTANCE
        });
        if r > tol || colour_bad {
            bad.push(format!(
                "{} expected near ({px:.0}, {py:.0}), nearest fit blob at ({:.1}, {:.1}) is {r:.0} px \
                 away (tolerance {tol:.0}){}",
                set.markers[i].name,
                b.x,
                b.y,
                if colour_bad { ", wrong colour" } else { "" }
            ));
        }
    }
    if !(s[0] > 0.0 && s[1] > 0.0) {
        bad.push(format!(
            "the fitted T-pose is mirrored or degenerate (scale {:.2}, {:.2})",
            s[0], s[1]
        ));
    }
    if !bad.is_empty() {
        return Err(TrackError::Label {
            message: format!(
                "the init frame does not look like marker set {:?} in a T-pose facing the camera: \
                 {}. Found {} blob(s): {}",
                set.name,
                bad.join("; "),
                blobs.len(),
                describe(&blobs)
            ),
        });
    }
    let classes = if fixed.iter().all(Option::is_some) {
        ColourClasses::from_colours(
            &set.markers
                .iter()
                .filter_map(|m| m.colour)
                .collect::<Vec<_>>(),
        )
    } else {
        let chosen: Vec<&Blob> = assignment.iter().map(|&j| blobs[j]).collect();
        ColourClasses::learn(&chosen)
    };
    let mut marker_class = Vec::with_capacity(n);
    for i in 0..n {
        let b = blobs[assignment[i]];
        let (c, _) = classes
            .classify(b.chroma)
            .ok_or_else(|| TrackError::Label {
                message: format!(
                    "marker {} (blob at ({:.1}, {:.1}), rgb({:.0},{:.0},{:.0})) matches no colour class",
                    set.markers[i].name, b.x, b.y, b.rgb[0], b.rgb[1], b.rgb[2]
                ),
            })?;
        marker_class.push(c);
    }
    let init_positions: Vec<[f64; 2]> = assignment
        .iter()
        .map(|&j| [blobs[j].x, blobs[j].y])
        .collect();
    let limb_lengths_px = set
        .limbs
        .iter()
        .map(|l| {
            let a = init_positions[l.parent];
            let b = init_positions[l.child];
            (a[0] - b[0]).hypot(a[1] - b[1])
        })
        .collect();
    Ok(Calibration {
        marker_set: set.clone(),
        classes,
        marker_class,
        marker_area: assignment
            .iter()
            .map(|&j| f64::from(blobs[j].area))
            .collect(),
        init_positions,
        limb_lengths_px,
        frame,
        threshold: det.threshold,
        width: image.width(),
        height: image.height(),
    })
}

/// Writes the init frame with every blob circled and numbered, and the labels given (marker
/// index → position) drawn by name, so a person can see why labelling failed.
pub fn write_init_annotation(
    image: &RgbImage,
    blobs: &[Blob],
    labels: &[(usize, [f64; 2])],
    set: &MarkerSet,
    path: &Path,
) -> Result<(), TrackError> {
    let mut im = image.clone();
    for (i, b) in blobs.iter().enumerate() {
        let r = (f64::from(b.area) / std::f64::consts::PI).sqrt() + 4.0;
        crate::io::draw_circle(&mut im, b.x, b.y, r, [255, 255, 255]);
        crate::io::draw_text(
            &mut im,
            b.x + r + 2.0,
            b.y - 3.0,
            &format!("{i}"),
            [255, 255, 255],
        );
    }
    for &(m, p) in labels {
        if let Some(mk) = set.markers.get(m) {
            crate::io::draw_text(&mut im, p[0] + 8.0, p[1] + 4.0, &mk.name, [255, 255, 0]);
        }
    }
    crate::io::write_png(&im, path)
}

fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let k = s.len() / 2;
    if s.len() % 2 == 1 {
        s[k]
    } else {
        0.5 * (s[k - 1] + s[k])
    }
}

fn centre_spread(points: impl Iterator<Item = [f64; 2]>) -> ([f64; 2], f64) {
    let pts: Vec<[f64; 2]> = points.collect();
    let k = pts.len().max(1) as f64;
    let m = [
        pts.iter().map(|p| p[0]).sum::<f64>() / k,
        pts.iter().map(|p| p[1]).sum::<f64>() / k,
    ];
    let s = (pts
        .iter()
        .map(|p| (p[0] - m[0]).powi(2) + (p[1] - m[1]).powi(2))
        .sum::<f64>()
        / k)
        .sqrt();
    (m, s)
}

/// Least-squares `b = s a + t` with one scale for both axes.
fn fit_iso(pairs: &[([f64; 2], [f64; 2])]) -> (f64, [f64; 2]) {
    let k = pairs.len().max(1) as f64;
    let ma = [
        pairs.iter().map(|p| p.0[0]).sum::<f64>() / k,
        pairs.iter().map(|p| p.0[1]).sum::<f64>() / k,
    ];
    let mb = [
        pairs.iter().map(|p| p.1[0]).sum::<f64>() / k,
        pairs.iter().map(|p| p.1[1]).sum::<f64>() / k,
    ];
    let mut num = 0.0;
    let mut den = 0.0;
    for (a, b) in pairs {
        for d in 0..2 {
            num += (a[d] - ma[d]) * (b[d] - mb[d]);
            den += (a[d] - ma[d]).powi(2);
        }
    }
    let s = if den > 1e-12 { num / den } else { 1.0 };
    (s, [mb[0] - s * ma[0], mb[1] - s * ma[1]])
}

/// Least-squares `b = s a + t` on one axis.
fn fit_1d(pairs: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
    let p: Vec<(f64, f64)> = pairs.collect();
    let k = p.len().max(1) as f64;
    let ma = p.iter().map(|x| x.0).sum::<f64>() / k;
    let mb = p.iter().map(|x| x.1).sum::<f64>() / k;
    let num: f64 = p.iter().map(|x| (x.0 - ma) * (x.1 - mb)).sum();
    let den: f64 = p.iter().map(|x| (x.0 - ma).powi(2)).sum();
    let s = if den > 1e-12 { num / den } else { 1.0 };
    (s, mb - s * ma)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::detect::draw_disc;

    /// Draws a T-pose of `set` with the given scale (px per metre) and centre, in the set's
    /// default colours; returns the image and the true positions.
    pub(crate) fn tpose(
        set: &MarkerSet,
        scale: f64,
        cx: f64,
        cy: f64,
    ) -> (RgbImage, Vec<[f64; 2]>) {
        let mut im = RgbImage::new(400, 400).unwrap();
        im.fill([8, 8, 8]);
        let colours = set.colours();
        let tpl = template_for(set).unwrap();
        let mut truth = Vec::new();
        for (i, p) in tpl.iter().enumerate() {
            // Perturb the proportions a little: a real actor is not the template.
            let jx = 1.0 + 0.06 * ((i * 7 % 5) as f64 - 2.0) / 2.0;
            let x = cx + scale * p[0] * jx;
            let y = cy + scale * p[1] + 3.0 * ((i % 3) as f64 - 1.0);
            draw_disc(&mut im, x, y, 4.5, colours[i].to_array());
            truth.push([x, y]);
        }
        (im, truth)
    }

    #[test]
    fn labels_full12_and_upper7_tposes() {
        for set in [MarkerSet::full12(), MarkerSet::upper7()] {
            let (im, truth) = tpose(&set, 200.0, 200.0, 210.0);
            let cal = label_init(&im, 0, &set, &LabelConfig::default()).unwrap();
            for (i, p) in cal.init_positions.iter().enumerate() {
                let e = (p[0] - truth[i][0]).hypot(p[1] - truth[i][1]);
                assert!(e < 0.2, "{} {}: {e}", set.name, set.markers[i].name);
            }
            // The actor's left hand is on the image's right.
            let lh = set.find("l_hand").unwrap();
            let rh = set.find("r_hand").unwrap();
            assert!(cal.init_positions[lh][0] > cal.init_positions[rh][0]);
            assert_eq!(cal.limb_lengths_px.len(), set.limbs.len());
            cal.check().unwrap();
            let back = Calibration::from_json(&cal.to_json(), "cal.json").unwrap();
            // serde_json parses floats to within an ulp or so: compare to 1e-9 px.
            assert_eq!(back.marker_set, cal.marker_set);
            assert_eq!(back.marker_class, cal.marker_class);
            assert_eq!(back.classes.rgb, cal.classes.rgb);
            let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
            let flat = |v: &[[f64; 2]]| v.iter().flatten().copied().collect::<Vec<f64>>();
            assert!(close(
                &flat(&back.init_positions),
                &flat(&cal.init_positions)
            ));
            assert!(close(&back.limb_lengths_px, &cal.limb_lengths_px));
            assert_eq!(
                (back.threshold, back.width, back.height),
                (cal.threshold, cal.width, cal.height)
            );
            let e = Calibration::from_json("{\"nope\": 1}", "bad.json").unwrap_err();
            assert!(e.to_string().starts_with("bad.json:1:"), "{e}");
            let mut broken = cal.clone();
            broken.marker_class.pop();
            assert!(
                broken
                    .check()
                    .unwrap_err()
                    .to_string()
                    .contains("marker_class")
            );
            // Same-coloured markers share a class; differently coloured ones do not.
            let cols = set.colours();
            for a in 0..set.markers.len() {
                for b in 0..set.markers.len() {
                    assert_eq!(
                        cols[a] == cols[b],
                        cal.marker_class[a] == cal.marker_class[b]
                    );
                }
            }
        }
    }

    #[test]
    fn extra_blobs_are_left_out() {
        let set = MarkerSet::full12();
        let (mut im, truth) = tpose(&set, 200.0, 200.0, 210.0);
        // A lamp of a marker colour in a corner and a speck of noise.
        draw_disc(&mut im, 380.0, 20.0, 4.5, set.colours()[0].to_array());
        im.put(5, 390, [255, 255, 255]);
        let cal = label_init(&im, 0, &set, &LabelConfig::default()).unwrap();
        for (i, p) in cal.init_positions.iter().enumerate() {
            assert!((p[0] - truth[i][0]).hypot(p[1] - truth[i][1]) < 0.2);
        }
    }

    #[test]
    fn missing_marker_error_lists_blobs_and_writes_png() {
        let set = MarkerSet::full12();
        let (mut im, truth) = tpose(&set, 200.0, 200.0, 210.0);
        // Paint over the left foot.
        let f = truth[set.find("l_foot").unwrap()];
        for y in (f[1] as u32 - 8)..(f[1] as u32 + 8) {
            for x in (f[0] as u32 - 8)..(f[0] as u32 + 8) {
                im.put(x, y, [8, 8, 8]);
            }
        }
        let dir = tempfile::tempdir().unwrap();
        let png = dir.path().join("init.png");
        let e = label_init(
            &im,
            0,
            &set,
            &LabelConfig {
                threshold: None,
                annotate_on_failure: Some(png.clone()),
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("12 markers") && e.contains("11 blob"), "{e}");
        assert!(e.contains("at ("), "{e}");
        assert!(std::fs::metadata(&png).unwrap().len() > 100);
    }

    #[test]
    fn user_fixed_colours_make_the_classes_and_gate_the_labels() {
        let mut set = MarkerSet::upper7();
        let cols = set.colours();
        for (m, c) in set.markers.iter_mut().zip(&cols) {
            m.colour = Some(*c);
        }
        let (im, _) = tpose(&set, 200.0, 200.0, 210.0);
        let cal = label_init(&im, 0, &set, &LabelConfig::default()).unwrap();
        let distinct: std::collections::HashSet<_> = cols.iter().collect();
        assert_eq!(cal.classes.len(), distinct.len());
        // Claim a colour nobody wears: labelling must refuse and say which marker.
        let mut wrong = set.clone();
        wrong.markers[0].colour = Some(monocap_core::Colour::rgb(0, 255, 255));
        let e = label_init(&im, 0, &wrong, &LabelConfig::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("l_hand") && e.contains("wrong colour"), "{e}");
    }

    #[test]
    fn user_set_through_limb_graph() {
        let text = r#"
name = "arm"
[[markers]]
name = "l_shoulder"
[[markers]]
name = "l_elbow"
[[markers]]
name = "tip"
[[markers]]
name = "r_shoulder"
[[limbs]]
parent = "l_shoulder"
child = "l_elbow"
[[limbs]]
parent = "l_elbow"
child = "tip"
"#;
        let set = MarkerSet::from_toml_str(text, "arm.toml").unwrap();
        let tpl = template_for(&set).unwrap();
        // The tip continues the shoulder → elbow direction.
        assert!(tpl[2][0] > tpl[1][0] && (tpl[2][1] - tpl[1][1]).abs() < 1e-9);
        let (im, truth) = tpose(&set, 250.0, 150.0, 250.0);
        let cal = label_init(&im, 0, &set, &LabelConfig::default()).unwrap();
        for (i, p) in cal.init_positions.iter().enumerate() {
            assert!((p[0] - truth[i][0]).hypot(p[1] - truth[i][1]) < 0.3);
        }
        let bad = MarkerSet::from_toml_str("[[markers]]\nname = \"zz\"\n", "z.toml").unwrap();
        let e = template_for(&bad).unwrap_err().to_string();
        assert!(e.contains("zz"), "{e}");
    }
}
