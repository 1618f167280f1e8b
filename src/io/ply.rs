//! ply reader and writer (placeholder).

use crate::error::FormatError;
use crate::mesh::TriMesh;

/// Parses a whole ply file.
pub fn read(bytes: &[u8]) -> Result<TriMesh, FormatError> {
    let _ = bytes;
    Err(FormatError::parse("not implemented"))
}

/// Temporary.
pub fn write_with_face_colors<W: std::io::Write>(
    w: &mut W,
    mesh: &TriMesh,
    colors: &[[u8; 3]],
) -> std::io::Result<()> {
    let _ = (w, mesh, colors);
    Ok(())
}
