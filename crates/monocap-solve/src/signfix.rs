//! A person's decisions on depth signs, as a file: `limb,first_frame,last_frame,sign` lines,
//! so that a low-confidence run the solve listed is flipped by one line and a re-run, without a
//! GUI, the way a corrections file pins markers. `sign` is `toward` or `away`: which of the two
//! places the child's ray allows at the limb's length from its parent, the nearer to the camera
//! or the farther ([`Solution::signs`]' +1 / −1; away from the image centre, near the image
//! plane, both can be nearer than the parent). report.json lists each run a person may flip (a
//! sign near a tie, a limb with a hidden marker, a second look's flip) with the lines that
//! flip it ([`flip_lines`]); the file names limbs as the solution does (`parent-child` marker
//! names), so it survives re-tracking and does not depend on indices. Lines pasted from
//! report.json's `flip` arrays (quoted, with a trailing comma) are read as they are.

use crate::{ForcedSign, Solution, SolveError};
use std::path::Path;

/// The optional header line of a sign-fixes file.
pub const SIGNS_HEADER: &str = "limb,first_frame,last_frame,sign";

/// One line of a sign-fixes file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SignFix {
    /// The limb as `parent-child` marker names (report.json's `name`).
    pub limb: String,
    /// First frame of the take (from 0).
    pub first_frame: usize,
    /// Last frame (inclusive).
    pub last_frame: usize,
    /// True: the nearer of the child's two places (toward the camera); false: the farther.
    pub toward: bool,
    /// Line number in the file (from 1), for errors found when the fix is resolved.
    pub line: usize,
}

/// The word a sign is written as: `toward` (+1, the nearer child) or `away` (−1).
pub fn sign_word(sign: i8) -> &'static str {
    if sign >= 0 { "toward" } else { "away" }
}

/// Parses a sign-fixes file's text (`source` names it in errors): an optional header, `#`
/// comments and blank lines ignored; later lines win where two cover the same frame.
pub fn parse_sign_fixes(text: &str, source: &str) -> Result<Vec<SignFix>, SolveError> {
    let mut out = Vec::new();
    // A spreadsheet may save a byte-order mark before the header.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let body = raw.split('#').next().unwrap_or("").trim();
        // As pasted from report.json: `"r_elbow-r_hand,80,99,away",`.
        let body = body.strip_suffix(',').unwrap_or(body).trim();
        let body = body
            .strip_prefix('"')
            .and_then(|b| b.strip_suffix('"'))
            .unwrap_or(body)
            .trim();
        if body.is_empty()
            || (out.is_empty() && body.replace(' ', "").eq_ignore_ascii_case(SIGNS_HEADER))
        {
            continue;
        }
        let err = |message: String| SolveError::Parse {
            path: source.into(),
            line,
            message,
        };
        let cols: Vec<&str> = body.split(',').map(str::trim).collect();
        if cols.len() != 4 {
            return Err(err(format!(
                "expected {SIGNS_HEADER} (4 columns), got {}",
                cols.len()
            )));
        }
        let frame = |k: usize, what: &str| {
            cols[k]
                .parse::<usize>()
                .map_err(|_| err(format!("{what} {:?} is not a whole number", cols[k])))
        };
        let (first_frame, last_frame) = (frame(1, "first_frame")?, frame(2, "last_frame")?);
        if last_frame < first_frame {
            return Err(err(format!(
                "last_frame {last_frame} is before first_frame {first_frame}"
            )));
        }
        let toward = match cols[3].to_ascii_lowercase().as_str() {
            "toward" | "+1" | "1" => true,
            "away" | "-1" => false,
            other => {
                return Err(err(format!(
                    "sign {other:?}: expected toward (the child's nearer place) or away"
                )));
            }
        };
        if cols[0].is_empty() {
            return Err(err(
                "the limb is empty (expected e.g. r_elbow-r_hand)".into()
            ));
        }
        out.push(SignFix {
            limb: cols[0].to_string(),
            first_frame,
            last_frame,
            toward,
            line,
        });
    }
    Ok(out)
}

/// Reads a sign-fixes file.
pub fn read_sign_fixes(path: &Path) -> Result<Vec<SignFix>, SolveError> {
    let text = std::fs::read_to_string(path).map_err(|source| SolveError::Io {
        path: path.into(),
        source,
    })?;
    parse_sign_fixes(&text, &path.display().to_string())
}

fn unknown_limb<'a>(f: &SignFix, limbs: impl Iterator<Item = &'a str>) -> String {
    format!(
        "no limb {:?} in this take (its limbs: {})",
        f.limb,
        limbs.collect::<Vec<_>>().join(", ")
    )
}

fn past_the_end(f: &SignFix, frames: usize) -> String {
    format!(
        "frames {}..={} reach past the take's last frame {}",
        f.first_frame,
        f.last_frame,
        frames.saturating_sub(1)
    )
}

/// The fixes as the solver's forced signs, each limb found by name in `limbs` (a take's, in
/// solver order: [`crate::limb_names`] on its init pose, or a solution's), none reaching past
/// `frames` when the take's length is known; `source` names the file in errors. Run before
/// the long stages, it refuses a bad file before anything is rewritten.
pub fn resolve(
    fixes: &[SignFix],
    limbs: &[String],
    frames: Option<usize>,
    source: &str,
) -> Result<Vec<ForcedSign>, SolveError> {
    fixes
        .iter()
        .map(|f| {
            let err = |message: String| SolveError::Parse {
                path: source.into(),
                line: f.line,
                message,
            };
            let limb = limbs
                .iter()
                .position(|l| *l == f.limb)
                .ok_or_else(|| err(unknown_limb(f, limbs.iter().map(String::as_str))))?;
            if let Some(n) = frames.filter(|&n| f.last_frame >= n) {
                return Err(err(past_the_end(f, n)));
            }
            Ok(ForcedSign {
                limb,
                first_frame: f.first_frame,
                last_frame: f.last_frame,
                sign: if f.toward { 1 } else { -1 },
            })
        })
        .collect()
}

/// [`resolve`] against `solution`'s limbs and frames (any solve of the same tracks and
/// markers has the same limbs).
pub fn forced_signs(
    fixes: &[SignFix],
    solution: &Solution,
    source: &str,
) -> Result<Vec<ForcedSign>, SolveError> {
    let names: Vec<String> = solution.limbs.iter().map(|l| l.name.clone()).collect();
    resolve(fixes, &names, Some(solution.signs.len()), source)
}

/// The lines of a sign-fixes file that flip `limb` over `first..=last` of `solution`: one per
/// stretch of constant sign, each giving the opposite of what the solve chose.
pub fn flip_lines(solution: &Solution, limb: usize, first: usize, last: usize) -> Vec<String> {
    let (Some(l), true) = (
        solution.limbs.get(limb),
        first <= last && first < solution.signs.len(),
    ) else {
        return Vec::new();
    };
    let last = last.min(solution.signs.len().saturating_sub(1));
    let sign = |t: usize| solution.signs[t][limb];
    let mut out = Vec::new();
    let mut start = first;
    for t in first..=last {
        if t == last || sign(t + 1) != sign(start) {
            out.push(format!(
                "{},{start},{t},{}",
                l.name,
                sign_word(-sign(start))
            ));
            start = t + 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_lines_and_says_where_a_line_is_wrong() {
        let t = "limb,first_frame,last_frame,sign\n# flips\nr_elbow-r_hand, 80, 99, away\n\n\
                 l_hip-l_knee,3,3,Toward # one frame\n";
        let f = parse_sign_fixes(t, "signs.csv").unwrap();
        assert_eq!(
            f,
            vec![
                SignFix {
                    limb: "r_elbow-r_hand".into(),
                    first_frame: 80,
                    last_frame: 99,
                    toward: false,
                    line: 3
                },
                SignFix {
                    limb: "l_hip-l_knee".into(),
                    first_frame: 3,
                    last_frame: 3,
                    toward: true,
                    line: 5
                }
            ]
        );
        let e = |t: &str| parse_sign_fixes(t, "s.csv").unwrap_err().to_string();
        assert!(e("a-b,1,2\n").starts_with("s.csv:1:"), "{}", e("a-b,1,2\n"));
        assert!(e("a-b,1,2\n").contains("4 columns"));
        assert!(e("\na-b,x,2,away\n").starts_with("s.csv:2:"));
        assert!(e("a-b,x,2,away\n").contains("\"x\""));
        assert!(e("a-b,5,2,away\n").contains("before first_frame"));
        assert!(e("a-b,1,2,up\n").contains("toward"));
        assert!(e(",1,2,away\n").contains("limb is empty"));
        // Pasted from report.json, after a spreadsheet's byte-order mark and a capital header.
        let pasted =
            "\u{feff}Limb,First_Frame,Last_Frame,Sign\n  \"a-b,1,2,away\",\n\"a-b,3,4,toward\"\n";
        let f = parse_sign_fixes(pasted, "p.csv").unwrap();
        assert_eq!(f.len(), 2);
        assert_eq!(
            (f[0].first_frame, f[0].toward, f[1].toward),
            (1, false, true)
        );
    }

    #[test]
    fn the_early_check_names_the_takes_limbs() {
        let limbs = ["a-b".to_string(), "b-c".to_string()];
        let f = parse_sign_fixes("a-c,1,2,away\n", "s.csv").unwrap();
        let e = resolve(&f, &limbs, None, "s.csv").unwrap_err().to_string();
        assert!(e.starts_with("s.csv:1:") && e.contains("a-b, b-c"), "{e}");
        let f = parse_sign_fixes("b-c,1,20,away\n", "s.csv").unwrap();
        assert!(resolve(&f, &limbs, None, "s.csv").is_ok());
        let e = resolve(&f, &limbs, Some(20), "s.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("last frame 19"), "{e}");
    }

    #[test]
    fn sign_words_round_trip() {
        for s in [1i8, -1] {
            let line = format!("a-b,0,0,{}", sign_word(s));
            let f = parse_sign_fixes(&line, "x").unwrap();
            assert_eq!(if f[0].toward { 1 } else { -1 }, s);
        }
    }
}
