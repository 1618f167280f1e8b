//! obj reader and writer (placeholder).

use crate::error::FormatError;
use crate::mesh::TriMesh;

/// Parses a whole obj file.
pub fn read(bytes: &[u8]) -> Result<TriMesh, FormatError> {
    let _ = bytes;
    Err(FormatError::parse("not implemented"))
}
