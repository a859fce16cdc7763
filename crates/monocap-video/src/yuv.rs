//! YUV <-> RGB conversion for every planar source and writer, through `yuvutils-rs` (SIMD, no
//! per-pixel branches). Subsampled chroma is first brought to full resolution here,
//! interpolated linearly from where the stream sites its samples ([`Siting`],
//! [`Planes::upsample`]), so a marker's colour edge moves with the marker and sits on it.

use monocap_core::{LumaImage, RgbImage};
use yuvutils_rs::{
    YuvConversionMode, YuvGrayImage, YuvPlanarImage, YuvPlanarImageMut, YuvRange, YuvStandardMatrix,
};

/// How the chroma planes are subsampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chroma {
    /// Half width, half height.
    C420,
    /// Half width, full height.
    C422,
    /// Full resolution.
    C444,
    /// No chroma (greyscale).
    Mono,
}

impl Chroma {
    /// Width and height of one chroma plane for a `w` x `h` picture (0x0 for mono).
    pub fn plane_size(self, w: u32, h: u32) -> (u32, u32) {
        match self {
            Chroma::C420 => (w.div_ceil(2), h.div_ceil(2)),
            Chroma::C422 => (w.div_ceil(2), h),
            Chroma::C444 => (w, h),
            Chroma::Mono => (0, 0),
        }
    }

    /// Bytes of one 8-bit frame (luma plus both chroma planes).
    pub fn frame_bytes(self, w: u32, h: u32) -> u64 {
        let (cw, ch) = self.plane_size(w, h);
        u64::from(w) * u64::from(h) + 2 * u64::from(cw) * u64::from(ch)
    }
}

/// Colour matrix of the YUV data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Matrix {
    /// ITU-R BT.601 (SD video, JPEG, the default when nothing is signalled).
    Bt601,
    /// ITU-R BT.709 (HD video).
    Bt709,
    /// ITU-R BT.2020 non-constant luminance (UHD/HDR video).
    Bt2020,
}

impl Matrix {
    /// From an H.264/HEVC VUI `matrix_coefficients` code (ISO/IEC 23091-2); unspecified and
    /// unknown codes fall back to BT.601, as ffmpeg's conversion does.
    pub fn from_code(code: u8) -> Self {
        match code {
            1 => Matrix::Bt709,
            9 | 10 => Matrix::Bt2020,
            _ => Matrix::Bt601,
        }
    }
}

impl Matrix {
    fn to_yuv(self) -> YuvStandardMatrix {
        match self {
            Matrix::Bt601 => YuvStandardMatrix::Bt601,
            Matrix::Bt709 => YuvStandardMatrix::Bt709,
            Matrix::Bt2020 => YuvStandardMatrix::Bt2020,
        }
    }
}

/// Where a subsampled chroma sample sits along one axis, between the two pixels it covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pos {
    /// Midway between them.
    #[default]
    Mid,
    /// On the first (even) one.
    Even,
    /// On the second (odd) one.
    Odd,
}

impl Pos {
    /// The same position on an axis of `len` pixels read backwards (a turned picture): the
    /// pairs stay pairs when `len` is even, and then the first pixel becomes the second.
    fn reversed(self, len: u32) -> Pos {
        match self {
            Pos::Even if len.is_multiple_of(2) => Pos::Odd,
            Pos::Odd if len.is_multiple_of(2) => Pos::Even,
            p => p,
        }
    }
}

/// Where each subsampled chroma sample sits among the luma samples it covers, across and
/// down (down only matters for 4:2:0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Siting {
    /// Along a row.
    pub across: Pos,
    /// Along a column.
    pub down: Pos,
}

impl Siting {
    /// Midway both ways: JPEG and JFIF, Y4M's `420jpeg` (its default), ffmpeg's scaler
    /// converting from RGB, H.264/HEVC `chroma_sample_loc_type` 1.
    pub const CENTRE: Siting = Siting {
        across: Pos::Mid,
        down: Pos::Mid,
    };
    /// On the left pixel of each pair, midway down: MPEG-2, H.264/HEVC type 0 (also what a
    /// stream that says nothing means, cameras' usual), Y4M's `420mpeg2` and `422`.
    pub const LEFT: Siting = Siting {
        across: Pos::Even,
        down: Pos::Mid,
    };
    /// On the top-left pixel: H.264/HEVC type 2; Y4M's `420paldv` (PAL DV, whose Cb and Cr
    /// sit on alternate rows, read as both on the top one).
    pub const TOP_LEFT: Siting = Siting {
        across: Pos::Even,
        down: Pos::Even,
    };

    /// From an H.264/HEVC VUI `chroma_sample_loc_type` (0–5; 0 when the stream says
    /// nothing): left, centre, top-left, top, bottom-left, bottom.
    pub fn from_h26x(code: u32) -> Self {
        let (across, down) = match code {
            1 => (Pos::Mid, Pos::Mid),
            2 => (Pos::Even, Pos::Even),
            3 => (Pos::Mid, Pos::Even),
            4 => (Pos::Even, Pos::Odd),
            5 => (Pos::Mid, Pos::Odd),
            _ => (Pos::Even, Pos::Mid),
        };
        Siting { across, down }
    }

    /// From ffprobe's `chroma_location`, which names the same six; `unspecified` or anything
    /// else reads as centre.
    pub fn from_ffprobe(name: &str) -> Self {
        let code = ["left", "center", "topleft", "top", "bottomleft", "bottom"]
            .iter()
            .position(|n| *n == name)
            .unwrap_or(1);
        Siting::from_h26x(code as u32)
    }

    /// The siting of a `width` x `height` picture once turned by `degrees_cw` (0, 90, 180,
    /// 270, as [`crate::mp4::rotate`] turns it): a quarter turn swaps across and down, and an
    /// axis read backwards swaps its first and second pixels.
    pub fn turned(self, degrees_cw: u32, (width, height): (u32, u32)) -> Self {
        let Siting { across, down } = self;
        match degrees_cw {
            90 => Siting {
                across: down.reversed(height),
                down: across,
            },
            180 => Siting {
                across: across.reversed(width),
                down: down.reversed(height),
            },
            270 => Siting {
                across: down,
                down: across.reversed(width),
            },
            _ => self,
        }
    }
}

fn range(full: bool) -> YuvRange {
    if full {
        YuvRange::Full
    } else {
        YuvRange::Limited
    }
}

/// One 8-bit planar picture borrowed from a decoder or file buffer.
#[derive(Debug, Clone, Copy)]
pub struct Planes<'a> {
    /// Luma samples, `y_stride` bytes per row.
    pub y: &'a [u8],
    /// Bytes per luma row.
    pub y_stride: usize,
    /// Cb samples (empty for mono).
    pub u: &'a [u8],
    /// Cr samples (empty for mono).
    pub v: &'a [u8],
    /// Bytes per chroma row.
    pub c_stride: usize,
    /// Picture width.
    pub width: u32,
    /// Picture height.
    pub height: u32,
    /// Subsampling.
    pub chroma: Chroma,
    /// True for full-range (JPEG) levels, false for limited (16..235) video levels.
    pub full_range: bool,
    /// Colour matrix.
    pub matrix: Matrix,
    /// Where the subsampled chroma samples sit.
    pub siting: Siting,
}

/// Scratch of [`Planes::band_to_rgb`]: the band's chroma at full resolution, and one row of
/// vertical sums.
#[derive(Default)]
struct Upsampled {
    u: Vec<u8>,
    v: Vec<u8>,
    sums: Vec<u16>,
}

/// Picture rows converted per pass in [`Planes::to_rgb`]: even (4:2:0 chroma rows pair up)
/// and small enough that one band of 1920-pixel RGB (~184 KiB) stays in L2.
const BAND_ROWS: usize = 32;

impl<'a> Planes<'a> {
    /// The planes of one tightly packed frame in `buf` (Y, then U, then V, no row padding: a
    /// Y4M frame, ffmpeg's rawvideo, [`rgb_to_planes`]'s output). A short `buf` gives short
    /// planes, which [`Planes::check`] reports.
    pub fn packed(
        buf: &'a [u8],
        (width, height): (u32, u32),
        chroma: Chroma,
        full_range: bool,
        matrix: Matrix,
    ) -> Planes<'a> {
        let ys = (width as usize * height as usize).min(buf.len());
        let (y, rest) = buf.split_at(ys);
        Planes::packed_after_luma(y, rest, (width, height), chroma, full_range, matrix)
    }

    /// [`Planes::packed`] with the luma plane in a buffer of its own and the chroma planes
    /// packed in `rest` (a reader that moves each frame's luma out without copying it).
    pub fn packed_after_luma(
        y: &'a [u8],
        rest: &'a [u8],
        (width, height): (u32, u32),
        chroma: Chroma,
        full_range: bool,
        matrix: Matrix,
    ) -> Planes<'a> {
        let (cw, ch) = chroma.plane_size(width, height);
        let cs = cw as usize * ch as usize;
        let part = |a: usize, b: usize| rest.get(a..b.min(rest.len())).unwrap_or(&[]);
        Planes {
            y,
            y_stride: width as usize,
            u: part(0, cs),
            v: part(cs, 2 * cs),
            c_stride: cw as usize,
            width,
            height,
            chroma,
            full_range,
            matrix,
            siting: Siting::CENTRE,
        }
    }

    /// These planes with their chroma sited as `siting` says.
    pub fn sited(self, siting: Siting) -> Planes<'a> {
        Planes { siting, ..self }
    }

    /// Checks that every plane is long enough for the declared size and strides, so the
    /// converter (which panics on short planes) is never handed bad input.
    pub fn check(&self) -> Result<(), String> {
        let (w, h) = (self.width as usize, self.height as usize);
        let need = |stride: usize, rows: usize, row_len: usize| {
            if rows == 0 {
                0
            } else {
                stride * (rows - 1) + row_len
            }
        };
        if self.y_stride < w || self.y.len() < need(self.y_stride, h, w) {
            return Err(format!(
                "luma plane too small ({} bytes, stride {}) for {}x{}",
                self.y.len(),
                self.y_stride,
                w,
                h
            ));
        }
        if self.chroma != Chroma::Mono {
            let (cw, ch) = self.chroma.plane_size(self.width, self.height);
            let n = need(self.c_stride, ch as usize, cw as usize);
            if self.c_stride < cw as usize || self.u.len() < n || self.v.len() < n {
                return Err(format!(
                    "chroma planes too small ({}/{} bytes, stride {}) for {}x{}",
                    self.u.len(),
                    self.v.len(),
                    self.c_stride,
                    cw,
                    ch
                ));
            }
        }
        Ok(())
    }

    /// Converts to interleaved RGB8 into `out` (length `width * height * 3`), band by band
    /// ([`BAND_ROWS`]).
    pub fn to_rgb_into(&self, out: &mut [u8]) -> Result<(), String> {
        self.check()?;
        let (w, h) = (self.width as usize, self.height as usize);
        if out.len() != w * h * 3 {
            return Err("output buffer has the wrong size".into());
        }
        let mut up = Upsampled::default();
        for (b, band) in out.chunks_mut((w * 3 * BAND_ROWS).max(1)).enumerate() {
            let rows = band.len() / (w * 3).max(1);
            self.band_to_rgb(b * BAND_ROWS, rows, band, &mut up)?;
        }
        Ok(())
    }

    /// Converts to a new RGB image. The image is filled band by band through a small scratch
    /// buffer that stays in cache, so the frame-sized buffer is written once instead of being
    /// zeroed first and then overwritten (that zeroing cost as much as the conversion at 1080p).
    pub fn to_rgb(&self) -> Result<RgbImage, String> {
        self.check()?;
        let (w, h) = (self.width as usize, self.height as usize);
        let row_bytes = w * 3;
        let mut data = Vec::with_capacity(row_bytes * h);
        let mut scratch = vec![0u8; row_bytes * BAND_ROWS.min(h)];
        let mut up = Upsampled::default();
        let mut y0 = 0;
        while y0 < h {
            let rows = BAND_ROWS.min(h - y0);
            let band = &mut scratch[..row_bytes * rows];
            self.band_to_rgb(y0, rows, band, &mut up)?;
            data.extend_from_slice(band);
            y0 += rows;
        }
        RgbImage::from_vec(self.width, self.height, data).map_err(|e| e.to_string())
    }

    /// [`Planes::to_rgb`] into `reuse` when it is an image of this size (one the consumer is
    /// done with): converting in place skips allocating a frame and copying the bands into it,
    /// 8 % of a one-core capture from Y4M.
    pub fn to_rgb_reusing(&self, reuse: Option<RgbImage>) -> Result<RgbImage, String> {
        match reuse {
            Some(mut img) if img.width() == self.width && img.height() == self.height => {
                self.to_rgb_into(img.as_bytes_mut())?;
                Ok(img)
            }
            _ => self.to_rgb(),
        }
    }

    /// Picture rows `y0..y0 + rows` as RGB8 into `out`. Subsampled chroma is first brought to
    /// full resolution by [`Planes::upsample`] into `up`, then converted as 4:4:4.
    fn band_to_rgb(
        &self,
        y0: usize,
        rows: usize,
        out: &mut [u8],
        up: &mut Upsampled,
    ) -> Result<(), String> {
        let (w, r, m) = (self.width, range(self.full_range), self.matrix.to_yuv());
        let y_plane = self.y.get(y0 * self.y_stride..).unwrap_or(&[]);
        let res = match self.chroma {
            Chroma::Mono => {
                let gray = YuvGrayImage {
                    y_plane,
                    y_stride: self.y_stride as u32,
                    width: w,
                    height: rows as u32,
                };
                yuvutils_rs::yuv400_to_rgb(&gray, out, w * 3, r, m)
            }
            Chroma::C444 => {
                let chroma_from = |p: &'a [u8]| p.get(y0 * self.c_stride..).unwrap_or(&[]);
                let img = YuvPlanarImage {
                    y_plane,
                    y_stride: self.y_stride as u32,
                    u_plane: chroma_from(self.u),
                    u_stride: self.c_stride as u32,
                    v_plane: chroma_from(self.v),
                    v_stride: self.c_stride as u32,
                    width: w,
                    height: rows as u32,
                };
                yuvutils_rs::yuv444_to_rgb(&img, out, w * 3, r, m)
            }
            Chroma::C420 | Chroma::C422 => {
                let n = w as usize * rows;
                up.u.resize(n, 0);
                up.v.resize(n, 0);
                self.upsample(self.u, y0, rows, &mut up.u, &mut up.sums);
                self.upsample(self.v, y0, rows, &mut up.v, &mut up.sums);
                let img = YuvPlanarImage {
                    y_plane,
                    y_stride: self.y_stride as u32,
                    u_plane: &up.u,
                    u_stride: w,
                    v_plane: &up.v,
                    v_stride: w,
                    width: w,
                    height: rows as u32,
                };
                yuvutils_rs::yuv444_to_rgb(&img, out, w * 3, r, m)
            }
        };
        res.map_err(|e| format!("colour conversion failed: {e:?}"))
    }

    /// One subsampled chroma `plane` at full resolution for picture rows `y0..y0 + rows`, into
    /// `out` (`width` per row), by linear interpolation between the chroma samples where they
    /// sit ([`Siting`]). Midway (JPEG's and Y4M's default siting, and what ffmpeg's scaler
    /// writes from RGB), each pixel takes its own sample and the next nearest 3:1 in each
    /// subsampled direction; co-sited, a pixel on a sample takes it and a pixel between two
    /// takes both 1:1. Replicating each sample over its pixels (ffmpeg's rgb24 output, and
    /// this reader before) snaps a colour edge to the even pixels, so a small marker's colour
    /// reads up to a pixel wider or narrower with where it falls on that grid: through x264
    /// 4:2:0 the walk's markers, calibrated in the still init pose, read 0.92–1.03 of one
    /// size, and the size cue solved the left arm mirrored (MPJPE 55.0 mm; the 4:4:4 picture
    /// 26.3, this 26.0). Read co-sited, those centred files tracked 0.37 px off against 0.24:
    /// the siting matters as much as the interpolation. `sums` is scratch.
    fn upsample(&self, plane: &[u8], y0: usize, rows: usize, out: &mut [u8], sums: &mut Vec<u16>) {
        let w = self.width as usize;
        let (cw, ch) = self.chroma.plane_size(self.width, self.height);
        let (cw, ch) = (cw as usize, ch as usize);
        if cw == 0 || ch == 0 {
            return;
        }
        let row = |i: usize| &plane[i * self.c_stride..i * self.c_stride + cw];
        // Four times each sample's value at this picture row, with the edge samples repeated
        // once either side so the horizontal pass needs no bounds tests.
        sums.resize(cw + 2, 0);
        for r in 0..rows {
            let y = y0 + r;
            let mid = &mut sums[1..=cw];
            if self.chroma == Chroma::C420 {
                // The two chroma rows this picture row lies between, and their weights (of 4).
                let i = (y / 2).min(ch - 1);
                let (prev, next) = (i.saturating_sub(1), (i + 1).min(ch - 1));
                let ((a, wa), (b, wb)) = match (self.siting.down, y.is_multiple_of(2)) {
                    (Pos::Mid, true) => ((i, 3), (prev, 1)),
                    (Pos::Mid, false) => ((i, 3), (next, 1)),
                    (Pos::Even, true) | (Pos::Odd, false) => ((i, 4), (i, 0)),
                    (Pos::Even, false) => ((i, 2), (next, 2)),
                    (Pos::Odd, true) => ((i, 2), (prev, 2)),
                };
                for ((s, &p), &q) in mid.iter_mut().zip(row(a)).zip(row(b)) {
                    *s = wa * u16::from(p) + wb * u16::from(q);
                }
            } else {
                for (s, &a) in mid.iter_mut().zip(row(y.min(ch - 1))) {
                    *s = 4 * u16::from(a);
                }
            }
            sums[0] = sums[1];
            sums[cw + 1] = sums[cw];
            // Across: pixels 2j and 2j + 1 from samples j − 1 (l), j (m) and j + 1 (rt), in
            // sixteenths; one loop per siting, so the loop body has no branch.
            let dst = &mut out[r * w..(r + 1) * w];
            let (pairs, tail) = dst.split_at_mut(w / 2 * 2);
            let (left, here, right) = (&sums[..cw], &sums[1..=cw], &sums[2..]);
            let taps = pairs.chunks_exact_mut(2).zip(left).zip(here).zip(right);
            // The pair as one little-endian u16, which the compiler stores in vectors.
            let put = |px: &mut [u8], a: u16, b: u16| {
                let v = ((a + 8) >> 4) | (((b + 8) >> 4) << 8);
                px.copy_from_slice(&v.to_le_bytes());
            };
            match self.siting.across {
                Pos::Mid => taps.for_each(|(((px, &l), &m), &rt)| put(px, 3 * m + l, 3 * m + rt)),
                Pos::Even => taps.for_each(|(((px, _), &m), &rt)| put(px, 4 * m, 2 * m + 2 * rt)),
                Pos::Odd => taps.for_each(|(((px, &l), &m), _)| put(px, 2 * l + 2 * m, 4 * m)),
            }
            if let Some(last) = tail.first_mut() {
                // Pixel 2j of the last sample, whose next sample is itself.
                let (l, m) = (sums[cw - 1], sums[cw]);
                let a = match self.siting.across {
                    Pos::Mid => 3 * m + l,
                    Pos::Even => 4 * m,
                    Pos::Odd => 2 * l + 2 * m,
                };
                *last = ((a + 8) >> 4) as u8;
            }
        }
    }

    /// Copies the luma plane out (dropping any stride padding).
    pub fn luma(&self) -> Result<LumaImage, String> {
        self.check()?;
        let (w, h) = (self.width as usize, self.height as usize);
        let data = if self.y_stride == w {
            self.y[..w * h].to_vec()
        } else {
            let mut d = Vec::with_capacity(w * h);
            for row in self.y.chunks(self.y_stride).take(h) {
                d.extend_from_slice(&row[..w]);
            }
            d
        };
        LumaImage::from_vec(self.width, self.height, data).map_err(|e| e.to_string())
    }
}

/// Converts an RGB image to tightly packed 8-bit limited-range BT.601 planes (Y, then U, then
/// V), for the Y4M writer, sited as Y4M's tags say: 4:2:0 midway (`420jpeg`, each chroma
/// sample the mean of its 2 × 2 pixels), 4:2:2 co-sited across (`422`: each sample the
/// 1-2-1 mean centred on its even pixel).
pub fn rgb_to_planes(img: &RgbImage, chroma: Chroma) -> Result<Vec<u8>, String> {
    if chroma == Chroma::C422 {
        let full = rgb_to_planes(img, Chroma::C444)?;
        let (w, h) = (img.width() as usize, img.height() as usize);
        let cw = w.div_ceil(2);
        let mut out = Vec::with_capacity(w * h + 2 * cw * h);
        out.extend_from_slice(&full[..w * h]);
        for plane in [&full[w * h..2 * w * h], &full[2 * w * h..]] {
            for row in plane.chunks_exact(w) {
                out.extend((0..cw).map(|j| {
                    let at = |x: usize| u16::from(row[x.min(w - 1)]);
                    let left = at((2 * j).saturating_sub(1));
                    ((left + 2 * at(2 * j) + at(2 * j + 1) + 2) >> 2) as u8
                }));
            }
        }
        return Ok(out);
    }
    let (w, h) = (img.width(), img.height());
    let r = YuvRange::Limited;
    let m = YuvStandardMatrix::Bt601;
    let mode = YuvConversionMode::Balanced;
    let rgb = img.as_bytes();
    match chroma {
        Chroma::Mono => Ok(img.to_luma().into_vec()),
        c => {
            let sub = match c {
                Chroma::C420 => yuvutils_rs::YuvChromaSubsampling::Yuv420,
                _ => yuvutils_rs::YuvChromaSubsampling::Yuv444,
            };
            let mut planar = YuvPlanarImageMut::<u8>::alloc(w, h, sub);
            let res = match c {
                Chroma::C420 => yuvutils_rs::rgb_to_yuv420(&mut planar, rgb, w * 3, r, m, mode),
                _ => yuvutils_rs::rgb_to_yuv444(&mut planar, rgb, w * 3, r, m, mode),
            };
            res.map_err(|e| format!("colour conversion failed: {e:?}"))?;
            let (cw, ch) = c.plane_size(w, h);
            let mut out = Vec::with_capacity(c.frame_bytes(w, h) as usize);
            push_plane(&mut out, planar.y_plane.borrow(), planar.y_stride, w, h);
            push_plane(&mut out, planar.u_plane.borrow(), planar.u_stride, cw, ch);
            push_plane(&mut out, planar.v_plane.borrow(), planar.v_stride, cw, ch);
            Ok(out)
        }
    }
}

fn push_plane(out: &mut Vec<u8>, plane: &[u8], stride: u32, w: u32, h: u32) {
    for row in plane.chunks(stride as usize).take(h as usize) {
        out.extend_from_slice(&row[..w as usize]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Turning a picture's planes and their siting converts to exactly the turned RGB of the
    /// unturned planes, for every siting a stream can signal and every quarter turn (even
    /// sizes, where the chroma pairs stay pairs).
    #[test]
    fn a_turned_siting_converts_like_the_turned_picture() {
        use crate::mp4::rotate;
        let (w, h) = (12u32, 8u32);
        let (cw, ch) = Chroma::C420.plane_size(w, h);
        let bytes =
            |n: u32, k: u32| -> Vec<u8> { (0..n).map(|i| ((i * k + 7) % 251) as u8).collect() };
        let (y, u, v) = (bytes(w * h, 37), bytes(cw * ch, 53), bytes(cw * ch, 91));
        let plane = |d: &[u8], pw: u32, ph: u32| LumaImage::from_vec(pw, ph, d.to_vec()).unwrap();
        for code in 0..6 {
            let siting = Siting::from_h26x(code);
            let packed = [&y[..], &u, &v].concat();
            let planes =
                Planes::packed(&packed, (w, h), Chroma::C420, false, Matrix::Bt601).sited(siting);
            let rgb = planes.to_rgb().unwrap();
            for deg in [90, 180, 270] {
                let ty = rotate(plane(&y, w, h), deg);
                let tu = rotate(plane(&u, cw, ch), deg);
                let tv = rotate(plane(&v, cw, ch), deg);
                let turned = Planes {
                    y: ty.as_bytes(),
                    y_stride: ty.width() as usize,
                    u: tu.as_bytes(),
                    v: tv.as_bytes(),
                    c_stride: tu.width() as usize,
                    width: ty.width(),
                    height: ty.height(),
                    siting: siting.turned(deg, (w, h)),
                    ..planes
                };
                assert_eq!(
                    turned.to_rgb().unwrap().as_bytes(),
                    rotate(rgb.clone(), deg).as_bytes(),
                    "type {code} turned {deg}"
                );
            }
        }
    }

    /// The six H.264/HEVC siting types and ffprobe's names for them.
    #[test]
    fn siting_codes_and_names() {
        use Pos::*;
        let s = |across, down| Siting { across, down };
        let expected = [
            ("left", s(Even, Mid)),
            ("center", s(Mid, Mid)),
            ("topleft", s(Even, Even)),
            ("top", s(Mid, Even)),
            ("bottomleft", s(Even, Odd)),
            ("bottom", s(Mid, Odd)),
        ];
        for (code, (name, siting)) in expected.iter().enumerate() {
            assert_eq!(Siting::from_h26x(code as u32), *siting, "{name}");
            assert_eq!(Siting::from_ffprobe(name), *siting, "{name}");
        }
        assert_eq!(Siting::from_ffprobe("unspecified"), Siting::CENTRE);
        assert_eq!(Siting::from_h26x(9), Siting::LEFT);
    }

    /// Band-wise conversion must give exactly what one whole-picture call gives, for every
    /// subsampling, odd sizes and a last band shorter than the others.
    #[test]
    fn banded_rgb_matches_one_pass() {
        let (w, h) = (37u32, 2 * BAND_ROWS as u32 + 7);
        // A deterministic pseudo-random byte pattern (xorshift), so every level range is hit.
        let mut state = 0x9E37_79B9u32;
        let mut noise = |n: usize| -> Vec<u8> {
            (0..n)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 17;
                    state ^= state << 5;
                    (state >> 24) as u8
                })
                .collect()
        };
        for chroma in [Chroma::C420, Chroma::C422, Chroma::C444, Chroma::Mono] {
            let (cw, ch) = chroma.plane_size(w, h);
            let y = noise((w * h) as usize);
            let u = noise((cw * ch) as usize);
            let v = noise((cw * ch) as usize);
            let p = Planes {
                y: &y,
                y_stride: w as usize,
                u: &u,
                v: &v,
                c_stride: cw as usize,
                width: w,
                height: h,
                chroma,
                full_range: false,
                matrix: Matrix::Bt709,
                siting: Siting::CENTRE,
            };
            let mut whole = vec![0u8; (w * h * 3) as usize];
            p.to_rgb_into(&mut whole).unwrap();
            assert_eq!(p.to_rgb().unwrap().as_bytes(), &whole[..], "{chroma:?}");
        }
    }
}
