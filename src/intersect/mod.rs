//! Exact self-intersection detection (DESIGN.md "Self-intersection").
//!
//! A broad phase on a BVH of face boxes ([`bvh`]) feeds every overlapping pair of faces
//! to the exact narrow phase [`tri_tri::faces_intersect`], which knows which vertices
//! the two faces share by index and decides only by the signs of exact orientation
//! predicates. Two exact certificates keep most pairs away from it: BVH subtrees proven
//! free of intersecting pairs ([`patch`]) are not traversed at all, and a pair that
//! shares a vertex whose star is proven embedded ([`star`]) is not tested. The topology
//! both certificates need (vertex fans, face adjacency) comes from the mesh's
//! [`Connectivity`], which `check` builds once for the statistics and hands on
//! ([`SelfIntersector::with_connectivity`]). These entry points serve the uses:
//!
//! * [`SelfIntersector::count`]: the number of intersecting pairs, of faces in one and
//!   of pairs between components, without storing the pairs — what the report shows
//!   (`check`, and `flow` for its input and output);
//! * [`SelfIntersector::all_pairs`] (or [`self_intersections`]): every intersecting
//!   pair, sorted — the exports and, later, the solid volume (which splits faces along
//!   each pair's segment);
//! * [`SelfIntersector::any`]: stops at the first intersecting pair — the flow's
//!   "is it embedded yet?" test after every step, on a mesh whose positions change and
//!   whose faces do not, so the tree is built once and [refitted](SelfIntersector::refit);
//! * [`SelfIntersector::count_up_to`] and [`SelfIntersector::any_within`]: the
//!   flow's stall checkpoints, a count that stops at a bound and the first pair
//!   within one component, so that an iterate crushed into a blob (n²/2 pairs) costs
//!   no more than a bounded number of exact tests.

pub mod bvh;
pub mod moving;
pub mod patch;
pub mod star;
pub mod tri_tri;

use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;

use crate::deadline::{Deadline, TimedOut};
use crate::error::Result;
use crate::mesh::{Connectivity, TriMesh};

pub use bvh::{Bvh, NodeFold, PairCount, Skip};
use patch::OrientationMasks;

/// The exact self-intersection test of one mesh's faces, reusable while only the
/// positions change.
#[derive(Clone, Debug)]
pub struct SelfIntersector {
    bvh: Bvh,
    /// Per BVH node, the [`OrientationMasks`] at the positions of the last build or
    /// refit (folded with the boxes).
    masks: Vec<u8>,
    /// The patch certificates at those positions, made by the first query after the
    /// build or refit and kept until the next refit.
    subtrees: OnceLock<Vec<bool>>,
    rings: star::Rings,
    patches: patch::Patches,
    /// `#F`: the connected component of every face (to count pairs between them),
    /// from the connectivity when given, else made on the first count.
    components: OnceLock<Vec<u32>>,
}

impl SelfIntersector {
    /// Builds the broad phase for `mesh` (welded: distinct indices must have distinct
    /// positions for the shared-vertex rules to hold), beside only the topology the
    /// certificates read: the corners at each vertex and the face adjacency
    /// ([`crate::mesh::Connectivity`]'s arrays, without its edge pass). The components
    /// that [`SelfIntersector::count`] needs are made on its first call. Use
    /// [`SelfIntersector::with_connectivity`] when the connectivity exists already.
    pub fn new(mesh: &TriMesh) -> Self {
        let ((bvh, masks), (rings, adjacency)) = rayon::join(
            || Bvh::with_fold(mesh, &OrientationMasks),
            || {
                let (start, corners, ends) = crate::mesh::sort_corners_with_ends(
                    &mesh.faces,
                    mesh.positions.len(),
                );
                rayon::join(
                    || star::Rings::from_corner_ends(mesh, &start, &ends),
                    || {
                        crate::mesh::face_adjacency_from_corners(
                            &mesh.faces,
                            &start,
                            &corners,
                            &ends,
                        )
                    },
                )
            },
        );
        let patches = patch::Patches::from_adjacency(&bvh, &adjacency);
        Self::assemble(mesh, bvh, masks, rings, patches, OnceLock::new())
    }

    /// [`SelfIntersector::new`] with the `connectivity` of `mesh` already built
    /// ([`Connectivity::new`]): `check` builds it once for the statistics and the
    /// intersection test.
    pub fn with_connectivity(mesh: &TriMesh, connectivity: &Connectivity) -> Self {
        let ((bvh, masks), rings) = rayon::join(
            || Bvh::with_fold(mesh, &OrientationMasks),
            || star::Rings::new(mesh, connectivity),
        );
        let patches = patch::Patches::new(&bvh, connectivity);
        let components = OnceLock::from(connectivity.face_components.clone());
        Self::assemble(mesh, bvh, masks, rings, patches, components)
    }

    /// The intersector from its parts; a tree over a mesh with a high-valence vertex
    /// records its subtrees' shared vertices.
    fn assemble(
        mesh: &TriMesh,
        mut bvh: Bvh,
        masks: Vec<u8>,
        rings: star::Rings,
        patches: patch::Patches,
        components: OnceLock<Vec<u32>>,
    ) -> Self {
        crate::predicates::forget_memo();
        if rings.max_valence() > HIGH_VALENCE {
            bvh.record_shared_vertices(mesh);
        }
        SelfIntersector {
            bvh,
            masks,
            subtrees: OnceLock::new(),
            rings,
            patches,
            components,
        }
    }

    /// The broad phase's tree (for point and ray queries on the same mesh).
    pub fn bvh(&self) -> &Bvh {
        &self.bvh
    }

    /// Updates the broad phase to `mesh`'s current positions; `mesh` must have the faces
    /// this was built with. Cheaper than [`SelfIntersector::new`] (no sort). The queries
    /// that follow must be given the mesh at these positions.
    pub fn refit(&mut self, mesh: &TriMesh) {
        self.bvh.refit_with(mesh, &OrientationMasks, &mut self.masks);
        self.subtrees = OnceLock::new();
    }

    /// Runs `query` with the certificates at `mesh`'s positions (those of the last
    /// build or refit): what the traversal may skip (certified BVH subtrees, subtrees
    /// sharing a certified vertex) and the pair test, which skips pairs sharing a
    /// certified vertex. Patch certificates are made once per build or refit; star
    /// certificates are computed as the traversal asks for them.
    fn with_certificates<R>(
        &self,
        mesh: &TriMesh,
        query: impl FnOnce(Skip<'_>, &(dyn Fn(u32, u32) -> bool + Sync)) -> R,
    ) -> R {
        let subtrees = self
            .subtrees
            .get_or_init(|| self.patches.certify(mesh, &self.bvh, &self.masks));
        let stars = self.rings.lazy(&mesh.positions);
        let certified_vertex = |v: u32| stars.get(v);
        let skip = Skip { subtrees, certified_vertex: Some(&certified_vertex) };
        query(skip, &|f, g| narrow(mesh, &stars, f, g))
    }

    /// Every intersecting pair `[f, g]` with `f < g`, sorted.
    pub fn all_pairs(
        &self,
        mesh: &TriMesh,
        deadline: &Deadline,
    ) -> Result<Vec<[u32; 2]>, TimedOut> {
        self.with_certificates(mesh, |skip, test| {
            self.bvh.self_pairs(test, skip, false, deadline)
        })
    }

    /// [`SelfIntersector::all_pairs`], or `None` once more than `cap` pairs intersect
    /// (memory stays O(cap); a mesh of n coincident faces has n²/2 pairs): the pairs
    /// found after the cap are tested but not stored.
    pub fn all_pairs_capped(
        &self,
        mesh: &TriMesh,
        deadline: &Deadline,
        cap: usize,
    ) -> Result<Option<Vec<[u32; 2]>>, TimedOut> {
        let found = std::sync::atomic::AtomicUsize::new(0);
        let pairs = self.with_certificates(mesh, |skip, test| {
            let capped = |f: u32, g: u32| {
                test(f, g)
                    && found.fetch_add(1, std::sync::atomic::Ordering::Relaxed) < cap
            };
            self.bvh.self_pairs(capped, skip, false, deadline)
        })?;
        Ok((found.into_inner() <= cap).then_some(pairs))
    }

    /// How many pairs intersect, how many of them lie in different components, and
    /// which faces are in one, without storing the pairs (memory O(F) even for a mesh
    /// of n coincident faces, which has n²/2 pairs). One traversal.
    pub fn count(
        &self,
        mesh: &TriMesh,
        deadline: &Deadline,
    ) -> Result<SelfIntersectionCounts, TimedOut> {
        let marks: Vec<AtomicBool> =
            (0..mesh.faces.len()).map(|_| AtomicBool::new(false)).collect();
        let components =
            self.components.get_or_init(|| Connectivity::new(mesh).face_components);
        let groups = (components.len() == mesh.faces.len()).then_some(components);
        let counted = self.with_certificates(mesh, |skip, test| {
            self.bvh.count_pairs(test, skip, &marks, groups.map(|g| &g[..]), deadline)
        })?;
        Ok(SelfIntersectionCounts {
            pairs: counted.pairs,
            between_components: counted.across_groups,
            intersecting: marks.into_iter().map(AtomicBool::into_inner).collect(),
        })
    }

    /// How many pairs intersect and how many of them lie between faces of different
    /// `groups` (one label per face), or `None` once more than `bound` pairs
    /// intersect: the traversal stops there. The flow's stall checkpoints only need
    /// to know whether a count fell, and an iterate crushed into a blob has about
    /// n²/2 intersecting pairs (issue 27: 30 M pairs of a 7.7 k-face mesh, 102 s of
    /// exact tests in 88 steps); bounded, a checkpoint costs about `bound` tests.
    /// `groups` of another length than the faces count no pair as between.
    pub fn count_up_to(
        &self,
        mesh: &TriMesh,
        deadline: &Deadline,
        groups: &[u32],
        bound: u64,
    ) -> Result<Option<PairCount>, TimedOut> {
        let groups = (groups.len() == mesh.faces.len()).then_some(groups);
        self.with_certificates(mesh, |skip, test| {
            self.bvh.count_pairs_up_to(test, skip, groups, bound, deadline)
        })
    }

    /// Whether an intersecting pair has both faces in the same `groups` label (one
    /// per face); stops at the first, and tests only such pairs exactly. The flow
    /// asks it to tell an assembly of interpenetrating parts (every pair between
    /// parts) from a part that intersects itself, without listing the pairs.
    /// `groups` of another length than the faces are one label ([`Self::any`]).
    pub fn any_within(
        &self,
        mesh: &TriMesh,
        deadline: &Deadline,
        groups: &[u32],
    ) -> Result<bool, TimedOut> {
        if groups.len() != mesh.faces.len() {
            return self.any(mesh, deadline);
        }
        let pairs = self.with_certificates(mesh, |skip, test| {
            let within =
                |f: u32, g: u32| groups[f as usize] == groups[g as usize] && test(f, g);
            self.bvh.self_pairs(within, skip, true, deadline)
        })?;
        Ok(!pairs.is_empty())
    }

    /// Whether any pair intersects; returns as soon as one is found.
    pub fn any(&self, mesh: &TriMesh, deadline: &Deadline) -> Result<bool, TimedOut> {
        let pairs = self.with_certificates(mesh, |skip, test| {
            self.bvh.self_pairs(test, skip, true, deadline)
        })?;
        Ok(!pairs.is_empty())
    }
}

/// Above this many faces at some vertex, the BVH records its subtrees' shared vertices
/// ([`Bvh::record_shared_vertices`]): below it, a vertex's star has at most
/// `HIGH_VALENCE²/2` pairs, which the pair test's own shared-vertex check skips cheaply.
const HIGH_VALENCE: usize = 32;

/// The exact test of faces `f` and `g`, skipped when they share a vertex whose star is
/// certified free of intersections ([`star`]).
#[inline]
fn narrow(mesh: &TriMesh, stars: &star::LazyCertificates, f: u32, g: u32) -> bool {
    let (a, b) = (mesh.faces[f as usize], mesh.faces[g as usize]);
    for v in a {
        if (v == b[0] || v == b[1] || v == b[2]) && stars.get(v) {
            return false;
        }
    }
    tri_tri::faces_intersect(&mesh.positions, a, b)
}

/// What [`SelfIntersector::count`] found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SelfIntersectionCounts {
    /// Intersecting pairs.
    pub pairs: u64,
    /// Intersecting pairs whose faces lie in different connected components
    /// ([`Connectivity::face_components`]).
    pub between_components: u64,
    /// For every face, whether it is in an intersecting pair.
    pub intersecting: Vec<bool>,
}

impl SelfIntersectionCounts {
    /// The counts of `pairs` (every intersecting pair, as [`SelfIntersector::all_pairs`]
    /// returns them) on a mesh of `faces` faces whose connected components are
    /// `components` (one per face): what [`SelfIntersector::count`] finds, without a
    /// second traversal when the pairs are needed anyway.
    pub fn from_pairs(pairs: &[[u32; 2]], components: &[u32], faces: usize) -> Self {
        let mut intersecting = vec![false; faces];
        let mut between_components = 0u64;
        for &[f, g] in pairs {
            intersecting[f as usize] = true;
            intersecting[g as usize] = true;
            if components.len() == faces
                && components[f as usize] != components[g as usize]
            {
                between_components += 1;
            }
        }
        SelfIntersectionCounts {
            pairs: pairs.len() as u64,
            between_components,
            intersecting,
        }
    }

    /// The number of faces in some intersecting pair.
    pub fn faces(&self) -> usize {
        self.intersecting.iter().filter(|&&x| x).count()
    }
}

/// Every intersecting pair of faces of the welded `mesh`, `[f, g]` with `f < g`, sorted.
pub fn self_intersections(
    mesh: &TriMesh,
    deadline: &Deadline,
) -> Result<Vec<[u32; 2]>, TimedOut> {
    SelfIntersector::new(mesh).all_pairs(mesh, deadline)
}

/// Whether the welded `mesh` has any intersecting pair of faces (early exit).
///
/// Library API: a one-shot test for callers that do not keep a [`SelfIntersector`]
/// (the flow's final check).
pub fn has_self_intersection(
    mesh: &TriMesh,
    deadline: &Deadline,
) -> Result<bool, TimedOut> {
    SelfIntersector::new(mesh).any(mesh, deadline)
}

/// The distinct faces of `pairs`, sorted.
pub fn intersecting_faces(pairs: &[[u32; 2]]) -> Vec<u32> {
    let mut faces: Vec<u32> = pairs.iter().flatten().copied().collect();
    faces.sort_unstable();
    faces.dedup();
    faces
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::families;

    #[test]
    fn capped_pairs_are_all_pairs_or_none() {
        let m = families::interpenetrating_cubes();
        let si = SelfIntersector::new(&m);
        let none = Deadline::none();
        let all = si.all_pairs(&m, &none).unwrap();
        assert!(!all.is_empty());
        assert_eq!(si.all_pairs_capped(&m, &none, all.len()).unwrap(), Some(all.clone()));
        assert_eq!(si.all_pairs_capped(&m, &none, all.len() - 1).unwrap(), None);
        // The standalone build counts between components like the shared one.
        let c = Connectivity::new(&m);
        let shared = SelfIntersector::with_connectivity(&m, &c).count(&m, &none).unwrap();
        assert_eq!(si.count(&m, &none).unwrap(), shared);
        assert_eq!(shared.between_components, all.len() as u64);
    }

    #[test]
    fn bounded_counts_and_pairs_within_groups_agree_with_the_full_list() {
        let none = Deadline::none();
        for (m, assembly) in [
            (families::interpenetrating_cubes(), true),
            (families::folded_fan(), false),
            (families::poked_sphere(), false),
        ] {
            let si = SelfIntersector::new(&m);
            let groups = Connectivity::new(&m).face_components;
            let all = si.all_pairs(&m, &none).unwrap();
            let n = all.len() as u64;
            assert!(n > 0);
            let across = all
                .iter()
                .filter(|[f, g]| groups[*f as usize] != groups[*g as usize])
                .count() as u64;
            let want = PairCount { pairs: n, across_groups: across };
            assert_eq!(si.count_up_to(&m, &none, &groups, n).unwrap(), Some(want));
            assert_eq!(si.count_up_to(&m, &none, &groups, n - 1).unwrap(), None);
            assert_eq!(si.any_within(&m, &none, &groups).unwrap(), !assembly);
            assert_eq!(across == n, assembly);
        }
    }
}
