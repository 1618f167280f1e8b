//! A mesh's thumbnail: a flat-shaded orthographic picture from one fixed view, with
//! the faces of intersecting pairs in red and the boundary edges drawn, rasterized on
//! the CPU with a depth buffer.
//!
//! **The view.** Orthographic, looking at the centre of the bounding box from the
//! direction `(1, −2, 1.5)` (from the front right and above, `+z` up, `+y` away from
//! the viewer: an engineer's three-quarter view), scaled so that the projections of
//! the box's eight corners fill [`FILL`] of the picture, centred. The same view for the
//! input and the output of `flow`, each framed on its own box.
//!
//! **Shading.** Flat, two-sided (`|n · d|` for the unit normal `n` and view direction
//! `d`, so an inverted or open mesh still shows its shape), grey-blue for front faces
//! and a warmer grey for back faces (an inside seen through a hole). Faces in an
//! intersecting pair are red; where such a face lies behind the visible surface, its
//! pixels are tinted red anyway (an x-ray overlay at [`XRAY`] opacity), so that
//! intersections inside the mesh show at a glance; one smaller on screen than a red
//! dot of [`MARK`] pixels' radius also gets that dot at its centroid, on top, so
//! that an intersection smaller than a pixel shows too. Boundary edges are drawn on top in orange. Zero-area faces
//! have no normal and are left out.
//!
//! Deterministic: the faces are drawn in order, a pixel keeps the first face at the
//! nearest depth (strict test), and nothing depends on threads.

use crate::geometry::{cross, dot, sub};
use crate::mesh::TriMesh;

/// The fraction of the picture's side that the framed bounding box fills.
pub const FILL: f64 = 0.9;
/// Opacity of the red tint over a hidden intersecting face.
pub const XRAY: f32 = 0.45;
/// The direction the camera looks from (towards the box centre it looks along the
/// opposite), before normalization.
pub const VIEW_FROM: [f64; 3] = [1.0, -2.0, 1.5];

const BACKGROUND: [u8; 3] = [255, 255, 255];
const FRONT: [f32; 3] = [150.0, 170.0, 200.0];
const BACK: [f32; 3] = [200.0, 180.0, 150.0];
const RED: [f32; 3] = [230.0, 30.0, 30.0];
const ORANGE: [u8; 3] = [255, 140, 0];

/// An RGB picture, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width and height in pixels.
    pub size: u32,
    /// `3 · size²` bytes, RGB.
    pub rgb: Vec<u8>,
}

/// The camera of [`VIEW_FROM`] framed on `mesh`'s bounding box: screen `x` right,
/// `y` down, depth along the view (smaller is nearer).
struct Camera {
    right: [f64; 3],
    up: [f64; 3],
    towards: [f64; 3],
    centre: [f64; 3],
    scale: f64,
    half: f64,
}

fn normalize(v: [f64; 3]) -> [f64; 3] {
    let l = dot(&v, &v).sqrt();
    [v[0] / l, v[1] / l, v[2] / l]
}

impl Camera {
    fn framing(mesh: &TriMesh, size: u32) -> Option<Camera> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for f in &mesh.faces {
            for &v in f {
                let p = mesh.positions[v as usize];
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        if lo[0] > hi[0] || lo.iter().chain(&hi).any(|c| !c.is_finite()) {
            return None;
        }
        let from = normalize(VIEW_FROM);
        let towards = [-from[0], -from[1], -from[2]];
        let right = normalize(cross(&towards, &[0.0, 0.0, 1.0]));
        let up = cross(&right, &towards);
        let centre: [f64; 3] = std::array::from_fn(|k| 0.5 * lo[k] + 0.5 * hi[k]);
        let mut extent: f64 = 0.0;
        for corner in 0..8 {
            let c: [f64; 3] =
                std::array::from_fn(|k| if corner >> k & 1 == 1 { hi[k] } else { lo[k] });
            let d = sub(&c, &centre);
            extent = extent.max(dot(&d, &right).abs()).max(dot(&d, &up).abs());
        }
        let half = f64::from(size) / 2.0;
        let scale =
            if extent > 0.0 && extent.is_finite() { FILL * half / extent } else { 1.0 };
        Some(Camera { right, up, towards, centre, scale, half })
    }

    /// Screen position (pixels) and depth of `p`.
    fn project(&self, p: &[f64; 3]) -> [f64; 3] {
        let d = sub(p, &self.centre);
        [
            self.half + self.scale * dot(&d, &self.right),
            self.half - self.scale * dot(&d, &self.up),
            dot(&d, &self.towards),
        ]
    }
}

/// The thumbnail of `mesh`, `size × size` pixels. `intersecting[f]` marks the faces in
/// an intersecting pair (empty: none known); `boundary` lists the boundary edges.
pub fn thumbnail(
    mesh: &TriMesh,
    intersecting: &[bool],
    boundary: &[[u32; 2]],
    size: u32,
) -> Image {
    let n = size as usize;
    let mut rgb = BACKGROUND.repeat(n * n);
    let Some(cam) = Camera::framing(mesh, size) else {
        return Image { size, rgb };
    };
    let screen: Vec<[f64; 3]> = mesh.positions.iter().map(|p| cam.project(p)).collect();
    let mut depth = vec![f64::INFINITY; n * n];
    let mut owner = vec![u32::MAX; n * n];
    let red = |f: usize| intersecting.get(f).copied().unwrap_or(false);
    for (f, face) in mesh.faces.iter().enumerate() {
        raster(&screen, face, n, |i, z| {
            if z < depth[i] {
                depth[i] = z;
                owner[i] = f as u32;
            }
        });
    }
    // Shade per face, once per run of pixels with the same face (runs are long: a
    // face covers neighbouring pixels).
    let shade = |f: usize| -> Option<[u8; 3]> {
        let t = mesh.triangle(f);
        let normal = cross(&sub(&t[1], &t[0]), &sub(&t[2], &t[0]));
        let len = dot(&normal, &normal).sqrt();
        if len.is_nan() || len <= 0.0 || !len.is_finite() {
            return None;
        }
        let facing = -dot(&normal, &cam.towards) / len;
        let base = if red(f) {
            RED
        } else if facing >= 0.0 {
            FRONT
        } else {
            BACK
        };
        // Ambient 0.35, diffuse 0.65 under a headlight.
        let light = 0.35 + 0.65 * facing.abs() as f32;
        Some(base.map(|c| (c * light + 0.5).clamp(0.0, 255.0) as u8))
    };
    let mut last = (u32::MAX, None);
    for i in 0..n * n {
        let f = owner[i];
        if f == u32::MAX {
            continue;
        }
        if last.0 != f {
            last = (f, shade(f as usize));
        }
        if let Some(c) = last.1 {
            rgb[3 * i..3 * i + 3].copy_from_slice(&c);
        }
    }
    // The x-ray overlay: hidden parts of intersecting faces, tinted once per pixel.
    if intersecting.iter().any(|&b| b) {
        let mut tinted = vec![false; n * n];
        for (f, face) in mesh.faces.iter().enumerate() {
            if !red(f) {
                continue;
            }
            raster(&screen, face, n, |i, _| {
                if owner[i] != f as u32 && !tinted[i] && !red(owner[i] as usize) {
                    tinted[i] = true;
                    for k in 0..3 {
                        let c = f32::from(rgb[3 * i + k]);
                        rgb[3 * i + k] = (c + XRAY * (RED[k] - c) + 0.5) as u8;
                    }
                }
            });
        }
    }
    // A small intersection covers a pixel or none: an intersecting face smaller on
    // screen than the dot also gets a red dot of MARK pixels' radius at its centroid,
    // on top, so that no intersection is too small to see.
    for (f, face) in mesh.faces.iter().enumerate() {
        if !red(f) {
            continue;
        }
        let [a, b, c] = face.map(|v| screen[v as usize]);
        let area =
            0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs();
        let side = (2 * MARK + 1) as f64;
        if area < side * side {
            // Only where the face itself is smaller than the dot: larger ones show.
            let centre = [(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0];
            dot_at(&mut rgb, n, centre);
        }
    }
    for e in boundary {
        let (a, b) = (screen[e[0] as usize], screen[e[1] as usize]);
        line(&mut rgb, n, [a[0], a[1]], [b[0], b[1]]);
    }
    Image { size, rgb }
}

/// Calls `pixel(index, depth)` for every pixel centre inside the projected triangle
/// (edges included on the top-left rule's side only, so shared edges are drawn once).
fn raster(
    screen: &[[f64; 3]],
    face: &[u32; 3],
    n: usize,
    mut pixel: impl FnMut(usize, f64),
) {
    let [a, b, c] = face.map(|v| screen[v as usize]);
    let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    if area == 0.0 || !area.is_finite() {
        return;
    }
    let lo_x = a[0].min(b[0]).min(c[0]).floor().max(0.0);
    let hi_x = a[0].max(b[0]).max(c[0]).ceil().min(n as f64 - 1.0);
    let lo_y = a[1].min(b[1]).min(c[1]).floor().max(0.0);
    let hi_y = a[1].max(b[1]).max(c[1]).ceil().min(n as f64 - 1.0);
    if lo_x > hi_x || lo_y > hi_y {
        return;
    }
    let inv = 1.0 / area;
    let edge = |p: [f64; 3], q: [f64; 3], x: f64, y: f64| {
        (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0])
    };
    for y in lo_y as usize..=hi_y as usize {
        let py = y as f64 + 0.5;
        for x in lo_x as usize..=hi_x as usize {
            let px = x as f64 + 0.5;
            // Barycentric weights, positive inside for either winding.
            let wa = edge(b, c, px, py) * inv;
            let wb = edge(c, a, px, py) * inv;
            let wc = edge(a, b, px, py) * inv;
            if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                continue;
            }
            pixel(y * n + x, wa * a[2] + wb * b[2] + wc * c[2]);
        }
    }
}

/// The radius in pixels of the red dot on each intersecting face.
pub const MARK: i64 = 2;

/// A red square of side `2·MARK + 1` centred on `c` (screen coordinates), clipped.
fn dot_at(rgb: &mut [u8], n: usize, c: [f64; 2]) {
    if !(c[0].is_finite() && c[1].is_finite()) {
        return;
    }
    let (x0, y0) = (c[0].floor() as i64, c[1].floor() as i64);
    let red = RED.map(|v| v as u8);
    for y in y0 - MARK..=y0 + MARK {
        for x in x0 - MARK..=x0 + MARK {
            if x >= 0 && y >= 0 && (x as usize) < n && (y as usize) < n {
                let i = y as usize * n + x as usize;
                rgb[3 * i..3 * i + 3].copy_from_slice(&red);
            }
        }
    }
}

/// A one-pixel line from `a` to `b` (screen coordinates), clipped to the picture.
fn line(rgb: &mut [u8], n: usize, a: [f64; 2], b: [f64; 2]) {
    let steps = (b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil();
    if !steps.is_finite() {
        return;
    }
    let steps = steps.clamp(1.0, 4.0 * n as f64) as usize;
    for s in 0..=steps {
        let t = s as f64 / steps as f64;
        let x = (a[0] + t * (b[0] - a[0])).floor();
        let y = (a[1] + t * (b[1] - a[1])).floor();
        if x >= 0.0 && y >= 0.0 && (x as usize) < n && (y as usize) < n {
            let i = y as usize * n + x as usize;
            rgb[3 * i..3 * i + 3].copy_from_slice(&ORANGE);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::families;

    fn pixel(img: &Image, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * img.size as usize + x);
        [img.rgb[i], img.rgb[i + 1], img.rgb[i + 2]]
    }

    #[test]
    fn a_sphere_fills_the_middle_and_leaves_the_corners_white() {
        let m = families::icosphere(3);
        let img = thumbnail(&m, &[], &[], 64);
        assert_eq!(img.rgb.len(), 3 * 64 * 64);
        assert_eq!(pixel(&img, 0, 0), BACKGROUND);
        let mid = pixel(&img, 32, 32);
        assert_ne!(mid, BACKGROUND);
        // Front faces, lit head-on: blue is the largest channel.
        assert!(mid[2] > mid[0], "{mid:?}");
    }

    #[test]
    fn intersecting_faces_are_red_even_when_hidden() {
        let m = families::icosphere(2);
        let all = vec![true; m.faces.len()];
        let img = thumbnail(&m, &all, &[], 32);
        let mid = pixel(&img, 16, 16);
        assert!(mid[0] > 150 && mid[1] < 60, "{mid:?}");
        // Only the faces behind the visible ones are marked: the front stays blue, the
        // hidden back tints it.
        let mut back = vec![false; m.faces.len()];
        let cam = Camera::framing(&m, 32).unwrap();
        for (f, flag) in back.iter_mut().enumerate() {
            let t = m.triangle(f);
            let n = cross(&sub(&t[1], &t[0]), &sub(&t[2], &t[0]));
            *flag = dot(&n, &cam.towards) > 0.0;
        }
        let img = thumbnail(&m, &back, &[], 32);
        let plain = thumbnail(&m, &[], &[], 32);
        let (tinted, before) = (pixel(&img, 16, 16), pixel(&plain, 16, 16));
        assert!(tinted[0] > before[0] && tinted[2] < before[2], "{tinted:?} {before:?}");
    }

    #[test]
    fn boundary_edges_are_drawn_and_empty_meshes_are_blank() {
        let m = families::icosphere(1);
        let e = [m.faces[0][0], m.faces[0][1]];
        let img = thumbnail(&m, &[], &[e], 48);
        assert!(img.rgb.chunks(3).any(|p| p == ORANGE));
        let empty = TriMesh { positions: vec![], faces: vec![] };
        let blank = thumbnail(&empty, &[], &[], 8);
        assert!(blank.rgb.chunks(3).all(|p| p == BACKGROUND));
    }

    #[test]
    fn one_tiny_intersecting_face_still_shows_red() {
        let m = families::icosphere(5);
        let mut one = vec![false; m.faces.len()];
        one[7] = true;
        let red = RED.map(|v| v as u8);
        let img = thumbnail(&m, &one, &[], 160);
        let count = img.rgb.chunks(3).filter(|p| *p == red).count();
        assert!(count >= 9, "{count} red pixels");
        let plain = thumbnail(&m, &[], &[], 160);
        assert_eq!(plain.rgb.chunks(3).filter(|p| *p == red).count(), 0);
    }

    #[test]
    fn the_same_picture_every_time() {
        let m = families::torus(40, 20);
        assert_eq!(thumbnail(&m, &[], &[], 40), thumbnail(&m, &[], &[], 40));
    }
}
