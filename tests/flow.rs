//! End-to-end runs of `meshfix flow` on the bundled fixtures: outputs written where
//! asked, re-checked as written, never over an input, the same bytes for any `-j`.

use std::path::Path;

use crate::expected_got;
use crate::util::*;

/// `meshfix flow <args> --out <out> --no-timings -q`, its report and exit code.
fn flow(args: &[&str], out: &Path) -> (Report, i32) {
    let out_s = out.to_str().expect("utf-8 temp path");
    let mut all = vec!["flow"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", out_s, "--no-timings", "-q"]);
    let o = meshfix(&all);
    (report(&o), code(&o))
}

#[test]
fn the_dirty_dented_box_comes_out_embedded_and_re_checks_clean() {
    let d = tempdir();
    let (r, exit) =
        flow(&["--until-embedded", "fixtures/meshes/dented_box_dirty.obj"], d.path());
    expected_got!(0, exit, "exit code: the output is embedded");
    let f = file(&r, "dented_box_dirty.obj");
    expected_got!("ok", f.status.as_str(), "status ({:?})", f.error);
    let input = f.input.as_ref().expect("input stats");
    assert!(input.self_intersections.expect("tested").pairs > 0, "input intersects");
    let fl = f.flow.as_ref().expect("flow stats");
    expected_got!("embedded", fl.stop_reason.as_str(), "stop reason ({fl:?})");
    expected_got!(Some(true), fl.embedded, "embedded");
    expected_got!(
        Repairs {
            repeated_index_faces: 0,
            duplicate_faces: 2,
            cancelled_pairs: 1,
            unreferenced_vertices: 0
        },
        fl.repairs,
        "cleaning drops the duplicate face and the face it reverses (they cancel)"
    );
    assert!(fl.iterations >= 1, "it had to flow");
    expected_got!(fl.iterations as usize + 1, fl.history.len(), "history rows");
    expected_got!(Some(true), fl.history[0].intersecting, "row 0 is the input");
    let out = f.output.as_ref().expect("output stats");
    expected_got!(
        0,
        out.stats.self_intersections.expect("re-checked").pairs,
        "output pairs"
    );
    expected_got!(
        input.faces - 2,
        out.stats.faces,
        "faces kept: all but the cancelled pair"
    );
    expected_got!("obj", out.format.as_str(), "format same as the input");
    let written = d.path().join("dented_box_dirty.obj");
    assert!(written.is_file(), "output at {}", written.display());
    assert!(out.path.ends_with("dented_box_dirty.obj"), "{}", out.path);
    // Read back independently: the written file is what the report describes.
    let again =
        report(&meshfix(&["check", written.to_str().unwrap(), "--no-timings", "-q"]));
    let a = again.files[0].input.as_ref().expect("stats");
    expected_got!(0, a.self_intersections.unwrap().pairs, "check of the written file");
    expected_got!(out.stats.area, a.area, "area as reported");
}

#[test]
fn a_stray_zero_area_face_is_held_where_it_is_and_the_rest_flows() {
    let d = tempdir();
    let name = "dented_box_stray.obj";
    let (r, exit) =
        flow(&["--until-embedded", "fixtures/meshes/dented_box_stray.obj"], d.path());
    expected_got!(0, exit, "exit code: the output is embedded");
    let fl = file(&r, name).flow.as_ref().expect("flow stats");
    expected_got!("embedded", fl.stop_reason.as_str(), "stop reason ({fl:?})");
    // The box flows as it does alone.
    let alone = tempdir();
    let (ra, _) =
        flow(&["--until-embedded", "fixtures/meshes/dented_box_dirty.obj"], alone.path());
    let fa = file(&ra, "dented_box_dirty.obj").flow.as_ref().expect("flow stats");
    expected_got!(fa.iterations, fl.iterations, "iterations as the box alone");
    let out = file(&r, name).output.as_ref().expect("output stats");
    expected_got!(
        0,
        out.stats.self_intersections.expect("re-checked").pairs,
        "output pairs"
    );
    // The stray's three corners are written where the input has them (a flow moved
    // them onto one point inside the box before they were held).
    let vertices = |path: &Path| -> Vec<[f64; 3]> {
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let c: Vec<f64> =
                    l.split_whitespace().map(|x| x.parse().unwrap()).collect();
                [c[0], c[1], c[2]]
            })
            .collect()
    };
    let written = vertices(&d.path().join(name));
    let stray = &written[written.len() - 3..];
    let want = [[10.0, 0.0, 0.0], [12.0, 0.0, 0.0], [11.0, 0.0, 0.0]];
    for (got, want) in stray.iter().zip(&want) {
        for k in 0..3 {
            assert!(
                (got[k] - want[k]).abs() <= 1e-12,
                "stray corner {got:?}, want {want:?}"
            );
        }
    }
}

#[test]
fn an_embedded_input_is_written_unchanged_after_zero_steps() {
    let d = tempdir();
    let (r, exit) = flow(&["--until-embedded", "fixtures/meshes/torus.ply"], d.path());
    expected_got!(0, exit, "exit code");
    let f = file(&r, "torus.ply");
    let fl = f.flow.as_ref().expect("flow stats");
    expected_got!("already_embedded", fl.stop_reason.as_str(), "stop reason");
    expected_got!(0, fl.iterations, "iterations");
    let (i, o) = (f.input.as_ref().unwrap(), &f.output.as_ref().unwrap().stats);
    // PLY stores doubles: the written positions are the input's bit for bit.
    expected_got!(i.bbox, o.bbox, "bbox");
    expected_got!(i.signed_volume, o.signed_volume, "signed volume");
    expected_got!(i.area, o.area, "area");
}

#[test]
fn flowing_without_until_embedded_runs_and_reports_untested() {
    let d = tempdir();
    let (r, _) = flow(&["--max-iters", "3", "fixtures/meshes/octahedron.off"], d.path());
    let fl = file(&r, "octahedron.off").flow.as_ref().expect("flow");
    expected_got!(None, fl.embedded, "not tested without --until-embedded");
    assert!(fl.iterations <= 3, "{}", fl.iterations);
    // The output is still re-checked exactly.
    let o = &file(&r, "octahedron.off").output.as_ref().unwrap().stats;
    expected_got!(0, o.self_intersections.unwrap().pairs, "a flowed octahedron");
    // Area and centroid are restored: the unit-area iterate is mapped back.
    let (a_in, a_out) = (file(&r, "octahedron.off").input.as_ref().unwrap().area, o.area);
    let rel = (a_in.unwrap() - a_out.unwrap()).abs() / a_in.unwrap();
    assert!(rel < 1e-9, "area restored: {a_in:?} vs {a_out:?}");
}

#[test]
fn outputs_are_the_same_bytes_for_any_job_count() {
    let (d1, d2) = (tempdir(), tempdir());
    let args = ["--until-embedded", "fixtures/meshes"];
    let run = |d: &Path, j: &str| {
        let mut a = vec!["flow", "-j", j];
        a.extend_from_slice(&args);
        a.extend_from_slice(&["--out", d.to_str().unwrap(), "--no-timings", "-q"]);
        let o = meshfix(&a);
        String::from_utf8(o.stdout).unwrap()
    };
    let (r1, r2) = (run(d1.path(), "1"), run(d2.path(), "2"));
    let strip = |s: &str, d: &Path| s.replace(d.to_str().unwrap(), "OUT");
    assert!(strip(&r1, d1.path()) == strip(&r2, d2.path()), "reports differ with -j");
    let mut names: Vec<_> =
        std::fs::read_dir(d1.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    names.sort();
    assert!(names.len() > 10, "outputs written: {names:?}");
    for n in names {
        let (a, b) = (d1.path().join(&n), d2.path().join(&n));
        if a.is_file() {
            assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(), "{n:?}");
        }
    }
}

#[test]
fn an_output_that_would_overwrite_its_input_is_refused_and_the_input_kept() {
    let d = tempdir();
    let input = d.path().join("dented_box.off");
    std::fs::copy(fixture("meshes/dented_box.off"), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    let o = meshfix(&[
        "flow",
        input.to_str().unwrap(),
        "--out",
        d.path().to_str().unwrap(),
        "--no-timings",
        "-q",
    ]);
    expected_got!(1, code(&o), "exit code: a failed file");
    let r = report(&o);
    let f = &r.files[0];
    expected_got!("failed", f.status.as_str(), "status");
    let e = f.error.as_ref().unwrap();
    expected_got!("io", e.kind.as_str(), "kind");
    let why = reason(&f.path, &e.message);
    assert!(why.contains("refusing to overwrite an input"), "{why}");
    assert!(std::fs::read(&input).unwrap() == before, "input untouched");
}

#[test]
fn stl_outputs_are_re_checked_after_f32_rounding_and_steps_can_be_saved() {
    let d = tempdir();
    let (r, _) = flow(
        &[
            "--until-embedded",
            "--format",
            "stl",
            "--save-steps",
            "fixtures/meshes/dented_box_dirty.obj",
        ],
        d.path(),
    );
    let f = file(&r, "dented_box_dirty.obj");
    let out = f.output.as_ref().expect("output");
    expected_got!("stl", out.format.as_str(), "format");
    assert!(d.path().join("dented_box_dirty.stl").is_file());
    // STL is a soup: the re-check welds it again, so the face count survives (23
    // less the face and its reverse that cleaning cancels).
    expected_got!(21, out.stats.faces, "faces as written");
    let n = f.flow.as_ref().unwrap().iterations as usize;
    expected_got!(n, f.exports.len(), "one saved step per iteration");
    for e in &f.exports {
        assert!(Path::new(e).is_file(), "{e}");
        assert!(e.contains("dented_box_dirty.steps/"), "{e}");
    }
}

#[test]
fn bad_flow_options_are_usage_errors() {
    let d = tempdir();
    let out = d.path().to_str().unwrap();
    for args in [
        &["--time-step", "0"][..],
        &["--time-step", "nan"],
        &["--max-iters", "0"],
        &["--refine", "2"],
        &["--laplacian", "bogus"],
        &["--mass", "lumped"],
        &["--method", "wave"],
        &["--format", "gltf"],
    ] {
        let mut a = vec!["flow", "fixtures/meshes/cube.obj", "--out", out];
        a.extend_from_slice(args);
        let o = meshfix(&a);
        expected_got!(2, code(&o), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("meshfix:") || err.contains("error"), "{args:?}: {err}");
    }
}

#[test]
fn the_flow_page_shows_input_and_output_and_the_plots() {
    let d = tempdir();
    let html = d.path().join("flow.html");
    let out = d.path().join("out");
    let (r, exit) = flow(
        &[
            "--until-embedded",
            "fixtures/meshes/dented_box_dirty.obj",
            "--html",
            html.to_str().unwrap(),
        ],
        &out,
    );
    expected_got!(0, exit, "exit code");
    let page = std::fs::read_to_string(&html).expect("the page");
    expected_got!(r.files.len(), page.matches("<tr data-tags=").count(), "rows");
    assert!(
        page.contains("alt=\"input of ") && page.contains("alt=\"output of "),
        "both pictures"
    );
    // Input before output, side by side in the same cell.
    let (i, o) =
        (page.find("alt=\"input of ").unwrap(), page.find("alt=\"output of ").unwrap());
    assert!(i < o);
    assert!(page.contains("<summary>plots</summary>") && page.contains("<svg"), "plots");
    assert!(
        page.contains("after") && page.contains("embedded</text>"),
        "stop reason marked"
    );
    assert!(page.contains("<th data-col=\"7\" data-type=\"num\">iterations</th>"));
    // The output's volumes as written, and plots of what the flow changes: not the
    // area, which it keeps.
    assert!(page.contains("data-type=\"num\">output signed volume</th>"));
    assert!(page.contains("data-type=\"num\">output solid volume</th>"));
    assert!(!page.contains("<title>area</title>"), "no area plot");
    assert!(page.contains("<title>bounding-box diagonal</title>"));
    // How far the vertices moved per step, and the share back exactly.
    assert!(page.contains("<title>largest move, % of diagonal</title>"), "moved plot");
    assert!(page.contains("data-type=\"num\">back exactly %</th>"));
}

/// The row of `page` whose path ends with `name`.
fn row_of<'a>(page: &'a str, name: &str) -> &'a str {
    page.split("<tr data-tags=")
        .skip(1)
        .find(|r| r.contains(&format!("{name}</span>")))
        .and_then(|r| r.split("</tr>").next())
        .unwrap_or_else(|| panic!("no row of {name}"))
}

/// `--moved-far`: a positive finite fraction, else a usage error naming it; recorded
/// as `settings.moved_far`; it decides `MOVED_FAR`; and `render` marks the moved cell
/// red by the threshold each merged report was written with (0.02 for a report
/// without the key).
#[test]
fn moved_far_is_checked_recorded_and_rendered_by_each_reports_threshold() {
    let d = tempdir();
    let out = d.path().join("out");
    let out_s = out.to_str().unwrap();
    for bad in ["0", "-0.5", "nan", "inf"] {
        let o = meshfix(&[
            "flow",
            "fixtures/meshes/cube.obj",
            "--out",
            out_s,
            "--moved-far",
            bad,
        ]);
        expected_got!(2, code(&o), "--moved-far {bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("--moved-far must be a positive finite fraction"),
            "{bad}: {err}"
        );
    }
    let o = meshfix(&[
        "flow",
        "fixtures/meshes/cube.obj",
        "--out",
        out_s,
        "--moved-far",
        "2%",
    ]);
    expected_got!(2, code(&o), "not a number");
    assert!(String::from_utf8_lossy(&o.stderr).contains("--moved-far"));
    assert!(!out.join("cube.obj").exists(), "nothing written");
    let run = |input: &str, report: &Path, extra: &[&str]| {
        let mut args = vec![
            "flow",
            "--until-embedded",
            input,
            "--out",
            out_s,
            "--report",
            report.to_str().unwrap(),
            "--no-timings",
            "-q",
        ];
        args.extend_from_slice(extra);
        let o = meshfix(&args);
        expected_got!(0, code(&o), "{}", String::from_utf8_lossy(&o.stderr));
        read_json(report)
    };
    let moved_far_findings = |r: &serde_json::Value| {
        r["files"][0]["findings"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|f| f["code"] == "MOVED_FAR")
            .count()
    };
    let (dirty, dented) = ("dented_box_dirty.obj", "dented_box.off");
    let first =
        run(&format!("fixtures/meshes/{dirty}"), &d.path().join("first.json"), &[]);
    expected_got!(Some(0.02), first["settings"]["moved_far"].as_f64(), "the default");
    let moved = |r: &serde_json::Value| {
        r["files"][0]["output"]["moved"]["relative"].as_f64().unwrap()
    };
    let m = moved(&first);
    assert!(m > 0.0, "the flow moved the mesh");
    expected_got!(usize::from(m > 0.02), moved_far_findings(&first), "at the default");
    // Half the distance: far; the other input with twice its own: near.
    let (a, b) = (d.path().join("a.json"), d.path().join("b.json"));
    let half = format!("{}", m / 2.0);
    let ra = run(&format!("fixtures/meshes/{dirty}"), &a, &["--moved-far", &half]);
    expected_got!(Some(m / 2.0), ra["settings"]["moved_far"].as_f64(), "recorded");
    expected_got!(1, moved_far_findings(&ra), "far under half the distance");
    let probe = run(&format!("fixtures/meshes/{dented}"), &b, &[]);
    let twice = format!("{}", 2.0 * moved(&probe));
    let rb = run(&format!("fixtures/meshes/{dented}"), &b, &["--moved-far", &twice]);
    expected_got!(0, moved_far_findings(&rb), "near under twice the distance");
    let render = |reports: &[&Path]| {
        let html = d.path().join("merged.html");
        let mut args = vec![
            "render".to_string(),
            "--html".into(),
            html.to_str().unwrap().into(),
            "-q".into(),
        ];
        args.extend(reports.iter().map(|p| p.to_str().unwrap().to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = meshfix(&args);
        assert!(code(&o) <= 1, "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(&html).unwrap()
    };
    let red = |row: &str| row.contains("(--moved-far)\">");
    let page = render(&[&a, &b]);
    assert!(red(row_of(&page, dirty)), "red by its report's {half}");
    assert!(!red(row_of(&page, dented)), "not red by its report's {twice}");
    let page = render(&[&b, &a]);
    assert!(red(row_of(&page, dirty)), "whichever report comes first");
    assert!(!red(row_of(&page, dented)));
    // A report of an older meshfix (no moved_far): the default 2 %.
    let mut old = read_json(&a);
    old["settings"].as_object_mut().unwrap().remove("moved_far");
    let old_path = d.path().join("old.json");
    std::fs::write(&old_path, serde_json::to_string(&old).unwrap()).unwrap();
    let page = render(&[&old_path]);
    expected_got!(m > 0.02, red(row_of(&page, dirty)), "the default for an older report");
}

/// The flow summary on standard error: how far the outputs moved, and how many of
/// their vertices are back at their input coordinates exactly.
#[test]
fn the_flow_summary_says_how_much_is_back_exactly() {
    let d = tempdir();
    let out = d.path().join("out");
    let report = d.path().join("r.json");
    let o = meshfix(&[
        "flow",
        "--until-embedded",
        "fixtures/meshes/dented_box_dirty.obj",
        "--out",
        out.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    expected_got!(0, code(&o), "{}", String::from_utf8_lossy(&o.stderr));
    let r = read_json(&report);
    let back = r["files"][0]["output"]["moved"]["returned"].as_f64().expect("returned");
    let err = String::from_utf8_lossy(&o.stderr);
    let want = format!(
        "a median {:.1} % of their vertices are back at their input coordinates exactly",
        100.0 * back
    );
    assert!(err.contains("moved from their inputs by a median"), "{err}");
    assert!(err.contains(&want), "{want}\n{err}");
}

#[test]
fn an_stl_output_that_rounding_makes_intersect_says_why() {
    // A sphere a millionth across, ten thousand away from the origin: double
    // precision holds it (and the flow finds it embedded), single precision rounds
    // its vertices together.
    let d = tempdir();
    let input = d.path().join("far_and_tiny.obj");
    write_obj(&input, &[uv_sphere([1e4, -1e4, 1e4], 1e-6, 12, 8)]);
    let input = input.to_str().expect("utf-8 temp path");
    for (format, want_exit, want_loss) in [("stl", 1, true), ("ply", 0, false)] {
        let out = d.path().join(format!("out-{format}"));
        let (r, exit) = flow(&["--until-embedded", "--format", format, input], &out);
        let f = file(&r, "far_and_tiny.obj");
        expected_got!("ok", f.status.as_str(), "{format}: status ({:?})", f.error);
        let fl = f.flow.as_ref().expect("flow stats");
        // As stored: STL's rounding intersects, so the flow never calls it embedded,
        // and says that double precision would be.
        let (embedded, in_double) = match want_loss {
            true => (Some(false), Some(true)),
            false => (Some(true), None),
        };
        expected_got!(embedded, fl.embedded, "{format}: embedded as stored");
        expected_got!(in_double, fl.embedded_in_double, "{format}: embedded in double");
        let written = f.output.as_ref().expect("output").stats.self_intersections;
        let pairs = written.expect("re-checked").pairs;
        let loss = f.findings.iter().find(|x| x.code == "PRECISION_LOSS");
        expected_got!(want_loss, loss.is_some(), "{format}: findings {:?}", f.findings);
        expected_got!(want_exit, exit, "{format}: exit code");
        match loss {
            Some(loss) => {
                assert!(pairs > 0, "{format}: the rounded output intersects");
                expected_got!(
                    pairs as u64,
                    loss.count,
                    "{format}: the finding counts pairs"
                );
                expected_got!("error", loss.severity.as_str(), "{format}: severity");
                assert!(loss.message.contains("--format ply"), "{}", loss.message);
            }
            None => expected_got!(0, pairs, "{format}: written exactly"),
        }
    }
}

/// `mesh` as OBJ text with a `vt` per face corner (index `3f + k + 1`, a value made
/// from `f` and `k`, spelled `0.50` as a rewrite would not) and one `vn` per vertex,
/// faces `a/t/n`, after a comment.
fn obj_with_uvs_and_normals(mesh: &meshfix::mesh::TriMesh) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("# hand made, with texture coordinates\n");
    for p in &mesh.positions {
        let _ = writeln!(s, "v {} {} {}", p[0], p[1], p[2]);
    }
    for f in 0..mesh.faces.len() {
        for k in 0..3 {
            let _ = writeln!(s, "vt {:.2} 0.50", (f * 3 + k) as f64 / 128.0);
        }
    }
    for _ in &mesh.positions {
        s.push_str("vn 0 0 1.0\n");
    }
    for (f, face) in mesh.faces.iter().enumerate() {
        let c: Vec<String> = (0..3)
            .map(|k| format!("{}/{}/{}", face[k] + 1, 3 * f + k + 1, face[k] + 1))
            .collect();
        let _ = writeln!(s, "f {}", c.join(" "));
    }
    s
}

/// The `vt` index of every corner of every `f` line of OBJ `text`.
fn face_vt(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .filter(|l| l.starts_with("f "))
        .map(|l| {
            l.split_whitespace()
                .skip(1)
                .map(|c| c.split('/').nth(1).unwrap_or("").to_string())
                .collect()
        })
        .collect()
}

/// Issue #27: an OBJ's texture coordinates and normals through `flow --until-embedded`.
/// Embedded already (the cube): the output is the input's bytes. Flowed (the dirty
/// dented box, whose cleaning removes a face and its reverse): every `vt` line is
/// kept and every kept face's corners keep their `vt` indices; the normals, stale once
/// the vertices moved, are dropped.
#[test]
fn obj_texture_coordinates_survive_the_flow() {
    let d = tempdir();
    let src = d.path().join("in");
    std::fs::create_dir_all(&src).unwrap();
    let cube = meshfix::io::read(&fixture("meshes/cube.obj")).expect("cube");
    let dented =
        meshfix::io::read(&fixture("meshes/dented_box_dirty.obj")).expect("dirty");
    let cube_text = obj_with_uvs_and_normals(&cube);
    let dented_text = obj_with_uvs_and_normals(&dented);
    std::fs::write(src.join("cube_uv.obj"), &cube_text).unwrap();
    std::fs::write(src.join("dented_uv.obj"), &dented_text).unwrap();
    let out = d.path().join("out");
    let (r, exit) =
        flow(&["--until-embedded", "--save-steps", src.to_str().unwrap()], &out);
    expected_got!(0, exit, "exit code");

    let f = file(&r, "/cube_uv.obj");
    let fl = f.flow.as_ref().expect("flow stats");
    expected_got!("already_embedded", fl.stop_reason.as_str(), "cube: stop reason");
    let written = std::fs::read_to_string(out.join("cube_uv.obj")).expect("cube output");
    assert!(written == cube_text, "an embedded input is copied byte for byte");

    let f = file(&r, "/dented_uv.obj");
    let fl = f.flow.as_ref().expect("flow stats");
    expected_got!("embedded", fl.stop_reason.as_str(), "dented: stop reason");
    assert!(fl.iterations > 0, "the dented box is flowed");
    let written = std::fs::read_to_string(out.join("dented_uv.obj")).expect("output");
    let vt = |t: &str| t.lines().filter(|l| l.starts_with("vt ")).count();
    expected_got!(3 * dented.faces.len(), vt(&written), "vt lines kept");
    let values = |t: &str| -> Vec<[f64; 2]> {
        t.lines()
            .filter(|l| l.starts_with("vt "))
            .map(|l| {
                let v: Vec<f64> =
                    l.split_whitespace().skip(1).map(|x| x.parse().unwrap()).collect();
                [v[0], v[1]]
            })
            .collect()
    };
    expected_got!(values(&dented_text), values(&written), "vt values kept, in order");
    // The faces cleaning keeps: all but the two on the same three vertices.
    let key = |f: &[u32; 3]| {
        let mut k = *f;
        k.sort_unstable();
        k
    };
    let kept: Vec<Vec<String>> = face_vt(&dented_text)
        .into_iter()
        .zip(&dented.faces)
        .filter(|(_, f)| dented.faces.iter().filter(|g| key(g) == key(f)).count() == 1)
        .map(|(vt, _)| vt)
        .collect();
    expected_got!(dented.faces.len() - 2, kept.len(), "faces kept");
    expected_got!(kept, face_vt(&written), "each kept corner's vt index");
    let step = std::fs::read_to_string(out.join("dented_uv.steps/dented_uv.0001.obj"))
        .expect("the first saved step");
    expected_got!(kept, face_vt(&step), "a saved step's vt indices");
    expected_got!(
        0,
        written.lines().filter(|l| l.starts_with("vn ")).count(),
        "vn dropped"
    );
}

/// Issue #27: a PLY's per-vertex colours and texture coordinates through the flow,
/// each face corner keeping its vertex's values; an embedded PLY is copied as it is.
#[test]
fn ply_colours_and_texture_coordinates_survive_the_flow() {
    use meshfix::mesh::Attributes;
    let d = tempdir();
    let src = d.path().join("in");
    std::fs::create_dir_all(&src).unwrap();
    let ply = |m: &meshfix::mesh::TriMesh| {
        let mut s = format!(
            "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
             property float z\nproperty float s\nproperty float t\nproperty uchar red\n\
             property uchar green\nproperty uchar blue\nelement face {}\n\
             property list uchar int vertex_indices\nend_header\n",
            m.positions.len(),
            m.faces.len()
        );
        for (i, p) in m.positions.iter().enumerate() {
            s += &format!(
                "{} {} {} {} 0.25 {} {} 7\n",
                p[0],
                p[1],
                p[2],
                i as f64 / 64.0,
                (i * 17) % 256,
                255 - i
            );
        }
        for f in &m.faces {
            s += &format!("3 {} {} {}\n", f[0], f[1], f[2]);
        }
        s
    };
    let cube = meshfix::io::read(&fixture("meshes/cube.obj")).expect("cube");
    let dented = meshfix::io::read(&fixture("meshes/dented_box.off")).expect("dented");
    std::fs::write(src.join("cube_c.ply"), ply(&cube)).unwrap();
    std::fs::write(src.join("dented_c.ply"), ply(&dented)).unwrap();
    let out = d.path().join("out");
    let (r, exit) = flow(&["--until-embedded", src.to_str().unwrap()], &out);
    expected_got!(0, exit, "exit code");
    let same = std::fs::read(src.join("cube_c.ply")).unwrap()
        == std::fs::read(out.join("cube_c.ply")).unwrap();
    assert!(same, "an embedded PLY is copied byte for byte");
    let fl = file(&r, "/dented_c.ply").flow.as_ref().expect("flow stats");
    assert!(fl.iterations > 0, "the dented box is flowed");

    let corner_values = |path: &Path| {
        let (m, a): (_, Attributes) = meshfix::io::read_attributed(path).expect("read");
        let uv = a.uv.expect("uv kept");
        let c = a.colors.expect("colours kept");
        expected_got!(meshfix::mesh::ColorType::UChar, c.kind, "colours stay uchar");
        (0..m.faces.len())
            .flat_map(|f| (0..3).map(move |k| (f, k)))
            .map(|(f, k)| (*uv.get(f, k).unwrap(), *c.table.get(f, k).unwrap()))
            .collect::<Vec<_>>()
    };
    let before = corner_values(&src.join("dented_c.ply"));
    let after = corner_values(&out.join("dented_c.ply"));
    expected_got!(before, after, "every corner's uv and colour");
}
