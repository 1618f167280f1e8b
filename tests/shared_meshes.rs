//! The real meshes of `../shared/meshes/` against the reference facts in its SOURCES.md
//! (statistics, exact self-intersection counts) and VOLUMES.md (signed volumes).
//! Skipped with a loud note when that folder is absent (a clone without `shared/`),
//! and failing then when `CI=true` ([`shared_meshes`]).

use std::collections::BTreeMap;

use crate::expected_got;
use crate::util::*;

/// One row of the SOURCES.md table, by column name.
fn sources_rows(text: &str) -> Vec<BTreeMap<String, String>> {
    let mut lines = text.lines().filter(|l| l.starts_with('|'));
    let header: Vec<String> = match lines.next() {
        Some(h) => h.split('|').map(|c| c.trim().to_string()).collect(),
        None => return Vec::new(),
    };
    lines
        .filter(|l| !l.starts_with("|---"))
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split('|').map(|c| c.trim().to_string()))
                .collect()
        })
        .collect()
}

fn leading_number(s: &str) -> Option<usize> {
    s.split_whitespace().next()?.parse().ok()
}

/// `"161 (41 faces); libigl: 31 (33 faces)"` → (161, Some(41)); `"0 (exact probe)"` → (0, None).
fn pairs_and_faces(s: &str) -> (usize, Option<usize>) {
    let pairs = leading_number(s).expect("a pair count");
    let faces = s
        .split('(')
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok());
    (pairs, faces)
}

/// On CI (`CI=true`) the folder is there, so the tests above it must run there, not be
/// ignored: a build that could not see it fails here.
#[test]
fn ci_runs_the_shared_mesh_tests() {
    let built_with_them = cfg!(shared_meshes);
    if std::env::var("CI").as_deref() == Ok("true") && !built_with_them {
        panic!("CI=true but ../shared/meshes was absent when the tests were built");
    }
}

#[test]
#[cfg_attr(not(shared_meshes), ignore = "needs ../shared/meshes (absent)")]
fn shared_meshes_match_sources_and_volumes() {
    let Some(dir) = shared_meshes("shared_meshes_match_sources_and_volumes") else {
        return;
    };
    let sources = std::fs::read_to_string(dir.join("SOURCES.md")).expect("SOURCES.md");
    let rows = sources_rows(&sources);
    assert!(rows.len() >= 20, "parsed the SOURCES.md table ({} rows)", rows.len());
    let out = meshfix(&[
        "check",
        dir.to_str().unwrap(),
        "--no-timings",
        "-q",
        "--fail-on",
        "none",
    ]);
    expected_got!(0, code(&out), "exit code with --fail-on none");
    let r = report(&out);
    expected_got!(rows.len(), r.files.len(), "every shared mesh is reported");
    for row in &rows {
        let name = &row["file"];
        let f = file(&r, &format!("/{name}"));
        expected_got!("ok", f.status.as_str(), "{name} loads: {:?}", f.error);
        let s = f.input.as_ref().unwrap();
        let num = |k: &str| {
            row[k].parse::<usize>().unwrap_or_else(|_| panic!("{name}: {k} = {}", row[k]))
        };
        let flag = |k: &str| row[k] == "True";
        expected_got!(num("V"), s.vertices, "{name}: V");
        expected_got!(num("F"), s.faces, "{name}: F");
        expected_got!(num("duplicate V"), s.duplicate_vertices, "{name}: duplicate V");
        expected_got!(
            num("unreferenced V"),
            s.unreferenced_vertices,
            "{name}: unreferenced V"
        );
        expected_got!(num("degenerate F"), s.degenerate_faces, "{name}: degenerate F");
        expected_got!(num("boundary edges"), s.boundary_edges, "{name}: boundary edges");
        expected_got!(
            num("non-manifold edges"),
            s.non_manifold_edges,
            "{name}: non-manifold edges"
        );
        expected_got!(flag("closed"), s.closed, "{name}: closed");
        expected_got!(flag("manifold"), s.manifold, "{name}: manifold");
        expected_got!(row["genus"].parse::<i64>().ok(), s.genus, "{name}: genus");
        expected_got!(num("comps"), s.components, "{name}: components");
        let (pairs, faces) = pairs_and_faces(&row["self-intersecting pairs"]);
        let si = s.self_intersections.expect("self_intersections computed");
        expected_got!(pairs, si.pairs, "{name}: intersecting pairs");
        if let Some(faces) = faces {
            expected_got!(faces, si.faces, "{name}: intersecting faces");
        }
    }

    let volumes = std::fs::read_to_string(dir.join("VOLUMES.md")).expect("VOLUMES.md");
    for row in sources_rows(&volumes) {
        let name = &row["file"];
        let want: f64 = row["signed volume"].parse().expect("a number");
        let got =
            file(&r, &format!("/{name}")).input.as_ref().unwrap().signed_volume.unwrap();
        // VOLUMES.md is a plain float64 numpy sum; ours is compensated, so they agree to
        // the reference's own rounding error.
        assert!(
            (want - got).abs() <= 1e-9 * want.abs(),
            "{name}: signed volume {want} vs {got}"
        );
        // Issue #9: the solid volume agrees with libigl's exact self-union to 1e-9
        // wherever both have one; meshfix's null is an open mesh or a coplanar overlap
        // (not handled yet), never a wrong number.
        let s = file(&r, &format!("/{name}")).input.as_ref().unwrap();
        let note = s.solid_volume_note.as_deref().unwrap_or("");
        match (row["solid volume"].parse::<f64>().ok(), s.solid_volume) {
            (Some(want), Some(got)) => assert!(
                (want - got).abs() <= 1e-9 * want.abs(),
                "{name}: solid volume {want} (libigl) vs {got}"
            ),
            (_, None) => assert!(
                note.contains("coplanar") || note.contains("not defined"),
                "{name}: solid volume null: {note:?}"
            ),
            (None, Some(_)) => {}
        }
    }
}

/// Issue #8's acceptance: with default settings every closed self-intersecting mesh
/// of SOURCES.md comes out of `flow --until-embedded` embedded, and each written
/// output re-checks (read back from disk, exact test) with zero pairs; the open ones
/// too where the flow embeds them, and none fails.
#[test]
#[cfg_attr(not(shared_meshes), ignore = "needs ../shared/meshes (absent)")]
fn flow_until_embedded_embeds_every_self_intersecting_shared_mesh() {
    let Some(dir) =
        shared_meshes("flow_until_embedded_embeds_every_self_intersecting_shared_mesh")
    else {
        return;
    };
    let sources = std::fs::read_to_string(dir.join("SOURCES.md")).expect("SOURCES.md");
    let bad: Vec<(String, bool)> = sources_rows(&sources)
        .into_iter()
        .filter(|row| pairs_and_faces(&row["self-intersecting pairs"]).0 > 0)
        .map(|row| (row["file"].clone(), row["closed"] == "True"))
        .collect();
    assert!(bad.len() >= 15, "self-intersecting meshes in SOURCES.md: {}", bad.len());
    let out_dir = tempdir();
    let mut args = vec!["flow", "--until-embedded", "--no-timings", "-q"];
    let paths: Vec<String> =
        bad.iter().map(|(n, _)| dir.join(n).to_string_lossy().into_owned()).collect();
    args.extend(paths.iter().map(String::as_str));
    args.extend(["--out", out_dir.path().to_str().unwrap()]);
    let out = meshfix(&args);
    let r = report(&out);
    for (name, closed) in &bad {
        let f = file(&r, &format!("/{name}"));
        expected_got!("ok", f.status.as_str(), "{name}: {:?}", f.error);
        let fl = f.flow.as_ref().expect("flow stats");
        let pairs =
            f.output.as_ref().expect("output").stats.self_intersections.unwrap().pairs;
        if *closed {
            expected_got!(
                "embedded",
                fl.stop_reason.as_str(),
                "{name}: {:?}",
                fl.attempts
            );
            expected_got!(0, pairs, "{name}: pairs of the written output");
        }
    }
    expected_got!(0, code(&out), "exit code: every output is embedded");

    // Written in single precision (STL) too: a flow that crushes part of the mesh
    // far below f32's resolution and calls it embedded (the clipped flow did so to
    // vhacd_camel) writes a file whose rounded vertices coincide and intersect.
    let stl_dir = tempdir();
    let n = args.len();
    args[n - 1] = stl_dir.path().to_str().unwrap();
    args.extend(["--format", "stl"]);
    let r = report(&meshfix(&args));
    for (name, closed) in &bad {
        let f = file(&r, &format!("/{name}"));
        let pairs =
            f.output.as_ref().expect("output").stats.self_intersections.unwrap().pairs;
        if *closed {
            expected_got!(0, pairs, "{name}: pairs of the written STL output");
        }
    }
}

/// Issue #9, `--export-solid`: every closed shared mesh with a solid volume gets a
/// solid mesh that meshfix's own check of the written file finds closed, oriented,
/// without non-manifold edges and free of intersecting pairs, with libigl's self-union volume to 1e-9 (VOLUMES.md) —
/// the CAD meshes with coplanar contacts (drum, crank) and the Thingi10K parts included.
#[test]
#[cfg_attr(not(shared_meshes), ignore = "needs ../shared/meshes (absent)")]
fn export_solid_of_every_closed_shared_mesh_rechecks() {
    let Some(dir) = shared_meshes("export_solid_of_every_closed_shared_mesh_rechecks")
    else {
        return;
    };
    let volumes = std::fs::read_to_string(dir.join("VOLUMES.md")).expect("VOLUMES.md");
    let rows = sources_rows(&volumes);
    let out_dir = tempdir();
    let mut inputs: Vec<String> = Vec::new();
    let mut libigl = BTreeMap::new();
    for row in &rows {
        let name = &row["file"];
        if name.starts_with("derived_") {
            continue; // a million faces: the check above covers it; keep this test short
        }
        inputs.push(dir.join(name).to_str().unwrap().to_string());
        libigl.insert(name.clone(), row["solid volume"].parse::<f64>().ok());
    }
    let mut args: Vec<&str> = vec!["check"];
    args.extend(inputs.iter().map(String::as_str));
    let report_path = out_dir.path().join("r.json");
    let solids = out_dir.path().join("solids");
    args.extend([
        "-q",
        "--no-timings",
        "--fail-on",
        "none",
        "--export-solid",
        solids.to_str().unwrap(),
        "--report",
        report_path.to_str().unwrap(),
    ]);
    expected_got!(0, code(&meshfix(&args)), "exit code");
    let r = read_json(&report_path);
    let mut written = 0;
    for f in r["files"].as_array().unwrap() {
        let name = f["path"].as_str().unwrap().rsplit('/').next().unwrap().to_string();
        let solid = f["input"]["solid_volume"].as_f64();
        let Some(want) = solid else {
            assert!(f["solid_mesh"].is_null(), "{name}: a solid mesh without a solid");
            let message = f["export_error"]["message"].as_str().unwrap_or("");
            assert!(message.contains("no solid mesh written"), "{name}: {message}");
            continue;
        };
        let s = &f["solid_mesh"];
        assert!(!s.is_null(), "{name}: no solid mesh: {}", f["export_error"]);
        let path = s["path"].as_str().unwrap();
        let again = report(&meshfix(&["check", path, "-q", "--fail-on", "none"]));
        let st = again.files[0].input.as_ref().unwrap();
        expected_got!(0, st.self_intersections.unwrap().pairs, "{name}: pairs");
        // Closed and oriented, every edge with two faces; a vertex may still be
        // pinched (two fans: the cow's, as the input's).
        expected_got!(true, st.closed && st.oriented, "{name}: closed");
        expected_got!(0, st.non_manifold_edges, "{name}: non-manifold edges");
        let got = st.solid_volume.unwrap();
        let reference = libigl.get(&name).copied().flatten().unwrap_or(want);
        assert!(
            (got - reference).abs() <= 1e-9 * reference.abs(),
            "{name}: solid mesh volume {got} vs libigl {reference}"
        );
        written += 1;
    }
    assert!(written >= 20, "{written} solid meshes written");
}

/// Issue #27: vhacd_crank.off is closed and has 12 doubled walls (a face and its
/// reverse). Cleaning cancels each pair instead of keeping one face of it, so the
/// flowed output stays closed, is embedded, and has a solid volume.
#[test]
fn flow_keeps_the_closed_crank_closed() {
    let Some(dir) = shared_meshes("flow_keeps_the_closed_crank_closed") else {
        return;
    };
    let out_dir = tempdir();
    let crank = dir.join("vhacd_crank.off");
    let out = meshfix(&[
        "flow",
        "--until-embedded",
        "--no-timings",
        "-q",
        crank.to_str().unwrap(),
        "--out",
        out_dir.path().to_str().unwrap(),
    ]);
    let r = report(&out);
    let f = file(&r, "/vhacd_crank.off");
    expected_got!("ok", f.status.as_str(), "status ({:?})", f.error);
    let input = f.input.as_ref().expect("input stats");
    assert!(input.closed, "the crank is closed");
    let fl = f.flow.as_ref().expect("flow stats");
    expected_got!(12, fl.repairs.cancelled_pairs, "opposite pairs cancelled");
    expected_got!(24, fl.repairs.duplicate_faces, "faces removed");
    let o = &f.output.as_ref().expect("output").stats;
    expected_got!(0, o.boundary_edges, "boundary edges of the output");
    expected_got!(true, o.closed, "closed output");
    expected_got!(0, o.self_intersections.expect("tested").pairs, "output pairs");
    assert!(o.solid_volume.is_some(), "a solid volume: {:?}", o.solid_volume_note);
    expected_got!(input.faces - 24, o.faces, "faces kept");
}

/// Issue #27: c3d_spot.obj is embedded already; its output keeps its 3225 texture
/// coordinates (the file's bytes), and written as PLY it keeps them as vertex
/// properties, the seams' vertices split again (3225 vertices).
#[test]
fn flow_keeps_spots_texture_coordinates() {
    let Some(dir) = shared_meshes("flow_keeps_spots_texture_coordinates") else {
        return;
    };
    let spot = dir.join("c3d_spot.obj");
    let out_dir = tempdir();
    let out = out_dir.path().to_str().unwrap();
    let args = ["flow", "--until-embedded", "--no-timings", "-q", spot.to_str().unwrap()];
    let r = report(&meshfix(&[&args[..], &["--out", out]].concat()));
    let f = file(&r, "/c3d_spot.obj");
    expected_got!("already_embedded", f.flow.as_ref().unwrap().stop_reason.as_str(), "");
    let text = std::fs::read_to_string(out_dir.path().join("c3d_spot.obj")).unwrap();
    expected_got!(3225, text.lines().filter(|l| l.starts_with("vt ")).count(), "vt");
    let r = report(&meshfix(&[&args[..], &["--out", out, "--format", "ply"]].concat()));
    expected_got!("ok", file(&r, "/c3d_spot.obj").status.as_str(), "ply status");
    let (m, a) = meshfix::io::read_attributed(&out_dir.path().join("c3d_spot.ply"))
        .expect("the PLY output");
    expected_got!(3225, m.positions.len(), "vertices, seams split");
    expected_got!(3225, a.uv.expect("uv").values.len(), "uv rows");
}
