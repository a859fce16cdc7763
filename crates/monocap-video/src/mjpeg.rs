//! Motion-JPEG frames: webcams and capture cards often omit the Huffman tables (the AVI1 MJPEG
//! convention says "use the standard ones"), which a still-image decoder refuses. The standard
//! tables of ITU-T T.81 Annex K.3 are inserted before the scan when a frame has none.
//!
//! Pixels follow ffmpeg's decode (`-pix_fmt rgb24`): its MJPEG decoder hands yuvj420p/yuvj422p
//! planes to swscale, whose unscaled converter for those formats repeats each chroma sample
//! over 2x2 (or 2x1) pixels and applies the full-range BT.601 matrix; there is no smoothing
//! (4:4:4 has nothing to upsample).
//! So the component planes are taken from zune-jpeg before its upsampling and converted by
//! [`crate::yuv`], which repeats chroma the same way.

use crate::yuv::{Chroma, Matrix, Planes, Siting};
use monocap_core::RgbImage;
use monocap_core::image::MAX_DIMENSION;
use zune_jpeg::errors::DecodeErrors;
use zune_jpeg::zune_core::bytestream::ZCursor;
use zune_jpeg::zune_core::colorspace::ColorSpace;
use zune_jpeg::zune_core::options::DecoderOptions;
use zune_jpeg::{JpegDecoder, PlaneInfo};

/// Annex K.3 tables as (class/id byte, 16 code-length counts, symbols).
const DC_LUMA_BITS: [u8; 16] = [0, 1, 5, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0];
const DC_CHROMA_BITS: [u8; 16] = [0, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0];
const DC_VALUES: [u8; 12] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];
const AC_LUMA_BITS: [u8; 16] = [0, 2, 1, 3, 3, 2, 4, 3, 5, 5, 4, 4, 0, 0, 1, 0x7d];
const AC_LUMA_VALUES: [u8; 162] = [
    0x01, 0x02, 0x03, 0x00, 0x04, 0x11, 0x05, 0x12, 0x21, 0x31, 0x41, 0x06, 0x13, 0x51, 0x61, 0x07,
    0x22, 0x71, 0x14, 0x32, 0x81, 0x91, 0xa1, 0x08, 0x23, 0x42, 0xb1, 0xc1, 0x15, 0x52, 0xd1, 0xf0,
    0x24, 0x33, 0x62, 0x72, 0x82, 0x09, 0x0a, 0x16, 0x17, 0x18, 0x19, 0x1a, 0x25, 0x26, 0x27, 0x28,
    0x29, 0x2a, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48, 0x49,
    0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68, 0x69,
    0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x83, 0x84, 0x85, 0x86, 0x87, 0x88, 0x89,
    0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a, 0xa2, 0xa3, 0xa4, 0xa5, 0xa6, 0xa7,
    0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3, 0xc4, 0xc5,
    0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda, 0xe1, 0xe2,
    0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf1, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8,
    0xf9, 0xfa,
];
const AC_CHROMA_BITS: [u8; 16] = [0, 2, 1, 2, 4, 4, 3, 4, 7, 5, 4, 4, 0, 1, 2, 0x77];
const AC_CHROMA_VALUES: [u8; 162] = [
    0x00, 0x01, 0x02, 0x03, 0x11, 0x04, 0x05, 0x21, 0x31, 0x06, 0x12, 0x41, 0x51, 0x07, 0x61, 0x71,
    0x13, 0x22, 0x32, 0x81, 0x08, 0x14, 0x42, 0x91, 0xa1, 0xb1, 0xc1, 0x09, 0x23, 0x33, 0x52, 0xf0,
    0x15, 0x62, 0x72, 0xd1, 0x0a, 0x16, 0x24, 0x34, 0xe1, 0x25, 0xf1, 0x17, 0x18, 0x19, 0x1a, 0x26,
    0x27, 0x28, 0x29, 0x2a, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48,
    0x49, 0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68,
    0x69, 0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x82, 0x83, 0x84, 0x85, 0x86, 0x87,
    0x88, 0x89, 0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a, 0xa2, 0xa3, 0xa4, 0xa5,
    0xa6, 0xa7, 0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3,
    0xc4, 0xc5, 0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda,
    0xe2, 0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8,
    0xf9, 0xfa,
];

/// The complete DHT marker segment holding the four standard tables.
pub fn standard_dht() -> Vec<u8> {
    let tables: [(u8, &[u8; 16], &[u8]); 4] = [
        (0x00, &DC_LUMA_BITS, &DC_VALUES),
        (0x10, &AC_LUMA_BITS, &AC_LUMA_VALUES),
        (0x01, &DC_CHROMA_BITS, &DC_VALUES),
        (0x11, &AC_CHROMA_BITS, &AC_CHROMA_VALUES),
    ];
    let body: usize = tables.iter().map(|(_, _, v)| 17 + v.len()).sum();
    let len = (body + 2) as u16;
    let mut out = vec![0xFF, 0xC4];
    out.extend_from_slice(&len.to_be_bytes());
    for (id, bits, vals) in tables {
        out.push(id);
        out.extend_from_slice(bits);
        out.extend_from_slice(vals);
    }
    out
}

/// What the marker walk found in a JPEG.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JpegLayout {
    /// Byte offset of the start-of-scan marker.
    pub sos: usize,
    /// Whether any DHT segment precedes the scan.
    pub has_dht: bool,
}

/// Walks the marker segments up to the first scan, with every length bounds-checked.
pub fn layout(data: &[u8]) -> Result<JpegLayout, String> {
    if data.len() < 4 || data[0] != 0xFF || data[1] != 0xD8 {
        return Err("no JPEG start-of-image marker".into());
    }
    let mut pos = 2;
    let mut has_dht = false;
    loop {
        // Markers may be preceded by any number of 0xFF fill bytes.
        while data.get(pos) == Some(&0xFF) && data.get(pos + 1) == Some(&0xFF) {
            pos += 1;
        }
        let (Some(&ff), Some(&m)) = (data.get(pos), data.get(pos + 1)) else {
            return Err(format!("JPEG ends at byte {pos} before any scan"));
        };
        if ff != 0xFF {
            return Err(format!(
                "expected a JPEG marker at byte {pos}, found 0x{ff:02x}"
            ));
        }
        match m {
            0xDA => return Ok(JpegLayout { sos: pos, has_dht }),
            0xD9 => return Err(format!("JPEG ends (EOI) at byte {pos} before any scan")),
            0x01 | 0xD0..=0xD7 => pos += 2,
            _ => {
                let (Some(&hi), Some(&lo)) = (data.get(pos + 2), data.get(pos + 3)) else {
                    return Err(format!("JPEG marker at byte {pos} is cut off"));
                };
                let len = usize::from(u16::from_be_bytes([hi, lo]));
                if len < 2 || pos + 2 + len > data.len() {
                    return Err(format!(
                        "JPEG segment 0x{m:02x} at byte {pos} has bad length {len}"
                    ));
                }
                if m == 0xC4 {
                    has_dht = true;
                }
                pos += 2 + len;
            }
        }
    }
}

/// The frame with the standard Huffman tables inserted when it has none (borrowed otherwise).
pub fn with_huffman_tables(data: &[u8]) -> Result<std::borrow::Cow<'_, [u8]>, String> {
    let l = layout(data)?;
    if l.has_dht {
        return Ok(std::borrow::Cow::Borrowed(data));
    }
    let dht = standard_dht();
    let mut out = Vec::with_capacity(data.len() + dht.len());
    out.extend_from_slice(&data[..l.sos]);
    out.extend_from_slice(&dht);
    out.extend_from_slice(&data[l.sos..]);
    Ok(std::borrow::Cow::Owned(out))
}

/// Removes every DHT segment before the scan (how webcams store frames); for making test data.
pub fn strip_huffman_tables(data: &[u8]) -> Result<Vec<u8>, String> {
    let l = layout(data)?;
    let mut out = Vec::with_capacity(data.len());
    out.extend_from_slice(&data[..2]);
    let mut pos = 2;
    while pos < l.sos {
        if data[pos] == 0xFF && data.get(pos + 1) == Some(&0xFF) {
            out.push(0xFF);
            pos += 1;
            continue;
        }
        let m = data[pos + 1];
        let seg_len = if matches!(m, 0x01 | 0xD0..=0xD7) {
            2
        } else {
            2 + usize::from(u16::from_be_bytes([data[pos + 2], data[pos + 3]]))
        };
        if m != 0xC4 {
            out.extend_from_slice(&data[pos..pos + seg_len]);
        }
        pos += seg_len;
    }
    out.extend_from_slice(&data[l.sos..]);
    Ok(out)
}

/// Decodes one MJPEG frame to RGB8, inserting the standard tables when needed.
pub fn decode(data: &[u8], expect_w: u32, expect_h: u32) -> Result<RgbImage, String> {
    let fixed = with_huffman_tables(data)?;
    let rgb = decode_jpeg_within(&fixed, expect_w, expect_h)?;
    let (w, h) = (rgb.width(), rgb.height());
    if (w, h) != (expect_w, expect_h) {
        return Err(format!(
            "JPEG is {w}x{h}, the stream header says {expect_w}x{expect_h}"
        ));
    }
    Ok(rgb)
}

/// Decodes a complete JPEG to RGB8: the component planes come out of the decoder at their own
/// (subsampled) resolution and go through [`Planes`], which interpolates chroma as for every
/// source and uses JPEG's full-range BT.601 matrix. Other layouts
/// (CMYK, RGB-coded, sampling other than 4:4:4, 4:2:2, 4:2:0 or grey) go through the image
/// crate instead.
pub fn decode_jpeg(data: &[u8]) -> Result<RgbImage, String> {
    decode_jpeg_within(data, MAX_DIMENSION, MAX_DIMENSION)
}

/// Largest decoded JPEG (RGB8 bytes) accepted, as the image crate's default limit: a damaged
/// header must not make one frame allocate gigabytes.
const MAX_JPEG_RGB_BYTES: u64 = 512 << 20;

/// [`decode_jpeg`] refusing, before anything is allocated, a picture larger than
/// `max_w` x `max_h` (an MJPEG stream's frames are the size its header says).
pub fn decode_jpeg_within(data: &[u8], max_w: u32, max_h: u32) -> Result<RgbImage, String> {
    let options = DecoderOptions::default()
        .set_strict_mode(false)
        .set_max_width(max_w.min(MAX_DIMENSION) as usize)
        .set_max_height(max_h.min(MAX_DIMENSION) as usize);
    let mut dec = JpegDecoder::new_with_options(ZCursor::new(data), options);
    dec.decode_headers()
        .map_err(|e| format!("JPEG decode failed: {e}"))?;
    let (Some(info), Some(space)) = (dec.info(), dec.input_colorspace()) else {
        return Err("JPEG decode failed: no frame header".into());
    };
    let (w, h) = (u32::from(info.width), u32::from(info.height));
    if u64::from(w) * u64::from(h) * 3 > MAX_JPEG_RGB_BYTES {
        return Err(format!(
            "JPEG is {w}x{h}: more than {} MiB of pixels, refused",
            MAX_JPEG_RGB_BYTES >> 20
        ));
    }
    let mut raw = dec.raw_output();
    let (Some(layout), Some(n)) = (raw.layout(), raw.num_components()) else {
        return Err("JPEG decode failed: no component layout".into());
    };
    let chroma = match (space, n) {
        (ColorSpace::Luma, 1) => Some(Chroma::Mono),
        (ColorSpace::YCbCr, 3) => chroma_of(&layout[..3]),
        _ => None,
    };
    let Some(chroma) = chroma else {
        return decode_with_image_crate(data);
    };
    // Black luma and neutral chroma, so rows a truncated frame never delivers stay black (a
    // zeroed chroma plane would read as saturated green, close to a marker's colour).
    let mut buffers: Vec<Vec<u8>> = layout[..n]
        .iter()
        .enumerate()
        .map(|(i, p)| vec![if i == 0 { 0 } else { 128 }; p.byte_size])
        .collect();
    let mut planes: Vec<&mut [u8]> = buffers.iter_mut().map(Vec::as_mut_slice).collect();
    match raw.decode_into_planes(&mut planes) {
        Ok(()) => {}
        // A frame cut short (a webcam dropping bytes): the rows that arrived are in the planes
        // and the rest stay black. ffmpeg shows the same rows; below the cut it decodes zero
        // bits instead, which is no better a picture.
        Err(DecodeErrors::ExhaustedData) => {}
        // The still decoder is more lenient about some damage; its error names the problem.
        Err(_) => return decode_with_image_crate(data),
    }
    let empty: &[u8] = &[];
    let p = Planes {
        y: &buffers[0],
        y_stride: layout[0].stride,
        u: buffers.get(1).map_or(empty, Vec::as_slice),
        v: buffers.get(2).map_or(empty, Vec::as_slice),
        c_stride: if n == 3 { layout[1].stride } else { 0 },
        width: w,
        height: h,
        chroma,
        full_range: true,
        matrix: Matrix::Bt601,
        // JFIF sites chroma midway between the pixels it covers.
        siting: Siting::CENTRE,
    };
    p.to_rgb()
}

/// The subsampling of a three-component YCbCr frame, if it is one the planar path handles:
/// luma at the highest sampling and both chroma planes sampled alike at 4:4:4, 4:2:2 or 4:2:0.
/// The ratio of the factors is what counts: ffmpeg writes 4:2:2 as luma 2x2, chroma 1x2.
fn chroma_of(layout: &[PlaneInfo]) -> Option<Chroma> {
    let (y, cb, cr) = (&layout[0], &layout[1], &layout[2]);
    let f = |p: &PlaneInfo| (p.horizontal_sampling_factor, p.vertical_sampling_factor);
    let ((yh, yv), (ch, cv)) = (f(y), f(cb));
    if f(cb) != f(cr) || cb.stride != cr.stride || ch == 0 || cv == 0 {
        return None;
    }
    if yh % ch != 0 || yv % cv != 0 {
        return None;
    }
    match (yh / ch, yv / cv) {
        (1, 1) => Some(Chroma::C444),
        (2, 1) => Some(Chroma::C422),
        (2, 2) => Some(Chroma::C420),
        _ => None,
    }
}

/// The image crate's decode (smooth chroma upsampling), for layouts the planar path skips.
fn decode_with_image_crate(data: &[u8]) -> Result<RgbImage, String> {
    let img = image::load_from_memory_with_format(data, image::ImageFormat::Jpeg)
        .map_err(|e| format!("JPEG decode failed: {e}"))?;
    let rgb = img.to_rgb8();
    let (w, h) = rgb.dimensions();
    RgbImage::from_vec(w, h, rgb.into_raw()).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_segment_has_the_well_known_length() {
        // 0x01A2 is the DHT length every MJPEG-to-JPEG converter inserts (T.81 K.3 tables).
        let d = standard_dht();
        assert_eq!(&d[..4], &[0xFF, 0xC4, 0x01, 0xA2]);
        assert_eq!(d.len(), 2 + 0x1A2);
        let sum = |b: &[u8; 16]| b.iter().map(|&x| usize::from(x)).sum::<usize>();
        assert_eq!(sum(&AC_LUMA_BITS), AC_LUMA_VALUES.len());
        assert_eq!(sum(&AC_CHROMA_BITS), AC_CHROMA_VALUES.len());
        assert_eq!(sum(&DC_LUMA_BITS), 12);
        assert_eq!(sum(&DC_CHROMA_BITS), 12);
    }

    #[test]
    fn bad_jpegs_are_errors() {
        assert!(layout(b"").is_err());
        assert!(layout(&[0xFF, 0xD8, 0xFF, 0xE0, 0x00]).is_err());
        let e = layout(&[0xFF, 0xD8, 0xFF, 0xE0, 0xFF, 0xFF, 0]).unwrap_err();
        assert!(e.contains("bad length"), "{e}");
    }

    /// A 64x48 JPEG (4:2:0, from the image crate's encoder).
    fn small_jpeg() -> Vec<u8> {
        let img =
            image::RgbImage::from_fn(64, 48, |x, y| image::Rgb([x as u8 * 4, y as u8 * 5, 90]));
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Jpeg).unwrap();
        out.into_inner()
    }

    #[test]
    fn a_frame_larger_than_its_stream_is_refused_before_decoding() {
        let j = small_jpeg();
        assert_eq!(decode_jpeg_within(&j, 64, 48).unwrap().width(), 64);
        assert!(decode_jpeg_within(&j, 32, 48).is_err());
        assert!(decode_jpeg_within(&j, 64, 24).is_err());
    }

    #[test]
    fn rows_a_truncated_frame_never_delivers_are_black_not_green() {
        let j = small_jpeg();
        let full = decode_jpeg(&j).unwrap();
        // Keep the headers and a little entropy-coded data, no EOI.
        let cut = decode_jpeg(&j[..j.len() * 2 / 3]).unwrap();
        assert_eq!(cut.height(), full.height());
        let last = cut.as_bytes().chunks(3).last().unwrap().to_vec();
        assert_eq!(last, vec![0, 0, 0], "bottom-right pixel of the cut frame");
    }
}
