//! OFF (Object File Format) reader and writer.
//!
//! OFF is simple enough that a hand-written reader is shorter than adapting a crate,
//! and it lets us check the header counts against the bytes that remain before
//! allocating anything. Accepted: an optional `OFF` keyword (or a variant such as
//! `COFF`, `NOFF`, `STCNOFF`, whose extra per-vertex values come after x y z and are
//! ignored), the counts on the keyword's line or on a following line, `#` comments,
//! blank lines, polygon faces (fan-triangulated) and trailing per-face colour values.
//! Refused with a clear error: `OFF BINARY`, `4OFF` and `nOFF` (not 3-D).

use std::io::Write;

use super::text::{lines, non_finite, parse_f64, parse_i64, show, tokens};
use crate::error::FormatError;
use crate::mesh::TriMesh;

/// The shortest possible vertex line, `0 0 0\n`.
const MIN_VERTEX_BYTES: u128 = 6;
/// The shortest possible face line, `3 0 0 0\n`.
const MIN_FACE_BYTES: u128 = 8;

/// Lines with their comments removed, skipping the ones left blank.
fn content_lines(bytes: &[u8]) -> impl Iterator<Item = (u64, usize, &[u8])> {
    lines(bytes).filter_map(|(n, off, line)| {
        let line = match line.iter().position(|&b| b == b'#') {
            Some(hash) => &line[..hash],
            None => line,
        };
        tokens(line).next().is_some().then_some((n, off, line))
    })
}

/// Whether `token` is the OFF keyword or one of its prefixed variants
/// (`ST`, `C`, `N`, `4`, `n` in that order, e.g. `CNOFF`).
fn keyword(token: &[u8]) -> Option<&[u8]> {
    let prefix = token.strip_suffix(b"OFF")?;
    let mut rest = prefix;
    for p in [&b"ST"[..], b"C", b"N", b"4", b"n"] {
        rest = rest.strip_prefix(p).unwrap_or(rest);
    }
    rest.is_empty().then_some(prefix)
}

/// Parses a whole OFF file.
///
/// Returns the file's vertices in order and its polygons fan-triangulated
/// (`(v0, vi, vi+1)`); no welding, unreferenced vertices kept. Errors carry the line.
pub fn read(bytes: &[u8]) -> Result<TriMesh, FormatError> {
    let mut it = content_lines(bytes);
    let Some((mut counts_no, mut counts_off, line)) = it.next() else {
        return Err(FormatError::parse("the file is empty (no OFF header)"));
    };
    let mut toks: Vec<&[u8]> = tokens(line).collect();
    let first = toks.first().copied().unwrap_or_default();
    if let Some(prefix) = keyword(first) {
        if prefix.contains(&b'4') || prefix.contains(&b'n') {
            return Err(FormatError::parse(format!(
                "'{}' OFF files (not 3-D) are not supported",
                show(first)
            ))
            .at_line(counts_no));
        }
        toks.remove(0);
        if toks.first().is_some_and(|t| t.eq_ignore_ascii_case(b"BINARY")) {
            return Err(
                FormatError::parse("binary OFF is not supported").at_line(counts_no)
            );
        }
        if toks.is_empty() {
            // The counts are on the next line that is not blank or a comment.
            let Some((no, off, line)) = it.next() else {
                return Err(FormatError::parse("the file ends after the OFF keyword")
                    .at_line(counts_no));
            };
            (counts_no, counts_off) = (no, off);
            toks = tokens(line).collect();
        }
    } else if parse_i64(first, String::new).is_err() {
        return Err(FormatError::parse(format!(
            "not an OFF file: expected 'OFF' or the vertex and face counts, found '{}'",
            show(first)
        ))
        .at_line(counts_no));
    }
    read_body(&bytes[counts_off..], counts_no, &toks, it)
}

/// Reads the vertices and faces after the counts line (`counts_no`, tokens `counts`);
/// `rest` is the file from the counts line on, to check the counts against.
fn read_body<'a>(
    rest: &[u8],
    counts_no: u64,
    counts: &[&[u8]],
    mut it: impl Iterator<Item = (u64, usize, &'a [u8])>,
) -> Result<TriMesh, FormatError> {
    let at = |e: FormatError| e.at_line(counts_no);
    if counts.len() < 2 {
        return Err(at(FormatError::parse(
            "expected the vertex and face counts (\"#V #F #E\") after OFF",
        )));
    }
    let nv = parse_i64(counts[0], || "vertex count".into()).map_err(at)?;
    let nf = parse_i64(counts[1], || "face count".into()).map_err(at)?;
    if nv < 0 || nf < 0 {
        return Err(at(FormatError::parse(format!(
            "negative count ({nv} vertices, {nf} faces)"
        ))));
    }
    let (nv, nf) = (nv as u64, nf as u64);
    // Check the counts against the bytes left before allocating by them.
    let remaining = rest.len() as u128;
    let needed = nv as u128 * MIN_VERTEX_BYTES + nf as u128 * MIN_FACE_BYTES;
    if needed > remaining + 1 {
        return Err(at(FormatError::parse(format!(
            "the header claims {nv} vertices and {nf} faces (at least {needed} bytes) \
             but the file has {remaining} bytes"
        ))));
    }
    if nv > u32::MAX as u64 {
        return Err(at(FormatError::invalid(format!("too many vertices ({nv})"))));
    }
    if nf == 0 {
        return Err(at(FormatError::invalid("the file has no faces")));
    }
    let (nv, nf) = (nv as usize, nf as usize);

    let mut positions = Vec::with_capacity(nv);
    for i in 0..nv {
        let Some((no, _, line)) = it.next() else {
            return Err(FormatError::parse(format!(
                "the file ends after {i} of {nv} vertices"
            )));
        };
        let mut t = tokens(line);
        let mut p = [0.0; 3];
        for c in &mut p {
            let tok = t.next().ok_or_else(|| {
                FormatError::parse(format!("vertex {i} has fewer than 3 coordinates"))
                    .at_line(no)
            })?;
            *c = parse_f64(tok, || format!("vertex {i}")).map_err(|e| e.at_line(no))?;
        }
        if !crate::geometry::is_finite_point(&p) {
            return Err(non_finite(i, p).at_line(no));
        }
        positions.push(p);
    }

    let mut faces = Vec::with_capacity(nf);
    let mut poly: Vec<u32> = Vec::new();
    let mut toks: Vec<&[u8]> = Vec::new();
    for f in 0..nf {
        let Some((no, _, line)) = it.next() else {
            return Err(FormatError::parse(format!(
                "the file ends after {f} of {nf} faces"
            )));
        };
        let at = |e: FormatError| e.at_line(no);
        toks.clear();
        toks.extend(tokens(line));
        let first = toks.first().copied().unwrap_or_default();
        let n = parse_i64(first, || format!("face {f} vertex count")).map_err(at)?;
        if n < 3 {
            return Err(at(FormatError::invalid(format!(
                "face {f} has {n} vertices (a face needs at least 3)"
            ))));
        }
        // `n` is untrusted: compare it with the tokens actually on the line.
        if n as u64 >= toks.len() as u64 {
            return Err(at(FormatError::parse(format!(
                "face {f} claims {n} vertices but its line has only {} indices",
                toks.len() - 1
            ))));
        }
        poly.clear();
        for tok in &toks[1..=n as usize] {
            let v = parse_i64(tok, || format!("face {f}")).map_err(at)?;
            if v < 0 || v as u64 >= nv as u64 {
                return Err(at(FormatError::invalid(format!(
                    "face {f} refers to vertex {v} but the file has {nv} vertices"
                ))));
            }
            poly.push(v as u32);
        }
        for w in poly[1..].windows(2) {
            faces.push([poly[0], w[0], w[1]]);
        }
    }
    Ok(TriMesh { positions, faces })
}

/// Writes `mesh` as ASCII OFF, coordinates with full f64 precision (`{}` round-trips).
pub fn write<W: Write>(w: &mut W, mesh: &TriMesh) -> std::io::Result<()> {
    writeln!(w, "OFF")?;
    writeln!(w, "{} {} 0", mesh.positions.len(), mesh.faces.len())?;
    super::text::write_vertices_and_faces(w, mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;
    use crate::io::test_util::{assert_robust, assert_usable};

    const TETRA: &[u8] = b"OFF\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n\
        3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

    fn err(bytes: &[u8]) -> FormatError {
        read(bytes).expect_err("must be an error")
    }

    #[test]
    fn reads_tetrahedron() {
        let m = read(TETRA).expect("valid");
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.faces, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]);
        assert_eq!(m.positions[3], [0.0, 0.0, 1.0]);
    }

    #[test]
    fn counts_on_keyword_line_comments_blank_lines_crlf() {
        let src = b"# made by hand\r\nOFF 3 1 0 # counts here\r\n\r\n0 0 0\r\n\
            # a comment between vertices\r\n1 0 0\r\n0 1 0\r\n3 0 1 2\r\n";
        let m = read(src).expect("valid");
        assert_eq!((m.positions.len(), m.faces.len()), (3, 1));
    }

    #[test]
    fn no_keyword_and_variants() {
        let m = read(b"3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").expect("valid");
        assert_eq!(m.faces.len(), 1);
        let m = read(b"COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 0 0\n3 0 1 2\n")
            .expect("valid");
        assert_eq!(m.positions[1], [1.0, 0.0, 0.0]);
        let m =
            read(b"NOFF\n3 1\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2 1 0 0\n")
                .expect("valid");
        assert_eq!(m.faces, vec![[0, 1, 2]]);
    }

    #[test]
    fn polygons_fan_and_face_colours_ignored_unreferenced_kept() {
        let src = b"OFF\n6 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n-1 0.5 0\n9 9 9\n\
            5 0 1 2 3 4 255 0 0\n";
        let m = read(src).expect("valid");
        assert_eq!(m.positions.len(), 6);
        assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
        assert_usable(&m);
    }

    #[test]
    fn full_precision_coordinates() {
        let m = read(b"OFF\n3 1 0\n0.1 1e-300 -2.5e10\n1 0 0\n0 1 0\n3 0 1 2\n")
            .expect("valid");
        assert_eq!(m.positions[0], [0.1, 1e-300, -2.5e10]);
    }

    #[test]
    fn errors() {
        assert_eq!(err(b"").kind, ErrorKind::Parse);
        assert_eq!(err(b"# only a comment\n\n").kind, ErrorKind::Parse);
        let e = err(b"PLY\n3 1 0\n");
        assert!(e.message.contains("not an OFF file"), "{e}");
        assert_eq!(e.line, Some(1));
        let e = err(b"OFF\n");
        assert!(e.message.contains("ends after the OFF keyword"), "{e}");
        let e = err(b"OFF\n3\n");
        assert!(e.message.contains("counts"), "{e}");
        let e = err(b"OFF\n-3 1 0\n");
        assert!(e.message.contains("negative"), "{e}");
        let e = err(b"OFF BINARY\n3 1 0\n");
        assert!(e.message.contains("binary"), "{e}");
        let e = err(b"4OFF\n3 1 0\n");
        assert!(e.message.contains("not 3-D"), "{e}");
    }

    #[test]
    fn huge_header_count_is_refused_before_allocating() {
        let e = err(b"OFF\n4000000000 4000000000 0\n0 0 0\n");
        assert_eq!(e.kind, ErrorKind::Parse);
        assert!(e.message.contains("claims 4000000000 vertices"), "{e}");
        assert_eq!(e.line, Some(2));
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n");
        assert!(e.message.contains("claims 4000000000 vertices but its line"), "{e}");
        assert_eq!(e.line, Some(6));
    }

    #[test]
    fn truncated() {
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n");
        assert!(e.message.contains("claims 3 vertices and 1 faces"), "{e}");
        let e = err(b"OFF\n3 1 0\n0.0000 0.0000 0.0000\n1.0000 0.0000 0.0000\n");
        assert!(e.message.contains("ends after 2 of 3 vertices"), "{e}");
        let e = err(b"OFF\n3 2 0\n0.0 0.0 0.0\n1 0 0\n0 1 0\n3 0 1 2\n");
        assert!(e.message.contains("ends after 1 of 2 faces"), "{e}");
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n");
        assert!(e.message.contains("fewer than 3"), "{e}");
        assert_eq!(e.line, Some(4));
    }

    #[test]
    fn non_finite_and_bad_numbers() {
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
        assert_eq!(e.kind, ErrorKind::InvalidMesh);
        assert_eq!(e.message, "vertex 1 has a non-finite coordinate (NaN)");
        assert_eq!(e.line, Some(4));
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 -inf 0\n3 0 1 2\n");
        assert!(e.message.contains("vertex 2 has a non-finite coordinate (-inf)"), "{e}");
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n");
        assert_eq!(e.kind, ErrorKind::Parse);
        assert!(e.message.contains("'x' is not a number"), "{e}");
    }

    #[test]
    fn bad_faces() {
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
        assert_eq!(e.kind, ErrorKind::InvalidMesh);
        assert_eq!(e.message, "face 0 refers to vertex 3 but the file has 3 vertices");
        assert_eq!(e.line, Some(6));
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n");
        assert!(e.message.contains("refers to vertex -1"), "{e}");
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
        assert!(e.message.contains("face 0 has 2 vertices"), "{e}");
        let e = err(b"OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n");
        assert_eq!(e.message, "the file has no faces");
    }

    #[test]
    fn garbage_never_panics() {
        assert_robust(read, TETRA);
        assert_robust(read, b"COFF 4 2 0\n0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n1 1 0\n0 1 0\n4 0 1 2 3\n3 0 1 2\n");
        assert_robust(read, &[0xff, 0x00, 0x13, b'\n', 0x80]);
    }

    #[test]
    fn round_trip() {
        crate::io::test_util::assert_bit_exact(write, read);
    }
}
