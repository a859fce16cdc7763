//! TRC writer and reader: the exact text against a hand-written expected file, the rules
//! OpenSim's TRCFileAdapter applies when it reads (re-stated here from its source, not from
//! ours), round trips of real CMU joint positions within the printed precision, files in the
//! variants other tools write (CRLF, NaN cells, no blank line), and located errors.

use monocap_core::glam::DVec3;
use monocap_trc::{METADATA_KEYS, TrcData, TrcError, Units, parse, read, write, write_to};

/// Half of the last printed digit (1e-6 m, or 1e-3 mm = 1e-6 m), plus f64 rounding.
const PRINTED_HALF_ULP_M: f64 = 0.5e-6 + 1e-12;

fn small() -> TrcData {
    TrcData {
        markers: vec!["l_hand".into(), "r_hand".into(), "head".into()],
        fps: 30.0,
        units: Units::Metres,
        frames: vec![
            vec![
                Some(DVec3::new(0.5, 1.25, -2.0)),
                Some(DVec3::new(-0.5, 1.0, -2.125)),
                Some(DVec3::new(0.0, 1.75, -2.0)),
            ],
            vec![None, Some(DVec3::new(-0.5, 1.0, -2.0)), None],
        ],
    }
}

#[test]
fn text_matches_a_hand_written_file() {
    // Written by hand from the format description (PathFileType 4, the eight metadata keys,
    // names spanning three columns, X1 Y1 Z1 …, a blank line, rows from Frame# 1 at time 0;
    // every cell followed by a tab as OpenSim's own writer does; missing = empty cells).
    let expected = "PathFileType\t4\t(X/Y/Z)\ttake.trc\n\
        DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n\
        30\t30\t2\t3\tm\t30\t1\t2\n\
        Frame#\tTime\tl_hand\t\t\tr_hand\t\t\thead\t\t\t\n\
        \t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\t\n\
        \n\
        1\t0.000000\t0.500000\t1.250000\t-2.000000\t-0.500000\t1.000000\t-2.125000\t0.000000\t1.750000\t-2.000000\t\n\
        2\t0.033333\t\t\t\t-0.500000\t1.000000\t-2.000000\t\t\t\t\n";
    assert_eq!(write(&small(), "take.trc").unwrap(), expected);

    let mut mm = small();
    mm.units = Units::Millimetres;
    mm.fps = 29.97;
    let text = write(&mm, "take_mm.trc").unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "PathFileType\t4\t(X/Y/Z)\ttake_mm.trc");
    assert_eq!(lines[2], "29.97\t29.97\t2\t3\tmm\t29.97\t1\t2");
    assert_eq!(
        lines[6],
        "1\t0.000000\t500.000\t1250.000\t-2000.000\t-500.000\t1000.000\t-2125.000\t0.000\t1750.000\t-2000.000\t"
    );
}

/// OpenSim's tokenizer (FileAdapter::tokenize in opensim-core): split on the delimiters,
/// keep empty tokens between delimiters, keep the text after the last delimiter only if it is
/// not empty.
fn opensim_tokens(line: &str) -> Vec<String> {
    let line = line.trim_end_matches('\r');
    let mut tokens: Vec<String> = line.split('\t').map(|t| t.trim().to_string()).collect();
    if tokens.last().is_some_and(|t| t.is_empty()) {
        tokens.pop();
    }
    tokens
}

#[test]
fn output_satisfies_opensims_reader_rules() {
    // TRCFileAdapter::extendRead: line 1 starts with PathFileType; line 2 has exactly its eight
    // keys (empty tokens erased); line 3 as many values; line 4 (empties erased) is Frame#,
    // Time and NumMarkers names; line 5 (empties erased) X1 Y1 Z1 … ; blank lines before the
    // data are skipped; every data row has exactly 2 + 3·NumMarkers tokens.
    let data = small();
    let text = write(&data, "take.trc").unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let nonempty = |l: &str| -> Vec<String> {
        opensim_tokens(l)
            .into_iter()
            .filter(|t| !t.is_empty())
            .collect()
    };
    assert!(lines[0].starts_with("PathFileType"));
    assert_eq!(nonempty(lines[1]), METADATA_KEYS);
    assert_eq!(nonempty(lines[2]).len(), 8);
    let labels = nonempty(lines[3]);
    assert_eq!(labels[..2], ["Frame#", "Time"]);
    assert_eq!(labels[2..], ["l_hand", "r_hand", "head"]);
    assert_eq!(
        nonempty(lines[4]),
        ["X1", "Y1", "Z1", "X2", "Y2", "Z2", "X3", "Y3", "Z3"]
    );
    assert!(lines[5].is_empty());
    for row in &lines[6..] {
        let t = opensim_tokens(row);
        assert_eq!(t.len(), 2 + 3 * 3, "{row:?}");
        // A missing marker is three empty cells (OpenSim reads them as NaN).
    }
    let last = opensim_tokens(lines[7]);
    assert_eq!(last[2..5], ["", "", ""]);
    assert_eq!(last[8..11], ["", "", ""]);
}

fn cmu_joints(units: Units) -> Option<TrcData> {
    let dir = monocap_testkit::shared_data("bvh")?;
    let mut m = monocap_bvh::read(&dir.join("cmu_131_01.bvh")).unwrap_or_else(|e| panic!("{e}"));
    m.frames.truncate(240);
    let mut d = TrcData::from_motion(&m, monocap_testkit::CMU_METRES_PER_UNIT, units);
    // Knock out some markers (a different set each frame), including the last column.
    let n = d.markers.len();
    for (f, row) in d.frames.iter_mut().enumerate() {
        row[f % n] = None;
        if f % 7 == 0 {
            row[n - 1] = None;
        }
    }
    Some(d)
}

#[test]
fn round_trip_keeps_every_value_within_the_printed_precision() {
    for units in [Units::Metres, Units::Millimetres] {
        let data = cmu_joints(units).unwrap_or_else(|| synthetic(units));
        let text = write(&data, "take.trc").unwrap();
        let back = parse(&text, "take.trc").unwrap();
        assert_eq!(back.markers, data.markers);
        assert_eq!(back.fps, data.fps);
        assert_eq!(back.units, units);
        assert_eq!(back.frames.len(), data.frames.len());
        let mut worst = 0.0f64;
        for (a, b) in data.frames.iter().zip(&back.frames) {
            for (pa, pb) in a.iter().zip(b) {
                match (pa, pb) {
                    (Some(pa), Some(pb)) => {
                        let d = (*pa - *pb).abs().max_element();
                        worst = worst.max(d);
                        assert!(d <= PRINTED_HALF_ULP_M, "{pa:?} → {pb:?}");
                    }
                    (None, None) => {}
                    _ => panic!("missing-ness changed: {pa:?} → {pb:?}"),
                }
            }
        }
        eprintln!("{units:?}: worst coordinate error {worst:.2e} m");
    }
}

/// A stand-in when the shared data is absent: small and large coordinates, gaps.
fn synthetic(units: Units) -> TrcData {
    let n = 5;
    let frames = (0..200)
        .map(|f| {
            (0..n)
                .map(|k| {
                    if (f + k) % 11 == 0 {
                        None
                    } else {
                        let t = f as f64 * 0.013 + k as f64;
                        Some(DVec3::new(t.sin() * 2.5, t.cos() * 1e-4, -3.0 - t))
                    }
                })
                .collect()
        })
        .collect();
    TrcData {
        markers: (0..n).map(|k| format!("m{k}")).collect(),
        fps: 60.0,
        units,
        frames,
    }
}

#[test]
fn files_as_other_tools_write_them_are_read() {
    // CRLF line endings, no blank line before the data, NaN for missing, spaces after the
    // metadata values, no trailing tabs, millimetres.
    let text = "PathFileType\t4\t(X/Y/Z)\tother.trc\r\n\
        DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\r\n\
        100\t100\t2\t2\tmm\t100\t1\t2\r\n\
        Frame#\tTime\tA\t\t\tB\r\n\
        \t\tX1\tY1\tZ1\tX2\tY2\tZ2\r\n\
        1\t0\t1000\t2000\t3000\tNaN\tNaN\tNaN\r\n\
        2\t0.01\t1\t2\t3\t4\t5\t6\r\n";
    let d = parse(text, "other.trc").unwrap();
    assert_eq!(d.markers, ["A", "B"]);
    assert_eq!(d.fps, 100.0);
    assert_eq!(d.units, Units::Millimetres);
    assert_eq!(d.frames[0][0], Some(DVec3::new(1.0, 2.0, 3.0)));
    assert_eq!(d.frames[0][1], None);
    assert_eq!(d.frames[1][1], Some(DVec3::new(0.004, 0.005, 0.006)));
}

#[test]
fn malformed_files_fail_with_the_line_and_the_reason() {
    let good = write(&small(), "t.trc").unwrap();
    let lines: Vec<&str> = good.split('\n').collect();
    let with_line = |i: usize, new: &str| {
        let mut l = lines.clone();
        l[i] = new;
        l.join("\n")
    };
    let msg = |t: &str| parse(t, "t.trc").unwrap_err().to_string();
    assert_eq!(
        msg("hello\n"),
        "t.trc:1: the file does not start with PathFileType"
    );
    assert!(msg(&with_line(1, "DataRate\tCameraRate")).starts_with("t.trc:2: expected the keys"));
    assert_eq!(
        msg(&with_line(2, "30\t30\t2\t3\tinch\t30\t1\t2")),
        "t.trc:3: Units \"inch\" is not supported (m or mm)"
    );
    assert_eq!(
        msg(&with_line(2, "0\t30\t2\t3\tm\t30\t1\t2")),
        "t.trc:3: DataRate \"0\" is not a positive number"
    );
    assert_eq!(
        msg(&with_line(3, "Frame#\tTime\tl_hand\t\t\tr_hand")),
        "t.trc:4: NumMarkers says 3 but 2 marker names follow"
    );
    assert!(msg(&with_line(4, "\t\tX1\tY1\tZ1")).starts_with("t.trc:5: expected the coordinate"));
    assert_eq!(
        msg(&with_line(7, "2\t0.03\t1\t2\t3")),
        "t.trc:8: expected 11 cells (Frame#, Time, 3 per marker), found 5"
    );
    assert_eq!(
        msg(&with_line(
            6,
            "1\t0\t0.5\t1.25\tx\t-0.5\t1\t-2\t0\t1.75\t-2\t"
        )),
        "t.trc:7: cell 5 (\"x\") is not a number"
    );
    assert_eq!(
        msg(&with_line(2, "30\t30\t5\t3\tm\t30\t1\t5")),
        "t.trc:3: NumFrames says 5 but 2 data rows follow"
    );
    assert_eq!(
        msg("PathFileType\t4\n"),
        "t.trc:2: the file ends before the metadata keys line"
    );
    // A huge NumFrames allocates nothing up front: it is only compared at the end.
    assert!(
        msg(&with_line(
            2,
            "30\t30\t18446744073709551615\t3\tm\t30\t1\t2"
        ))
        .contains("NumFrames")
    );
}

#[test]
fn unwritable_data_is_refused() {
    let mut d = small();
    d.markers[1] = "r hand\t".into();
    assert!(matches!(write(&d, "t.trc"), Err(TrcError::Data(_))));
    let mut d = small();
    d.frames[1].pop();
    assert_eq!(
        write(&d, "t.trc").unwrap_err().to_string(),
        "cannot write TRC: frame 1 has 2 positions for 3 markers"
    );
    let mut d = small();
    d.frames[0][2] = Some(DVec3::new(f64::NAN, 0.0, 0.0));
    assert!(
        write(&d, "t.trc")
            .unwrap_err()
            .to_string()
            .contains("not finite")
    );
    let mut d = small();
    d.fps = 0.0;
    assert!(write(&d, "t.trc").is_err());
}

#[test]
fn write_to_and_read_use_the_file_name() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("joints.trc");
    write_to(&path, &small()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("PathFileType\t4\t(X/Y/Z)\tjoints.trc\n"));
    assert_eq!(read(&path).unwrap(), parse(&text, "x").unwrap());
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(
            mode, 0o644,
            "an ordinary file, not the temporary file's 0600"
        );
    }
    let err = read(&dir.path().join("absent.trc"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("absent.trc: cannot read"), "{err}");
}
