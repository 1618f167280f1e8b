//! Small helpers shared by the text readers (OFF, ASCII STL, the OBJ line scan).
//!
//! They work on bytes rather than `&str` so that a stray non-UTF-8 byte in a comment
//! does not reject an otherwise good file; only the tokens that are parsed as numbers
//! must be ASCII.

use crate::error::FormatError;

/// Iterates over the lines of `bytes` as `(1-based line number, byte offset, line)`,
/// with the `\n` and a trailing `\r` removed.
pub(crate) fn lines(bytes: &[u8]) -> impl Iterator<Item = (u64, usize, &[u8])> {
    let mut start = 0usize;
    let mut number = 0u64;
    std::iter::from_fn(move || {
        if start >= bytes.len() {
            return None;
        }
        let rest = &bytes[start..];
        let (line, advance) = match rest.iter().position(|&b| b == b'\n') {
            Some(end) => (&rest[..end], end + 1),
            None => (rest, rest.len()),
        };
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        let offset = start;
        start += advance;
        number += 1;
        Some((number, offset, line))
    })
}

/// The whitespace-separated tokens of `line`.
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty())
}

/// `token` as text for an error message (lossy, shortened).
pub(crate) fn show(token: &[u8]) -> String {
    // Printable ASCII as is; anything else escaped (`\x16`), so that binary garbage
    // does not reach the user's terminal raw.
    let mut out = String::new();
    for (i, &b) in token.iter().enumerate() {
        if i == 40 {
            out.push('…');
            break;
        }
        if (0x20..0x7f).contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("\\x{b:02x}"));
        }
    }
    out
}

/// Parses `token` as an f64 (any spelling Rust accepts, including `nan` and `inf`:
/// finiteness is checked by the caller, which can say which vertex it was). `what`
/// names the value for the error message; it is called only on failure, so the fast
/// path formats no string per number.
pub(crate) fn parse_f64(
    token: &[u8],
    what: impl FnOnce() -> String,
) -> Result<f64, FormatError> {
    std::str::from_utf8(token).ok().and_then(|s| s.parse::<f64>().ok()).ok_or_else(|| {
        FormatError::parse(format!("{}: '{}' is not a number", what(), show(token)))
    })
}

/// Parses `token` as a decimal integer (`what` as for [`parse_f64`]).
pub(crate) fn parse_i64(
    token: &[u8],
    what: impl FnOnce() -> String,
) -> Result<i64, FormatError> {
    std::str::from_utf8(token).ok().and_then(|s| s.parse::<i64>().ok()).ok_or_else(|| {
        FormatError::parse(format!("{}: '{}' is not an integer", what(), show(token)))
    })
}

/// The error for a non-finite coordinate of vertex `index` (as the file numbers it).
pub(crate) fn non_finite(index: usize, p: [f64; 3]) -> FormatError {
    let bad = p.iter().find(|c| !c.is_finite()).copied().unwrap_or(f64::NAN);
    FormatError::invalid(format!("vertex {index} has a non-finite coordinate ({bad})"))
}

/// The body shared by ASCII OFF and ASCII PLY: `x y z` lines (full f64 precision:
/// `{}` round-trips), then `3 a b c` lines.
pub(crate) fn write_vertices_and_faces<W: std::io::Write>(
    w: &mut W,
    mesh: &crate::mesh::TriMesh,
) -> std::io::Result<()> {
    for [x, y, z] in &mesh.positions {
        writeln!(w, "{x} {y} {z}")?;
    }
    for [a, b, c] in &mesh.faces {
        writeln!(w, "3 {a} {b} {c}")?;
    }
    Ok(())
}
