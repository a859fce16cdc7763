//! Helpers shared by the tracker's integration tests.

use monocap_core::RgbImage;

/// The render passed through 8-bit BT.601 4:2:0 and back by monocap-video's own converters, as
/// a Y4M 4:2:0 file, an H.264 stream or a DV camera gives it: chroma at half resolution blurs
/// the colour of small markers into their neighbours'.
pub fn through_420(im: &mut RgbImage) {
    use monocap_video::yuv::{Chroma, Matrix, Planes, rgb_to_planes};
    let buf = rgb_to_planes(im, Chroma::C420).expect("to 4:2:0");
    *im = Planes::packed(
        &buf,
        (im.width(), im.height()),
        Chroma::C420,
        false,
        Matrix::Bt601,
    )
    .to_rgb()
    .expect("from 4:2:0");
}
