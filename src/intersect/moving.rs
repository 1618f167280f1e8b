//! The exact test of a mesh of which only some faces move (re-inflation, [`crate::flow::reinflate`]).
//!
//! A pair of faces that both stay where they were when the test was built
//! intersects exactly when it did then, so after a move of the faces `moving` only
//! the pairs with a face in `moving` need testing: against the fixed faces through
//! the tree built once on the fixed positions (their boxes still hold), and among
//! themselves through a tree built on their current positions. Each candidate pair
//! is decided by the exact triangle–triangle test ([`faces_intersect`]), as in
//! [`super::SelfIntersector`]; nothing is rounded.

use rayon::prelude::*;

use super::bvh::Bvh;
use super::tri_tri::faces_intersect;
use crate::deadline::{Deadline, TimedOut};
use crate::geometry::Aabb;
use crate::mesh::TriMesh;

/// The test of a mesh built at its fixed positions (`fixed`).
#[derive(Clone, Debug)]
pub struct MovingTest {
    /// Over every face at the fixed positions.
    fixed: Bvh,
}

impl MovingTest {
    /// Builds the tree over `fixed`'s faces at its positions.
    pub fn new(fixed: &TriMesh) -> MovingTest {
        MovingTest { fixed: Bvh::new(fixed) }
    }

    /// Every intersecting pair `[f, g]` (`f < g`, sorted) with a face in `moving` at
    /// `positions` (`#V×3`; `faces` the mesh's, as given to [`MovingTest::new`]).
    /// Every face not in `moving` (a face list; `is_moving` its mask over the faces)
    /// must be at its fixed positions: then the pairs returned plus the fixed mesh's
    /// pairs between two faces outside `moving` are every intersecting pair.
    pub fn pairs(
        &self,
        positions: &[[f64; 3]],
        faces: &[[u32; 3]],
        moving: &[u32],
        is_moving: &[bool],
        deadline: &Deadline,
    ) -> Result<Vec<[u32; 2]>, TimedOut> {
        if moving.is_empty() {
            return Ok(Vec::new());
        }
        // The moving faces among themselves: their own tree at their current
        // positions (leaf ids index `moving`).
        let sub = TriMesh::new(
            positions.to_vec(),
            moving.iter().map(|&f| faces[f as usize]).collect(),
        );
        let among = Bvh::new(&sub);
        let timed_out = std::sync::atomic::AtomicBool::new(false);
        let mut pairs: Vec<[u32; 2]> = moving
            .par_iter()
            .enumerate()
            .fold(Vec::new, |mut out, (i, &f)| {
                if i % 64 == 0 && deadline.expired() {
                    timed_out.store(true, std::sync::atomic::Ordering::Relaxed);
                }
                if timed_out.load(std::sync::atomic::Ordering::Relaxed) {
                    return out;
                }
                let a = faces[f as usize];
                let tri = a.map(|v| positions[v as usize]);
                let query = Aabb::of_triangle(&tri);
                self.fixed.for_each_overlapping(&query, |g| {
                    if !is_moving[g as usize]
                        && faces_intersect(positions, a, faces[g as usize])
                    {
                        out.push([f.min(g), f.max(g)]);
                    }
                });
                among.for_each_overlapping(&query, |j| {
                    let g = moving[j as usize];
                    if f < g && faces_intersect(positions, a, faces[g as usize]) {
                        out.push([f, g]);
                    }
                });
                out
            })
            .reduce(Vec::new, |mut a, mut b| {
                a.append(&mut b);
                a
            });
        if timed_out.into_inner() {
            return Err(TimedOut);
        }
        pairs.sort_unstable();
        pairs.dedup();
        Ok(pairs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::intersect::SelfIntersector;
    use crate::mesh::families;

    /// Moving a set of faces, the pairs found equal the full test's pairs that have a
    /// face in the set.
    #[test]
    fn the_moving_pairs_are_the_full_tests_pairs_with_a_moving_face() {
        let m = families::icosphere(3);
        let test = MovingTest::new(&m);
        // Push a cap of vertices through the opposite side.
        let mut moved = m.clone();
        let verts: Vec<u32> = (0..moved.positions.len() as u32)
            .filter(|&v| moved.positions[v as usize][2] > 0.6)
            .collect();
        for &v in &verts {
            moved.positions[v as usize][2] -= 1.5;
        }
        let mut is_moving = vec![false; m.faces.len()];
        for (f, t) in m.faces.iter().enumerate() {
            is_moving[f] = t.iter().any(|v| verts.contains(v));
        }
        let moving: Vec<u32> =
            (0..m.faces.len() as u32).filter(|&f| is_moving[f as usize]).collect();
        let got = test
            .pairs(&moved.positions, &m.faces, &moving, &is_moving, &Deadline::none())
            .unwrap();
        let all =
            SelfIntersector::new(&moved).all_pairs(&moved, &Deadline::none()).unwrap();
        assert!(!all.is_empty());
        let expected: Vec<[u32; 2]> = all
            .into_iter()
            .filter(|p| is_moving[p[0] as usize] || is_moving[p[1] as usize])
            .collect();
        assert_eq!(got, expected);
    }
}
