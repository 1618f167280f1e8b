//! End-to-end runs of `meshfix check` on the bundled fixtures.

use crate::expected_got;
use crate::util::*;

use serde_json::Value;

fn expected() -> Value {
    read_json(&fixture("expected.json"))
}

#[test]
fn fixtures_meshes_match_hand_derived_stats() {
    let out = meshfix(&["check", "fixtures/meshes", "--no-timings", "-q"]);
    let r = report(&out);
    expected_got!(1, r.schema_version, "schema_version");
    expected_got!("meshfix", r.tool.name.as_str(), "tool name");
    expected_got!("check", r.command.as_str(), "command");
    let exp = expected();
    let meshes = exp["meshes"].as_object().expect("meshes");
    expected_got!(meshes.len(), r.files.len(), "one entry per fixture mesh");
    for (name, e) in meshes {
        let f = file(&r, &format!("/{name}"));
        expected_got!("ok", f.status.as_str(), "{name}: status ({:?})", f.error);
        let s = f.input.as_ref().expect("input stats");
        // A key that expected.json leaves out or sets to null is not pinned down there.
        let counts: [(&str, usize); 13] = [
            ("vertices", s.vertices),
            ("faces", s.faces),
            ("duplicate_vertices", s.duplicate_vertices),
            ("unreferenced_vertices", s.unreferenced_vertices),
            ("degenerate_faces", s.degenerate_faces),
            ("duplicate_faces", s.duplicate_faces),
            ("edges", s.edges),
            ("boundary_edges", s.boundary_edges),
            ("boundary_loops", s.boundary_loops),
            ("non_manifold_edges", s.non_manifold_edges),
            ("non_manifold_vertices", s.non_manifold_vertices),
            ("inconsistent_edges", s.inconsistent_edges),
            ("components", s.components),
        ];
        for (k, got) in counts {
            if let Some(want) = e[k].as_u64() {
                expected_got!(want as usize, got, "{name}: {k}");
            }
        }
        // Every file vertex is either a welded vertex, merged into one, or unreferenced.
        if let Some(file_v) = e["file_vertices"].as_u64() {
            let got = s.vertices + s.duplicate_vertices + s.unreferenced_vertices;
            expected_got!(file_v as usize, got, "{name}: file vertices accounted for");
        }
        expected_got!(
            e["euler_characteristic"].as_i64(),
            Some(s.euler_characteristic),
            "{name}: euler"
        );
        expected_got!(e["genus"].as_i64(), s.genus, "{name}: genus");
        expected_got!(e["closed"].as_bool(), Some(s.closed), "{name}: closed");
        expected_got!(e["manifold"].as_bool(), Some(s.manifold), "{name}: manifold");
        expected_got!(e["oriented"].as_bool(), Some(s.oriented), "{name}: oriented");
        let close = |k: &str, got: Option<f64>| {
            let want = e[k].as_f64().unwrap_or_else(|| panic!("{name}: {k}"));
            let got = got.unwrap_or_else(|| panic!("{name}: {k} is null"));
            assert!(
                (want - got).abs() <= 1e-12 * want.abs().max(1.0),
                "{name}: {k}: {want} vs {got}"
            );
        };
        close("area", s.area);
        close("signed_volume", s.signed_volume);
        let bb = &e["bbox"];
        for k in 0..3 {
            expected_got!(
                bb["min"][k].as_f64(),
                Some(s.bbox.min[k]),
                "{name}: bbox.min[{k}]"
            );
            expected_got!(
                bb["max"][k].as_f64(),
                Some(s.bbox.max[k]),
                "{name}: bbox.max[{k}]"
            );
        }
        if let Some(want) = e["self_intersecting"].as_bool() {
            let si = s.self_intersections.expect("self_intersections computed");
            expected_got!(want, si.pairs > 0, "{name}: self-intersecting ({si:?})");
        }
    }
    // interpenetrating_cubes.obj intersects: exit code 1 under the default --fail-on.
    expected_got!(1, code(&out), "exit code");
    expected_got!(0, r.summary.failed, "no fixture mesh fails");
}

#[test]
fn every_bad_file_fails_cleanly_and_the_batch_goes_on() {
    let out = meshfix(&[
        "check",
        "fixtures/bad",
        "fixtures/meshes/cube.obj",
        "--no-timings",
        "-q",
    ]);
    expected_got!(1, code(&out), "exit code with failed files");
    let r = report(&out);
    let exp = expected();
    let bad = exp["bad"].as_object().expect("bad");
    expected_got!(bad.len() + 1, r.files.len(), "every file reported");
    for (name, e) in bad {
        let f = file(&r, &format!("/{name}"));
        expected_got!("failed", f.status.as_str(), "{name}: status");
        let err = f.error.as_ref().expect("error present");
        if let Some(kind) = e["kind"].as_str() {
            expected_got!(kind, err.kind.as_str(), "{name}: kind ({})", err.message);
        }
        assert_ne!(err.kind, "internal", "{name}: a panic was caught: {}", err.message);
        assert!(
            err.message.contains(name.as_str()),
            "{name}: message names the file: {}",
            err.message
        );
        if let Some(word) = e["message_contains"].as_str() {
            assert!(
                err.message.to_lowercase().contains(word),
                "{name}: message should mention '{word}': {}",
                err.message
            );
        }
        assert!(f.input.is_none(), "{name}: no stats for a failed file");
    }
    let cube = file(&r, "/cube.obj");
    expected_got!("ok", cube.status.as_str(), "cube.obj still processed");
    expected_got!(bad.len(), r.summary.failed, "summary.failed");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "no panic: {stderr}");
}

#[test]
fn reports_are_byte_identical_across_job_counts() {
    let a = meshfix(&["check", "fixtures", "--no-timings", "-q", "-j", "1"]);
    let b = meshfix(&["check", "fixtures", "--no-timings", "-q", "-j", "2"]);
    assert!(!a.stdout.is_empty());
    assert!(a.stdout == b.stdout, "-j 1 and -j 2 reports differ");
    let r = report(&a);
    assert!(r.files.windows(2).all(|w| w[0].path < w[1].path), "files sorted by path");
    assert!(r.files.iter().all(|f| f.elapsed_s.is_none() && f.timings_s.is_none()));
    assert!(r.summary.elapsed_s.is_none());
}

#[test]
fn timings_are_reported_by_default() {
    let r = report(&meshfix(&["check", "fixtures/meshes/cube.obj", "-q"]));
    let f = &r.files[0];
    assert!(f.elapsed_s.is_some_and(|t| t >= 0.0));
    let t = f.timings_s.as_ref().expect("timings_s");
    for k in ["load", "stats", "self_intersections"] {
        assert!(t[k].as_f64().is_some(), "timings_s.{k}");
    }
    assert!(r.summary.elapsed_s.is_some());
}

#[test]
fn fail_on_selects_what_sets_exit_code_1() {
    let clean = "fixtures/meshes/cube.obj";
    expected_got!(0, code(&meshfix(&["check", clean, "-q"])), "clean cube");
    let open = "fixtures/meshes/open_box.stl";
    expected_got!(
        0,
        code(&meshfix(&["check", open, "-q"])),
        "open is not in the default list"
    );
    expected_got!(
        1,
        code(&meshfix(&["check", open, "-q", "--fail-on", "open"])),
        "--fail-on open"
    );
    let fin = "fixtures/meshes/nonmanifold_fin.obj";
    expected_got!(
        1,
        code(&meshfix(&["check", fin, "-q", "--fail-on", "non-manifold"])),
        "non-manifold"
    );
    let deg = "fixtures/meshes/degenerate.off";
    expected_got!(
        1,
        code(&meshfix(&["check", deg, "-q", "--fail-on", "degenerate"])),
        "degenerate"
    );
    let bad = "fixtures/bad/garbage.stl";
    expected_got!(0, code(&meshfix(&["check", bad, "-q", "--fail-on", "none"])), "none");
    let cubes = "fixtures/meshes/interpenetrating_cubes.obj";
    expected_got!(1, code(&meshfix(&["check", cubes, "-q"])), "intersecting by default");
    expected_got!(
        0,
        code(&meshfix(&["check", cubes, "-q", "--fail-on", "error"])),
        "error only"
    );
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        vec!["check"],
        vec!["check", "fixtures", "--shard", "3/2"],
        vec!["check", "fixtures", "--shard", "0/2"],
        vec!["check", "fixtures", "--fail-on", "bogus"],
        vec!["check", "fixtures", "--jobs", "0"],
        vec!["check", "fixtures", "--timeout", "-1"],
        vec!["check", "fixtures", "--report", "/nonexistent-dir/x/report.json"],
        vec!["frobnicate"],
    ] {
        let out = meshfix(&args);
        expected_got!(2, code(&out), "{args:?}");
        assert!(!out.stderr.is_empty(), "{args:?}: says why");
    }
}

#[test]
fn shards_partition_the_files_and_jsonl_concatenates() {
    let all = report(&meshfix(&[
        "check",
        "fixtures",
        "--no-timings",
        "-q",
        "--fail-on",
        "none",
    ]));
    let mut seen = Vec::new();
    for k in 1..=3 {
        let shard = format!("{k}/3");
        let out = meshfix(&[
            "check",
            "fixtures",
            "--no-timings",
            "-q",
            "--jsonl",
            "--shard",
            &shard,
        ]);
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            let f: FileReport =
                serde_json::from_str(line).expect("each line is one file report");
            seen.push(f.path);
        }
    }
    seen.sort();
    let want: Vec<String> = all.files.iter().map(|f| f.path.clone()).collect();
    expected_got!(want, seen, "the three shards together are the whole batch, once each");
}

#[test]
fn report_file_is_written_and_stdout_stays_clean() {
    let dir = tempdir();
    let path = dir.path().join("report.json");
    let out = meshfix(&[
        "check",
        "fixtures/meshes/cube.obj",
        "-q",
        "--report",
        path.to_str().unwrap(),
    ]);
    expected_got!(0, code(&out), "exit code");
    assert!(out.stdout.is_empty(), "machine output only in the report file");
    let v = read_json(&path);
    expected_got!(Some(1), v["files"].as_array().map(|a| a.len()), "one file");
    assert!(v["settings"]["fail_on"].is_array());
}

#[test]
fn export_intersections_writes_a_coloured_ply_and_pairs() {
    let dir = tempdir();
    let d = dir.path().to_str().unwrap();
    let out = meshfix(&[
        "check",
        "fixtures/meshes/interpenetrating_cubes.obj",
        "fixtures/meshes/cube.obj",
        "-q",
        "--export-intersections",
        d,
    ]);
    let r = report(&out);
    let f = file(&r, "/interpenetrating_cubes.obj");
    expected_got!(2, f.exports.len(), "two exports");
    let pairs = read_json(&dir.path().join("interpenetrating_cubes.intersections.json"));
    let n = f.input.as_ref().unwrap().self_intersections.unwrap().pairs;
    expected_got!(
        Some(n),
        pairs["pairs"].as_array().map(|a| a.len()),
        "pair list length"
    );
    let ply = std::fs::read(dir.path().join("interpenetrating_cubes.intersections.ply"))
        .unwrap();
    assert!(ply.starts_with(b"ply\n"));
    let header = String::from_utf8_lossy(&ply[..ply.len().min(600)]).into_owned();
    assert!(header.contains("property uchar red"), "{header}");
    assert!(
        !dir.path().join("cube.intersections.ply").exists(),
        "clean meshes are not exported"
    );
    // The exported PLY is itself a mesh meshfix reads, with the same intersections.
    let again = report(&meshfix(&[
        "check",
        dir.path().join("interpenetrating_cubes.intersections.ply").to_str().unwrap(),
        "-q",
    ]));
    expected_got!(
        Some(n),
        again.files[0].input.as_ref().and_then(|s| s.self_intersections).map(|x| x.pairs),
        "round trip"
    );
}

#[test]
fn an_obj_never_opens_the_files_its_mtllib_names() {
    let r = report(&meshfix(&["check", "fixtures/meshes/mtllib_outside.obj", "-q"]));
    expected_got!(
        "ok",
        r.files[0].status.as_str(),
        "geometry loads ({:?})",
        r.files[0].error
    );
}

#[test]
fn a_missing_input_is_a_failed_entry() {
    let out = meshfix(&["check", "fixtures/meshes/cube.obj", "no/such/file.obj", "-q"]);
    expected_got!(1, code(&out), "exit code");
    let r = report(&out);
    let f = file(&r, "no/such/file.obj");
    expected_got!("io", f.error.as_ref().unwrap().kind.as_str(), "kind");
}

#[test]
fn a_file_over_the_timeout_fails_with_kind_timeout_and_the_batch_goes_on() {
    // One microsecond: every file runs out of time right after loading.
    let out = meshfix(&[
        "check",
        "fixtures/meshes/torus.ply",
        "fixtures/meshes/cube.obj",
        "-q",
        "--timeout",
        "0.000001",
    ]);
    expected_got!(1, code(&out), "exit code");
    let r = report(&out);
    expected_got!(2, r.files.len(), "both files reported");
    for f in &r.files {
        expected_got!(
            "timeout",
            f.error.as_ref().map(|e| e.kind.as_str()).unwrap_or("none"),
            "{}",
            f.path
        );
    }
    let ok =
        report(&meshfix(&["check", "fixtures/meshes/cube.obj", "-q", "--timeout", "60"]));
    expected_got!("ok", ok.files[0].status.as_str(), "a generous timeout");
}

#[test]
fn help_documents_the_exit_codes() {
    let out = meshfix(&["check", "--help"]);
    expected_got!(0, code(&out), "exit code");
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("Exit codes") && help.contains("--fail-on"), "{help}");
}

#[test]
fn directories_are_walked_recursively_sorted_without_following_symlinks() {
    let dir = tempdir();
    let d = dir.path();
    std::fs::create_dir_all(d.join("b/deeper")).unwrap();
    std::fs::create_dir_all(d.join("a")).unwrap();
    for (from, to) in [
        ("cube.obj", "b/deeper/z.obj"),
        ("octahedron.off", "a/y.OFF"),
        ("cube.obj", "b/x.obj"),
    ] {
        std::fs::copy(fixture("meshes").join(from), d.join(to)).unwrap();
    }
    std::fs::write(d.join("a/notes.txt"), "not a mesh").unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(fixture("meshes"), d.join("a/link")).unwrap();
    let r = report(&meshfix(&["check", d.to_str().unwrap(), "-q", "--no-timings"]));
    let names: Vec<String> = r
        .files
        .iter()
        .map(|f| f.path.strip_prefix(d.to_str().unwrap()).unwrap().to_string())
        .collect();
    expected_got!(vec!["/a/y.OFF", "/b/deeper/z.obj", "/b/x.obj"], names, "walked files");
}

#[test]
fn the_report_never_overwrites_an_input() {
    let dir = tempdir();
    let mesh = dir.path().join("cube.obj");
    std::fs::copy(fixture("meshes/cube.obj"), &mesh).unwrap();
    let before = std::fs::read(&mesh).unwrap();
    let m = mesh.to_str().unwrap();
    for args in [
        vec!["check", m, "-q", "--report", m],
        vec!["check", dir.path().to_str().unwrap(), "-q", "--jsonl", "--report", m],
    ] {
        let out = meshfix(&args);
        expected_got!(2, code(&out), "{args:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("overwrite"), "says why");
    }
    assert_eq!(before, std::fs::read(&mesh).unwrap(), "input untouched");
}
