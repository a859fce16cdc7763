//! Pixel buffers shared by every stage: the channel count is part of the type, so an RGB frame
//! and a one-channel mask cannot be mixed up (the idea of kornia-rs's `Image<T, C>`).

use crate::error::CoreError;

/// Largest width or height any stage will allocate for; a header claiming more is refused.
///
/// 16384 covers 16K video with room to spare while keeping one RGB frame under 1 GiB.
pub const MAX_DIMENSION: u32 = 16_384;

/// An 8-bit image with `C` interleaved channels, rows top to bottom, no padding.
#[derive(Clone, PartialEq, Eq)]
pub struct Image<const C: usize> {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

/// An interleaved R, G, B frame.
pub type RgbImage = Image<3>;
/// A one-channel brightness (luma) plane.
pub type LumaImage = Image<1>;

impl<const C: usize> std::fmt::Debug for Image<C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Image<{C}>({}x{})", self.width, self.height)
    }
}

impl<const C: usize> Image<C> {
    /// A black image of the given size; refuses sizes that are zero or beyond [`MAX_DIMENSION`].
    pub fn new(width: u32, height: u32) -> Result<Self, CoreError> {
        check_dimensions(width, height)?;
        Ok(Self {
            width,
            height,
            data: vec![0; width as usize * height as usize * C],
        })
    }

    /// Wraps existing pixel data, checking that its length is `width * height * C`.
    pub fn from_vec(width: u32, height: u32, data: Vec<u8>) -> Result<Self, CoreError> {
        check_dimensions(width, height)?;
        let expected = width as usize * height as usize * C;
        if data.len() != expected {
            return Err(CoreError::ImageSize {
                width,
                height,
                channels: C,
                expected,
                actual: data.len(),
            });
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// All pixel bytes, row-major, `C` bytes per pixel.
    pub fn as_bytes(&self) -> &[u8] {
        &self.data
    }

    /// All pixel bytes, mutable.
    pub fn as_bytes_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// Gives the pixel bytes away.
    pub fn into_vec(self) -> Vec<u8> {
        self.data
    }

    /// One row's bytes.
    pub fn row(&self, y: u32) -> &[u8] {
        let stride = self.width as usize * C;
        let start = y as usize * stride;
        &self.data[start..start + stride]
    }

    /// The pixel at (x, y); `None` outside the image.
    pub fn get(&self, x: u32, y: u32) -> Option<[u8; C]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * C;
        let mut px = [0u8; C];
        px.copy_from_slice(&self.data[i..i + C]);
        Some(px)
    }

    /// Sets the pixel at (x, y); does nothing outside the image (drawing code clips this way).
    pub fn put(&mut self, x: u32, y: u32, px: [u8; C]) {
        if x < self.width && y < self.height {
            let i = (y as usize * self.width as usize + x as usize) * C;
            self.data[i..i + C].copy_from_slice(&px);
        }
    }

    /// Sets every pixel to `px`.
    pub fn fill(&mut self, px: [u8; C]) {
        for chunk in self.data.chunks_exact_mut(C) {
            chunk.copy_from_slice(&px);
        }
    }
}

impl RgbImage {
    /// Rec. 601 luma of every pixel (the weights Y4M/H.264 sources use), for brightness-only work.
    pub fn to_luma(&self) -> LumaImage {
        let data = self
            .data
            .chunks_exact(3)
            .map(|p| {
                ((77 * u32::from(p[0]) + 150 * u32::from(p[1]) + 29 * u32::from(p[2]) + 128) >> 8)
                    as u8
            })
            .collect();
        LumaImage {
            width: self.width,
            height: self.height,
            data,
        }
    }
}

fn check_dimensions(width: u32, height: u32) -> Result<(), CoreError> {
    if width == 0 || height == 0 || width > MAX_DIMENSION || height > MAX_DIMENSION {
        return Err(CoreError::ImageDimensions { width, height });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_absurd_sizes() {
        assert!(RgbImage::new(0, 10).is_err());
        assert!(RgbImage::new(MAX_DIMENSION + 1, 10).is_err());
        let e = RgbImage::from_vec(2, 2, vec![0; 11]).unwrap_err();
        assert!(e.to_string().contains("expected 12"), "{e}");
    }

    #[test]
    fn put_get_and_luma() {
        let mut im = RgbImage::new(3, 2).unwrap();
        im.put(2, 1, [255, 255, 255]);
        im.put(5, 5, [1, 1, 1]); // clipped, no panic
        assert_eq!(im.get(2, 1), Some([255, 255, 255]));
        assert_eq!(im.get(3, 0), None);
        let l = im.to_luma();
        assert_eq!(l.get(2, 1), Some([255]));
        assert_eq!(l.get(0, 0), Some([0]));
    }
}
