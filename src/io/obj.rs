//! Wavefront OBJ reader (through `tobj`) and writer.
//!
//! `tobj` is used only through [`tobj::load_obj_buf`] with a material loader that
//! refuses every request without touching the file system: a mesh file must never make
//! meshfix open another file (`mtllib /dev/zero`, `mtllib /etc/passwd`), and materials
//! do not matter for geometry.
//!
//! `tobj` does not return the file's vertex list: it splits the file into a model per
//! `o`/`g` (and per `usemtl` change), and each model holds only the vertices its faces
//! use, renumbered in order of first use. We need the file's `v` lines in file order,
//! unreferenced ones included, with the file's indexing. So before handing the bytes to
//! `tobj` we (1) comment out `o`, `g`, `usemtl` and `l` lines (one model; polylines are
//! not faces, and `tobj` would triangulate an `l` with three or more points), and
//! (2) put a synthetic first face `f 1 2 … N` in front, using all N vertices in order.
//! `tobj` then numbers vertex `i` of the file as `i`, and the faces after the synthetic
//! one's triangles are the file's faces with the file's (0-based) indices. Positive face
//! indices are checked by `tobj` only when the model is exported, after every `v` line,
//! so the synthetic face is valid wherever the `v` lines are; negative (relative)
//! indices are resolved as the file has them.
//!
//! [`read_attributed`] also keeps the texture coordinates and normals: `tobj` renumbers
//! them by first use and fills a corner without one from the previous corner, so they
//! are read here instead, in one more pass over the lines: every `vt` and `vn` line in
//! file order and, per face corner (fan-triangulated as `tobj` does, `0 i i+1`), the
//! file's own indices. A written file then has the input's `vt`/`vn` lines and face
//! indices. The optional `w` of `vt` and the vertex colours of `v x y z r g b` are not
//! kept.
//!
//! `tobj` errors carry no line number, so on an error (and for a non-finite
//! coordinate, which `tobj` accepts) a cheap scan of the lines finds the offending one.
//! Messages number vertices and faces from 1, as OBJ itself does.

use std::io::Write;

use tobj::{LoadError, LoadOptions};

use super::text::{lines, non_finite, parse_f64, show, tokens};
use crate::error::FormatError;
use crate::geometry::is_finite_point;
use crate::mesh::{Attributes, Corners, TriMesh, NO_VALUE};

/// The first token of `line`.
fn keyword(line: &[u8]) -> &[u8] {
    tokens(line).next().unwrap_or_default()
}

/// Parses a whole OBJ file.
///
/// Returns the `v` lines in file order and the faces fan-triangulated (`f v`, `f v/vt`,
/// `f v//vn`, `f v/vt/vn`, negative indices relative to the vertices read so far); no
/// welding, unreferenced vertices kept. Points, lines, texture coordinates, normals and
/// materials are ignored ([`read_attributed`] keeps texture coordinates and normals).
pub fn read(bytes: &[u8]) -> Result<TriMesh, FormatError> {
    // OBJ is text: a NUL or another control byte means binary data (a mislabelled or
    // corrupt file), which would otherwise "parse" as an OBJ without faces. Bytes ≥ 0x80
    // are allowed: comments and names are often Latin-1.
    if let Some(at) = bytes
        .iter()
        .position(|&b| b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r' | 0x0b | 0x0c))
    {
        let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count() as u64;
        return Err(FormatError::parse(format!(
            "binary data (byte 0x{:02x}) in a text OBJ file: not an OBJ file, or corrupt",
            bytes[at]
        ))
        .at_line(line)
        .at_offset(at as u64));
    }
    // Pass 1: count the vertices, check the faces' arity, find the lines to hide.
    let mut nv = 0usize;
    let mut nf = 0usize;
    let mut hide = Vec::new();
    for (no, off, line) in lines(bytes) {
        let kw = keyword(line);
        match kw {
            b"v" => nv += 1,
            b"f" => {
                nf += 1;
                let n = tokens(line).count() - 1;
                if n < 3 {
                    return Err(FormatError::invalid(format!(
                        "face {nf} has {n} vertices (a face needs at least 3)"
                    ))
                    .at_line(no));
                }
            }
            b"o" | b"g" | b"usemtl" | b"l" => {
                let start =
                    line.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(0);
                hide.push(off + start);
            }
            _ => {}
        }
    }
    if nf == 0 {
        return Err(FormatError::invalid("the file has no faces ('f' lines)"));
    }
    if nv > u32::MAX as usize {
        return Err(FormatError::invalid(format!("too many vertices ({nv})")));
    }

    let synthetic = synthetic_face(nv);
    let mut feed = Vec::with_capacity(synthetic.len() + bytes.len());
    feed.extend_from_slice(&synthetic);
    feed.extend_from_slice(bytes);
    for off in hide {
        feed[synthetic.len() + off] = b'#';
    }

    let options = LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    // Refuse every material library: never open a file a mesh names.
    let refuse = |_: &std::path::Path| Err(LoadError::OpenFileFailed);
    let (models, _materials) = tobj::load_obj_buf(&mut &feed[..], &options, refuse)
        .map_err(|e| locate(bytes, &e))?;

    let synthetic_tris = if nv >= 3 { nv - 2 } else { 1 };
    let mut models = models.into_iter();
    let (Some(model), None) = (models.next(), models.next()) else {
        return Err(FormatError::parse("internal: tobj returned more than one model"));
    };
    let mesh = model.mesh;
    if mesh.positions.len() != 3 * nv || mesh.indices.len() < 3 * synthetic_tris {
        return Err(FormatError::parse(format!(
            "internal: tobj returned {} coordinates for {nv} vertices",
            mesh.positions.len()
        )));
    }
    let positions: Vec<[f64; 3]> =
        mesh.positions.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    if let Some(k) = positions.iter().position(|p| !is_finite_point(p)) {
        let e = non_finite(k + 1, positions[k]);
        return Err(match nth_line(bytes, b"v", k) {
            Some(no) => e.at_line(no),
            None => e,
        });
    }
    let faces = mesh.indices[3 * synthetic_tris..]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    Ok(TriMesh { positions, faces })
}

/// [`read`], with the texture coordinates and normals ([`Attributes::uv`],
/// [`Attributes::normals`]) per face corner, indexed as the file indexes them.
pub fn read_attributed(bytes: &[u8]) -> Result<(TriMesh, Attributes), FormatError> {
    let mesh = read(bytes)?;
    let attributes = corner_attributes(bytes, mesh.faces.len())?;
    Ok((mesh, attributes))
}

/// The `vt` and `vn` tables and every triangle's corner indices into them (see the
/// module docs); `nf` is the number of triangles [`read`] found.
fn corner_attributes(bytes: &[u8], nf: usize) -> Result<Attributes, FormatError> {
    let mut uv = Corners::<2>::default();
    let mut normals = Corners::<3>::default();
    let mut corners: Vec<[u32; 2]> = Vec::new();
    for (no, _, line) in lines(bytes) {
        let kw = keyword(line);
        if kw == b"vt" {
            let mut t = [0.0; 2];
            for (k, tok) in tokens(line).skip(1).take(2).enumerate() {
                t[k] = parse_f64(tok, || "'vt' line".to_owned())
                    .map_err(|e| e.at_line(no))?;
            }
            uv.values.push(t);
        } else if kw == b"vn" {
            let mut n = [0.0; 3];
            for (k, tok) in tokens(line).skip(1).take(3).enumerate() {
                n[k] = parse_f64(tok, || "'vn' line".to_owned())
                    .map_err(|e| e.at_line(no))?;
            }
            normals.values.push(n);
        } else if kw == b"f" {
            corners.clear();
            for corner in tokens(line).skip(1) {
                let mut parts = corner.split(|&b| b == b'/').skip(1);
                let t =
                    resolve(parts.next(), uv.values.len()).map_err(|e| e.at_line(no))?;
                let n = resolve(parts.next(), normals.values.len())
                    .map_err(|e| e.at_line(no))?;
                corners.push([t, n]);
            }
            for w in corners.get(1..).unwrap_or_default().windows(2) {
                let tri = [corners[0], w[0], w[1]];
                uv.corners.push(tri.map(|c| c[0]));
                normals.corners.push(tri.map(|c| c[1]));
            }
        }
    }
    if uv.corners.len() != nf {
        return Err(FormatError::parse(format!(
            "internal: {} triangles with texture coordinates for {nf} faces",
            uv.corners.len()
        )));
    }
    let fits = |c: &[[u32; 3]], n: usize| {
        c.iter().flatten().all(|&i| i == NO_VALUE || (i as usize) < n)
    };
    if !fits(&uv.corners, uv.values.len())
        || !fits(&normals.corners, normals.values.len())
    {
        return Err(FormatError::invalid(
            "a face refers to a texture coordinate or normal the file does not have",
        ));
    }
    Ok(Attributes {
        uv: (!uv.values.is_empty()).then_some(uv),
        normals: (!normals.values.is_empty()).then_some(normals),
        ..Attributes::default()
    })
}

/// A corner's `vt` or `vn` index (`part` of `v/vt/vn`), 0-based: a negative index is
/// relative to the `so_far` values read before the face; missing or empty is
/// [`NO_VALUE`].
fn resolve(part: Option<&[u8]>, so_far: usize) -> Result<u32, FormatError> {
    let Some(part) = part.filter(|p| !p.is_empty()) else { return Ok(NO_VALUE) };
    let x =
        std::str::from_utf8(part).ok().and_then(|s| s.parse::<i64>().ok()).ok_or_else(
            || FormatError::parse(format!("'{}' is not a valid index", show(part))),
        )?;
    let i = if x < 0 { so_far as i64 + x } else { x - 1 };
    u32::try_from(i)
        .ok()
        .filter(|&i| i != NO_VALUE)
        .ok_or_else(|| FormatError::invalid(format!("index {x} is out of range")))
}

/// The synthetic first face that makes `tobj` number the vertices as the file does.
/// With fewer than 3 vertices it repeats one (one triangle, dropped afterwards).
fn synthetic_face(nv: usize) -> Vec<u8> {
    use std::fmt::Write as _;
    let mut s = String::from("f");
    match nv {
        0 => return Vec::new(),
        1 => s.push_str(" 1 1 1"),
        2 => s.push_str(" 1 2 2"),
        _ => {
            for i in 1..=nv {
                let _ = write!(s, " {i}");
            }
        }
    }
    s.push('\n');
    s.into_bytes()
}

/// The line of the `k`-th (0-based) line whose keyword is `kw`.
fn nth_line(bytes: &[u8], kw: &[u8], k: usize) -> Option<u64> {
    lines(bytes).filter(|(_, _, l)| keyword(l) == kw).nth(k).map(|(no, _, _)| no)
}

/// Turns a `tobj` error into a located [`FormatError`], scanning for the line at fault.
fn locate(bytes: &[u8], e: &LoadError) -> FormatError {
    let found = match e {
        LoadError::ReadError => lines(bytes)
            .find(|(_, _, l)| std::str::from_utf8(l).is_err())
            .map(|(no, _, _)| (no, "the line is not valid UTF-8 text".to_owned())),
        LoadError::PositionParseError => bad_numbers(bytes, b"v", 3),
        LoadError::NormalParseError => bad_numbers(bytes, b"vn", 3),
        LoadError::TexcoordParseError => bad_numbers(bytes, b"vt", 2),
        LoadError::ScalingByZeroError => lines(bytes)
            .find(|(_, _, l)| {
                let t: Vec<&[u8]> = tokens(l).collect();
                t.first() == Some(&&b"v"[..])
                    && t.len() == 5
                    && parse_f64(t[4], String::new).is_ok_and(|w| w == 0.0)
            })
            .map(|(no, _, _)| (no, "vertex has weight w = 0".to_owned())),
        LoadError::ColorParseError => lines(bytes)
            .find(|(_, _, l)| {
                keyword(l) == b"v" && ![4, 5, 7].contains(&tokens(l).count())
            })
            .map(|(no, _, _)| {
                (no, "vertex line needs x y z, x y z w or x y z r g b".to_owned())
            }),
        LoadError::FaceParseError
        | LoadError::FaceVertexOutOfBounds
        | LoadError::FaceTexCoordOutOfBounds
        | LoadError::FaceNormalOutOfBounds => bad_face(bytes),
        LoadError::FaceColorOutOfBounds => Some((
            0,
            "some vertices have colours (x y z r g b) and others do not".to_owned(),
        )),
        _ => None,
    };
    let kind_invalid = matches!(
        e,
        LoadError::FaceVertexOutOfBounds
            | LoadError::FaceTexCoordOutOfBounds
            | LoadError::FaceNormalOutOfBounds
            | LoadError::ScalingByZeroError
    );
    let make = |msg: String| {
        if kind_invalid {
            FormatError::invalid(msg)
        } else {
            FormatError::parse(msg)
        }
    };
    match found {
        Some((0, msg)) => make(msg),
        Some((no, msg)) => make(msg).at_line(no),
        None => make(format!("OBJ: {e}")),
    }
}

/// The first `kw` line whose first `n` values are missing or not numbers.
fn bad_numbers(bytes: &[u8], kw: &[u8], n: usize) -> Option<(u64, String)> {
    lines(bytes).find_map(|(no, _, l)| {
        if keyword(l) != kw {
            return None;
        }
        let vals: Vec<&[u8]> = tokens(l).skip(1).take(n).collect();
        if vals.len() < n {
            return Some((no, format!("'{}' line needs {n} numbers", show(kw))));
        }
        vals.iter()
            .find_map(|t| parse_f64(t, || format!("'{}' line", show(kw))).err())
            .map(|e| (no, e.message))
    })
}

/// The first face with an unparsable or out-of-range index, resolving relative indices
/// as `tobj` does (against the counts read so far; positive ones against the totals).
fn bad_face(bytes: &[u8]) -> Option<(u64, String)> {
    let kinds: [&[u8]; 3] = [b"v", b"vt", b"vn"];
    let mut totals = [0i64; 3];
    for (_, _, l) in lines(bytes) {
        if let Some(i) = kinds.iter().position(|k| keyword(l) == *k) {
            totals[i] += 1;
        }
    }
    let names = ["vertex", "texture coordinate", "normal"];
    let plurals = ["vertices", "texture coordinates", "normals"];
    let mut so_far = [0i64; 3];
    let mut face = 0usize;
    for (no, _, l) in lines(bytes) {
        let kw = keyword(l);
        if let Some(i) = kinds.iter().position(|k| kw == *k) {
            so_far[i] += 1;
            continue;
        }
        if kw != b"f" {
            continue;
        }
        face += 1;
        for corner in tokens(l).skip(1) {
            let parts: Vec<&[u8]> = corner.split(|&b| b == b'/').collect();
            if parts.len() > 3 {
                return Some((
                    no,
                    format!("face {face}: '{}' is not v/vt/vn", show(corner)),
                ));
            }
            for (slot, part) in parts.iter().enumerate() {
                if part.is_empty() && slot > 0 {
                    continue;
                }
                let Some(x) =
                    std::str::from_utf8(part).ok().and_then(|s| s.parse::<i64>().ok())
                else {
                    return Some((
                        no,
                        format!("face {face}: '{}' is not a valid index", show(corner)),
                    ));
                };
                let resolved = if x < 0 { so_far[slot] + x + 1 } else { x };
                if resolved < 1 || resolved > totals[slot] {
                    return Some((
                        no,
                        format!(
                            "face {face} refers to {} {x} but the file has {} {}",
                            names[slot], totals[slot], plurals[slot]
                        ),
                    ));
                }
            }
        }
    }
    None
}

/// Writes `mesh` as OBJ: `v x y z` with full f64 precision (`{}` round-trips), then
/// `f a b c` with 1-based indices.
pub fn write<W: Write>(w: &mut W, mesh: &TriMesh) -> std::io::Result<()> {
    write_attributed(w, mesh, &Attributes::default())
}

/// Writes `mesh` as OBJ with its texture coordinates and normals: the `v` lines, then
/// every `vt u v` and `vn x y z` of the tables (full precision), then the faces, each
/// `a/t/n`, `a/t`, `a//n` or `a` by which of them all three of its corners have.
/// Colours are not written (OBJ has no standard place for them).
///
/// Fails with `InvalidInput` when `attributes` does not fit `mesh`
/// ([`Attributes::fits`]).
pub fn write_attributed<W: Write>(
    w: &mut W,
    mesh: &TriMesh,
    attributes: &Attributes,
) -> std::io::Result<()> {
    if !attributes.fits(mesh.faces.len()) {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the attributes do not fit the mesh's faces",
        ));
    }
    writeln!(w, "# written by meshfix")?;
    for [x, y, z] in &mesh.positions {
        writeln!(w, "v {x} {y} {z}")?;
    }
    let uv = attributes.uv.as_ref();
    let normals = attributes.normals.as_ref();
    for [u, v] in uv.map_or(&[][..], |c| &c.values[..]) {
        writeln!(w, "vt {u} {v}")?;
    }
    for [x, y, z] in normals.map_or(&[][..], |c| &c.values[..]) {
        writeln!(w, "vn {x} {y} {z}")?;
    }
    for (f, face) in mesh.faces.iter().enumerate() {
        let t = uv.filter(|c| c.face_has(f)).map(|c| c.corners[f]);
        let n = normals.filter(|c| c.face_has(f)).map(|c| c.corners[f]);
        w.write_all(b"f")?;
        for k in 0..3 {
            let a = face[k] + 1;
            match (t, n) {
                (Some(t), Some(n)) => write!(w, " {a}/{}/{}", t[k] + 1, n[k] + 1)?,
                (Some(t), None) => write!(w, " {a}/{}", t[k] + 1)?,
                (None, Some(n)) => write!(w, " {a}//{}", n[k] + 1)?,
                (None, None) => write!(w, " {a}")?,
            }
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;
    use crate::io::test_util::{assert_robust, assert_usable};

    const QUADS: &[u8] = b"# two groups\nmtllib cube.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
        vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\no first\nusemtl red\nf 1/1/1 2/2/1 3/3/1 4/1/1\n\
        v 5 5 5\ng second\nusemtl blue\nv 0 0 1\nf 1//1 2//1 6//1\nf -3 -2 -1\nl 1 2 3\n";

    fn err(bytes: &[u8]) -> FormatError {
        read(bytes).expect_err("must be an error")
    }

    #[test]
    fn keeps_file_order_and_indexing_across_groups() {
        let m = read(QUADS).expect("valid");
        assert_eq!(
            m.positions,
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
                [5.0, 5.0, 5.0],
                [0.0, 0.0, 1.0]
            ]
        );
        // Quad fanned, `v//vn`, relative indices; vertex 5 is unreferenced but kept;
        // the `l` polyline is not a face.
        assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3], [0, 1, 5], [3, 4, 5]]);
        assert_usable(&m);
    }

    #[test]
    fn tiny_vertex_counts_and_crlf() {
        let m = read(b"v 0 0 0\r\nv 1 0 0\r\nf 1 2 2\r\n").expect("valid");
        assert_eq!((m.positions.len(), m.faces), (2, vec![[0, 1, 1]]));
        let m = read(b"v 0 0 0\nf 1 1 1\n").expect("valid");
        assert_eq!(m.faces, vec![[0, 0, 0]]);
        let m = read(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("valid");
        assert_eq!(m.faces, vec![[0, 1, 2]]);
    }

    #[test]
    fn full_precision_and_weights() {
        let m =
            read(b"v 0.1 1e-300 -2.5e10\nv 2 4 6 2\nv 0 1 0\nf 1 2 3\n").expect("valid");
        assert_eq!(m.positions[0], [0.1, 1e-300, -2.5e10]);
        assert_eq!(m.positions[1], [1.0, 2.0, 3.0]);
    }

    #[test]
    fn never_opens_material_files() {
        for lib in
            ["/etc/passwd", "/dev/zero", "../../../../etc/shadow", "nonexistent.mtl"]
        {
            let src =
                format!("mtllib {lib}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n");
            let m = read(src.as_bytes()).expect("geometry loads");
            assert_eq!(m.faces.len(), 1);
        }
    }

    #[test]
    fn errors_with_lines() {
        let e = err(b"");
        assert_eq!(e.kind, ErrorKind::InvalidMesh);
        let e = err(b"v 0 0 0\nv 1 0 0\nv 0 1 0\n");
        assert!(e.message.contains("no faces"), "{e}");
        let e = err(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
        assert_eq!(e.kind, ErrorKind::InvalidMesh);
        assert_eq!(e.message, "face 1 refers to vertex 4 but the file has 3 vertices");
        assert_eq!(e.line, Some(4));
        let e = err(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 0\n");
        assert!(e.message.contains("face 2 refers to vertex 0"), "{e}");
        assert_eq!(e.line, Some(5));
        let e = err(b"v 0 0 0\nv 1 0 0\nf -3 1 2\nv 0 1 0\n");
        assert!(e.message.contains("refers to vertex -3"), "{e}");
        assert_eq!(e.line, Some(3));
        let e = err(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/5 2 3\nvt 0 0\n");
        assert!(e.message.contains("texture coordinate 5"), "{e}");
        let e = err(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n");
        assert_eq!(e.message, "face 1 has 2 vertices (a face needs at least 3)");
        assert_eq!(e.line, Some(4));
        let e = err(b"v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n");
        assert_eq!(e.kind, ErrorKind::Parse);
        assert!(e.message.contains("'zero' is not a number"), "{e}");
        assert_eq!(e.line, Some(2));
        let e = err(b"v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n");
        assert_eq!(e.line, Some(2));
        let e = err(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n");
        assert!(e.message.contains("'x' is not a valid index"), "{e}");
        assert_eq!(e.line, Some(4));
        let e = err(b"v 0 0 0\nv 1 0 0 0\nv 0 1 0\nf 1 2 3\n");
        assert_eq!(e.line, Some(2));
        let e = err(b"v 0 0 0\n\xff\xfe\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        assert!(e.message.contains("UTF-8"), "{e}");
        assert_eq!(e.line, Some(2));
    }

    #[test]
    fn non_finite_coordinates() {
        let e = err(b"v 0 0 0\n# c\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n");
        assert_eq!(e.kind, ErrorKind::InvalidMesh);
        assert_eq!(e.message, "vertex 2 has a non-finite coordinate (inf)");
        assert_eq!(e.line, Some(3));
        let e = err(b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n");
        assert_eq!(e.line, Some(3));
    }

    #[test]
    fn garbage_never_panics() {
        assert_robust(read, QUADS);
        assert_robust(
            read,
            b"v 1 2 3\nv 4 5 6\nv 7 8 9 1\nvn 0 0 1\nf 1//1 -2//1 3//1\n",
        );
    }

    #[test]
    fn round_trip() {
        crate::io::test_util::assert_bit_exact(write, read);
    }

    #[test]
    fn keeps_texture_coordinates_and_normals_per_corner() {
        let (m, a) = read_attributed(QUADS).expect("valid");
        assert_eq!(m, read(QUADS).expect("valid"));
        let n = NO_VALUE;
        let uv = a.uv.expect("uv");
        assert_eq!(uv.values, vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]);
        // The quad fanned as its positions are; `v//vn` and `v` faces have no uv.
        assert_eq!(uv.corners, vec![[0, 1, 2], [0, 2, 0], [n; 3], [n; 3]]);
        let normals = a.normals.expect("normals");
        assert_eq!(normals.values, vec![[0.0, 0.0, 1.0]]);
        assert_eq!(normals.corners, vec![[0; 3], [0; 3], [0; 3], [n; 3]]);
        assert!(a.colors.is_none());
        let (_, none) = read_attributed(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert!(none.is_empty());
    }

    #[test]
    fn attributes_round_trip_with_the_file_indices() {
        let src = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0.1 0.2\nvt 0.3 0.4\n\
            vt 0.5 0.6\nvt 0.7 0.8 0.9\nvn 0 0 1\nf 1/-4/1 2/-3/1 3/-2/1\nf 2/4 4/4 3/3\n\
            f 1//1 3//1 4//1\n";
        let (m, a) = read_attributed(src).expect("valid");
        let mut buf = Vec::new();
        write_attributed(&mut buf, &m, &a).expect("write");
        let text = String::from_utf8(buf.clone()).unwrap();
        assert!(
            text.contains("f 1/1/1 2/2/1 3/3/1\nf 2/4 4/4 3/3\nf 1//1 3//1 4//1\n"),
            "{text}"
        );
        assert_eq!(read_attributed(&buf).expect("read back"), (m.clone(), a));
        // Attributes that do not fit the faces are refused, not written wrongly.
        let bad = Attributes {
            uv: Some(Corners { values: vec![[0.0; 2]], corners: vec![[0, 0, 1]; 3] }),
            ..Attributes::default()
        };
        assert!(write_attributed(&mut Vec::new(), &m, &bad).is_err());
    }

    #[test]
    fn attributed_garbage_never_panics() {
        assert_robust(|b| read_attributed(b).map(|(m, _)| m), QUADS);
    }
}
