//! The measurement sweep behind the flow's defaults (issue #8): runs [`cmcf`] with
//! `until_embedded` on every self-intersecting mesh of `../shared/meshes` (per its
//! SOURCES.md) for each stiffness variant × time step, and prints a markdown table.
//!
//! ```text
//! cargo run --release --example flow_sweep -- [--variants cotan,mollified,...]
//!     [--steps 1e-4,1e-3,1e-2] [--max-iters 300] [--timeout 60] [--meshes DIR]
//!     [--only NAME,...] [--solver pcg_f32|pcg|refactor]
//! ```

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use meshfix::deadline::Deadline;
use meshfix::flow::{cmcf, FlowParams, Laplacian, NoObserver, SolverKind};

fn main() {
    let mut variants = "cotan,mollified,clipped,mollified-clipped,auto".to_string();
    let mut steps = "1e-4,1e-3,1e-2".to_string();
    let mut max_iters = 300u32;
    let mut timeout = 60.0f64;
    let mut dir = PathBuf::from("../shared/meshes");
    let mut only: Option<String> = None;
    let mut solver = SolverKind::PcgF32;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut v = || args.next().expect("a value");
        match a.as_str() {
            "--variants" => variants = v(),
            "--steps" => steps = v(),
            "--max-iters" => max_iters = v().parse().expect("a number"),
            "--timeout" => timeout = v().parse().expect("seconds"),
            "--meshes" => dir = PathBuf::from(v()),
            "--only" => only = Some(v()),
            "--solver" => {
                solver = match v().as_str() {
                    "refactor" => SolverKind::Refactor,
                    "pcg" => SolverKind::Pcg,
                    _ => SolverKind::PcgF32,
                }
            }
            _ => panic!("unknown argument {a}"),
        }
    }
    let variants: Vec<Laplacian> = variants
        .split(',')
        .map(|n| Laplacian::from_name(n).unwrap_or_else(|| panic!("unknown variant {n}")))
        .collect();
    let steps: Vec<f64> = steps.split(',').map(|s| s.parse().expect("a step")).collect();
    let meshes = self_intersecting(&dir, only.as_deref());
    println!(
        "| mesh | closed | variant | δ | iterations | stop reason | embedded | seconds | s/step | attempts |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (name, closed) in meshes {
        let raw = meshfix::io::read(&dir.join(&name)).expect("readable mesh");
        let mesh = meshfix::mesh::weld(&raw).mesh;
        for &laplacian in &variants {
            for &h in &steps {
                let params = FlowParams {
                    time_step: h,
                    max_iters,
                    until_embedded: true,
                    laplacian,
                    solver,
                    ..FlowParams::default()
                };
                let deadline = Deadline::after(Some(Duration::from_secs_f64(timeout)));
                let t = Instant::now();
                let out =
                    cmcf(&mesh, &params, &deadline, &mut NoObserver).expect("flow runs");
                let secs = t.elapsed().as_secs_f64();
                let steps_taken: u32 = out.attempts.iter().map(|a| a.iterations).sum();
                let tm = &out.timings;
                let per_step = if steps_taken > 0 {
                    format!(
                        "{:.4}",
                        (tm.mass + tm.solve + tm.normalize) / steps_taken as f64
                    )
                } else {
                    "-".into()
                };
                let attempts: Vec<String> = out
                    .attempts
                    .iter()
                    .map(|a| {
                        format!(
                            "{} {} {}",
                            a.laplacian.as_str(),
                            a.iterations,
                            a.stop_reason.as_str()
                        )
                    })
                    .collect();
                println!(
                    "| {name} | {closed} | {} | {h:e} | {} | {} | {} | {secs:.2} | {per_step} | {} |",
                    laplacian.as_str(),
                    out.iterations,
                    out.stop_reason.as_str(),
                    out.embedded.map_or("-".into(), |e| e.to_string()),
                    attempts.join("; ")
                );
            }
        }
    }
}

/// The meshes SOURCES.md lists with self-intersecting pairs, and whether each is
/// closed.
fn self_intersecting(dir: &Path, only: Option<&str>) -> Vec<(String, bool)> {
    let sources = std::fs::read_to_string(dir.join("SOURCES.md")).expect("SOURCES.md");
    let mut out = Vec::new();
    for line in sources.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 18 || !cells[1].contains('.') || cells[1] == "file" {
            continue;
        }
        let pairs = cells[cells.len() - 2];
        let closed = cells[cells.len() - 6] == "True";
        if pairs.starts_with('0') || !dir.join(cells[1]).exists() {
            continue;
        }
        if only.is_some_and(|o| !o.split(',').any(|n| n == cells[1])) {
            continue;
        }
        out.push((cells[1].to_string(), closed));
    }
    out
}
