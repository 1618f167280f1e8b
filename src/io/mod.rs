//! Reading and writing meshes: OBJ, PLY, STL and OFF; reading the objects of scene
//! files: glTF 2.0 and 3MF ([`read_scene`]).
//!
//! Every reader takes the whole file as bytes and returns the mesh exactly as the file
//! has it (polygons fan-triangulated, no welding), or a [`FormatError`] with the line
//! or byte offset; [`read_attributed`] also returns what the file carries beside the
//! geometry ([`Attributes`]), and [`write_attributed`] writes what of it a format
//! holds. Readers never open another file (OBJ `mtllib` is refused), never
//! allocate more than the remaining bytes can hold, and never panic on bad input.
//! Writers go through [`write()`], which writes a temporary file beside the target and
//! renames it into place, so an interrupted run never leaves a half-written mesh.

mod atomic;
pub mod export;
pub mod gltf;
pub mod obj;
pub mod off;
pub mod ply;
pub mod scene;
pub mod stl;
mod text;
pub mod threemf;

pub use atomic::write_atomic;

use std::path::{Path, PathBuf};

use crate::error::{Error, FormatError, Result};
use crate::mesh::{Attributes, TriMesh};

/// A mesh file format.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Wavefront OBJ (text).
    Obj,
    /// Stanford PLY (ASCII or binary; written as binary little-endian).
    Ply,
    /// STL (ASCII or binary; written as binary, f32 coordinates).
    Stl,
    /// Object File Format (text).
    Off,
}

impl Format {
    /// The format of a path, from its extension (case-insensitive).
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?;
        Format::from_name(ext)
    }

    /// The format named `name` (`"obj"`, `"PLY"`, …).
    pub fn from_name(name: &str) -> Option<Format> {
        match name.to_ascii_lowercase().as_str() {
            "obj" => Some(Format::Obj),
            "ply" => Some(Format::Ply),
            "stl" => Some(Format::Stl),
            "off" => Some(Format::Off),
            _ => None,
        }
    }

    /// The file extension, lower case, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Obj => "obj",
            Format::Ply => "ply",
            Format::Stl => "stl",
            Format::Off => "off",
        }
    }
}

/// A scene format: a file of several mesh objects ([`scene::SceneObject`]), read by
/// [`read_scene`] and reported one entry per object. meshfix does not write them
/// (`flow` writes each object as PLY unless `--format` says otherwise).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SceneFormat {
    /// glTF 2.0, JSON (`.gltf`) or binary (`.glb`).
    Gltf,
    /// 3D Manufacturing Format (`.3mf`).
    ThreeMf,
}

impl SceneFormat {
    /// The scene format of a path, from its extension (case-insensitive).
    pub fn from_path(path: &Path) -> Option<SceneFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "gltf" | "glb" => Some(SceneFormat::Gltf),
            "3mf" => Some(SceneFormat::ThreeMf),
            _ => None,
        }
    }
}

/// Whether the directory walk picks `path` up: a mesh or a scene extension.
pub fn is_input(path: &Path) -> bool {
    Format::from_path(path).is_some() || SceneFormat::from_path(path).is_some()
}

/// Reads every object of the scene file at `path` ([`SceneFormat`]). A glTF file's
/// external buffers are read only from inside its own folder ([`gltf::read`]).
pub fn read_scene(path: &Path, format: SceneFormat) -> Result<Vec<scene::SceneObject>> {
    let bytes = read_file(path)?;
    if bytes.is_empty() {
        return Err(Error::format(path, FormatError::parse("the file is empty")));
    }
    let objects = match format {
        SceneFormat::Gltf => gltf::read(&bytes, path.parent()),
        SceneFormat::ThreeMf => threemf::read(&bytes),
    };
    objects.map_err(|e| Error::format(path, e))
}

/// The bytes of the regular file at `path` ([`Error::Io`] for a folder or anything
/// unreadable).
fn read_file(path: &Path) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(folder_error(path));
    }
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// The [`Error::Io`] of a folder given where a file was expected: why it could not be
/// listed (the walk reports unreadable folders so), or that it is a folder.
fn folder_error(path: &Path) -> Error {
    let reason = match std::fs::read_dir(path) {
        Err(e) => e,
        Ok(_) => std::io::Error::other("is a folder, not a mesh file"),
    };
    Error::io(path, reason)
}

/// `p` with `/` separators, as the report shows paths.
pub fn display_path(p: &Path) -> String {
    let s = p.to_string_lossy();
    if std::path::MAIN_SEPARATOR == '/' {
        s.into_owned()
    } else {
        s.replace(std::path::MAIN_SEPARATOR, "/")
    }
}

/// `Err(WouldOverwriteInput)` when writing `out` could replace an input: `out` exists
/// and is one of the `inputs` named as files, or is a mesh file inside an input folder
/// (compared after resolving links, erring on the side of refusing). meshfix's own
/// outputs ([`export::is_own_output`]) inside an input folder may be replaced: the
/// directory walk never reads them.
pub fn refuse_input(out: &Path, inputs: &[PathBuf]) -> Result<()> {
    let Ok(target) = out.canonicalize() else { return Ok(()) };
    let is_mesh = Format::from_path(out).is_some() && !export::is_own_output(out);
    for input in inputs {
        let Ok(input) = input.canonicalize() else { continue };
        if target == input || (is_mesh && input.is_dir() && target.starts_with(&input)) {
            return Err(Error::WouldOverwriteInput { path: out.to_path_buf() });
        }
    }
    Ok(())
}

/// Reads the mesh at `path`, choosing the reader by extension.
///
/// A path that does not exist or cannot be read, and a folder (a folder the walk
/// could not list), are [`Error::Io`] with the operating system's reason; only an
/// existing file with an extension meshfix does not read is
/// [`Error::UnsupportedFormat`].
pub fn read(path: &Path) -> Result<TriMesh> {
    let (bytes, format) = mesh_file(path)?;
    read_bytes(&bytes, format).map_err(|e| Error::format(path, e))
}

/// The bytes of the mesh file at `path` and its format by extension, with the errors
/// [`read`] documents.
fn mesh_file(path: &Path) -> Result<(Vec<u8>, Format)> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(folder_error(path));
    }
    let format = Format::from_path(path)
        .ok_or_else(|| Error::UnsupportedFormat { path: path.into() })?;
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    Ok((bytes, format))
}

/// [`read`], with the attributes the file carries ([`Attributes`]: OBJ `vt`/`vn`,
/// PLY vertex normals, texture coordinates and colours; none for STL and OFF).
pub fn read_attributed(path: &Path) -> Result<(TriMesh, Attributes)> {
    let (bytes, format) = mesh_file(path)?;
    read_bytes_attributed(&bytes, format).map_err(|e| Error::format(path, e))
}

/// [`read_bytes`], with the attributes ([`read_attributed`]).
pub fn read_bytes_attributed(
    bytes: &[u8],
    format: Format,
) -> Result<(TriMesh, Attributes), FormatError> {
    match format {
        Format::Obj if !bytes.is_empty() => obj::read_attributed(bytes),
        Format::Ply if !bytes.is_empty() => ply::read_attributed(bytes),
        _ => read_bytes(bytes, format).map(|m| (m, Attributes::default())),
    }
}

/// Parses `bytes` as `format`.
pub fn read_bytes(bytes: &[u8], format: Format) -> Result<TriMesh, FormatError> {
    if bytes.is_empty() {
        return Err(FormatError::parse("the file is empty"));
    }
    match format {
        Format::Obj => obj::read(bytes),
        Format::Ply => ply::read(bytes),
        Format::Stl => stl::read(bytes),
        Format::Off => off::read(bytes),
    }
}

/// Writes `mesh` to `path` as `format`, atomically: a temporary file in the same folder,
/// then a rename over the target (see [`write_atomic`]).
///
/// A mesh with a coordinate `format` cannot store ([`representable`]) is refused
/// before anything is written: [`Error::Unrepresentable`], naming `path`, the vertex
/// and the formats that keep it.
pub fn write(path: &Path, mesh: &TriMesh, format: Format) -> Result<()> {
    representable(mesh, format)
        .map_err(|source| Error::Unrepresentable { path: path.to_path_buf(), source })?;
    write_atomic(path, |w| write_checked(w, mesh, &Attributes::default(), format))
}

/// Whether every coordinate of `mesh` is finite as `format` stores it, else the first
/// vertex that is not. Every reader rejects a non-finite coordinate, so a file
/// holding one is no output (issue 27: a flow of a mesh whose corrupted coordinates
/// span 1e36 wrote an STL vertex at −inf and its own re-check rejected it). Exact:
/// STL's rounding to `f32` is the `as` cast the writer does (round to nearest), so a
/// coordinate that rounds down to `f32::MAX` passes. STL writes only the corners of
/// faces, so only vertices that faces use are checked there; the other formats write
/// every vertex.
pub fn representable(
    mesh: &TriMesh,
    format: Format,
) -> std::result::Result<(), crate::error::Unrepresentable> {
    let bad = |p: &[f64; 3]| match format {
        Format::Stl => p.iter().copied().find(|&c| !(c as f32).is_finite()),
        Format::Obj | Format::Ply | Format::Off => {
            p.iter().copied().find(|c| !c.is_finite())
        }
    };
    let first = match format {
        Format::Stl => mesh.faces.iter().flatten().find_map(|&v| {
            let p = mesh.positions.get(v as usize)?;
            bad(p).map(|c| (v as usize, c))
        }),
        Format::Obj | Format::Ply | Format::Off => {
            mesh.positions.iter().enumerate().find_map(|(v, p)| bad(p).map(|c| (v, c)))
        }
    };
    match first {
        Some((vertex, value)) => {
            Err(crate::error::Unrepresentable { vertex, value, format })
        }
        None => Ok(()),
    }
}

/// Writes `mesh` as `format` to any writer (OBJ and OFF as text, STL as binary, PLY as
/// binary little-endian with double coordinates); a coordinate `format` cannot store
/// ([`representable`]) is an `InvalidInput` error before anything is written.
pub fn write_to(
    w: &mut dyn std::io::Write,
    mesh: &TriMesh,
    format: Format,
) -> std::io::Result<()> {
    write_to_attributed(w, mesh, &Attributes::default(), format)
}

/// [`write()`] with the attributes `format` can hold: OBJ the texture coordinates and
/// normals ([`obj::write_attributed`]), PLY all three ([`ply::write_attributed`]);
/// STL and OFF none (README "What a written mesh keeps").
pub fn write_attributed(
    path: &Path,
    mesh: &TriMesh,
    attributes: &Attributes,
    format: Format,
) -> Result<()> {
    representable(mesh, format)
        .map_err(|source| Error::Unrepresentable { path: path.to_path_buf(), source })?;
    write_atomic(path, |w| write_checked(w, mesh, attributes, format))
}

/// [`write_to`] with the attributes ([`write_attributed`]).
pub fn write_to_attributed(
    w: &mut dyn std::io::Write,
    mesh: &TriMesh,
    attributes: &Attributes,
    format: Format,
) -> std::io::Result<()> {
    representable(mesh, format)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
    write_checked(w, mesh, attributes, format)
}

/// The writers' dispatch, for a mesh [`representable`] already accepted (the path
/// writers check it once, with the typed error).
fn write_checked(
    mut w: &mut dyn std::io::Write,
    mesh: &TriMesh,
    attributes: &Attributes,
    format: Format,
) -> std::io::Result<()> {
    match format {
        Format::Obj => obj::write_attributed(&mut w, mesh, attributes),
        Format::Ply => ply::write_attributed(&mut w, mesh, attributes),
        Format::Stl => stl::write(&mut w, mesh),
        Format::Off => off::write(&mut w, mesh),
    }
}

/// `mesh` with its positions rounded as `format` stores them, so that a mesh can be
/// re-checked exactly as it was written: STL stores f32 (each coordinate is rounded to
/// the nearest f32); OBJ and OFF are written with round-tripping f64 text and PLY with
/// `double` coordinates, so they are unchanged.
pub fn as_written(mesh: &TriMesh, format: Format) -> TriMesh {
    match format {
        Format::Stl => TriMesh {
            positions: mesh
                .positions
                .iter()
                .map(|p| p.map(|c| c as f32 as f64))
                .collect(),
            faces: mesh.faces.clone(),
        },
        Format::Obj | Format::Ply | Format::Off => mesh.clone(),
    }
}

#[cfg(test)]
pub(crate) mod test_util {
    //! Checks shared by the readers' tests.

    use crate::error::FormatError;
    use crate::mesh::TriMesh;

    /// Writes awkward values (−0.0, a subnormal, 1e300, non-terminating decimals) and
    /// checks they read back bit for bit.
    pub(crate) fn assert_bit_exact(
        write: fn(&mut Vec<u8>, &TriMesh) -> std::io::Result<()>,
        read: fn(&[u8]) -> Result<TriMesh, FormatError>,
    ) {
        let m = TriMesh::new(
            vec![
                [0.1, -2.0 / 3.0, 1e-310],
                [1e300, 0.0, -0.0],
                [std::f64::consts::PI, 1.0, 2.0],
            ],
            vec![[0, 1, 2], [2, 1, 0]],
        );
        let mut buf = Vec::new();
        write(&mut buf, &m).expect("write");
        let back = read(&buf).expect("read back");
        assert_eq!(back.faces, m.faces);
        for (a, b) in back.positions.iter().zip(&m.positions) {
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        }
    }

    /// A reader under test.
    pub(crate) type Reader = fn(&[u8]) -> Result<TriMesh, FormatError>;

    /// Asserts that an `Ok` mesh is usable: indices in range, coordinates finite.
    pub(crate) fn assert_usable(mesh: &TriMesh) {
        assert!(!mesh.faces.is_empty());
        let n = mesh.positions.len();
        assert!(mesh.faces.iter().flatten().all(|&v| (v as usize) < n));
        assert!(mesh.positions.iter().flatten().all(|c| c.is_finite()));
    }

    /// A fixed xorshift sequence: reproducible corruptions without a dependency.
    pub(crate) fn xorshift(seed: u64) -> impl FnMut() -> u64 {
        let mut state = seed;
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        }
    }

    /// `bytes` with 1 to 4 bytes overwritten, each by a random byte or one of
    /// `special` (the characters a format gives meaning to), drawn from `next`.
    pub(crate) fn corrupt(
        bytes: &[u8],
        next: &mut impl FnMut() -> u64,
        special: &[u8],
    ) -> Vec<u8> {
        let mut v = bytes.to_vec();
        for _ in 0..(1 + next() % 4) {
            if v.is_empty() {
                break;
            }
            let i = (next() % v.len() as u64) as usize;
            let r = next();
            v[i] = if r % 2 == 0 {
                r as u8
            } else {
                special[(r / 2) as usize % special.len()]
            };
        }
        v
    }

    /// Feeds every prefix of `bytes` and many random corruptions of it to `read`: it
    /// must return (either way) without panicking, and any mesh it returns must be
    /// usable.
    pub(crate) fn assert_robust(read: Reader, bytes: &[u8]) {
        for end in 0..=bytes.len() {
            if let Ok(m) = read(&bytes[..end]) {
                assert_usable(&m);
            }
        }
        let mut next = xorshift(0x9e37_79b9_7f4a_7c15);
        let special = [0u8, 0xff, b'-', b'9', b'\n', b' ', b'/', b'e', b'.', 0x80];
        for _ in 0..2000 {
            if let Ok(m) = read(&corrupt(bytes, &mut next, &special)) {
                assert_usable(&m);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> TriMesh {
        TriMesh::new(
            vec![
                [0.1, 0.2, 0.3],
                [1.0, 0.0, 0.0],
                [0.0, 1.0 / 3.0, 0.0],
                [0.0, 0.0, 1.0],
            ],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
    }

    #[test]
    fn write_then_read_every_format() {
        let dir = tempfile::tempdir().expect("tempdir");
        let m = sample();
        for format in [Format::Obj, Format::Ply, Format::Stl, Format::Off] {
            let path =
                dir.path().join(format!("out.{}", format.extension().to_uppercase()));
            write(&path, &m, format).expect("write");
            let back = read(&path).expect("read");
            assert_eq!(back.faces.len(), m.faces.len());
            let written = as_written(&m, format);
            if format == Format::Stl {
                assert_eq!(back.positions.len(), 3 * m.faces.len());
                for (f, face) in m.faces.iter().enumerate() {
                    for (k, &v) in face.iter().enumerate() {
                        assert_eq!(
                            back.positions[3 * f + k],
                            written.positions[v as usize]
                        );
                    }
                }
                assert_ne!(written.positions[0], m.positions[0]);
            } else {
                assert_eq!(back, written);
                assert_eq!(written, m);
            }
        }
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .expect("dir")
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
    }

    #[test]
    fn a_coordinate_a_format_cannot_store_is_refused_before_writing() {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut m = sample();
        // Beyond f32::MAX by more than half an ulp: STL would store −inf.
        m.positions[3][1] = -3.5e38;
        for format in [Format::Obj, Format::Ply, Format::Off] {
            let path = dir.path().join(format!("far.{}", format.extension()));
            write(&path, &m, format).expect("double precision keeps it");
            let back = read(&path).expect("reads back");
            assert!(back.positions.iter().flatten().all(|c| c.is_finite()));
        }
        let path = dir.path().join("far.stl");
        let e = write(&path, &m, Format::Stl).expect_err("STL overflows");
        assert_eq!(e.kind(), crate::ErrorKind::Io);
        let message = e.message();
        for part in ["far.stl", "not written", "vertex 3", "-3.5e38", "-inf", "PLY, OBJ"]
        {
            assert!(message.contains(part), "{part}: {message}");
        }
        assert!(!path.exists(), "nothing is written");
        let mut buf = Vec::new();
        let e = write_to(&mut buf, &m, Format::Stl).expect_err("the writer refuses too");
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
        assert!(buf.is_empty());
        // Rounding to nearest: a value that rounds down to f32::MAX is stored.
        m.positions[3][1] = -(f32::MAX as f64) * (1.0 + f64::EPSILON);
        write(&path, &m, Format::Stl).expect("rounds to -f32::MAX");
        assert!(read(&path).is_ok());
        // An unused vertex is not written in STL, and is refused in the others.
        m.positions.push([f64::INFINITY, 0.0, 0.0]);
        write(&path, &m, Format::Stl).expect("STL writes the faces' corners only");
        let e = write(&dir.path().join("inf.ply"), &m, Format::Ply).expect_err("inf");
        assert!(e.message().contains("vertex 4 has a non-finite coordinate (inf)"));
    }

    #[test]
    fn read_errors_name_the_path() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("bad.off");
        std::fs::write(&path, b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
            .expect("write");
        let e = read(&path).expect_err("bad index");
        assert_eq!(e.kind(), crate::ErrorKind::InvalidMesh);
        assert_eq!(e.line(), Some(6));
        assert!(e.to_string().contains("bad.off"), "{e}");
        let e = read(&dir.path().join("empty.stl")).expect_err("missing");
        assert_eq!(e.kind(), crate::ErrorKind::Io);
        // Only an existing file with an unknown extension is `parse`; a missing path,
        // whatever its extension, and a folder are `io` with the OS reason.
        std::fs::write(dir.path().join("x.txt"), b"not a mesh").expect("write");
        let e = read(&dir.path().join("x.txt")).expect_err("extension");
        assert_eq!(e.kind(), crate::ErrorKind::Parse);
        for missing in ["y.txt", "no/such/folder"] {
            let e = read(&dir.path().join(missing)).expect_err("missing");
            assert_eq!(e.kind(), crate::ErrorKind::Io, "{missing}");
            assert!(e.message().contains("os error"), "{}", e.message());
        }
        let e = read(dir.path()).expect_err("a folder");
        assert_eq!(e.kind(), crate::ErrorKind::Io);
        assert!(read_bytes(b"", Format::Ply).is_err());
    }

    /// Every mesh in the shared test set reads with the vertex and face counts that
    /// `SOURCES.md` lists ("file V" and "F").
    #[test]
    #[cfg_attr(not(shared_meshes), ignore = "needs ../shared/meshes (absent)")]
    fn shared_meshes_match_sources_md() {
        let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes"));
        let Ok(table) = std::fs::read_to_string(dir.join("SOURCES.md")) else {
            eprintln!(
                "note: {} not found; skipping the shared-mesh check",
                dir.display()
            );
            return;
        };
        let mut checked = 0;
        for row in table.lines().filter(|l| l.starts_with("| ")) {
            let cols: Vec<&str> = row.split('|').map(str::trim).collect();
            let (name, file_v, f) = (cols[1], cols[5], cols[7]);
            let (Ok(file_v), Ok(f)) = (file_v.parse::<usize>(), f.parse::<usize>())
            else {
                continue;
            };
            let m = read(&dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!((m.positions.len(), m.faces.len()), (file_v, f), "{name}");
            assert!(m.faces.iter().flatten().all(|&v| (v as usize) < m.positions.len()));
            checked += 1;
        }
        let files = std::fs::read_dir(dir)
            .expect("meshes dir")
            .flatten()
            .filter(|e| Format::from_path(&e.path()).is_some())
            .count();
        assert_eq!(checked, files, "every mesh file has a SOURCES.md row");
    }
}
