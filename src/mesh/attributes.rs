//! What a mesh file carries beside positions and faces: texture coordinates, normals
//! and colours (issue #27), kept beside the [`TriMesh`](super::TriMesh) rather than in
//! it, so that welding, the intersection test and the flow never copy them.
//!
//! Every attribute is stored per face corner: a table of values and, for each face, the
//! three indices of its corners' values ([`Corners`]). That is OBJ's own model (a `vt`
//! and a `vn` index per corner of `f`), and PLY's per-vertex properties fit it with
//! the table indexed by the file's vertex and each corner's index its vertex's. Two
//! things follow. Welding merges vertices but keeps every face and its corners, so a
//! welded vertex whose file vertices had different values (a UV seam written as two
//! vertices at one position) keeps all of them, one per corner. And cleaning or any
//! other step that keeps a subset of the faces in order takes the attributes along by
//! its face map ([`Attributes::select`]); a writer of a per-vertex format splits a
//! vertex whose corners disagree into one vertex per value at the same position
//! (`io::ply`), which is what the file had.

/// The index of a corner that has no value (an OBJ face written `f 1 2 3` in a file
/// whose other faces have `vt`).
pub const NO_VALUE: u32 = u32::MAX;

/// One attribute per face corner: `values`, and for face `f` the indices into it of
/// its three corners' values (`corners[f][k]`, or [`NO_VALUE`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Corners<const N: usize> {
    /// The values, in the file's order (unreferenced ones kept).
    pub values: Vec<[f64; N]>,
    /// `#F×3`: face `f`'s corner `k` has `values[corners[f][k]]`.
    pub corners: Vec<[u32; 3]>,
}

impl<const N: usize> Corners<N> {
    /// Whether all three corners of face `f` have a value (OBJ writes a face's `vt`
    /// or `vn` indices for all its corners or for none).
    pub fn face_has(&self, f: usize) -> bool {
        self.corners.get(f).is_some_and(|c| c.iter().all(|&i| i != NO_VALUE))
    }

    /// The attribute of the faces `face_map` keeps: face `i` of the result is face
    /// `face_map[i]` of `self`. The table is kept whole (its indices do not change),
    /// moved, not copied.
    pub fn select(self, face_map: &[u32]) -> Self {
        let none = [NO_VALUE; 3];
        Corners {
            values: self.values,
            corners: face_map
                .iter()
                .map(|&f| self.corners.get(f as usize).copied().unwrap_or(none))
                .collect(),
        }
    }

    /// The value of face `f`'s corner `k`, if it has one.
    pub fn get(&self, f: usize, k: usize) -> Option<&[f64; N]> {
        let i = *self.corners.get(f)?.get(k)?;
        self.values.get(i as usize)
    }
}

/// How a PLY file stored its colour channels (written back the same way).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColorType {
    /// `uchar`, 0 to 255.
    #[default]
    UChar,
    /// `float` (or `double`), usually 0 to 1.
    Float,
}

/// Per-corner colours: red, green, blue, alpha, in the file's scale.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Colors {
    /// The values (alpha is 255 or 1 when the file had none).
    pub table: Corners<4>,
    /// How the channels are stored.
    pub kind: ColorType,
    /// Whether the file had an `alpha` channel.
    pub alpha: bool,
}

/// The attributes a reader found (all `None` for STL, OFF and scene objects).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Attributes {
    /// Texture coordinates (OBJ `vt` u v; PLY `u v`, `s t`, `texture_u texture_v` or
    /// `texture_s texture_t`).
    pub uv: Option<Corners<2>>,
    /// Normals (OBJ `vn`; PLY `nx ny nz`).
    pub normals: Option<Corners<3>>,
    /// Colours (PLY `red green blue [alpha]`).
    pub colors: Option<Colors>,
    /// The PLY property names the texture coordinates had (written back so; `u v`
    /// when they came from elsewhere).
    pub uv_names: Option<[&'static str; 2]>,
}

impl Attributes {
    /// Whether there is nothing to keep.
    pub fn is_empty(&self) -> bool {
        self.uv.is_none() && self.normals.is_none() && self.colors.is_none()
    }

    /// The attributes of the faces `face_map` keeps ([`Corners::select`]).
    pub fn select(self, face_map: &[u32]) -> Self {
        Attributes {
            uv: self.uv.map(|c| c.select(face_map)),
            normals: self.normals.map(|c| c.select(face_map)),
            colors: self.colors.map(|c| Colors {
                table: c.table.select(face_map),
                kind: c.kind,
                alpha: c.alpha,
            }),
            uv_names: self.uv_names,
        }
    }

    /// Whether every attribute has one corner triple per face of a mesh of `faces`
    /// faces, each index in its table or [`NO_VALUE`] (what the writers need; readers
    /// guarantee it).
    pub fn fits(&self, faces: usize) -> bool {
        fn ok<const N: usize>(c: &Corners<N>, faces: usize) -> bool {
            let n = c.values.len();
            c.corners.len() == faces
                && c.corners.iter().flatten().all(|&i| i == NO_VALUE || (i as usize) < n)
        }
        self.uv.as_ref().is_none_or(|c| ok(c, faces))
            && self.normals.as_ref().is_none_or(|c| ok(c, faces))
            && self.colors.as_ref().is_none_or(|c| ok(&c.table, faces))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn select_follows_the_face_map() {
        let uv = Corners {
            values: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            corners: vec![[0, 1, 2], [2, 1, NO_VALUE]],
        };
        let a = Attributes { uv: Some(uv), ..Attributes::default() };
        assert!(a.fits(2) && !a.fits(3));
        let s = a.clone().select(&[1]);
        let uv = s.uv.as_ref().unwrap();
        assert_eq!(uv.corners, vec![[2, 1, NO_VALUE]]);
        assert!(!uv.face_has(0));
        assert_eq!(uv.get(0, 0), Some(&[0.0, 1.0]));
        assert_eq!(uv.get(0, 2), None);
        assert!(Attributes::default().is_empty() && !s.is_empty());
    }
}
