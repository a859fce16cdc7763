//! Manual correction without a GUI: a corrections file of `marker,frame,x,y` lines pins markers;
//! [`crate::track::retrack`] re-tracks forward from the earliest pinned frame.
//!
//! A file is parsed into [`CorrectionLine`]s (each remembers its line) and then checked against
//! the take ([`check_corrections`]: known markers, frames inside the take, positions inside
//! the image, one correction per marker and frame), so every error names the file and line.

use crate::TrackError;
pub use crate::track::Correction;
use monocap_core::MarkerSet;
use std::path::Path;

/// The optional header line of a corrections file.
pub const CORRECTIONS_HEADER: &str = "marker,frame,x,y";

/// One correction with the line (from 1) of the file it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct CorrectionLine {
    /// The correction.
    pub correction: Correction,
    /// Its line in the file, for errors found when it is checked against a take.
    pub line: usize,
}

/// What corrections are checked against: the take's markers, length and image size.
#[derive(Clone, Copy, Debug)]
pub struct CorrectionBounds<'a> {
    /// The marker set the take tracks.
    pub markers: &'a MarkerSet,
    /// Frames in the take, when known.
    pub frames: Option<usize>,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

/// Parses a corrections file's lines in file order: one `marker,frame,x,y` per line, an
/// optional header (after an optional byte-order mark), `#` comments and blank lines ignored.
pub fn parse_correction_lines(text: &str, source: &str) -> Result<Vec<CorrectionLine>, TrackError> {
    let mut out = Vec::new();
    // A spreadsheet may save a byte-order mark before the header.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    for (i, raw) in text.lines().enumerate() {
        let ln = i + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        let header = line
            .replace(' ', "")
            .eq_ignore_ascii_case(CORRECTIONS_HEADER);
        if line.is_empty() || (out.is_empty() && header) {
            continue;
        }
        let err = |message: String| parse_error(source, ln, message);
        let cols: Vec<&str> = line.split(',').map(str::trim).collect();
        if cols.len() != 4 {
            return Err(err(format!(
                "expected marker,frame,x,y (4 columns), got {}",
                cols.len()
            )));
        }
        let frame = cols[1]
            .parse::<usize>()
            .map_err(|_| err(format!("frame {:?} is not a whole number", cols[1])))?;
        let num = |k: usize, what: &str| {
            cols[k]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(format!("{what} {:?} is not a finite number", cols[k])))
        };
        out.push(CorrectionLine {
            correction: Correction {
                marker: cols[0].to_string(),
                frame,
                x: num(2, "x")?,
                y: num(3, "y")?,
            },
            line: ln,
        });
    }
    Ok(out)
}

/// Parses a corrections file (see [`parse_correction_lines`]), sorted by frame.
pub fn parse_corrections(text: &str, source: &str) -> Result<Vec<Correction>, TrackError> {
    Ok(sorted(parse_correction_lines(text, source)?))
}

/// Reads a corrections file's lines; text that is not UTF-8 is refused with its line and byte.
pub fn read_correction_lines(path: &Path) -> Result<Vec<CorrectionLine>, TrackError> {
    let bytes = std::fs::read(path).map_err(|source| TrackError::Io {
        path: path.into(),
        source,
    })?;
    correction_lines(&bytes, &path.display().to_string())
}

/// A corrections file's lines from its bytes (`source` names it in errors); text that is not
/// UTF-8 is refused with its line and byte.
pub fn correction_lines(bytes: &[u8], source: &str) -> Result<Vec<CorrectionLine>, TrackError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        let line = 1 + bytes[..at].iter().filter(|b| **b == b'\n').count();
        parse_error(
            source,
            line,
            format!(
                "not UTF-8 text (byte 0x{:02x} at offset {at}); save the file as UTF-8",
                bytes[at]
            ),
        )
    })?;
    parse_correction_lines(text, source)
}

/// Reads a corrections file, sorted by frame.
pub fn read_corrections(path: &Path) -> Result<Vec<Correction>, TrackError> {
    Ok(sorted(read_correction_lines(path)?))
}

/// Checks corrections against a take, each error naming `source` and the line: the marker must
/// be in the set, the frame inside the take, the position inside the image (pixel centres
/// 0..width-1, so −0.5 to width − 0.5), and no marker corrected twice in one frame. Returns
/// them sorted by frame.
pub fn check_corrections(
    lines: &[CorrectionLine],
    bounds: &CorrectionBounds,
    source: &str,
) -> Result<Vec<Correction>, TrackError> {
    let mut seen: std::collections::HashMap<(&str, usize), usize> = Default::default();
    for l in lines {
        let c = &l.correction;
        let err = |message: String| parse_error(source, l.line, message);
        if bounds.markers.find(&c.marker).is_none() {
            return Err(err(unknown_marker(c, bounds.markers)));
        }
        if let Some(n) = bounds.frames.filter(|&n| c.frame >= n) {
            return Err(err(past_the_end(c, n)));
        }
        for (what, v, size) in [("x", c.x, bounds.width), ("y", c.y, bounds.height)] {
            let max = f64::from(size) - 0.5;
            if !(-0.5..=max).contains(&v) {
                return Err(err(format!(
                    "{what} {} is outside the {}x{} image ({what} from -0.5 to {max})",
                    shown(v),
                    bounds.width,
                    bounds.height
                )));
            }
        }
        if let Some(first) = seen.insert((c.marker.as_str(), c.frame), l.line) {
            return Err(err(format!(
                "a second correction for {} in frame {} (the first is on line {first}); keep one",
                c.marker, c.frame
            )));
        }
    }
    Ok(sorted(lines.to_vec()))
}

fn parse_error(source: &str, line: usize, message: String) -> TrackError {
    TrackError::Parse {
        path: source.into(),
        line,
        message,
    }
}

fn unknown_marker(c: &Correction, set: &MarkerSet) -> String {
    let names: Vec<&str> = set.markers.iter().map(|m| m.name.as_str()).collect();
    format!(
        "unknown marker {:?} (the take's markers: {})",
        c.marker,
        names.join(", ")
    )
}

fn past_the_end(c: &Correction, frames: usize) -> String {
    format!(
        "frame {} reaches past the take's last frame {}",
        c.frame,
        frames.saturating_sub(1)
    )
}

/// A number as a person reads it: 1e308, not 309 digits.
fn shown(v: f64) -> String {
    if v.abs() >= 1e6 {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn sorted(lines: Vec<CorrectionLine>) -> Vec<Correction> {
    let mut out: Vec<Correction> = lines.into_iter().map(|l| l.correction).collect();
    out.sort_by_key(|c| c.frame);
    out
}

/// Corrections as file text (with header).
pub fn corrections_to_text(corrections: &[Correction]) -> String {
    let mut s = format!("{CORRECTIONS_HEADER}\n");
    for c in corrections {
        s.push_str(&format!("{},{},{:.3},{:.3}\n", c.marker, c.frame, c.x, c.y));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_reports_lines() {
        let t = "marker,frame,x,y\n# a comment\nl_hand, 12, 100.5, 40\n\nr_hand,3,1,2 # late\n";
        let c = parse_corrections(t, "c.csv").unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!(
            c[0],
            Correction {
                marker: "r_hand".into(),
                frame: 3,
                x: 1.0,
                y: 2.0
            }
        );
        assert_eq!(parse_corrections(&corrections_to_text(&c), "x").unwrap(), c);
        let e = parse_corrections("l_hand,x,1,2\n", "c.csv")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("c.csv:1:") && e.contains("\"x\""), "{e}");
        let e = parse_corrections("a,1,2\n", "c.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("4 columns"), "{e}");
    }

    #[test]
    fn a_byte_order_mark_and_crlf_are_read() {
        let c = parse_corrections("\u{feff}marker,frame,x,y\r\nl_hand,3,1,2\r\n", "c.csv").unwrap();
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].marker, "l_hand");
        // A header as a spreadsheet may capitalise it, as the sign-fixes file allows.
        let c = parse_corrections("Marker, Frame, X, Y\nl_hand,3,1,2\n", "c.csv").unwrap();
        assert_eq!(c.len(), 1);
    }

    #[test]
    fn text_that_is_not_utf8_names_line_and_byte() {
        let dir = std::env::temp_dir().join(format!("monocap-correct-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("c.csv");
        std::fs::write(&p, b"marker,frame,x,y\nl_hand,3,1,2\nr_h\xffnd,4,1,2\n").unwrap();
        let e = read_corrections(&p).unwrap_err().to_string();
        assert!(e.starts_with(&format!("{}:3:", p.display())), "{e}");
        assert!(
            e.contains("not UTF-8") && e.contains("0xff") && e.contains("offset 33"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn check(text: &str) -> Result<Vec<Correction>, String> {
        let set = MarkerSet::full12();
        let bounds = CorrectionBounds {
            markers: &set,
            frames: Some(50),
            width: 160,
            height: 120,
        };
        let lines = parse_correction_lines(text, "c.csv").map_err(|e| e.to_string())?;
        check_corrections(&lines, &bounds, "c.csv").map_err(|e| e.to_string())
    }

    #[test]
    fn checks_markers_frames_image_and_duplicates_with_lines() {
        assert_eq!(
            check("l_hand,49,0,0\nr_hand,0,159.5,119.5\n")
                .unwrap()
                .len(),
            2
        );
        let e = check("l_hand,1,1,1\nnosuch,35,83,57\n").unwrap_err();
        assert!(e.starts_with("c.csv:2: unknown marker \"nosuch\""), "{e}");
        for frame in ["50", "999", "18446744073709551615"] {
            let e = check(&format!("# c\nl_hand,{frame},1,1\n")).unwrap_err();
            assert!(e.starts_with("c.csv:2:"), "{e}");
            assert!(e.contains("reaches past the take's last frame 49"), "{e}");
        }
        for (x, y) in [("1e308", "5"), ("-5", "5"), ("5", "120"), ("160", "5")] {
            let e = check(&format!("l_hand,3,{x},{y}\n")).unwrap_err();
            assert!(
                e.starts_with("c.csv:1:") && e.contains("outside the 160x120 image"),
                "{e}"
            );
        }
        assert!(
            check("l_hand,3,1e308,1\n")
                .unwrap_err()
                .contains("x 1e308 is outside")
        );
        for bad in ["inf", "NaN", "1e309"] {
            let e = check(&format!("l_hand,3,{bad},1\n")).unwrap_err();
            assert!(
                e.starts_with("c.csv:1:") && e.contains("not a finite number"),
                "{e}"
            );
        }
        let e = check("l_hand,3,1,1\nr_hand,3,1,1\nl_hand,3,2,2\n").unwrap_err();
        assert!(
            e.starts_with("c.csv:3:") && e.contains("first is on line 1"),
            "{e}"
        );
    }
}
