//! Malformed input: every problem gives an error naming file, line and column (checked exactly,
//! counted by hand on the text below), and no input makes the parser panic.

use proptest::prelude::*;

/// A valid file; the line numbers in the comments are the ones the tests count against.
const BASE: &str = "HIERARCHY
ROOT hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT chest
\t{
\t\tOFFSET 0 1 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 1 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.04
0 1 2 3 4 5 6 7 8
1 2 3 4 5 6 7 8 9
";
// line 1 HIERARCHY · 2 ROOT · 3 { · 4 OFFSET · 5 CHANNELS 6 · 6 JOINT chest · 7 { · 8 OFFSET
// 9 CHANNELS 3 · 10 End Site · 11 { · 12 OFFSET · 13 } · 14 } · 15 } · 16 MOTION · 17 Frames
// 18 Frame Time · 19 frame 0 · 20 frame 1

/// `BASE` with 1-based line `n` replaced by `new` (or removed when `new` is `None`).
fn with_line(n: usize, new: Option<&str>) -> String {
    let mut out = String::new();
    for (i, l) in BASE.lines().enumerate() {
        if i + 1 == n {
            if let Some(r) = new {
                out.push_str(r);
                out.push('\n');
            }
        } else {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

/// Parses text that must fail and checks the whole message, position included.
#[track_caller]
fn fails(text: &str, line: usize, column: usize, message: &str) {
    let err = match monocap_bvh::parse(text, "bad.bvh") {
        Ok(_) => panic!("parsed although it should fail with {message:?}"),
        Err(e) => e,
    };
    assert_eq!(
        err.to_string(),
        format!("bad.bvh:{line}:{column}: {message}")
    );
    assert_eq!((err.line(), err.column()), (Some(line), Some(column)));
    assert_eq!(err.message(), message);
}

#[test]
fn base_is_valid() {
    let m = monocap_bvh::parse(BASE, "ok.bvh").unwrap();
    assert_eq!(m.frames.len(), 2);
    assert_eq!(m.skeleton.channel_count(), 9);
}

#[test]
fn missing_opening_brace() {
    fails(
        &with_line(7, None),
        7,
        3,
        "expected '{' after JOINT name, found 'OFFSET'",
    );
    fails(
        &with_line(3, None),
        3,
        2,
        "expected '{' after ROOT name, found 'OFFSET'",
    );
    fails(
        &with_line(11, None),
        11,
        4,
        "expected '{' after End Site, found 'OFFSET'",
    );
}

#[test]
fn missing_closing_brace() {
    fails(
        &with_line(15, None),
        15,
        1,
        "expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint 'hips', found 'MOTION'",
    );
    // Without the End Site's '}', the chest's '}' closes the End Site and the root's closes
    // the chest: the hierarchy is one brace short when MOTION comes.
    fails(
        &with_line(13, None),
        15,
        1,
        "expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint 'hips', found 'MOTION'",
    );
}

#[test]
fn too_few_values_on_a_motion_line() {
    // "1 2 3 4 5 6 7 8" is 15 characters: the missing ninth value was expected at column 16.
    fails(
        &with_line(20, Some("1 2 3 4 5 6 7 8")),
        20,
        16,
        "frame 1 has 8 values, expected 9 (one per channel)",
    );
    // Trailing spaces and CR do not move the position.
    fails(
        &with_line(20, Some("1 2 3 4 5 6 7 8  \r")),
        20,
        16,
        "frame 1 has 8 values, expected 9 (one per channel)",
    );
}

#[test]
fn too_many_values_on_a_motion_line() {
    // "0 1 2 3 4 5 6 7 8 " is 18 characters: the tenth value starts at column 19.
    fails(
        &with_line(19, Some("0 1 2 3 4 5 6 7 8 9")),
        19,
        19,
        "frame 0 has more than 9 values (one per channel)",
    );
}

#[test]
fn unknown_channel_name() {
    // "\t\tCHANNELS 3 Zrotation " is 23 characters.
    fails(
        &with_line(9, Some("\t\tCHANNELS 3 Zrotation Wrotation Yrotation")),
        9,
        24,
        "unknown channel name 'Wrotation'",
    );
}

#[test]
fn repeated_channel() {
    fails(
        &with_line(9, Some("\t\tCHANNELS 3 Zrotation Xrotation Zrotation")),
        9,
        34,
        "joint 'chest' lists channel Zrotation twice",
    );
}

#[test]
fn non_finite_values() {
    fails(
        &with_line(19, Some("0 1 2 NaN 4 5 6 7 8")),
        19,
        7,
        "frame 0 value 4: value 'NaN' is not finite",
    );
    fails(
        &with_line(20, Some("1 2 3 4 5 6 7 8 inf")),
        20,
        17,
        "frame 1 value 9: value 'inf' is not finite",
    );
    // A literal too large for f64 becomes infinite and is refused as well.
    fails(
        &with_line(19, Some("1e999 1 2 3 4 5 6 7 8")),
        19,
        1,
        "frame 0 value 1: value '1e999' is not finite",
    );
    fails(
        &with_line(8, Some("\t\tOFFSET 0 -inf 0")),
        8,
        12,
        "OFFSET y: value '-inf' is not finite",
    );
    fails(
        &with_line(18, Some("Frame Time: nan")),
        18,
        13,
        "Frame Time: value 'nan' is not finite",
    );
}

#[test]
fn non_numeric_values() {
    fails(
        &with_line(19, Some("0 1 2 3 abc 5 6 7 8")),
        19,
        9,
        "frame 0 value 5: expected a number, found 'abc'",
    );
    fails(
        &with_line(19, Some("0 1 2 3 4 5 6 7 8,")),
        19,
        17,
        "frame 0 value 9: expected a number, found '8,'",
    );
    fails(
        &with_line(8, Some("\t\tOFFSET 0 x 0")),
        8,
        12,
        "OFFSET y: expected a number, found 'x'",
    );
    fails(
        &with_line(17, Some("Frames: two")),
        17,
        9,
        "expected a frame count after 'Frames:', found 'two'",
    );
    fails(
        &with_line(17, Some("Frames: -2")),
        17,
        9,
        "expected a frame count after 'Frames:', found '-2'",
    );
    fails(
        &with_line(18, Some("Frame Time: 0")),
        18,
        13,
        "Frame Time must be positive, found '0'",
    );
}

#[test]
fn truncated_inside_the_hierarchy() {
    // Cut after line 9: the end of the text is line 10, column 1.
    let cut: String = BASE.lines().take(9).map(|l| format!("{l}\n")).collect();
    fails(
        &cut,
        10,
        1,
        "unexpected end of file inside joint 'chest' (opened at 7:2)",
    );
    // Cut in the middle of an OFFSET (no newline at the end): the end is after "0 1".
    let i = BASE.find("OFFSET 0 1 0").unwrap() + "OFFSET 0 1".len();
    fails(
        &BASE[..i],
        8,
        13,
        "unexpected end of file: expected OFFSET z",
    );
    fails("", 1, 1, "unexpected end of file: expected 'HIERARCHY'");
    fails("HIERARCHY\nROOT", 2, 5, "expected a name after ROOT");
}

#[test]
fn fewer_motion_lines_than_frames() {
    // Two frames declared at 17:9, one given; the text ends at line 20, column 1.
    fails(
        &with_line(20, None),
        20,
        1,
        "file ends after 1 of 2 frames (declared at 17:9)",
    );
    let no_frames: String = BASE.lines().take(18).map(|l| format!("{l}\n")).collect();
    fails(
        &no_frames,
        19,
        1,
        "file ends after 0 of 2 frames (declared at 17:9)",
    );
}

#[test]
fn more_motion_lines_than_frames() {
    let text = format!("{BASE}2 3 4 5 6 7 8 9 10\n");
    fails(&text, 21, 1, "more frame lines than 'Frames: 2'");
}

#[test]
fn absurd_frame_counts() {
    // Far more frames than the text holds: reported where the text ends, nothing huge is
    // reserved (tests/allocation.rs measures that).
    fails(
        &with_line(17, Some("Frames: 999999999999999")),
        21,
        1,
        "file ends after 2 of 999999999999999 frames (declared at 17:9)",
    );
    // Beyond usize: not a frame count at all.
    fails(
        &with_line(17, Some("Frames: 99999999999999999999999999")),
        17,
        9,
        "expected a frame count after 'Frames:', found '99999999999999999999999999'",
    );
}

#[test]
fn duplicate_joint_names() {
    fails(
        &with_line(6, Some("\tJOINT hips")),
        6,
        8,
        "joint name 'hips' is used twice (first at 2:6)",
    );
}

#[test]
fn channel_count_not_matching_names() {
    // "\t\tCHANNELS 2 Zrotation Xrotation " is 33 characters: the third name is one too many.
    fails(
        &with_line(9, Some("\t\tCHANNELS 2 Zrotation Xrotation Yrotation")),
        9,
        34,
        "CHANNELS 2 is followed by more channel names: 'Yrotation'",
    );
    // Four announced, three listed: the next word is `End` on line 10, column 3.
    fails(
        &with_line(9, Some("\t\tCHANNELS 4 Zrotation Xrotation Yrotation")),
        10,
        3,
        "CHANNELS 4 lists only 3 channel names before 'End'",
    );
    fails(
        &with_line(9, Some("\t\tCHANNELS 7 Zrotation Xrotation Yrotation")),
        9,
        12,
        "expected a channel count 0..=6 after CHANNELS, found '7'",
    );
}

#[test]
fn structure_errors() {
    fails(
        &with_line(1, Some("HIERARCHYX")),
        1,
        1,
        "expected 'HIERARCHY', found 'HIERARCHYX'",
    );
    fails(
        &with_line(16, Some("MOTIONS")),
        16,
        1,
        "expected 'MOTION' after the hierarchy, found 'MOTIONS'",
    );
    fails(
        &with_line(16, Some("ROOT other")),
        16,
        1,
        "a second ROOT is not supported",
    );
    fails(
        &with_line(8, Some("\t\tOFFSET 0 1 0\n\t\tOFFSET 0 1 0")),
        9,
        3,
        "joint 'chest' has a second OFFSET",
    );
    fails(
        &with_line(8, None),
        13,
        2,
        "joint 'chest' ends without an OFFSET",
    );
    fails(
        &with_line(10, Some("\t\tEnd Sight")),
        10,
        7,
        "expected 'Site' after 'End', found 'Sight'",
    );
    fails(
        &with_line(18, Some("Frame Time: 0.04 extra")),
        18,
        18,
        "unexpected 'extra' after Frame Time",
    );
    fails(
        &with_line(17, Some("Framez: 2")),
        17,
        1,
        "expected 'Frames:', found 'Framez:'",
    );
}

#[test]
fn crlf_does_not_move_positions() {
    let crlf = with_line(20, Some("1 2 3 4 5 6 7 8")).replace('\n', "\r\n");
    fails(
        &crlf,
        20,
        16,
        "frame 1 has 8 values, expected 9 (one per channel)",
    );
    let crlf = with_line(6, Some("\tJOINT hips")).replace('\n', "\r\n");
    fails(
        &crlf,
        6,
        8,
        "joint name 'hips' is used twice (first at 2:6)",
    );
}

#[test]
fn columns_count_characters_not_bytes() {
    // "\tJOINT brüst " is 13 characters but 14 bytes: the '}' is at column 14.
    fails(
        &with_line(6, Some("\tJOINT brüst }")),
        6,
        14,
        "expected '{' after JOINT name, found '}'",
    );
    fails(
        &with_line(19, Some("0 1 2 3 4 5 6 7 ∞ 9")),
        19,
        17,
        "frame 0 value 9: expected a number, found '∞'",
    );
}

#[test]
fn non_utf8_file_is_located() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("latin1.bvh");
    let mut bytes = BASE.as_bytes().to_vec();
    // Replace the 'c' of "chest" (line 6, column 8) by a Latin-1 byte.
    let i = BASE.find("chest").unwrap();
    bytes[i] = 0xE9;
    std::fs::write(&path, &bytes).unwrap();
    let err = monocap_bvh::read(&path).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!("{}:6:8: the file is not UTF-8 text", path.display())
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Any cut of a valid file either parses or fails with a position inside the text.
    #[test]
    fn truncation_never_panics(cut in 0usize..BASE.len()) {
        let text = &BASE[..cut];
        if let Err(e) = monocap_bvh::parse(text, "cut.bvh") {
            let lines = text.lines().count() + 1;
            prop_assert!(e.line().is_some_and(|l| l >= 1 && l <= lines), "{e}");
        }
    }

    /// Random byte edits never panic (the parser only returns).
    #[test]
    fn mutations_never_panic(edits in proptest::collection::vec((0usize..BASE.len(), any::<u8>()), 1..6)) {
        let mut bytes = BASE.as_bytes().to_vec();
        for (i, b) in edits {
            bytes[i] = b;
        }
        let text = String::from_utf8_lossy(&bytes);
        let _ = monocap_bvh::parse(&text, "fuzz.bvh");
    }
}

#[test]
fn values_too_large_to_use() {
    fails(
        &with_line(19, Some("1e308 1 2 3 4 5 6 7 8")),
        19,
        1,
        "frame 0 value 1: value '1e308' is too large (the limit is ±1e6)",
    );
    fails(
        &with_line(20, Some("1 2 3 4 -2e6 6 7 8 9")),
        20,
        9,
        "frame 1 value 5: value '-2e6' is too large (the limit is ±1e6)",
    );
    fails(
        &with_line(8, Some("\t\tOFFSET 0 1e7 0")),
        8,
        12,
        "OFFSET y: value '1e7' is too large (the limit is ±1e6)",
    );
    fails(
        &with_line(12, Some("\t\t\tOFFSET 1e300 1 0")),
        12,
        11,
        "OFFSET x: value '1e300' is too large (the limit is ±1e6)",
    );
    // The bound itself is still a value.
    assert!(monocap_bvh::parse(&with_line(19, Some("1e6 1 2 3 4 5 6 7 -1e6")), "ok.bvh").is_ok());
}

#[test]
fn frame_times_outside_the_usable_range() {
    fails(
        &with_line(18, Some("Frame Time: 1e-300")),
        18,
        13,
        "Frame Time '1e-300' is outside 0.00001..=10 s",
    );
    fails(
        &with_line(18, Some("Frame Time: 1e300")),
        18,
        13,
        "Frame Time '1e300' is outside 0.00001..=10 s",
    );
    for ok in ["0.00001", "10", "0.0083333"] {
        let text = with_line(18, Some(&format!("Frame Time: {ok}")));
        assert!(monocap_bvh::parse(&text, "ok.bvh").is_ok(), "{ok}");
    }
}
