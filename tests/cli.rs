//! End-to-end runs of `meshfix check` on the bundled fixtures.

use crate::expected_got;
use crate::util::*;

use std::path::Path;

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
        // solid_volume: a number is the exact solid volume (to 1e-12); null means
        // undefined (open or inconsistently oriented), with the reason in the note.
        match e.get("solid_volume") {
            Some(Value::Null) => {
                expected_got!(None, s.solid_volume, "{name}: solid_volume undefined");
                let note = s.solid_volume_note.as_deref().unwrap_or("");
                assert!(note.contains("not defined"), "{name}: note {note:?}");
            }
            Some(_) => {
                close("solid_volume", s.solid_volume);
                expected_got!(None, s.solid_volume_note.as_deref(), "{name}: no note");
            }
            None => {}
        }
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
            f.path.ends_with(name.as_str()),
            "{name}: the entry is the file's: {}",
            f.path
        );
        // The reason, after the path: the file's name alone (`empty.obj`,
        // `index_out_of_range.off`, …) must not satisfy the check.
        let why = reason(&f.path, &err.message);
        if let Some(word) = e["message_contains"].as_str() {
            assert!(
                why.to_lowercase().contains(word),
                "{name}: the reason should mention '{word}': {}",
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
    // Two interpenetrating spheres of 50 688 faces each: above the parallel
    // thresholds of the statistics (chunks of 4096 faces) and of the BVH traversal,
    // so that -j 2 really forks where -j 1 does not.
    let dir = tempdir();
    let big = dir.path().join("two_spheres.obj");
    write_obj(
        &big,
        &[
            uv_sphere([0.0; 3], 1.0, 256, 100),
            uv_sphere([0.5, 0.25, 0.125], 1.0, 256, 100),
        ],
    );
    let big = big.to_str().unwrap();
    let a = meshfix(&["check", "fixtures", big, "--no-timings", "-q", "-j", "1"]);
    let b = meshfix(&["check", "fixtures", big, "--no-timings", "-q", "-j", "2"]);
    assert!(!a.stdout.is_empty());
    assert!(a.stdout == b.stdout, "-j 1 and -j 2 reports differ");
    let r = report(&a);
    let s = file(&r, "/two_spheres.obj").input.as_ref().expect("stats");
    expected_got!(101_376, s.faces, "faces of the generated mesh");
    let pairs = s.self_intersections.expect("tested").pairs;
    assert!(pairs > 1000, "the spheres intersect along a curve: {pairs} pairs");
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
        vec!["check", "fixtures", "--timeout", "0"],
        vec!["check", "fixtures", "--timeout", "nan"],
        vec!["check", "fixtures", "--timeout", "inf"],
        vec!["check", "fixtures", "--shard", "1/0"],
        vec!["check", "fixtures", "--shard", "x/2"],
        vec![
            "check",
            "fixtures",
            "--no-self-intersections",
            "--export-intersections",
            "d",
        ],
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

/// A path that does not exist is kind `io` with the OS reason whatever its extension
/// (it used to be `parse`, "unsupported file extension", for `.txt` or a folder
/// name); only an existing file with an unknown extension is `parse`.
#[test]
fn a_missing_path_is_io_and_only_an_existing_unknown_file_is_parse() {
    let out = meshfix(&[
        "check",
        "no/such/file.txt",
        "no/such/folder",
        "fixtures/README.md",
        "-q",
        "--no-timings",
    ]);
    let r = report(&out);
    for missing in ["no/such/file.txt", "no/such/folder"] {
        let f = file(&r, missing);
        let e = f.error.as_ref().expect("failed");
        expected_got!("io", e.kind.as_str(), "{missing}: {}", e.message);
        let why = reason(&f.path, &e.message);
        assert!(why.contains("No such file or directory"), "{missing}: {why}");
    }
    let f = file(&r, "fixtures/README.md");
    let e = f.error.as_ref().expect("failed");
    expected_got!("parse", e.kind.as_str(), "README.md");
    assert!(reason(&f.path, &e.message).starts_with("unsupported file extension"));
}

/// A folder the walk cannot list is kind `io` with the OS reason (not `parse`).
/// Skipped where permissions do not stop the reader (running as root).
#[cfg(unix)]
#[test]
fn an_unreadable_folder_is_io() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempdir();
    let locked = dir.path().join("locked");
    std::fs::create_dir(&locked).unwrap();
    std::fs::copy(fixture("meshes/cube.obj"), locked.join("cube.obj")).unwrap();
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o000)).unwrap();
    let readable = std::fs::read_dir(&locked).is_ok();
    let out = meshfix(&["check", dir.path().to_str().unwrap(), "-q", "--no-timings"]);
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
    if readable {
        eprintln!("note: permissions do not apply here (root?); skipping");
        return;
    }
    let r = report(&out);
    let f = file(&r, "/locked");
    let e = f.error.as_ref().expect("failed");
    expected_got!("io", e.kind.as_str(), "{}", e.message);
    assert!(reason(&f.path, &e.message).contains("ermission denied"), "{}", e.message);
}

/// A fatal error names its OS reason once (it used to print
/// `…: No such file or directory (os error 2): No such file or directory (os error 2)`).
#[test]
fn a_fatal_error_prints_its_reason_once() {
    let out = meshfix(&[
        "check",
        "fixtures/meshes/cube.obj",
        "--report",
        "/nonexistent/r.json",
    ]);
    expected_got!(2, code(&out), "exit code");
    let stderr = String::from_utf8_lossy(&out.stderr);
    expected_got!(
        "meshfix: /nonexistent/r.json: No such file or directory (os error 2)",
        stderr.trim_end(),
        "stderr"
    );
}

/// `--help` describes what exists: `check` diagnoses (the solid volume included) and
/// exports the solid, `flow` repairs with cMCF.
#[test]
fn help_promises_only_what_exists() {
    let help = |args: &[&str]| {
        let out = meshfix(args);
        expected_got!(0, code(&out), "{args:?}");
        String::from_utf8_lossy(&out.stdout).to_lowercase()
    };
    let top = help(&["--help"]);
    assert!(top.contains("check") && top.contains("flow"), "{top}");
    let check = help(&["check", "--help"]);
    for word in ["repair", "cmcf", "curvature flow"] {
        assert!(!check.contains(word), "check --help mentions '{word}':\n{check}");
    }
    let flow = help(&["flow", "--help"]);
    for word in ["--until-embedded", "--laplacian", "--out", "--time-step"] {
        assert!(flow.contains(word), "flow --help lacks '{word}':\n{flow}");
    }
    assert!(check.contains("solid volume"), "check --help lacks the solid volume");
    assert!(check.contains("--export-solid"), "check --help lacks --export-solid");
    assert!(!flow.contains("--export-solid"), "flow does not export solids");
}

/// `--export-intersections` into a folder inside the input tree: the next run must
/// not read the exports as inputs, and must refresh them (it used to read
/// `*.intersections.ply` and fail the original mesh as "refusing to overwrite an
/// input file", losing its statistics).
#[test]
fn exports_inside_the_input_tree_are_not_inputs_and_are_refreshed() {
    let dir = tempdir();
    let data = dir.path().join("data");
    std::fs::create_dir(&data).unwrap();
    std::fs::copy(
        fixture("meshes/interpenetrating_cubes.obj"),
        data.join("interpenetrating_cubes.obj"),
    )
    .unwrap();
    // The exports go to `data/out` (skipped as the export folder) and a copy to
    // `data/copy` (skipped by name).
    let out_dir = data.join("out");
    let args = |export: &Path| {
        meshfix(&[
            "check",
            data.to_str().unwrap(),
            "-q",
            "--no-timings",
            "--export-intersections",
            export.to_str().unwrap(),
        ])
    };
    for run in 1..=2 {
        let out = args(&out_dir);
        let r = report(&out);
        let paths: Vec<&str> = r.files.iter().map(|f| f.path.as_str()).collect();
        expected_got!(
            1,
            r.files.len(),
            "run {run}: only the mesh is an input: {paths:?}"
        );
        let f = &r.files[0];
        expected_got!("ok", f.status.as_str(), "run {run}: {:?}", f.error);
        assert!(f.export_error.is_none(), "run {run}: {:?}", f.export_error);
        expected_got!(2, f.exports.len(), "run {run}: exports written");
    }
    let copy = data.join("copy");
    std::fs::create_dir(&copy).unwrap();
    for name in ["interpenetrating_cubes.intersections.ply", "X.Intersections.PLY"] {
        std::fs::copy(
            out_dir.join("interpenetrating_cubes.intersections.ply"),
            copy.join(name),
        )
        .unwrap();
    }
    let other = dir.path().join("elsewhere");
    let r = report(&args(&other));
    expected_got!(1, r.files.len(), "own outputs are skipped by name");
    // A file named explicitly is still read.
    let named = copy.join("X.Intersections.PLY");
    let r = report(&meshfix(&["check", named.to_str().unwrap(), "-q"]));
    expected_got!("ok", r.files[0].status.as_str(), "named explicitly");
}

/// An export that would overwrite an input is refused, but the mesh keeps its
/// results: `status: ok`, its statistics, and the reason in `export_error`, which
/// counts as an error for the exit code.
#[test]
fn a_refused_export_keeps_the_statistics() {
    let dir = tempdir();
    let cubes = dir.path().join("interpenetrating_cubes.obj");
    std::fs::copy(fixture("meshes/interpenetrating_cubes.obj"), &cubes).unwrap();
    let exports = dir.path().join("exports");
    std::fs::create_dir(&exports).unwrap();
    // An input where the export would go.
    let victim = exports.join("interpenetrating_cubes.intersections.json");
    std::fs::write(&victim, "precious").unwrap();
    let run = |fail_on: &str| {
        meshfix(&[
            "check",
            cubes.to_str().unwrap(),
            victim.to_str().unwrap(),
            "-q",
            "--no-timings",
            "--fail-on",
            fail_on,
            "--export-intersections",
            exports.to_str().unwrap(),
        ])
    };
    let out = run("error");
    let r = report(&out);
    let f = file(&r, "/interpenetrating_cubes.obj");
    expected_got!("ok", f.status.as_str(), "{:?}", f.error);
    let s = f.input.as_ref().expect("statistics kept");
    assert!(s.self_intersections.expect("tested").pairs > 0);
    let e = f.export_error.as_ref().expect("export_error");
    expected_got!("io", e.kind.as_str(), "{}", e.message);
    assert!(e.message.contains("refusing to overwrite an input"), "{}", e.message);
    assert!(f.exports.is_empty(), "{:?}", f.exports);
    expected_got!("precious", std::fs::read_to_string(&victim).unwrap(), "input kept");
    expected_got!(1, code(&out), "--fail-on error counts the export error");
    // The named .json input fails as unsupported: --fail-on none ignores both.
    expected_got!(0, code(&run("none")), "--fail-on none");
}

#[test]
fn jsonl_to_a_file_has_one_line_per_file() {
    let dir = tempdir();
    let path = dir.path().join("files.jsonl");
    let out = meshfix(&[
        "check",
        "fixtures",
        "-q",
        "--no-timings",
        "--jsonl",
        "--report",
        path.to_str().unwrap(),
    ]);
    expected_got!(1, code(&out), "exit code (fixtures/bad fails)");
    assert!(out.stdout.is_empty(), "nothing on stdout");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut paths: Vec<String> = text
        .lines()
        .map(|l| serde_json::from_str::<FileReport>(l).expect("a FileReport").path)
        .collect();
    // Lines are in completion order; sorted, they are the report's files.
    paths.sort();
    let all = report(&meshfix(&["check", "fixtures", "-q", "--no-timings"]));
    let want: Vec<String> = all.files.iter().map(|f| f.path.clone()).collect();
    expected_got!(want, paths, "one line per file");
}

/// A closed standard output stops the batch (`meshfix check big/ --jsonl | head -1`):
/// no new file is started, and meshfix exits 0 without an error message (it used to
/// process every file).
#[test]
fn a_closed_stdout_stops_the_batch_quietly() {
    use std::io::BufRead;
    // 400 files that each fail at once (empty), under a long folder name: every
    // JSONL line is over 500 bytes, so the pipe (64 KiB) holds at most ~130 of them
    // before the reader goes away; each failure also prints one stderr line.
    let dir = tempdir();
    let many = dir.path().join("x".repeat(200));
    std::fs::create_dir(&many).unwrap();
    for i in 0..400 {
        std::fs::write(many.join(format!("f{i:03}.obj")), b"").unwrap();
    }
    let mut child = meshfix_command()
        .args(["check", many.to_str().unwrap(), "--jsonl", "-j", "1"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let stdout = child.stdout.take().unwrap();
    let mut first = String::new();
    std::io::BufReader::new(stdout).read_line(&mut first).unwrap();
    assert!(first.contains("f000.obj"), "{first}");
    // The reader (and the pipe) is gone now.
    let out = child.wait_with_output().expect("meshfix exits");
    expected_got!(0, code(&out), "exit code");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let processed = stderr.lines().filter(|l| l.starts_with("meshfix: error:")).count();
    assert!(processed < 400, "stopped early: {processed} of 400 files processed");
    assert!(
        stderr.lines().all(|l| l.starts_with("meshfix: error:")),
        "no other message:\n{stderr}"
    );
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

// ---------------------------------------------------------------------------------
// Findings, meshfix.toml and the CI formats (asset-pipeline issue).

#[test]
fn findings_have_codes_and_fail_on_takes_codes_and_severities() {
    let out = meshfix(&["check", "fixtures/meshes/open_box.stl", "-q", "--no-timings"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let findings = &v["files"][0]["findings"];
    let codes: Vec<&str> = findings
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["code"].as_str().unwrap())
        .collect();
    expected_got!(vec!["OPEN_BOUNDARY", "DUPLICATE_VERTEX"], codes, "open box findings");
    expected_got!(4, findings[0]["count"].as_u64().unwrap(), "boundary edges");
    expected_got!("warning", findings[0]["severity"].as_str().unwrap(), "severity");
    let open = "fixtures/meshes/open_box.stl";
    for (fail_on, want) in [
        ("OPEN_BOUNDARY", 1),
        ("DUPLICATE_FACE", 0),
        ("severity:warning", 1),
        ("severity:error", 0),
        ("severity:info", 1),
    ] {
        let got = code(&meshfix(&["check", open, "-q", "--fail-on", fail_on]));
        expected_got!(want, got, "--fail-on {fail_on}");
    }
    // A failed file's finding is its error's code, at severity error.
    let out = meshfix(&["check", "fixtures/bad/garbage.obj", "-q", "--no-timings"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = &v["files"][0]["findings"][0];
    expected_got!("PARSE_ERROR", f["code"].as_str().unwrap(), "garbage");
    expected_got!(
        1,
        code(&meshfix(&[
            "check",
            "fixtures/bad/garbage.obj",
            "-q",
            "--fail-on",
            "severity:error"
        ])),
        "severity:error trips on a failed file"
    );
    let bad = meshfix(&["check", open, "-q", "--fail-on", "OPEN_BOUNDRY"]);
    expected_got!(2, code(&bad), "misspelt code");
    let codes = meshfix(&["codes", "--json"]);
    let list: serde_json::Value = serde_json::from_slice(&codes.stdout).unwrap();
    assert!(list.as_array().unwrap().iter().any(|c| c["code"] == "SELF_INTERSECTION"));
}

#[test]
fn meshfix_toml_changes_severities_per_path() {
    let dir = tempdir();
    let assets = dir.path().join("assets");
    std::fs::create_dir_all(assets.join("legacy")).unwrap();
    for to in ["assets/legacy/open.stl", "assets/open.stl"] {
        std::fs::copy(fixture("meshes/open_box.stl"), dir.path().join(to)).unwrap();
    }
    let toml = dir.path().join("meshfix.toml");
    std::fs::write(
        &toml,
        "fail-on = \"severity:warning\"\n[severity]\nDUPLICATE_VERTEX = \"ignore\"\n\
         [[override]]\npaths = [\"assets/legacy/**\"]\nseverity = { OPEN_BOUNDARY = \"info\" }\n",
    )
    .unwrap();
    let run = |args: &[&str]| meshfix_in(dir.path(), args);
    let legacy = run(&["check", "assets/legacy", "-q", "--no-timings"]);
    expected_got!(0, code(&legacy), "legacy open boxes are info: no warning trips");
    let v: serde_json::Value = serde_json::from_slice(&legacy.stdout).unwrap();
    expected_got!(
        "info",
        v["files"][0]["findings"][0]["severity"].as_str().unwrap(),
        "info"
    );
    expected_got!(1, v["files"][0]["findings"].as_array().unwrap().len(), "ignored");
    assert!(v["settings"]["config"].as_str().unwrap().ends_with("meshfix.toml"));
    let all = run(&["check", "assets", "-q", "--no-timings"]);
    expected_got!(
        1,
        code(&all),
        "the other open box is a warning: fail-on from the toml"
    );
    expected_got!(
        0,
        code(&run(&["check", "assets", "-q", "--fail-on", "error"])),
        "flag wins"
    );
    expected_got!(
        1,
        code(&run(&[
            "check",
            "assets/legacy",
            "-q",
            "--no-config",
            "--fail-on",
            "severity:warning"
        ])),
        "none"
    );
    std::fs::write(&toml, "[severity]\nOPEN_BOUNDARY = \"loud\"\n").unwrap();
    let bad = run(&["check", "assets", "-q"]);
    expected_got!(2, code(&bad), "a bad meshfix.toml is a usage error");
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("meshfix.toml") && err.contains("line 2"), "{err}");
}

#[test]
fn junit_sarif_and_annotations_are_written() {
    let dir = tempdir();
    let (j, s) = (dir.path().join("r.xml"), dir.path().join("r.sarif"));
    let out = meshfix_command()
        .args([
            "check",
            "fixtures/meshes",
            "fixtures/bad/garbage.obj",
            "-q",
            "--no-timings",
        ])
        .arg("--junit")
        .arg(&j)
        .arg("--sarif")
        .arg(&s)
        .args(["--annotations", "github"])
        .output()
        .unwrap();
    expected_got!(1, code(&out), "intersecting fixtures and a failed file");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let files = report["files"].as_array().unwrap();
    let xml = std::fs::read_to_string(&j).unwrap();
    expected_got!(
        files.len(),
        xml.matches("<testcase ").count(),
        "one testcase per file"
    );
    let tripping =
        files
            .iter()
            .filter(|f| {
                f["findings"].as_array().unwrap().iter().any(|x| {
                    x["severity"] == "error" || x["code"] == "COMPONENTS_INTERSECT"
                })
            })
            .count();
    expected_got!(
        tripping,
        xml.matches("<failure ").count(),
        "failures where fail-on trips"
    );
    assert!(xml.contains("type=\"PARSE_ERROR\""), "{xml}");
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"));
    let sarif = read_json(&s);
    expected_got!("2.1.0", sarif["version"].as_str().unwrap(), "version");
    let results = sarif["runs"][0]["results"].as_array().unwrap();
    let findings: usize =
        files.iter().map(|f| f["findings"].as_array().unwrap().len()).sum();
    expected_got!(findings, results.len(), "one result per finding");
    let parse = results.iter().find(|r| r["ruleId"] == "PARSE_ERROR").unwrap();
    let loc = &parse["locations"][0]["physicalLocation"];
    expected_got!(
        "fixtures/bad/garbage.obj",
        loc["artifactLocation"]["uri"].as_str().unwrap(),
        "uri"
    );
    assert!(loc["region"].is_object(), "a parse error is located: {loc}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr
            .lines()
            .any(|l| l.starts_with("::error file=fixtures/bad/garbage.obj,line=")),
        "{stderr}"
    );
    // Two outputs on one file are refused before any work.
    let same = meshfix_command()
        .args(["check", "fixtures/meshes/cube.obj", "--junit"])
        .arg(&j)
        .arg("--sarif")
        .arg(&j)
        .output()
        .unwrap();
    expected_got!(2, code(&same), "--junit and --sarif on one file");
}

#[test]
fn human_lines_on_request() {
    let out = meshfix(&[
        "check",
        "fixtures/meshes/open_box.stl",
        "-q",
        "--message-format",
        "human",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.starts_with(
            "fixtures/meshes/open_box.stl: warning[OPEN_BOUNDARY] 4 boundary edges"
        ),
        "{text}"
    );
}

/// The `data:image/png;base64,` pictures of a page, decoded.
fn page_pictures(html: &str) -> Vec<Vec<u8>> {
    fn decode(s: &str) -> Vec<u8> {
        let val = |c: u8| match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("not base64: {c}"),
        };
        let mut out = Vec::new();
        for chunk in s.as_bytes().chunks(4) {
            let n = chunk.iter().filter(|&&c| c != b'=').count();
            let mut acc = 0u32;
            for (k, &c) in chunk.iter().enumerate() {
                let v = if c == b'=' { 0 } else { val(c) };
                acc |= u32::from(v) << (18 - 6 * k);
            }
            out.extend(&acc.to_be_bytes()[1..n]);
        }
        out
    }
    html.split("src=\"data:image/png;base64,")
        .skip(1)
        .map(|rest| decode(&rest[..rest.find('"').expect("closed")]))
        .collect()
}

#[test]
fn html_has_a_row_per_file_and_decodable_thumbnails_for_any_job_count() {
    let dir = tempdir();
    let page = |j: &str| {
        let html = dir.path().join(format!("p{j}.html"));
        let out = meshfix(&[
            "check",
            "fixtures/meshes",
            "fixtures/bad",
            "--no-timings",
            "-j",
            j,
            "--html",
            html.to_str().unwrap(),
        ]);
        (report(&out), std::fs::read_to_string(&html).expect("the page"))
    };
    let (r, html) = page("1");
    expected_got!(
        r.files.len(),
        html.matches("<tr data-tags=").count(),
        "one row per file"
    );
    for f in &r.files {
        let shown =
            f.path.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
        assert!(
            html.contains(&format!("<span class=\"path\">{shown}</span>")),
            "{}",
            f.path
        );
    }
    assert!(!html.contains("<script src") && !html.contains("<link"), "self-contained");
    let pictures = page_pictures(&html);
    let ok = r.files.iter().filter(|f| f.status == "ok").count();
    expected_got!(ok, pictures.len(), "one thumbnail per mesh read");
    for png in &pictures {
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let reader = decoder.read_info().expect("a PNG");
        let info = reader.info();
        expected_got!((160, 160), (info.width, info.height), "thumbnail size");
    }
    let (_, again) = page("2");
    expected_got!(html, again, "the same page for -j 2");
}

#[test]
fn render_merges_shards_into_the_whole_report() {
    let dir = tempdir();
    let shard = |k: &str| {
        let p = dir.path().join(format!("s{k}.jsonl"));
        let out = meshfix(&[
            "check",
            "fixtures",
            "--no-timings",
            "--jsonl",
            "--shard",
            &format!("{k}/3"),
            "--report",
            p.to_str().unwrap(),
        ]);
        assert!(code(&out) <= 1, "{}", String::from_utf8_lossy(&out.stderr));
        p
    };
    let (a, b, c) = (shard("1"), shard("2"), shard("3"));
    let whole = meshfix(&["check", "fixtures", "--no-timings"]);
    let merged = dir.path().join("merged.json");
    let html = dir.path().join("merged.html");
    let junit = dir.path().join("merged.xml");
    let out = meshfix(&[
        "render",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        c.to_str().unwrap(),
        "--report",
        merged.to_str().unwrap(),
        "--html",
        html.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
        "-q",
    ]);
    expected_got!(code(&whole), code(&out), "the same exit code as the whole run");
    let w: Value = serde_json::from_slice(&whole.stdout).unwrap();
    let m = read_json(&merged);
    expected_got!(w["files"], m["files"], "the same entries");
    expected_got!(w["summary"], m["summary"], "the same summary");
    let page = std::fs::read_to_string(&html).unwrap();
    expected_got!(
        w["files"].as_array().unwrap().len(),
        page.matches("<tr data-tags=").count(),
        "rows"
    );
    assert!(std::fs::read_to_string(&junit).unwrap().contains("<testsuites"));
    // A report that is not one fails naming it; an output over an input is refused.
    let bad = dir.path().join("bad.jsonl");
    std::fs::write(
        &bad,
        "{\"path\": \"a.obj\", \"status\": \"ok\", \"findings\": []}\nnot json\n",
    )
    .unwrap();
    let out = meshfix(&["render", bad.to_str().unwrap(), "-q"]);
    expected_got!(2, code(&out), "exit code");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.jsonl") && err.contains("line 2"), "{err}");
    let out = meshfix(&["render", a.to_str().unwrap(), "--report", a.to_str().unwrap()]);
    expected_got!(2, code(&out), "refused: {}", String::from_utf8_lossy(&out.stderr));
}

/// `--export-solid`: the solid of each closed mesh, checked by meshfix itself before it
/// is written; its statistics in the report's `solid_mesh`; meshes without a solid get
/// an `export_error` naming the reason and keep their results.
#[test]
fn export_solid_writes_checked_solids_and_says_why_not() {
    let dir = tempdir();
    let d = dir.path().to_str().unwrap();
    let report_path = dir.path().join("r.json");
    let out = meshfix(&[
        "check",
        "fixtures/meshes/interpenetrating_cubes.obj",
        "fixtures/meshes/overlapping_boxes.off",
        "fixtures/meshes/nested_boxes.off",
        "fixtures/meshes/open_box.stl",
        "-q",
        "--fail-on",
        "none",
        "--export-solid",
        d,
        "--report",
        report_path.to_str().unwrap(),
    ]);
    expected_got!(0, code(&out), "exit code");
    let r = read_json(&report_path);
    let entry = |name: &str| {
        r["files"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["path"].as_str().unwrap().ends_with(name))
            .unwrap_or_else(|| panic!("no {name}"))
            .clone()
    };
    // (file, union volume, whether contacts lie in a plane: the moved mesh is built)
    for (name, want, moved) in [
        ("interpenetrating_cubes.obj", 13.375, false),
        ("overlapping_boxes.off", 15.0, true),
        ("nested_boxes.off", 27.0, false),
    ] {
        let f = entry(name);
        expected_got!("ok", f["status"].as_str().unwrap(), "{name}: status");
        let s = &f["solid_mesh"];
        let path = s["path"].as_str().unwrap_or_else(|| panic!("{name}: {f}"));
        let stem = name.rsplit_once('.').unwrap().0;
        assert!(path.ends_with(&format!("{stem}.solid.ply")), "{name}: {path}");
        assert!(f["exports"].as_array().unwrap().iter().any(|e| e == path), "{name}");
        let v = s["solid_volume"].as_f64().unwrap();
        assert!((v - want).abs() <= 1e-9 * want, "{name}: {v} vs {want}");
        let m = s["moved_by"].as_f64().unwrap();
        expected_got!(moved, m > 0.0, "{name}: moved_by {m}");
        assert!(m < 1e-9, "{name}: moved_by {m}");
        // Re-checked from the file: closed, embedded, the same solid volume.
        let again = report(&meshfix(&["check", path, "-q", "--fail-on", "none"]));
        let st = again.files[0].input.as_ref().unwrap();
        expected_got!(0, st.self_intersections.unwrap().pairs, "{name}: pairs");
        expected_got!(true, st.closed && st.manifold && st.oriented, "{name}: closed");
        let w = st.solid_volume.unwrap();
        assert!((w - want).abs() <= 1e-9 * want, "{name}: re-read {w}");
        expected_got!(Some(w), st.signed_volume, "{name}: embedded: signed = solid");
    }
    // The nested box's inner surface is inside the solid: only the outer one is left.
    expected_got!(
        12,
        entry("nested_boxes.off")["solid_mesh"]["faces"].as_u64().unwrap(),
        "faces"
    );
    let open = entry("open_box.stl");
    expected_got!("ok", open["status"].as_str().unwrap(), "open: status");
    assert!(open["solid_mesh"].is_null(), "{open}");
    let message = open["export_error"]["message"].as_str().unwrap();
    let why = reason("fixtures/meshes/open_box.stl", message);
    assert!(why.starts_with("no solid mesh written: open mesh"), "{why}");
    assert!(open["input"]["area"].as_f64().is_some(), "its results are kept");
    assert!(!dir.path().join("open_box.solid.ply").exists());
    // The solids are meshfix's own outputs: a walk over the folder skips them.
    // The walk skips meshfix's own outputs: the export folder yields no mesh, a usage
    // error that says why.
    let walk = meshfix(&["check", d, "-q", "--fail-on", "none"]);
    expected_got!(2, code(&walk), "a folder of exports only");
    let why = String::from_utf8_lossy(&walk.stderr);
    assert!(why.contains("no mesh files") && why.contains("*.solid.ply"), "{why}");
}

/// The solid mesh is the same bytes for any thread count, on meshes large enough to
/// fork (two overlapping 20 000-face spheres, and the CAD-like boxes whose contacts
/// need the move).
#[test]
fn export_solid_is_the_same_for_any_thread_count() {
    let dir = tempdir();
    let spheres = dir.path().join("spheres.obj");
    write_obj(
        &spheres,
        &[uv_sphere([0.0; 3], 1.0, 141, 71), uv_sphere([0.61, 0.23, 0.17], 0.9, 127, 83)],
    );
    let mut written = Vec::new();
    for jobs in ["1", "2"] {
        let out = dir.path().join(format!("j{jobs}"));
        let run = meshfix(&[
            "check",
            spheres.to_str().unwrap(),
            "fixtures/meshes/coplanar_boxes.off",
            "-q",
            "--no-timings",
            "--fail-on",
            "none",
            "-j",
            jobs,
            "--export-solid",
            out.to_str().unwrap(),
        ]);
        expected_got!(0, code(&run), "exit code, -j {jobs}");
        written.push([
            std::fs::read(out.join("spheres.solid.ply")).expect("the spheres' solid"),
            std::fs::read(out.join("coplanar_boxes.solid.ply"))
                .expect("the boxes' solid"),
        ]);
    }
    assert!(written[0][0].len() > 20_000 * 3 * 8, "a big solid");
    assert!(written[0] == written[1], "-j 1 and -j 2 wrote different solids");
}
