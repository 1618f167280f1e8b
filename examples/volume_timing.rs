//! Times the solid volume of one mesh and prints one JSON object of medians:
//! `scripts/bench --only volume` runs it beside libigl's exact self-union.
//!
//! `cargo run --release --example volume_timing -- MESH [RUNS]`
//!
//! Phases: the exact intersection test's pairs (what `check` computes anyway, with the
//! connectivity it shares with the statistics), then the solid volume from them.

use std::time::Instant;

use meshfix::deadline::Deadline;
use meshfix::intersect::SelfIntersector;
use meshfix::mesh::{weld, Connectivity};
use meshfix::volume::solid_volume;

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
        result = Some((v, pairs.len()));
    }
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
            }
        })
    );
    Ok(())
}
