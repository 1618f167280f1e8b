//! Reading and writing meshes: OBJ, PLY, STL and OFF.
//!
//! Every reader takes the whole file as bytes and returns the mesh exactly as the file
//! has it (polygons fan-triangulated, no welding), or a [`FormatError`] with the line
//! or byte offset. Readers never open another file (OBJ `mtllib` is refused), never
//! allocate more than the remaining bytes can hold, and never panic on bad input.
//! Writers go through [`write`], which writes a temporary file beside the target and
//! renames it into place, so an interrupted run never leaves a half-written mesh.

pub mod obj;
pub mod off;
pub mod ply;
pub mod stl;

use std::path::Path;

use crate::error::{Error, FormatError, Result};
use crate::mesh::TriMesh;

/// A mesh file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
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

/// Reads the mesh at `path`, choosing the reader by extension.
pub fn read(path: &Path) -> Result<TriMesh> {
    let format =
        Format::from_path(path).ok_or_else(|| Error::UnsupportedFormat { path: path.into() })?;
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    read_bytes(&bytes, format).map_err(|e| Error::format(path, e))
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
/// then a rename over the target.
pub fn write(path: &Path, mesh: &TriMesh, format: Format) -> Result<()> {
    let _ = (path, mesh, format);
    todo!("helper: atomic write")
}
