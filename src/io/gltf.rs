//! glTF 2.0 reader (`.gltf` JSON and `.glb` binary): every mesh instance of the
//! default scene as one [`SceneObject`].
//!
//! # Crate choice
//!
//! The JSON is parsed with `serde_json` (already a dependency) into the minimal serde
//! structs below, not with the `gltf` crate. We need only nodes, meshes, accessors,
//! buffer views and buffers; every count, offset and index in them is untrusted and
//! is checked here against the bytes that exist, with checked arithmetic, so a
//! validating wrapper would not save us any of that work. The `gltf` crate's buffer
//! and accessor helpers (`Reader`, `util::accessor`) index slices directly and assume
//! a validated document; its validation is a separate pass whose coverage we would
//! have to audit; and its `import` feature opens files itself, which we must control.
//! With our own structs, the whole attack surface is this file plus `serde_json`
//! (whose nesting limit of 128 levels prevents a stack overflow on deep JSON).
//!
//! # Shapes and conventions
//!
//! glTF is right-handed, +Y up, in metres; meshfix keeps the coordinates as the file
//! gives them (no axis swap, no unit change), with every node transform applied in
//! `f64`. Each object's mesh is the triangles of all the triangle primitives of that
//! node's mesh, one after the other (each primitive's vertices appended, its indices
//! offset), not welded. Faces keep the file's winding (counter-clockwise is the
//! front), except under a node whose world transform has a negative determinant
//! (a mirror): the spec then reads the triangles as clockwise, so we reverse them to
//! keep outward faces counter-clockwise, as [`TriMesh`] expects.
//!
//! # What is read
//!
//! - The default scene: `scene`, else scene 0, else (no `scenes`) every root node.
//!   The node hierarchy is walked with `matrix` or `translation`/`rotation`/`scale`
//!   (`T·R·S`; the quaternion is normalized) composed parent·child; a mesh used by
//!   three nodes gives three objects. The name is the node's name, else the mesh's,
//!   else `node{index}`, made unique by [`unique_name`].
//! - Primitive modes 4 (triangles, the default), 5 (strip, alternate triangles
//!   reversed as the spec says; strip triangles that repeat a vertex index, the usual
//!   stitches between strips, are dropped) and 6 (fan). Points and lines primitives
//!   are skipped; a scene with no triangle at all is an error.
//! - Indexed (u8, u16, u32) and non-indexed primitives. `POSITION` as `f32` `VEC3`
//!   (the spec's type), or as (normalized) `i8`/`u8`/`i16`/`u16` (`KHR_mesh_quantization`).
//!   `byteStride`, accessor and buffer-view offsets, and sparse accessors (for
//!   `POSITION` and indices; an accessor without `bufferView` starts as zeros).
//! - Buffers: the GLB `BIN` chunk (buffer 0 when its `uri` is absent); data URIs
//!   `data:application/octet-stream;base64,…` and `data:application/gltf-buffer;base64,…`;
//!   relative external files, only when a `base` folder is given (see [`read`]).
//!
//! Morph targets, skins, `EXT_mesh_gpu_instancing` and everything about materials and
//! textures are ignored (images are never opened). Required extensions other than
//! `KHR_mesh_quantization` and those that only change materials, textures or lights
//! (Draco and meshopt compression among them) are refused.
//!
//! # Safety
//!
//! Nothing is allocated from an untrusted count before the bytes it describes are
//! known to exist (an accessor without a buffer view may not have more elements than
//! the file has bytes); a node with two parents, a cycle, or a scene root that is a
//! child is an error; the walk is iterative and depth-limited; the scene may not
//! expand to more than [`MAX_SCENE_TRIANGLES`] triangles (nor three times as many
//! vertices); every coordinate must be finite after the transform.

use std::borrow::Cow;
use std::collections::{BTreeMap, HashSet};
use std::io::Read;
use std::path::Path;

use serde::Deserialize;

use super::scene::{unique_name, SceneObject, MAX_SCENE_TRIANGLES};
use super::text::show;
use crate::error::FormatError;
use crate::mesh::TriMesh;

/// GLB magic, `glTF` read as a little-endian u32.
const GLB_MAGIC: &[u8; 4] = b"glTF";
/// GLB chunk type of the JSON chunk (`JSON`).
const CHUNK_JSON: u32 = 0x4E4F_534A;
/// GLB chunk type of the binary chunk (`BIN\0`).
const CHUNK_BIN: u32 = 0x004E_4942;
/// The deepest node hierarchy accepted (real files stay far below; the walk is
/// iterative, so this is a sanity limit, not a stack guard).
const MAX_DEPTH: usize = 4096;

/// The most accessor elements (positions, indices, sparse values) decoded for one
/// file of at most `max_triangles` triangles (and `3 × max_triangles` vertices, a
/// triangle soup): twice what the largest such scene needs, so that a small file
/// cannot make the reader decode the same bytes over and over.
fn decode_budget(max_triangles: usize) -> u64 {
    12 * max_triangles as u64
}

/// Extensions that a file may require without changing its geometry (exact names).
const HARMLESS_EXTENSIONS: &[&str] = &[
    "KHR_mesh_quantization",
    "KHR_lights_punctual",
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "EXT_texture_webp",
    "EXT_texture_avif",
];

/// Every mesh instance of a glTF 2.0 scene. `bytes` is the whole `.gltf` (JSON) or
/// `.glb` file; `base` is the folder of that file, from which relative external buffer
/// URIs may be read (None: external buffers are refused).
///
/// A file starting with the GLB magic `glTF` is read as GLB, anything else as JSON.
/// An external buffer is read only if its URI, percent-decoded, is a relative path
/// without a scheme, `..` component, backslash or query, and it resolves (after
/// following links) to a regular file inside `base` (after following links) that is
/// at least `byteLength` long; only `byteLength` bytes are read.
pub fn read(bytes: &[u8], base: Option<&Path>) -> Result<Vec<SceneObject>, FormatError> {
    read_limited(bytes, base, MAX_SCENE_TRIANGLES)
}

/// [`read`] with the scene's triangle limit as a parameter (tests use a small one).
fn read_limited(
    bytes: &[u8],
    base: Option<&Path>,
    max_triangles: usize,
) -> Result<Vec<SceneObject>, FormatError> {
    if bytes.is_empty() {
        return Err(FormatError::parse("the file is empty"));
    }
    let (root, bin) = if bytes.starts_with(GLB_MAGIC) {
        let glb = split_glb(bytes)?;
        let root = parse_json(glb.json).map_err(|e| {
            // serde_json's message has the line and column within the chunk.
            let message = format!("GLB JSON chunk: {}", e.message);
            FormatError { message, line: None, ..e }.at_offset(glb.json_offset)
        })?;
        (root, glb.bin)
    } else {
        (parse_json(bytes)?, None)
    };
    check_header(&root)?;
    let mut buffers =
        Buffers { slots: (0..root.buffers.len()).map(|_| None).collect(), bin, base };
    Scene {
        root: &root,
        buffers: &mut buffers,
        file_len: bytes.len(),
        max_triangles,
        budget: decode_budget(max_triangles),
    }
    .objects()
}

// ---------------------------------------------------------------------------------------
// JSON structs: only what the reader uses; unknown fields are ignored.
// ---------------------------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Root {
    asset: Option<Asset>,
    scene: Option<usize>,
    #[serde(default)]
    scenes: Vec<SceneDef>,
    #[serde(default)]
    nodes: Vec<Node>,
    #[serde(default)]
    meshes: Vec<Mesh>,
    #[serde(default)]
    accessors: Vec<Accessor>,
    #[serde(default)]
    buffer_views: Vec<BufferView>,
    #[serde(default)]
    buffers: Vec<Buffer>,
    #[serde(default)]
    extensions_required: Vec<String>,
}

#[derive(Deserialize)]
struct Asset {
    version: Option<String>,
}

#[derive(Deserialize)]
struct SceneDef {
    #[serde(default)]
    nodes: Vec<usize>,
}

#[derive(Deserialize)]
struct Node {
    name: Option<String>,
    mesh: Option<usize>,
    #[serde(default)]
    children: Vec<usize>,
    matrix: Option<[f64; 16]>,
    translation: Option<[f64; 3]>,
    rotation: Option<[f64; 4]>,
    scale: Option<[f64; 3]>,
}

#[derive(Deserialize)]
struct Mesh {
    name: Option<String>,
    #[serde(default)]
    primitives: Vec<Primitive>,
}

#[derive(Deserialize)]
struct Primitive {
    #[serde(default)]
    attributes: BTreeMap<String, usize>,
    indices: Option<usize>,
    mode: Option<u32>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Accessor {
    buffer_view: Option<usize>,
    #[serde(default)]
    byte_offset: u64,
    component_type: u32,
    #[serde(default)]
    normalized: bool,
    count: u64,
    #[serde(rename = "type")]
    kind: String,
    sparse: Option<Sparse>,
}

#[derive(Deserialize)]
struct Sparse {
    count: u64,
    indices: SparseIndices,
    values: SparseValues,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct SparseIndices {
    buffer_view: usize,
    #[serde(default)]
    byte_offset: u64,
    component_type: u32,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct SparseValues {
    buffer_view: usize,
    #[serde(default)]
    byte_offset: u64,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct BufferView {
    buffer: usize,
    #[serde(default)]
    byte_offset: u64,
    byte_length: u64,
    byte_stride: Option<u64>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Buffer {
    uri: Option<String>,
    byte_length: u64,
}

fn parse_json(bytes: &[u8]) -> Result<Root, FormatError> {
    // GLB JSON chunks are padded with spaces; some writers pad with NULs.
    let end = bytes.iter().rposition(|&b| b != 0 && b != b' ').map_or(0, |i| i + 1);
    serde_json::from_slice(&bytes[..end]).map_err(|e| {
        let line = e.line() as u64;
        let message =
            if bytes.first().is_some_and(|&b| b == b'{' || b.is_ascii_whitespace()) {
                format!("not valid glTF JSON: {e}")
            } else {
                format!("not a glTF file (neither GLB nor JSON): {e}")
            };
        let err = FormatError::parse(message);
        if line > 0 {
            err.at_line(line)
        } else {
            err
        }
    })
}

fn check_header(root: &Root) -> Result<(), FormatError> {
    let version = root.asset.as_ref().and_then(|a| a.version.as_deref());
    match version {
        Some(v) if v.starts_with("2.") => {}
        Some(v) => {
            return Err(FormatError::parse(format!(
                "glTF version '{}' is not supported (only 2.x)",
                show(v.as_bytes())
            )))
        }
        None => return Err(FormatError::parse("not a glTF 2.0 file: no asset.version")),
    }
    for ext in &root.extensions_required {
        let harmless = HARMLESS_EXTENSIONS.contains(&ext.as_str())
            || ext.starts_with("KHR_materials_");
        if !harmless {
            return Err(FormatError::parse(format!(
                "the file requires the extension {}, which meshfix does not support",
                show(ext.as_bytes())
            )));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// GLB container
// ---------------------------------------------------------------------------------------

struct Glb<'a> {
    json: &'a [u8],
    json_offset: u64,
    /// The BIN chunk's data and its offset in the file.
    bin: Option<(&'a [u8], u64)>,
}

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b: [u8; 4] = bytes.get(at..at.checked_add(4)?)?.try_into().ok()?;
    Some(u32::from_le_bytes(b))
}

/// Splits a GLB file into its JSON and BIN chunks, checking the header and every chunk
/// against the real length.
fn split_glb(bytes: &[u8]) -> Result<Glb<'_>, FormatError> {
    let (Some(version), Some(length)) = (u32_at(bytes, 4), u32_at(bytes, 8)) else {
        return Err(FormatError::parse(format!(
            "GLB file truncated: {} bytes, shorter than the 12-byte header",
            bytes.len()
        )));
    };
    if version != 2 {
        return Err(FormatError::parse(format!(
            "GLB version {version} is not supported (only 2)"
        ))
        .at_offset(4));
    }
    if length as u64 != bytes.len() as u64 {
        let what =
            if (length as u64) > bytes.len() as u64 { "truncated" } else { "too long" };
        return Err(FormatError::parse(format!(
            "GLB file {what}: the header says {length} bytes but the file has {}",
            bytes.len()
        ))
        .at_offset(8));
    }
    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    let mut index = 0usize;
    while at < bytes.len() {
        let (Some(len), Some(kind)) = (u32_at(bytes, at), u32_at(bytes, at + 4)) else {
            return Err(FormatError::parse(format!(
                "GLB chunk {index}: header truncated ({} bytes left, 8 needed)",
                bytes.len() - at
            ))
            .at_offset(at as u64));
        };
        let start = at + 8;
        let end = start
            .checked_add(len as usize)
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| {
                FormatError::parse(format!(
                    "GLB chunk {index}: length {len} runs past the end of the file ({} \
                     bytes left)",
                    bytes.len() - start
                ))
                .at_offset(at as u64)
            })?;
        if len % 4 != 0 {
            return Err(FormatError::parse(format!(
                "GLB chunk {index}: length {len} is not a multiple of 4 (chunks must be \
                 4-byte aligned)"
            ))
            .at_offset(at as u64));
        }
        let data = &bytes[start..end];
        match (index, kind) {
            (0, CHUNK_JSON) => json = Some((data, start as u64)),
            (0, _) => {
                return Err(FormatError::parse(format!(
                    "GLB chunk 0 has type 0x{kind:08x}, not JSON"
                ))
                .at_offset(at as u64 + 4))
            }
            (_, CHUNK_JSON) => {
                return Err(FormatError::parse("GLB has a second JSON chunk")
                    .at_offset(at as u64 + 4))
            }
            (_, CHUNK_BIN) if bin.is_some() => {
                return Err(FormatError::parse("GLB has a second BIN chunk")
                    .at_offset(at as u64 + 4))
            }
            (_, CHUNK_BIN) => bin = Some((data, start as u64)),
            _ => {} // Unknown chunk types must be ignored.
        }
        at = end;
        index += 1;
    }
    let Some((json, json_offset)) = json else {
        return Err(FormatError::parse("GLB has no JSON chunk").at_offset(12));
    };
    Ok(Glb { json, json_offset, bin })
}

// ---------------------------------------------------------------------------------------
// Buffers
// ---------------------------------------------------------------------------------------

/// A buffer's bytes and, for the GLB BIN chunk, their offset in the file.
type Resolved<'a> = (Cow<'a, [u8]>, Option<u64>);

struct Buffers<'a, 'p> {
    /// Resolved data of each buffer, exactly `byteLength` bytes, and its offset in the
    /// file (GLB BIN only); `None` until first used.
    slots: Vec<Option<Resolved<'a>>>,
    bin: Option<(&'a [u8], u64)>,
    base: Option<&'p Path>,
}

impl<'a> Buffers<'a, '_> {
    /// Resolves buffer `i` (once).
    fn load(&mut self, root: &Root, i: usize) -> Result<(), FormatError> {
        let Some(def) = root.buffers.get(i) else {
            return Err(FormatError::parse(format!(
                "buffer {i} does not exist ({} buffers)",
                root.buffers.len()
            )));
        };
        if self.slots[i].is_some() {
            return Ok(());
        }
        let want = def.byte_length;
        let ctx = format!("buffer {i}");
        let slot = match def.uri.as_deref() {
            None => match (i, self.bin) {
                (0, Some((data, offset))) => {
                    // The chunk may have up to 3 bytes of padding past byteLength.
                    if (data.len() as u64) < want {
                        return Err(FormatError::parse(format!(
                            "{ctx}: byteLength {want} but the GLB BIN chunk has only {} \
                             bytes",
                            data.len()
                        ))
                        .at_offset(offset.saturating_sub(8)));
                    }
                    (Cow::Borrowed(&data[..want as usize]), Some(offset))
                }
                (0, None) => {
                    return Err(FormatError::parse(format!(
                        "{ctx} has no uri and the file has no GLB BIN chunk"
                    )))
                }
                _ => {
                    return Err(FormatError::parse(format!(
                        "{ctx} has no uri (only buffer 0 of a GLB may use the BIN chunk)"
                    )))
                }
            },
            Some(uri) if uri.starts_with("data:") => {
                (Cow::Owned(decode_data_uri(uri, want, &ctx)?), None)
            }
            Some(uri) => (Cow::Owned(read_external(uri, want, self.base, &ctx)?), None),
        };
        self.slots[i] = Some(slot);
        Ok(())
    }

    /// Buffer `i`, which [`Buffers::load`] resolved.
    fn get(&self, i: usize) -> (&[u8], Option<u64>) {
        match self.slots.get(i) {
            Some(Some((data, offset))) => (data, *offset),
            _ => (&[], None),
        }
    }
}

/// Decodes a base64 data URI of one of the two buffer MIME types, at least `want`
/// bytes long (the first `want` are kept).
fn decode_data_uri(uri: &str, want: u64, ctx: &str) -> Result<Vec<u8>, FormatError> {
    let payload =
        ["data:application/octet-stream;base64,", "data:application/gltf-buffer;base64,"]
            .iter()
            .find_map(|p| uri.strip_prefix(p))
            .ok_or_else(|| {
                let head: String = uri.chars().take(48).collect();
                FormatError::parse(format!(
                    "{ctx}: unsupported data URI '{}' (expected \
                 data:application/octet-stream;base64, or \
                 data:application/gltf-buffer;base64,)",
                    show(head.as_bytes())
                ))
            })?;
    let body = payload.trim_end_matches('=');
    // Each 4 characters carry 3 bytes; a last group of 2 or 3 carries 1 or 2.
    let decoded_len = body.len() / 4 * 3 + (body.len() % 4).saturating_sub(1);
    if (decoded_len as u64) < want {
        return Err(FormatError::parse(format!(
            "{ctx}: byteLength {want} but its data URI holds only {decoded_len} bytes"
        )));
    }
    let mut out = base64_decode(body).ok_or_else(|| {
        FormatError::parse(format!("{ctx}: the data URI is not valid base64"))
    })?;
    out.truncate(want as usize);
    Ok(out)
}

/// Standard base64 (padding already removed); `None` on any other character or a
/// dangling last character.
fn base64_decode(s: &str) -> Option<Vec<u8>> {
    fn value(c: u8) -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    }
    let bytes = s.as_bytes();
    if bytes.len() % 4 == 1 {
        return None;
    }
    let mut out = Vec::with_capacity(bytes.len() / 4 * 3 + 2);
    for group in bytes.chunks(4) {
        let mut acc = 0u32;
        for &c in group {
            acc = acc << 6 | value(c)?;
        }
        acc <<= 6 * (4 - group.len() as u32);
        let three = [(acc >> 16) as u8, (acc >> 8) as u8, acc as u8];
        out.extend_from_slice(&three[..group.len() - 1]);
    }
    Some(out)
}

/// `%XX` escapes decoded; `None` on a malformed escape or non-UTF-8 result.
fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex =
                b.get(i + 1..i + 3).filter(|h| h.iter().all(u8::is_ascii_hexdigit))?;
            out.push(u8::from_str_radix(std::str::from_utf8(hex).ok()?, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Reads exactly `want` bytes of the external buffer `uri` under `base`, with the
/// checks of [`read`].
fn read_external(
    uri: &str,
    want: u64,
    base: Option<&Path>,
    ctx: &str,
) -> Result<Vec<u8>, FormatError> {
    let shown = show(uri.as_bytes());
    let refuse = |why: &str| {
        FormatError::parse(format!("{ctx}: external buffer '{shown}' refused: {why}"))
    };
    let Some(base) = base else {
        return Err(refuse("external buffers are not read here"));
    };
    if uri.contains(['?', '#']) {
        return Err(refuse("a URI with a query or fragment is not a file"));
    }
    let path = percent_decode(uri).ok_or_else(|| refuse("malformed percent-escape"))?;
    if path.is_empty() || path.contains(['\0', '\\', ':']) {
        return Err(refuse("not a relative file path (a scheme, drive or backslash)"));
    }
    if path.starts_with('/') {
        return Err(refuse("an absolute path"));
    }
    if path.split('/').any(|c| c == "..") {
        return Err(refuse("a '..' component"));
    }
    let base = base
        .canonicalize()
        .map_err(|e| refuse(&format!("cannot resolve the base folder: {e}")))?;
    let full = base
        .join(&path)
        .canonicalize()
        .map_err(|e| refuse(&format!("cannot open it: {e}")))?;
    if !full.starts_with(&base) {
        return Err(refuse("it resolves outside the file's folder"));
    }
    let meta =
        std::fs::metadata(&full).map_err(|e| refuse(&format!("cannot open it: {e}")))?;
    if !meta.is_file() {
        return Err(refuse("not a regular file"));
    }
    if meta.len() < want {
        return Err(refuse(&format!(
            "byteLength {want} but the file has only {} bytes",
            meta.len()
        )));
    }
    let file = std::fs::File::open(&full)
        .map_err(|e| refuse(&format!("cannot open it: {e}")))?;
    if !file.metadata().is_ok_and(|m| m.is_file()) {
        return Err(refuse("not a regular file"));
    }
    let mut out = Vec::new();
    file.take(want)
        .read_to_end(&mut out)
        .map_err(|e| refuse(&format!("cannot read it: {e}")))?;
    if (out.len() as u64) < want {
        return Err(refuse(&format!(
            "byteLength {want} but only {} bytes could be read",
            out.len()
        )));
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Accessors
// ---------------------------------------------------------------------------------------

#[derive(Clone, Copy, PartialEq)]
enum Component {
    I8,
    U8,
    I16,
    U16,
    U32,
    F32,
}

impl Component {
    fn from_code(code: u32) -> Option<Component> {
        Some(match code {
            5120 => Component::I8,
            5121 => Component::U8,
            5122 => Component::I16,
            5123 => Component::U16,
            5125 => Component::U32,
            5126 => Component::F32,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Component::I8 | Component::U8 => 1,
            Component::I16 | Component::U16 => 2,
            Component::U32 | Component::F32 => 4,
        }
    }

    /// The component at the start of `b` (at least `size()` bytes) as f64, with the
    /// spec's normalization of integer types when `normalized`.
    fn read(self, b: &[u8], normalized: bool) -> f64 {
        let v = match self {
            Component::I8 => b[0] as i8 as f64,
            Component::U8 => b[0] as f64,
            Component::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Component::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Component::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Component::F32 => return f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        };
        if !normalized {
            return v;
        }
        match self {
            Component::I8 => (v / 127.0).max(-1.0),
            Component::U8 => v / 255.0,
            Component::I16 => (v / 32767.0).max(-1.0),
            Component::U16 => v / 65535.0,
            Component::U32 => v / u32::MAX as f64,
            Component::F32 => v,
        }
    }

    /// An index component (u8, u16 or u32) at the start of `b`.
    fn read_index(self, b: &[u8]) -> u32 {
        match self {
            Component::U8 => b[0] as u32,
            Component::U16 => u16::from_le_bytes([b[0], b[1]]) as u32,
            _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        }
    }
}

/// The bytes of buffer view `bv` (its buffer loaded first), and their file offset.
fn view_bytes<'b>(
    root: &Root,
    buffers: &'b Buffers<'_, '_>,
    bv: usize,
) -> Result<(&'b [u8], Option<u64>), FormatError> {
    let view = &root.buffer_views[bv];
    let (data, offset) = buffers.get(view.buffer);
    let end = view.byte_offset.checked_add(view.byte_length);
    match end {
        Some(end) if end <= data.len() as u64 => Ok((
            &data[view.byte_offset as usize..end as usize],
            offset.map(|o| o + view.byte_offset),
        )),
        _ => Err(FormatError::parse(format!(
            "buffer view {bv}: byteOffset {} + byteLength {} runs past the end of buffer \
             {} ({} bytes)",
            view.byte_offset,
            view.byte_length,
            view.buffer,
            data.len()
        ))),
    }
}

/// Checks buffer view `bv` exists and loads its buffer.
fn load_view(root: &Root, buffers: &mut Buffers, bv: usize) -> Result<(), FormatError> {
    let view = root.buffer_views.get(bv).ok_or_else(|| {
        FormatError::parse(format!(
            "buffer view {bv} does not exist ({} buffer views)",
            root.buffer_views.len()
        ))
    })?;
    buffers.load(root, view.buffer)
}

/// `count` elements of `elem` bytes every `stride` bytes from `offset`, within `len`
/// bytes: `Some(())` when they fit (checked arithmetic).
/// Takes `count` elements from the decoding budget: the work is bounded by the scene's
/// size, however often the file refers to the same bytes.
/// Accessor `ai` of `root`, or an error naming it under `ctx`.
fn accessor<'r>(
    root: &'r Root,
    ai: usize,
    ctx: &str,
) -> Result<&'r Accessor, FormatError> {
    root.accessors.get(ai).ok_or_else(|| {
        FormatError::parse(format!(
            "{ctx}: accessor {ai} does not exist ({} accessors)",
            root.accessors.len()
        ))
    })
}

fn spend(budget: &mut u64, count: u64, ctx: &str) -> Result<(), FormatError> {
    *budget = budget.checked_sub(count).ok_or_else(|| {
        FormatError::invalid(format!(
            "{ctx}: the accessors the scene uses hold more elements than the largest \
             scene read ({} triangles) needs",
            MAX_SCENE_TRIANGLES
        ))
    })?;
    Ok(())
}

fn fits(offset: u64, stride: u64, elem: u64, count: u64, len: u64) -> bool {
    let Some(last) = count.checked_sub(1) else { return offset <= len };
    last.checked_mul(stride)
        .and_then(|s| s.checked_add(offset))
        .and_then(|s| s.checked_add(elem))
        .is_some_and(|end| end <= len)
}

impl Scene<'_, '_, '_, '_> {
    /// Reads accessor `ai` as `count` elements of `elem` bytes, each decoded by `decode`
    /// (sparse substitutions applied). `ctx` names the accessor for errors.
    fn read_accessor<T: Copy>(
        &mut self,
        ai: usize,
        ctx: &str,
        elem: usize,
        zero: T,
        decode: &dyn Fn(&[u8]) -> T,
    ) -> Result<Vec<T>, FormatError> {
        let (root, file_len) = (self.root, self.file_len);
        let acc = &root.accessors[ai];
        let err = |m: String| FormatError::parse(format!("{ctx}: {m}"));
        if acc.count == 0 {
            return Err(err("count is 0 (must be at least 1)".into()));
        }
        let count = acc.count;

        if let Some(bv) = acc.buffer_view {
            load_view(root, self.buffers, bv).map_err(|e| err(e.message))?;
        }
        if let Some(s) = &acc.sparse {
            load_view(root, self.buffers, s.indices.buffer_view)
                .map_err(|e| err(e.message))?;
            load_view(root, self.buffers, s.values.buffer_view)
                .map_err(|e| err(e.message))?;
        }
        let buffers = &*self.buffers;
        let mut out: Vec<T> = match acc.buffer_view {
            Some(bv) => {
                let (data, file_offset) =
                    view_bytes(root, buffers, bv).map_err(|e| err(e.message))?;
                let stride = root.buffer_views[bv].byte_stride.unwrap_or(elem as u64);
                if stride < elem as u64 {
                    return Err(err(format!(
                    "buffer view {bv} byteStride {stride} is smaller than the {elem}-byte \
                     element"
                )));
                }
                if !fits(acc.byte_offset, stride, elem as u64, count, data.len() as u64) {
                    let e = err(format!(
                    "{count} elements of {elem} bytes (stride {stride}) from byteOffset {} \
                     overrun buffer view {bv} ({} bytes)",
                    acc.byte_offset,
                    data.len()
                ));
                    return Err(match file_offset {
                        Some(o) => e.at_offset(o.saturating_add(acc.byte_offset)),
                        None => e,
                    });
                }
                // Now count × stride ≤ the view's length: the allocation is backed by bytes.
                spend(&mut self.budget, count, ctx)?;
                let (start, stride) = (acc.byte_offset as usize, stride as usize);
                (0..count as usize)
                    .map(|k| decode(&data[start + k * stride..start + k * stride + elem]))
                    .collect()
            }
            None => {
                if acc.sparse.is_none() {
                    return Err(err(
                        "has neither a bufferView nor sparse values (compressed \
                                 data, e.g. Draco, is not supported)"
                            .into(),
                    ));
                }
                if count > file_len as u64 {
                    return Err(err(format!(
                    "count {count} without a bufferView is more than the file's {file_len} \
                     bytes could describe"
                )));
                }
                spend(&mut self.budget, count, ctx)?;
                vec![zero; count as usize]
            }
        };
        if let Some(s) = &acc.sparse {
            if s.count == 0 || s.count > count {
                return Err(err(format!(
                    "sparse count {} is not in 1..={count}",
                    s.count
                )));
            }
            let ic = Component::from_code(s.indices.component_type)
                .filter(|c| matches!(c, Component::U8 | Component::U16 | Component::U32))
                .ok_or_else(|| {
                    err(format!(
                        "sparse indices componentType {} is not 5121, 5123 or 5125",
                        s.indices.component_type
                    ))
                })?;
            let isz = ic.size();
            let (idata, _) = view_bytes(root, buffers, s.indices.buffer_view)
                .map_err(|e| err(e.message))?;
            let (vdata, _) = view_bytes(root, buffers, s.values.buffer_view)
                .map_err(|e| err(e.message))?;
            let n = s.count;
            if !fits(s.indices.byte_offset, isz as u64, isz as u64, n, idata.len() as u64)
            {
                return Err(err(format!(
                    "{n} sparse indices overrun buffer view {}",
                    s.indices.buffer_view
                )));
            }
            if !fits(
                s.values.byte_offset,
                elem as u64,
                elem as u64,
                n,
                vdata.len() as u64,
            ) {
                return Err(err(format!(
                    "{n} sparse values overrun buffer view {}",
                    s.values.buffer_view
                )));
            }
            spend(&mut self.budget, n, ctx)?;
            let (io, vo) =
                (s.indices.byte_offset as usize, s.values.byte_offset as usize);
            for k in 0..n as usize {
                let at = io + k * isz;
                let target = ic.read_index(&idata[at..at + isz]) as usize;
                let slot = out.get_mut(target).ok_or_else(|| {
                    err(format!("sparse index {target} is out of range (count {count})"))
                })?;
                let at = vo + k * elem;
                *slot = decode(&vdata[at..at + elem]);
            }
        }
        Ok(out)
    }

    /// Accessor `ai` as positions (`VEC3`, float or (normalized) 8/16-bit integers).
    fn read_positions(
        &mut self,
        ai: usize,
        ctx: &str,
    ) -> Result<Vec<[f64; 3]>, FormatError> {
        let root = self.root;
        let acc = accessor(root, ai, ctx)?;
        let ctx = format!("{ctx}: accessor {ai} (POSITION)");
        if acc.kind != "VEC3" {
            return Err(FormatError::parse(format!(
                "{ctx}: type is '{}', not VEC3",
                show(acc.kind.as_bytes())
            )));
        }
        let c = Component::from_code(acc.component_type)
            .filter(|&c| c != Component::U32)
            .ok_or_else(|| {
                FormatError::parse(format!(
                "{ctx}: componentType {} is not allowed for POSITION (5126 float; 5120, \
                 5121, 5122, 5123 with KHR_mesh_quantization)",
                acc.component_type
            ))
            })?;
        let (size, norm) = (c.size(), acc.normalized);
        let positions =
            self.read_accessor(ai, &ctx, 3 * size, [0.0; 3], &|b: &[u8]| {
                [c.read(b, norm), c.read(&b[size..], norm), c.read(&b[2 * size..], norm)]
            })?;
        if let Some(k) =
            positions.iter().position(|p| !crate::geometry::is_finite_point(p))
        {
            return Err(FormatError::invalid(format!(
                "{ctx}: element {k} has a non-finite coordinate"
            )));
        }
        Ok(positions)
    }

    /// Accessor `ai` as vertex indices (`SCALAR` u8, u16 or u32).
    fn read_indices(&mut self, ai: usize, ctx: &str) -> Result<Vec<u32>, FormatError> {
        let root = self.root;
        let acc = accessor(root, ai, ctx)?;
        let ctx = format!("{ctx}: accessor {ai} (indices)");
        if acc.kind != "SCALAR" {
            return Err(FormatError::parse(format!(
                "{ctx}: type is '{}', not SCALAR",
                show(acc.kind.as_bytes())
            )));
        }
        let c = Component::from_code(acc.component_type)
            .filter(|c| matches!(c, Component::U8 | Component::U16 | Component::U32))
            .ok_or_else(|| {
                FormatError::parse(format!(
                    "{ctx}: componentType {} is not 5121, 5123 or 5125",
                    acc.component_type
                ))
            })?;
        self.read_accessor(ai, &ctx, c.size(), 0u32, &|b: &[u8]| c.read_index(b))
    }
}

// ---------------------------------------------------------------------------------------
// Meshes and the scene
// ---------------------------------------------------------------------------------------

/// A column-major 4×4 matrix, as glTF stores them: element (row r, column c) is
/// `m[4c + r]`.
type Mat4 = [f64; 16];

const IDENTITY: Mat4 =
    [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];

fn mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut m = [0.0; 16];
    for c in 0..4 {
        for r in 0..4 {
            m[4 * c + r] = (0..4).map(|k| a[4 * k + r] * b[4 * c + k]).sum();
        }
    }
    m
}

fn apply(m: &Mat4, p: &[f64; 3]) -> [f64; 3] {
    let [x, y, z] = *p;
    [
        m[0] * x + m[4] * y + m[8] * z + m[12],
        m[1] * x + m[5] * y + m[9] * z + m[13],
        m[2] * x + m[6] * y + m[10] * z + m[14],
    ]
}

/// The determinant of the linear (upper-left 3×3) part.
fn det3(m: &Mat4) -> f64 {
    m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2])
        + m[8] * (m[1] * m[6] - m[5] * m[2])
}

/// The local transform of node `i`: its `matrix`, or `T·R·S`.
fn local_transform(i: usize, node: &Node) -> Result<Mat4, FormatError> {
    let ctx = || node_ctx(i, node);
    if let Some(m) = node.matrix {
        if node.translation.is_some() || node.rotation.is_some() || node.scale.is_some() {
            return Err(FormatError::parse(format!(
                "{}: has both a matrix and translation/rotation/scale",
                ctx()
            )));
        }
        let last_row = [m[3], m[7], m[11], m[15] - 1.0];
        if last_row.iter().any(|v| v.is_nan() || v.abs() > 1e-6) {
            return Err(FormatError::parse(format!(
                "{}: matrix is not affine (its last row is not 0 0 0 1)",
                ctx()
            )));
        }
        return Ok(m);
    }
    let [tx, ty, tz] = node.translation.unwrap_or([0.0; 3]);
    let [sx, sy, sz] = node.scale.unwrap_or([1.0; 3]);
    let [x, y, z, w] = node.rotation.unwrap_or([0.0, 0.0, 0.0, 1.0]);
    let norm = (x * x + y * y + z * z + w * w).sqrt();
    if !(norm > 0.0 && norm.is_finite()) {
        return Err(FormatError::parse(format!(
            "{}: rotation quaternion has length {norm}",
            ctx()
        )));
    }
    let (x, y, z, w) = (x / norm, y / norm, z / norm, w / norm);
    // Columns of R, each scaled by its scale factor.
    let r = [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + z * w), 2.0 * (x * z - y * w)],
        [2.0 * (x * y - z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + x * w)],
        [2.0 * (x * z + y * w), 2.0 * (y * z - x * w), 1.0 - 2.0 * (x * x + y * y)],
    ];
    let s = [sx, sy, sz];
    let mut m = IDENTITY;
    for c in 0..3 {
        for row in 0..3 {
            m[4 * c + row] = r[c][row] * s[c];
        }
    }
    m[12] = tx;
    m[13] = ty;
    m[14] = tz;
    Ok(m)
}

fn node_ctx(i: usize, node: &Node) -> String {
    match &node.name {
        Some(n) => format!("node {i} ({})", show(n.as_bytes())),
        None => format!("node {i}"),
    }
}

fn mesh_ctx(i: usize, mesh: &Mesh) -> String {
    match &mesh.name {
        Some(n) => format!("mesh {i} ({})", show(n.as_bytes())),
        None => format!("mesh {i}"),
    }
}

/// The triangles of `vertices` (a primitive's vertex indices, in order) in `mode`.
fn triangles(mode: u32, v: &[u32], ctx: &str) -> Result<Vec<[u32; 3]>, FormatError> {
    match mode {
        4 => {
            if v.len() % 3 != 0 {
                return Err(FormatError::invalid(format!(
                    "{ctx}: {} vertices is not a multiple of 3 (mode TRIANGLES)",
                    v.len()
                )));
            }
            Ok(v.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect())
        }
        5 => Ok((0..v.len().saturating_sub(2))
            .map(|i| {
                if i % 2 == 0 {
                    [v[i], v[i + 1], v[i + 2]]
                } else {
                    [v[i], v[i + 2], v[i + 1]]
                }
            })
            .filter(|&[a, b, c]| a != b && b != c && a != c)
            .collect()),
        6 => Ok((0..v.len().saturating_sub(2))
            .map(|i| [v[i + 1], v[i + 2], v[0]])
            .collect()),
        _ => Ok(Vec::new()),
    }
}

struct Scene<'r, 'b, 'a, 'p> {
    root: &'r Root,
    buffers: &'b mut Buffers<'a, 'p>,
    /// The input's length: the most elements an accessor without bytes may have.
    file_len: usize,
    /// The most triangles of the scene ([`MAX_SCENE_TRIANGLES`]), and three times as
    /// many vertices.
    max_triangles: usize,
    /// Accessor elements that may still be decoded (starts at [`decode_budget`]).
    budget: u64,
}

impl Scene<'_, '_, '_, '_> {
    /// Mesh `mi` in its own coordinates: all its triangle primitives together.
    fn mesh(&mut self, mi: usize) -> Result<TriMesh, FormatError> {
        let root = self.root;
        let mesh = &root.meshes[mi];
        let mut out = TriMesh::default();
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            let ctx = format!("{} primitive {pi}", mesh_ctx(mi, mesh));
            let mode = prim.mode.unwrap_or(4);
            if mode > 6 {
                return Err(FormatError::parse(format!("{ctx}: unknown mode {mode}")));
            }
            if mode < 4 {
                continue; // Points and lines: no triangles.
            }
            let Some(&pa) = prim.attributes.get("POSITION") else {
                return Err(FormatError::parse(format!(
                    "{ctx}: has no POSITION attribute"
                )));
            };
            let positions = self.read_positions(pa, &ctx)?;
            let n = positions.len();
            let faces = match prim.indices {
                Some(ia) => {
                    let idx = self.read_indices(ia, &ctx)?;
                    if let Some((k, &v)) =
                        idx.iter().enumerate().find(|(_, &v)| v as usize >= n)
                    {
                        return Err(FormatError::invalid(format!(
                            "{ctx}: index {k} of accessor {ia} is {v}, out of range of the \
                             {n} positions of accessor {pa}"
                        )));
                    }
                    triangles(mode, &idx, &ctx)?
                }
                None => {
                    let Ok(n32) = u32::try_from(n) else {
                        return Err(FormatError::invalid(format!(
                            "{ctx}: {n} vertices is too many for 32-bit indices"
                        )));
                    };
                    let seq: Vec<u32> = (0..n32).collect();
                    triangles(mode, &seq, &ctx)?
                }
            };
            let first = out.positions.len();
            let addressable = first.checked_add(n).is_some_and(|t| t <= 1 << 32);
            let Some(offset) = u32::try_from(first).ok().filter(|_| addressable) else {
                return Err(FormatError::invalid(format!(
                    "{}: more vertices than 32-bit indices can address",
                    mesh_ctx(mi, mesh)
                )));
            };
            out.positions.extend_from_slice(&positions);
            out.faces.extend(faces.iter().map(|f| f.map(|v| v + offset)));
        }
        Ok(out)
    }

    /// Every mesh instance of the default scene, in walk order.
    fn objects(mut self) -> Result<Vec<SceneObject>, FormatError> {
        let root = self.root;
        let nodes = &root.nodes;
        // Parents: each node at most one, every child index valid.
        let mut parent: Vec<Option<usize>> = vec![None; nodes.len()];
        for (i, node) in nodes.iter().enumerate() {
            for &c in &node.children {
                let Some(slot) = parent.get_mut(c) else {
                    return Err(FormatError::parse(format!(
                        "{}: child {c} does not exist ({} nodes)",
                        node_ctx(i, node),
                        nodes.len()
                    )));
                };
                if let Some(p) = *slot {
                    return Err(FormatError::parse(format!(
                        "node {c} has two parents (nodes {p} and {i}); a node may have \
                         only one"
                    )));
                }
                *slot = Some(i);
            }
        }
        // With one parent each, a node that no parentless node reaches is on a cycle.
        let mut reached = vec![false; nodes.len()];
        let mut stack: Vec<usize> =
            (0..nodes.len()).filter(|&i| parent[i].is_none()).collect();
        while let Some(i) = stack.pop() {
            if !std::mem::replace(&mut reached[i], true) {
                stack.extend(&nodes[i].children);
            }
        }
        if let Some(i) = reached.iter().position(|r| !r) {
            return Err(FormatError::parse(format!(
                "{} is on a cycle of the node hierarchy",
                node_ctx(i, &nodes[i])
            )));
        }
        let roots: Vec<usize> = match (root.scene, root.scenes.is_empty()) {
            (Some(s), _) => root
                .scenes
                .get(s)
                .ok_or_else(|| {
                    FormatError::parse(format!(
                        "scene {s} does not exist ({} scenes)",
                        root.scenes.len()
                    ))
                })?
                .nodes
                .clone(),
            (None, false) => root.scenes[0].nodes.clone(),
            (None, true) => (0..nodes.len()).filter(|&i| parent[i].is_none()).collect(),
        };
        for &r in &roots {
            match parent.get(r) {
                None => {
                    return Err(FormatError::parse(format!(
                        "scene root node {r} does not exist ({} nodes)",
                        nodes.len()
                    )))
                }
                Some(Some(p)) => {
                    return Err(FormatError::parse(format!(
                        "scene root node {r} is a child of node {p}"
                    )))
                }
                Some(None) => {}
            }
        }
        let mut cache: Vec<Option<TriMesh>> = vec![None; root.meshes.len()];
        let mut visited = vec![false; nodes.len()];
        let mut taken = HashSet::new();
        let mut objects = Vec::new();
        let (mut triangles, mut vertices) = (0usize, 0usize);
        // Depth-first, children in order: push them reversed.
        let mut stack: Vec<(usize, Mat4, usize)> =
            roots.iter().rev().map(|&r| (r, IDENTITY, 0)).collect();
        while let Some((i, parent_m, depth)) = stack.pop() {
            let node = &nodes[i];
            if std::mem::replace(&mut visited[i], true) {
                return Err(FormatError::parse(format!(
                    "{} is listed twice as a scene root",
                    node_ctx(i, node)
                )));
            }
            if depth > MAX_DEPTH {
                return Err(FormatError::parse(format!(
                    "{}: the node hierarchy is deeper than {MAX_DEPTH}",
                    node_ctx(i, node)
                )));
            }
            let world = mul(&parent_m, &local_transform(i, node)?);
            for &c in node.children.iter().rev() {
                stack.push((c, world, depth + 1));
            }
            let Some(mi) = node.mesh else { continue };
            let Some(mesh_def) = root.meshes.get(mi) else {
                return Err(FormatError::parse(format!(
                    "{}: mesh {mi} does not exist ({} meshes)",
                    node_ctx(i, node),
                    root.meshes.len()
                )));
            };
            if cache[mi].is_none() {
                cache[mi] = Some(self.mesh(mi)?);
            }
            let Some(local) = cache[mi].as_ref() else { continue };
            if local.faces.is_empty() {
                continue;
            }
            triangles = triangles.saturating_add(local.faces.len());
            vertices = vertices.saturating_add(local.positions.len());
            let max_vertices = self.max_triangles.saturating_mul(3);
            if triangles > self.max_triangles || vertices > max_vertices {
                return Err(FormatError::invalid(format!(
                    "the scene expands to more than {} triangles or {max_vertices} \
                     vertices (at {})",
                    self.max_triangles,
                    node_ctx(i, node)
                )));
            }
            let positions: Vec<[f64; 3]> =
                local.positions.iter().map(|p| apply(&world, p)).collect();
            if let Some(k) =
                positions.iter().position(|p| !crate::geometry::is_finite_point(p))
            {
                return Err(FormatError::invalid(format!(
                    "{}: vertex {k} of {} is not finite after the node transform",
                    node_ctx(i, node),
                    mesh_ctx(mi, mesh_def)
                )));
            }
            let faces = if det3(&world) < 0.0 {
                local.faces.iter().map(|&[a, b, c]| [a, c, b]).collect()
            } else {
                local.faces.clone()
            };
            let name = [node.name.as_deref(), mesh_def.name.as_deref()]
                .into_iter()
                .flatten()
                .find(|n| !n.is_empty());
            let name = unique_name(name, &format!("node{i}"), &mut taken);
            objects.push(SceneObject { name, mesh: TriMesh { positions, faces } });
        }
        if objects.is_empty() {
            return Err(FormatError::invalid(format!(
                "the scene has no triangles ({} nodes, {} meshes)",
                nodes.len(),
                root.meshes.len()
            )));
        }
        Ok(objects)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::{json, Value};

    /// Unit cube `[0,1]³`, 12 triangles counter-clockwise seen from outside.
    const CUBE_V: [[f32; 3]; 8] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
    ];
    const CUBE_F: [u16; 36] = [
        0, 3, 2, 0, 2, 1, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 2, 3, 7, 2, 7, 6, 0, 4, 7,
        0, 7, 3, 1, 2, 6, 1, 6, 5,
    ];

    /// Assembles a binary buffer with its views and accessors.
    #[derive(Default)]
    struct Builder {
        bin: Vec<u8>,
        views: Vec<Value>,
        accessors: Vec<Value>,
    }

    impl Builder {
        /// Appends `bytes` (4-aligned) as a new buffer view; its index.
        fn view(&mut self, bytes: &[u8], stride: Option<u64>) -> usize {
            while self.bin.len() % 4 != 0 {
                self.bin.push(0);
            }
            let mut v = json!({"buffer": 0, "byteOffset": self.bin.len(),
                               "byteLength": bytes.len()});
            if let Some(s) = stride {
                v["byteStride"] = json!(s);
            }
            self.bin.extend_from_slice(bytes);
            self.views.push(v);
            self.views.len() - 1
        }

        fn accessor(&mut self, a: Value) -> usize {
            self.accessors.push(a);
            self.accessors.len() - 1
        }

        fn positions(&mut self, p: &[[f32; 3]]) -> usize {
            let bytes: Vec<u8> =
                p.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
            let bv = self.view(&bytes, None);
            self.accessor(json!({"bufferView": bv, "componentType": 5126,
                                 "count": p.len(), "type": "VEC3"}))
        }

        fn indices_u16(&mut self, i: &[u16]) -> usize {
            let bytes: Vec<u8> = i.iter().flat_map(|c| c.to_le_bytes()).collect();
            let bv = self.view(&bytes, None);
            self.accessor(json!({"bufferView": bv, "componentType": 5123,
                                 "count": i.len(), "type": "SCALAR"}))
        }

        fn cube(&mut self) -> Value {
            let p = self.positions(&CUBE_V);
            let i = self.indices_u16(&CUBE_F);
            json!({"attributes": {"POSITION": p}, "indices": i})
        }

        /// The glTF JSON with `rest` (meshes, nodes, scenes, …) merged in; buffer 0
        /// without a uri.
        fn json(&self, rest: Value) -> Value {
            let mut doc = json!({
                "asset": {"version": "2.0"},
                "buffers": [{"byteLength": self.bin.len()}],
                "bufferViews": self.views,
                "accessors": self.accessors,
            });
            for (k, v) in rest.as_object().expect("object") {
                doc[k] = v.clone();
            }
            doc
        }

        fn glb(&self, rest: Value) -> Vec<u8> {
            glb(&self.json(rest), &self.bin)
        }

        /// A `.gltf` with the buffer as a base64 data URI.
        fn gltf(&self, rest: Value) -> Vec<u8> {
            let mut doc = self.json(rest);
            doc["buffers"][0]["uri"] =
                json!(format!("data:application/octet-stream;base64,{}", b64(&self.bin)));
            serde_json::to_vec_pretty(&doc).expect("json")
        }
    }

    fn b64(data: &[u8]) -> String {
        const A: &[u8; 64] =
            b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut s = String::new();
        for c in data.chunks(3) {
            let n = c
                .iter()
                .enumerate()
                .fold(0u32, |n, (i, &b)| n | (b as u32) << (16 - 8 * i));
            for k in 0..4 {
                if k <= c.len() {
                    s.push(A[(n >> (18 - 6 * k)) as usize & 63] as char);
                } else {
                    s.push('=');
                }
            }
        }
        s
    }

    fn glb(doc: &Value, bin: &[u8]) -> Vec<u8> {
        let mut j = serde_json::to_vec(doc).expect("json");
        while j.len() % 4 != 0 {
            j.push(b' ');
        }
        let mut b = bin.to_vec();
        while b.len() % 4 != 0 {
            b.push(0);
        }
        let total = 12 + 8 + j.len() + if b.is_empty() { 0 } else { 8 + b.len() };
        let mut out = b"glTF".to_vec();
        out.extend(2u32.to_le_bytes());
        out.extend((total as u32).to_le_bytes());
        out.extend((j.len() as u32).to_le_bytes());
        out.extend(CHUNK_JSON.to_le_bytes());
        out.extend(j);
        if !b.is_empty() {
            out.extend((b.len() as u32).to_le_bytes());
            out.extend(CHUNK_BIN.to_le_bytes());
            out.extend(b);
        }
        out
    }

    fn signed_volume(m: &TriMesh) -> f64 {
        (0..m.faces.len())
            .map(|f| {
                let [a, b, c] = m.triangle(f);
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum()
    }

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    fn err(bytes: &[u8]) -> FormatError {
        read(bytes, None).expect_err("must fail")
    }

    fn two_boxes() -> Vec<u8> {
        let mut b = Builder::default();
        let prim = b.cube();
        b.glb(json!({
            "meshes": [{"name": "Box", "primitives": [prim]}],
            "nodes": [{"name": "Body", "mesh": 0},
                      {"name": "Lid", "mesh": 0, "translation": [0.0, 2.0, 0.0]}],
            "scenes": [{"nodes": [0, 1]}],
            "scene": 0,
        }))
    }

    #[test]
    fn two_boxes_glb() {
        let objects = read(&two_boxes(), None).expect("read");
        let names: Vec<_> = objects.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["Body", "Lid"]);
        for o in &objects {
            assert_eq!((o.mesh.positions.len(), o.mesh.faces.len()), (8, 12));
            assert!((signed_volume(&o.mesh) - 1.0).abs() < 1e-12);
        }
        for (a, b) in objects[0].mesh.positions.iter().zip(&objects[1].mesh.positions) {
            assert_eq!(*b, [a[0], a[1] + 2.0, a[2]]);
        }
    }

    #[test]
    fn same_scene_as_gltf_with_data_uri() {
        let mut b = Builder::default();
        let prim = b.cube();
        let rest = json!({"meshes": [{"primitives": [prim]}], "nodes": [{"mesh": 0}]});
        let from_gltf = read(&b.gltf(rest.clone()), None).expect("gltf");
        let from_glb = read(&b.glb(rest), None).expect("glb");
        assert_eq!(from_gltf, from_glb);
        // No scenes: every root node; no names: `node{index}`.
        assert_eq!(from_gltf[0].name, "node0");
    }

    #[test]
    fn instancing_names_and_hierarchy() {
        let mut b = Builder::default();
        let prim = b.cube();
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let bytes = b.glb(json!({
            "meshes": [{"name": "Box", "primitives": [prim]}],
            "nodes": [
                {"children": [1, 2, 3], "scale": [2.0, 2.0, 2.0]},
                {"mesh": 0},
                // 90° about z, then moved by (1, 0, 0) in the parent's frame.
                {"mesh": 0, "rotation": [0.0, 0.0, s, s], "translation": [1.0, 0.0, 0.0]},
                {"name": "M", "mesh": 0,
                 "matrix": [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
                            0.0, 0.0, 5.0, 1.0]},
                {"mesh": 0, "name": "unused"},
            ],
            "scenes": [{"nodes": [4]}, {"nodes": [0]}],
            "scene": 1,
        }));
        let objects = read(&bytes, None).expect("read");
        let names: Vec<_> = objects.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["Box", "Box-2", "M"]);
        // Vertex 1 (1,0,0) → rotated (0,1,0) → translated (1,1,0) → scaled (2,2,0).
        assert!(close(objects[1].mesh.positions[1], [2.0, 2.0, 0.0]));
        assert!(close(objects[1].mesh.positions[6], [0.0, 2.0, 2.0]));
        assert_eq!(objects[2].mesh.positions[6], [2.0, 2.0, 12.0]);
        for o in &objects {
            assert!((signed_volume(&o.mesh) - 8.0).abs() < 1e-12, "{}", o.name);
        }
    }

    #[test]
    fn a_mirror_keeps_faces_outward() {
        let mut b = Builder::default();
        let prim = b.cube();
        let bytes = b.glb(json!({
            "meshes": [{"primitives": [prim]}],
            "nodes": [{"mesh": 0, "scale": [-1.0, 1.0, 1.0]}],
        }));
        let o = &read(&bytes, None).expect("read")[0];
        assert_eq!(o.mesh.positions[1], [-1.0, 0.0, 0.0]);
        assert!((signed_volume(&o.mesh) - 1.0).abs() < 1e-12);
        assert_eq!(o.mesh.faces[0], [0, 2, 3]);
    }

    #[test]
    fn strips_fans_points_and_primitives_together() {
        let mut b = Builder::default();
        let quad = b.positions(&[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [2.0, 1.0, 0.0],
        ]);
        // Strip 0 1 2 3 3 4 4 ...: the stitch triangles repeating 3 and 4 are dropped.
        let strip = b.indices_u16(&[0, 1, 2, 3, 3, 4]);
        let bytes = b.gltf(json!({
            "meshes": [{"primitives": [
                {"attributes": {"POSITION": quad}, "mode": 5},
                {"attributes": {"POSITION": quad}, "mode": 6},
                {"attributes": {"POSITION": quad}, "mode": 0},
                {"attributes": {"POSITION": quad}, "mode": 1},
                {"attributes": {"POSITION": quad}, "mode": 5, "indices": strip},
            ]}],
            "nodes": [{"mesh": 0, "name": "S"}],
        }));
        let o = &read(&bytes, None).expect("read")[0];
        assert_eq!(o.mesh.positions.len(), 15);
        assert_eq!(
            o.mesh.faces,
            [
                // strip: (0 1 2), (1 3 2), (2 3 4)
                [0, 1, 2],
                [1, 3, 2],
                [2, 3, 4],
                // fan: (1 2 0), (2 3 0), (3 4 0), offset 5
                [6, 7, 5],
                [7, 8, 5],
                [8, 9, 5],
                // indexed strip, offset 10: (0 1 2), (1 3 2); (2 3 3) (3 3 4) dropped
                [10, 11, 12],
                [11, 13, 12],
            ]
        );
    }

    #[test]
    fn strides_offsets_and_index_types() {
        let mut b = Builder::default();
        // Interleaved: position then a 3-float normal, stride 24, and a 4-byte prefix.
        let mut bytes = vec![0xEEu8; 4];
        for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            bytes.extend(p.iter().flat_map(|c| c.to_le_bytes()));
            bytes.extend([0u8; 12]);
        }
        let bv = b.view(&bytes, Some(24));
        let pos = b.accessor(json!({"bufferView": bv, "byteOffset": 4,
                                    "componentType": 5126, "count": 3, "type": "VEC3"}));
        let u8v = b.view(&[9, 0, 1, 2], None);
        let i8a = b.accessor(json!({"bufferView": u8v, "byteOffset": 1,
                                    "componentType": 5121, "count": 3, "type": "SCALAR"}));
        let u32v = b.view(&[2u32, 1, 0].map(u32::to_le_bytes).concat(), None);
        let i32a = b.accessor(json!({"bufferView": u32v, "componentType": 5125,
                                     "count": 3, "type": "SCALAR"}));
        let glb = b.glb(json!({
            "meshes": [{"primitives": [
                {"attributes": {"POSITION": pos}, "indices": i8a},
                {"attributes": {"POSITION": pos}, "indices": i32a, "mode": 4},
                {"attributes": {"POSITION": pos}},
            ]}],
            "nodes": [{"mesh": 0}],
        }));
        let o = &read(&glb, None).expect("read")[0];
        assert_eq!(o.mesh.faces, [[0, 1, 2], [5, 4, 3], [6, 7, 8]]);
        assert_eq!(o.mesh.positions[1], [1.0, 0.0, 0.0]);
        assert_eq!(o.mesh.positions[8], [0.0, 1.0, 0.0]);
    }

    #[test]
    fn sparse_positions_and_indices() {
        let mut b = Builder::default();
        let base = b.positions(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        let si = b.view(&[2u16.to_le_bytes(), [0, 0]].concat(), None);
        let sv = b.view(&[5.0f32, 6.0, 7.0].map(f32::to_le_bytes).concat(), None);
        b.accessors[base]["sparse"] = json!({"count": 1,
            "indices": {"bufferView": si, "componentType": 5123},
            "values": {"bufferView": sv}});
        // Zeros without a bufferView, two substituted.
        let idx_si = b.view(&[1u8, 2, 0, 0], None);
        let idx_sv = b.view(&[1u8, 2, 0, 0], None);
        let idx = b.accessor(json!({"componentType": 5121, "count": 3, "type": "SCALAR",
            "sparse": {"count": 2,
                       "indices": {"bufferView": idx_si, "componentType": 5121},
                       "values": {"bufferView": idx_sv}}}));
        let bytes = b.glb(json!({
            "meshes": [{"primitives": [{"attributes": {"POSITION": base}, "indices": idx}]}],
            "nodes": [{"mesh": 0}],
        }));
        let o = &read(&bytes, None).expect("read")[0];
        assert_eq!(o.mesh.positions[2], [5.0, 6.0, 7.0]);
        assert_eq!(o.mesh.positions[1], [1.0, 0.0, 0.0]);
        assert_eq!(o.mesh.faces, [[0, 1, 2]]);
    }

    #[test]
    fn quantized_positions() {
        let mut b = Builder::default();
        let bv = b.view(&[0u8, 0, 0, 0, 255, 0, 0, 0, 0, 0, 255, 0], Some(4));
        let pos = b.accessor(json!({"bufferView": bv, "componentType": 5121,
            "normalized": true, "count": 3, "type": "VEC3"}));
        let bytes = b.glb(json!({
            "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
            "nodes": [{"mesh": 0}],
            "extensionsRequired": ["KHR_mesh_quantization"],
        }));
        let o = &read(&bytes, None).expect("read")[0];
        assert_eq!(o.mesh.positions, [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
    }

    /// A cube scene with `change` applied to its JSON.
    fn cube_with(change: impl FnOnce(&mut Value)) -> Vec<u8> {
        let mut b = Builder::default();
        let prim = b.cube();
        let mut doc = b.json(json!({
            "meshes": [{"name": "Body", "primitives": [prim]}],
            "nodes": [{"mesh": 0}],
        }));
        change(&mut doc);
        glb(&doc, &b.bin)
    }

    fn assert_err(bytes: &[u8], kind: crate::ErrorKind, words: &[&str]) -> FormatError {
        let e = err(bytes);
        assert_eq!(e.kind, kind, "{e}");
        for w in words {
            assert!(e.message.contains(w), "{w:?} not in {e}");
        }
        e
    }

    #[test]
    fn bad_accessors_name_the_primitive() {
        use crate::ErrorKind::{InvalidMesh, Parse};
        let e = cube_with(|d| d["accessors"][0]["count"] = json!(9));
        assert_err(
            &e,
            Parse,
            &["mesh 0 (Body) primitive 0: accessor 0 (POSITION)", "overrun"],
        );
        let e = cube_with(|d| d["accessors"][1]["byteOffset"] = json!(2));
        assert_err(&e, Parse, &["accessor 1 (indices)", "overrun"]);
        let e = cube_with(|d| d["accessors"][0]["count"] = json!(1u64 << 60));
        assert_err(&e, Parse, &["overrun"]);
        let e = cube_with(|d| d["accessors"][0]["count"] = json!(u64::MAX));
        assert!(read(&e, None).is_err());
        let e = cube_with(|d| d["accessors"][0]["count"] = json!(7));
        assert_err(&e, InvalidMesh, &["primitive 0", "out of range"]);
        let e = cube_with(|d| d["accessors"][0]["componentType"] = json!(5125));
        assert_err(&e, Parse, &["componentType 5125"]);
        let e = cube_with(|d| d["accessors"][0]["type"] = json!("VEC2"));
        assert_err(&e, Parse, &["not VEC3"]);
        let e = cube_with(|d| d["bufferViews"][0]["byteLength"] = json!(1000));
        assert_err(&e, Parse, &["buffer view 0", "past the end of buffer 0"]);
        let e = cube_with(|d| d["bufferViews"][0]["byteStride"] = json!(8));
        assert_err(&e, Parse, &["byteStride 8"]);
        let e = cube_with(|d| d["accessors"][1]["count"] = json!(35));
        assert_err(&e, InvalidMesh, &["multiple of 3"]);
        let e = cube_with(|d| d["meshes"][0]["primitives"][0]["indices"] = json!(5));
        assert_err(&e, Parse, &["accessor 5 does not exist"]);
        let e = cube_with(|d| {
            d["accessors"][0]["sparse"] = json!({"count": 1,
                "indices": {"bufferView": 1, "componentType": 5123},
                "values": {"bufferView": 0}});
            d["accessors"][0]["bufferView"] = Value::Null;
            d["accessors"][0]["count"] = json!(1u64 << 40);
        });
        assert_err(&e, Parse, &["without a bufferView"]);
        let e = cube_with(|d| {
            d["nodes"] = json!([{"scale": [1e300, 1.0, 1.0], "children": [1]},
                                {"mesh": 0, "scale": [1e300, 1.0, 1.0]}])
        });
        assert_err(&e, InvalidMesh, &["not finite"]);
    }

    #[test]
    fn bad_graphs_are_errors() {
        use crate::ErrorKind::{InvalidMesh, Parse};
        let e = cube_with(|d| {
            d["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}])
        });
        assert_err(&e, Parse, &["cycle"]);
        let e = cube_with(|d| d["nodes"] = json!([{"mesh": 0, "children": [0]}]));
        assert_err(&e, Parse, &["cycle"]);
        let e = cube_with(|d| {
            d["nodes"] = json!([{"children": [2]}, {"children": [2]}, {"mesh": 0}])
        });
        assert_err(&e, Parse, &["node 2 has two parents"]);
        let e = cube_with(|d| {
            d["nodes"] = json!([{"children": [1]}, {"mesh": 0}]);
            d["scenes"] = json!([{"nodes": [0, 1]}]);
        });
        assert_err(&e, Parse, &["is a child of node 0"]);
        let e = cube_with(|d| d["scenes"] = json!([{"nodes": [0, 0]}]));
        assert_err(&e, Parse, &["twice"]);
        let e = cube_with(|d| d["scene"] = json!(3));
        assert_err(&e, Parse, &["scene 3 does not exist"]);
        let e = cube_with(|d| d["nodes"][0]["children"] = json!([9]));
        assert_err(&e, Parse, &["child 9 does not exist"]);
        // A chain deeper than the limit: an error, no stack overflow.
        let deep = cube_with(|d| {
            let n = MAX_DEPTH + 10;
            let mut nodes: Vec<Value> =
                (0..n).map(|i| json!({"children": [i + 1]})).collect();
            nodes.push(json!({"mesh": 0}));
            d["nodes"] = Value::Array(nodes);
        });
        assert_err(&deep, Parse, &["deeper than"]);
        let e = cube_with(|d| d["meshes"][0]["primitives"][0]["mode"] = json!(1));
        assert_err(&e, InvalidMesh, &["no triangles"]);
        let e = cube_with(|d| d["nodes"] = json!([]));
        assert_err(&e, InvalidMesh, &["no triangles"]);
        let e = cube_with(|d| {
            d["nodes"][0]["matrix"] =
                json!([1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1])
        });
        assert_err(&e, Parse, &["not affine"]);
        let e = cube_with(|d| d["nodes"][0]["rotation"] = json!([0, 0, 0, 0]));
        assert_err(&e, Parse, &["quaternion"]);
    }

    #[test]
    fn bad_files_are_errors() {
        let good = two_boxes();
        let e = err(&good[..good.len() - 4]);
        assert!(e.message.contains("truncated") && e.offset == Some(8), "{e}");
        let e = err(&good[..10]);
        assert!(e.message.contains("12-byte header"), "{e}");
        // JSON chunk length past the end (the header length patched to match).
        let mut bad = good.clone();
        bad[12..16].copy_from_slice(&(good.len() as u32).to_le_bytes());
        let e = err(&bad);
        assert!(e.message.contains("runs past the end") && e.offset == Some(12), "{e}");
        // A misaligned JSON chunk length.
        let mut bad = good.clone();
        let json_len = u32_at(&good, 12).expect("len");
        bad[12..16].copy_from_slice(&(json_len - 1).to_le_bytes());
        assert!(err(&bad).message.contains("multiple of 4"));
        let mut bad = good.clone();
        bad[4] = 1;
        assert!(err(&bad).message.contains("GLB version 1"));
        // A BIN chunk shorter than the buffer's byteLength.
        let e = cube_with(|d| d["buffers"][0]["byteLength"] = json!(4096));
        assert!(err(&e).message.contains("BIN chunk has only"), "{}", err(&e));
        let e = err(b"solid cube\n");
        assert!(e.message.contains("not a glTF file"), "{e}");
        let e = err(br#"{"asset": {"version": "1.0"}}"#);
        assert!(e.message.contains("version '1.0'"), "{e}");
        let e = err(br#"{"asset": {"version": "2.0"}, "nodes": [{"mesh": -1}]}"#);
        assert_eq!(e.line, Some(1));
        let e = cube_with(|d| {
            d["extensionsRequired"] = json!(["KHR_draco_mesh_compression"])
        });
        assert!(err(&e).message.contains("KHR_draco_mesh_compression"));
        // Deep JSON nesting in an ignored field: serde_json's limit, no overflow.
        let deep = format!(
            r#"{{"asset": {{"version": "2.0"}}, "extras": {}{}}}"#,
            "[".repeat(100_000),
            "]".repeat(100_000)
        );
        assert!(read(deep.as_bytes(), None).is_err());
    }

    #[test]
    fn data_uris() {
        let mut b = Builder::default();
        let prim = b.cube();
        let rest = json!({"meshes": [{"primitives": [prim]}], "nodes": [{"mesh": 0}]});
        let mut doc = b.json(rest);
        let good = format!("data:application/gltf-buffer;base64,{}", b64(&b.bin));
        doc["buffers"][0]["uri"] = json!(good);
        assert!(read(&serde_json::to_vec(&doc).expect("json"), None).is_ok());
        doc["buffers"][0]["byteLength"] = json!(b.bin.len() + 1);
        let e = err(&serde_json::to_vec(&doc).expect("json"));
        assert!(e.message.contains("holds only"), "{e}");
        doc["buffers"][0]["byteLength"] = json!(b.bin.len());
        doc["buffers"][0]["uri"] = json!(good.replace("gltf-buffer", "png"));
        assert!(err(&serde_json::to_vec(&doc).expect("json"))
            .message
            .contains("unsupported data URI"));
        doc["buffers"][0]["uri"] = json!(good.replacen('A', "*", 1));
        assert!(err(&serde_json::to_vec(&doc).expect("json")).message.contains("base64"));
        assert_eq!(base64_decode("TWFu").as_deref(), Some(&b"Man"[..]));
        assert_eq!(base64_decode("TWE").as_deref(), Some(&b"Ma"[..]));
        assert_eq!(base64_decode("TQ").as_deref(), Some(&b"M"[..]));
        assert_eq!(base64_decode("T"), None);
        assert_eq!(b64(b"Ma"), "TWE=");
    }

    #[test]
    fn external_buffers_stay_in_the_folder() {
        let dir = tempfile::tempdir().expect("tempdir");
        let inner = dir.path().join("scene");
        std::fs::create_dir_all(inner.join("sub")).expect("mkdir");
        let mut b = Builder::default();
        let prim = b.cube();
        std::fs::write(inner.join("sub/box data.bin"), &b.bin).expect("write");
        std::fs::write(dir.path().join("outside.bin"), &b.bin).expect("write");
        let with_uri = |uri: &str, len: usize| {
            let mut doc = b.json(json!({"meshes": [{"primitives": [prim.clone()]}],
                                        "nodes": [{"mesh": 0}]}));
            doc["buffers"][0]["uri"] = json!(uri);
            doc["buffers"][0]["byteLength"] = json!(len);
            serde_json::to_vec(&doc).expect("json")
        };
        let n = b.bin.len();
        let ok = with_uri("sub/box%20data.bin", n);
        let objects = read(&ok, Some(&inner)).expect("external");
        assert_eq!(objects[0].mesh.faces.len(), 12);
        assert!(read(&ok, None).unwrap_err().message.contains("not read here"));
        // Shorter byteLength: only that much is read, and it is enough here.
        let e = read(&with_uri("sub/box%20data.bin", n + 1), Some(&inner)).unwrap_err();
        assert!(e.message.contains("the file has only"), "{e}");
        let outside = dir.path().join("outside.bin");
        let refused = [
            ("../outside.bin", "'..'"),
            ("sub/../../outside.bin", "'..'"),
            ("%2E%2E/outside.bin", "'..'"),
            (outside.to_str().expect("utf-8"), "absolute"),
            ("file:///etc/passwd", "scheme"),
            ("http://example.com/x.bin", "scheme"),
            ("sub\\..\\..\\outside.bin", "backslash"),
            ("sub", "not a regular file"),
            ("missing.bin", "cannot open"),
            ("sub/box%2", "percent"),
        ];
        for (uri, why) in refused {
            let e = read(&with_uri(uri, n), Some(&inner)).unwrap_err();
            assert!(
                e.message.contains("refused") && e.message.contains(why),
                "{uri}: {e}"
            );
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&outside, inner.join("link.bin"))
                .expect("symlink");
            let e = read(&with_uri("link.bin", n), Some(&inner)).unwrap_err();
            assert!(e.message.contains("outside the file's folder"), "{e}");
        }
    }

    /// All objects of a read in one mesh, for the shared robustness check.
    fn read_as_one(bytes: &[u8]) -> Result<TriMesh, FormatError> {
        let mut out = TriMesh::default();
        for o in read(bytes, None)? {
            let offset = out.positions.len() as u32;
            out.positions.extend(o.mesh.positions);
            out.faces.extend(o.mesh.faces.iter().map(|f| f.map(|v| v + offset)));
        }
        Ok(out)
    }

    #[test]
    fn mutations_never_panic() {
        crate::io::test_util::assert_robust(read_as_one, &two_boxes());
        let mut b = Builder::default();
        let prim = b.cube();
        let text = b.gltf(json!({"meshes": [{"primitives": [prim]}],
                                 "nodes": [{"mesh": 0, "children": [1]}, {"mesh": 0}]}));
        crate::io::test_util::assert_robust(read_as_one, &text);
    }

    /// The JSON pointers of every number in `v`.
    fn numbers(v: &Value, at: String, out: &mut Vec<String>) {
        match v {
            Value::Number(_) => out.push(at),
            Value::Array(a) => a
                .iter()
                .enumerate()
                .for_each(|(i, x)| numbers(x, format!("{at}/{i}"), out)),
            Value::Object(o) => {
                o.iter().for_each(|(k, x)| numbers(x, format!("{at}/{k}"), out))
            }
            _ => {}
        }
    }

    /// Byte mutations mostly break the JSON syntax; this replaces numbers of a valid
    /// document (counts, offsets, strides, indices, types, transforms) by awkward values
    /// instead, which reach the arithmetic.
    #[test]
    fn json_number_mutations_never_panic() {
        let mut b = Builder::default();
        let prim = b.cube();
        let si = b.view(&[6u16.to_le_bytes(), [0, 0]].concat(), None);
        let sv = b.view(&[1.0f32, 1.0, 2.0].map(f32::to_le_bytes).concat(), None);
        b.accessors[0]["sparse"] = json!({"count": 1,
            "indices": {"bufferView": si, "componentType": 5123},
            "values": {"bufferView": sv}});
        b.views[0]["byteStride"] = json!(12);
        let doc = b.json(json!({
            "meshes": [{"name": "Box", "primitives": [prim, {"attributes": {"POSITION": 0},
                                                            "mode": 5}]}],
            "nodes": [{"children": [1], "translation": [1.0, 2.0, 3.0]},
                      {"mesh": 0, "rotation": [0.0, 0.0, 0.6, 0.8]}, {"mesh": 0}],
            "scenes": [{"nodes": [0, 2]}],
            "scene": 0,
        }));
        let awkward: [Value; 16] = [
            json!(0),
            json!(1),
            json!(2),
            json!(3),
            json!(4),
            json!(6),
            json!(255),
            json!(5121),
            json!(5126),
            json!(65535),
            json!(1u64 << 31),
            json!(u32::MAX),
            json!(1u64 << 32),
            json!(u64::MAX),
            json!(-1),
            json!(1e300),
        ];
        let mut next = crate::io::test_util::xorshift(0x2545_f491_4f6c_dd1d);
        let mut nums = Vec::new();
        numbers(&doc, String::new(), &mut nums);
        let mut ok = 0;
        for _ in 0..3000 {
            let mut d = doc.clone();
            for _ in 0..(1 + next() % 3) {
                let k = (next() % nums.len() as u64) as usize;
                let v = awkward[(next() % awkward.len() as u64) as usize].clone();
                *d.pointer_mut(&nums[k]).expect("pointer") = v;
            }
            if let Ok(objects) = read(&glb(&d, &b.bin), None) {
                ok += 1;
                for o in objects {
                    crate::io::test_util::assert_usable(&o.mesh);
                }
            }
        }
        // Both outcomes are exercised.
        assert!((100..2900).contains(&ok), "{ok} of 3000 read");
    }

    /// The committed fixtures (scripts/make_gltf_fixtures.py) read as documented.
    #[test]
    fn fixtures_read_as_expected() {
        let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/scenes"));
        let get = |name: &str| {
            let bytes = std::fs::read(dir.join(name)).expect(name);
            read(&bytes, Some(dir))
        };
        let two = get("two_boxes.glb").expect("two_boxes");
        let names: Vec<_> = two.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["Body", "Lid"]);
        assert_eq!(two[1].mesh.positions[6], [1.0, 3.0, 1.0]);
        for name in ["box_external.gltf", "strip_fan.gltf", "sparse.gltf"] {
            let objects = get(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(!objects.is_empty());
        }
        let ext = get("box_external.gltf").expect("external");
        assert_eq!(ext[0].mesh.faces.len(), 12);
        assert!((signed_volume(&ext[0].mesh) - 1.0).abs() < 1e-12);
        let sf = get("strip_fan.gltf").expect("strip_fan");
        assert_eq!(sf.iter().map(|o| o.mesh.faces.len()).collect::<Vec<_>>(), [2, 3]);
        let sp = get("sparse.gltf").expect("sparse");
        assert_eq!(sp[0].mesh.positions[6], [1.0, 1.0, 2.0]);
        // Every bad file fails as expected.json says, and every one is listed there.
        let bad = dir.join("bad");
        let expected: Value = serde_json::from_slice(
            &std::fs::read(dir.join("expected.json")).expect("expected.json"),
        )
        .expect("json");
        let expected = expected["bad"].as_object().expect("bad");
        let mut listed = 0;
        for entry in std::fs::read_dir(&bad).expect("bad dir").flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if !(name.ends_with(".gltf") || name.ends_with(".glb")) {
                continue;
            }
            let bytes = std::fs::read(entry.path()).expect("read");
            let e = read(&bytes, Some(&bad)).expect_err(&name);
            let want = &expected[&name];
            assert_eq!(e.kind.as_str(), want["kind"], "{name}: {e}");
            let phrase = want["message_contains"].as_str().expect("phrase");
            assert!(e.message.contains(phrase), "{name}: {phrase:?} not in {e}");
            listed += 1;
        }
        assert_eq!(listed, expected.len());
    }
}
