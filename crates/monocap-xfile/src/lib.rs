//! monocap's DirectX .x support: a reader for every encoding (text, binary, MSZIP-compressed
//! text and binary), a faithful generic tree with typed views, a text writer, a take writer and
//! the logic that applies a take onto an existing character.
//!
//! The public API in a few lines:
//! - [`XFile::read`] / [`XFile::parse`] → the generic tree ([`XFile`] of [`Item`]s:
//!   [`Template`]s and [`DataObject`]s with [`Value`]s and [`Child`]ren); unknown objects kept.
//! - Typed views: [`XFile::frames`] ([`FrameInfo`]), [`XFile::meshes`] ([`MeshInfo`] with
//!   [`SkinWeightsInfo`], indices checked), [`XFile::animation_sets`] ([`AnimationSetInfo`] →
//!   [`AnimationInfo`] → [`AnimationKeyInfo`] of a [`KeyKind`]), [`XFile::ticks_per_second`].
//! - [`XFile::to_text`] / [`XFile::write`] (temp file + rename): `xof 0303txt 0032`.
//! - [`write_take`] / [`take_tree`] with [`TakeOptions`] (`key_frames` from key reduction):
//!   a [`monocap_core::Motion`] as a skinned, animated .x.
//! - [`apply()`] / [`apply_with`] ([`ApplyOptions`]) with a [`JointMap`] (by name, TOML
//!   `[joints] take_joint = "Frame"`, or [`JointMap::builtin_for`] for CMU → BCN_Epileptic):
//!   a new AnimationSet on a copy of a character.
//! - Errors: one [`XError`]; each names the file and a [`Location`] (line or byte offset).
//!
//! ```
//! use monocap_xfile::XFile;
//! let text = b"xof 0303txt 0032\nFrame Root { FrameTransformMatrix { 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,2,0,1;; } }\n";
//! let x = XFile::parse(text, "inline.x").unwrap();
//! let frames = x.frames();
//! assert_eq!(frames[0].name, "Root");
//! assert_eq!(frames[0].local().w_axis.y, 2.0); // translation is in the last row of the file
//! let again = XFile::parse(x.to_text().as_bytes(), "again.x").unwrap();
//! assert_eq!(again.items, x.items);
//!
//! // A one-joint take, written and applied onto that file's frame by name.
//! use monocap_core::{glam::{DQuat, DVec3}, Channel, Joint, Motion, Pose, Skeleton};
//! let skeleton = Skeleton::new(vec![Joint {
//!     name: "Root".into(), parent: None, offset: DVec3::ZERO,
//!     channels: vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation], end_site: None,
//! }]).unwrap();
//! let mut turned = Pose::rest(1);
//! turned.rotations[0] = DQuat::from_rotation_y(0.5);
//! let motion = Motion { skeleton, frame_time: 1.0 / 30.0, frames: vec![Pose::rest(1), turned] };
//! let take = monocap_xfile::write_take(&motion, "turn", &Default::default()).unwrap();
//! assert!(take.contains("AnimTicksPerSecond"));
//! let applied = monocap_xfile::apply(&x, &motion, &monocap_xfile::JointMap::by_name(), "turn").unwrap();
//! assert_eq!(applied.animation_sets().unwrap()[0].animations.len(), 1);
//! ```
//!
//! Conventions (see FORMATS.md): .x is left-handed and y-up, monocap right-handed y-up, so
//! positions are mirrored in z; `FrameTransformMatrix` is row-vector layout (translation in the
//! last row), so `DMat4::from_cols_array` of the 16 values is the column-vector transform;
//! rotation keys are w, x, y, z of the conjugate of the column-vector rotation (what assimp
//! reads). See [`take`] for the derivation.

pub mod apply;
mod binary;
pub mod error;
mod io;
pub mod take;
mod text;
pub mod tree;
pub mod views;
mod writer;

pub use apply::{ApplyOptions, JointMap, apply, apply_with};
pub use error::{Location, XError};
pub use io::{MAX_FILE_BYTES, write_text_atomically};
pub use take::{TakeOptions, identifier, take_tree, write_take};
pub use text::MAX_DEPTH;
pub use tree::{
    Child, DataObject, Dim, Encoding, Header, Item, Restriction, Template, TemplateMember, Value,
    XFile,
};
pub use views::{
    AnimationInfo, AnimationKeyInfo, AnimationSetInfo, FrameInfo, Key, KeyKind, MeshInfo,
    SkinWeightsInfo,
};
pub use writer::{standard_template, standard_templates};
