//! Interlaced pictures: a frame woven from two fields taken half a frame apart is rebuilt from
//! the field taken first, the other field's rows interpolated from it.
//!
//! A marker moving 10 px between the fields of a woven frame comes out as two combs of 1-px
//! rows, which connected-component labelling sees as a row of thin blobs or none at all. One
//! field, line-doubled by interpolation, gives every marker one solid blob at one instant, at
//! half the vertical detail: the simplest deinterlacer that never mixes two instants
//! (ffmpeg's `bwdif` and `yadif` keep more detail where nothing moves, and blend where
//! something does).

use monocap_core::image::Image;

/// Which field of a woven frame was taken first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldOrder {
    /// The even rows (0, 2, …) first: Y4M `It`, ffmpeg `tt`/`tb`.
    TopFirst,
    /// The odd rows (1, 3, …) first: Y4M `Ib`, ffmpeg `bb`/`bt`, PAL DV.
    BottomFirst,
}

impl FieldOrder {
    /// How a note names it.
    pub fn describe(self) -> &'static str {
        match self {
            FieldOrder::TopFirst => "top field first",
            FieldOrder::BottomFirst => "bottom field first",
        }
    }

    /// The order ffprobe's `field_order` names (`tt`, `tb`, `bb`, `bt`), or `None` for a
    /// progressive or unknown stream. The first letter decides: the header's comment reads
    /// `tb` as "top coded first, bottom displayed first", but ffmpeg's own Y4M demuxer reads
    /// `It` (top field first) as `tb` and its muxer writes `tb` back as `It`.
    pub fn from_ffprobe(field_order: &str) -> Option<FieldOrder> {
        match field_order {
            "tt" | "tb" => Some(FieldOrder::TopFirst),
            "bb" | "bt" => Some(FieldOrder::BottomFirst),
            _ => None,
        }
    }

    /// The note a reader gives when it rebuilds every frame from this first field.
    pub fn rebuilt_note(self) -> String {
        format!(
            "interlaced ({}): each frame is rebuilt from its first field, the other field's rows interpolated, so a moving marker is one blob at one instant (at half the vertical detail)",
            self.describe()
        )
    }
}

/// How to read pictures that may be interlaced: what the file's flags say, or what the
/// person says instead (a progressive camera's file flagged interlaced is otherwise read at
/// half its vertical detail, and an interlaced one flagged progressive comes out combed).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FieldMode {
    /// Rebuild from the first field where the file is flagged interlaced.
    #[default]
    Auto,
    /// Read every frame whole, whatever the flags.
    Progressive,
    /// Rebuild every frame from this field, whatever the flags.
    First(FieldOrder),
}

impl FieldMode {
    /// The name `--fields` takes for it.
    pub fn name(self) -> &'static str {
        match self {
            FieldMode::Auto => "auto",
            FieldMode::Progressive => "progressive",
            FieldMode::First(FieldOrder::TopFirst) => "top",
            FieldMode::First(FieldOrder::BottomFirst) => "bottom",
        }
    }

    /// The field each frame is rebuilt from, given the order the file declares.
    pub fn rebuild(self, declared: Option<FieldOrder>) -> Option<FieldOrder> {
        match self {
            FieldMode::Auto => declared,
            FieldMode::Progressive => None,
            FieldMode::First(order) => Some(order),
        }
    }

    /// The note a reader gives for this choice over a file declaring `declared`, if any.
    pub fn note(self, declared: Option<FieldOrder>) -> Option<String> {
        match (self, declared) {
            (FieldMode::Auto, d) => d.map(FieldOrder::rebuilt_note),
            (FieldMode::Progressive, None) => None,
            (FieldMode::Progressive, Some(d)) => Some(format!(
                "flagged interlaced ({}) but read as progressive, as asked: every frame whole",
                d.describe()
            )),
            (FieldMode::First(o), d) if d == Some(o) => Some(o.rebuilt_note()),
            (FieldMode::First(o), d) => Some(format!(
                "{}, as asked (the file is flagged {})",
                o.rebuilt_note(),
                d.map_or("progressive or not at all", FieldOrder::describe)
            )),
        }
    }
}

/// Rebuilds `image` from its first field: the other field's rows become the mean of the rows
/// above and below (the one neighbour at the picture's edge).
pub fn keep_first_field<const C: usize>(image: &mut Image<C>, order: FieldOrder) {
    let (w, h) = (image.width() as usize, image.height() as usize);
    if h < 2 {
        return;
    }
    let row = w * C;
    let data = image.as_bytes_mut();
    let first_replaced = match order {
        FieldOrder::TopFirst => 1,
        FieldOrder::BottomFirst => 0,
    };
    for y in (first_replaced..h).step_by(2) {
        let (above, below) = (y.checked_sub(1), (y + 1 < h).then_some(y + 1));
        match (above, below) {
            (Some(a), Some(b)) => {
                for x in 0..row {
                    let m =
                        (u16::from(data[a * row + x]) + u16::from(data[b * row + x])).div_ceil(2);
                    data[y * row + x] = m as u8;
                }
            }
            (Some(n), None) | (None, Some(n)) => data.copy_within(n * row..(n + 1) * row, y * row),
            (None, None) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use monocap_core::LumaImage;

    /// A picture whose even rows hold `even` and odd rows `odd`.
    fn woven(w: u32, h: u32, even: u8, odd: u8) -> LumaImage {
        let data = (0..h)
            .flat_map(|y| std::iter::repeat_n(if y % 2 == 0 { even } else { odd }, w as usize))
            .collect();
        LumaImage::from_vec(w, h, data).unwrap()
    }

    #[test]
    fn the_second_field_is_replaced_by_the_first_one_interpolated() {
        let mut top = woven(3, 5, 200, 10);
        keep_first_field(&mut top, FieldOrder::TopFirst);
        assert!(
            top.as_bytes().iter().all(|&v| v == 200),
            "{:?}",
            top.as_bytes()
        );
        let mut bottom = woven(3, 5, 200, 10);
        keep_first_field(&mut bottom, FieldOrder::BottomFirst);
        assert!(
            bottom.as_bytes().iter().all(|&v| v == 10),
            "{:?}",
            bottom.as_bytes()
        );
    }

    #[test]
    fn ffprobe_field_orders_are_read_by_their_first_letter() {
        // ffmpeg's Y4M demuxer reads `It` as `tb`, and its muxer writes `tb` back as `It`.
        for (name, order) in [
            ("tt", Some(FieldOrder::TopFirst)),
            ("tb", Some(FieldOrder::TopFirst)),
            ("bb", Some(FieldOrder::BottomFirst)),
            ("bt", Some(FieldOrder::BottomFirst)),
            ("progressive", None),
            ("unknown", None),
            ("", None),
        ] {
            assert_eq!(FieldOrder::from_ffprobe(name), order, "{name:?}");
        }
    }

    #[test]
    fn replaced_rows_are_the_mean_of_their_neighbours() {
        let mut img = LumaImage::from_vec(1, 4, vec![0, 99, 100, 99]).unwrap();
        keep_first_field(&mut img, FieldOrder::TopFirst);
        // Row 1 between 0 and 100; row 3 at the bottom edge copies row 2.
        assert_eq!(img.as_bytes(), &[0, 50, 100, 100]);
    }
}
