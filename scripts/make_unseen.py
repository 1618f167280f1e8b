#!/usr/bin/env python3
"""Builds a test set of meshes meshfix has not been tuned on (issue #28).

    <peers-venv>/bin/python scripts/make_unseen.py [OUT] [--meshes DIR] [--seed S]
                                                    [--max-faces N] [--no-stl] [--no-tangles]

OUT (default target/unseen, relative to the repository) receives:

* every mesh of --meshes (default ../shared/meshes) that self-intersects (libigl's exact
  test, `igl.copyleft.cgal.remesh_self_intersections(..., detect_only=True, first_only=True)`,
  on the exactly welded mesh) turned by a random rotation (uniform on SO(3), seeded per file
  from --seed and the file name) about its bounding-box centre, written as
  `<stem>_rot.obj` with every coordinate at full precision (Python's repr: the shortest
  decimal that reads back to the same float64), and as `<stem>_rot.stl` (binary STL, float32
  coordinates: the same mesh after float32 rounding);
* generated tangles (closed, oriented outward, self-intersecting), as OBJ and STL:
  `gen_torus_pushed` (one side of a torus pushed through the other side),
  `gen_sphere_dent_through` (a sphere whose dent is pushed through the opposite side),
  `gen_figure8_tube` (one closed tube along a figure-eight: two tubes crossing inside one
  closed mesh), `gen_trefoil_fat` (a trefoil-knot tube too thick for its crossings);
* `MANIFEST.json`: seed, per file the source, rotation matrix, faces, and whether the
  written OBJ/STL self-intersect per libigl.

The meshes are written only into OUT (never into the repository's tracked files). Needs numpy,
trimesh (not used for reading: libigl reads), libigl: the peers' virtual environment
(../shared/peers/requirements.txt).
"""
import argparse
import hashlib
import json
import os
import sys

import numpy as np
import igl
import igl.copyleft.cgal as iglc

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXTS = ('.obj', '.off', '.ply', '.stl')


def load_welded(path):
    """float64 V, int64 F; exactly equal positions merged, unreferenced vertices dropped."""
    V, F = igl.read_triangle_mesh(path)
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64).reshape(-1, 3)
    return weld(V, F)


def weld(V, F):
    U, inv = np.unique(V, axis=0, return_inverse=True)
    F = inv.reshape(-1)[F]
    used = np.zeros(len(U), bool)
    used[F.ravel()] = True
    remap = -np.ones(len(U), np.int64)
    remap[used] = np.arange(int(used.sum()))
    return np.ascontiguousarray(U[used]), np.ascontiguousarray(remap[F])


def self_intersects(V, F):
    out = iglc.remesh_self_intersections(V, F, detect_only=True, first_only=True)
    return len(np.asarray(out[2]).reshape(-1, 2)) > 0


def random_rotation(rng):
    """Uniform on SO(3): QR of a Gaussian matrix with the sign fix, det +1."""
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def write_obj(path, V, F):
    with open(path, 'w') as f:
        f.write('# meshfix unseen test set (scripts/make_unseen.py)\n')
        f.write(''.join('v %r %r %r\n' % (float(x), float(y), float(z)) for x, y, z in V.tolist()))
        f.write(''.join('f %d %d %d\n' % (a + 1, b + 1, c + 1) for a, b, c in F.tolist()))


def write_stl(path, V, F):
    rec = np.zeros(len(F), dtype=[('n', '<f4', 3), ('v', '<f4', (3, 3)), ('attr', '<u2')])
    T = V[F]
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    rec['n'] = np.where(ln > 0, n / np.where(ln > 0, ln, 1), 0)
    rec['v'] = T.astype('<f4')
    with open(path, 'wb') as f:
        head = b'meshfix unseen test set (scripts/make_unseen.py)'
        f.write(head.ljust(80, b' '))
        f.write(np.uint32(len(F)).tobytes())
        f.write(rec.tobytes())


# ---------------------------------------------------------------- generated tangles

def grid_surface(P, nu, nv):
    """Faces of a (nu x nv) grid periodic in both directions (a torus topology)."""
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing='ij')
    a = i * nv + j
    b = ((i + 1) % nu) * nv + j
    c = ((i + 1) % nu) * nv + (j + 1) % nv
    d = i * nv + (j + 1) % nv
    F = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return P.reshape(-1, 3), F


def orient_outward(V, F):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    vol = np.einsum('ij,ij->i', a, np.cross(b, c)).sum() / 6.0
    return F if vol > 0 else F[:, ::-1].copy()


def torus_pushed(nu=160, nv=40, R=1.0, r=0.3):
    """A torus in the xy plane whose side at +x is pushed in -x through the side at -x
    (and lifted a little in z so that no face is coplanar with another)."""
    u = np.linspace(0, 2 * np.pi, nu, endpoint=False)[:, None]
    v = np.linspace(0, 2 * np.pi, nv, endpoint=False)[None, :]
    x = (R + r * np.cos(v)) * np.cos(u)
    y = (R + r * np.cos(v)) * np.sin(u)
    z = r * np.sin(v) + 0 * u
    bump = np.exp(-(np.angle(np.exp(1j * u)) / 0.6) ** 2) + 0 * v  # about u = 0
    x = x - 1.8 * bump
    z = z + 0.13 * bump
    V, F = grid_surface(np.stack([x, y, z], -1), nu, nv)
    return V, orient_outward(V, F)


def sphere_dent_through(subdiv=5):
    """An icosphere whose north cap is pushed down through the south side."""
    m = __import__('trimesh').creation.icosphere(subdivisions=subdiv, radius=1.0)
    V, F = np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)
    phi = np.arccos(np.clip(V[:, 2], -1, 1))          # angle from the north pole
    V = V.copy()
    V[:, 2] -= 2.4 * np.exp(-(phi / 0.45) ** 2)
    V[:, 0] += 0.05 * np.exp(-(phi / 0.45) ** 2)       # off-axis: nothing symmetric
    return V, orient_outward(V, F)


def tube(curve, dcurve, nu, nv, radius):
    """A closed tube of `radius` along a closed curve t in [0, 2pi) (frame: tangent x ez)."""
    t = np.linspace(0, 2 * np.pi, nu, endpoint=False)
    C, T = curve(t), dcurve(t)
    T = T / np.linalg.norm(T, axis=1, keepdims=True)
    ref = np.array([0.0, 0.0, 1.0])
    N = np.cross(T, ref)
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    B = np.cross(T, N)
    v = np.linspace(0, 2 * np.pi, nv, endpoint=False)
    P = C[:, None, :] + radius * (np.cos(v)[None, :, None] * N[:, None, :] + np.sin(v)[None, :, None] * B[:, None, :])
    V, F = grid_surface(P, nu, nv)
    return V, orient_outward(V, F)


def figure8_tube():
    """One tube along a figure-eight whose crossing is 0.2 apart in z, radius 0.16: the two
    strands cross inside each other."""
    cur = lambda t: np.stack([1.5 * np.sin(t), 0.8 * np.sin(t) * np.cos(t), 0.1 * np.cos(t)], -1)
    dcur = lambda t: np.stack([1.5 * np.cos(t), 0.8 * np.cos(2 * t), -0.1 * np.sin(t)], -1)
    return tube(cur, dcur, 240, 24, 0.16)


def trefoil_fat():
    """A trefoil-knot tube of radius 0.75 (its strands pass about 1 apart at the crossings)."""
    cur = lambda t: np.stack([np.sin(t) + 2 * np.sin(2 * t), np.cos(t) - 2 * np.cos(2 * t), -np.sin(3 * t)], -1)
    dcur = lambda t: np.stack([np.cos(t) + 4 * np.cos(2 * t), -np.sin(t) + 4 * np.sin(2 * t), -3 * np.cos(3 * t)], -1)
    return tube(cur, dcur, 300, 24, 0.75)


TANGLES = dict(gen_torus_pushed=torus_pushed, gen_sphere_dent_through=sphere_dent_through,
               gen_figure8_tube=figure8_tube, gen_trefoil_fat=trefoil_fat)


def file_seed(seed, name):
    return int.from_bytes(hashlib.sha256(('%d:%s' % (seed, name)).encode()).digest()[:8], 'little')


def check_written(path):
    V, F = load_welded(path)
    return dict(faces=int(len(F)), vertices=int(len(V)), self_intersects_libigl=bool(self_intersects(V, F)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument('out', nargs='?', default=os.path.join(ROOT, 'target', 'unseen'))
    ap.add_argument('--meshes', default=os.path.join(ROOT, '..', 'shared', 'meshes'))
    ap.add_argument('--seed', type=int, default=28)
    ap.add_argument('--max-faces', type=int, default=400000,
                    help='skip shared meshes with more faces (default 400000: the 1 M-face derived mesh is clean)')
    ap.add_argument('--no-stl', action='store_true')
    ap.add_argument('--no-tangles', action='store_true')
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    manifest = dict(seed=a.seed, source=os.path.abspath(a.meshes), files=[])
    names = sorted(n for n in os.listdir(a.meshes) if n.lower().endswith(EXTS))
    for n in names:
        try:
            V, F = load_welded(os.path.join(a.meshes, n))
            if len(F) > a.max_faces:
                print('skip %s: %d faces > --max-faces' % (n, len(F)), file=sys.stderr)
                continue
            if not self_intersects(V, F):
                continue
            rng = np.random.default_rng(file_seed(a.seed, n))
            Q = random_rotation(rng)
            c = (V.min(0) + V.max(0)) / 2
            W = (V - c) @ Q.T + c
            stem = os.path.splitext(n)[0] + '_rot'
            entry = dict(name=stem, source=n, rotation=Q.tolist(), centre=c.tolist())
            obj = os.path.join(a.out, stem + '.obj')
            write_obj(obj, W, F)
            entry['obj'] = check_written(obj)
            if not a.no_stl:
                stl = os.path.join(a.out, stem + '.stl')
                write_stl(stl, W, F)
                entry['stl'] = check_written(stl)
            manifest['files'].append(entry)
            print('%-34s faces %7d  obj si=%s  stl si=%s' % (stem, len(F), entry['obj']['self_intersects_libigl'],
                                                            entry.get('stl', {}).get('self_intersects_libigl')))
        except Exception as e:  # one bad mesh does not stop the set
            print('FAILED %s: %s: %s' % (n, type(e).__name__, e), file=sys.stderr)
    if not a.no_tangles:
        for stem, make in TANGLES.items():
            try:
                V, F = make()
                V, F = weld(V, F)
                entry = dict(name=stem, source='generated (%s)' % make.__name__)
                obj = os.path.join(a.out, stem + '.obj')
                write_obj(obj, V, F)
                entry['obj'] = check_written(obj)
                if not a.no_stl:
                    stl = os.path.join(a.out, stem + '.stl')
                    write_stl(stl, V, F)
                    entry['stl'] = check_written(stl)
                manifest['files'].append(entry)
                print('%-34s faces %7d  obj si=%s  stl si=%s' % (stem, len(F), entry['obj']['self_intersects_libigl'],
                                                                entry.get('stl', {}).get('self_intersects_libigl')))
            except Exception as e:
                print('FAILED %s: %s: %s' % (stem, type(e).__name__, e), file=sys.stderr)
    with open(os.path.join(a.out, 'MANIFEST.json'), 'w') as f:
        json.dump(manifest, f, indent=1)
    print('%d files in %s' % (len(os.listdir(a.out)) - 1, a.out))


if __name__ == '__main__':
    main()
