//! monocap's TRC writer and reader: 3-D marker or joint trajectories in the tab-separated text
//! format that OpenSim, Pose2Sim and many biomechanics tools read ("Track Row Column").
//!
//! Layout, as OpenSim's own `TRCFileAdapter` writes and reads it:
//!
//! ```text
//! PathFileType<TAB>4<TAB>(X/Y/Z)<TAB>take.trc
//! DataRate<TAB>CameraRate<TAB>NumFrames<TAB>NumMarkers<TAB>Units<TAB>OrigDataRate<TAB>OrigDataStartFrame<TAB>OrigNumFrames
//! 30<TAB>30<TAB>2<TAB>2<TAB>m<TAB>30<TAB>1<TAB>2
//! Frame#<TAB>Time<TAB>hips<TAB><TAB><TAB>head<TAB><TAB><TAB>
//! <TAB><TAB>X1<TAB>Y1<TAB>Z1<TAB>X2<TAB>Y2<TAB>Z2<TAB>
//! (empty line)
//! 1<TAB>0.000000<TAB>0.000000<TAB>1.000000<TAB>0.000000<TAB><TAB><TAB><TAB>
//! ```
//!
//! Every cell is followed by a tab (OpenSim's writer does the same), so a missing marker is
//! three empty cells even at the end of a row: OpenSim's reader drops only a trailing empty
//! token and reads empty cells as NaN. `Frame#` counts from 1; `Time` is `index / fps`, so
//! frame index 0 is at time 0. In memory positions are always metres (monocap's unit); the
//! file stores them in [`Units`].
//!
//! ```
//! use monocap_trc::{TrcData, Units};
//! use monocap_core::glam::DVec3;
//! let data = TrcData {
//!     markers: vec!["l_hand".into()],
//!     fps: 30.0,
//!     units: Units::Millimetres,
//!     frames: vec![vec![Some(DVec3::new(0.1, 1.2, -2.0))], vec![None]],
//! };
//! let text = monocap_trc::write(&data, "take.trc").unwrap();
//! assert!(text.starts_with("PathFileType\t4\t(X/Y/Z)\ttake.trc\n"));
//! let back = monocap_trc::parse(&text, "take.trc").unwrap();
//! assert_eq!(back.frames[1][0], None);
//! assert!((back.frames[0][0].unwrap() - DVec3::new(0.1, 1.2, -2.0)).length() < 1e-6);
//! ```

#![warn(missing_docs)]

use monocap_core::Motion;
use monocap_core::glam::DVec3;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Decimals written for positions in metres: 1 µm, far below any camera's accuracy.
pub const METRE_DECIMALS: usize = 6;
/// Decimals written for positions in millimetres: also 1 µm.
pub const MILLIMETRE_DECIMALS: usize = 3;
/// Decimals written for the Time column: 1 µs, well below a frame at any video rate.
pub const TIME_DECIMALS: usize = 6;
/// The metadata keys of line 2, in the order OpenSim requires.
pub const METADATA_KEYS: [&str; 8] = [
    "DataRate",
    "CameraRate",
    "NumFrames",
    "NumMarkers",
    "Units",
    "OrigDataRate",
    "OrigDataStartFrame",
    "OrigNumFrames",
];

/// The length unit the file stores positions in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Units {
    /// `m`, monocap's own unit.
    Metres,
    /// `mm`, the unit most biomechanics files use.
    Millimetres,
}

impl Units {
    /// The spelling in the Units field.
    pub fn name(self) -> &'static str {
        match self {
            Units::Metres => "m",
            Units::Millimetres => "mm",
        }
    }

    /// File units per metre.
    pub fn per_metre(self) -> f64 {
        match self {
            Units::Metres => 1.0,
            Units::Millimetres => 1000.0,
        }
    }

    fn decimals(self) -> usize {
        match self {
            Units::Metres => METRE_DECIMALS,
            Units::Millimetres => MILLIMETRE_DECIMALS,
        }
    }

    fn parse(s: &str) -> Option<Units> {
        match s {
            "m" => Some(Units::Metres),
            "mm" => Some(Units::Millimetres),
            _ => None,
        }
    }
}

/// Marker trajectories: names, and per frame per marker a position in metres or `None` where
/// the marker was not seen.
#[derive(Clone, Debug, PartialEq)]
pub struct TrcData {
    /// Marker (or joint) names, one per column triple.
    pub markers: Vec<String>,
    /// Frames per second (DataRate).
    pub fps: f64,
    /// How the file stores lengths.
    pub units: Units,
    /// `frames[f][m]`: marker `m` at frame index `f`, metres.
    pub frames: Vec<Vec<Option<DVec3>>>,
}

impl TrcData {
    /// The world positions of every joint of a motion, `metres_per_unit` converting the
    /// skeleton's units to metres, stored in `units`.
    pub fn from_motion(motion: &Motion, metres_per_unit: f64, units: Units) -> TrcData {
        TrcData {
            markers: motion
                .skeleton
                .joints()
                .iter()
                .map(|j| j.name.clone())
                .collect(),
            fps: motion.fps(),
            units,
            frames: motion
                .frames
                .iter()
                .map(|p| {
                    motion
                        .skeleton
                        .world_positions(p)
                        .into_iter()
                        .map(|x| Some(x * metres_per_unit))
                        .collect()
                })
                .collect(),
        }
    }
}

/// Everything that can go wrong writing or reading a TRC file.
#[derive(Debug, thiserror::Error)]
pub enum TrcError {
    /// The data cannot be written as it is.
    #[error("cannot write TRC: {0}")]
    Data(String),
    /// The text is not a TRC file this reader understands; `line` is 1-based.
    #[error("{source_name}:{line}: {message}")]
    Syntax {
        /// The name given to [`parse`].
        source_name: String,
        /// 1-based line of the problem.
        line: usize,
        /// What was wrong.
        message: String,
    },
    /// Reading, writing or renaming a file failed.
    #[error("{}: cannot {action}: {error}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        /// The operating system's error.
        #[source]
        error: std::io::Error,
    },
}

/// Formats the data as TRC text; `file_name` goes on the first line (tools show it, none
/// relies on it).
pub fn write(data: &TrcData, file_name: &str) -> Result<String, TrcError> {
    let bad = |m: String| Err(TrcError::Data(m));
    if !(data.fps.is_finite() && data.fps > 0.0) {
        return bad(format!("frame rate {} is not a positive number", data.fps));
    }
    if data.markers.is_empty() {
        return bad("no markers".into());
    }
    for name in &data.markers {
        if name.is_empty() || name.contains(['\t', '\n', '\r']) || name.trim() != name {
            return bad(format!(
                "marker name {name:?} is empty, has surrounding spaces or contains a tab or \
                 line break"
            ));
        }
    }
    if file_name.contains(['\n', '\r']) {
        return bad(format!("file name {file_name:?} contains a line break"));
    }
    let m = data.markers.len();
    let n = data.frames.len();
    let mut out = String::new();
    // `write!` to a String cannot fail; the results are ignored for that reason.
    let _ = writeln!(out, "PathFileType\t4\t(X/Y/Z)\t{file_name}");
    let _ = writeln!(out, "{}", METADATA_KEYS.join("\t"));
    let fps = data.fps;
    let units = data.units.name();
    let _ = writeln!(out, "{fps}\t{fps}\t{n}\t{m}\t{units}\t{fps}\t1\t{n}");
    out.push_str("Frame#\tTime\t");
    for name in &data.markers {
        out.push_str(name);
        out.push_str("\t\t\t");
    }
    out.push('\n');
    out.push_str("\t\t");
    for i in 1..=m {
        let _ = write!(out, "X{i}\tY{i}\tZ{i}\t");
    }
    out.push('\n');
    // OpenSim's writer leaves this line empty; its reader and others expect data from line 7.
    out.push('\n');
    let scale = data.units.per_metre();
    let dec = data.units.decimals();
    for (f, row) in data.frames.iter().enumerate() {
        if row.len() != m {
            return bad(format!(
                "frame {f} has {} positions for {m} markers",
                row.len()
            ));
        }
        let time = f as f64 / fps;
        let _ = write!(out, "{}\t{time:.TIME_DECIMALS$}\t", f + 1);
        for (k, p) in row.iter().enumerate() {
            match p {
                Some(p) if p.is_finite() => {
                    let p = *p * scale;
                    let _ = write!(out, "{:.dec$}\t{:.dec$}\t{:.dec$}\t", p.x, p.y, p.z);
                }
                Some(p) => {
                    return bad(format!(
                        "frame {f}, marker {:?}: position {p:?} is not finite (use None for a \
                         missing marker)",
                        data.markers[k]
                    ));
                }
                None => out.push_str("\t\t\t"),
            }
        }
        out.push('\n');
    }
    Ok(out)
}

/// Writes a TRC file; the first line names the file. The text goes to a temporary file in the
/// same folder that is renamed into place once complete.
pub fn write_to(path: &Path, data: &TrcData) -> Result<(), TrcError> {
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let text = write(data, &file_name)?;
    monocap_core::fsutil::write_atomic(path, text.as_bytes()).map_err(|error| TrcError::Io {
        path: path.to_path_buf(),
        action: "write",
        error,
    })
}

/// Reads and parses a TRC file; messages name the path.
pub fn read(path: &Path) -> Result<TrcData, TrcError> {
    let text = std::fs::read_to_string(path).map_err(|error| TrcError::Io {
        path: path.to_path_buf(),
        action: "read",
        error,
    })?;
    parse(&text, &path.display().to_string())
}

/// Parses TRC text (as written by [`write`] or OpenSim; tabs separate cells, an empty or `NaN`
/// cell is a missing coordinate). Positions come back in metres.
pub fn parse(text: &str, source: &str) -> Result<TrcData, TrcError> {
    let err = |line: usize, message: String| TrcError::Syntax {
        source_name: source.to_string(),
        line,
        message,
    };
    // Cells of a line, without the line ending; a single trailing empty cell (from the
    // trailing tab every writer emits) is dropped, as OpenSim's reader does.
    let cells = |line: &str| -> Vec<String> {
        let line = line.strip_suffix('\r').unwrap_or(line);
        let mut c: Vec<String> = line.split('\t').map(|s| s.trim().to_string()).collect();
        if c.last().is_some_and(|s| s.is_empty()) {
            c.pop();
        }
        c
    };
    let end_line = text.lines().count() + 1;
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let mut next = |what: &str| {
        lines
            .next()
            .ok_or_else(|| err(end_line, format!("the file ends before the {what} line")))
    };
    let (ln, first) = next("PathFileType")?;
    if !first.starts_with("PathFileType") {
        return Err(err(ln, "the file does not start with PathFileType".into()));
    }
    let (ln, keys_line) = next("metadata keys")?;
    let keys: Vec<String> = cells(keys_line)
        .into_iter()
        .filter(|s| !s.is_empty())
        .collect();
    if keys != METADATA_KEYS {
        return Err(err(
            ln,
            format!("expected the keys {METADATA_KEYS:?}, found {keys:?}"),
        ));
    }
    let (ln, values_line) = next("metadata values")?;
    let values: Vec<String> = cells(values_line)
        .into_iter()
        .filter(|s| !s.is_empty())
        .collect();
    if values.len() != METADATA_KEYS.len() {
        return Err(err(
            ln,
            format!(
                "expected {} metadata values, found {}",
                METADATA_KEYS.len(),
                values.len()
            ),
        ));
    }
    let fps: f64 = values[0]
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite() && *v > 0.0)
        .ok_or_else(|| {
            err(
                ln,
                format!("DataRate {:?} is not a positive number", values[0]),
            )
        })?;
    let num_frames: usize = values[2]
        .parse()
        .map_err(|_| err(ln, format!("NumFrames {:?} is not a count", values[2])))?;
    let num_markers: usize = values[3]
        .parse()
        .map_err(|_| err(ln, format!("NumMarkers {:?} is not a count", values[3])))?;
    let units = Units::parse(&values[4]).ok_or_else(|| {
        err(
            ln,
            format!("Units {:?} is not supported (m or mm)", values[4]),
        )
    })?;
    let (ln, labels_line) = next("column labels")?;
    let labels: Vec<String> = cells(labels_line)
        .into_iter()
        .filter(|s| !s.is_empty())
        .collect();
    if labels.len() < 2 || labels[0] != "Frame#" || labels[1] != "Time" {
        return Err(err(ln, "expected the labels Frame# and Time first".into()));
    }
    let markers: Vec<String> = labels[2..].to_vec();
    if markers.len() != num_markers {
        return Err(err(
            ln,
            format!(
                "NumMarkers says {num_markers} but {} marker names follow",
                markers.len()
            ),
        ));
    }
    let (ln, xyz_line) = next("X1 Y1 Z1")?;
    let xyz: Vec<String> = cells(xyz_line)
        .into_iter()
        .filter(|s| !s.is_empty())
        .collect();
    let expected: Vec<String> = (1..=num_markers)
        .flat_map(|i| [format!("X{i}"), format!("Y{i}"), format!("Z{i}")])
        .collect();
    if xyz != expected {
        return Err(err(
            ln,
            format!("expected the coordinate labels X1 Y1 Z1 … Z{num_markers}"),
        ));
    }
    let scale = 1.0 / units.per_metre();
    let mut frames = Vec::new();
    let mut started = false;
    for (ln, line) in lines {
        let c = cells(line);
        if c.is_empty() || c.iter().all(|s| s.is_empty()) {
            if started {
                // An empty line after the data ends it (OpenSim does the same).
                break;
            }
            continue;
        }
        started = true;
        if c.len() != 2 + 3 * num_markers {
            return Err(err(
                ln,
                format!(
                    "expected {} cells (Frame#, Time, 3 per marker), found {}",
                    2 + 3 * num_markers,
                    c.len()
                ),
            ));
        }
        let mut row = Vec::with_capacity(num_markers);
        for k in 0..num_markers {
            let mut v = [0.0f64; 3];
            let mut missing = false;
            for (a, slot) in v.iter_mut().enumerate() {
                let s = &c[2 + 3 * k + a];
                if s.is_empty() || s.eq_ignore_ascii_case("nan") {
                    missing = true;
                    continue;
                }
                *slot = s.parse().map_err(|_| {
                    err(
                        ln,
                        format!("cell {} ({s:?}) is not a number", 3 + 3 * k + a),
                    )
                })?;
            }
            row.push((!missing).then(|| DVec3::from_array(v) * scale));
        }
        frames.push(row);
    }
    if frames.len() != num_frames {
        return Err(err(
            3,
            format!(
                "NumFrames says {num_frames} but {} data rows follow",
                frames.len()
            ),
        ));
    }
    Ok(TrcData {
        markers,
        fps,
        units,
        frames,
    })
}
