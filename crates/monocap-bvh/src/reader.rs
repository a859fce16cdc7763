//! The BVH parser: a hand-written tokenizer over the borrowed text (no per-token allocation),
//! an iterative hierarchy parser (so a deeply nested file cannot overflow the stack) and a
//! line-based motion parser (so a frame line with too few or too many values is caught where
//! it happens instead of shifting every later frame).

use crate::error::{BvhError, line_column};
use monocap_core::glam::{DQuat, DVec3};
use monocap_core::rotation::euler_to_quat;
use monocap_core::{Channel, Joint, Motion, Pose, Skeleton};

/// The most channels one joint can have: three positions and three rotations.
pub const MAX_CHANNELS_PER_JOINT: usize = 6;
/// Largest magnitude accepted for an OFFSET component or a channel value (skeleton units,
/// or degrees for rotations). Real files use centimetres, inches or metres: 1e6 is 10 km in
/// centimetres, and 1e6 degrees is 2,800 turns of an unwrapped spinning joint, far past any
/// capture. Beyond it the values are corrupt, and they overflow to infinity once scaled or
/// squared (a root at 1e308 gave -inf marker positions), or make `sin`/`cos` meaningless.
pub const MAX_ABS_VALUE: f64 = 1e6;
/// Frame Times accepted, in seconds: 1e-5 s is a 100 kHz capture, 10 s a frame every ten
/// seconds (time-lapse). Outside it a file's keys land at time 0 or past `u32::MAX` ticks in
/// the formats monocap writes (`.x` keys are integer ticks).
pub const FRAME_TIME_RANGE_S: std::ops::RangeInclusive<f64> = 1e-5..=10.0;

/// A token: a slice of the original text and its byte offset there.
#[derive(Clone, Copy, Debug)]
struct Tok<'a> {
    text: &'a str,
    start: usize,
}

impl Tok<'_> {
    fn end(&self) -> usize {
        self.start + self.text.len()
    }

    fn is(&self, keyword: &str) -> bool {
        self.text.eq_ignore_ascii_case(keyword)
    }
}

/// Shows a token in a message; long tokens are cut so that a binary file gives a short message.
fn shown(t: &str) -> String {
    /// Characters of an offending token quoted in a message.
    const MAX_SHOWN: usize = 40;
    if t.chars().count() > MAX_SHOWN {
        let cut: String = t.chars().take(MAX_SHOWN).collect();
        format!("'{cut}…'")
    } else {
        format!("'{t}'")
    }
}

/// Parses a channel name; the case of the letters is not significant (some exporters write
/// `XPOSITION`).
fn channel_from_name(name: &str) -> Option<Channel> {
    const ALL: [Channel; 6] = [
        Channel::Xposition,
        Channel::Yposition,
        Channel::Zposition,
        Channel::Xrotation,
        Channel::Yrotation,
        Channel::Zrotation,
    ];
    ALL.into_iter()
        .find(|c| c.name().eq_ignore_ascii_case(name))
}

struct Parser<'a> {
    text: &'a str,
    source: &'a str,
    pos: usize,
}

/// A joint whose `{` has been read but not its `}`.
struct Open {
    joint: usize,
    /// Offset of the `{`, to say where an unclosed joint began.
    brace: usize,
    has_offset: bool,
    has_channels: bool,
}

impl<'a> Parser<'a> {
    fn error(&self, offset: usize, message: impl Into<String>) -> BvhError {
        let (line, column) = line_column(self.text, offset);
        BvhError::Syntax {
            source_name: self.source.to_string(),
            line,
            column,
            message: message.into(),
        }
    }

    fn position(&self, offset: usize) -> String {
        let (l, c) = line_column(self.text, offset);
        format!("{l}:{c}")
    }

    /// The next token of the hierarchy: `{` and `}` stand alone, anything else runs to the next
    /// whitespace or brace.
    fn next(&mut self) -> Option<Tok<'a>> {
        let bytes = self.text.as_bytes();
        while self.pos < bytes.len() && bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if self.pos >= bytes.len() {
            return None;
        }
        let start = self.pos;
        if bytes[start] == b'{' || bytes[start] == b'}' {
            self.pos += 1;
        } else {
            while self.pos < bytes.len()
                && !bytes[self.pos].is_ascii_whitespace()
                && bytes[self.pos] != b'{'
                && bytes[self.pos] != b'}'
            {
                self.pos += 1;
            }
        }
        Some(Tok {
            text: &self.text[start..self.pos],
            start,
        })
    }

    fn peek(&mut self) -> Option<Tok<'a>> {
        let saved = self.pos;
        let t = self.next();
        self.pos = saved;
        t
    }

    /// The next token if it is on the current line (no newline between here and it).
    fn next_on_line(&mut self) -> Option<Tok<'a>> {
        let saved = self.pos;
        let t = self.next()?;
        if self.text[saved..t.start].contains('\n') {
            self.pos = saved;
            return None;
        }
        Some(t)
    }

    /// The next token or an error at the end of the text saying what was expected.
    fn next_or_eof(&mut self, expected: &str, context: &str) -> Result<Tok<'a>, BvhError> {
        self.next().ok_or_else(|| {
            self.error(
                self.text.len(),
                format!("unexpected end of file: expected {expected}{context}"),
            )
        })
    }

    fn number(&mut self, what: &str) -> Result<f64, BvhError> {
        let t = self.next_or_eof(what, "")?;
        parse_bounded(t.text).map_err(|m| self.error(t.start, format!("{what}: {m}")))
    }

    /// Reads `HIERARCHY … MOTION`, returning the joints and the joint indices in the order
    /// their CHANNELS lines appear (the order of values on a motion line; it differs from the
    /// joint order when a CHANNELS line follows a child joint's block).
    fn hierarchy(&mut self) -> Result<(Vec<Joint>, Vec<usize>), BvhError> {
        let t = self.next_or_eof("'HIERARCHY'", "")?;
        if !t.is("HIERARCHY") {
            return Err(self.error(
                t.start,
                format!("expected 'HIERARCHY', found {}", shown(t.text)),
            ));
        }
        let t = self.next_or_eof("'ROOT'", "")?;
        if !t.is("ROOT") {
            return Err(self.error(
                t.start,
                format!("expected 'ROOT' after HIERARCHY, found {}", shown(t.text)),
            ));
        }
        let mut joints: Vec<Joint> = Vec::new();
        // Where each name was first declared, to point at it when it comes again.
        let mut declared: std::collections::HashMap<&'a str, usize> = Default::default();
        let mut stack: Vec<Open> = Vec::new();
        let mut channel_order: Vec<usize> = Vec::new();
        // `Some(keyword token)` while a ROOT/JOINT header still has to be read.
        let mut pending: Option<(Tok<'a>, Option<usize>)> = Some((t, None));
        loop {
            if let Some((kw, parent)) = pending.take() {
                let (name, name_start) = self.joint_name(kw)?;
                if let Some(&first) = declared.get(name) {
                    return Err(self.error(
                        name_start,
                        format!(
                            "joint name '{name}' is used twice (first at {})",
                            self.position(first)
                        ),
                    ));
                }
                declared.insert(name, name_start);
                let brace = self.next_or_eof("'{'", &format!(" after {} name", kw.text))?;
                if brace.text != "{" {
                    return Err(self.error(
                        brace.start,
                        format!(
                            "expected '{{' after {} name, found {}",
                            kw.text.to_ascii_uppercase(),
                            shown(brace.text)
                        ),
                    ));
                }
                joints.push(Joint {
                    name: name.to_string(),
                    parent,
                    offset: DVec3::ZERO,
                    channels: Vec::new(),
                    end_site: None,
                });
                stack.push(Open {
                    joint: joints.len() - 1,
                    brace: brace.start,
                    has_offset: false,
                    has_channels: false,
                });
                continue;
            }
            let Some(open) = stack.last_mut() else {
                break;
            };
            let j = open.joint;
            let Some(t) = self.next() else {
                let (l, c) = line_column(self.text, open.brace);
                return Err(self.error(
                    self.text.len(),
                    format!(
                        "unexpected end of file inside joint '{}' (opened at {l}:{c})",
                        joints[j].name
                    ),
                ));
            };
            if t.is("OFFSET") {
                if open.has_offset {
                    return Err(self.error(
                        t.start,
                        format!("joint '{}' has a second OFFSET", joints[j].name),
                    ));
                }
                open.has_offset = true;
                joints[j].offset = self.offset()?;
            } else if t.is("CHANNELS") {
                if open.has_channels {
                    return Err(self.error(
                        t.start,
                        format!("joint '{}' has a second CHANNELS line", joints[j].name),
                    ));
                }
                open.has_channels = true;
                channel_order.push(j);
                joints[j].channels = self.channels(&joints[j].name)?;
            } else if t.is("JOINT") {
                pending = Some((t, Some(j)));
            } else if t.is("End") {
                let site = self.next_or_eof("'Site'", " after 'End'")?;
                if !site.is("Site") {
                    return Err(self.error(
                        site.start,
                        format!("expected 'Site' after 'End', found {}", shown(site.text)),
                    ));
                }
                if joints[j].end_site.is_some() {
                    return Err(self.error(
                        t.start,
                        format!("joint '{}' has a second End Site", joints[j].name),
                    ));
                }
                joints[j].end_site = Some(self.end_site_body()?);
            } else if t.text == "}" {
                if !open.has_offset {
                    return Err(self.error(
                        t.start,
                        format!("joint '{}' ends without an OFFSET", joints[j].name),
                    ));
                }
                stack.pop();
            } else if t.is("ROOT") {
                return Err(self.error(
                    t.start,
                    format!("ROOT inside joint '{}' (a missing '}}'?)", joints[j].name),
                ));
            } else {
                return Err(self.error(
                    t.start,
                    format!(
                        "expected OFFSET, CHANNELS, JOINT, End Site or '}}' in joint '{}', found {}",
                        joints[j].name,
                        shown(t.text)
                    ),
                ));
            }
        }
        Ok((joints, channel_order))
    }

    /// The name after ROOT/JOINT: the words on the same line before `{` (names with spaces
    /// exist in the wild), joined by single spaces when there are several.
    fn joint_name(&mut self, kw: Tok<'a>) -> Result<(&'a str, usize), BvhError> {
        let Some(first) = self.next_on_line() else {
            return Err(self.error(kw.end(), format!("expected a name after {}", kw.text)));
        };
        if first.text == "{" || first.text == "}" {
            return Err(self.error(
                first.start,
                format!(
                    "expected a name after {}, found {}",
                    kw.text,
                    shown(first.text)
                ),
            ));
        }
        let mut end = first.end();
        loop {
            let saved = self.pos;
            match self.next_on_line() {
                Some(t) if t.text != "{" && t.text != "}" => end = t.end(),
                _ => {
                    self.pos = saved;
                    break;
                }
            }
        }
        Ok((&self.text[first.start..end], first.start))
    }

    fn offset(&mut self) -> Result<DVec3, BvhError> {
        let x = self.number("OFFSET x")?;
        let y = self.number("OFFSET y")?;
        let z = self.number("OFFSET z")?;
        Ok(DVec3::new(x, y, z))
    }

    /// `CHANNELS n name…` after the keyword: checks the count against the names that follow.
    fn channels(&mut self, joint: &str) -> Result<Vec<Channel>, BvhError> {
        let t = self.next_or_eof("a channel count", " after CHANNELS")?;
        let n: usize = match t.text.parse() {
            Ok(n) if n <= MAX_CHANNELS_PER_JOINT => n,
            _ => {
                return Err(self.error(
                    t.start,
                    format!(
                        "expected a channel count 0..={MAX_CHANNELS_PER_JOINT} after CHANNELS, found {}",
                        shown(t.text)
                    ),
                ));
            }
        };
        let mut channels = Vec::with_capacity(n);
        for k in 0..n {
            let name = self.next_or_eof("a channel name", "")?;
            match channel_from_name(name.text) {
                Some(c) if channels.contains(&c) => {
                    return Err(self.error(
                        name.start,
                        format!("joint '{joint}' lists channel {} twice", c.name()),
                    ));
                }
                Some(c) => channels.push(c),
                None if is_structure(name.text) => {
                    return Err(self.error(
                        name.start,
                        format!(
                            "CHANNELS {n} lists only {k} channel names before {}",
                            shown(name.text)
                        ),
                    ));
                }
                None => {
                    return Err(self.error(
                        name.start,
                        format!("unknown channel name {}", shown(name.text)),
                    ));
                }
            }
        }
        if let Some(extra) = self.peek()
            && channel_from_name(extra.text).is_some()
        {
            return Err(self.error(
                extra.start,
                format!(
                    "CHANNELS {n} is followed by more channel names: {}",
                    shown(extra.text)
                ),
            ));
        }
        Ok(channels)
    }

    /// `{ OFFSET x y z }` of an End Site.
    fn end_site_body(&mut self) -> Result<DVec3, BvhError> {
        let t = self.next_or_eof("'{'", " after End Site")?;
        if t.text != "{" {
            return Err(self.error(
                t.start,
                format!("expected '{{' after End Site, found {}", shown(t.text)),
            ));
        }
        let t = self.next_or_eof("OFFSET", " in End Site")?;
        if !t.is("OFFSET") {
            return Err(self.error(
                t.start,
                format!("expected OFFSET in End Site, found {}", shown(t.text)),
            ));
        }
        let offset = self.offset()?;
        let t = self.next_or_eof("'}'", " closing End Site")?;
        if t.text != "}" {
            return Err(self.error(
                t.start,
                format!("expected '}}' closing End Site, found {}", shown(t.text)),
            ));
        }
        Ok(offset)
    }

    /// Reads a label of one or more words such as `Frame Time:` (case-insensitive, the colon may
    /// be attached, separate or missing) and returns the value token after it, which may be
    /// attached to the colon (`Frames:3069`).
    fn labelled_value(&mut self, words: &[&str]) -> Result<Tok<'a>, BvhError> {
        let label = words.join(" ");
        for (i, word) in words.iter().enumerate() {
            let t = self.next_or_eof(&format!("'{label}:'"), "")?;
            let head = t.text.get(..word.len());
            if !head.is_some_and(|h| h.eq_ignore_ascii_case(word)) {
                return Err(self.error(
                    t.start,
                    format!("expected '{label}:', found {}", shown(t.text)),
                ));
            }
            let rest = &t.text[word.len()..];
            let last = i + 1 == words.len();
            if !last {
                if !rest.is_empty() {
                    return Err(self.error(
                        t.start,
                        format!("expected '{label}:', found {}", shown(t.text)),
                    ));
                }
                continue;
            }
            let (rest, rest_start) = match rest.strip_prefix(':') {
                Some(r) => (r, t.start + word.len() + 1),
                None => (rest, t.start + word.len()),
            };
            if !rest.is_empty() {
                if rest_start == t.start + word.len() {
                    // Something like `Framesx`: not the label at all.
                    return Err(self.error(
                        t.start,
                        format!("expected '{label}:', found {}", shown(t.text)),
                    ));
                }
                return Ok(Tok {
                    text: rest,
                    start: rest_start,
                });
            }
        }
        let mut v = self.next_or_eof(&format!("a value after '{label}:'"), "")?;
        if v.text == ":" {
            v = self.next_or_eof(&format!("a value after '{label}:'"), "")?;
        } else if let Some(r) = v.text.strip_prefix(':') {
            v = Tok {
                text: r,
                start: v.start + 1,
            };
        }
        Ok(v)
    }

    /// Reads `MOTION`, `Frames:`, `Frame Time:` and returns (frame count, frame time).
    fn motion_header(&mut self) -> Result<(usize, Tok<'a>, f64), BvhError> {
        let t = self.next_or_eof("'MOTION'", " after the hierarchy")?;
        if t.is("ROOT") {
            return Err(self.error(t.start, "a second ROOT is not supported"));
        }
        if !t.is("MOTION") {
            return Err(self.error(
                t.start,
                format!(
                    "expected 'MOTION' after the hierarchy, found {}",
                    shown(t.text)
                ),
            ));
        }
        let n = self.labelled_value(&["Frames"])?;
        let count: usize = n.text.parse().map_err(|_| {
            self.error(
                n.start,
                format!(
                    "expected a frame count after 'Frames:', found {}",
                    shown(n.text)
                ),
            )
        })?;
        let ft = self.labelled_value(&["Frame", "Time"])?;
        let frame_time = match parse_finite(ft.text) {
            Ok(v) if FRAME_TIME_RANGE_S.contains(&v) => v,
            Ok(v) if v > 0.0 => {
                return Err(self.error(
                    ft.start,
                    format!(
                        "Frame Time {} is outside {}..={} s",
                        shown(ft.text),
                        FRAME_TIME_RANGE_S.start(),
                        FRAME_TIME_RANGE_S.end()
                    ),
                ));
            }
            Ok(_) => {
                return Err(self.error(
                    ft.start,
                    format!("Frame Time must be positive, found {}", shown(ft.text)),
                ));
            }
            Err(m) => return Err(self.error(ft.start, format!("Frame Time: {m}"))),
        };
        if let Some(extra) = self.next_on_line() {
            return Err(self.error(
                extra.start,
                format!("unexpected {} after Frame Time", shown(extra.text)),
            ));
        }
        Ok((count, n, frame_time))
    }
}

/// True for the words that structure a hierarchy, to tell a short CHANNELS list from a typo.
fn is_structure(t: &str) -> bool {
    [
        "{", "}", "JOINT", "End", "OFFSET", "CHANNELS", "ROOT", "MOTION",
    ]
    .iter()
    .any(|k| t.eq_ignore_ascii_case(k))
}

/// Parses a finite number; the error text says what was found.
fn parse_finite(t: &str) -> Result<f64, String> {
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("value {} is not finite", shown(t))),
        Err(_) => Err(format!("expected a number, found {}", shown(t))),
    }
}

/// Parses a finite number of magnitude at most [`MAX_ABS_VALUE`].
fn parse_bounded(t: &str) -> Result<f64, String> {
    let v = parse_finite(t)?;
    if v.abs() > MAX_ABS_VALUE {
        return Err(format!(
            "value {} is too large (the limit is ±{MAX_ABS_VALUE:e})",
            shown(t)
        ));
    }
    Ok(v)
}

/// Where a channel's value goes in a pose.
#[derive(Clone, Copy)]
enum Slot {
    /// Component of the translation.
    Position(usize),
    /// Index among the joint's rotation channels (= position in its Euler order).
    Rotation(usize),
}

/// Parses BVH text; `source` names the file in error messages.
pub fn parse(text: &str, source: &str) -> Result<Motion, BvhError> {
    // A UTF-8 byte-order mark is not part of the text; strip it but keep columns honest by
    // parsing the rest (the mark sits before line 1, column 1).
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut p = Parser {
        text,
        source,
        pos: 0,
    };
    let (joints, channel_order) = p.hierarchy()?;
    let (count, count_tok, frame_time) = p.motion_header()?;

    let plan: Vec<(usize, Slot)> = channel_order
        .iter()
        .flat_map(|&j| {
            let joint = &joints[j];
            let mut rot = 0;
            joint.channels.iter().map(move |c| {
                let slot = if c.is_rotation() {
                    rot += 1;
                    Slot::Rotation(rot - 1)
                } else {
                    Slot::Position(c.axis().index())
                };
                (j, slot)
            })
        })
        .collect();
    let orders: Vec<_> = joints.iter().map(|j| j.rotation_order()).collect();
    let channel_count = plan.len();
    let joint_count = joints.len();

    let skeleton = Skeleton::new(joints).map_err(|e| p.error(0, e.to_string()))?;

    // Bounded allocation: never reserve more frames than the remaining text could hold (each
    // value needs at least one digit and one separator).
    let remaining = text.len() - p.pos;
    let capacity = count.min(remaining / (2 * channel_count.max(1)) + 1);
    let mut frames: Vec<Pose> = Vec::with_capacity(capacity);
    let mut values = vec![0.0f64; channel_count];
    let mut angles = vec![[0.0f64; 3]; joint_count];

    // Skip the end of the Frame Time line.
    let mut line_start = match text[p.pos..].find('\n') {
        Some(i) => p.pos + i + 1,
        None => text.len(),
    };
    while line_start < text.len() {
        let line_end = text[line_start..]
            .find('\n')
            .map_or(text.len(), |i| line_start + i);
        let line = &text[line_start..line_end];
        let this_start = line_start;
        line_start = line_end + 1;
        let mut words = line.split_ascii_whitespace();
        // Blank lines carry no frame, unless there are no channels at all (then every line is
        // an empty frame, as the writer writes them).
        if channel_count > 0 && line.trim_ascii().is_empty() {
            continue;
        }
        let at = |w: &str| w.as_ptr() as usize - text.as_ptr() as usize;
        if frames.len() == count {
            if line.trim_ascii().is_empty() {
                continue;
            }
            let first = line.trim_ascii_start();
            return Err(p.error(
                at(first),
                format!("more frame lines than 'Frames: {count}'"),
            ));
        }
        for (k, v) in values.iter_mut().enumerate() {
            match words.next() {
                Some(w) => {
                    *v = parse_bounded(w).map_err(|m| {
                        p.error(
                            at(w),
                            format!("frame {} value {}: {m}", frames.len(), k + 1),
                        )
                    })?;
                }
                None => {
                    let end = this_start + line.trim_ascii_end().len();
                    return Err(p.error(
                        end,
                        format!(
                            "frame {} has {k} values, expected {channel_count} (one per channel)",
                            frames.len()
                        ),
                    ));
                }
            }
        }
        if let Some(w) = words.next() {
            return Err(p.error(
                at(w),
                format!(
                    "frame {} has more than {channel_count} values (one per channel)",
                    frames.len()
                ),
            ));
        }
        let mut translations = vec![DVec3::ZERO; joint_count];
        for a in angles.iter_mut() {
            *a = [0.0; 3];
        }
        for (&(j, slot), &v) in plan.iter().zip(&values) {
            match slot {
                Slot::Position(axis) => translations[j][axis] = v,
                Slot::Rotation(r) => angles[j][r] = v.to_radians(),
            }
        }
        let rotations: Vec<DQuat> = orders
            .iter()
            .zip(&angles)
            .map(|(&o, &a)| euler_to_quat(o, a))
            .collect();
        frames.push(Pose {
            translations,
            rotations,
        });
    }
    if frames.len() < count {
        return Err(p.error(
            text.len(),
            format!(
                "file ends after {} of {count} frames (declared at {})",
                frames.len(),
                p.position(count_tok.start)
            ),
        ));
    }
    Ok(Motion {
        skeleton,
        frame_time,
        frames,
    })
}
