//! monocap's shared model: pixel buffers, skeletons and motion, Euler/quaternion conversion and
//! marker sets. Pure Rust with no heavy dependencies, so every other crate builds on it quickly.
//!
//! The central types are [`Skeleton`] (a joint tree), [`Motion`] (poses at a frame rate) and
//! [`MarkerSet`] (markers, limbs, colours):
//!
//! ```
//! use monocap_core::{MarkerSet, rotation::{euler_to_quat, quat_to_euler, EulerOrder}};
//! let set = MarkerSet::full12();
//! assert_eq!(set.markers[0].name, "l_hand");
//! let q = euler_to_quat(EulerOrder::Zxy, [0.1, 0.2, 0.3]);
//! let back = quat_to_euler(EulerOrder::Zxy, q);
//! assert!((back[1] - 0.2).abs() < 1e-12);
//! ```

pub mod angles;
pub mod error;
pub mod fsutil;
pub mod image;
pub mod markers;
pub mod rotation;
pub mod skeleton;

pub use error::CoreError;
pub use image::{Image, LumaImage, RgbImage};
pub use markers::{Colour, Limb, Marker, MarkerSet, PALETTE, RigMap};
pub use skeleton::{Channel, Joint, Motion, Pose, Skeleton, WorldTransform};

/// Re-exported so every crate uses the same vector and quaternion types.
pub use glam;
