#!/usr/bin/env python3
"""Side-by-side timings of meshfix and its peers (driven by scripts/bench).

Every measurement is repeated --runs times, the tools interleaved run by run so that
machine noise hits them alike; tables give medians (and the spread) and ratios
peer / meshfix. Peers time their own work in-process (no interpreter start-up);
meshfix's "wall" figures are whole processes (start-up, reading, report) while its
"in-process" figures come from its own timers, like the peers'.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MESHES = os.path.join(ROOT, '..', 'shared', 'meshes')
PEERS = os.path.join(ROOT, '..', 'shared', 'peers')
MESHFIX = os.path.join(ROOT, 'target', 'release', 'meshfix')
TIMING = os.path.join(ROOT, 'target', 'release', 'examples', 'intersect_timing')
VOLUME_TIMING = os.path.join(ROOT, 'target', 'release', 'examples', 'volume_timing')


def med(xs):
    return statistics.median(xs)


def spread(xs):
    return '%.3f–%.3f' % (min(xs), max(xs))


def run_json(cmd):
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode not in (0, 1):
        raise RuntimeError('%s failed (%d): %s' % (cmd, out.returncode, out.stderr[-2000:]))
    return json.loads(out.stdout)


def trimesh_load(path, scene=False):
    """Seconds of trimesh.load(path) in a fresh interpreter (as a mesh, or as a scene
    without processing)."""
    call = 'trimesh.load(sys.argv[1], force="scene", process=False)' if scene else 'trimesh.load(sys.argv[1])'
    code = 'import time,sys,trimesh; t=time.perf_counter(); m=%s; print(time.perf_counter()-t)' % call
    out = subprocess.run([sys.executable, '-c', code, path], capture_output=True, text=True, check=True)
    return float(out.stdout.split()[0])


def meshfix_check(path, intersections):
    with tempfile.TemporaryDirectory() as d:
        report = os.path.join(d, 'r.json')
        cmd = [MESHFIX, 'check', path, '-q', '--report', report, '--fail-on', 'none']
        if not intersections:
            cmd.append('--no-self-intersections')
        t = time.perf_counter()
        subprocess.run(cmd, check=True)
        wall = time.perf_counter() - t
        with open(report) as f:
            r = json.load(f)
    ts = r['files'][0]['timings_s']
    return wall, ts


def bench_load(runs, names):
    print('\n### Load + stats (`meshfix check --no-self-intersections`) vs trimesh load\n')
    print('| mesh | faces | meshfix wall s (process) | meshfix load+stats s (in-process) | trimesh.load s (in-process) | trimesh / meshfix wall |')
    print('|---|---|---|---|---|---|')
    for name in names:
        path = os.path.join(MESHES, name)
        wall, inproc, tm = [], [], []
        faces = None
        for _ in range(runs):
            w, ts = meshfix_check(path, False)
            wall.append(w)
            inproc.append(ts['load'] + ts['stats'])
            tm.append(trimesh_load(path))
        faces = run_json([MESHFIX, 'check', path, '-q', '--no-self-intersections', '--no-timings'])['files'][0]['input']['faces']
        print('| %s | %d | %.3f (%s) | %.3f | %.3f (%s) | %.1f× |' % (
            name, faces, med(wall), spread(wall), med(inproc), med(tm), spread(tm), med(tm) / med(wall)))


def bench_scenes(runs, name):
    """Loading one mesh as binary PLY, GLB and 3MF, all three written by trimesh (a
    third-party writer) from the same source: meshfix's in-process load (read, parse,
    transforms) and its whole `check --no-self-intersections` process, beside
    trimesh.load of the same file."""
    import trimesh
    src = trimesh.load(os.path.join(MESHES, name), process=False)
    print('\n### Scene formats: %s (%d faces) as binary PLY, GLB and 3MF, written by trimesh %s\n'
          % (name, len(src.faces), trimesh.__version__))
    print('| format | bytes | meshfix load s (in-process) | meshfix load / PLY load | meshfix wall s (process) | trimesh.load s | trimesh / meshfix load |')
    print('|---|---|---|---|---|---|---|')
    with tempfile.TemporaryDirectory() as d:
        paths = {}
        for fmt in ('ply', 'glb', '3mf'):
            paths[fmt] = os.path.join(d, 'mesh.' + fmt)
            with open(paths[fmt], 'wb') as f:
                f.write(src.export(file_type=fmt))
        loads = {fmt: [] for fmt in paths}
        walls = {fmt: [] for fmt in paths}
        tms = {fmt: [] for fmt in paths}
        for _ in range(runs):
            for fmt, path in paths.items():
                w, ts = meshfix_check(path, False)
                walls[fmt].append(w)
                loads[fmt].append(ts['load'])
                tms[fmt].append(trimesh_load(path, scene=True))
        faces = {fmt: run_json([MESHFIX, 'check', p, '-q', '--no-self-intersections', '--no-timings'])['files'][0]['input']['faces']
                 for fmt, p in paths.items()}
        assert len(set(faces.values())) == 1, faces
        for fmt, path in paths.items():
            print('| %s | %d | %.3f (%s) | %.2f | %.3f | %.3f (%s) | %.1f× |' % (
                fmt, os.path.getsize(path), med(loads[fmt]), spread(loads[fmt]),
                med(loads[fmt]) / med(loads['ply']), med(walls[fmt]), med(tms[fmt]), spread(tms[fmt]),
                med(tms[fmt]) / med(loads[fmt])))


def bench_html(runs):
    """The HTML page's costs (#11): the thumbnail of loop1 beside the rest of its check,
    and a batch of 20 000 tiny files with and without --html, and the page opened by
    headless chromium (when installed)."""
    import shutil
    print('\n### HTML page and thumbnails (medians of %d runs)\n' % runs)
    loop1 = os.path.join(MESHES, 'derived_igea_loop1.ply')
    thumb, rest = [], []
    with tempfile.TemporaryDirectory() as d:
        page = os.path.join(d, 'p.html')
        for _ in range(runs):
            report = os.path.join(d, 'r.json')
            subprocess.run([MESHFIX, 'check', loop1, '-q', '--report', report, '--html', page], check=True)
            ts = json.load(open(report))['files'][0]['timings_s']
            thumb.append(ts['thumbnails'])
            rest.append(sum(v for k, v in ts.items() if k != 'thumbnails'))
        print('| loop1 (1.07 M faces) | thumbnail s | rest of check s |\n|---|---|---|')
        print('| | %.3f (%s) | %.3f |' % (med(thumb), spread(thumb), med(rest)))
        tree = os.path.join(d, 'many')
        for i in range(20000):
            sub = os.path.join(tree, 'd%02d' % (i // 1000))
            os.makedirs(sub, exist_ok=True)
            k = 0.5 + (i % 7) * 0.1
            with open(os.path.join(sub, 't%05d.obj' % i), 'w') as f:
                f.write('v 0 0 0\nv %g 0 0\nv 0 %g 0\nv 0 0 %g\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n' % (k, k, k))
        plain, html, browser = [], [], []
        chromium = shutil.which('chromium')
        for _ in range(runs):
            t = time.perf_counter()
            subprocess.run([MESHFIX, 'check', tree, '-q', '--report', os.path.join(d, 'm.json')])
            plain.append(time.perf_counter() - t)
            t = time.perf_counter()
            subprocess.run([MESHFIX, 'check', tree, '-q', '--report', os.path.join(d, 'm.json'), '--html', page])
            html.append(time.perf_counter() - t)
            if chromium:
                profile = os.path.join(d, 'profile')
                shutil.rmtree(profile, ignore_errors=True)
                t = time.perf_counter()
                subprocess.run([chromium, '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic',
                                '--no-first-run', '--disable-background-networking', '--disable-component-update',
                                '--disable-sync', '--user-data-dir=' + profile, '--dump-dom', 'file://' + page],
                               capture_output=True, timeout=300)
                browser.append(time.perf_counter() - t)
        print('\n| 20 000 tiny files | check s | check --html s | page MB | chromium --dump-dom s |\n|---|---|---|---|---|')
        print('| | %.2f | %.2f | %.1f | %s |' % (med(plain), med(html), os.path.getsize(page) / 1e6,
                                           '%.2f' % med(browser) if browser else '—'))


def peer_times(path, peers):
    r = run_json([sys.executable, os.path.join(PEERS, 'selfintersect_peers.py'), path, '--peers', ','.join(peers)])
    return {p: v for p, v in r['peers'].items()}


def bench_intersect(runs, names, cgal_max_faces):
    print('\n### Exact self-intersection detection (detection only, seconds, medians of %d runs)\n' % runs)
    print('| mesh | faces | pairs | meshfix all pairs | meshfix `check` (fresh process) | meshfix any (early exit) | libigl all pairs | libigl first_only | CGAL all pairs | CGAL does_self_intersect | libigl / meshfix (all) | libigl / meshfix `check` | CGAL / meshfix (all) | libigl first / meshfix any |')
    print('|---|---|---|---|---|---|---|---|---|---|---|---|---|---|')
    details = []
    for name in names:
        path = os.path.join(MESHES, name)
        faces = None
        ours = []
        checks = []
        peers = {}
        for _ in range(runs):
            o = run_json([TIMING, path, '5'])
            faces = o['faces']
            ours.append(o)
            checks.append(meshfix_check(path, True)[1]['self_intersections'])
            use = ['igl', 'igl_first'] + (['cgal', 'cgal_does'] if faces <= cgal_max_faces else [])
            for p, v in peer_times(path, use).items():
                peers.setdefault(p, []).append(v)
        m = (lambda runs: lambda k: med([o['median_s'][k] for o in runs]))(ours)
        ps = lambda p: med([v['seconds'] for v in peers[p]]) if p in peers and all('seconds' in v for v in peers[p]) else None
        fmt = lambda x: '—' if x is None else '%.4f' % x
        ratio = lambda a, b: '—' if a is None else '%.1f×' % (a / b)
        igl_pairs = peers['igl'][0].get('pairs') if 'igl' in peers else None
        check = med(checks)
        print('| %s | %d | %d (libigl %s) | %.4f | %.4f | %.4f | %s | %s | %s | %s | %s | %s | %s | %s |' % (
            name, faces, ours[0]['pairs'], igl_pairs, m('all_pairs'), check, m('any'),
            fmt(ps('igl')), fmt(ps('igl_first')), fmt(ps('cgal')), fmt(ps('cgal_does')),
            ratio(ps('igl'), m('all_pairs')), ratio(ps('igl'), check), ratio(ps('cgal'), m('all_pairs')),
            ratio(ps('igl_first'), m('any'))))
        details.append((name, m, ours[0]))
    print('\n### Where meshfix spends the time (medians, seconds)\n')
    print('| mesh | all pairs | BVH build | vertex rings | face adjacency | patch certificates | traversal, all pairs | traversal outside patches | candidate pairs: all / outside patches | certified patches | refit | any, prebuilt BVH (a flow step) |')
    print('|---|---|---|---|---|---|---|---|---|---|---|---|')
    for name, m, o in details:
        print('| %s | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %d / %d | %d | %.4f | %.4f |' % (
            name, m('all_pairs'), m('bvh_build'), m('rings'), m('patches_adjacency'), m('patch_certify'),
            m('broad_phase_traversal'), m('broad_phase_traversal_outside_patches'),
            o['candidate_pairs'], o['candidate_pairs_outside_patches'], o['certified_patches'],
            m('bvh_refit'), m('any_prebuilt_bvh')))


def volume_refs():
    """VOLUMES.md's libigl solid volumes by file name (None where libigl failed)."""
    refs = {}
    with open(os.path.join(MESHES, 'VOLUMES.md')) as f:
        for line in f:
            cells = [c.strip() for c in line.strip().strip('|').split('|')]
            if len(cells) == 5 and cells[0] not in ('file', '') and not cells[0].startswith('-'):
                try:
                    refs[cells[0]] = float(cells[3])
                except ValueError:
                    refs[cells[0]] = None
    return refs


def bench_volume(runs, names):
    print('\n### Solid volume: meshfix against libigl\'s exact self-union (seconds, medians of %d runs)\n' % runs)
    print('meshfix: `examples/volume_timing` (in-process: the exact test\'s pairs, then the solid volume); '
          'libigl: `volume_peers.py --methods igl_union` (in-process `mesh_boolean(V, F, [], [], "union")` '
          'and the volume of the result). Ratios are libigl / meshfix (pairs + volume).\n')
    print('| mesh | faces | pairs | meshfix pairs | meshfix solid volume | meshfix total | libigl self-union | libigl / meshfix | meshfix solid volume (or note) | libigl | relative difference |')
    print('|---|---|---|---|---|---|---|---|---|---|---|')
    refs = volume_refs()
    for name in names:
        path = os.path.join(MESHES, name)
        ours, igl = [], []
        for _ in range(runs):
            ours.append(run_json([VOLUME_TIMING, path, '3']))
            r = run_json([sys.executable, os.path.join(PEERS, 'volume_peers.py'), path, '--methods', 'igl_union'])
            igl.append(r['methods']['igl_union'])
        m = lambda k: med([o['median_s'][k] for o in ours])
        total = med([o['median_s']['pairs'] + o['median_s']['solid_volume'] for o in ours])
        ok = [x for x in igl if 'volume' in x]
        t_igl = med([x['seconds'] for x in ok]) if ok else None
        v_igl = ok[0]['volume'] if ok else refs.get(name)
        v = ours[0]['solid_volume']
        shown = ('%.17g' % v) if v is not None else (ours[0].get('note') or '—')
        diff = ('%.1e' % (abs(v - v_igl) / abs(v_igl))) if (v is not None and v_igl) else '—'
        print('| %s | %d | %d | %.4f | %.4f | %.4f | %s | %s | %s | %s | %s |' % (
            name, ours[0]['faces'], ours[0]['pairs'], m('pairs'), m('solid_volume'), total,
            '—' if t_igl is None else '%.3f' % t_igl,
            '—' if t_igl is None else '%.0f×' % (t_igl / total),
            shown, '—' if v_igl is None else '%.17g' % v_igl, diff))


IGL_UNION_MESH = '''
import json, sys, time
import numpy as np
sys.path.insert(0, sys.argv[3])
import igl, igl.copyleft.cgal as iglc
from meshutil import load_mesh, signed_volume, write_off
V, F = load_mesh(sys.argv[1])
t = time.perf_counter()
VC, FC, J = iglc.mesh_boolean(V, F, np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), 'union')
dt = time.perf_counter() - t
VC = np.asarray(VC, dtype=np.float64); FC = np.asarray(FC, dtype=np.int64)
write_off(sys.argv[2], VC, FC)
print(json.dumps(dict(seconds=dt, faces=int(len(FC)), volume=float(signed_volume(VC, FC)))))
'''


def ply_faces(path):
    with open(path, 'rb') as f:
        for line in f:
            if line.startswith(b'element face'):
                return int(line.split()[2])
            if line.startswith(b'end_header'):
                return None


def bench_solid(runs, names):
    print('\n### Solid mesh (`--export-solid`) against libigl\'s self-union mesh (seconds, medians of %d runs)\n' % runs)
    print('meshfix: `meshfix check MESH --export-solid DIR`, in-process timers: the exact test + solid volume + '
          'building, re-checking and writing the solid mesh (`timings_s.solid_export`); wall = whole process. '
          'libigl: in-process `mesh_boolean(V, F, [], [], "union")` alone (the exact arrangement, rounded to f64 '
          'on output). Both outputs are then checked by `meshfix check`: pairs of intersecting faces by the exact '
          'test, and the solid volume against the input\'s (relative). Ratio: libigl / meshfix in-process.\n')
    print('| mesh | faces | pairs | meshfix solid mesh (in-process) | of which solid_export | meshfix wall | libigl self-union | libigl / meshfix | meshfix output faces / pairs / volume error | libigl output faces / pairs / volume error |')
    print('|---|---|---|---|---|---|---|---|---|---|')
    for name in names:
        path = os.path.join(MESHES, name)
        ours, walls, igl = [], [], []
        with tempfile.TemporaryDirectory() as d:
            for _ in range(runs):
                report = os.path.join(d, 'r.json')
                t = time.perf_counter()
                subprocess.run([MESHFIX, 'check', path, '-q', '--export-solid', d, '--report', report,
                                '--fail-on', 'none'], check=True)
                walls.append(time.perf_counter() - t)
                with open(report) as f:
                    ours.append(json.load(f)['files'][0])
                out = subprocess.run([sys.executable, '-c', IGL_UNION_MESH, path, os.path.join(d, 'igl.off'), PEERS],
                                     capture_output=True, text=True)
                igl.append(json.loads(out.stdout) if out.returncode == 0 else None)
            first = ours[0]
            inp = first['input']
            want = inp.get('solid_volume')

            def judged(mesh_path, faces):
                if not os.path.exists(mesh_path):
                    return '—'
                r = run_json([MESHFIX, 'check', mesh_path, '-q', '--report', '-', '--fail-on', 'none'])
                s = r['files'][0].get('input') or {}
                v = s.get('solid_volume')
                err = ('%.1e' % (abs(v - want) / abs(want))) if (v is not None and want) else '—'
                return '%s / %s / %s' % (faces, (s.get('self_intersections') or {}).get('pairs'), err)

            solid = [e for e in first.get('exports', []) if e.endswith('.solid.ply')]
            if solid:
                mine = judged(solid[0], ply_faces(solid[0]))
                t_ours = med([sum(o['timings_s'].get(k) or 0 for k in ('self_intersections', 'solid_volume', 'solid_export')) for o in ours])
                t_export = med([o['timings_s'].get('solid_export') or 0 for o in ours])
            else:
                mine = 'not written: ' + ((first.get('export_error') or {}).get('message', '—').split('no solid mesh written: ')[-1])[:90]
                t_ours = t_export = None
            ok = [x for x in igl if x]
            t_igl = med([x['seconds'] for x in ok]) if ok else None
            theirs = judged(os.path.join(d, 'igl.off'), ok[0]['faces']) if ok else 'failed'
        fmt = lambda x: '—' if x is None else '%.4f' % x
        print('| %s | %d | %s | %s | %s | %.3f | %s | %s | %s | %s |' % (
            name, inp['faces'], (inp.get('self_intersections') or {}).get('pairs'), fmt(t_ours), fmt(t_export),
            med(walls), fmt(t_igl), '—' if (t_igl is None or not t_ours) else '%.0f×' % (t_igl / t_ours),
            mine, theirs))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--runs', type=int, default=5)
    ap.add_argument('--only', choices=['load', 'scenes', 'html', 'intersect', 'flow', 'volume', 'solid'])
    ap.add_argument('--quick', action='store_true', help='fewer meshes')
    a = ap.parse_args()
    print('meshfix benchmarks, %s, %d cores; runs=%d' % (time.strftime('%Y-%m-%d'), os.cpu_count(), a.runs))
    if a.only in (None, 'load'):
        bench_load(a.runs, ['derived_igea_loop1.ply', 'c3d_nefertiti.obj'])
    if a.only in (None, 'scenes'):
        bench_scenes(a.runs, 'derived_igea_loop1.ply')
    if a.only in (None, 'html'):
        bench_html(a.runs)
    if a.only in (None, 'flow'):
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        import bench_flow
        bench_flow.main(a.runs, a.quick)
    if a.only in (None, 'intersect'):
        names = ['c3d_igea.ply', 'vhacd_crank.off'] if a.quick else [
            'c3d_igea.ply', 'derived_igea_loop1.ply', 'vhacd_crank.off', 'vhacd_mannequin-devil.off', 'igltut_cow.off']
        bench_intersect(a.runs, names, cgal_max_faces=300000)
    if a.only in (None, 'volume'):
        names = ['c3d_igea.ply', 'vhacd_mannequin-devil.off'] if a.quick else [
            'c3d_igea.ply', 'vhacd_mannequin-devil.off', 'vhacd_crank.off', 'vhacd_drum.off',
            'vhacd_polygirl.off', 'vhacd_venus-original.off', 'vhacd_fish.off', 'vhacd_cow1.off',
            'igltut_cow.off', 'vhacd_block.off', 'vhacd_camel.off', 'vhacd_cup.off', 'vhacd_sword.off',
            'thingi10k_37621.stl', 'thingi10k_37863.stl', 'thingi10k_679615.stl', 'thingi10k_68246.stl',
            'thingi10k_93068.stl']
        bench_volume(a.runs, names)
    if a.only in (None, 'solid'):
        names = ['vhacd_mannequin-devil.off', 'vhacd_polygirl.off'] if a.quick else [
            'vhacd_mannequin-devil.off', 'vhacd_polygirl.off', 'vhacd_venus-original.off', 'vhacd_fish.off',
            'vhacd_cow1.off', 'igltut_cow.off', 'vhacd_block.off', 'vhacd_camel.off', 'vhacd_cup.off',
            'vhacd_sword.off', 'thingi10k_93068.stl', 'vhacd_crank.off', 'vhacd_drum.off', 'c3d_igea.ply']
        bench_solid(a.runs, names)


if __name__ == '__main__':
    main()
