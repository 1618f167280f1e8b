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

/// The moving faces' boxes over a whole move: every position each vertex takes lies
/// within the box of its two ends (each position a rounded point of the segment
/// between them; the boxes are widened by a few units in the last place for the
/// rounding of that point), so one tree serves every state of the move.
#[derive(Clone, Debug)]
pub struct Swept {
    /// Over the moving faces' boxes (leaf `i`: face `faces[i]`).
    tree: Bvh,
    faces: Vec<u32>,
    /// Per face of the mesh, whether it moves.
    is_moving: Vec<bool>,
}

impl Swept {
    /// The boxes of the faces `moving` (of `faces`; `is_moving` their mask) over
    /// their vertices' moves from `from` to `to` (`#V×3` each).
    pub fn new(
        from: &[[f64; 3]],
        to: &[[f64; 3]],
        faces: &[[u32; 3]],
        moving: &[u32],
        is_moving: &[bool],
    ) -> Swept {
        // Each box as a triangle with two corners at its ends: the tree takes boxes
        // from triangles.
        let widen = |c: f64, dir: f64| {
            c + dir * (c.abs() * f64::EPSILON * 8.0 + f64::MIN_POSITIVE)
        };
        let mut positions = Vec::with_capacity(2 * moving.len());
        for &f in moving {
            let mut b = Aabb::EMPTY;
            for v in faces[f as usize] {
                b.grow(&from[v as usize]);
                b.grow(&to[v as usize]);
            }
            positions.push(b.min.map(|c| widen(c, -1.0)));
            positions.push(b.max.map(|c| widen(c, 1.0)));
        }
        let boxes = (0..moving.len() as u32).map(|i| [2 * i, 2 * i + 1, 2 * i]).collect();
        Swept {
            tree: Bvh::new(&TriMesh::new(positions, boxes)),
            faces: moving.to_vec(),
            is_moving: is_moving.to_vec(),
        }
    }
}

impl MovingTest {
    /// Every intersecting pair `[f, g]` (`f < g`, sorted) with a face in `changed` at
    /// `positions`, where only the faces `changed` differ from a state with no pair
    /// to find: the faces not in `swept` at their fixed positions, those in it within
    /// its boxes, and every face in `changed` in `swept`.
    pub fn changed_pairs(
        &self,
        positions: &[[f64; 3]],
        faces: &[[u32; 3]],
        changed: &[u32],
        is_changed: &[bool],
        swept: &Swept,
        deadline: &Deadline,
    ) -> Result<Vec<[u32; 2]>, TimedOut> {
        let timed_out = std::sync::atomic::AtomicBool::new(false);
        let mut pairs: Vec<[u32; 2]> = changed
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
                    if !swept.is_moving[g as usize]
                        && faces_intersect(positions, a, faces[g as usize])
                    {
                        out.push([f.min(g), f.max(g)]);
                    }
                });
                swept.tree.for_each_overlapping(&query, |j| {
                    let g = swept.faces[j as usize];
                    // A pair of two changed faces once, from its lower face.
                    if g != f
                        && !(is_changed[g as usize] && g < f)
                        && faces_intersect(positions, a, faces[g as usize])
                    {
                        out.push([f.min(g), f.max(g)]);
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

    /// Only some of the moving faces changed since a state without pairs: the pairs
    /// found through the swept boxes equal the full test's pairs with a changed face.
    #[test]
    fn the_changed_pairs_are_the_full_tests_pairs_with_a_changed_face() {
        let m = families::icosphere(3);
        let test = MovingTest::new(&m);
        // The move: every vertex above z = 0.3 may go down by 1.5; those above 0.6 do.
        let mut to = m.positions.clone();
        let mut candidate = m.positions.clone();
        for (v, p) in m.positions.iter().enumerate() {
            if p[2] > 0.3 {
                to[v][2] -= 1.5;
            }
            if p[2] > 0.6 {
                candidate[v][2] -= 1.5;
            }
        }
        let is_moving: Vec<bool> = m
            .faces
            .iter()
            .map(|t| t.iter().any(|&v| m.positions[v as usize][2] > 0.3))
            .collect();
        let is_changed: Vec<bool> = m
            .faces
            .iter()
            .map(|t| t.iter().any(|&v| m.positions[v as usize][2] > 0.6))
            .collect();
        let list = |mask: &[bool]| -> Vec<u32> {
            (0..mask.len() as u32).filter(|&f| mask[f as usize]).collect()
        };
        let swept =
            Swept::new(&m.positions, &to, &m.faces, &list(&is_moving), &is_moving);
        let got = test
            .changed_pairs(
                &candidate,
                &m.faces,
                &list(&is_changed),
                &is_changed,
                &swept,
                &Deadline::none(),
            )
            .unwrap();
        let moved = TriMesh::new(candidate, m.faces.clone());
        let all =
            SelfIntersector::new(&moved).all_pairs(&moved, &Deadline::none()).unwrap();
        let expected: Vec<[u32; 2]> = all
            .into_iter()
            .filter(|p| is_changed[p[0] as usize] || is_changed[p[1] as usize])
            .collect();
        assert!(!expected.is_empty());
        assert_eq!(got, expected);
    }
}
