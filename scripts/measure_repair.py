#!/usr/bin/env python3
"""Judges a meshfix repair by the files as written, against peers, independently of meshfix (issue #28).

    <peers-venv>/bin/python scripts/measure_repair.py IN OUT [--report R.json] [--json M.json]
        [--samples 200000] [--seed 0] [--jobs 2] [--no-pymeshfix] [--timeout 1800]

IN is the folder (or file) given to `meshfix flow --until-embedded IN --out OUT --report R.json`
(optionally with `--reinflate`), OUT its output folder. With --report the inputs and outputs are
paired by the report's `path` and `output.path`, and meshfix's own findings (`flow.stop_reason`,
`input/output.self_intersections.pairs`, `output.moved`) are shown beside the independent ones;
without it, every mesh under IN is paired with the mesh of the same relative path and stem under OUT.
The peers' virtual environment (../shared/peers/requirements.txt: libigl, pymeshfix, numpy) runs it.

Everything is measured on the meshes as read back from the files, by libigl's reader
(`igl.read_triangle_mesh`), with exactly equal positions merged (as meshfix and the peers' loader
do; an STL is a triangle soup) and unreferenced vertices dropped. Per file:

* dist: the symmetric Hausdorff distance input <-> output over the input's bounding-box diagonal,
  sampled: every vertex of each mesh plus --samples (default 200 000) points per side drawn
  uniformly by area (seeded), each measured to the other mesh's triangles exactly with
  `igl.point_mesh_squared_distance` (an AABB tree). A lower bound of the continuous distance.
  (`igl.hausdorff` measures from the vertices only: `dist_vertices` is that number.)
* output pairs (igl): intersecting face pairs of the written output by libigl's exact test,
  `igl.copyleft.cgal.remesh_self_intersections(V, F, detect_only=True)` (its third result IF, #pairs
  by 2; faces sharing a vertex or edge are not a pair). libigl skips zero-area faces and misses
  coplanar folded neighbours (../shared/meshes/SOURCES.md), so it can only agree with or undercount
  meshfix's exact test; `agree` compares "intersects" (pairs > 0) of the two.
* new zero-area faces: output faces of exactly zero area (the cross product of two edges is zero in
  exact rational arithmetic; float64 only preselects candidates) whose input face of the same index
  had non-zero area; n/a when the face counts differ (faces correspond by index only then).
* returned: the share of the output's vertices whose coordinates equal exactly those of some input
  vertex (the set of input vertex tuples; -0.0 = 0.0).
* depth (closed inputs only: no boundary edge after welding): the "intersection depth", the
  sampled symmetric Hausdorff distance from the input to its self-union over the diagonal; the
  self-union is libigl's exact `igl.copyleft.cgal.mesh_boolean(V, F, [], [], "union")` (the boundary of
  {winding number > 0}). 0 for an input free of intersections (by libigl and by meshfix's report).
* pymeshfix: `pymeshfix.MeshFix(V, F).repair()` on the same (welded) input, its sampled distance to the
  input over the diagonal, its faces over the input's (MeshFix deletes faces around intersections) and
  its output's pairs by libigl. Run in its own process (a crash there loses only these columns).
* verdict: PASS when the output is embedded as written by both meshfix's report (output pairs 0) and
  libigl (pairs 0), and dist <= max(depth, 0.005) for a closed input, dist <= 0.02 for an open one.
  (Without --report only libigl's test counts.)

Prints a Markdown table and a summary (median dist over the self-intersecting inputs, how many are
embedded, how many meet the distance bound, how many pass; the same for pymeshfix) and writes all
numbers as JSON (--json, default OUT/measure.json). A file whose measurement fails is printed with its
error and the rest go on. Each file is measured in its own process, --jobs (default 2) at a time.
"""
import argparse
import concurrent.futures as cf
import json
import os
import statistics
import subprocess
import sys
import time
from fractions import Fraction

import numpy as np

EXTS = ('.obj', '.off', '.ply', '.stl')


# ------------------------------------------------------------------ geometry helpers

def load_welded(path):
    import igl
    V, F = igl.read_triangle_mesh(path)
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64).reshape(-1, 3)
    if len(F) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), np.int64)
    U, inv = np.unique(V + 0.0, axis=0, return_inverse=True)   # + 0.0: -0.0 and 0.0 weld
    F = inv.reshape(-1)[F]
    used = np.zeros(len(U), bool)
    used[F.ravel()] = True
    remap = -np.ones(len(U), np.int64)
    remap[used] = np.arange(int(used.sum()))
    return np.ascontiguousarray(U[used]), np.ascontiguousarray(remap[F])


def diagonal(V):
    return float(np.linalg.norm(V.max(0) - V.min(0))) if len(V) else 0.0


def boundary_edges(F):
    E = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    _, counts = np.unique(E, axis=0, return_counts=True)
    return int((counts == 1).sum())


def igl_pairs(V, F):
    """Intersecting face pairs by libigl's exact (CGAL-predicate) test."""
    import igl.copyleft.cgal as iglc
    if len(F) == 0:
        return 0
    out = iglc.remesh_self_intersections(V, F, detect_only=True)
    return int(len(np.asarray(out[2]).reshape(-1, 2)))


def sample_surface(V, F, n, rng):
    """n points uniform by area on the triangles (barycentric by the square-root trick)."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    tot = area.sum()
    if n <= 0 or not tot > 0:
        return np.zeros((0, 3))
    fi = rng.choice(len(F), size=n, p=area / tot)
    r1, r2 = np.sqrt(rng.random(n))[:, None], rng.random(n)[:, None]
    return (1 - r1) * a[fi] + r1 * (1 - r2) * b[fi] + r1 * r2 * c[fi]


def one_sided(P, V, F, chunk=200000):
    """Largest distance from the points P to the triangles (V, F), exact per point (libigl AABB)."""
    import igl
    if len(P) == 0:
        return 0.0
    best = 0.0
    for s in range(0, len(P), chunk):
        d2, _, _ = igl.point_mesh_squared_distance(np.ascontiguousarray(P[s:s + chunk]), V, F)
        best = max(best, float(np.max(d2)))
    return best ** 0.5


def hausdorff(VA, FA, VB, FB, n, rng):
    """(sampled symmetric Hausdorff, vertex-only symmetric Hausdorff = igl.hausdorff)."""
    va = one_sided(VA, VB, FB)
    vb = one_sided(VB, VA, FA)
    sa = one_sided(sample_surface(VA, FA, n, rng), VB, FB)
    sb = one_sided(sample_surface(VB, FB, n, rng), VA, FA)
    return max(va, vb, sa, sb), max(va, vb)


def _exact_zero(p, q, r):
    p, q, r = [[Fraction(float(x)) for x in t] for t in (p, q, r)]
    u = [q[i] - p[i] for i in range(3)]
    v = [r[i] - p[i] for i in range(3)]
    return (u[1] * v[2] - u[2] * v[1] == 0 and u[2] * v[0] - u[0] * v[2] == 0
            and u[0] * v[1] - u[1] * v[0] == 0)


def zero_area(V, F):
    """Boolean per face: exactly zero area (float64 preselects, rationals decide)."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    u, v = b - a, c - a
    cr = np.linalg.norm(np.cross(u, v), axis=1)
    scale = np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1)
    cand = np.nonzero(cr <= 1e-10 * scale)[0]       # exact zeros have |float cross| ~ 1e-16 scale
    z = np.zeros(len(F), bool)
    for i in cand:
        z[i] = _exact_zero(a[i], b[i], c[i])
    return z


def returned_share(Vin, Vout):
    if len(Vout) == 0:
        return None
    key = lambda X: np.ascontiguousarray(X + 0.0).view(np.dtype((np.void, 24))).ravel()
    return float(np.isin(key(Vout), key(Vin)).mean())


# ------------------------------------------------------------------ workers (own processes)

def work_main(inp, out, samples, seed, report_input_pairs):
    import igl.copyleft.cgal as iglc
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    Vi, Fi = load_welded(inp)
    Vo, Fo = load_welded(out)
    d = diagonal(Vi)
    r = dict(faces_in=int(len(Fi)), faces_out=int(len(Fo)), vertices_in=int(len(Vi)), vertices_out=int(len(Vo)),
             diagonal=d)
    r['closed_in'] = boundary_edges(Fi) == 0
    r['closed_out'] = boundary_edges(Fo) == 0 if len(Fo) else None
    r['pairs_in_igl'] = igl_pairs(Vi, Fi)
    r['pairs_out_igl'] = igl_pairs(Vo, Fo)
    h, hv = hausdorff(Vi, Fi, Vo, Fo, samples, rng)
    r['dist'] = h / d if d > 0 else None
    r['dist_vertices'] = hv / d if d > 0 else None
    zi, zo = zero_area(Vi, Fi), zero_area(Vo, Fo)
    r['zero_area_out'] = int(zo.sum())
    r['zero_area_in'] = int(zi.sum())
    r['new_zero_area'] = int((zo & ~zi).sum()) if len(Fi) == len(Fo) else None
    r['returned'] = returned_share(Vi, Vo)
    r['depth'] = None
    if r['closed_in']:
        if r['pairs_in_igl'] == 0 and not report_input_pairs:
            r['depth'] = 0.0
        else:
            try:
                VU, FU, _ = iglc.mesh_boolean(Vi, Fi, np.zeros((0, 3)), np.zeros((0, 3), np.int64), 'union')
                VU, FU = np.asarray(VU, np.float64), np.asarray(FU, np.int64)
                if len(FU) == 0:
                    r['depth_error'] = 'self-union is empty (inward-oriented?)'
                else:
                    r['depth'] = hausdorff(Vi, Fi, VU, FU, samples, rng)[0] / d
                    r['union_faces'] = int(len(FU))
            except Exception as e:
                r['depth_error'] = '%s: %s' % (type(e).__name__, e)
    r['seconds'] = time.perf_counter() - t0
    return r


def work_pymeshfix(inp, samples, seed):
    import pymeshfix
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed + 1)
    Vi, Fi = load_welded(inp)
    d = diagonal(Vi)
    mf = pymeshfix.MeshFix(Vi, Fi.astype(np.int32))
    t = time.perf_counter()
    mf.repair()
    rep_s = time.perf_counter() - t
    v = np.asarray(mf.points, np.float64)
    f = np.asarray(mf.faces, np.int64).reshape(-1, 3)
    r = dict(faces=int(len(f)), face_share=len(f) / len(Fi) if len(Fi) else None, repair_seconds=rep_s)
    if len(f):
        r['dist'] = hausdorff(Vi, Fi, v, f, samples, rng)[0] / d if d > 0 else None
        r['pairs_igl'] = igl_pairs(np.ascontiguousarray(v), np.ascontiguousarray(f))
    else:
        r['dist'], r['pairs_igl'] = None, None
    r['seconds'] = time.perf_counter() - t0
    return r


def run_worker(kind, args, timeout):
    cmd = [sys.executable, os.path.abspath(__file__), '--_worker', kind, json.dumps(args)]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return dict(error='timeout after %g s' % timeout)
    if p.returncode != 0:
        return dict(error='worker exit %d: %s' % (p.returncode, (p.stderr or '').strip().splitlines()[-1:]))
    try:
        return json.loads(p.stdout.strip().splitlines()[-1])
    except Exception:
        return dict(error='unreadable worker output: %r' % p.stdout[-300:])


# ------------------------------------------------------------------ pairing inputs and outputs

def pairs_from_report(report_path):
    with open(report_path) as f:
        rep = json.load(f)
    files = []
    for e in rep.get('files', []):
        o = e.get('output') or {}
        out_si = o.get('self_intersections') or {}
        in_si = (e.get('input') or {}).get('self_intersections') or {}
        moved = o.get('moved') or {}
        fl = e.get('flow') or {}
        files.append(dict(
            name=os.path.basename(e['path']), input=e['path'], output=o.get('path'),
            mf=dict(stop_reason=fl.get('stop_reason') or (e.get('error') or {}).get('kind') or e.get('status'),
                    iterations=fl.get('iterations'), embedded_flow=fl.get('embedded'),
                    pairs_in=in_si.get('pairs'), pairs_out=out_si.get('pairs'),
                    faces_out=o.get('faces'), moved=moved.get('relative'), returned=moved.get('returned'),
                    reinflation=fl.get('reinflation'),
                    error=(e.get('error') or {}).get('message'))))
    return files


def pairs_from_folders(inp, out):
    files = []
    if os.path.isfile(inp):
        items = [(os.path.dirname(inp), os.path.basename(inp))]
    else:
        items = [(root, n) for root, _, ns in os.walk(inp) for n in ns if n.lower().endswith(EXTS)]
    for root, n in sorted(items):
        rel = os.path.relpath(os.path.join(root, n), inp) if os.path.isdir(inp) else n
        stem = os.path.splitext(rel)[0]
        cands = [os.path.join(out, stem + e) for e in (os.path.splitext(n)[1],) + EXTS]
        o = next((c for c in cands if os.path.exists(c)), None)
        files.append(dict(name=n, input=os.path.join(root, n), output=o, mf=None))
    return files


# ------------------------------------------------------------------ verdict, table, summary

def judge(f):
    m, mf = f.get('measure') or {}, f.get('mf')
    if 'error' in m or 'dist' not in m:
        return None
    emb_igl = m['pairs_out_igl'] == 0
    emb_mf = None if mf is None else (mf.get('pairs_out') == 0)
    if m['closed_in']:
        bound = max(m['depth'] if m['depth'] is not None else 0.0, 0.005)
    else:
        bound = 0.02
    near = m['dist'] is not None and m['dist'] <= bound
    embedded = emb_igl and (emb_mf is not False)
    return dict(embedded_igl=emb_igl, embedded_meshfix=emb_mf, embedded=embedded, bound=bound,
                within_bound=near, agree=None if emb_mf is None else (emb_mf == emb_igl),
                passed=bool(embedded and near))


def fmt(x, spec='%.4f', none='n/a'):
    if x is None:
        return none
    if isinstance(x, bool):
        return 'yes' if x else 'no'
    return spec % x


def intersecting_input(f):
    m, mf = f.get('measure') or {}, f.get('mf') or {}
    return bool((mf.get('pairs_in') or 0) > 0 or (m.get('pairs_in_igl') or 0) > 0)


def print_table(files):
    print('| file | faces in → out | input pairs mf / igl | stop | output pairs mf / igl | agree | dist | depth | '
          'bound | new zero-area | returned | pymeshfix dist | pymeshfix faces | pymeshfix pairs igl | verdict |')
    print('|' + '---|' * 15)
    for f in files:
        m, mf, v, p = f.get('measure') or {}, f.get('mf') or {}, f.get('verdict'), f.get('pymeshfix') or {}
        if 'error' in m or not m:
            print('| %s | | | %s | | | | | | | | | | | error: %s |' % (
                f['name'], mf.get('stop_reason', ''), m.get('error', 'no output')))
            continue
        print('| %s | %d → %d | %s / %d | %s | %s / %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |' % (
            f['name'], m['faces_in'], m['faces_out'], fmt(mf.get('pairs_in'), '%d', '—'), m['pairs_in_igl'],
            mf.get('stop_reason', '—'), fmt(mf.get('pairs_out'), '%d', '—'), m['pairs_out_igl'],
            fmt(v['agree'], none='—'), fmt(m['dist']), fmt(m['depth'], none='open' if not m['closed_in'] else 'n/a'),
            fmt(v['bound'], '%.3f'), fmt(m['new_zero_area'], '%d'), fmt(m['returned'], '%.3f'),
            fmt(p.get('dist')) if 'error' not in p else 'error',
            ('%.0f %%' % (100 * p['face_share'])) if p.get('face_share') is not None else '—',
            fmt(p.get('pairs_igl'), '%d', '—'),
            '**PASS**' if v['passed'] else 'fail (%s)' % ', '.join(
                s for s, bad in (('not embedded', not v['embedded']), ('far', not v['within_bound'])) if bad)))


def summary(files):
    ok = [f for f in files if f.get('verdict')]
    si = [f for f in ok if intersecting_input(f)]
    med = lambda xs: statistics.median(xs) if xs else None
    s = dict(files=len(files), measured=len(ok), failed=len(files) - len(ok), intersecting_inputs=len(si),
             median_dist_intersecting=med([f['measure']['dist'] for f in si if f['measure']['dist'] is not None]),
             max_dist_intersecting=max([f['measure']['dist'] for f in si if f['measure']['dist'] is not None],
                                       default=None),
             embedded=sum(f['verdict']['embedded'] for f in ok),
             embedded_intersecting=sum(f['verdict']['embedded'] for f in si),
             within_bound=sum(f['verdict']['within_bound'] for f in ok),
             within_bound_intersecting=sum(f['verdict']['within_bound'] for f in si),
             passed=sum(f['verdict']['passed'] for f in ok),
             passed_intersecting=sum(f['verdict']['passed'] for f in si),
             disagreements=[f['name'] for f in ok if f['verdict']['agree'] is False],
             new_zero_area_files=[f['name'] for f in ok if (f['measure'].get('new_zero_area') or 0) > 0])
    pm = [f for f in si if f.get('pymeshfix') and 'error' not in f['pymeshfix']]
    s['pymeshfix'] = dict(
        measured=len(pm),
        median_dist_intersecting=med([f['pymeshfix']['dist'] for f in pm if f['pymeshfix']['dist'] is not None]),
        median_face_share_intersecting=med([f['pymeshfix']['face_share'] for f in pm
                                            if f['pymeshfix']['face_share'] is not None]),
        embedded_igl_intersecting=sum(f['pymeshfix'].get('pairs_igl') == 0 for f in pm),
        within_bound_intersecting=sum(f['pymeshfix']['dist'] is not None and
                                      f['pymeshfix']['dist'] <= f['verdict']['bound'] for f in pm))
    return s


def print_summary(s):
    g = lambda x: fmt(x, '%.4g')
    print('\n**Summary** (%d files, %d measured, %d failed; %d self-intersecting inputs)\n' % (
        s['files'], s['measured'], s['failed'], s['intersecting_inputs']))
    print('* meshfix: median dist over the self-intersecting inputs %s (max %s); embedded as written '
          '(meshfix and libigl) %d of %d (%d of %d intersecting); within the distance bound %d (%d intersecting); '
          '**PASS %d of %d** (%d of %d intersecting)' % (
              g(s['median_dist_intersecting']), g(s['max_dist_intersecting']), s['embedded'], s['measured'],
              s['embedded_intersecting'], s['intersecting_inputs'], s['within_bound'], s['within_bound_intersecting'],
              s['passed'], s['measured'], s['passed_intersecting'], s['intersecting_inputs']))
    p = s['pymeshfix']
    print('* pymeshfix (same intersecting inputs, %d measured): median dist %s, median faces kept %s, embedded '
          'per libigl %d, within the bound %d' % (
              p['measured'], g(p['median_dist_intersecting']),
              fmt(p['median_face_share_intersecting'], '%.3f'), p['embedded_igl_intersecting'],
              p['within_bound_intersecting']))
    if s['disagreements']:
        print('* meshfix report and libigl disagree on "output intersects": %s' % ', '.join(s['disagreements']))
    if s['new_zero_area_files']:
        print('* outputs with new zero-area faces: %s' % ', '.join(s['new_zero_area_files']))


def main():
    if len(sys.argv) > 1 and sys.argv[1] == '--_worker':
        kind, args = sys.argv[2], json.loads(sys.argv[3])
        r = work_main(**args) if kind == 'main' else work_pymeshfix(**args)
        print(json.dumps(r))
        return
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument('input', help='the folder (or file) meshfix read')
    ap.add_argument('output', help='the --out folder meshfix wrote')
    ap.add_argument('--report', help="meshfix's --report JSON (pairs the files; adds meshfix's own findings)")
    ap.add_argument('--json', help='write all numbers here (default OUTPUT/measure.json)')
    ap.add_argument('--samples', type=int, default=200000, help='surface samples per side (default 200000)')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--jobs', type=int, default=2, help='files measured at once (default 2)')
    ap.add_argument('--no-pymeshfix', action='store_true')
    ap.add_argument('--timeout', type=float, default=1800, help='seconds per file and worker (default 1800)')
    ap.add_argument('--only', help='comma-separated file names to measure (default all)')
    a = ap.parse_args()
    files = pairs_from_report(a.report) if a.report else pairs_from_folders(a.input, a.output)
    for f in files:   # the report's paths are as meshfix saw them (relative to where it ran)
        for k, folder in (('input', a.input), ('output', a.output)):
            if f[k] and not os.path.exists(f[k]) and os.path.isdir(folder):
                alt = os.path.join(folder, os.path.basename(f[k]))
                if os.path.exists(alt):
                    f[k] = alt
    if a.only:
        keep = set(a.only.split(','))
        files = [f for f in files if f['name'] in keep]

    def measure(f):
        t = time.perf_counter()
        if not f['output'] or not os.path.exists(f['output']):
            f['measure'] = dict(error='no output file (%s)' % ((f.get('mf') or {}).get('error') or f['output']))
        else:
            rip = bool(((f.get('mf') or {}).get('pairs_in') or 0) > 0)
            f['measure'] = run_worker('main', dict(inp=f['input'], out=f['output'], samples=a.samples,
                                                   seed=a.seed, report_input_pairs=rip), a.timeout)
        if not a.no_pymeshfix:
            f['pymeshfix'] = run_worker('pymeshfix', dict(inp=f['input'], samples=a.samples, seed=a.seed), a.timeout)
        f['verdict'] = judge(f)
        m = f['measure']
        print('# %-32s %6.1f s  %s' % (f['name'], time.perf_counter() - t,
                                       m.get('error') or 'dist %.4g' % (m['dist'] or 0)), file=sys.stderr, flush=True)
        return f

    t0 = time.perf_counter()
    with cf.ThreadPoolExecutor(max(1, a.jobs)) as ex:
        files = list(ex.map(measure, files))
    files.sort(key=lambda f: f['name'])
    print_table(files)
    s = summary(files)
    print_summary(s)
    out = a.json or os.path.join(a.output, 'measure.json')
    with open(out, 'w') as fh:
        json.dump(dict(command=sys.argv, samples=a.samples, seed=a.seed, seconds=time.perf_counter() - t0,
                       summary=s, files=files), fh, indent=1)
    print('\n(%d files in %.0f s; JSON: %s)' % (len(files), time.perf_counter() - t0, out))


if __name__ == '__main__':
    main()
