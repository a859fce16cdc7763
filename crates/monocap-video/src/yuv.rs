//! YUV <-> RGB conversion for every planar source and writer, through `yuvutils-rs` (SIMD, no
//! per-pixel branches). Subsampled chroma is first brought to full resolution here with the
//! triangle filter ([`Planes::upsample`]), so a marker's colour edge moves with the marker.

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
        let ys = width as usize * height as usize;
        let (cw, ch) = chroma.plane_size(width, height);
        let cs = cw as usize * ch as usize;
        let part = |a: usize, b: usize| buf.get(a..b.min(buf.len())).unwrap_or(&[]);
        Planes {
            y: part(0, ys),
            y_stride: width as usize,
            u: part(ys, ys + cs),
            v: part(ys + cs, ys + 2 * cs),
            c_stride: cw as usize,
            width,
            height,
            chroma,
            full_range,
            matrix,
        }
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
    /// `out` (`width` per row), by the triangle filter: each chroma sample sits midway between
    /// the two pixels it covers (JPEG's and Y4M's default siting, and what ffmpeg's scaler
    /// writes from RGB), and each pixel takes its own sample and the next nearest 3:1 in each
    /// subsampled direction. Replicating each sample over its pixels (ffmpeg's rgb24 output, and
    /// this reader before) snaps a colour edge to the even pixels, so a small marker's colour
    /// reads up to a pixel wider or narrower with where it falls on that grid: through x264
    /// 4:2:0 the walk's markers, calibrated in the still init pose, read 0.92–1.03 of one
    /// size, and the size cue solved the left arm mirrored (MPJPE 55.0 mm; the 4:4:4 picture
    /// 26.3, this 26.0). Co-sited chroma (H.264's default for cameras) measured 29.9 mm with
    /// the tracks 0.37 px off against 0.24 on these ffmpeg-made files. `sums` is scratch.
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
                let i = (y / 2).min(ch - 1);
                let other = if y.is_multiple_of(2) {
                    i.saturating_sub(1)
                } else {
                    (i + 1).min(ch - 1)
                };
                for ((s, &a), &b) in mid.iter_mut().zip(row(i)).zip(row(other)) {
                    *s = 3 * u16::from(a) + u16::from(b);
                }
            } else {
                for (s, &a) in mid.iter_mut().zip(row(y.min(ch - 1))) {
                    *s = 4 * u16::from(a);
                }
            }
            sums[0] = sums[1];
            sums[cw + 1] = sums[cw];
            // Horizontally: pixel 2j takes sample j and j − 1 at 3:1, pixel 2j + 1 j and j + 1.
            let dst = &mut out[r * w..(r + 1) * w];
            let (pairs, tail) = dst.split_at_mut(w / 2 * 2);
            let (left, here, right) = (&sums[..cw], &sums[1..=cw], &sums[2..]);
            for (((px, &l), &m), &rt) in pairs.chunks_exact_mut(2).zip(left).zip(here).zip(right) {
                px[0] = ((3 * m + l + 8) >> 4) as u8;
                px[1] = ((3 * m + rt + 8) >> 4) as u8;
            }
            if let Some(last) = tail.first_mut() {
                let (l, m) = (sums[cw - 1], sums[cw]);
                *last = ((3 * m + l + 8) >> 4) as u8;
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
/// V), for the Y4M writer.
pub fn rgb_to_planes(img: &RgbImage, chroma: Chroma) -> Result<Vec<u8>, String> {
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
                Chroma::C422 => yuvutils_rs::YuvChromaSubsampling::Yuv422,
                _ => yuvutils_rs::YuvChromaSubsampling::Yuv444,
            };
            let mut planar = YuvPlanarImageMut::<u8>::alloc(w, h, sub);
            let res = match c {
                Chroma::C420 => yuvutils_rs::rgb_to_yuv420(&mut planar, rgb, w * 3, r, m, mode),
                Chroma::C422 => yuvutils_rs::rgb_to_yuv422(&mut planar, rgb, w * 3, r, m, mode),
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
            };
            let mut whole = vec![0u8; (w * h * 3) as usize];
            p.to_rgb_into(&mut whole).unwrap();
            assert_eq!(p.to_rgb().unwrap().as_bytes(), &whole[..], "{chroma:?}");
        }
    }
}
