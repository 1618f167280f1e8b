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

/// The `meshfix` binary.
pub fn meshfix_command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_meshfix"));
    c.current_dir(root());
    c
}

/// Runs `meshfix ARGS` in the repository root.
pub fn meshfix(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_meshfix"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the meshfix binary runs")
}

/// Runs `meshfix ARGS` in `dir` (where a `meshfix.toml` may be found).
pub fn meshfix_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_meshfix"))
        .args(args)
        .current_dir(dir)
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
    pub object: Option<String>,
    pub status: String,
    pub error: Option<ErrorReport>,
    pub findings: Vec<Finding>,
    pub input: Option<MeshStats>,
    pub elapsed_s: Option<f64>,
    pub timings_s: Option<serde_json::Value>,
    #[serde(default)]
    pub exports: Vec<String>,
    pub export_error: Option<ErrorReport>,
    pub flow: Option<FlowStats>,
    pub output: Option<OutputStats>,
}

#[derive(Debug, Deserialize)]
pub struct Finding {
    pub code: String,
    pub severity: String,
    pub count: u64,
    pub message: String,
}

#[derive(Debug, Deserialize)]
pub struct OutputStats {
    pub path: String,
    pub format: String,
    #[serde(flatten)]
    pub stats: MeshStats,
}

#[derive(Debug, Deserialize)]
pub struct FlowStats {
    pub method: String,
    pub laplacian: String,
    pub mass: String,
    pub time_step: Option<f64>,
    pub iterations: u32,
    pub flow_time: Option<f64>,
    pub repairs: Repairs,
    pub stop_reason: String,
    pub embedded: Option<bool>,
    #[serde(default)]
    pub embedded_in_double: Option<bool>,
    pub attempts: Vec<Attempt>,
    pub final_delta: Option<f64>,
    pub history: Vec<HistoryEntry>,
    pub timings_s: Option<serde_json::Value>,
}

#[derive(Debug, Deserialize, PartialEq)]
pub struct Repairs {
    pub repeated_index_faces: usize,
    pub duplicate_faces: usize,
    pub cancelled_pairs: usize,
    pub unreferenced_vertices: usize,
}

#[derive(Debug, Deserialize)]
pub struct Attempt {
    pub laplacian: String,
    pub iterations: u32,
    pub stop_reason: String,
}

#[derive(Debug, Deserialize)]
pub struct HistoryEntry {
    pub iteration: u32,
    pub flow_time: Option<f64>,
    pub intersecting: Option<bool>,
    pub area: Option<f64>,
    pub signed_volume: Option<f64>,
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
    #[serde(default)]
    pub solid_volume_note: Option<String>,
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

/// `message` without the leading `"<path>: "` that every file error starts with
/// (panics when it does not start so), so that a test of the reason cannot pass on
/// the file's name alone.
pub fn reason<'a>(path: &str, message: &'a str) -> &'a str {
    message
        .strip_prefix(path)
        .and_then(|m| m.strip_prefix(": "))
        .unwrap_or_else(|| panic!("message does not start with '{path}: ': {message}"))
}

/// A triangle soup: positions and faces.
pub type Soup = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// A closed UV sphere: `nu` segments around, `nv` rings from pole to pole,
/// counter-clockwise seen from outside; `(positions, faces)`, 2·nu·(nv−1) faces.
pub fn uv_sphere(center: [f64; 3], r: f64, nu: u32, nv: u32) -> Soup {
    use std::f64::consts::PI;
    let mut p = vec![[center[0], center[1], center[2] + r]];
    for i in 1..nv {
        let theta = PI * f64::from(i) / f64::from(nv);
        for j in 0..nu {
            let phi = 2.0 * PI * f64::from(j) / f64::from(nu);
            p.push([
                center[0] + r * theta.sin() * phi.cos(),
                center[1] + r * theta.sin() * phi.sin(),
                center[2] + r * theta.cos(),
            ]);
        }
    }
    p.push([center[0], center[1], center[2] - r]);
    let south = p.len() as u32 - 1;
    let ring = |i: u32, j: u32| 1 + (i - 1) * nu + j % nu;
    let mut f = Vec::new();
    for j in 0..nu {
        f.push([0, ring(1, j), ring(1, j + 1)]);
        f.push([south, ring(nv - 1, j + 1), ring(nv - 1, j)]);
    }
    for i in 1..nv - 1 {
        for j in 0..nu {
            let (a, b, c, d) =
                (ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1));
            f.push([a, c, d]);
            f.push([a, d, b]);
        }
    }
    (p, f)
}

/// Writes meshes (concatenated) as one OBJ at `path`.
pub fn write_obj(path: &Path, parts: &[Soup]) {
    use std::fmt::Write as _;
    let mut s = String::new();
    let mut base = 1;
    for (p, f) in parts {
        for v in p {
            writeln!(s, "v {} {} {}", v[0], v[1], v[2]).unwrap();
        }
        for t in f {
            writeln!(s, "f {} {} {}", t[0] + base, t[1] + base, t[2] + base).unwrap();
        }
        base += p.len() as u32;
    }
    std::fs::write(path, s).expect("write the OBJ");
}
