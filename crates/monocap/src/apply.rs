//! `monocap apply`: put a take's motion onto an existing DirectX character as a new
//! AnimationSet, leaving its meshes, skin and other animation sets exactly as they were.

use crate::Failure;
use clap::Args;
use monocap_xfile::{ApplyOptions, JointMap, XFile};
use std::path::{Path, PathBuf};

/// Options of `monocap apply`.
#[derive(Args, Debug)]
pub struct ApplyArgs {
    /// The take: a take folder (its take.bvh is used) or a BVH file.
    pub take: PathBuf,
    /// The character (.x, text, binary or compressed); never modified.
    #[arg(long)]
    pub character: PathBuf,
    /// Where to write the character with the new animation set (text .x).
    #[arg(long)]
    pub out: PathBuf,
    /// Joint map: a TOML file (`[joints] take_joint = "CharacterFrame"`) or a built-in map name
    /// (cmu-bcn, cmu-max-bcn). Default: a built-in map that fits, else matching names.
    #[arg(long)]
    pub map: Option<String>,
    /// Name of the new AnimationSet (default: the take's folder or file name).
    #[arg(long)]
    pub name: Option<String>,
    /// Keep the character's bind pose as the take's rest pose instead of first turning each
    /// bone to the take's rest direction (only right when both rigs rest in the same pose).
    #[arg(long)]
    pub keep_bind_pose: bool,
    /// Overwrite OUT if it exists.
    #[arg(long)]
    pub force: bool,
}

/// The BVH file a take argument names: a take folder's take.bvh, or the file itself.
fn take_bvh(path: &Path) -> PathBuf {
    if path.is_dir() {
        path.join("take.bvh")
    } else {
        path.to_path_buf()
    }
}

/// Refuses an `--out` that is one of the inputs (the same file, through symlinks and hard
/// links too) or an existing file that is not a regular one.
fn check_out(a: &ApplyArgs) -> Result<(), Failure> {
    let inputs = [
        ("the character file", a.character.clone()),
        ("the take's BVH file", take_bvh(&a.take)),
    ];
    for (what, p) in &inputs {
        if monocap_core::fsutil::same_file(&a.out, p) {
            return Err(Failure::input(format!(
                "--out {} is {what} itself; monocap never modifies its input, choose another name",
                a.out.display()
            )));
        }
    }
    monocap_core::fsutil::check_replaceable(&a.out).map_err(Failure::input)
}

/// The motion of a take folder or BVH file.
pub fn load_take(path: &Path) -> Result<monocap_core::Motion, Failure> {
    let bvh = take_bvh(path);
    if !bvh.exists() {
        return Err(Failure::input(format!(
            "{}: no take here (expected a take folder with take.bvh, or a .bvh file)",
            path.display()
        )));
    }
    monocap_bvh::read(&bvh).map_err(Failure::input)
}

/// Runs `monocap apply`.
pub fn run(a: ApplyArgs, quiet: bool) -> Result<(), Failure> {
    check_out(&a)?;
    if a.out.exists() && !a.force {
        return Err(Failure::input(format!(
            "{} exists; pass --force to overwrite it",
            a.out.display()
        )));
    }
    let motion = load_take(&a.take)?;
    let character = XFile::read(&a.character).map_err(Failure::input)?;
    let map = match &a.map {
        None => JointMap::default_for(&motion, &character),
        Some(m) if Path::new(m).is_file() || m.ends_with(".toml") => {
            JointMap::read(m).map_err(Failure::input)?
        }
        Some(m) => JointMap::builtin_named(m).ok_or_else(|| {
            let names: Vec<String> = JointMap::builtin().into_iter().map(|b| b.name).collect();
            Failure::input(format!(
                "--map {m:?}: no such file, and not a built-in map ({})",
                names.join(", ")
            ))
        })?,
    };
    let name = a.name.clone().unwrap_or_else(|| {
        let stem = if a.take.is_dir() {
            a.take.file_name()
        } else {
            a.take.file_stem()
        };
        stem.map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "take".into())
    });
    let options = ApplyOptions {
        align_rest_directions: !a.keep_bind_pose,
        key_frames: None,
    };
    let out = monocap_xfile::apply_with(&character, &motion, &map, &name, &options)
        .map_err(Failure::input)?;
    out.write(&a.out).map_err(Failure::io)?;
    if !quiet {
        // The set is named as the file has it: a .x name is an identifier, so "walk fast"
        // was written as walk_fast while this line said "walk fast".
        let set = monocap_xfile::identifier(&name);
        let given = if set == name {
            String::new()
        } else {
            format!(" (from {name:?}: a .x name has only letters, digits, _ and -)")
        };
        println!(
            "applied {} frames onto {} (map: {}) as animation set {set}{given} → {}",
            motion.frames.len(),
            a.character.display(),
            map.name,
            a.out.display()
        );
    }
    Ok(())
}
