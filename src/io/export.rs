//! Files meshfix writes besides the report: one place for their names and their I/O.
//!
//! Today these are the `--export-intersections` files; the flow's output meshes will
//! be written from here too. Every output goes through [`super::write_atomic`] and is
//! checked by [`super::refuse_input`] first. Outputs carry names the directory walk
//! recognizes ([`is_own_output`]), so that a later run over a folder that contains
//! them does not read them as inputs.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::mesh::TriMesh;

/// Colour of intersecting faces in exports.
const RED: [u8; 3] = [220, 30, 30];
/// Colour of the other faces.
const GREY: [u8; 3] = [180, 180, 180];

/// The most pairs an export lists (16 bytes of JSON and of memory each, at least).
pub const EXPORT_MAX_PAIRS: u64 = 10_000_000;

/// The suffixes of the files meshfix writes, lower case.
const OWN_SUFFIXES: [&str; 3] =
    [".intersections.ply", ".intersections.json", ".solid.ply"];

/// Whether `path`'s file name is one meshfix gives its own outputs
/// (`*.intersections.ply`, `*.intersections.json`, `*.solid.ply`, any case). The directory walk skips
/// such files; a file named explicitly is still read.
pub fn is_own_output(path: &Path) -> bool {
    path.file_name().is_some_and(|name| {
        let name = name.to_string_lossy().to_ascii_lowercase();
        OWN_SUFFIXES.iter().any(|s| name.len() > s.len() && name.ends_with(s))
    })
}

/// `dir/<stem_path><suffix>`, its folder created.
fn output_path(dir: &Path, stem_path: &Path, suffix: &str) -> Result<PathBuf> {
    let base = dir.join(stem_path);
    let stem =
        base.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let folder = base.parent().map_or_else(|| dir.to_path_buf(), Path::to_path_buf);
    std::fs::create_dir_all(&folder).map_err(|e| Error::io(&folder, e))?;
    Ok(folder.join(format!("{stem}{suffix}")))
}

/// The face pairs found by the exact test, for [`write_intersections`].
#[derive(Clone, Copy, Debug)]
pub struct Intersections<'a> {
    /// For every face, whether it is in an intersecting pair.
    pub intersecting: &'a [bool],
    /// How many pairs intersect.
    pub pair_count: u64,
    /// The pairs `[f, g]`, `f < g`, sorted; `None` when there are more than
    /// [`EXPORT_MAX_PAIRS`] to list.
    pub pairs: Option<&'a [[u32; 2]]>,
}

/// Writes, under `dir` at `stem_path` (the input's path relative to its input argument,
/// without extension: `sub/mesh`, or `sub/car.glb.Body` for a scene object),
/// `<stem>.intersections.ply` (the
/// welded `mesh` with intersecting faces red, the rest grey: open it in MeshLab or
/// Blender) and `<stem>.intersections.json` (the face pairs, or only their number when
/// there were too many to list). Returns the paths written. Refuses to write over any
/// of `inputs` ([`super::refuse_input`]).
pub fn write_intersections(
    mesh: &TriMesh,
    found: Intersections<'_>,
    dir: &Path,
    stem_path: &Path,
    inputs: &[PathBuf],
) -> Result<Vec<String>> {
    let ply = output_path(dir, stem_path, ".intersections.ply")?;
    let json = output_path(dir, stem_path, ".intersections.json")?;
    for out in [&ply, &json] {
        super::refuse_input(out, inputs)?;
    }
    let colors: Vec<[u8; 3]> =
        found.intersecting.iter().map(|&x| if x { RED } else { GREY }).collect();
    super::write_atomic(&ply, |mut w| {
        super::ply::write_with_face_colors(&mut w, mesh, &colors)
    })?;
    let mut list = serde_json::json!({
        "faces": mesh.faces.len(),
        "pair_count": found.pair_count,
        "note": "face indices are 0-based, into the welded mesh written beside this file",
    });
    match found.pairs {
        Some(p) => list["pairs"] = serde_json::json!(p),
        None => {
            list["pairs"] = serde_json::Value::Null;
            list["pairs_omitted"] = serde_json::json!(format!(
                "more than {EXPORT_MAX_PAIRS} pairs: only the coloured PLY marks them"
            ));
        }
    }
    super::write_atomic(&json, |w| {
        serde_json::to_writer_pretty(&mut *w, &list)?;
        w.write_all(b"\n")
    })?;
    Ok(vec![super::display_path(&ply), super::display_path(&json)])
}

/// Writes the solid mesh `mesh` of an input (`--export-solid`) as binary PLY (double
/// coordinates: the points as constructed) at `dir/<stem_path>.solid.ply` and returns
/// the path written. Refuses to write over any of `inputs`.
pub fn write_solid(
    mesh: &TriMesh,
    dir: &Path,
    stem_path: &Path,
    inputs: &[PathBuf],
) -> Result<String> {
    let ply = output_path(dir, stem_path, ".solid.ply")?;
    super::refuse_input(&ply, inputs)?;
    super::write_atomic(&ply, |mut w| super::ply::write(&mut w, mesh))?;
    Ok(super::display_path(&ply))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn own_outputs_are_recognized_by_name() {
        for yes in [
            "a.intersections.ply",
            "dir/B.Intersections.PLY",
            "x.intersections.json",
            "c.solid.ply",
        ] {
            assert!(is_own_output(Path::new(yes)), "{yes}");
        }
        for no in
            ["a.ply", "intersections.ply", ".intersections.ply", "a.intersections.obj"]
        {
            assert!(!is_own_output(Path::new(no)), "{no}");
        }
    }
}
