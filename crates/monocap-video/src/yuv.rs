//! YUV <-> RGB conversion for every planar source and writer, through `yuvutils-rs` (SIMD, no
//! per-pixel branches). Chroma is upsampled by replication, as ffmpeg's default rgb24 path does.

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

/// Picture rows converted per pass in [`Planes::to_rgb`]: even (4:2:0 chroma rows pair up)
/// and small enough that one band of 1920-pixel RGB (~184 KiB) stays in L2.
const BAND_ROWS: usize = 32;

impl<'a> Planes<'a> {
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

    /// Converts to interleaved RGB8 into `out` (length `width * height * 3`).
    pub fn to_rgb_into(&self, out: &mut [u8]) -> Result<(), String> {
        self.check()?;
        let (w, h) = (self.width, self.height);
        if out.len() != w as usize * h as usize * 3 {
            return Err("output buffer has the wrong size".into());
        }
        let r = range(self.full_range);
        let m = self.matrix.to_yuv();
        let res = match self.chroma {
            Chroma::Mono => {
                let gray = YuvGrayImage {
                    y_plane: self.y,
                    y_stride: self.y_stride as u32,
                    width: w,
                    height: h,
                };
                yuvutils_rs::yuv400_to_rgb(&gray, out, w * 3, r, m)
            }
            c => {
                let img = YuvPlanarImage {
                    y_plane: self.y,
                    y_stride: self.y_stride as u32,
                    u_plane: self.u,
                    u_stride: self.c_stride as u32,
                    v_plane: self.v,
                    v_stride: self.c_stride as u32,
                    width: w,
                    height: h,
                };
                match c {
                    Chroma::C420 => yuvutils_rs::yuv420_to_rgb(&img, out, w * 3, r, m),
                    Chroma::C422 => yuvutils_rs::yuv422_to_rgb(&img, out, w * 3, r, m),
                    _ => yuvutils_rs::yuv444_to_rgb(&img, out, w * 3, r, m),
                }
            }
        };
        res.map_err(|e| format!("colour conversion failed: {e:?}"))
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
        let mut y0 = 0;
        while y0 < h {
            let rows = BAND_ROWS.min(h - y0);
            let band = &mut scratch[..row_bytes * rows];
            self.band(y0, rows).to_rgb_into(band)?;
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

    /// The `rows` picture rows from `y0` on (`y0` even for 4:2:0) as planes of their own.
    fn band(&self, y0: usize, rows: usize) -> Planes<'a> {
        let cy0 = match self.chroma {
            Chroma::C420 => y0 / 2,
            _ => y0,
        };
        let chroma_from = |p: &'a [u8]| p.get(cy0 * self.c_stride..).unwrap_or(&[]);
        Planes {
            y: self.y.get(y0 * self.y_stride..).unwrap_or(&[]),
            u: chroma_from(self.u),
            v: chroma_from(self.v),
            height: rows as u32,
            ..*self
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
