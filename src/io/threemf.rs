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
const MAX_INSTANCES: u64 = 1_000_000;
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
                if attrs.get("Type").as_deref() == Some(MODEL_REL_TYPE) {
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
                        let p = vertex(&r, &e, part, pos, *id, m.positions.len())?;
                        m.positions.push(p);
                        Tag::Other
                    }
                    (Some(Tag::Triangles), b"triangle") => {
                        let Some((id, Object { body: Body::Mesh(m), name, .. })) =
                            current.as_mut()
                        else {
                            return Err(err(pos, "<triangle> outside a mesh".into()));
                        };
                        let a = Attrs::of(&r, &e, part, pos)?;
                        let t = m.faces.len();
                        let nv = m.positions.len();
                        let mut f = [0u32; 3];
                        for (k, key) in ["v1", "v2", "v3"].into_iter().enumerate() {
                            let v = a.required(key, "triangle")?;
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
            Event::End(_) => {
                if stack.pop() == Some(Tag::Object) {
                    if let Some((id, obj)) = current.take() {
                        model.objects.insert(id, obj);
                    }
                }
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
    r: &NsReader<&[u8]>,
    e: &BytesStart<'_>,
    part: &str,
    pos: u64,
    id: u32,
    i: usize,
) -> Result<[f64; 3], FormatError> {
    let a = Attrs::of(r, e, part, pos)?;
    let mut p = [0.0; 3];
    for (c, key) in p.iter_mut().zip(["x", "y", "z"]) {
        let v = a.required(key, "vertex")?;
        *c = v.trim().parse::<f64>().map_err(|_| {
            a.err(format!("object {id}, vertex {i}: {key}='{v}' is not a number"))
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
