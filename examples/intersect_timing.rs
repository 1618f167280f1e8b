//! Times the phases of the exact self-intersection test on one mesh and prints one JSON
//! object of medians: `scripts/bench` runs it beside the peers (libigl, CGAL).
//!
//! `cargo run --release --example intersect_timing -- MESH [RUNS]`

use std::time::Instant;

use meshfix::deadline::Deadline;
use meshfix::intersect::patch::OrientationMasks;
use meshfix::intersect::{Bvh, SelfIntersector, Skip};
use meshfix::mesh::weld;
use meshfix::mesh::Connectivity;

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn time<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = None;
    let ts = (0..runs)
        .map(|_| {
            let t = Instant::now();
            out = Some(f());
            t.elapsed().as_secs_f64()
        })
        .collect();
    (median(ts), out.expect("runs >= 1"))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: intersect_timing MESH [RUNS]")?;
    let runs: usize = args.next().map_or(Ok(7), |r| r.parse())?.max(1);
    let (load_s, raw) = time(1, || meshfix::io::read(path.as_ref()));
    let mesh = weld(&raw?).mesh;
    let none = Deadline::none();
    // The first call in a fresh process, as a single `meshfix check` makes it (cold
    // caches, first-touch page faults), before any repetition warms things up.
    let (first_s, _) = time(1, || SelfIntersector::new(&mesh).all_pairs(&mesh, &none));
    // With the patch certificates' orientation masks, folded in the same pass.
    let (build_s, (bvh, masks)) = time(runs, || Bvh::with_fold(&mesh, &OrientationMasks));
    let (broad_s, _) =
        time(runs, || bvh.self_pairs(|_, _| false, Skip::default(), false, &none));
    let count = |subtrees: &[bool]| {
        let counter = std::sync::atomic::AtomicU64::new(0);
        bvh.self_pairs(
            |_, _| {
                counter.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                false
            },
            Skip { subtrees, certified_vertex: None },
            false,
            &none,
        )
        .map(|_| counter.into_inner())
    };
    let candidates = count(&[])?;
    let (connectivity_s, connectivity) = time(runs, || Connectivity::new(&mesh));
    let (rings_s, rings) =
        time(runs, || meshfix::intersect::star::Rings::new(&mesh, &connectivity));
    let (patches_s, patches) =
        time(runs, || meshfix::intersect::patch::Patches::new(&bvh, &connectivity));
    let (patch_certify_s, skip) = time(runs, || patches.certify(&mesh, &bvh, &masks));
    let (broad_skip_s, _) = time(runs, || {
        bvh.self_pairs(
            |_, _| false,
            Skip { subtrees: &skip, certified_vertex: None },
            false,
            &none,
        )
    });
    let candidates_outside_patches = count(&skip)?;
    let (certify_s, certified) = time(runs, || rings.certify(&mesh.positions));
    let certified =
        certified.iter().filter(|&&c| c).count() as f64 / mesh.positions.len() as f64;
    let (refit_s, _) = time(runs, || {
        let (mut b, mut m) = (bvh.clone(), masks.clone());
        b.refit_with(&mesh, &OrientationMasks, &mut m);
        (b, m)
    });
    let (clone_s, _) = time(runs, || (bvh.clone(), masks.clone()));
    let (all_s, pairs) =
        time(runs, || SelfIntersector::new(&mesh).all_pairs(&mesh, &none));
    let pairs = pairs?;
    let (any_s, any) = time(runs, || SelfIntersector::new(&mesh).any(&mesh, &none));
    let si = SelfIntersector::new(&mesh);
    let (any_prebuilt_s, _) = time(runs, || si.any(&mesh, &none));
    // A flow step: refit to the (here unchanged) positions, then `any`.
    let mut stepper = SelfIntersector::new(&mesh);
    let (flow_step_s, _) = time(runs, || {
        stepper.refit(&mesh);
        stepper.any(&mesh, &none)
    });
    // `check`'s path: the connectivity (shared with the statistics) is given.
    let (count_shared_s, _) = time(runs, || {
        SelfIntersector::with_connectivity(&mesh, &connectivity).count(&mesh, &none)
    });
    let faces = meshfix::intersect::intersecting_faces(&pairs).len();
    println!(
        "{}",
        serde_json::json!({
            "mesh": path, "faces": mesh.faces.len(), "runs": runs,
            "threads": rayon::current_num_threads(),
            "load_s": load_s,
            "candidate_pairs": candidates,
            "candidate_pairs_outside_patches": candidates_outside_patches,
            "certified_patches": skip.iter().filter(|&&s| s).count(),
            "certified_vertices": certified,
            "pairs": pairs.len(), "intersecting_faces": faces, "any": any?,
            "median_s": {
                "bvh_build": build_s,
                "broad_phase_traversal": broad_s,
                "bvh_refit": (refit_s - clone_s).max(0.0),
                "connectivity": connectivity_s,
                "rings": rings_s,
                "patches_adjacency": patches_s,
                "patch_certify": patch_certify_s,
                "broad_phase_traversal_outside_patches": broad_skip_s,
                "certify": certify_s,
                "all_pairs": all_s,
                "all_pairs_first_call": first_s,
                "any": any_s,
                "any_prebuilt_bvh": any_prebuilt_s,
                "flow_step_refit_any": flow_step_s,
                "count_with_connectivity": count_shared_s,
            }
        })
    );
    Ok(())
}
