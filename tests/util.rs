//! Helpers: run the binary, temp dirs, typed report structs.
//!
//! The report is parsed into structs declared here (not the library's types), with
//! unknown-field tolerance but required keys, so a renamed or missing key fails a test.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde::Deserialize;

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `fixtures/<rel>`.
pub fn fixture(rel: &str) -> PathBuf {
    root().join("fixtures").join(rel)
}

/// `../shared/meshes`, when it exists. When it does not, prints a loud note naming
/// the folder and `test`, and panics if the environment variable `CI` is `true` (CI
/// has the folder: a test that passes by skipping must fail there).
pub fn shared_meshes(test: &str) -> Option<PathBuf> {
    let p = root().join("../shared/meshes");
    if p.is_dir() {
        return Some(p);
    }
    let note = format!("{test}: SKIPPED, the folder {} is missing", p.display());
    assert!(std::env::var("CI").as_deref() != Ok("true"), "{note} (CI=true)");
    eprintln!("note: {note}");
    None
}

/// Runs `meshfix ARGS` in the repository root.
pub fn meshfix(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_meshfix"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the meshfix binary runs")
}

/// The exit code, stdout and stderr of a run.
pub fn code(out: &Output) -> i32 {
    out.status.code().expect("exited normally, not by a signal")
}

/// Parses a JSON report from stdout.
pub fn report(out: &Output) -> Report {
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not a report ({e}):\n{}\nstderr:\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

/// Fails with both values shown (ripgrep's `eqnice!`).
#[macro_export]
macro_rules! expected_got {
    ($expected:expr, $got:expr, $($ctx:tt)+) => {{
        let (e, g) = (&$expected, &$got);
        if e != g {
            panic!("\n{}\nexpected: {:?}\n     got: {:?}\n", format!($($ctx)+), e, g);
        }
    }};
}

#[derive(Debug, Deserialize)]
pub struct Report {
    pub schema_version: u32,
    pub tool: Tool,
    pub command: String,
    pub settings: serde_json::Value,
    pub files: Vec<FileReport>,
    pub summary: Summary,
}

#[derive(Debug, Deserialize)]
pub struct Tool {
    pub name: String,
    pub version: String,
}

#[derive(Debug, Deserialize)]
pub struct Summary {
    pub files: usize,
    pub ok: usize,
    pub failed: usize,
    pub intersecting: usize,
    pub embedded: usize,
    pub elapsed_s: Option<f64>,
}

#[derive(Debug, Deserialize)]
pub struct FileReport {
    pub path: String,
    pub status: String,
    pub error: Option<ErrorReport>,
    pub input: Option<MeshStats>,
    pub elapsed_s: Option<f64>,
    pub timings_s: Option<serde_json::Value>,
    #[serde(default)]
    pub exports: Vec<String>,
}

#[derive(Debug, Deserialize)]
pub struct ErrorReport {
    pub kind: String,
    pub message: String,
    pub line: Option<u64>,
    pub offset: Option<u64>,
}

#[derive(Debug, Deserialize, PartialEq)]
pub struct Bbox {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

#[derive(Debug, Deserialize, PartialEq, Clone, Copy)]
pub struct SelfIntersections {
    pub pairs: usize,
    pub faces: usize,
    pub between_components: usize,
}

#[derive(Debug, Deserialize)]
pub struct MeshStats {
    pub vertices: usize,
    pub faces: usize,
    pub duplicate_vertices: usize,
    pub unreferenced_vertices: usize,
    pub degenerate_faces: usize,
    pub duplicate_faces: usize,
    pub edges: usize,
    pub boundary_edges: usize,
    pub boundary_loops: usize,
    pub non_manifold_edges: usize,
    pub non_manifold_vertices: usize,
    pub inconsistent_edges: usize,
    pub components: usize,
    pub euler_characteristic: i64,
    pub genus: Option<i64>,
    pub closed: bool,
    pub manifold: bool,
    pub oriented: bool,
    pub area: Option<f64>,
    pub signed_volume: Option<f64>,
    pub solid_volume: Option<f64>,
    pub bbox: Bbox,
    pub self_intersections: Option<SelfIntersections>,
}

/// The file report whose path ends with `name`.
pub fn file<'a>(r: &'a Report, name: &str) -> &'a FileReport {
    r.files
        .iter()
        .find(|f| f.path.ends_with(name))
        .unwrap_or_else(|| panic!("no entry for {name} in the report"))
}

/// A fresh temporary directory (removed when dropped).
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temp dir")
}

/// Reads a file as JSON.
pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).expect("readable")).expect("valid JSON")
}
