//! PLY reader (ASCII, binary little- and big-endian) and writers.
//!
//! The header and the element records are parsed by `ply-rs-bw`, through its typed
//! [`PropertyAccess`] route (one small struct per element kind, read one record at a
//! time and converted at once) rather than its `DefaultElement`, a map per record. We
//! stream records with `read_*_element` instead of collecting a `Vec` per element, so
//! nothing is sized by the header's counts: those are checked against the bytes that
//! follow the header first (`count × smallest record ≤ remaining bytes`).
//!
//! Accepted: `x y z` of any scalar type; faces in an element `face` with a list named
//! `vertex_indices` or `vertex_index` of any integer type (fan-triangulated), triangle
//! strips in an element `tristrips` (as `common-3d-test-models/igea.ply` has; `-1`
//! restarts a strip); every other property and element is ignored, but for the
//! vertex normals, texture coordinates and colours that [`read_attributed`] keeps
//! (and [`write_attributed`] writes back, splitting a welded vertex whose corners
//! disagree). `ply-rs-bw` does not range-check indices, so we do.

use std::io::Write;

use ply_rs_bw::parser::{ParseError, Parser, Reader};
use ply_rs_bw::ply::{
    BeginList, ElementDef, Encoding, Header, PropertyAccess, PropertyAccessResult,
    PropertyType, ScalarType,
};

use super::text::{lines, non_finite};
use crate::error::FormatError;
use crate::mesh::{Attributes, ColorType, Colors, Corners, TriMesh, NO_VALUE};

/// A `vertex` record: x y z, then the attributes [`read_attributed`] keeps (nx ny nz,
/// a texture coordinate pair, red green blue alpha); other properties are ignored.
struct Vertex([f64; 12]);

/// The texture coordinate property pairs read, in order of preference.
const UV_NAMES: [[&str; 2]; 4] =
    [["u", "v"], ["s", "t"], ["texture_u", "texture_v"], ["texture_s", "texture_t"]];

impl Vertex {
    fn set(&mut self, name: &str, v: f64) -> PropertyAccessResult {
        let i = match name {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            "nx" => 3,
            "ny" => 4,
            "nz" => 5,
            "u" | "s" | "texture_u" | "texture_s" => 6,
            "v" | "t" | "texture_v" | "texture_t" => 7,
            "red" => 8,
            "green" => 9,
            "blue" => 10,
            "alpha" => 11,
            _ => return PropertyAccessResult::Ignored,
        };
        self.0[i] = v;
        PropertyAccessResult::Set
    }
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex([0.0; 12])
    }
    fn set_char(&mut self, name: &str, v: i8) -> PropertyAccessResult {
        self.set(name, v.into())
    }
    fn set_uchar(&mut self, name: &str, v: u8) -> PropertyAccessResult {
        self.set(name, v.into())
    }
    fn set_short(&mut self, name: &str, v: i16) -> PropertyAccessResult {
        self.set(name, v.into())
    }
    fn set_ushort(&mut self, name: &str, v: u16) -> PropertyAccessResult {
        self.set(name, v.into())
    }
    fn set_int(&mut self, name: &str, v: i32) -> PropertyAccessResult {
        self.set(name, v.into())
    }
    fn set_uint(&mut self, name: &str, v: u32) -> PropertyAccessResult {
        self.set(name, v.into())
    }
    fn set_float(&mut self, name: &str, v: f32) -> PropertyAccessResult {
        self.set(name, v.into())
    }
    fn set_double(&mut self, name: &str, v: f64) -> PropertyAccessResult {
        self.set(name, v)
    }
}

/// A `face` or `tristrips` record: only the vertex index list is kept. `int` and
/// `uint` lists (nearly all files) are filled in place; the narrower types are widened.
#[derive(Default)]
struct Face {
    ints: Vec<i32>,
    uints: Vec<u32>,
}

fn is_index_list(name: &str) -> bool {
    name == "vertex_indices" || name == "vertex_index"
}

impl Face {
    fn widen<T: Into<i32>>(&mut self, name: &str, v: Vec<T>) -> PropertyAccessResult {
        if !is_index_list(name) {
            return PropertyAccessResult::Ignored;
        }
        self.ints = v.into_iter().map(Into::into).collect();
        PropertyAccessResult::Set
    }

    /// The indices, in order, as i64.
    fn indices(&self) -> impl Iterator<Item = i64> + '_ {
        let ints = self.ints.iter().map(|&i| i64::from(i));
        ints.chain(self.uints.iter().map(|&u| i64::from(u)))
    }

    fn len(&self) -> usize {
        self.ints.len() + self.uints.len()
    }
}

impl PropertyAccess for Face {
    fn new() -> Self {
        Face::default()
    }
    fn begin_list_int(&mut self, name: &str, _len: usize) -> BeginList<'_, i32> {
        if is_index_list(name) {
            BeginList::Fill(&mut self.ints)
        } else {
            BeginList::UseSetter
        }
    }
    fn begin_list_uint(&mut self, name: &str, _len: usize) -> BeginList<'_, u32> {
        if is_index_list(name) {
            BeginList::Fill(&mut self.uints)
        } else {
            BeginList::UseSetter
        }
    }
    fn set_list_char(&mut self, name: &str, v: Vec<i8>) -> PropertyAccessResult {
        self.widen(name, v)
    }
    fn set_list_uchar(&mut self, name: &str, v: Vec<u8>) -> PropertyAccessResult {
        self.widen(name, v)
    }
    fn set_list_short(&mut self, name: &str, v: Vec<i16>) -> PropertyAccessResult {
        self.widen(name, v)
    }
    fn set_list_ushort(&mut self, name: &str, v: Vec<u16>) -> PropertyAccessResult {
        self.widen(name, v)
    }
    fn set_list_float(&mut self, name: &str, _: Vec<f32>) -> PropertyAccessResult {
        if is_index_list(name) {
            PropertyAccessResult::UnsupportedType
        } else {
            PropertyAccessResult::Ignored
        }
    }
    fn set_list_double(&mut self, name: &str, _: Vec<f64>) -> PropertyAccessResult {
        if is_index_list(name) {
            PropertyAccessResult::UnsupportedType
        } else {
            PropertyAccessResult::Ignored
        }
    }
}

/// A record of an element we do not use; every property is dropped.
struct Ignored;

impl PropertyAccess for Ignored {
    fn new() -> Self {
        Ignored
    }
}

/// Size in bytes of a binary scalar.
fn scalar_size(t: &ScalarType) -> u128 {
    match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

/// The fewest bytes one record of `e` can take: binary, the scalars and the list counts
/// (an empty list); ASCII, one character and one separator per property. At least 1,
/// so that even a record without properties bounds the count by the file size.
fn min_record_bytes(e: &ElementDef, encoding: Encoding) -> u128 {
    let bytes: u128 = e
        .properties
        .values()
        .map(|p| match (&p.data_type, encoding) {
            (_, Encoding::Ascii) => 2,
            (PropertyType::Scalar(t), _) => scalar_size(t),
            (PropertyType::List(count, _), _) => scalar_size(count),
        })
        .sum();
    bytes.max(1)
}

/// A `ply-rs-bw` error as one line of text.
fn describe(e: &ParseError) -> String {
    let s = e.to_string();
    let s = match e.line() {
        Some(l) => s.strip_prefix(&format!("Line {l}: ")).unwrap_or(&s).to_owned(),
        None => s,
    };
    let s = s.replace("\n\t", "; ").replace('\n', " ");
    // ply-rs-bw's grammar errors embed a debug dump of the parser state after the
    // offending text; the text itself is what a user can act on.
    if let Some(start) = s.find("String: '") {
        let rest = &s[start + 9..];
        if let Some(end) = rest.find("'; Error") {
            return format!(
                "cannot parse '{}'",
                super::text::show(rest[..end].trim().as_bytes())
            );
        }
    }
    s
}

/// Where the body reader is, to locate errors: a byte offset for binary files, a
/// line for ASCII ones.
enum Body<'a> {
    Binary { rest: &'a [u8], big_endian: bool, total: usize },
    Ascii { lines: Box<dyn Iterator<Item = (u64, usize, &'a [u8])> + 'a>, last_line: u64 },
}

impl<'a> Body<'a> {
    /// Reads the next record of `def` as `E`; `k` and `nk` for messages.
    fn record<E: PropertyAccess>(
        &mut self,
        parser: &Parser<E>,
        def: &ElementDef,
        k: usize,
    ) -> Result<E, FormatError> {
        let truncated = || {
            FormatError::parse(format!(
                "the file ends inside '{}' element {k} of {} (truncated?)",
                def.name, def.count
            ))
        };
        match self {
            Body::Binary { rest, big_endian, total } => {
                let offset = (*total - rest.len()) as u64;
                let r = if *big_endian {
                    parser.read_big_endian_element(rest, def)
                } else {
                    parser.read_little_endian_element(rest, def)
                };
                r.map_err(|e| {
                    if e.kind() == std::io::ErrorKind::UnexpectedEof {
                        truncated()
                    } else {
                        FormatError::parse(format!(
                            "'{}' element {k}: {}",
                            def.name,
                            describe(&e)
                        ))
                    }
                    .at_offset(offset)
                })
            }
            Body::Ascii { lines, last_line } => {
                let Some((no, _, line)) = lines.next() else {
                    return Err(truncated().at_line(*last_line));
                };
                *last_line = no;
                let bad = |msg: String| FormatError::parse(msg).at_line(no);
                let line = std::str::from_utf8(line).map_err(|_| {
                    bad(format!("'{}' element {k} is not text", def.name))
                })?;
                parser.read_ascii_element(line, def).map_err(|e| {
                    // ply-rs-bw's grammar has no nan/inf tokens: say what is wrong.
                    if let Some(t) = line
                        .split_ascii_whitespace()
                        .find(|t| t.parse::<f64>().is_ok_and(|x| !x.is_finite()))
                    {
                        return FormatError::invalid(format!(
                            "'{}' element {k} has a non-finite value ({t})",
                            def.name
                        ))
                        .at_line(no);
                    }
                    bad(format!("'{}' element {k}: {}", def.name, describe(&e)))
                })
            }
        }
    }

    /// Locates an error found in the record that was just read.
    fn locate(&self, e: FormatError, record_offset: u64) -> FormatError {
        match self {
            Body::Binary { .. } => e.at_offset(record_offset),
            Body::Ascii { last_line, .. } => e.at_line(*last_line),
        }
    }

    fn offset(&self) -> u64 {
        match self {
            Body::Binary { rest, total, .. } => (*total - rest.len()) as u64,
            Body::Ascii { .. } => 0,
        }
    }
}

/// Parses the header with `ply-rs-bw`, returning it and the body bytes.
fn read_header(bytes: &[u8]) -> Result<(Header, &[u8]), FormatError> {
    if !bytes.starts_with(b"ply") {
        return Err(FormatError::parse("not a PLY file (it does not start with 'ply')")
            .at_line(1));
    }
    let mut reader = Reader::new(bytes);
    let header = Parser::<Ignored>::new().read_header(&mut reader).map_err(|e| {
        let err = FormatError::parse(format!("bad PLY header: {}", describe(&e)));
        match e.line() {
            Some(l) => err.at_line(l as u64),
            None => err,
        }
    })?;
    Ok((header, reader.into_inner()))
}

/// Parses a whole PLY file (ASCII or binary).
///
/// Returns the `vertex` element's x y z in file order and the faces (polygons
/// fan-triangulated, strips decoded); no welding, unreferenced vertices kept.
pub fn read(bytes: &[u8]) -> Result<TriMesh, FormatError> {
    read_inner(bytes, false).map(|(m, _)| m)
}

/// [`read`], with the per-vertex normals (`nx ny nz`), texture coordinates (the first
/// of `u v`, `s t`, `texture_u texture_v`, `texture_s texture_t` the vertex element
/// has) and colours (`red green blue`, `alpha` if present) as [`Attributes`]: each a
/// table of the file's vertices, each face corner indexing its vertex's row.
pub fn read_attributed(bytes: &[u8]) -> Result<(TriMesh, Attributes), FormatError> {
    read_inner(bytes, true)
}

/// Which attributes a vertex element has.
#[derive(Clone, Copy, Default)]
struct Layout {
    /// `nx ny nz`.
    normals: bool,
    /// The texture coordinates' property names.
    uv: Option<[&'static str; 2]>,
    /// The colours' type, and whether there is an alpha channel.
    colors: Option<(ColorType, bool)>,
}

/// The [`Layout`] of the vertex element `vdef`.
fn attribute_layout(vdef: &ElementDef) -> Layout {
    let scalar = |n: &str| match vdef.properties.get(n).map(|p| &p.data_type) {
        Some(PropertyType::Scalar(t)) => Some(t.clone()),
        _ => None,
    };
    let normals = ["nx", "ny", "nz"].iter().all(|n| scalar(n).is_some());
    let uv = UV_NAMES.into_iter().find(|pair| pair.iter().all(|n| scalar(n).is_some()));
    let colors = match (scalar("red"), scalar("green"), scalar("blue")) {
        (Some(t), Some(_), Some(_)) => {
            let kind = match t {
                ScalarType::Float | ScalarType::Double => ColorType::Float,
                _ => ColorType::UChar,
            };
            Some((kind, scalar("alpha").is_some()))
        }
        _ => None,
    };
    Layout { normals, uv, colors }
}

fn read_inner(bytes: &[u8], keep: bool) -> Result<(TriMesh, Attributes), FormatError> {
    let (header, body_bytes) = read_header(bytes)?;
    let encoding = header.encoding;
    let header_len = bytes.len() - body_bytes.len();
    let header_lines = bytes[..header_len].iter().filter(|&&b| b == b'\n').count() as u64;

    // Every claimed count against the bytes that remain, before anything is allocated.
    let mut needed: u128 = 0;
    for e in header.elements.values() {
        needed += e.count as u128 * min_record_bytes(e, encoding);
    }
    let slack = u128::from(encoding == Encoding::Ascii);
    if needed > body_bytes.len() as u128 + slack {
        let claims: Vec<String> = header
            .elements
            .values()
            .map(|e| format!("{} '{}'", e.count, e.name))
            .collect();
        return Err(FormatError::parse(format!(
            "the header claims {} elements (at least {needed} bytes) but only {} bytes \
             follow the header",
            claims.join(" and "),
            body_bytes.len()
        ))
        .at_offset(header_len as u64));
    }

    let vdef = header
        .elements
        .get("vertex")
        .ok_or_else(|| FormatError::invalid("the PLY file has no 'vertex' element"))?;
    for axis in ["x", "y", "z"] {
        match vdef.properties.get(axis).map(|p| &p.data_type) {
            Some(PropertyType::Scalar(_)) => {}
            Some(PropertyType::List(..)) => {
                return Err(FormatError::invalid(format!(
                    "vertex property '{axis}' is a list, not a number"
                )));
            }
            None => {
                return Err(FormatError::invalid(format!(
                    "the 'vertex' element has no '{axis}' property"
                )));
            }
        }
    }
    let layout = if keep { attribute_layout(vdef) } else { Layout::default() };
    let Layout { normals: has_normals, uv: uv_names, colors: color_layout } = layout;
    let (mut normals, mut uvs, mut colors) = (Vec::new(), Vec::new(), Vec::new());
    let nv = vdef.count;
    if nv > u32::MAX as usize {
        return Err(FormatError::invalid(format!("too many vertices ({nv})")));
    }
    let face_elements = ["face", "tristrips"];
    let has_faces = header.elements.values().any(|e| {
        face_elements.contains(&e.name.as_str())
            && e.properties.keys().any(|k| is_index_list(k))
    });
    if !has_faces {
        return Err(FormatError::invalid(
            "the PLY file has no 'face' element with a 'vertex_indices' list",
        ));
    }

    let mut body = match encoding {
        Encoding::Ascii => Body::Ascii {
            lines: Box::new(
                lines(body_bytes)
                    .map(move |(n, off, l)| (n + header_lines, off + header_len, l)),
            ),
            last_line: header_lines,
        },
        Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => Body::Binary {
            rest: body_bytes,
            big_endian: encoding == Encoding::BinaryBigEndian,
            total: bytes.len(),
        },
    };

    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    let vparser = Parser::<Vertex>::new();
    let fparser = Parser::<Face>::new();
    let iparser = Parser::<Ignored>::new();
    let mut poly: Vec<u32> = Vec::new();
    for def in header.elements.values() {
        let is_faces = face_elements.contains(&def.name.as_str())
            && def.properties.keys().any(|k| is_index_list(k));
        if def.name == "vertex" {
            positions.reserve_exact(def.count);
            for k in 0..def.count {
                let at = body.offset();
                let Vertex(r) = body.record(&vparser, def, k)?;
                let p = [r[0], r[1], r[2]];
                if !crate::geometry::is_finite_point(&p) {
                    return Err(body.locate(non_finite(k, p), at));
                }
                positions.push(p);
                if has_normals {
                    normals.push([r[3], r[4], r[5]]);
                }
                if uv_names.is_some() {
                    uvs.push([r[6], r[7]]);
                }
                if let Some((kind, alpha)) = color_layout {
                    let opaque = if kind == ColorType::UChar { 255.0 } else { 1.0 };
                    colors.push([r[8], r[9], r[10], if alpha { r[11] } else { opaque }]);
                }
            }
        } else if is_faces {
            let strips = def.name == "tristrips";
            // A polygon adds at least one triangle; a strip record can hold many.
            if !strips {
                faces.reserve(def.count);
            }
            for k in 0..def.count {
                let at = body.offset();
                let face = body.record(&fparser, def, k)?;
                poly.clear();
                for v in face.indices() {
                    // `-1` ends a strip; in a `uint` list it reads as `u32::MAX`.
                    if strips && (v == -1 || v == i64::from(u32::MAX)) {
                        decode_strip(&poly, &mut faces);
                        poly.clear();
                        continue;
                    }
                    if v < 0 || v >= nv as i64 {
                        let what = if strips { "triangle strip" } else { "face" };
                        return Err(body.locate(
                            FormatError::invalid(format!(
                                "{what} {k} refers to vertex {v} but the file has {nv} vertices"
                            )),
                            at,
                        ));
                    }
                    poly.push(v as u32);
                }
                if strips {
                    decode_strip(&poly, &mut faces);
                } else if face.len() < 3 {
                    return Err(body.locate(
                        FormatError::invalid(format!(
                            "face {k} has {} vertices (a face needs at least 3)",
                            face.len()
                        )),
                        at,
                    ));
                } else {
                    for w in poly[1..].windows(2) {
                        faces.push([poly[0], w[0], w[1]]);
                    }
                }
            }
        } else {
            for k in 0..def.count {
                body.record(&iparser, def, k)?;
            }
        }
    }
    if faces.is_empty() {
        return Err(FormatError::invalid("the file has no faces"));
    }
    let attributes = Attributes {
        normals: has_normals.then(|| per_vertex(normals, &faces)),
        uv: uv_names.map(|_| per_vertex(uvs, &faces)),
        colors: color_layout.map(|(kind, alpha)| Colors {
            table: per_vertex(colors, &faces),
            kind,
            alpha,
        }),
        uv_names,
    };
    Ok((TriMesh { positions, faces }, attributes))
}

/// Per-vertex values as per-corner ones: each corner indexes its vertex's row.
fn per_vertex<const N: usize>(values: Vec<[f64; N]>, faces: &[[u32; 3]]) -> Corners<N> {
    Corners { values, corners: faces.to_vec() }
}

/// Appends the triangles of strip `s`: `(s[i], s[i+1], s[i+2])`, every other one
/// flipped to keep the orientation. Triangles with a repeated index are the zero-area
/// "stitches" strip makers use to join strips, not faces, and are skipped.
fn decode_strip(s: &[u32], faces: &mut Vec<[u32; 3]>) {
    for (i, w) in s.windows(3).enumerate() {
        let t = if i % 2 == 0 { [w[0], w[1], w[2]] } else { [w[1], w[0], w[2]] };
        if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
            faces.push(t);
        }
    }
}

/// Whether vertex indices must be written as `uint` (more than `i32::MAX` vertices).
fn index_type(mesh: &TriMesh) -> &'static str {
    if mesh.positions.len() > i32::MAX as usize {
        "uint"
    } else {
        "int"
    }
}

fn write_header<W: Write>(
    w: &mut W,
    mesh: &TriMesh,
    format: &str,
    colors: bool,
) -> std::io::Result<()> {
    write!(
        w,
        "ply\nformat {format} 1.0\ncomment written by meshfix\nelement vertex {}\n\
         property double x\nproperty double y\nproperty double z\nelement face {}\n\
         property list uchar {} vertex_indices\n",
        mesh.positions.len(),
        mesh.faces.len(),
        index_type(mesh)
    )?;
    if colors {
        w.write_all(b"property uchar red\nproperty uchar green\nproperty uchar blue\n")?;
    }
    w.write_all(b"end_header\n")
}

fn write_binary<W: Write>(
    w: &mut W,
    mesh: &TriMesh,
    colors: Option<&[[u8; 3]]>,
) -> std::io::Result<()> {
    write_header(w, mesh, "binary_little_endian", colors.is_some())?;
    for p in &mesh.positions {
        for c in p {
            w.write_all(&c.to_le_bytes())?;
        }
    }
    for (f, face) in mesh.faces.iter().enumerate() {
        let mut rec = [0u8; 16];
        rec[0] = 3;
        for (k, v) in face.iter().enumerate() {
            rec[1 + 4 * k..5 + 4 * k].copy_from_slice(&v.to_le_bytes());
        }
        let len = match colors.and_then(|c| c.get(f)) {
            Some(rgb) => {
                rec[13..16].copy_from_slice(rgb);
                16
            }
            None => 13,
        };
        w.write_all(&rec[..len])?;
    }
    Ok(())
}

/// Writes `mesh` as binary little-endian PLY: `double` x y z, faces as a `uchar`-counted
/// `int` list `vertex_indices` (`uint` beyond `i32::MAX` vertices). Lossless.
pub fn write<W: Write>(w: &mut W, mesh: &TriMesh) -> std::io::Result<()> {
    write_binary(w, mesh, None)
}

/// Writes `mesh` as binary little-endian PLY with its attributes as vertex properties:
/// `double` x y z, then `double` nx ny nz, `double` texture coordinates (named as the
/// input PLY named them, else `u v`), and `red green blue [alpha]` as `uchar` or
/// `float` as the input had them. PLY holds one value per vertex, so a vertex whose
/// corners carry different values (a UV seam, which the input had as several
/// vertices at one position) is written once per value, at the same position; a
/// corner without a value gets zeros. Without attributes this is [`write()`].
///
/// Fails with `InvalidInput` when `attributes` does not fit `mesh`
/// ([`Attributes::fits`]).
pub fn write_attributed<W: Write>(
    w: &mut W,
    mesh: &TriMesh,
    attributes: &Attributes,
) -> std::io::Result<()> {
    if attributes.is_empty() {
        return write(w, mesh);
    }
    if !attributes.fits(mesh.faces.len()) {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the attributes do not fit the mesh's faces",
        ));
    }
    let (sources, faces) = split_vertices(mesh, attributes);
    let a = attributes;
    let index = if sources.len() > i32::MAX as usize { "uint" } else { "int" };
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment written by meshfix\n\
         element vertex {}\nproperty double x\nproperty double y\nproperty double z\n",
        sources.len()
    )?;
    if a.normals.is_some() {
        w.write_all(b"property double nx\nproperty double ny\nproperty double nz\n")?;
    }
    let [un, vn] = a.uv_names.unwrap_or(UV_NAMES[0]);
    if a.uv.is_some() {
        write!(w, "property double {un}\nproperty double {vn}\n")?;
    }
    if let Some(c) = &a.colors {
        let t = if c.kind == ColorType::UChar { "uchar" } else { "float" };
        let names: &[&str] = if c.alpha {
            &["red", "green", "blue", "alpha"]
        } else {
            &["red", "green", "blue"]
        };
        for n in names {
            writeln!(w, "property {t} {n}")?;
        }
    }
    write!(
        w,
        "element face {}\nproperty list uchar {index} vertex_indices\nend_header\n",
        faces.len()
    )?;
    fn row<const N: usize>(c: &Corners<N>, i: u32) -> [f64; N] {
        c.values.get(i as usize).copied().unwrap_or([0.0; N])
    }
    for &(v, key) in &sources {
        for c in mesh.positions[v as usize] {
            w.write_all(&c.to_le_bytes())?;
        }
        if let Some(n) = &a.normals {
            for c in row(n, key[1]) {
                w.write_all(&c.to_le_bytes())?;
            }
        }
        if let Some(t) = &a.uv {
            for c in row(t, key[0]) {
                w.write_all(&c.to_le_bytes())?;
            }
        }
        if let Some(colors) = &a.colors {
            let rgba = row(&colors.table, key[2]);
            for &c in &rgba[..if colors.alpha { 4 } else { 3 }] {
                match colors.kind {
                    ColorType::UChar => {
                        w.write_all(&[c.round().clamp(0.0, 255.0) as u8])?
                    }
                    ColorType::Float => w.write_all(&(c as f32).to_le_bytes())?,
                }
            }
        }
    }
    for face in &faces {
        let mut rec = [0u8; 13];
        rec[0] = 3;
        for (k, v) in face.iter().enumerate() {
            rec[1 + 4 * k..5 + 4 * k].copy_from_slice(&v.to_le_bytes());
        }
        w.write_all(&rec)?;
    }
    Ok(())
}

/// A vertex to write: a vertex of the mesh and the (uv, normal, colour) indices of its
/// values.
type Source = (u32, [u32; 3]);

/// The vertices to write for `mesh` with `attributes` ([`Source`]), and the faces renumbered into them:
/// vertex `v` keeps index `v` with the values of its first corner; a corner with other
/// values gets a further vertex at the same position (one per distinct value triple).
fn split_vertices(
    mesh: &TriMesh,
    attributes: &Attributes,
) -> (Vec<Source>, Vec<[u32; 3]>) {
    fn index<const N: usize>(c: Option<&Corners<N>>, f: usize, k: usize) -> u32 {
        c.and_then(|c| c.corners.get(f)).map_or(NO_VALUE, |t| t[k])
    }
    let colors = attributes.colors.as_ref().map(|c| &c.table);
    let n = mesh.positions.len();
    let mut first: Vec<Option<[u32; 3]>> = vec![None; n];
    let mut sources: Vec<Source> = (0..n as u32).map(|v| (v, [NO_VALUE; 3])).collect();
    let mut extra: std::collections::HashMap<(u32, [u32; 3]), u32> = Default::default();
    let faces = mesh
        .faces
        .iter()
        .enumerate()
        .map(|(f, face)| {
            let mut out = *face;
            for (k, slot) in out.iter_mut().enumerate() {
                let v = face[k];
                let key = [
                    index(attributes.uv.as_ref(), f, k),
                    index(attributes.normals.as_ref(), f, k),
                    index(colors, f, k),
                ];
                match first[v as usize] {
                    None => {
                        first[v as usize] = Some(key);
                        sources[v as usize].1 = key;
                    }
                    Some(k0) if k0 == key => {}
                    Some(_) => {
                        *slot = *extra.entry((v, key)).or_insert_with(|| {
                            sources.push((v, key));
                            (sources.len() - 1) as u32
                        });
                    }
                }
            }
            out
        })
        .collect();
    (sources, faces)
}

/// Writes `mesh` as binary PLY with a `red green blue` (uchar) colour per face, e.g. to
/// show intersecting faces in red in MeshLab or Blender. `colors` has one entry per face.
///
/// Fails with `InvalidInput` if `colors.len() != mesh.faces.len()`.
pub fn write_with_face_colors<W: Write>(
    w: &mut W,
    mesh: &TriMesh,
    colors: &[[u8; 3]],
) -> std::io::Result<()> {
    if colors.len() != mesh.faces.len() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} face colours for {} faces", colors.len(), mesh.faces.len()),
        ));
    }
    write_binary(w, mesh, Some(colors))
}

/// Writes `mesh` as ASCII PLY, coordinates with full f64 precision (`{}` round-trips).
pub fn write_ascii<W: Write>(w: &mut W, mesh: &TriMesh) -> std::io::Result<()> {
    write_header(w, mesh, "ascii", false)?;
    super::text::write_vertices_and_faces(w, mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;
    use crate::io::test_util::{assert_robust, assert_usable};

    const ASCII: &[u8] = b"ply\nformat ascii 1.0\ncomment hand made\nelement vertex 4\n\
        property float x\nproperty float y\nproperty float z\nproperty uchar red\n\
        element face 2\nproperty list uchar int vertex_indices\nproperty float quality\n\
        element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n\
        0 0 0 255\n1 0 0 255\n1 1 0 255\n0 1 0.5 255\n4 0 1 2 3 0.5\n3 0 2 1 1.5\n0 1\n";

    fn tetra() -> TriMesh {
        TriMesh::new(
            vec![
                [0.1, 0.0, -0.0],
                [1.0, 1.0 / 3.0, 0.0],
                [0.0, 1.0, 1e-300],
                [0.0, 0.0, 1e30],
            ],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
    }

    /// A binary PLY of `tetra()` with the given types, for either byte order.
    fn binary(big: bool, coord: &str, count: &str, index: &str, name: &str) -> Vec<u8> {
        let m = tetra();
        let enc = if big { "binary_big_endian" } else { "binary_little_endian" };
        let mut v = format!(
            "ply\nformat {enc} 1.0\nelement vertex 4\nproperty {coord} x\nproperty {coord} y\n\
             property {coord} z\nelement face 4\nproperty list {count} {index} {name}\nend_header\n"
        )
        .into_bytes();
        let put = |v: &mut Vec<u8>, le: &[u8]| {
            if big {
                v.extend(le.iter().rev());
            } else {
                v.extend_from_slice(le);
            }
        };
        for p in &m.positions {
            for &c in p {
                match coord {
                    "float" => put(&mut v, &(c as f32).to_le_bytes()),
                    "double" => put(&mut v, &c.to_le_bytes()),
                    "int" => put(&mut v, &(c as i32).to_le_bytes()),
                    _ => unreachable!(),
                }
            }
        }
        for f in &m.faces {
            match count {
                "uchar" => v.push(3),
                "int" => put(&mut v, &3i32.to_le_bytes()),
                "ushort" => put(&mut v, &3u16.to_le_bytes()),
                _ => unreachable!(),
            }
            for &i in f {
                match index {
                    "int" => put(&mut v, &(i as i32).to_le_bytes()),
                    "uint" => put(&mut v, &i.to_le_bytes()),
                    "uchar" => v.push(i as u8),
                    "short" => put(&mut v, &(i as i16).to_le_bytes()),
                    _ => unreachable!(),
                }
            }
        }
        v
    }

    fn err(bytes: &[u8]) -> FormatError {
        read(bytes).expect_err("must be an error")
    }

    #[test]
    fn reads_ascii_with_extra_properties_and_elements() {
        let m = read(ASCII).expect("valid");
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.positions[3], [0.0, 1.0, 0.5]);
        assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3], [0, 2, 1]]);
    }

    #[test]
    fn reads_binary_in_every_type_and_byte_order() {
        let want = tetra();
        for big in [false, true] {
            for (coord, count, index) in [
                ("float", "uchar", "int"),
                ("double", "uchar", "uint"),
                ("double", "int", "uchar"),
                ("int", "ushort", "short"),
            ] {
                for name in ["vertex_indices", "vertex_index"] {
                    let b = binary(big, coord, count, index, name);
                    let m = read(&b)
                        .unwrap_or_else(|e| panic!("{coord} {count} {index}: {e}"));
                    assert_eq!(m.faces, want.faces);
                    let round = |c: f64| match coord {
                        "float" => c as f32 as f64,
                        "int" => c as i32 as f64,
                        _ => c,
                    };
                    for (a, b) in m.positions.iter().zip(&want.positions) {
                        assert_eq!(*a, b.map(round));
                    }
                }
            }
        }
    }

    #[test]
    fn reads_crlf_ascii_and_binary_headers() {
        let crlf = String::from_utf8_lossy(ASCII).replace('\n', "\r\n");
        let m = read(crlf.as_bytes()).expect("CRLF ascii");
        assert_eq!(m.faces.len(), 3);
        let b = binary(false, "float", "uchar", "int", "vertex_indices");
        let end = b.windows(11).position(|w| w == b"end_header\n").expect("header end");
        let head = String::from_utf8_lossy(&b[..end + 11]).replace('\n', "\r\n");
        let mut crlf = head.into_bytes();
        crlf.extend_from_slice(&b[end + 11..]);
        assert_eq!(read(&crlf).expect("CRLF binary header").faces, tetra().faces);
    }

    #[test]
    fn reads_triangle_strips() {
        let src = b"ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\n\
            property float y\nproperty float z\nelement tristrips 1\n\
            property list int int vertex_indices\nend_header\n\
            0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 1 0\n9 0 1 2 3 -1 1 3 3 4\n";
        let m = read(src).expect("valid");
        // Strip 0 1 2 3 gives (0,1,2) and (2,1,3); strip 1 3 3 4 only stitches.
        assert_eq!(m.faces, vec![[0, 1, 2], [2, 1, 3]]);
    }

    #[test]
    fn header_errors() {
        assert!(err(b"").message.contains("not a PLY file"));
        assert!(err(b"OFF\n").message.contains("not a PLY file"));
        let e = err(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
        assert!(e.message.contains("bad PLY header"), "{e}");
        let e = err(
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\nend_header\n",
        );
        assert!(e.message.contains("bad PLY header"), "{e}");
        assert_eq!(e.line, Some(4));
        let e = err(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
            property float y\nend_header\n0 0\n");
        assert_eq!(e.kind, ErrorKind::InvalidMesh);
        assert!(e.message.contains("no 'z' property"), "{e}");
        let e = err(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
            property float y\nproperty float z\nend_header\n0 0 0\n");
        assert!(e.message.contains("no 'face' element"), "{e}");
    }

    #[test]
    fn huge_header_count_is_refused_before_allocating() {
        let mut b = binary(false, "float", "uchar", "int", "vertex_indices");
        let text = String::from_utf8_lossy(&b)
            .replace("element vertex 4", "element vertex 4000000000");
        b = text.into_bytes();
        let e = err(&b);
        assert_eq!(e.kind, ErrorKind::Parse);
        assert!(
            e.message.contains("claims 4000000000 'vertex' and 4 'face' elements"),
            "{e}"
        );
        let e =
            err(b"ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\n\
            property float y\nproperty float z\nelement face 1\n\
            property list uchar int vertex_indices\nend_header\n0 0 0\n");
        assert!(e.message.contains("claims 99999999999 'vertex'"), "{e}");
    }

    #[test]
    fn truncated_binary() {
        let b = binary(false, "float", "uchar", "int", "vertex_indices");
        // Drop the last face's last byte: the counts still fit, the record does not.
        let e = err(&b[..b.len() - 1]);
        assert!(e.message.contains("ends inside 'face' element 3 of 4"), "{e}");
        assert_eq!(e.offset, Some((b.len() - 13) as u64));
    }

    #[test]
    fn bad_values() {
        let nan = ASCII.to_vec();
        // ply-rs-bw's ASCII grammar refuses the word `nan`; the reader still says it is
        // a non-finite value. An overflowing number reads as infinity.
        let s = String::from_utf8_lossy(&nan).replace("1 1 0 255", "1 nan 0 255");
        let e = err(s.as_bytes());
        assert_eq!((e.kind, e.line), (ErrorKind::InvalidMesh, Some(18)), "{e}");
        assert!(e.message.contains("non-finite"), "{e}");
        let s = String::from_utf8_lossy(&nan).replace("1 1 0 255", "1 1e999 0 255");
        let e = err(s.as_bytes());
        assert_eq!(e.kind, ErrorKind::InvalidMesh, "{e}");
        assert_eq!(e.message, "vertex 2 has a non-finite coordinate (inf)");
        assert_eq!(e.line, Some(18));
        let s = String::from_utf8_lossy(ASCII).replace("3 0 2 1 1.5", "3 0 2 4 1.5");
        let e = err(s.as_bytes());
        assert_eq!(e.message, "face 1 refers to vertex 4 but the file has 4 vertices");
        assert_eq!(e.line, Some(21));
        let s = String::from_utf8_lossy(ASCII).replace("3 0 2 1 1.5", "3 0 -2 1 1.5");
        assert!(err(s.as_bytes()).message.contains("refers to vertex -2"));
        let s = String::from_utf8_lossy(ASCII).replace("3 0 2 1 1.5", "2 0 2 1.5");
        assert!(err(s.as_bytes()).message.contains("face 1 has 2 vertices"));
        let s = String::from_utf8_lossy(ASCII).replace("3 0 2 1 1.5", "3 0 zwei 1 1.5");
        let e = err(s.as_bytes());
        assert_eq!(e.kind, ErrorKind::Parse);
        assert_eq!(e.line, Some(21));
        // A binary float infinity, located by byte offset.
        let mut b = binary(false, "float", "uchar", "int", "vertex_indices");
        let body = b.len() - 4 * 12 - 4 * 13;
        b[body + 12 + 4..body + 12 + 8].copy_from_slice(&f32::INFINITY.to_le_bytes());
        let e = err(&b);
        assert_eq!(e.message, "vertex 1 has a non-finite coordinate (inf)");
        assert_eq!(e.offset, Some((body + 12) as u64));
        // An index out of range in binary.
        let mut b = binary(false, "float", "uchar", "int", "vertex_indices");
        let last = b.len() - 4;
        b[last..].copy_from_slice(&7i32.to_le_bytes());
        let e = err(&b);
        assert_eq!(e.message, "face 3 refers to vertex 7 but the file has 4 vertices");
        assert_eq!(e.offset, Some((b.len() - 13) as u64));
    }

    #[test]
    fn garbage_never_panics() {
        assert_robust(read, ASCII);
        assert_robust(read, &binary(false, "float", "uchar", "int", "vertex_indices"));
        assert_robust(read, &binary(true, "double", "int", "uint", "vertex_index"));
    }

    fn assert_same(a: &TriMesh, b: &TriMesh) {
        assert_eq!(a.faces, b.faces);
        assert_eq!(a.positions.len(), b.positions.len());
        for (p, q) in a.positions.iter().zip(&b.positions) {
            assert_eq!(p.map(f64::to_bits), q.map(f64::to_bits));
        }
    }

    #[test]
    fn round_trips() {
        let m = tetra();
        let mut buf = Vec::new();
        write(&mut buf, &m).expect("write");
        assert_same(&read(&buf).expect("binary back"), &m);
        let mut buf = Vec::new();
        write_ascii(&mut buf, &m).expect("write");
        assert_same(&read(&buf).expect("ascii back"), &m);
        let colors = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [1, 2, 3]];
        let mut buf = Vec::new();
        write_with_face_colors(&mut buf, &m, &colors).expect("write");
        let back = read(&buf).expect("coloured back");
        assert_usable(&back);
        assert_same(&back, &m);
        assert!(buf.ends_with(&[3, 1, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0, 1, 2, 3]));
        let mut buf = Vec::new();
        assert!(write_with_face_colors(&mut buf, &m, &colors[..2]).is_err());
    }

    /// A square of two triangles whose vertex 3 repeats vertex 1's position with other
    /// values (a seam), with normals, `texture_u texture_v` and `uchar` RGBA.
    const SEAM: &[u8] = b"ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\n\
        property float y\nproperty float z\nproperty float nx\nproperty float ny\n\
        property float nz\nproperty float texture_u\nproperty float texture_v\n\
        property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n\
        element face 2\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0 0 0 1 0 0 255 0 0 255\n1 0 0 0 0 1 1 0 0 255 0 128\n\
        0 1 0 0 0 1 0 1 0 0 255 255\n1 0 0 0 1 0 0.5 0.5 9 9 9 9\n\
        1 1 0 0 0 1 1 1 1 2 3 4\n3 0 1 2\n3 3 4 2\n";

    #[test]
    fn keeps_vertex_attributes_and_splits_welded_seams() {
        let (m, a) = read_attributed(SEAM).expect("valid");
        assert_eq!(m, read(SEAM).expect("valid"));
        assert_eq!(a.uv_names, Some(["texture_u", "texture_v"]));
        let c = a.colors.as_ref().expect("colours");
        assert_eq!((c.kind, c.alpha), (ColorType::UChar, true));
        assert_eq!(c.table.get(0, 1), Some(&[0.0, 255.0, 0.0, 128.0]));
        // Welding merges vertices 1 and 3; the corners keep their values.
        let w = crate::mesh::weld(&m);
        assert_eq!(w.mesh.positions.len(), 4);
        let mut buf = Vec::new();
        write_attributed(&mut buf, &w.mesh, &a).expect("write");
        let (back, b) = read_attributed(&buf).expect("read back");
        assert_eq!(back.positions.len(), 5, "the seam vertex is written twice");
        assert_eq!(back.positions[4], back.positions[1]);
        assert_eq!(b.uv_names, a.uv_names);
        for f in 0..2 {
            for k in 0..3 {
                let (ua, ub) = (a.uv.as_ref().unwrap(), b.uv.as_ref().unwrap());
                assert_eq!(ua.get(f, k), ub.get(f, k), "uv {f} {k}");
                let (na, nb) = (a.normals.as_ref().unwrap(), b.normals.as_ref().unwrap());
                assert_eq!(na.get(f, k), nb.get(f, k), "normal {f} {k}");
                let cb = &b.colors.as_ref().unwrap().table;
                assert_eq!(c.table.get(f, k), cb.get(f, k), "colour {f} {k}");
            }
        }
        // Without attributes it is the plain writer; float colours stay float.
        let mut plain = Vec::new();
        write_attributed(&mut plain, &m, &Attributes::default()).unwrap();
        let mut w2 = Vec::new();
        write(&mut w2, &m).unwrap();
        assert_eq!(plain, w2);
        let float = String::from_utf8_lossy(SEAM)
            .replace("uchar red", "float red")
            .replace("uchar green", "float green")
            .replace("uchar blue", "float blue")
            .replace("uchar alpha", "float alpha");
        let (_, f) = read_attributed(float.as_bytes()).expect("float colours");
        assert_eq!(f.colors.map(|c| c.kind), Some(ColorType::Float));
    }

    #[test]
    fn attributed_garbage_never_panics() {
        assert_robust(|b| read_attributed(b).map(|(m, _)| m), SEAM);
    }
}
