//! Times the solid volume of one mesh and prints one JSON object of medians:
//! `scripts/bench --only volume` runs it beside libigl's exact self-union.
//!
//! `cargo run --release --example volume_timing -- MESH [RUNS]`
//!
//! Phases: the exact intersection test's pairs (what `check` computes anyway, with the
//! connectivity it shares with the statistics), then the solid volume from them; and
//! for `--export-solid`, building the solid mesh alone (`solid_mesh`, exact
//! construction; `null` where it is refused) and building and checking it
//! (`solid_mesh_checked`, with the moved mesh where needed).

use std::time::Instant;

use meshfix::deadline::Deadline;
use meshfix::intersect::SelfIntersector;
use meshfix::mesh::{weld, Connectivity};
use meshfix::volume::{solid_mesh, solid_volume, solid_volume_with_labels};

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: volume_timing MESH [RUNS]")?;
    let runs: usize = args.next().map_or(Ok(7), |r| r.parse())?.max(1);
    let mesh = weld(&meshfix::io::read(path.as_ref())?).mesh;
    let none = Deadline::none();
    let (mut connectivity_s, mut pairs_s, mut volume_s) = (vec![], vec![], vec![]);
    let (mut build_s, mut checked_s) = (vec![], vec![]);
    let mut result = None;
    for _ in 0..runs {
        let t = Instant::now();
        let c = Connectivity::new(&mesh);
        connectivity_s.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let si = SelfIntersector::with_connectivity(&mesh, &c);
        let pairs = si.all_pairs(&mesh, &none)?;
        pairs_s.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let v = solid_volume(&mesh, &c, si.bvh(), &pairs, &none)?;
        volume_s.push(t.elapsed().as_secs_f64());
        let (_, labels) =
            solid_volume_with_labels(&mesh, &c, si.bvh(), &pairs, true, &none)?;
        if let (Some(labels), Some(want)) = (labels, v.value()) {
            let t = Instant::now();
            let built = solid_mesh::solid_mesh(&mesh, &c, &pairs, &labels, &none)?;
            if built.is_ok() {
                build_s.push(t.elapsed().as_secs_f64());
            }
            let t = Instant::now();
            if solid_mesh::checked(&mesh, &c, &pairs, &labels, want, &none)?.is_ok() {
                checked_s.push(t.elapsed().as_secs_f64());
            }
        }
        result = Some((v, pairs.len()));
    }
    let some_median = |xs: Vec<f64>| (!xs.is_empty()).then(|| median(xs));
    let (v, pairs) = result.expect("runs >= 1");
    println!(
        "{}",
        serde_json::json!({
            "mesh": path, "faces": mesh.faces.len(), "runs": runs, "pairs": pairs,
            "threads": rayon::current_num_threads(),
            "solid_volume": v.value(), "note": v.note(),
            "median_s": {
                "connectivity": median(connectivity_s),
                "pairs": median(pairs_s),
                "solid_volume": median(volume_s),
                "solid_mesh": some_median(build_s),
                "solid_mesh_checked": some_median(checked_s),
            }
        })
    );
    Ok(())
}
