//! Scene files (glTF 2.0, GLB, 3MF) through the batch: one entry per object, named
//! `FILE#OBJECT`; a scene that cannot be read is one `failed` entry.

use crate::expected_got;
use crate::util::*;

use std::path::Path;

/// The objects of the valid scene fixtures, with the facts their generators state
/// (fixtures/scenes/README.md): faces, and the bounding box in scene coordinates.
const OBJECTS: &[(&str, usize, [f64; 3], [f64; 3])] = &[
    ("two_boxes.glb#Body", 12, [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]),
    // Lid is the same mesh instanced by a node moved by (0, 2, 0).
    ("two_boxes.glb#Lid", 12, [0.0, 2.0, 0.0], [1.0, 3.0, 1.0]),
    ("box_external.gltf#Box", 12, [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]),
    ("sparse.gltf#Peak", 12, [0.0, 0.0, 0.0], [1.0, 1.0, 2.0]),
    ("two_parts.3mf#Base", 12, [0.0, 0.0, 0.0], [4.0, 4.0, 1.0]),
    ("two_parts.3mf#Peg", 12, [1.5, 1.5, 1.0], [2.5, 2.5, 3.0]),
    // (x, y, z) -> (10 - y, 20 + x, 30 + z) of the box [0,2]x[0,1]x[0,1].
    ("rotated_box.3mf#Box-7", 12, [9.0, 20.0, 30.0], [10.0, 22.0, 31.0]),
    ("production_path.3mf#Tet", 4, [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]),
    ("production_path.3mf#Peg", 12, [5.0, 0.0, 0.0], [6.0, 1.0, 1.0]),
    ("strip_fan.gltf#Strip", 2, [f64::NAN; 3], [f64::NAN; 3]),
    ("strip_fan.gltf#Fan", 3, [f64::NAN; 3], [f64::NAN; 3]),
];

#[test]
fn every_scene_object_is_its_own_entry() {
    let out = meshfix(&["check", "fixtures/scenes", "--no-timings", "-q"]);
    expected_got!(1, code(&out), "exit code (the bad scenes fail)");
    let r = report(&out);
    for &(name, faces, min, max) in OBJECTS {
        let f = file(&r, &format!("/{name}"));
        expected_got!("ok", f.status.as_str(), "{name}: status ({:?})", f.error);
        let object = name.split('#').nth(1).unwrap();
        expected_got!(Some(object), f.object.as_deref(), "{name}: object key");
        let input = f.input.as_ref().expect("stats");
        expected_got!(faces, input.faces, "{name}: faces");
        if !min[0].is_nan() {
            expected_got!(Bbox { min, max }, input.bbox, "{name}: bbox");
            expected_got!(true, input.closed, "{name}: closed");
            let si = input.self_intersections.expect("tested");
            expected_got!(0, si.pairs, "{name}: pairs");
        }
    }
    // Every object of a box is a unit of volume in its own coordinates, scaled by
    // its transform: the 3MF peg is z-scaled by 2.
    let peg = file(&r, "/two_parts.3mf#Peg").input.as_ref().unwrap();
    expected_got!(Some(2.0), peg.signed_volume, "Peg volume");
    let ok: Vec<_> = r.files.iter().filter(|f| f.status == "ok").collect();
    expected_got!(OBJECTS.len(), ok.len(), "ok entries are exactly the objects");
    for f in &r.files {
        if f.status == "ok" {
            assert!(f.path.contains('#'), "an object entry is FILE#OBJECT: {}", f.path);
        }
    }
}

#[test]
fn every_bad_scene_fails_cleanly_as_one_entry() {
    let out = meshfix(&["check", "fixtures/scenes/bad", "--no-timings", "-q"]);
    expected_got!(1, code(&out), "exit code");
    let r = report(&out);
    let exp = read_json(&fixture("scenes/expected.json"));
    let mut names: Vec<String> = std::fs::read_dir(fixture("scenes/bad"))
        .expect("bad scenes")
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| [".gltf", ".glb", ".3mf"].iter().any(|x| n.ends_with(x)))
        .collect();
    names.sort();
    assert!(names.len() >= 15, "the bad scenes are there: {names:?}");
    expected_got!(names.len(), r.files.len(), "one entry per bad scene");
    for name in &names {
        let f = file(&r, &format!("/{name}"));
        expected_got!("failed", f.status.as_str(), "{name}: status");
        expected_got!(None, f.object.as_deref(), "{name}: no object");
        let err = f.error.as_ref().expect("error");
        assert_ne!(err.kind, "internal", "{name}: a panic was caught: {}", err.message);
        assert!(err.message.contains(name.as_str()), "{name}: named: {}", err.message);
        if let Some(e) = exp["bad"].get(name.as_str()) {
            expected_got!(e["kind"].as_str().unwrap(), err.kind.as_str(), "{name}: kind");
            let word = e["message_contains"].as_str().unwrap();
            let why = reason(&f.path, &err.message);
            assert!(why.contains(word), "{name}: mentions '{word}': {}", err.message);
        }
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "no panic: {stderr}");
}

#[test]
fn scene_reports_are_byte_identical_across_job_counts() {
    let run =
        |j: &str| meshfix(&["check", "fixtures/scenes", "--no-timings", "-j", j]).stdout;
    let one = run("1");
    assert!(!one.is_empty());
    let two = run("2");
    expected_got!(String::from_utf8_lossy(&one), String::from_utf8_lossy(&two), "-j 2");
}

#[test]
fn a_flowed_scene_writes_one_mesh_per_object_beside_the_scene_name() {
    let dir = tempdir();
    let out_dir = dir.path().join("out");
    let out = meshfix(&[
        "flow",
        "--until-embedded",
        "fixtures/scenes/two_boxes.glb",
        "fixtures/scenes/two_parts.3mf",
        "--out",
        out_dir.to_str().unwrap(),
        "--no-timings",
        "-q",
    ]);
    expected_got!(0, code(&out), "exit code: {}", String::from_utf8_lossy(&out.stderr));
    let r = report(&out);
    expected_got!(4, r.files.len(), "four objects");
    for name in ["two_boxes.glb.Body", "two_boxes.glb.Lid", "two_parts.3mf.Base"] {
        let written = out_dir.join(format!("{name}.ply"));
        assert!(written.is_file(), "{} written", written.display());
        let entry = name.replacen(".glb.", ".glb#", 1).replacen(".3mf.", ".3mf#", 1);
        let f = file(&r, &format!("/{entry}"));
        let output = f.output.as_ref().expect("output stats");
        assert!(output.path.ends_with(&format!("{name}.ply")), "{}", output.path);
        expected_got!(
            "ply",
            output.format.as_str(),
            "{name}: a scene object is written as PLY"
        );
        // What was written reads back as the same object.
        let back = meshfix(&["check", written.to_str().unwrap(), "--no-timings"]);
        let back = report(&back);
        expected_got!(
            output.stats.faces,
            back.files[0].input.as_ref().unwrap().faces,
            "{name}: faces read back"
        );
    }
}

#[test]
fn an_external_buffer_is_read_only_inside_the_scene_folder() {
    let dir = tempdir();
    let inner = dir.path().join("inner");
    std::fs::create_dir(&inner).unwrap();
    // The buffer exists one folder up: the scene may not name it.
    std::fs::copy(fixture("scenes/box_external.bin"), dir.path().join("box.bin"))
        .unwrap();
    let gltf = std::fs::read_to_string(fixture("scenes/box_external.gltf")).unwrap();
    assert!(gltf.contains("\"box_external.bin\""));
    std::fs::write(
        inner.join("up.gltf"),
        gltf.replace("\"box_external.bin\"", "\"../box.bin\""),
    )
    .unwrap();
    std::fs::write(
        inner.join("missing.gltf"),
        gltf.replace("box_external.bin", "nope.bin"),
    )
    .unwrap();
    std::fs::write(inner.join("here.gltf"), &gltf).unwrap();
    std::fs::copy(fixture("scenes/box_external.bin"), inner.join("box_external.bin"))
        .unwrap();
    let out = meshfix(&["check", inner.to_str().unwrap(), "--no-timings", "-q"]);
    let r = report(&out);
    expected_got!("failed", file(&r, "/up.gltf").status.as_str(), "'..' refused");
    let missing = file(&r, "/missing.gltf");
    expected_got!("failed", missing.status.as_str(), "missing buffer");
    expected_got!("ok", file(&r, "/here.gltf#Box").status.as_str(), "beside the scene");
    assert!(!Path::new(&inner.join("nope.bin")).exists());
}

/// A dirty self-intersecting mesh with coordinates that f32 holds exactly (glTF
/// stores f32): two interpenetrating spheres, a third one left open, a zero-area
/// face on three distinct collinear vertices, a duplicate face and a repeated
/// vertex position.
fn dirty_soup() -> Soup {
    let mut p = Vec::new();
    let mut f = Vec::new();
    let mut add = |(sp, sf): Soup, skip: usize| {
        let base = p.len() as u32;
        p.extend(sp);
        f.extend(sf.into_iter().skip(skip).map(|t| t.map(|i| i + base)));
    };
    add(uv_sphere([0.0, 0.0, 0.0], 1.0, 16, 9), 0);
    add(uv_sphere([0.9, 0.3, 0.2], 0.8, 12, 7), 0);
    add(uv_sphere([4.0, 0.0, 0.0], 0.5, 10, 6), 3);
    let n = p.len() as u32;
    p.extend([[6.0, 0.0, 0.0], [7.0, 0.0, 0.0], [8.0, 0.0, 0.0], p[1]]);
    f.extend([[n, n + 1, n + 2], f[5], [n + 3, 2, 9]]);
    for v in &mut p {
        *v = v.map(|c| f64::from(c as f32));
    }
    (p, f)
}

fn write_ply(path: &Path, (p, f): &Soup) {
    use std::fmt::Write as _;
    let mut s = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty double x\nproperty double y\n\
         property double z\nelement face {}\nproperty list uchar int vertex_indices\n\
         end_header\n",
        p.len(),
        f.len()
    );
    for v in p {
        writeln!(s, "{} {} {}", v[0], v[1], v[2]).unwrap();
    }
    for t in f {
        writeln!(s, "3 {} {} {}", t[0], t[1], t[2]).unwrap();
    }
    std::fs::write(path, s).unwrap();
}

/// The glTF JSON of one node `Part` with one indexed triangle primitive, and its
/// binary buffer (f32 positions, then u32 indices); `uri` names an external buffer.
fn gltf_of((p, f): &Soup, uri: Option<&str>) -> (String, Vec<u8>) {
    let mut bin = Vec::new();
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for v in p {
        for k in 0..3 {
            let c = v[k] as f32;
            bin.extend(c.to_le_bytes());
            lo[k] = lo[k].min(c);
            hi[k] = hi[k].max(c);
        }
    }
    let positions = bin.len();
    for t in f {
        for i in t {
            bin.extend(i.to_le_bytes());
        }
    }
    let uri = uri.map(|u| format!(",\"uri\":\"{u}\"")).unwrap_or_default();
    let json = format!(
        "{{\"asset\":{{\"version\":\"2.0\"}},\"scene\":0,\"scenes\":[{{\"nodes\":[0]}}],\
         \"nodes\":[{{\"mesh\":0,\"name\":\"Part\"}}],\"meshes\":[{{\"primitives\":\
         [{{\"attributes\":{{\"POSITION\":0}},\"indices\":1}}]}}],\"accessors\":[\
         {{\"bufferView\":0,\"componentType\":5126,\"count\":{},\"type\":\"VEC3\",\
         \"min\":{lo:?},\"max\":{hi:?}}},{{\"bufferView\":1,\"componentType\":5125,\
         \"count\":{},\"type\":\"SCALAR\"}}],\"bufferViews\":[{{\"buffer\":0,\
         \"byteLength\":{positions}}},{{\"buffer\":0,\"byteOffset\":{positions},\
         \"byteLength\":{}}}],\"buffers\":[{{\"byteLength\":{}{uri}}}]}}",
        p.len(),
        3 * f.len(),
        bin.len() - positions,
        bin.len()
    );
    (json, bin)
}

fn write_glb(path: &Path, soup: &Soup) {
    let (json, mut bin) = gltf_of(soup, None);
    let mut json = json.into_bytes();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut glb = Vec::new();
    glb.extend(b"glTF");
    glb.extend(2u32.to_le_bytes());
    glb.extend((total as u32).to_le_bytes());
    glb.extend((json.len() as u32).to_le_bytes());
    glb.extend(b"JSON");
    glb.extend(json);
    glb.extend((bin.len() as u32).to_le_bytes());
    glb.extend(b"BIN\0");
    glb.extend(bin);
    std::fs::write(path, glb).unwrap();
}

fn write_3mf(path: &Path, (p, f): &Soup) {
    use std::fmt::Write as _;
    use std::io::Write as _;
    let mut model = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<model unit=\"millimeter\" \
         xmlns=\"http://schemas.microsoft.com/3dmanufacturing/core/2015/02\">\
         <resources><object id=\"1\" type=\"model\" name=\"Part\"><mesh><vertices>",
    );
    for v in p {
        write!(model, "<vertex x=\"{}\" y=\"{}\" z=\"{}\"/>", v[0], v[1], v[2]).unwrap();
    }
    model += "</vertices><triangles>";
    for t in f {
        write!(model, "<triangle v1=\"{}\" v2=\"{}\" v3=\"{}\"/>", t[0], t[1], t[2])
            .unwrap();
    }
    model += "</triangles></mesh></object></resources><build><item objectid=\"1\"/></build></model>";
    let rels = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Relationships \
        xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">\
        <Relationship Target=\"/3D/3dmodel.model\" Id=\"rel0\" \
        Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/></Relationships>";
    let types = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Types \
        xmlns=\"http://schemas.openxmlformats.org/package/2006/content-types\">\
        <Default Extension=\"rels\" ContentType=\"application/vnd.openxmlformats-package.relationships+xml\"/>\
        <Default Extension=\"model\" ContentType=\"application/vnd.ms-package.3dmanufacturing-3dmodel+xml\"/></Types>";
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored);
    for (name, data) in [
        ("[Content_Types].xml", types),
        ("_rels/.rels", rels),
        ("3D/3dmodel.model", &model),
    ] {
        zip.start_file(name, opts).unwrap();
        zip.write_all(data.as_bytes()).unwrap();
    }
    std::fs::write(path, zip.finish().unwrap().into_inner()).unwrap();
}

#[test]
fn a_scene_reports_what_the_same_mesh_as_ply_reports() {
    let dir = tempdir();
    let soup = dirty_soup();
    write_ply(&dir.path().join("m.ply"), &soup);
    write_glb(&dir.path().join("m.glb"), &soup);
    let (json, bin) = gltf_of(&soup, Some("m.bin"));
    std::fs::write(dir.path().join("m.gltf"), json).unwrap();
    std::fs::write(dir.path().join("m.bin"), bin).unwrap();
    write_3mf(&dir.path().join("m.3mf"), &soup);
    let out = meshfix(&["check", dir.path().to_str().unwrap(), "--no-timings"]);
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).expect("a report");
    let files = r["files"].as_array().unwrap();
    expected_got!(4, files.len(), "four entries");
    let input = |suffix: &str| {
        let f = files
            .iter()
            .find(|f| f["path"].as_str().unwrap().ends_with(suffix))
            .unwrap_or_else(|| panic!("no {suffix}"));
        expected_got!("ok", f["status"].as_str().unwrap(), "{suffix}: {}", f["error"]);
        f["input"].clone()
    };
    let ply = input("m.ply");
    // The source is dirty as meant: it intersects, between components too, is open,
    // has a zero-area face, a duplicate face and a repeated position.
    let si = &ply["self_intersections"];
    assert!(
        si["pairs"].as_u64().unwrap() > 0
            && si["between_components"].as_u64().unwrap() > 0
    );
    expected_got!(false, ply["closed"].as_bool().unwrap(), "open");
    for key in ["degenerate_faces", "duplicate_faces", "duplicate_vertices"] {
        assert!(ply[key].as_u64().unwrap() > 0, "{key}: {ply}");
    }
    for scene in ["m.glb#Part", "m.gltf#Part", "m.3mf#Part"] {
        expected_got!(ply, input(scene), "{scene}: the same statistics as the PLY");
    }
}
