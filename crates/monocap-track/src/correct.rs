//! Manual correction without a GUI: a corrections file of `marker,frame,x,y` lines pins markers;
//! [`crate::track::retrack`] re-tracks forward from the earliest pinned frame.

use crate::TrackError;
pub use crate::track::Correction;
use std::path::Path;

/// The optional header line of a corrections file.
pub const CORRECTIONS_HEADER: &str = "marker,frame,x,y";

/// Parses a corrections file: one `marker,frame,x,y` per line, an optional header, `#` comments
/// and blank lines ignored. Sorted by frame.
pub fn parse_corrections(text: &str, source: &str) -> Result<Vec<Correction>, TrackError> {
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let ln = i + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() || (out.is_empty() && line.replace(' ', "") == CORRECTIONS_HEADER) {
            continue;
        }
        let err = |message: String| TrackError::Parse {
            path: source.into(),
            line: ln,
            message,
        };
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
        out.push(Correction {
            marker: cols[0].to_string(),
            frame,
            x: num(2, "x")?,
            y: num(3, "y")?,
        });
    }
    out.sort_by_key(|c| c.frame);
    Ok(out)
}

/// Reads a corrections file.
pub fn read_corrections(path: &Path) -> Result<Vec<Correction>, TrackError> {
    let text = std::fs::read_to_string(path).map_err(|source| TrackError::Io {
        path: path.into(),
        source,
    })?;
    parse_corrections(&text, &path.display().to_string())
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
}
