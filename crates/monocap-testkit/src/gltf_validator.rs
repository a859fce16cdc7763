//! The Khronos glTF validator (npm package gltf-validator), driven through node by
//! `scripts/validate.cjs`, which prints the validator's JSON report.

use crate::{have_tool, missing};
use std::path::Path;
use std::process::Command;

/// Where `npm install -g` put packages, for NODE_PATH (require() does not look there itself).
fn npm_global_root() -> Option<String> {
    let out = Command::new("npm").args(["root", "-g"]).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The validator's report for one .glb file, or `None` (with a note; a failure under
/// `MONOCAP_REQUIRE_TOOLS=1`) when node or the package is absent.
pub fn validate(file: &Path) -> Option<serde_json::Value> {
    if !have_tool("node", "--version") {
        return None;
    }
    let mut cmd = Command::new("node");
    cmd.arg(crate::script("validate.cjs")).arg(file);
    if let Some(root) = npm_global_root() {
        let path = match std::env::var("NODE_PATH") {
            Ok(p) if !p.is_empty() => format!("{root}:{p}"),
            _ => root,
        };
        cmd.env("NODE_PATH", path);
    }
    let out = cmd.output().unwrap_or_else(|e| panic!("run node: {e}"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() && stderr.contains("Cannot find module 'gltf-validator'") {
        missing(
            "the npm package gltf-validator",
            "install it with `npm install -g gltf-validator` (NODE_PATH or `npm root -g` must \
             reach it)",
        );
        return None;
    }
    assert!(out.status.success(), "validate.cjs failed: {stderr}");
    Some(serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("report: {e}")))
}

/// Prints a report's summary line (validator version, issue counts, scene size).
pub fn print_summary(report: &serde_json::Value, what: &str) {
    let issues = &report["issues"];
    eprintln!(
        "{what}: validator {} — errors {}, warnings {}, infos {}, hints {}; {} vertices, {} \
         triangles, {} animation(s)",
        report["validatorVersion"],
        issues["numErrors"],
        issues["numWarnings"],
        issues["numInfos"],
        issues["numHints"],
        report["info"]["totalVertexCount"],
        report["info"]["totalTriangleCount"],
        report["info"]["animationCount"],
    );
}

/// Asserts a report with no errors and no warnings, after printing its summary.
pub fn assert_clean(report: &serde_json::Value, what: &str) {
    print_summary(report, what);
    let issues = &report["issues"];
    assert_eq!(issues["numErrors"], 0, "{what}: {:#}", issues["messages"]);
    assert_eq!(issues["numWarnings"], 0, "{what}: {:#}", issues["messages"]);
}
