//! monocap's DirectX .x support: a reader for every encoding (text, binary, MSZIP-compressed
//! text and binary), a faithful generic tree with typed views, a text writer, a take writer and
//! the logic that applies a take onto an existing character.
//!
//! Central types: [`XFile`] (the tree), [`TakeOptions`]/[`write_take`] (a motion as a
//! self-contained .x), [`JointMap`]/[`apply`] (a motion onto a character).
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
pub use take::{TakeOptions, take_tree, write_take};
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
