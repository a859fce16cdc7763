//! monocap's BVH (Biovision Hierarchy) reader and writer, on top of monocap-core's
//! [`Motion`](monocap_core::Motion).
//!
//! [`parse`]/[`read`] turn BVH text into a `Motion`; [`write`]/[`write_to`] do the reverse.
//! Every joint keeps its own CHANNELS list: rotations are Euler degrees in that order, composed
//! as the intrinsic product in channel order (`Zrotation Xrotation Yrotation` is `Rz·Rx·Ry`,
//! see [`monocap_core::rotation`]); position channels go to `Pose::translations` and add to
//! the joint's offset. Errors carry file, line and column.
//!
//! ```
//! let text = "HIERARCHY\nROOT hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n \
//!             End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.5\n90 0 0\n";
//! let motion = monocap_bvh::parse(text, "tiny.bvh").unwrap();
//! assert_eq!(motion.frames.len(), 1);
//! // Rz(90°) turns the end site (0, 1, 0) to (-1, 0, 0).
//! let world = motion.skeleton.world_transforms(&motion.frames[0]);
//! let end = motion.skeleton.end_site_positions(&world)[0].1;
//! assert!((end.x + 1.0).abs() < 1e-12 && end.y.abs() < 1e-12);
//! let again = monocap_bvh::parse(&monocap_bvh::write(&motion), "again.bvh").unwrap();
//! assert_eq!(again.skeleton, motion.skeleton);
//!
//! let err = monocap_bvh::parse("HIERARCHY\nROOT hips\nOFFSET 0 0 0\n", "bad.bvh").unwrap_err();
//! assert_eq!(err.to_string(), "bad.bvh:3:1: expected '{' after ROOT name, found 'OFFSET'");
//! ```

#![warn(missing_docs)]

mod error;
mod reader;
mod writer;

pub use error::BvhError;
pub use reader::{FRAME_TIME_RANGE_S, MAX_ABS_VALUE, MAX_CHANNELS_PER_JOINT, parse};
pub use writer::{MOTION_DECIMALS, write};

use monocap_core::Motion;
use std::path::Path;

/// Reads and parses a BVH file; messages name the path.
pub fn read(path: &Path) -> Result<Motion, BvhError> {
    let bytes = std::fs::read(path).map_err(|error| BvhError::Io {
        path: path.to_path_buf(),
        action: "read",
        error,
    })?;
    let name = path.display().to_string();
    match std::str::from_utf8(&bytes) {
        Ok(text) => parse(text, &name),
        Err(e) => {
            // Point at the first byte that is not UTF-8, counting columns in the valid prefix.
            let valid = &bytes[..e.valid_up_to()];
            let text = std::str::from_utf8(valid).unwrap_or_default();
            let (line, column) = error::line_column(text, text.len());
            Err(BvhError::Syntax {
                source_name: name,
                line,
                column,
                message: "the file is not UTF-8 text".into(),
            })
        }
    }
}

/// Writes a motion as a BVH file. The text goes to a temporary file in the same folder that is
/// renamed into place once complete, so an interrupted write never leaves a file that looks
/// whole.
pub fn write_to(path: &Path, motion: &Motion) -> Result<(), BvhError> {
    monocap_core::fsutil::write_atomic(path, write(motion).as_bytes()).map_err(|error| {
        BvhError::Io {
            path: path.to_path_buf(),
            action: "write",
            error,
        }
    })
}
