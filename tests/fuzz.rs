//! Fuzzed inputs through `meshfix flow` (issue 27): meshes whose coordinates are
//! corrupted by huge or tiny factors still parse, and the flow must finish on them
//! within its work bounds, write no non-finite coordinate, and fail cleanly (a
//! `failed` entry, nothing written) when the output format cannot store a vertex.

use std::path::{Path, PathBuf};

use meshfix::io::{self, Format};
use meshfix::mesh::TriMesh;

use crate::expected_got;
use crate::util::*;

/// How a mutant's coordinates are corrupted.
#[derive(Clone, Copy, Debug)]
enum Mutation {
    /// Every coordinate times the factor.
    Scale(f64),
    /// One coordinate of every `k`-th vertex set to the value.
    Swap(usize, f64),
}

/// The mutations of the acceptance: scaled by 1e30, 1e36 and 1e-30; huge values
/// swapped in, up to single precision's largest (f32::MAX ≈ 3.4e38) and past it
/// (1e300, which only double precision holds).
const MUTATIONS: [(&str, Mutation); 7] = [
    ("scale1e30", Mutation::Scale(1e30)),
    ("scale1e36", Mutation::Scale(1e36)),
    ("scale1e-30", Mutation::Scale(1e-30)),
    ("swap1e36", Mutation::Swap(3, 1e36)),
    ("swapneg1e36", Mutation::Swap(5, -1e36)),
    ("swap3e38", Mutation::Swap(7, 3e38)),
    ("swap1e300", Mutation::Swap(4, 1e300)),
];

fn mutate(mesh: &TriMesh, m: Mutation) -> TriMesh {
    let mut out = mesh.clone();
    match m {
        Mutation::Scale(s) => {
            for p in &mut out.positions {
                *p = p.map(|c| c * s);
            }
        }
        Mutation::Swap(k, v) => {
            for (i, p) in out.positions.iter_mut().enumerate().step_by(k) {
                p[i % 3] = v;
            }
        }
    }
    out
}

/// `meshfix flow <args> <input> --out <out> --no-timings -q`: its report.
fn flow(input: &Path, out: &Path, args: &[&str]) -> Report {
    let mut all = vec!["flow", input.to_str().expect("utf-8 path")];
    all.extend_from_slice(args);
    all.extend_from_slice(&[
        "--out",
        out.to_str().expect("utf-8 path"),
        "--no-timings",
        "-q",
    ]);
    let o = meshfix(&all);
    assert!(
        code(&o) <= 1,
        "exit code {}: {}",
        code(&o),
        String::from_utf8_lossy(&o.stderr)
    );
    report(&o)
}

/// Checks one entry of a flow report whose outputs are `out/<stem>.stl`: it did not
/// time out; an ok entry's output reads back, every coordinate finite; a failed
/// entry wrote nothing. Returns whether the entry failed.
fn check_entry(f: &FileReport, out: &Path, input_dir: &Path) -> bool {
    let stem = Path::new(&f.path)
        .strip_prefix(input_dir)
        .unwrap_or(Path::new(&f.path))
        .with_extension("stl");
    let written: PathBuf = out.join(stem);
    if let Some(e) = &f.error {
        assert!(e.kind != "timeout", "{}: took over --timeout: {}", f.path, e.message);
    }
    match f.status.as_str() {
        "ok" => {
            let m = io::read(&written).unwrap_or_else(|e| {
                panic!("{}: its output does not read back: {}", f.path, e.message())
            });
            assert!(
                m.positions.iter().flatten().all(|c| c.is_finite()),
                "{}: a non-finite coordinate written",
                f.path
            );
            false
        }
        _ => {
            assert!(
                !written.exists(),
                "{}: failed, yet {} was written",
                f.path,
                written.display()
            );
            true
        }
    }
}

#[test]
fn mutants_of_the_fixtures_through_flow_never_write_a_non_finite_coordinate() {
    let d = tempdir();
    let inputs = d.path().join("mutants");
    std::fs::create_dir(&inputs).unwrap();
    let mut made = 0;
    let mut entries =
        std::fs::read_dir(fixture("meshes")).unwrap().flatten().collect::<Vec<_>>();
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        // Fixtures that are bad on purpose (no mesh to mutate) are skipped.
        let Ok(mesh) = io::read(&e.path()) else { continue };
        let name = e.path().file_stem().unwrap().to_string_lossy().into_owned();
        for (tag, m) in MUTATIONS {
            // PLY keeps double precision: the mutant is read back as made.
            let path = inputs.join(format!("{name}.{tag}.ply"));
            io::write(&path, &mutate(&mesh, m), Format::Ply).expect("write the mutant");
            made += 1;
        }
    }
    assert!(made >= 7 * 20, "only {made} mutants");
    let out = d.path().join("out");
    // STL, the format that cannot hold them all (f32); --timeout 10 must not trigger.
    let r =
        flow(&inputs, &out, &["--until-embedded", "--format", "stl", "--timeout", "10"]);
    expected_got!(made, r.files.len(), "one entry per mutant");
    let mut refused = 0;
    for f in &r.files {
        if check_entry(f, &out, &inputs) {
            let message =
                &f.error.as_ref().expect("a failed entry has its error").message;
            if message.contains("not written") {
                refused += 1;
                assert!(message.contains("PLY, OBJ and OFF"), "{message}");
            }
        }
    }
    // A mutant holding 1e300 has no STL: each such output is refused.
    assert!(refused >= r.files.iter().filter(|f| f.path.contains("swap1e300")).count());
    // And every file left in the output folder reads back finite.
    for e in std::fs::read_dir(&out).into_iter().flatten().flatten() {
        if e.path().extension().is_some_and(|x| x == "tmp") {
            panic!("a temporary file left: {}", e.path().display());
        }
        let m = io::read(&e.path()).expect("every output reads back");
        assert!(m.positions.iter().flatten().all(|c| c.is_finite()));
    }
}

#[test]
fn a_sphere_with_coordinates_spanning_1e36_flows_to_stl_within_its_bounds() {
    // Issue 27's case: a 7.7 k-face STL whose corrupted coordinates span 1e36 (it
    // still parses). Here a 7 680-face sphere, a few vertices pushed out by factors
    // up to 1e36, one vertex poked through so that the flow starts; as STL with one
    // vertex at 3e38 (single precision still holds it), and as PLY with one at 1e39
    // (only double precision does: its STL output must be refused).
    let d = tempdir();
    let (mut p, f) = uv_sphere([0.0; 3], 1.0, 96, 41);
    for (k, s) in [(17, 1e12), (901, 1e24), (2222, 1e36), (3000, -1e36)] {
        p[k] = p[k].map(|c| c * s);
    }
    p[640] = p[640].map(|c| -1.2 * c);
    let mut refused = 0;
    for (name, far, format) in
        [("spiky.stl", 3e38, Format::Stl), ("spiky.ply", 1e39, Format::Ply)]
    {
        let mut p = p.clone();
        p[1500][2] = far;
        let input = d.path().join(name);
        io::write(&input, &TriMesh::new(p, f.clone()), format).expect("a valid input");
        let out = d.path().join(format!("out-{}", format.extension()));
        // A deterministic work bound (40 steps per stiffness) and a time limit that
        // must not trigger.
        let args = [
            "--until-embedded",
            "--format",
            "stl",
            "--max-iters",
            "40",
            "--timeout",
            "10",
        ];
        let r = flow(&input, &out, &args);
        let entry = file(&r, name);
        if check_entry(entry, &out, d.path()) {
            let e = entry.error.as_ref().expect("its error");
            expected_got!("io", e.kind.as_str(), "{name}: {}", e.message);
            assert!(e.message.contains("not written: vertex"), "{}", e.message);
            refused += 1;
            // The flow cannot start on it (numerical failure: the input is kept), so
            // its 1e39 reaches the writer.
            assert!(name.ends_with(".ply"), "{name}: refused");
        }
        if let Some(fl) = &entry.flow {
            assert!(fl.attempts.iter().all(|a| a.iterations <= 40), "{:?}", fl.attempts);
        }
    }
    expected_got!(1, refused, "the PLY input's STL output is refused");
}

#[test]
fn non_finite_input_coordinates_are_refused_at_read() {
    let d = tempdir();
    let cases: [(&str, &[u8]); 4] = [
        ("inf.obj", b"v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n"),
        ("nan.off", b"OFF\n3 1 0\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n"),
        ("huge.obj", b"v 0 0 0\nv 1 0 0\nv 0 1e400 0\nf 1 2 3\n"),
        (
            "inf.stl",
            b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex -inf 0 0\n\
              vertex 0 1 0\nendloop\nendfacet\nendsolid t\n",
        ),
    ];
    for (name, bytes) in cases {
        let path = d.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let r = flow(&path, &d.path().join("out"), &[]);
        let f = file(&r, name);
        expected_got!("failed", f.status.as_str(), "{name}");
        let e = f.error.as_ref().expect("its error");
        expected_got!("invalid_mesh", e.kind.as_str(), "{name}: {}", e.message);
        assert!(e.message.contains("non-finite coordinate"), "{name}: {}", e.message);
    }
}
