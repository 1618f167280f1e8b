//! Assemblies (issue #28): interpenetrating closed parts, none intersecting itself, are
//! not flowed into each other or into points. `flow --until-embedded` stops
//! `between_components` before a step and writes the parts as they are, or with
//! `--assemblies union` the boundary of their solid; in a mixed input only the parts
//! that intersect themselves flow.

use std::path::Path;

use meshfix::mesh::TriMesh;

use crate::expected_got;
use crate::util::*;

/// The assembly fixtures: every intersecting pair lies between two parts.
const ASSEMBLIES: [&str; 4] = [
    "bolt_plate.obj",
    "bolt_plate_rotated.obj",
    "touching_boxes.off",
    "interpenetrating_cubes.obj",
];

/// `meshfix flow --until-embedded FILE --out DIR` with `extra` options: the exit code,
/// the typed report, the raw JSON of its one file and the mesh written.
fn flow(
    file: &Path,
    out: &Path,
    extra: &[&str],
) -> (i32, Report, serde_json::Value, TriMesh) {
    let mut args = vec![
        "flow",
        "--until-embedded",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-timings",
        "-q",
    ];
    args.extend_from_slice(extra);
    let run = meshfix(&args);
    let raw: serde_json::Value = serde_json::from_slice(&run.stdout).expect("a report");
    let r = report(&run);
    let f = &r.files[0];
    expected_got!("ok", f.status.as_str(), "{}: status ({:?})", file.display(), f.error);
    let path = &f.output.as_ref().expect("an output").path;
    let written = meshfix::io::read(Path::new(path)).expect("the output reads back");
    (code(&run), r, raw["files"][0].clone(), written)
}

/// The positions, sorted by their bits (the written order is the cleaned input's).
fn sorted(positions: &[[f64; 3]]) -> Vec<[u64; 3]> {
    let mut p: Vec<[u64; 3]> = positions.iter().map(|p| p.map(f64::to_bits)).collect();
    p.sort_unstable();
    p
}

fn has_zero_area_face(m: &TriMesh) -> bool {
    m.faces.iter().any(|t| {
        let [a, b, c] = t.map(|v| m.positions[v as usize]);
        let (u, w) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        let n = [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ];
        n == [0.0; 3]
    })
}

#[test]
fn assemblies_stop_between_components_with_their_parts_intact() {
    let dir = tempdir();
    for name in ASSEMBLIES {
        let input = fixture(&format!("meshes/{name}"));
        let before = meshfix::io::read(&input).expect("the fixture reads");
        let (code, r, raw, written) = flow(&input, dir.path(), &[]);
        let f = &r.files[0];
        let stats = f.flow.as_ref().expect("flow stats");
        expected_got!("between_components", stats.stop_reason.as_str(), "{name}: stop");
        expected_got!(0, stats.iterations, "{name}: no step");
        expected_got!(Some(false), stats.embedded, "{name}: embedded");
        expected_got!("kept", raw["flow"]["assembly"].as_str().unwrap_or(""), "{name}");
        // The parts as they are: every vertex at its input coordinates, every face.
        assert!(sorted(&before.positions) == sorted(&written.positions), "{name}: moved");
        expected_got!(before.faces.len(), written.faces.len(), "{name}: faces");
        assert!(!has_zero_area_face(&written), "{name}: a zero-area face");
        // Still intersecting: exit code 1 under the default --fail-on.
        let out = &f.output.as_ref().unwrap().stats;
        let pairs = out.self_intersections.expect("tested").pairs;
        assert!(pairs > 0, "{name}: still intersecting");
        expected_got!(1, code, "{name}: exit code");
    }
}

#[test]
fn assemblies_union_writes_the_boundary_of_the_solid() {
    let dir = tempdir();
    // bolt_plate_rotated.obj has no certified solid volume (below).
    for name in ASSEMBLIES.into_iter().filter(|&n| n != "bolt_plate_rotated.obj") {
        let input = fixture(&format!("meshes/{name}"));
        let (code, r, raw, _) = flow(&input, dir.path(), &["--assemblies", "union"]);
        let f = &r.files[0];
        expected_got!("union", raw["flow"]["assembly"].as_str().unwrap_or(""), "{name}");
        expected_got!(
            "between_components",
            f.flow.as_ref().unwrap().stop_reason.as_str(),
            "{name}: stop"
        );
        let want = f.input.as_ref().unwrap().solid_volume.expect("a solid volume");
        let out = &f.output.as_ref().unwrap().stats;
        assert!(out.closed, "{name}: the union is closed");
        let si = out.self_intersections.expect("tested as written");
        expected_got!(0, si.pairs, "{name}: no self-intersection as written");
        let got = out.signed_volume.expect("a volume");
        assert!(
            (got - want).abs() <= 1e-9 * want.abs(),
            "{name}: volume {got} vs {want}"
        );
        // Embedded as written: no finding fails the file.
        expected_got!(0, code, "{name}: exit code");
    }
    // The settings list the option.
    let input = fixture("meshes/touching_boxes.off");
    let (_, r, _, _) = flow(&input, dir.path(), &["--assemblies", "union"]);
    expected_got!(Some("union"), r.settings["assemblies"].as_str(), "settings");
}

#[test]
fn an_assembly_without_a_certified_solid_keeps_its_parts_with_a_note() {
    // Turned off-axis, the bolt head's contact with the plate is near-coplanar: the
    // winding number cannot be certified, so there is no solid to take the boundary
    // of. The parts are written as they are, and the file does not fail for it.
    let dir = tempdir();
    let input = fixture("meshes/bolt_plate_rotated.obj");
    let before = meshfix::io::read(&input).unwrap();
    let (code, r, raw, written) = flow(&input, dir.path(), &["--assemblies", "union"]);
    expected_got!(None, r.files[0].input.as_ref().unwrap().solid_volume, "no solid");
    expected_got!("kept", raw["flow"]["assembly"].as_str().unwrap_or(""), "assembly");
    let note = raw["flow"]["assembly_note"].as_str().unwrap_or("");
    assert!(note.starts_with("no union written, the parts kept: "), "{note}");
    assert!(note.contains("winding number"), "{note}");
    assert!(sorted(&before.positions) == sorted(&written.positions), "moved");
    expected_got!(1, code, "exit code: still intersecting");
}

#[test]
fn an_open_assembly_keeps_its_parts_with_a_note() {
    // Two open grids crossing each other: all pairs between them, no solid volume.
    let dir = tempdir();
    let path = dir.path().join("crossing.obj");
    let square = |p: [[f64; 3]; 4]| -> Soup { (p.to_vec(), vec![[0, 1, 2], [0, 2, 3]]) };
    write_obj(
        &path,
        &[
            square([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 2.0, 0.0], [0.0, 2.0, 0.0]]),
            square([
                [1.0, 1.0, -1.0],
                [1.0, 1.5, -1.0],
                [1.0, 1.5, 1.0],
                [1.0, 1.0, 1.0],
            ]),
        ],
    );
    let before = meshfix::io::read(&path).unwrap();
    let (_, r, raw, written) =
        flow(&path, &dir.path().join("out"), &["--assemblies", "union"]);
    let stats = r.files[0].flow.as_ref().unwrap();
    expected_got!("between_components", stats.stop_reason.as_str(), "stop");
    expected_got!("kept", raw["flow"]["assembly"].as_str().unwrap_or(""), "assembly");
    let note = raw["flow"]["assembly_note"].as_str().unwrap_or("");
    assert!(note.contains("no union written"), "{note}");
    assert!(sorted(&before.positions) == sorted(&written.positions), "moved");
}

#[test]
fn in_a_mixed_assembly_only_the_part_that_intersects_itself_flows() {
    // The dented box (vertices 0..13, intersecting itself) and a bar through it
    // (vertices 13..21), which meets only the box.
    let dir = tempdir();
    let input = fixture("meshes/dented_box_bar.off");
    let before = meshfix::io::read(&input).unwrap();
    let (_, r, _, written) = flow(&input, dir.path(), &[]);
    let f = &r.files[0];
    let s = f.input.as_ref().unwrap().self_intersections.unwrap();
    assert!(s.pairs > s.between_components, "the box intersects itself: {s:?}");
    let stats = f.flow.as_ref().unwrap();
    assert!(stats.iterations > 0, "the box flows");
    // Its own pairs are gone: what intersects, if anything, is the box with the bar.
    let out = f.output.as_ref().unwrap().stats.self_intersections.unwrap();
    expected_got!(out.pairs, out.between_components, "no pair within a part: {out:?}");
    // The bar has not moved, to the bit; the box has.
    expected_got!(before.positions.len(), written.positions.len(), "vertices");
    for v in 13..21 {
        expected_got!(before.positions[v], written.positions[v], "bar vertex {v}");
    }
    assert!((0..13).any(|v| before.positions[v] != written.positions[v]), "box moved");
}

/// With `--reinflate` the mixed assembly's box is repaired in place: its own pairs
/// gone, the bar to the bit where it was, and the box far closer to its input than
/// the plain flow leaves it.
#[test]
fn a_reinflated_mixed_assembly_repairs_the_part_in_place() {
    let dir = tempdir();
    let input = fixture("meshes/dented_box_bar.off");
    let before = meshfix::io::read(&input).unwrap();
    let (_, _, plain, _) = flow(&input, &dir.path().join("plain"), &[]);
    let (_, r, raw, written) = flow(&input, &dir.path().join("re"), &["--reinflate"]);
    let f = &r.files[0];
    let out = f.output.as_ref().unwrap().stats.self_intersections.unwrap();
    expected_got!(out.pairs, out.between_components, "no pair within a part: {out:?}");
    expected_got!(
        out.pairs as u64,
        raw["flow"]["reinflation"]["kept"].as_u64().unwrap(),
        "kept counts the pairs between parts"
    );
    for v in 13..21 {
        expected_got!(before.positions[v], written.positions[v], "bar vertex {v}");
    }
    assert!(!has_zero_area_face(&written), "no face crushed");
    let moved =
        |f: &serde_json::Value| f["output"]["moved"]["relative"].as_f64().unwrap();
    let (a, b) = (moved(&plain), moved(&raw));
    assert!(b < 0.5 * a, "re-inflated {b} against plain {a}");
}
