//! Pictures for the HTML report (`--html`): mesh thumbnails rendered on the CPU
//! ([`thumbnail()`]), encoded as PNG, and the flow's plots as inline SVG ([`plot`]).

pub mod plot;
pub mod thumbnail;

pub use thumbnail::{thumbnail, Image};

/// The side of a thumbnail in pixels: small enough that a page of thousands of files
/// stays a few megabytes, large enough to see where a mesh is red.
pub const THUMBNAIL_SIZE: u32 = 160;

/// Thumbnails are rendered for the first this many files of a batch (in the sorted
/// order of the report; a scene's objects count as its file): rendering and encoding
/// costs ≈0.25 ms for the smallest mesh, which on 20 000 tiny files would be ten times
/// the check itself, and the page embeds at most
/// [`crate::report::export::html::MAX_PICTURES`] pictures anyway.
pub const MAX_THUMBNAIL_FILES: usize = 2000;

/// A rendered picture of one mesh of a file, for the HTML report.
#[derive(Clone, Debug, PartialEq)]
pub struct Thumbnail {
    /// Which mesh: `input` or `output`.
    pub label: &'static str,
    /// The PNG file's bytes.
    pub png: Vec<u8>,
}

/// `image` as a PNG file (8-bit RGB, deterministic bytes).
pub fn encode_png(image: &Image) -> Vec<u8> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, image.size, image.size);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    // Balanced, not Fast: Fast made a page of 4000 pictures 47 % larger (19.6 against
    // 13.3 MB) for 1.2 s less over 20 000 files.
    encoder.set_compression(png::Compression::Balanced);
    // Writing into a Vec cannot fail, and the size matches the data by construction.
    let written = encoder
        .write_header()
        .and_then(|mut w| w.write_image_data(&image.rgb).and_then(|_| w.finish()));
    debug_assert!(written.is_ok());
    out
}

/// `bytes` in base64 (RFC 4648, with padding), for `data:` URIs.
pub fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] =
        b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                s.push(ABC[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648() {
        let cases = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foobar", "Zm9vYmFy"),
        ];
        for (plain, coded) in cases {
            assert_eq!(base64(plain.as_bytes()), coded, "{plain}");
        }
    }

    #[test]
    fn png_has_the_signature_and_the_size() {
        let img = Image { size: 3, rgb: vec![7; 27] };
        let png = encode_png(&img);
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        // IHDR width and height, big-endian, after the 8-byte signature and 8 bytes
        // of chunk length and type.
        assert_eq!(&png[16..24], &[0, 0, 0, 3, 0, 0, 0, 3]);
    }
}
