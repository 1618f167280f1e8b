//! Scene files (glTF 2.0, 3MF) hold several meshes: each is read as one
//! [`SceneObject`], and the report shows it as its own entry, `scene.glb#Body`.

use crate::mesh::TriMesh;

/// One mesh object of a scene file: an instance of a glTF node that has a mesh (its
/// primitives' triangles together), or a 3MF build item (its object and components).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObject {
    /// Unique within the file and safe in a file name: the node's or object's name
    /// with every character outside `[A-Za-z0-9._-]` replaced by `_`, else a name made
    /// from its index (`node3`, `object12`); a repeated name gets `-2`, `-3`, … in
    /// reading order.
    pub name: String,
    /// The triangles in scene coordinates (every transform applied), as the file has
    /// them: not welded.
    pub mesh: TriMesh,
}

/// The most triangles a scene may expand to (instancing can multiply a small file): a
/// scene above it fails instead of filling the memory.
pub const MAX_SCENE_TRIANGLES: usize = 50_000_000;

/// `name` made safe and unique among `taken` ([`SceneObject::name`]); `fallback` when
/// it is empty.
pub fn unique_name(
    name: Option<&str>,
    fallback: &str,
    taken: &mut std::collections::HashSet<String>,
) -> String {
    let clean: String = name
        .unwrap_or("")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect();
    let base = if clean.is_empty() { fallback.to_string() } else { clean };
    let mut candidate = base.clone();
    let mut k = 2;
    while !taken.insert(candidate.clone()) {
        candidate = format!("{base}-{k}");
        k += 1;
    }
    candidate
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_safe_and_unique() {
        let mut taken = Default::default();
        assert_eq!(unique_name(Some("Body"), "node0", &mut taken), "Body");
        assert_eq!(unique_name(Some("Body"), "node1", &mut taken), "Body-2");
        assert_eq!(unique_name(Some("a/b c"), "node2", &mut taken), "a_b_c");
        assert_eq!(unique_name(None, "node3", &mut taken), "node3");
        assert_eq!(unique_name(Some(""), "node4", &mut taken), "node4");
    }
}
