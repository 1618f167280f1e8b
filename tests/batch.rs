//! What a batch promises around the meshes: outputs that never collide, output folders
//! checked before the work, folders without meshes, interrupted runs that say so, a
//! closed standard error, `render`'s refusals and configuration, and what the terminal
//! shows.

use crate::expected_got;
use crate::util::*;

use std::path::Path;
use std::process::Stdio;

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stdout(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Two folders that both hold `m.off`, mirrored into one `--out`, would write one
/// file: the run is refused (exit 2) naming both inputs and the output, and nothing
/// is written, not even the output folder or the report.
#[test]
fn two_inputs_that_would_write_one_output_are_refused() {
    let dir = tempdir();
    for sub in ["a", "b"] {
        std::fs::create_dir_all(dir.path().join(sub)).unwrap();
        std::fs::copy(
            fixture("meshes/dented_box.off"),
            dir.path().join(sub).join("m.off"),
        )
        .unwrap();
    }
    let d = |p: &str| dir.path().join(p).to_string_lossy().into_owned();
    let (a, b, out, rep) = (d("a"), d("b"), d("out"), d("r.json"));
    let run =
        meshfix(&["flow", "--until-embedded", &a, &b, "--out", &out, "--report", &rep]);
    expected_got!(2, code(&run), "{}", stderr(&run));
    let err = stderr(&run);
    assert!(err.contains("a/m.off") && err.contains("b/m.off"), "{err}");
    assert!(err.contains("out/m.off"), "{err}");
    assert!(!Path::new(&out).exists() && !Path::new(&rep).exists(), "nothing written");

    // Two files of the same name given as arguments: the same.
    let (fa, fb) = (d("a/m.off"), d("b/m.off"));
    let run = meshfix(&["flow", &fa, &fb, "--out", &out, "-q"]);
    expected_got!(2, code(&run), "{}", stderr(&run));

    // One folder whose m.obj and m.ply share the stem of their exports.
    std::fs::copy(
        fixture("meshes/interpenetrating_cubes.obj"),
        dir.path().join("a/m.obj"),
    )
    .unwrap();
    let x = d("x");
    let run = meshfix(&["check", &a, "--export-intersections", &x, "-q"]);
    expected_got!(2, code(&run), "{}", stderr(&run));
    assert!(stderr(&run).contains("m.intersections.ply"), "{}", stderr(&run));
    // ... which is fine for flow under --format same (m.obj and m.off differ).
    let run = meshfix(&["flow", "--until-embedded", &a, "--out", &out, "-q"]);
    assert!(code(&run) < 2, "{}", stderr(&run));
    assert!(
        Path::new(&out).join("m.obj").exists() && Path::new(&out).join("m.off").exists()
    );
}

/// `--out` that cannot be created fails the run before the first file, naming the
/// folder and saying that creating it failed.
#[test]
fn an_output_folder_that_cannot_be_created_fails_at_once() {
    let run =
        meshfix(&["flow", "fixtures/meshes/dented_box.off", "--out", "/proc/x", "-q"]);
    expected_got!(2, code(&run), "{}", stderr(&run));
    let err = stderr(&run);
    assert!(err.contains("output folder /proc/x") && err.contains("--out"), "{err}");
    let dir = tempdir();
    let file = dir.path().join("plain");
    std::fs::write(&file, "not a folder").unwrap();
    let out = file.join("sub").to_string_lossy().into_owned();
    let run = meshfix(&["check", "fixtures/meshes", "--export-solid", &out, "-q"]);
    expected_got!(2, code(&run), "{}", stderr(&run));
    assert!(stderr(&run).contains("--export-solid"), "{}", stderr(&run));
}

/// A folder that yields no mesh is a usage error naming it.
#[test]
fn a_folder_without_meshes_is_a_usage_error() {
    let dir = tempdir();
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let other = dir.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "x").unwrap();
    std::fs::write(other.join("car.fbx"), "x").unwrap();
    for folder in [&empty, &other] {
        let p = folder.to_string_lossy().into_owned();
        let run = meshfix(&["check", &p]);
        expected_got!(2, code(&run), "{}", stderr(&run));
        assert!(stderr(&run).contains(&p) && stderr(&run).contains("no mesh files"));
        // Beside a folder that has meshes, too: that path still yields nothing.
        let run = meshfix(&["check", "fixtures/meshes", &p, "-q"]);
        expected_got!(2, code(&run), "{}", stderr(&run));
    }
}

/// `meshfix check bad/ 2>&1 >/dev/null | true`: standard error closed, no panic.
#[test]
fn a_closed_standard_error_is_no_panic() {
    for args in [&["check", "fixtures/bad"][..], &["check", "fixtures/nonexistent/"][..]]
    {
        let mut child = meshfix_command()
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stderr.take());
        let status = child.wait().unwrap();
        assert_ne!(status.code(), Some(101), "{args:?}: panicked");
        assert!(status.code().is_some(), "{args:?}: ended by a signal");
    }
}

/// A batch of many small files, interrupted after its first output is written: the
/// report says it is incomplete and which signal, lists every file whose output
/// exists, and the HTML page and JUnit file are written from what was known.
#[test]
fn an_interrupted_batch_says_so_and_lists_every_written_output() {
    let dir = tempdir();
    let input = dir.path().join("in");
    std::fs::create_dir(&input).unwrap();
    let (v, f) = uv_sphere([0.0; 3], 1.0, 48, 24);
    // Two spheres through each other: each file is flowed for a few steps.
    let (w, g) = uv_sphere([0.8, 0.0, 0.0], 1.0, 48, 24);
    for i in 0..400 {
        write_obj(
            &input.join(format!("m{i:03}.obj")),
            &[(v.clone(), f.clone()), (w.clone(), g.clone())],
        );
    }
    let out = dir.path().join("out");
    let rep = dir.path().join("r.json");
    let html = dir.path().join("p.html");
    let junit = dir.path().join("j.xml");
    let s = |p: &Path| p.to_string_lossy().into_owned();
    let mut child = meshfix_command()
        .args(["flow", "--until-embedded", "-j", "1", "-q"])
        .args([s(&input), "--out".into(), s(&out), "--report".into(), s(&rep)])
        .args(["--html".to_string(), s(&html), "--junit".into(), s(&junit)])
        .spawn()
        .unwrap();
    // Before any file ends, the report file already says it is not complete.
    let started = std::time::Instant::now();
    while !rep.exists() && started.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let early = read_json(&rep);
    expected_got!(Some(false), early["complete"].as_bool(), "the empty report");
    // Until the first output is in place (its temporary file does not count).
    let outputs = |dir: &Path| {
        std::fs::read_dir(dir).map_or(0, |d| {
            d.flatten()
                .filter(|e| e.path().extension().is_some_and(|x| x == "obj"))
                .count()
        })
    };
    while outputs(&out) == 0 && started.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let pid = child.id().to_string();
    let kill = std::process::Command::new("kill").args(["-INT", &pid]).status().unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    expected_got!(Some(130), status.code(), "128 + SIGINT");
    let r = read_json(&rep);
    expected_got!(Some(false), r["complete"].as_bool(), "complete");
    expected_got!(Some("SIGINT"), r["interrupted"].as_str(), "interrupted");
    let files = r["files"].as_array().unwrap();
    assert!(files.len() < 400, "the batch was cut short ({} files)", files.len());
    // Every output on disk is named by the report: an ok entry's output, or an
    // interrupted entry's exports.
    let mut named = std::collections::BTreeSet::new();
    for f in files {
        if let Some(p) = f["output"]["path"].as_str() {
            named.insert(p.to_string());
        }
        if f["error"]["kind"] == "interrupted" {
            expected_got!("failed", f["status"].as_str().unwrap(), "interrupted status");
            for e in f["exports"].as_array().into_iter().flatten() {
                named.insert(e.as_str().unwrap().to_string());
            }
        }
    }
    let mut on_disk = 0;
    for entry in std::fs::read_dir(&out).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "obj") {
            on_disk += 1;
            assert!(
                named.contains(&s(&p)),
                "{} is written but not in the report",
                p.display()
            );
        }
    }
    assert!(on_disk > 0);
    let page = std::fs::read_to_string(&html).expect("the page is written");
    assert!(page.contains("m000.obj"), "the page lists the finished files");
    let xml = std::fs::read_to_string(&junit).expect("the JUnit file is written");
    assert!(xml.contains("m000"), "{xml}");
}

/// `render` refuses a report given twice, and a flow report merged with check JSONL.
#[test]
fn render_refuses_a_shard_twice_and_mixed_commands() {
    let dir = tempdir();
    let p = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let (part, flow) = (p("part1.jsonl"), p("flow.json"));
    let run = meshfix(&["check", "fixtures/meshes", "--jsonl", "--report", &part, "-q"]);
    expected_got!(1, code(&run), "{}", stderr(&run));
    let run = meshfix(&[
        "flow",
        "fixtures/meshes/dented_box_dirty.obj",
        "--out",
        &p("o"),
        "--report",
        &flow,
        "-q",
    ]);
    assert!(code(&run) <= 1, "{}", stderr(&run));

    let run = meshfix(&["render", &part, &part, "-q"]);
    expected_got!(2, code(&run), "{}", stderr(&run));
    assert!(stderr(&run).contains("part1.jsonl") && stderr(&run).contains("twice"));
    // The same file under another name is still the same file.
    let other = format!("{}/./part1.jsonl", dir.path().display());
    let run = meshfix(&["render", &part, &other, "-q"]);
    expected_got!(2, code(&run), "{}", stderr(&run));
    // A copy: the same entries in two reports.
    std::fs::copy(&part, p("part2.jsonl")).unwrap();
    let run = meshfix(&["render", &part, &p("part2.jsonl"), "-q"]);
    expected_got!(2, code(&run), "{}", stderr(&run));
    assert!(stderr(&run).contains("part2.jsonl"), "{}", stderr(&run));

    let run = meshfix(&["render", &flow, &part, "-q"]);
    expected_got!(2, code(&run), "{}", stderr(&run));
    let err = stderr(&run);
    assert!(err.contains("flow.json") && err.contains("part1.jsonl"), "{err}");
    // One report alone renders.
    let run = meshfix(&["render", &part, "--report", &p("merged.json"), "-q"]);
    expected_got!(1, code(&run), "{}", stderr(&run));
}

/// `render` reads meshfix.toml as `check` does: `fail-on = "none"` there gives exit 0
/// for both.
#[test]
fn render_uses_the_same_meshfix_toml_as_check() {
    let dir = tempdir();
    std::fs::write(dir.path().join("meshfix.toml"), "fail-on = \"none\"\n").unwrap();
    let bad = fixture("bad").to_string_lossy().into_owned();
    let run = |args: &[&str]| meshfix_in(dir.path(), args);
    let check = run(&["check", &bad, "--report", "r.json", "-q"]);
    expected_got!(0, code(&check), "{}", stderr(&check));
    let render = run(&["render", "r.json", "-q"]);
    expected_got!(0, code(&render), "{}", stderr(&render));
    let strict = run(&["render", "r.json", "--no-config", "-q"]);
    expected_got!(1, code(&strict), "{}", stderr(&strict));
}

/// `--message-format human` names a failed file once: on standard output, with its
/// path once on the line.
#[test]
fn a_failed_file_is_named_once_under_human_lines() {
    let bad = "fixtures/bad/bad_magic.ply";
    let run = meshfix(&["check", bad, "--message-format", "human"]);
    expected_got!(1, code(&run), "{}", stderr(&run));
    let (out, err) = (stdout(&run), stderr(&run));
    expected_got!(1, out.lines().count(), "one line: {out}");
    expected_got!(1, out.matches("bad_magic.ply").count(), "the path once: {out}");
    assert!(!err.contains("bad_magic.ply"), "not again on standard error: {err}");
    // Under JSON, standard error is where a person sees it.
    let run = meshfix(&["check", bad]);
    assert!(stderr(&run).contains("bad_magic.ply"), "{}", stderr(&run));
}

/// The flow summary lists the output's volumes: the union of a pair of
/// interpenetrating cubes is embedded as written, so its signed and solid volumes
/// agree and it is not listed (the input's differ: the overlap is counted twice).
#[test]
fn the_flow_summary_shows_the_output_volumes() {
    let dir = tempdir();
    let out = dir.path().join("o").to_string_lossy().into_owned();
    let cubes = "fixtures/meshes/interpenetrating_cubes.obj";
    let check = meshfix(&["check", cubes]);
    assert!(stderr(&check).contains("signed volume"), "{}", stderr(&check));
    let flow = meshfix(&[
        "flow",
        "--until-embedded",
        cubes,
        "--out",
        &out,
        "--assemblies",
        "union",
    ]);
    let err = stderr(&flow);
    assert!(err.contains("1 file:"), "{err}");
    assert!(!err.contains("interpenetrating_cubes.obj: signed volume"), "{err}");
}
