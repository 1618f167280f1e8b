//! 3MF reader (3D Manufacturing Format, core specification 1.x).
//!
//! A `.3mf` file is a zip package (Open Packaging Conventions). The root model part is
//! the target of the `_rels/.rels` relationship of type
//! `http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel`, else
//! `3D/3dmodel.model`. Its `<build>` lists items, each naming an `<object>` of
//! `<resources>`: a `<mesh>` (vertices and triangles) or `<components>` (other objects,
//! each with a transform). Every build item becomes one [`SceneObject`]: its object's
//! triangles, or its components' triangles recursively, in build (scene) coordinates.
//!
//! Conventions:
//! - Transforms are 12 numbers `m00 m01 m02 m10 m11 m12 m20 m21 m22 m30 m31 m32`: the
//!   3MF row-vector convention `[x' y' z' 1] = [x y z 1] · M` with `M`'s fourth column
//!   `(0 0 0 1)`, so the last three numbers are the translation. A component's transform
//!   maps its object into its parent object, then the parent's (and finally the build
//!   item's) transforms apply. An object with no transform above it keeps its
//!   coordinates bit for bit. A mirroring transform (negative determinant) is applied
//!   as it is: the triangles keep their vertex order, so they come out inside out, as
//!   the file says (the report then shows a negative volume).
//! - Units: the `<model unit>` attribute (default millimetre) is not applied:
//!   coordinates are kept as the file gives them, in its unit.
//! - Object types: `model`, `solidsupport`, `support`, `surface` and `other` are all
//!   read the same way. A `support` (or `surface`) object is a build item like any
//!   other and is reported as its own entry; such meshes are often open, and the report
//!   says so rather than this reader dropping them.
//! - Names: the object's `name`, else the item's `partnumber`, else `object{id}`, made
//!   safe and unique by [`unique_name`].
//! - Materials, colours, textures, thumbnails and metadata are ignored. Triangles are
//!   kept as the file has them (degenerate ones too); unreferenced vertices are kept.
//! - Production extension: a build item's or component's `p:path` names another model
//!   part *of the same package* (an absolute part name such as
//!   `/3D/Objects/part1.model`); it is read with the same limits as the root part.
//!   Nothing outside the zip is ever opened.
//! - `requiredextensions` on `<model>`: the production and materials extensions are
//!   accepted (materials do not change the geometry); any other required extension
//!   (beam lattice, slices, boolean operations, secure content, …) is refused, as the
//!   specification asks of a consumer that does not implement it.
//!
//! Safety (malicious input must fail cleanly, never panic, hang or exhaust memory):
//! - Each part is decompressed through `take(limit + 1)`; a part larger than its limit
//!   fails. The limit is `min(2 GiB, max(32 MiB, 100 × the part's compressed size))`:
//!   real model XML compresses about 3–20:1, while a zip bomb expands up to ~1000:1
//!   (deflate's maximum). The declared uncompressed size only sizes a first buffer of at
//!   most 1 MiB. The zip crate bounds its own directory by the file size.
//! - XML: a `<!DOCTYPE>` is refused outright, so no DTD, external entity or entity
//!   expansion can occur; attribute values may only use the five predefined entities and
//!   character references.
//! - Components: a cycle (A contains B contains A) is an error, and so is nesting deeper
//!   than [`MAX_COMPONENT_DEPTH`]. Triangle, vertex and instance counts are computed
//!   (memoized) before any mesh is built, so a scene that instancing would blow up past
//!   [`MAX_SCENE_TRIANGLES`] fails without allocating it.
//! - Errors name the part (`/3D/3dmodel.model`) and, inside its XML, the byte offset in
//!   the *decompressed part* (in the message: the [`FormatError::offset`] field is a
//!   file offset, which a compressed part does not have).

use std::collections::{HashMap, HashSet};
use std::io::{Cursor, Read};

use quick_xml::events::{BytesStart, Event};
use quick_xml::name::ResolveResult;
use quick_xml::NsReader;

use super::scene::{unique_name, SceneObject, MAX_SCENE_TRIANGLES};
use crate::error::FormatError;
use crate::mesh::TriMesh;

/// The 3MF core namespace: only its elements are interpreted.
const CORE_NS: &[u8] = b"http://schemas.microsoft.com/3dmanufacturing/core/2015/02";
/// The production extension's namespace (`p:path`).
const PRODUCTION_NS: &[u8] =
    b"http://schemas.microsoft.com/3dmanufacturing/production/2015/06";
/// The materials extension's namespace: ignorable for geometry.
const MATERIAL_NS: &[u8] =
    b"http://schemas.microsoft.com/3dmanufacturing/material/2015/02";
/// The relationship type of the root model part.
const MODEL_REL_TYPE: &str =
    "http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel";
/// The root model part when `_rels/.rels` names none.
const DEFAULT_MODEL_PART: &str = "3D/3dmodel.model";

/// The deepest component nesting read (a build item's object is depth 1).
pub const MAX_COMPONENT_DEPTH: usize = 32;
/// The most object instances (meshes and component lists) one file may expand to.
const MAX_INSTANCES: u64 = 10_000_000;
/// The largest first buffer a part gets from its (untrusted) declared size.
const MAX_PREALLOC: u64 = 1 << 20;

/// Bounds on what a package may expand to (tests lower them).
#[derive(Clone, Copy, Debug)]
struct Limits {
    /// The absolute cap on one decompressed part, in bytes.
    max_part: u64,
    /// A part may always expand to this many bytes, whatever its compressed size.
    min_part: u64,
    /// Beyond `min_part`, a part may expand to this many times its compressed size.
    max_ratio: u64,
    /// The most triangles the whole build may expand to.
    max_triangles: u64,
}

const LIMITS: Limits = Limits {
    max_part: 2 << 30,
    min_part: 32 << 20,
    max_ratio: 100,
    max_triangles: MAX_SCENE_TRIANGLES as u64,
};

impl Limits {
    /// The most bytes a part of `compressed` bytes may decompress to.
    fn part(&self, compressed: u64) -> u64 {
        compressed.saturating_mul(self.max_ratio).max(self.min_part).min(self.max_part)
    }
}

/// Every build item of a 3MF package (`bytes`: the whole .3mf zip), as one object each.
///
/// Objects come in build order, named as the module documentation says, with every
/// transform applied and coordinates in the file's unit. Errors are
/// [`crate::ErrorKind::Parse`] for a malformed package or XML and
/// [`crate::ErrorKind::InvalidMesh`] for a well-formed one describing an unusable mesh
/// (an index out of range, a non-finite coordinate, a component cycle, no triangles).
pub fn read(bytes: &[u8]) -> Result<Vec<SceneObject>, FormatError> {
    read_with(bytes, &LIMITS)
}

fn read_with(bytes: &[u8], limits: &Limits) -> Result<Vec<SceneObject>, FormatError> {
    let mut pkg = Package::open(bytes, limits)?;
    let root = pkg.root_part()?;
    let root = pkg.load(&root, None)?;
    // Load every part that a `p:path` names, transitively (each once).
    let mut next = 0;
    while next < pkg.models.len() {
        let wanted = std::mem::take(&mut pkg.models[next].wanted);
        for (path, pos) in wanted {
            pkg.load(&path, Some((next, pos)))?;
        }
        next += 1;
    }
    let build = std::mem::take(&mut pkg.models[root].build);
    let model = &pkg.models[root];
    if build.is_empty() {
        return Err(FormatError::invalid(format!(
            "{}: the <build> has no items: nothing to read",
            model.part
        )));
    }

    // Count before building anything: cycles, depth, and the expanded size.
    let mut memo = HashMap::new();
    let mut total = Counts::default();
    let items: Vec<(ObjRef, &Item)> = build
        .iter()
        .map(|item| Ok((pkg.resolve(root, &item.object)?, item)))
        .collect::<Result<_, FormatError>>()?;
    for (i, (r, item)) in items.iter().enumerate() {
        let mut path = Vec::new();
        let c = pkg.count(*r, &mut memo, &mut path)?;
        if c.triangles == 0 {
            return Err(FormatError::invalid(format!(
                "{}: build item {i} (object {}) has no triangles",
                model.part, item.object.id
            )));
        }
        total = total.add(c);
    }
    if total.triangles > limits.max_triangles {
        return Err(FormatError::invalid(format!(
            "the build expands to {} triangles, more than the {} a scene may have",
            total.triangles, limits.max_triangles
        )));
    }
    if total.vertices > 3 * limits.max_triangles {
        return Err(FormatError::invalid(format!(
            "the build expands to {} vertices, more than the {} a scene may have",
            total.vertices,
            3 * limits.max_triangles
        )));
    }
    if total.instances > MAX_INSTANCES {
        return Err(FormatError::invalid(format!(
            "the build expands to {} object instances, more than {MAX_INSTANCES}",
            total.instances
        )));
    }

    let mut taken = HashSet::new();
    let mut out = Vec::with_capacity(items.len());
    for (r, item) in items {
        let c = memo[&r];
        let mut mesh = TriMesh {
            positions: Vec::with_capacity(c.vertices as usize),
            faces: Vec::with_capacity(c.triangles as usize),
        };
        pkg.emit(r, item.transform.as_ref(), &mut mesh);
        let object = pkg.object(r);
        let name = object.name.as_deref().or(item.partnumber.as_deref());
        let name = unique_name(name, &format!("object{}", r.id), &mut taken);
        out.push(SceneObject { name, mesh });
    }
    Ok(out)
}

/// `[x y z 1] · M`, rows `m[0..3]` linear, `m[3]` the translation.
type Affine = [[f64; 3]; 4];

/// `p` transformed by `m` (row-vector convention).
fn apply(m: &Affine, p: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|j| p[0] * m[0][j] + p[1] * m[1][j] + p[2] * m[2][j] + m[3][j])
}

/// `a` then `b`: the matrix product `a · b` of the 4×4 forms.
fn then(a: &Affine, b: &Affine) -> Affine {
    let mut m = [[0.0; 3]; 4];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, c) in row.iter_mut().enumerate() {
            *c = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
            if i == 3 {
                *c += b[3][j];
            }
        }
    }
    m
}

/// A reference to an object, before its part is known: the `p:path` (normalized zip
/// entry name) if any, and the id.
#[derive(Clone, Debug)]
struct Target {
    path: Option<String>,
    id: u32,
    /// Byte offset of the referring element in its part.
    pos: u64,
}

/// A resolved object: model part index and object id.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct ObjRef {
    model: usize,
    id: u32,
}

#[derive(Debug)]
struct Component {
    object: Target,
    transform: Option<Affine>,
}

#[derive(Debug)]
struct Item {
    object: Target,
    transform: Option<Affine>,
    partnumber: Option<String>,
}

#[derive(Debug)]
enum Body {
    None,
    Mesh(TriMesh),
    Components(Vec<Component>),
}

#[derive(Debug)]
struct Object {
    name: Option<String>,
    body: Body,
    /// Byte offset of the `<object>` element in its part.
    pos: u64,
}

/// One parsed model part.
#[derive(Debug)]
struct Model {
    /// The part name as shown in messages (`/3D/3dmodel.model`).
    part: String,
    objects: HashMap<u32, Object>,
    build: Vec<Item>,
    /// Other parts named by `p:path`, with the offset of the first reference.
    wanted: Vec<(String, u64)>,
}

/// What an object expands to (saturating: instancing can multiply without bound).
#[derive(Clone, Copy, Debug, Default)]
struct Counts {
    triangles: u64,
    vertices: u64,
    instances: u64,
}

impl Counts {
    fn add(self, o: Counts) -> Counts {
        Counts {
            triangles: self.triangles.saturating_add(o.triangles),
            vertices: self.vertices.saturating_add(o.vertices),
            instances: self.instances.saturating_add(o.instances),
        }
    }
}

/// The zip archive and the model parts read from it so far.
struct Package<'a> {
    zip: zip::ZipArchive<Cursor<&'a [u8]>>,
    /// Entry index by lower-case name (OPC part names compare case-insensitively).
    by_name: HashMap<String, usize>,
    limits: Limits,
    models: Vec<Model>,
    /// Model index by entry index.
    loaded: HashMap<usize, usize>,
}

impl<'a> Package<'a> {
    fn open(bytes: &'a [u8], limits: &Limits) -> Result<Self, FormatError> {
        let zip = zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| {
            FormatError::parse(format!(
                "not a 3MF package: not a readable zip archive ({e})"
            ))
        })?;
        let mut by_name = HashMap::new();
        for i in 0..zip.len() {
            if let Some(name) = zip.name_for_index(i) {
                by_name.entry(name.to_ascii_lowercase()).or_insert(i);
            }
        }
        Ok(Package {
            zip,
            by_name,
            limits: *limits,
            models: Vec::new(),
            loaded: HashMap::new(),
        })
    }

    /// The zip entry of the part named `name` (absolute or relative to the root).
    fn entry(&self, name: &str) -> Option<usize> {
        self.by_name.get(&name.to_ascii_lowercase()).copied()
    }

    /// The root model part's entry name, from `_rels/.rels` or the default.
    fn root_part(&mut self) -> Result<String, FormatError> {
        let Some(i) = self.entry("_rels/.rels") else {
            return Ok(DEFAULT_MODEL_PART.to_string());
        };
        let bytes = self.read_part(i, "/_rels/.rels")?;
        match root_relationship(&bytes)? {
            Some(target) => part_name(&target).map_err(|m| {
                FormatError::parse(format!(
                    "/_rels/.rels: the 3D model relationship's Target {m}"
                ))
            }),
            None => Ok(DEFAULT_MODEL_PART.to_string()),
        }
    }

    /// The bytes of entry `i`, decompressed within the limits.
    fn read_part(&mut self, i: usize, shown: &str) -> Result<Vec<u8>, FormatError> {
        let fail = |e: &dyn std::fmt::Display| {
            FormatError::parse(format!("{shown}: the part cannot be read ({e})"))
        };
        let file = self.zip.by_index(i).map_err(|e| fail(&e))?;
        if file.is_dir() {
            return Err(FormatError::parse(format!("{shown}: is a folder, not a part")));
        }
        let limit = self.limits.part(file.compressed_size());
        let mut buf =
            Vec::with_capacity(file.size().min(MAX_PREALLOC).min(limit) as usize);
        file.take(limit.saturating_add(1)).read_to_end(&mut buf).map_err(|e| fail(&e))?;
        if buf.len() as u64 > limit {
            return Err(FormatError::parse(format!(
                "{shown}: the part expands to more than {limit} bytes (the limit for its \
                 compressed size; a zip bomb?)"
            )));
        }
        Ok(buf)
    }

    /// Reads and parses the model part `name` (a normalized entry name) once; returns
    /// its index. `from`: the model and offset that referred to it, for messages.
    fn load(
        &mut self,
        name: &str,
        from: Option<(usize, u64)>,
    ) -> Result<usize, FormatError> {
        let shown = format!("/{name}");
        let Some(i) = self.entry(name) else {
            let msg = match from {
                None => format!(
                    "not a 3MF package: the model part {shown} is missing from the zip"
                ),
                Some((m, pos)) => format!(
                    "{}, byte {pos}: p:path names the part {shown}, which is not in the \
                     package",
                    self.models[m].part
                ),
            };
            return Err(FormatError::parse(msg));
        };
        if let Some(&m) = self.loaded.get(&i) {
            return Ok(m);
        }
        let bytes = self.read_part(i, &shown)?;
        let model = parse_model(&bytes, &shown)?;
        self.models.push(model);
        let m = self.models.len() - 1;
        self.loaded.insert(i, m);
        Ok(m)
    }

    /// The object `t` names, referred to from model `m`.
    fn resolve(&self, m: usize, t: &Target) -> Result<ObjRef, FormatError> {
        let model = match &t.path {
            None => m,
            // Loaded by `read_with` before any resolution.
            Some(p) => self
                .entry(p)
                .and_then(|i| self.loaded.get(&i).copied())
                .ok_or_else(|| FormatError::parse(format!("part /{p} was not loaded")))?,
        };
        if !self.models[model].objects.contains_key(&t.id) {
            let inside = if model == m {
                String::new()
            } else {
                format!(" in {}", self.models[model].part)
            };
            return Err(FormatError::invalid(format!(
                "{}, byte {}: objectid {} names no object{inside}",
                self.models[m].part, t.pos, t.id
            )));
        }
        Ok(ObjRef { model, id: t.id })
    }

    fn object(&self, r: ObjRef) -> &Object {
        &self.models[r.model].objects[&r.id]
    }

    /// What `r` expands to; errors on cycles, depth and bodiless objects. `path`: the
    /// objects above `r`.
    fn count(
        &self,
        r: ObjRef,
        memo: &mut HashMap<ObjRef, Counts>,
        path: &mut Vec<ObjRef>,
    ) -> Result<Counts, FormatError> {
        if let Some(&c) = memo.get(&r) {
            return Ok(c);
        }
        let part = &self.models[r.model].part;
        if path.contains(&r) {
            let chain: Vec<String> =
                path.iter().chain([&r]).map(|o| o.id.to_string()).collect();
            return Err(FormatError::invalid(format!(
                "{part}: component cycle: object {}",
                chain.join(" -> ")
            )));
        }
        if path.len() >= MAX_COMPONENT_DEPTH {
            return Err(FormatError::invalid(format!(
                "{part}: components nested deeper than {MAX_COMPONENT_DEPTH} levels \
                 (at object {})",
                r.id
            )));
        }
        let object = self.object(r);
        let c = match &object.body {
            Body::None => {
                return Err(FormatError::invalid(format!(
                    "{part}, byte {}: object {} has neither a <mesh> nor <components>",
                    object.pos, r.id
                )))
            }
            Body::Mesh(m) => Counts {
                triangles: m.faces.len() as u64,
                vertices: m.positions.len() as u64,
                instances: 1,
            },
            Body::Components(list) => {
                path.push(r);
                let mut c = Counts { instances: 1, ..Counts::default() };
                for comp in list {
                    let child = self.resolve(r.model, &comp.object)?;
                    c = c.add(self.count(child, memo, path)?);
                }
                path.pop();
                c
            }
        };
        memo.insert(r, c);
        Ok(c)
    }

    /// Appends `r`'s triangles, transformed by `t` (`None`: identity), to `out`.
    /// Only called after [`Package::count`] accepted `r`.
    fn emit(&self, r: ObjRef, t: Option<&Affine>, out: &mut TriMesh) {
        match &self.object(r).body {
            Body::None => {}
            Body::Mesh(m) => {
                let base = out.positions.len() as u32;
                match t {
                    None => out.positions.extend_from_slice(&m.positions),
                    Some(t) => {
                        out.positions.extend(m.positions.iter().map(|&p| apply(t, p)))
                    }
                }
                out.faces.extend(m.faces.iter().map(|f| f.map(|v| v + base)));
            }
            Body::Components(list) => {
                for comp in list {
                    let Ok(child) = self.resolve(r.model, &comp.object) else { continue };
                    let composed = match (comp.transform.as_ref(), t) {
                        (Some(c), Some(t)) => Some(then(c, t)),
                        (Some(c), None) => Some(*c),
                        (None, t) => t.copied(),
                    };
                    self.emit(child, composed.as_ref(), out);
                }
            }
        }
    }
}

/// The entry name of the part an OPC part name or relationship target names: one
/// leading `/` removed, `%XX` decoded. Errors (as the rest of a sentence) on an empty
/// name, a `.`/`..`/empty segment or a backslash: such names are not part names, and a
/// part is only ever looked up inside the zip.
fn part_name(target: &str) -> Result<String, String> {
    let bytes = target.as_bytes();
    let mut decoded = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                decoded.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        decoded.push(bytes[i]);
        i += 1;
    }
    let bad = || format!("'{target}' is not a valid part name");
    let name = String::from_utf8(decoded).map_err(|_| bad())?;
    let name = name.strip_prefix('/').unwrap_or(&name);
    if name.is_empty()
        || name.contains('\\')
        || name.split('/').any(|s| s.is_empty() || s == "." || s == "..")
    {
        return Err(bad());
    }
    Ok(name.to_string())
}

/// An XML reader over a part's bytes that refuses a DOCTYPE.
fn xml_reader(bytes: &[u8]) -> NsReader<&[u8]> {
    let mut r = NsReader::from_reader(bytes);
    let config = r.config_mut();
    config.expand_empty_elements = true;
    config.trim_text(true);
    config.check_end_names = true;
    r
}

/// Reads the next event of `r`, turning XML errors and a DOCTYPE into errors naming
/// `part` and the byte offset. Returns the event and whether its element name is in
/// `ns`, and the offset where it starts.
fn next_event<'i>(
    r: &mut NsReader<&'i [u8]>,
    part: &str,
    ns: &[u8],
) -> Result<(bool, Event<'i>, u64), FormatError> {
    let pos = r.buffer_position();
    match r.read_resolved_event() {
        Ok((res, ev)) => {
            let in_ns = matches!(res, ResolveResult::Bound(n) if n.as_ref() == ns);
            if let Event::DocType(_) = ev {
                return Err(FormatError::parse(format!(
                    "{part}, byte {pos}: a <!DOCTYPE> is not allowed in a 3MF part \
                     (refused so that no DTD or entity is ever read or expanded)"
                )));
            }
            Ok((in_ns, ev, pos))
        }
        Err(e) => Err(FormatError::parse(format!(
            "{part}, byte {}: malformed XML: {e}",
            r.error_position()
        ))),
    }
}

/// The Target of the first 3D model relationship in a `_rels/.rels` part.
fn root_relationship(bytes: &[u8]) -> Result<Option<String>, FormatError> {
    let part = "/_rels/.rels";
    let mut r = xml_reader(bytes);
    loop {
        let (_, ev, pos) = next_event(&mut r, part, b"")?;
        match ev {
            Event::Start(e) if e.local_name().as_ref() == b"Relationship" => {
                let attrs = Attrs::of(&r, &e, part, pos)?;
                if attrs.get("Type") == Some(MODEL_REL_TYPE) {
                    return attrs.required("Target", "Relationship").map(Some);
                }
            }
            Event::Eof => return Ok(None),
            _ => {}
        }
    }
}

/// The unprefixed attributes of one element (values unescaped), plus `p:path`.
struct Attrs<'p> {
    list: Vec<(Vec<u8>, String)>,
    path: Option<String>,
    part: &'p str,
    pos: u64,
}

impl<'p> Attrs<'p> {
    fn of(
        r: &NsReader<&[u8]>,
        e: &BytesStart<'_>,
        part: &'p str,
        pos: u64,
    ) -> Result<Self, FormatError> {
        let mut list = Vec::new();
        let mut path = None;
        for a in e.attributes() {
            let a = a.map_err(|err| {
                FormatError::parse(format!(
                    "{part}, byte {pos}: malformed attribute: {err}"
                ))
            })?;
            let (res, local) = r.resolver().resolve_attribute(a.key);
            let value = || {
                a.normalized_value(quick_xml::XmlVersion::Implicit1_0).map_err(|err| {
                    FormatError::parse(format!(
                        "{part}, byte {pos}: bad attribute value: {err}"
                    ))
                })
            };
            match res {
                ResolveResult::Unbound => {
                    list.push((local.as_ref().to_vec(), value()?.into_owned()))
                }
                ResolveResult::Bound(ns)
                    if ns.as_ref() == PRODUCTION_NS && local.as_ref() == b"path" =>
                {
                    path = Some(value()?.into_owned())
                }
                _ => {}
            }
        }
        Ok(Attrs { list, path, part, pos })
    }

    fn get(&self, key: &str) -> Option<&str> {
        self.list.iter().find(|(k, _)| k == key.as_bytes()).map(|(_, v)| v.as_str())
    }

    fn err(&self, msg: impl std::fmt::Display) -> FormatError {
        FormatError::parse(format!("{}, byte {}: {msg}", self.part, self.pos))
    }

    fn required(&self, key: &str, element: &str) -> Result<String, FormatError> {
        self.get(key)
            .map(str::to_string)
            .ok_or_else(|| self.err(format!("<{element}> has no '{key}' attribute")))
    }

    fn id(&self, key: &str, element: &str) -> Result<u32, FormatError> {
        let v = self.required(key, element)?;
        v.trim().parse::<u32>().map_err(|_| {
            self.err(format!("<{element}> {key}='{v}' is not a resource id"))
        })
    }

    fn transform(&self, element: &str) -> Result<Option<Affine>, FormatError> {
        let Some(v) = self.get("transform") else { return Ok(None) };
        let nums: Vec<&str> = v.split_ascii_whitespace().collect();
        if nums.len() != 12 {
            return Err(self.err(format!(
                "<{element}> transform has {} numbers, expected 12",
                nums.len()
            )));
        }
        let mut m = [[0.0; 3]; 4];
        for (k, s) in nums.iter().enumerate() {
            let x = s.parse::<f64>().map_err(|_| {
                self.err(format!("<{element}> transform: '{s}' is not a number"))
            })?;
            if !x.is_finite() {
                return Err(FormatError::invalid(format!(
                    "{}, byte {}: <{element}> transform has a non-finite number '{s}'",
                    self.part, self.pos
                )));
            }
            m[k / 3][k % 3] = x;
        }
        Ok(Some(m))
    }

    fn target(&self, element: &str) -> Result<Target, FormatError> {
        let id = self.id("objectid", element)?;
        let path = match &self.path {
            None => None,
            Some(p) => Some(
                part_name(p).map_err(|m| self.err(format!("<{element}> p:path {m}")))?,
            ),
        };
        Ok(Target { path, id, pos: self.pos })
    }
}

/// Where the model parser is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tag {
    Model,
    Resources,
    Object,
    Mesh,
    Vertices,
    Triangles,
    Components,
    Build,
    /// Anything else (extensions, metadata): skipped with its children.
    Other,
}

/// Parses one model part (`part`: its name for messages).
fn parse_model(bytes: &[u8], part: &str) -> Result<Model, FormatError> {
    let mut r = xml_reader(bytes);
    let mut model = Model {
        part: part.to_string(),
        objects: HashMap::new(),
        build: Vec::new(),
        wanted: Vec::new(),
    };
    let mut stack: Vec<Tag> = Vec::new();
    let mut seen_root = false;
    // The object being read: id and contents.
    let mut current: Option<(u32, Object)> = None;
    let err =
        |pos: u64, msg: String| FormatError::parse(format!("{part}, byte {pos}: {msg}"));
    let invalid = |pos: u64, msg: String| {
        FormatError::invalid(format!("{part}, byte {pos}: {msg}"))
    };
    loop {
        let (core, ev, pos) = next_event(&mut r, part, CORE_NS)?;
        match ev {
            Event::Start(e) => {
                let parent = stack.last().copied();
                let name = e.local_name();
                let name = if core { name.as_ref() } else { b"" };
                let tag = match (parent, name) {
                    (None, _) if seen_root => {
                        return Err(err(pos, "more than one root element".into()))
                    }
                    (None, b"model") => {
                        seen_root = true;
                        check_required_extensions(&e, part, pos)?;
                        Tag::Model
                    }
                    (None, _) => {
                        return Err(err(
                            pos,
                            format!(
                                "the root element is <{}>, not a 3MF <model> (in the \
                                 core namespace)",
                                String::from_utf8_lossy(e.name().as_ref())
                            ),
                        ))
                    }
                    (Some(Tag::Model), b"resources") => Tag::Resources,
                    (Some(Tag::Model), b"build") => Tag::Build,
                    (Some(Tag::Resources), b"object") => {
                        let a = Attrs::of(&r, &e, part, pos)?;
                        let id = a.id("id", "object")?;
                        if model.objects.contains_key(&id) {
                            return Err(invalid(
                                pos,
                                format!("object id {id} is repeated"),
                            ));
                        }
                        let name = a.get("name").map(str::to_string);
                        current = Some((id, Object { name, body: Body::None, pos }));
                        Tag::Object
                    }
                    (Some(Tag::Object), b"mesh" | b"components") => {
                        let Some((id, obj)) = current.as_mut() else {
                            return Err(err(pos, "element outside an <object>".into()));
                        };
                        if !matches!(obj.body, Body::None) {
                            return Err(invalid(
                                pos,
                                format!(
                                    "object {id} has more than one <mesh>/<components>"
                                ),
                            ));
                        }
                        if name == b"mesh" {
                            obj.body = Body::Mesh(TriMesh::default());
                            Tag::Mesh
                        } else {
                            obj.body = Body::Components(Vec::new());
                            Tag::Components
                        }
                    }
                    (Some(Tag::Mesh), b"vertices") => Tag::Vertices,
                    (Some(Tag::Mesh), b"triangles") => Tag::Triangles,
                    (Some(Tag::Vertices), b"vertex") => {
                        let Some((id, Object { body: Body::Mesh(m), .. })) =
                            current.as_mut()
                        else {
                            return Err(err(pos, "<vertex> outside a mesh".into()));
                        };
                        let p = vertex(&e, part, pos, *id, m.positions.len())?;
                        m.positions.push(p);
                        Tag::Other
                    }
                    (Some(Tag::Triangles), b"triangle") => {
                        let Some((id, Object { body: Body::Mesh(m), name, .. })) =
                            current.as_mut()
                        else {
                            return Err(err(pos, "<triangle> outside a mesh".into()));
                        };
                        let [v1, v2, v3] =
                            plain_attrs(&e, [b"v1", b"v2", b"v3"], part, pos)?;
                        let t = m.faces.len();
                        let nv = m.positions.len();
                        let mut f = [0u32; 3];
                        for (k, (key, v)) in
                            ["v1", "v2", "v3"].into_iter().zip([v1, v2, v3]).enumerate()
                        {
                            let Some(v) = v else {
                                return Err(err(
                                    pos,
                                    format!("<triangle> has no '{key}' attribute"),
                                ));
                            };
                            let Ok(i) = v.trim().parse::<u64>() else {
                                return Err(err(
                                    pos,
                                    format!(
                                        "object {id}, triangle {t}: {key}='{v}' is not a \
                                         vertex index"
                                    ),
                                ));
                            };
                            if i >= nv as u64 {
                                let named = match name {
                                    Some(n) => format!(" ('{n}')"),
                                    None => String::new(),
                                };
                                return Err(invalid(
                                    pos,
                                    format!(
                                        "object {id}{named}, triangle {t}: {key} = {i} but \
                                         the mesh has {nv} vertices"
                                    ),
                                ));
                            }
                            f[k] = i as u32;
                        }
                        m.faces.push(f);
                        Tag::Other
                    }
                    (Some(Tag::Components), b"component") => {
                        let Some((_, Object { body: Body::Components(list), .. })) =
                            current.as_mut()
                        else {
                            return Err(err(
                                pos,
                                "<component> outside <components>".into(),
                            ));
                        };
                        let a = Attrs::of(&r, &e, part, pos)?;
                        let object = a.target("component")?;
                        if let Some(p) = &object.path {
                            model.wanted.push((p.clone(), pos));
                        }
                        list.push(Component {
                            object,
                            transform: a.transform("component")?,
                        });
                        Tag::Other
                    }
                    (Some(Tag::Build), b"item") => {
                        let a = Attrs::of(&r, &e, part, pos)?;
                        let object = a.target("item")?;
                        if let Some(p) = &object.path {
                            model.wanted.push((p.clone(), pos));
                        }
                        model.build.push(Item {
                            object,
                            transform: a.transform("item")?,
                            partnumber: a.get("partnumber").map(str::to_string),
                        });
                        Tag::Other
                    }
                    _ => Tag::Other,
                };
                stack.push(tag);
            }
            Event::End(_) if stack.last() == Some(&Tag::Object) => {
                stack.pop();
                if let Some((id, obj)) = current.take() {
                    model.objects.insert(id, obj);
                }
            }
            Event::End(_) => {
                stack.pop();
            }
            Event::Eof if !stack.is_empty() => {
                return Err(err(
                    pos,
                    format!(
                        "the XML ends inside {} open elements (truncated?)",
                        stack.len()
                    ),
                ))
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if !seen_root {
        return Err(FormatError::parse(format!("{part}: no <model> element")));
    }
    Ok(model)
}

/// Refuses a `<model>` whose `requiredextensions` names an extension that changes the
/// geometry and that this reader does not implement.
fn check_required_extensions(
    e: &BytesStart<'_>,
    part: &str,
    pos: u64,
) -> Result<(), FormatError> {
    let mut prefixes: HashMap<Vec<u8>, Vec<u8>> = HashMap::new();
    let mut required = None;
    for a in e.attributes().flatten() {
        let key = a.key.as_ref();
        if let Some(prefix) = key.strip_prefix(b"xmlns:") {
            prefixes.insert(prefix.to_vec(), a.value.to_vec());
        } else if key == b"requiredextensions" {
            required = Some(a.value.to_vec());
        }
    }
    let Some(required) = required else { return Ok(()) };
    for prefix in required.split(|b| b.is_ascii_whitespace()).filter(|p| !p.is_empty()) {
        let shown = String::from_utf8_lossy(prefix);
        let Some(ns) = prefixes.get(prefix) else {
            return Err(FormatError::parse(format!(
                "{part}, byte {pos}: requiredextensions names the undeclared prefix \
                 '{shown}'"
            )));
        };
        if ns != PRODUCTION_NS && ns != MATERIAL_NS {
            return Err(FormatError::parse(format!(
                "{part}, byte {pos}: the model requires the extension {} ('{shown}'), \
                 which meshfix does not read",
                String::from_utf8_lossy(ns)
            )));
        }
    }
    Ok(())
}

/// The `x y z` of a `<vertex>` (the `i`-th of object `id`): finite f64s.
fn vertex(
    e: &BytesStart<'_>,
    part: &str,
    pos: u64,
    id: u32,
    i: usize,
) -> Result<[f64; 3], FormatError> {
    let values = plain_attrs(e, [b"x", b"y", b"z"], part, pos)?;
    let mut p = [0.0; 3];
    for ((c, key), v) in p.iter_mut().zip(["x", "y", "z"]).zip(values) {
        let at = |msg: String| FormatError::parse(format!("{part}, byte {pos}: {msg}"));
        let Some(v) = v else {
            return Err(at(format!("<vertex> has no '{key}' attribute")));
        };
        *c = v.trim().parse::<f64>().map_err(|_| {
            at(format!("object {id}, vertex {i}: {key}='{v}' is not a number"))
        })?;
        if !c.is_finite() {
            return Err(FormatError::invalid(format!(
                "{part}, byte {pos}: object {id}, vertex {i} has a non-finite coordinate \
                 {key}='{v}'"
            )));
        }
    }
    Ok(p)
}

/// The values of the unprefixed attributes `keys` of `e` (the hot path of vertices and
/// triangles: no allocation unless a value holds a reference such as `&#49;`).
/// Unprefixed attributes are in no namespace, so no resolution is needed.
fn plain_attrs<'e, const N: usize>(
    e: &'e BytesStart<'_>,
    keys: [&[u8]; N],
    part: &str,
    pos: u64,
) -> Result<[Option<std::borrow::Cow<'e, str>>; N], FormatError> {
    let fail = |msg: String| FormatError::parse(format!("{part}, byte {pos}: {msg}"));
    let mut out = [const { None }; N];
    for a in e.attributes() {
        let a = a.map_err(|err| fail(format!("malformed attribute: {err}")))?;
        let Some(k) = keys.iter().position(|&k| k == a.key.as_ref()) else { continue };
        let value = if a.value.contains(&b'&') {
            a.normalized_value(quick_xml::XmlVersion::Implicit1_0)
                .map_err(|err| fail(format!("bad attribute value: {err}")))?
                .into_owned()
                .into()
        } else {
            match a.value {
                std::borrow::Cow::Borrowed(b) => std::str::from_utf8(b)
                    .map_err(|_| fail("an attribute value is not UTF-8".into()))?
                    .into(),
                std::borrow::Cow::Owned(b) => String::from_utf8(b)
                    .map_err(|_| fail("an attribute value is not UTF-8".into()))?
                    .into(),
            }
        };
        out[k] = Some(value);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;
    use std::io::Write;
    use zip::write::SimpleFileOptions;
    use zip::CompressionMethod;

    const REL: &str = "<Relationships xmlns=\"http://schemas.openxmlformats.org/package/\
        2006/relationships\"><Relationship Target=\"/3D/3dmodel.model\" Id=\"r0\" \
        Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/>\
        </Relationships>";

    /// A zip of `entries` (name, bytes), deflated or stored.
    fn zip_of(entries: &[(&str, &[u8])], method: CompressionMethod) -> Vec<u8> {
        let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
        for (name, data) in entries {
            let options = SimpleFileOptions::default().compression_method(method);
            w.start_file(*name, options).expect("start_file");
            w.write_all(data).expect("write");
        }
        w.finish().expect("finish").into_inner()
    }

    /// A package whose root model part is `model` (with the usual `_rels/.rels`).
    fn package(model: &str) -> Vec<u8> {
        zip_of(
            &[("_rels/.rels", REL.as_bytes()), ("3D/3dmodel.model", model.as_bytes())],
            CompressionMethod::Deflated,
        )
    }

    /// A model part: `resources` and `build` inside the usual `<model>`.
    fn model(resources: &str, build: &str) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<model unit=\"millimeter\" \
             xmlns=\"{}\" xmlns:p=\"{}\"><resources>{resources}</resources>\
             <build>{build}</build></model>",
            std::str::from_utf8(CORE_NS).unwrap(),
            std::str::from_utf8(PRODUCTION_NS).unwrap()
        )
    }

    /// `<mesh>` of the given vertices and triangles.
    fn mesh(v: &[[f64; 3]], t: &[[u32; 3]]) -> String {
        let mut s = String::from("<mesh><vertices>");
        for p in v {
            s += &format!("<vertex x=\"{}\" y=\"{}\" z=\"{}\"/>", p[0], p[1], p[2]);
        }
        s += "</vertices><triangles>";
        for f in t {
            s += &format!("<triangle v1=\"{}\" v2=\"{}\" v3=\"{}\"/>", f[0], f[1], f[2]);
        }
        s + "</triangles></mesh>"
    }

    const TET_V: [[f64; 3]; 4] =
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    const TET_T: [[u32; 3]; 4] = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];

    fn tet() -> String {
        mesh(&TET_V, &TET_T)
    }

    fn err(bytes: &[u8]) -> FormatError {
        read(bytes).expect_err("must be an error")
    }

    fn fixture(name: &str) -> Vec<u8> {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/scenes/");
        std::fs::read(format!("{path}{name}")).unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    fn assert_usable(objects: &[SceneObject]) {
        for o in objects {
            crate::io::test_util::assert_usable(&o.mesh);
        }
    }

    #[test]
    fn two_parts_fixture() {
        let objects = read(&fixture("two_parts.3mf")).expect("valid");
        let names: Vec<&str> = objects.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["Base", "Peg"]);
        for o in &objects {
            assert_eq!(
                (o.mesh.positions.len(), o.mesh.faces.len()),
                (8, 12),
                "{}",
                o.name
            );
        }
        // Base has no transform: coordinates as written.
        assert_eq!(objects[0].mesh.positions[6], [4.0, 4.0, 1.0]);
        // Peg: the unit cube, z scaled by 2 and moved by (1.5, 1.5, 0) by its component,
        // then by (0, 0, 1) by its item.
        let peg = &objects[1].mesh;
        assert_eq!(peg.positions[0], [1.5, 1.5, 1.0]);
        assert_eq!(peg.positions[6], [2.5, 2.5, 3.0]);
        assert_eq!(peg.faces[0], [0, 2, 1]);
        assert_usable(&objects);
    }

    #[test]
    fn rotated_box_fixture_uses_row_vectors() {
        let objects = read(&fixture("rotated_box.3mf")).expect("valid");
        assert_eq!(objects.len(), 1);
        assert_eq!(objects[0].name, "Box-7");
        let m = &objects[0].mesh;
        assert_eq!(m.faces.len(), 12);
        // (x, y, z) -> (10 - y, 20 + x, 30 + z): a 90° turn about z, then a move.
        let corners =
            [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        for (k, p) in
            corners.iter().chain(&corners.map(|c| [c[0], c[1], 1.0])).enumerate()
        {
            assert_eq!(m.positions[k], [10.0 - p[1], 20.0 + p[0], 30.0 + p[2]], "{k}");
        }
        assert_eq!(m.positions[6], [9.0, 22.0, 31.0]);
    }

    #[test]
    fn production_path_fixture() {
        let objects = read(&fixture("production_path.3mf")).expect("valid");
        let names: Vec<&str> = objects.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["Tet", "Peg"]);
        assert_eq!(objects[0].mesh.faces.len(), 4);
        assert_eq!(objects[1].mesh.faces.len(), 12);
        assert_eq!(objects[1].mesh.positions[6], [6.0, 1.0, 1.0]);
    }

    #[test]
    fn bad_fixtures() {
        let cases = [
            ("not_a_zip.3mf", ErrorKind::Parse, "not a readable zip"),
            ("truncated.3mf", ErrorKind::Parse, "not a readable zip"),
            ("missing_model.3mf", ErrorKind::Parse, "/3D/3dmodel.model is missing"),
            ("index_out_of_range.3mf", ErrorKind::InvalidMesh, "triangle 3: v3 = 4"),
            ("component_cycle.3mf", ErrorKind::InvalidMesh, "cycle: object 1 -> 2 -> 1"),
            (
                "unknown_objectid.3mf",
                ErrorKind::InvalidMesh,
                "objectid 9 names no object",
            ),
            ("nan_coordinate.3mf", ErrorKind::InvalidMesh, "non-finite"),
            ("doctype_entities.3mf", ErrorKind::Parse, "DOCTYPE"),
            ("zip_bomb.3mf", ErrorKind::Parse, "expands to more than 33554432 bytes"),
        ];
        for (name, kind, contains) in cases {
            let e = read(&fixture(&format!("bad/{name}"))).expect_err(name);
            assert_eq!(e.kind, kind, "{name}: {e}");
            assert!(e.message.contains(contains), "{name}: {e}");
        }
        let e = read(&fixture("bad/index_out_of_range.3mf")).expect_err("index");
        assert!(e.message.starts_with("/3D/3dmodel.model, byte "), "{e}");
    }

    #[test]
    fn zip_bomb_fails_at_the_limit_not_after() {
        let zeros = vec![0u8; 4 << 20];
        let bytes = zip_of(
            &[("_rels/.rels", REL.as_bytes()), ("3D/3dmodel.model", &zeros)],
            CompressionMethod::Deflated,
        );
        assert!(bytes.len() < 64 << 10, "{}", bytes.len());
        let small =
            Limits { max_part: 1 << 30, min_part: 1 << 20, max_ratio: 10, ..LIMITS };
        let e = read_with(&bytes, &small).expect_err("bomb");
        assert!(e.message.contains("expands to more than 1048576 bytes"), "{e}");
        // Under the real limits 4 MiB is allowed: it then fails as XML, not as a bomb.
        let e = err(&bytes);
        assert!(!e.message.contains("expands"), "{e}");
        // The absolute cap wins over the ratio.
        let capped =
            Limits { max_part: 1000, min_part: 1 << 20, max_ratio: 1000, ..LIMITS };
        let e = read_with(&bytes, &capped).expect_err("cap");
        assert!(e.message.contains("more than 1000 bytes"), "{e}");
        assert_eq!(LIMITS.part(1), 32 << 20);
        assert_eq!(LIMITS.part(1 << 20), 100 << 20);
        assert_eq!(LIMITS.part(u64::MAX), 2 << 30);
    }

    #[test]
    fn nested_components_compose_child_first() {
        // Object 1: a tetrahedron. Object 2: object 1 moved by (1, 0, 0). Object 3:
        // object 2 turned 90° about z ((x, y, z) -> (-y, x, z)). Item: object 3
        // scaled by 2 in z, then moved by (0, 0, 5).
        let res = format!(
            "<object id=\"1\">{}</object>\
             <object id=\"2\"><components><component objectid=\"1\" \
             transform=\"1 0 0 0 1 0 0 0 1 1 0 0\"/></components></object>\
             <object id=\"3\" name=\"Turned\"><components><component objectid=\"2\" \
             transform=\"0 1 0 -1 0 0 0 0 1 0 0 0\"/></components></object>",
            tet()
        );
        let item = "<item objectid=\"3\" transform=\"1 0 0 0 1 0 0 0 2 0 0 5\"/>";
        let objects = read(&package(&model(&res, item))).expect("valid");
        assert_eq!(objects.len(), 1);
        let m = &objects[0].mesh;
        assert_eq!(objects[0].name, "Turned");
        let expect = |p: [f64; 3]| {
            let q = [p[0] + 1.0, p[1], p[2]]; // object 2
            let r = [-q[1], q[0], q[2]]; // object 3
            [r[0], r[1], 2.0 * r[2] + 5.0] // item
        };
        for (k, &p) in TET_V.iter().enumerate() {
            assert_eq!(m.positions[k], expect(p), "{k}");
        }
        assert_eq!(m.positions[1], [0.0, 2.0, 5.0]);
        assert_eq!(m.positions[3], [0.0, 1.0, 7.0]);
        assert_eq!(m.faces, TET_T.to_vec());
    }

    #[test]
    fn several_components_offset_their_indices() {
        let res = format!(
            "<object id=\"1\">{}</object><object id=\"2\"><components>\
             <component objectid=\"1\"/><component objectid=\"1\" \
             transform=\"1 0 0 0 1 0 0 0 1 3 0 0\"/></components></object>",
            tet()
        );
        let objects = read(&package(&model(&res, "<item objectid=\"2\"/>"))).expect("ok");
        let m = &objects[0].mesh;
        assert_eq!((m.positions.len(), m.faces.len()), (8, 8));
        assert_eq!(m.faces[4], [4, 6, 5]);
        assert_eq!(m.positions[5], [4.0, 0.0, 0.0]);
        assert_eq!(objects[0].name, "object2");
    }

    #[test]
    fn names_fall_back_and_stay_unique() {
        let res = format!(
            "<object id=\"1\" name=\"a b/c\">{t}</object><object id=\"4\">{t}</object>",
            t = tet()
        );
        let build = "<item objectid=\"1\"/><item objectid=\"1\" partnumber=\"ignored\"/>\
            <item objectid=\"4\"/><item objectid=\"4\" partnumber=\"P-1\"/>";
        let objects = read(&package(&model(&res, build))).expect("valid");
        let names: Vec<&str> = objects.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["a_b_c", "a_b_c-2", "object4", "P-1"]);
    }

    #[test]
    fn all_object_types_are_read_and_units_kept() {
        let mut res = String::new();
        let mut build = String::new();
        for (i, ty) in
            ["model", "solidsupport", "support", "surface", "other"].iter().enumerate()
        {
            res += &format!(
                "<object id=\"{}\" type=\"{ty}\" name=\"{ty}\">{}</object>",
                i + 1,
                tet()
            );
            build += &format!("<item objectid=\"{}\"/>", i + 1);
        }
        let xml = model(&res, &build).replace("millimeter", "inch");
        let objects = read(&package(&xml)).expect("valid");
        assert_eq!(objects.len(), 5);
        assert_eq!(objects[2].name, "support");
        assert_eq!(objects[4].mesh.positions, TET_V.to_vec());
    }

    #[test]
    fn cycles_depth_and_blowups_fail_fast() {
        // A self-reference and a longer cycle.
        let res = "<object id=\"1\"><components><component objectid=\"1\"/></components></object>";
        let e = err(&package(&model(res, "<item objectid=\"1\"/>")));
        assert!(e.message.contains("cycle: object 1 -> 1"), "{e}");
        // A chain deeper than the limit.
        let mut res = format!("<object id=\"1\">{}</object>", tet());
        for id in 2..=40 {
            res += &format!(
                "<object id=\"{id}\"><components><component objectid=\"{}\"/>\
                 </components></object>",
                id - 1
            );
        }
        let e = err(&package(&model(&res, "<item objectid=\"40\"/>")));
        assert!(e.message.contains("deeper than 32"), "{e}");
        assert_eq!(e.kind, ErrorKind::InvalidMesh);
        // 2^30 instances of a tetrahedron: counted (memoized), refused, never built.
        let doubling = |leaf: &str| {
            let mut res = format!("<object id=\"1\">{leaf}</object>");
            for id in 2..=31 {
                res += &format!(
                    "<object id=\"{id}\"><components><component objectid=\"{p}\"/>\
                     <component objectid=\"{p}\"/></components></object>",
                    p = id - 1
                );
            }
            package(&model(&res, "<item objectid=\"31\"/>"))
        };
        let e = err(&doubling(&tet()));
        assert!(e.message.contains("4294967296 triangles"), "{e}");
        // The same with an empty mesh: no triangles, but still a billion instances.
        let e = err(&doubling(&format!("{}<!-- -->", mesh(&TET_V, &[]))));
        assert!(e.message.contains("no triangles"), "{e}");
        let res = format!("<object id=\"1\">{}</object>", mesh(&[], &[]))
            + &(2..=31)
                .map(|id| {
                    format!(
                        "<object id=\"{id}\"><components><component objectid=\"{p}\"/>\
                     <component objectid=\"{p}\"/></components></object>",
                        p = id - 1
                    )
                })
                .collect::<String>()
            + &format!("<object id=\"99\">{}</object>", tet())
            + "<object id=\"100\"><components><component objectid=\"31\"/>\
               <component objectid=\"99\"/></components></object>";
        let e = err(&package(&model(&res, "<item objectid=\"100\"/>")));
        assert!(e.message.contains("object instances"), "{e}");
    }

    #[test]
    fn scene_triangle_cap() {
        let res = format!("<object id=\"1\">{}</object>", tet());
        let build = "<item objectid=\"1\"/>".repeat(3);
        let bytes = package(&model(&res, &build));
        assert_eq!(read(&bytes).expect("fits").len(), 3);
        let small = Limits { max_triangles: 11, ..LIMITS };
        let e = read_with(&bytes, &small).expect_err("12 > 11");
        assert!(e.message.contains("12 triangles, more than the 11"), "{e}");
    }

    #[test]
    fn root_part_from_rels_or_default() {
        let xml = model(
            &format!("<object id=\"1\">{}</object>", tet()),
            "<item objectid=\"1\"/>",
        );
        // A Target with another name, matched case-insensitively and percent-decoded.
        let rels = REL.replace("/3D/3dmodel.model", "/3D/My%20Model.MODEL");
        let bytes = zip_of(
            &[("_rels/.rels", rels.as_bytes()), ("3D/my model.model", xml.as_bytes())],
            CompressionMethod::Stored,
        );
        assert_eq!(read(&bytes).expect("valid").len(), 1);
        // No _rels/.rels, or one without a model relationship: 3D/3dmodel.model.
        let bytes =
            zip_of(&[("3D/3dmodel.model", xml.as_bytes())], CompressionMethod::Stored);
        assert_eq!(read(&bytes).expect("valid").len(), 1);
        let other = REL.replace("2013/01/3dmodel", "2013/01/thumbnail");
        let bytes = zip_of(
            &[("_rels/.rels", other.as_bytes()), ("3D/3dmodel.model", xml.as_bytes())],
            CompressionMethod::Deflated,
        );
        assert_eq!(read(&bytes).expect("valid").len(), 1);
        // A target that climbs out of the package is refused, never looked for.
        let up = REL.replace("/3D/3dmodel.model", "/../../etc/passwd");
        let bytes = zip_of(&[("_rels/.rels", up.as_bytes())], CompressionMethod::Stored);
        let e = err(&bytes);
        assert!(e.message.contains("not a valid part name"), "{e}");
        // A DOCTYPE in the relationships part is refused too.
        let dtd = format!("<!DOCTYPE r [<!ENTITY x SYSTEM \"/etc/passwd\">]>{REL}");
        let bytes = zip_of(&[("_rels/.rels", dtd.as_bytes())], CompressionMethod::Stored);
        assert!(err(&bytes).message.contains("DOCTYPE"));
    }

    #[test]
    fn production_paths_stay_inside_the_package() {
        let item = |path: &str| format!("<item objectid=\"1\" p:path=\"{path}\"/>");
        for (path, contains) in [
            ("/../outside.model", "not a valid part name"),
            ("/3D/none.model", "p:path names the part /3D/none.model, which is not in"),
            ("/3D/3dmodel.model", "objectid 1 names no object"),
        ] {
            let e = err(&package(&model("", &item(path))));
            assert!(e.message.contains(contains), "{path}: {e}");
        }
        // A path back to the root part itself is fine (read once).
        let res = format!("<object id=\"1\">{}</object>", tet());
        let objects =
            read(&package(&model(&res, &item("/3D/3dmodel.model")))).expect("ok");
        assert_eq!(objects.len(), 1);
    }

    #[test]
    fn required_extensions() {
        let res = format!("<object id=\"1\">{}</object>", tet());
        let xml = model(&res, "<item objectid=\"1\"/>");
        let ok = xml.replace("xmlns:p=", "requiredextensions=\"p\" xmlns:p=");
        assert!(read(&package(&ok)).is_ok());
        let beam = xml.replace(
            "xmlns:p=",
            "requiredextensions=\"b\" xmlns:b=\"http://schemas.microsoft.com/\
             3dmanufacturing/beamlattice/2017/02\" xmlns:p=",
        );
        let e = err(&package(&beam));
        assert!(
            e.message.contains("beamlattice/2017/02 ('b'), which meshfix does not"),
            "{e}"
        );
        let undeclared = xml.replace("xmlns:p=", "requiredextensions=\"q\" xmlns:p=");
        assert!(err(&package(&undeclared)).message.contains("undeclared prefix 'q'"));
    }

    #[test]
    fn malformed_xml_and_attributes() {
        let t = tet();
        let core = std::str::from_utf8(CORE_NS).unwrap();
        let one = |body: &str| format!("<object id=\"1\">{body}</object>");
        let item = "<item objectid=\"1\"/>";
        let with_item =
            |attrs: &str| model(&one(&t), &format!("<item objectid=\"1\" {attrs}/>"));
        let vertex = |v: &str| one(&format!("<mesh><vertices>{v}</vertices></mesh>"));
        let cases = [
            (
                format!(
                    "<model xmlns=\"{core}\"><resources><object id=\"1\"></resources>"
                ),
                "malformed XML",
            ),
            ("<solid/>".to_string(), "root element is <solid>"),
            (String::new(), "no <model> element"),
            (model(&format!("<object>{t}</object>"), ""), "<object> has no 'id'"),
            (
                model(&format!("<object id=\"x\">{t}</object>"), ""),
                "id='x' is not a resource id",
            ),
            (model(&one(&t), "<item/>"), "<item> has no 'objectid'"),
            (model(&vertex("<vertex x=\"0\" y=\"0\"/>"), ""), "<vertex> has no 'z'"),
            (
                model(&vertex("<vertex x=\"0\" y=\"1,5\" z=\"0\"/>"), ""),
                "y='1,5' is not a number",
            ),
            (
                model(&vertex("<vertex x=\"0\" y=\"0\" z=\"-inf\"/>"), ""),
                "non-finite coordinate z='-inf'",
            ),
            (
                model(&one(&t.replace("v1=\"0\"", "v1=\"-1\"")), item),
                "v1='-1' is not a vertex index",
            ),
            (with_item("transform=\"1 0 0\""), "has 3 numbers, expected 12"),
            (
                with_item("transform=\"1 0 0 0 1 0 0 0 1 0 0 inf\""),
                "non-finite number 'inf'",
            ),
            (with_item("transform=\"1 0 0 0 1 0 0 0 1 0 0 x\""), "'x' is not a number"),
            (model(&format!("{}{}", one(&t), one(&t)), ""), "object id 1 is repeated"),
            (model("<object id=\"1\"/>", item), "neither a <mesh> nor <components>"),
            (model(&one(&t), ""), "<build> has no items"),
            (
                model(&format!("<object id=\"1\" name=\"&bogus;\">{t}</object>"), ""),
                "bad attribute value",
            ),
            (model(&one(&format!("{t}{t}")), item), "more than one <mesh>/<components>"),
            (model(&one(&t), item).replace("</build></model>", ""), "ends inside 2 open"),
        ];
        for (xml, contains) in cases {
            let e = err(&package(&xml));
            assert!(e.message.contains(contains), "{contains}: {e}");
            assert!(e.message.starts_with("/3D/3dmodel.model"), "{e}");
        }
        // The byte offset is within the decompressed part.
        let bad_end = format!("<model xmlns=\"{core}\">\n</b>");
        let e = err(&package(&bad_end));
        let at = bad_end.find("</b>").expect("end tag");
        let start = format!("/3D/3dmodel.model, byte {at}: malformed XML");
        assert!(e.message.starts_with(&start), "{e}");
        let e = err(&package(&model(&one(&mesh(&TET_V, &[[0, 1, 9]])), item)));
        let at =
            model(&one(&mesh(&TET_V, &[]).replace("<triangles>", "<triangles>#")), item);
        let at = at.find('#').expect("marker");
        assert!(e.message.contains(&format!("byte {at}: object 1, triangle 0")), "{e}");
    }

    #[test]
    fn character_references_and_prefixed_core_elements() {
        // Character references in values; the core namespace under a prefix; an
        // element of another namespace named like a core one is skipped.
        let xml = format!(
            "<c:model xmlns:c=\"{}\" xmlns:x=\"urn:other\"><c:resources>\
             <c:object id=\"&#49;\" name=\"A&amp;B\"><c:mesh><c:vertices>\
             <c:vertex x=\"0\" y=\"0\" z=\"0\"/><c:vertex x=\"1\" y=\"0\" z=\"0\"/>\
             <c:vertex x=\"0\" y=\"1\" z=\"0\"/><x:vertex x=\"9\" y=\"9\" z=\"9\"/>\
             </c:vertices><c:triangles><c:triangle v1=\"0\" v2=\"1\" v3=\"2\"/>\
             </c:triangles></c:mesh></c:object></c:resources><c:build>\
             <c:item objectid=\"1\"/></c:build></c:model>",
            std::str::from_utf8(CORE_NS).unwrap()
        );
        let objects = read(&package(&xml)).expect("valid");
        assert_eq!(objects[0].name, "A_B");
        assert_eq!(objects[0].mesh.positions.len(), 3);
    }

    #[test]
    fn unreadable_entries() {
        let xml = model(
            &format!("<object id=\"1\">{}</object>", tet()),
            "<item objectid=\"1\"/>",
        );
        let mut bytes =
            zip_of(&[("3D/3dmodel.model", xml.as_bytes())], CompressionMethod::Stored);
        // Corrupt one byte of the stored model: the CRC check fails.
        let at = bytes.windows(6).position(|w| w == b"<model").expect("stored");
        bytes[at + 1] = b'M';
        let e = err(&bytes);
        assert!(e.message.contains("/3D/3dmodel.model: the part cannot be read"), "{e}");
        let e = err(b"");
        assert_eq!(e.kind, ErrorKind::Parse);
    }

    /// Truncations and random byte changes of a valid package (and of its model XML,
    /// repackaged) never panic, and whatever reads is usable.
    #[test]
    fn corrupted_packages_never_panic() {
        let good = fixture("two_parts.3mf");
        for end in 0..good.len() {
            if let Ok(objects) = read(&good[..end]) {
                assert_usable(&objects);
            }
        }
        let mut next = crate::io::test_util::xorshift(0x9e37_79b9_7f4a_7c15);
        let special = [0u8, 0xff, b'<', b'>', b'"', b'/', b'&', b'9', b'-', b' ', b'P'];
        let mut mutate =
            |bytes: &[u8]| crate::io::test_util::corrupt(bytes, &mut next, &special);
        let mut read_ok = 0;
        for _ in 0..1500 {
            if let Ok(objects) = read(&mutate(&good)) {
                assert_usable(&objects);
                read_ok += 1;
            }
        }
        let res = format!(
            "<object id=\"1\" name=\"T\">{}</object><object id=\"2\"><components>\
             <component objectid=\"1\" transform=\"0 1 0 -1 0 0 0 0 1 1 2 3\"/>\
             </components></object>",
            tet()
        );
        let xml = model(&res, "<item objectid=\"2\"/><item objectid=\"1\"/>");
        for _ in 0..1500 {
            let bytes = zip_of(
                &[("3D/3dmodel.model", &mutate(xml.as_bytes()))],
                CompressionMethod::Stored,
            );
            if let Ok(objects) = read(&bytes) {
                assert_usable(&objects);
                read_ok += 1;
            }
        }
        assert!(read_ok > 0, "some mutations (in unimportant bytes) still read");
    }
}
