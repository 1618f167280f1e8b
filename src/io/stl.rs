//! stl reader and writer (placeholder).

use crate::error::FormatError;
use crate::mesh::TriMesh;

/// Parses a whole stl file.
pub fn read(bytes: &[u8]) -> Result<TriMesh, FormatError> {
    let _ = bytes;
    Err(FormatError::parse("not implemented"))
}

/// Placeholder writer.
pub fn write<W: std::io::Write>(w: &mut W, mesh: &TriMesh) -> std::io::Result<()> {
    let _ = (w, mesh);
    Ok(())
}
