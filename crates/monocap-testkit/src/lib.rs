//! Test-only helpers shared by monocap's integration tests (a dev-dependency, never published):
//! the read-only real data beside the repository, probes for real tools, and runners for the
//! importers and validators the tests cross-check against (assimp, the Khronos glTF validator,
//! Blender).
//!
//! Missing tools and data: by default a test skips with a printed note, so a developer without
//! Blender can still run the suite. With `MONOCAP_REQUIRE_TOOLS=1` (CI's `.ci/run` sets it after
//! installing everything) the same probe fails the test, naming what is missing and how to
//! install it: a green CI must never hide a missing install step.

pub mod assimp;
pub mod blender;
pub mod gltf_validator;

use std::path::PathBuf;
use std::process::Command;

/// The environment variable that turns a missing tool or missing shared data into a failure.
pub const REQUIRE_TOOLS_VAR: &str = "MONOCAP_REQUIRE_TOOLS";

/// Metres per unit of the CMU BVH conversion: the CMU ASF files measure lengths in
/// inches / 0.45, and the cgspeed BVH files keep that unit (hips ≈ 17.9 units ≈ 1.0 m high).
pub const CMU_METRES_PER_UNIT: f64 = 0.0254 / 0.45;

/// True when `MONOCAP_REQUIRE_TOOLS=1`: missing tools and data must fail, not skip.
pub fn tools_required() -> bool {
    std::env::var(REQUIRE_TOOLS_VAR).is_ok_and(|v| v.trim() == "1")
}

/// Reports that `what` is missing: fails the test (naming `how` to install it) when tools are
/// required, otherwise prints a note so the caller can skip.
pub fn missing(what: &str, how: &str) {
    missing_as(tools_required(), what, how);
}

/// [`missing`] with the requirement given (testable without touching the environment).
fn missing_as(required: bool, what: &str, how: &str) {
    if required {
        panic!("{REQUIRE_TOOLS_VAR}=1 but {what} is missing; {how}");
    }
    eprintln!("note: {what} is missing ({how}); skipping this test");
}

/// How to install the tools the tests use, for the messages of [`have_tool`].
fn install_hint(program: &str) -> String {
    match program {
        "ffmpeg" | "ffprobe" => "install it with `apt-get install ffmpeg`".into(),
        "assimp" => "install it with `apt-get install assimp-utils`".into(),
        "blender" => {
            "install it with `apt-get install blender python3-numpy` (the glTF importer needs \
             NumPy)"
                .into()
        }
        "node" | "npm" => "install it with `apt-get install nodejs npm`".into(),
        other => format!("install {other} and put it on PATH"),
    }
}

/// The shared real-data folder `../shared/data/<sub>` beside the repository (read-only: CMU
/// BVH files in `bvh`, assimp's DirectX test files in `x`), or `None` when it is absent (a
/// failure under `MONOCAP_REQUIRE_TOOLS=1`).
pub fn shared_data(sub: &str) -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(sub);
    if dir.is_dir() {
        Some(dir)
    } else {
        missing(
            &format!("the shared data folder {}", dir.display()),
            "it is the read-only ../shared/data folder beside the repository (real CMU BVH \
             files and assimp's .x test files); put it there",
        );
        None
    }
}

/// True when `program version_arg` runs and succeeds; otherwise a note and false (a failure
/// under `MONOCAP_REQUIRE_TOOLS=1`, naming the package to install).
pub fn have_tool(program: &str, version_arg: &str) -> bool {
    let ok = Command::new(program)
        .arg(version_arg)
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        missing(
            &format!("the tool `{program}` (probed with `{program} {version_arg}`)"),
            &install_hint(program),
        );
    }
    ok
}

/// Runs a command and returns its stdout, failing the test with stdout and stderr when it
/// cannot start or does not succeed.
pub fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("run {cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed ({}):\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A fresh temporary folder for a test's files (removed when dropped).
pub fn temp_dir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap_or_else(|e| panic!("temporary folder: {e}"))
}

/// The path of a script kept in this crate's `scripts/` folder.
fn script(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scripts")
        .join(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[should_panic(expected = "MONOCAP_REQUIRE_TOOLS=1 but the tool `x` is missing; install x")]
    fn a_required_missing_tool_fails_with_its_install_hint() {
        missing_as(true, "the tool `x`", "install x");
    }

    #[test]
    fn an_optional_missing_tool_only_notes() {
        missing_as(false, "the tool `x`", "install x");
    }

    #[test]
    fn run_returns_stdout_and_fails_on_a_failing_command() {
        assert_eq!(run(Command::new("sh").args(["-c", "echo hi"])), "hi\n");
        let failed = std::panic::catch_unwind(|| run(Command::new("sh").args(["-c", "exit 3"])));
        assert!(failed.is_err());
    }
}
