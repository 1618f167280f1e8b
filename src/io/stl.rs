//! STL reader (ASCII and binary) and binary writer.
//!
//! Hand-written rather than through `stl_io` 0.11, whose source shows three problems
//! for us: it decides ASCII vs binary by whether the file starts with `"solid "` (many
//! binary exporters put `solid` in the 80-byte header, and an ASCII file whose first
//! line is a bare `solid` is refused); it parses ASCII coordinates to `f32`, losing the
//! precision the file has; and `read_stl` welds the vertices, where we need the raw soup
//! (welding is done later, the same way for every format). STL is simple enough that
//! the reader below is shorter than the guards around `stl_io` would be.
//!
//! The reader returns the soup: `3 × #triangles` positions, triangle `i` being
//! `[3i, 3i+1, 3i+2]`. Stored normals are ignored (they are often wrong or NaN).

use std::io::Write;

use super::text::{non_finite, parse_f64, show};
use crate::error::FormatError;
use crate::mesh::TriMesh;

/// Size of the binary header: 80 bytes of anything, then the `u32` triangle count.
const HEADER: usize = 84;
/// Size of one binary triangle record: normal, three vertices (12 × f32), attribute u16.
const RECORD: usize = 50;

/// Parses a whole STL file, ASCII or binary.
///
/// The encoding is decided by structure and size, not by the first word: a file of
/// exactly `84 + 50·n` bytes, where `n` is the count at byte 80, is binary even if it
/// starts with `solid` (common: many exporters write `solid` into the binary header).
/// An ASCII file cannot pass this test by accident unless it is gigabytes long: its
/// bytes 80..84 are text, so the count they spell is at least `0x20202020`.
pub fn read(bytes: &[u8]) -> Result<TriMesh, FormatError> {
    let claimed = claimed_triangles(bytes);
    if let Some(n) = claimed {
        if HEADER as u128 + RECORD as u128 * n as u128 == bytes.len() as u128 {
            return read_binary(bytes, n as usize);
        }
    }
    if starts_with_solid(bytes) {
        return read_ascii(bytes).map_err(|e| match claimed {
            // Say what we tried, in case it is a damaged binary file with "solid" in
            // its header.
            Some(n) if bytes.contains(&0) => {
                let msg = format!(
                    "{} (read as ASCII STL because it starts with 'solid'; as binary STL its \
                     header claims {n} triangles ({} bytes) but the file has {} bytes)",
                    e.message,
                    HEADER as u128 + RECORD as u128 * n as u128,
                    bytes.len()
                );
                FormatError { message: msg, kind: crate::error::ErrorKind::Parse, ..e }
            }
            _ => e,
        });
    }
    match claimed {
        Some(n) => Err(FormatError::parse(format!(
            "binary STL claims {n} triangles ({} bytes) but the file has {} bytes",
            HEADER as u128 + RECORD as u128 * n as u128,
            bytes.len()
        ))
        .at_offset(80)),
        None => Err(FormatError::parse(format!(
            "not an STL file: it does not start with 'solid' (ASCII STL) and at {} bytes it \
             is shorter than the 84-byte binary STL header",
            bytes.len()
        ))),
    }
}

/// The triangle count at byte 80, if the file is long enough to have one.
fn claimed_triangles(bytes: &[u8]) -> Option<u32> {
    let count: [u8; 4] = bytes.get(80..HEADER)?.try_into().ok()?;
    Some(u32::from_le_bytes(count))
}

/// Whether the first word (after leading whitespace) is `solid`, in any case.
fn starts_with_solid(bytes: &[u8]) -> bool {
    let start =
        bytes.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(bytes.len());
    let word = &bytes[start..];
    word.len() >= 5
        && word[..5].eq_ignore_ascii_case(b"solid")
        && word.get(5).is_none_or(|b| b.is_ascii_whitespace())
}

/// Reads `n` binary records; the caller checked that the file is exactly that long.
fn read_binary(bytes: &[u8], n: usize) -> Result<TriMesh, FormatError> {
    if n == 0 {
        return Err(FormatError::invalid("the binary STL has no triangles").at_offset(80));
    }
    if 3 * n as u64 > u32::MAX as u64 + 1 {
        return Err(FormatError::invalid(format!(
            "too many triangles ({n}) for 32-bit vertex indices"
        )));
    }
    let mut positions = Vec::with_capacity(3 * n);
    for (t, rec) in bytes[HEADER..].chunks_exact(RECORD).enumerate() {
        for k in 0..3 {
            let base = 12 + 12 * k;
            let mut p = [0.0; 3];
            for (c, out) in p.iter_mut().enumerate() {
                let o = base + 4 * c;
                let b = [rec[o], rec[o + 1], rec[o + 2], rec[o + 3]];
                *out = f32::from_le_bytes(b) as f64;
            }
            if !crate::geometry::is_finite_point(&p) {
                let offset = HEADER + RECORD * t + base;
                return Err(non_finite(3 * t + k, p).at_offset(offset as u64));
            }
            positions.push(p);
        }
    }
    let faces = (0..n as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    Ok(TriMesh { positions, faces })
}

/// A whitespace-separated token with its 1-based line.
struct Tokens<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: u64,
}

impl<'a> Tokens<'a> {
    fn next(&mut self) -> Option<(u64, &'a [u8])> {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self.bytes.get(self.pos).is_some_and(|b| !b.is_ascii_whitespace()) {
            self.pos += 1;
        }
        (self.pos > start).then(|| (self.line, &self.bytes[start..self.pos]))
    }

    /// Skips to the start of the next line (the rest of a `solid name…` line).
    fn skip_line(&mut self) {
        match self.bytes[self.pos..].iter().position(|&b| b == b'\n') {
            Some(i) => {
                self.pos += i + 1;
                self.line += 1;
            }
            None => self.pos = self.bytes.len(),
        }
    }

    /// The next token, which must be `word` (any case).
    fn expect(&mut self, word: &str) -> Result<(), FormatError> {
        match self.next() {
            Some((_, t)) if t.eq_ignore_ascii_case(word.as_bytes()) => Ok(()),
            Some((line, t)) => {
                Err(FormatError::parse(format!("expected '{word}', found '{}'", show(t)))
                    .at_line(line))
            }
            None => Err(FormatError::parse(format!(
                "the file ends where '{word}' was expected (truncated?)"
            ))
            .at_line(self.line)),
        }
    }

    /// The next token as a number.
    fn number(&mut self, what: impl Fn() -> String) -> Result<f64, FormatError> {
        match self.next() {
            Some((line, t)) => parse_f64(t, &what).map_err(|e| e.at_line(line)),
            None => Err(FormatError::parse(format!(
                "the file ends inside {} (truncated?)",
                what()
            ))
            .at_line(self.line)),
        }
    }
}

/// Reads ASCII STL: `solid [name]`, then `facet normal nx ny nz outer loop vertex x y z
/// ×3 endloop endfacet` repeated, then `endsolid [name]`. Keywords in any case, any
/// whitespace; several solids in one file are read one after another, and a missing
/// final `endsolid` is tolerated (the facets before it are complete).
fn read_ascii(bytes: &[u8]) -> Result<TriMesh, FormatError> {
    let mut t = Tokens { bytes, pos: 0, line: 1 };
    let mut positions = Vec::new();
    // `solid` and the name are on the first line.
    t.expect("solid")?;
    t.skip_line();
    while let Some((line, word)) = t.next() {
        if word.eq_ignore_ascii_case(b"endsolid") {
            t.skip_line();
            match t.next() {
                None => break,
                Some((_, w)) if w.eq_ignore_ascii_case(b"solid") => {
                    t.skip_line();
                    continue;
                }
                Some((line, w)) => {
                    return Err(FormatError::parse(format!(
                        "expected 'solid' or the end of the file after 'endsolid', found '{}'",
                        show(w)
                    ))
                    .at_line(line));
                }
            }
        }
        if !word.eq_ignore_ascii_case(b"facet") {
            return Err(FormatError::parse(format!(
                "expected 'facet' or 'endsolid', found '{}'",
                show(word)
            ))
            .at_line(line));
        }
        let facet = positions.len() / 3;
        t.expect("normal")?;
        // The stored normal is ignored; some exporters write NaN there.
        for _ in 0..3 {
            if t.next().is_none() {
                return Err(FormatError::parse(format!(
                    "the file ends inside facet {facet} (truncated?)"
                ))
                .at_line(t.line));
            }
        }
        t.expect("outer")?;
        t.expect("loop")?;
        for k in 0..3 {
            t.expect("vertex")?;
            let vline = t.line;
            let what = || format!("vertex {} of facet {facet}", k + 1);
            let p = [t.number(what)?, t.number(what)?, t.number(what)?];
            if !crate::geometry::is_finite_point(&p) {
                return Err(non_finite(positions.len(), p).at_line(vline));
            }
            positions.push(p);
        }
        t.expect("endloop")?;
        t.expect("endfacet")?;
    }
    if positions.is_empty() {
        return Err(FormatError::invalid("the ASCII STL has no facets"));
    }
    let n = positions.len() / 3;
    if n as u64 * 3 > u32::MAX as u64 + 1 {
        return Err(FormatError::invalid(format!("too many triangles ({n})")));
    }
    let faces = (0..n as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    Ok(TriMesh { positions, faces })
}

/// The 80-byte binary header we write. It must not start with `solid`, which would
/// make naive readers take the file for ASCII.
const WRITE_HEADER: &[u8] = b"binary STL written by meshfix";

/// Writes `mesh` as binary STL: f32 coordinates (rounded to nearest, see
/// [`super::as_written`]), normals computed from the f64 positions, attribute 0.
///
/// Fails with `InvalidInput` if the mesh has more than `u32::MAX` faces.
pub fn write<W: Write>(w: &mut W, mesh: &TriMesh) -> std::io::Result<()> {
    let n = u32::try_from(mesh.faces.len()).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "too many faces for binary STL",
        )
    })?;
    let mut header = [0u8; 80];
    header[..WRITE_HEADER.len()].copy_from_slice(WRITE_HEADER);
    w.write_all(&header)?;
    w.write_all(&n.to_le_bytes())?;
    let mut rec = [0u8; RECORD];
    for f in 0..mesh.faces.len() {
        let [a, b, c] = mesh.triangle(f);
        let normal = unit_normal(a, b, c);
        for (i, v) in [normal, a, b, c].iter().flatten().enumerate() {
            rec[4 * i..4 * i + 4].copy_from_slice(&(*v as f32).to_le_bytes());
        }
        w.write_all(&rec)?;
    }
    Ok(())
}

/// The unit normal of triangle `abc` (right-hand rule), or zero for a degenerate one.
fn unit_normal(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n =
        [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len > 0.0 && len.is_finite() {
        n.map(|x| x / len)
    } else {
        [0.0; 3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;
    use crate::io::test_util::{assert_robust, assert_usable};

    const ASCII: &[u8] = b"solid cube part\n  facet normal 0 0 1\n    outer loop\n      \
        vertex 0 0 0\n      vertex 1 0 0\n      vertex 0 1 0.1\n    endloop\n  endfacet\n  \
        facet normal nan nan nan\n    outer loop\n      vertex 0 0 0\n      vertex 0 1 0.1\n      \
        vertex -1 0 0\n    endloop\n  endfacet\nendsolid cube part\n";

    fn binary(header: &[u8], tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
        let mut h = [b' '; 80];
        h[..header.len()].copy_from_slice(header);
        let mut v = h.to_vec();
        v.extend_from_slice(&(tris.len() as u32).to_le_bytes());
        for t in tris {
            v.extend_from_slice(&[0u8; 12]);
            for p in t {
                for c in p {
                    v.extend_from_slice(&c.to_le_bytes());
                }
            }
            v.extend_from_slice(&[0, 0]);
        }
        v
    }

    const TRIS: [[[f32; 3]; 3]; 2] = [
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.1]],
        [[0.0, 0.0, 0.0], [0.0, 1.0, 0.1], [-1.0, 0.0, 0.0]],
    ];

    fn err(bytes: &[u8]) -> FormatError {
        read(bytes).expect_err("must be an error")
    }

    #[test]
    fn reads_ascii_soup_with_full_precision() {
        let m = read(ASCII).expect("valid");
        assert_eq!(m.positions.len(), 6);
        assert_eq!(m.faces, vec![[0, 1, 2], [3, 4, 5]]);
        assert_eq!(m.positions[2], [0.0, 1.0, 0.1]);
        assert_usable(&m);
    }

    #[test]
    fn ascii_tolerates_missing_name_case_whitespace_and_missing_endsolid() {
        let src =
            b"solid\r\nFACET NORMAL 0 0 1 OUTER LOOP\tVERTEX 0 0 0 vertex 1 0 0\r\n\
            vertex 0 1 0 endloop endfacet";
        let m = read(src).expect("valid");
        assert_eq!(m.faces.len(), 1);
        let two = b"solid a\nfacet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 1 0 \
            endloop endfacet\nendsolid a\nsolid b\nfacet normal 0 0 1 outer loop vertex 0 0 0 \
            vertex 1 0 0 vertex 0 1 0 endloop endfacet\nendsolid b\n";
        assert_eq!(read(two).expect("valid").faces.len(), 2);
    }

    #[test]
    fn reads_binary_even_when_header_says_solid() {
        for header in [&b"solid but binary"[..], b"some exporter"] {
            let m = read(&binary(header, &TRIS)).expect("valid");
            assert_eq!(m.positions.len(), 6);
            assert_eq!(m.faces, vec![[0, 1, 2], [3, 4, 5]]);
            assert_eq!(m.positions[2], [0.0, 1.0, 0.1f32 as f64]);
        }
    }

    #[test]
    fn binary_count_mismatch() {
        let mut b = binary(b"x", &TRIS);
        b[80..84].copy_from_slice(&1_000_000u32.to_le_bytes());
        let e = err(&b);
        assert_eq!(
            e.message,
            format!(
                "binary STL claims 1000000 triangles (50000084 bytes) but the file has {} bytes",
                b.len()
            )
        );
        assert_eq!(e.offset, Some(80));
        // Truncated by one byte.
        let b = binary(b"x", &TRIS);
        let e = err(&b[..b.len() - 1]);
        assert!(e.message.contains("claims 2 triangles (184 bytes)"), "{e}");
        // A damaged binary file with "solid" in its header says both.
        let mut b = binary(b"solid x", &TRIS);
        b.push(0);
        let e = err(&b);
        assert!(e.message.contains("as binary STL its header claims 2 triangles"), "{e}");
    }

    #[test]
    fn binary_zero_triangles_and_non_finite() {
        let e = err(&binary(b"x", &[]));
        assert_eq!(e.kind, ErrorKind::InvalidMesh);
        let mut t = TRIS;
        t[1][2][1] = f32::INFINITY;
        let e = err(&binary(b"x", &t));
        assert_eq!(e.kind, ErrorKind::InvalidMesh);
        assert_eq!(e.message, "vertex 5 has a non-finite coordinate (inf)");
        assert_eq!(e.offset, Some(84 + 50 + 36));
    }

    #[test]
    fn ascii_errors() {
        assert_eq!(err(b"").kind, ErrorKind::Parse);
        let e = err(b"hello");
        assert!(e.message.contains("not an STL file"), "{e}");
        let e = err(b"solid x\nendsolid x\n");
        assert_eq!(e.kind, ErrorKind::InvalidMesh);
        let e =
            err(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0\n");
        assert!(e.message.contains("ends"), "{e}");
        let e = err(
            b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 nan 0\n\
            vertex 0 1 0\nendloop\nendfacet\n",
        );
        assert_eq!(e.message, "vertex 1 has a non-finite coordinate (NaN)");
        assert_eq!(e.line, Some(5));
        let e =
            err(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
            vertex 0 1 0\nvertex 1 1 1\nendloop\nendfacet\n");
        assert!(e.message.contains("expected 'endloop', found 'vertex'"), "{e}");
        assert_eq!(e.line, Some(7));
        let e = err(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 zero 0\n");
        assert!(e.message.contains("'zero' is not a number"), "{e}");
        let e = err(b"solid x\ngarbage\n");
        assert!(e.message.contains("expected 'facet' or 'endsolid'"), "{e}");
        assert_eq!(e.line, Some(2));
    }

    #[test]
    fn garbage_never_panics() {
        assert_robust(read, ASCII);
        assert_robust(read, &binary(b"solid", &TRIS));
        assert_robust(read, &binary(b"abc", &TRIS[..1]));
    }

    #[test]
    fn round_trip_after_f32_rounding() {
        let m = TriMesh::new(
            vec![
                [0.1, 0.2, 0.3],
                [1.0, 0.0, 0.0],
                [0.0, 1.0 / 3.0, 1e5],
                [0.0, 0.0, 0.0],
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        );
        let mut buf = Vec::new();
        write(&mut buf, &m).expect("write");
        assert_eq!(buf.len(), 84 + 50 * 2);
        assert!(!buf.starts_with(b"solid"));
        let back = read(&buf).expect("read back");
        let expected = crate::io::as_written(&m, crate::io::Format::Stl);
        assert_eq!(back.faces.len(), 2);
        for (f, face) in m.faces.iter().enumerate() {
            for (k, &v) in face.iter().enumerate() {
                assert_eq!(back.positions[3 * f + k], expected.positions[v as usize]);
            }
        }
        // The stored normal of the first face is its unit normal.
        let n: Vec<f32> = (0..3)
            .map(|i| {
                f32::from_le_bytes(buf[84 + 4 * i..88 + 4 * i].try_into().expect("4"))
            })
            .collect();
        let want = unit_normal(m.positions[0], m.positions[1], m.positions[2]);
        for i in 0..3 {
            assert_eq!(n[i], want[i] as f32);
        }
    }
}
