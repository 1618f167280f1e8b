#!/usr/bin/env python3
"""Side-by-side flow benchmarks: meshfix flow against the gptoolbox port and pymeshfix.

Driven by `scripts/bench --only flow` (which sets up the peers' virtual environment);
prints Markdown tables for BENCHMARKS.md:

1. per flow step (mass + solve + normalize, in-process timers of both tools) at the
   same normalized time step and the same number of steps, with the same Laplacian
   (libigl's cotangent, `--laplacian cotan`), and meshfix's peak memory;
2. `flow --until-embedded` over every mesh of ../shared/meshes end to end (one
   meshfix process for the whole folder against the port called once per mesh,
   in-process time summed), and how many come out embedded;
3. pymeshfix (Attene's MeshFix) on the same self-intersecting meshes: how many come out
   free of self-intersections by meshfix's exact test, and what share of the faces each
   repair keeps.
"""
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
EXTS = ('.obj', '.ply', '.stl', '.off')


def med(xs):
    return statistics.median(xs)


def run_measured(cmd):
    """Runs cmd; returns (wall seconds, stdout)."""
    t = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out, err = p.communicate()
    wall = time.perf_counter() - t
    if p.returncode not in (0, 1):
        raise RuntimeError('%s failed (%d): %s' % (cmd, p.returncode, err[-2000:]))
    return wall, out


def peak_rss_mib(cmd):
    """Peak resident memory of cmd in MiB (GNU time's %M)."""
    with tempfile.NamedTemporaryFile('r', suffix='.txt') as f:
        p = subprocess.run(['/usr/bin/time', '-f', '%M', '-o', f.name] + cmd,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if p.returncode not in (0, 1):
            return None
        return int(f.read().strip().splitlines()[-1]) / 1024.0


def meshfix_flow(path, args, outdir):
    report = os.path.join(outdir, 'report.json')
    cmd = [MESHFIX, 'flow', path, '-q', '--report', report, '--out', os.path.join(outdir, 'out'),
           '--fail-on', 'none'] + args
    wall, _ = run_measured(cmd)
    with open(report) as f:
        return wall, json.load(f), cmd


def port(path, args):
    cmd = [sys.executable, os.path.join(PEERS, 'cmcf_igl.py'), path, '--normalize-first'] + args
    p = subprocess.run(cmd, capture_output=True, text=True)
    try:
        return json.loads(p.stdout)
    except json.JSONDecodeError:
        return {'error': p.stderr[-500:]}


def per_step(runs, names, delta, steps):
    print('\n### Per flow step: `meshfix flow --laplacian cotan --time-step %g --max-iters %d` '
          'vs `cmcf_igl.py --normalize-first --delta %g --max-iter %d` (medians of %d runs)\n'
          % (delta, steps, delta, steps, runs))
    print('| mesh | faces | steps | meshfix s/step (mass + factorizations + solve + normalize) | port s/step '
          '(mass + SuperLU solve + normalize) | port / meshfix | meshfix factorizations, all steps, s | meshfix peak memory MiB |')
    print('|---|---|---|---|---|---|---|---|')
    for name in names:
        path = os.path.join(MESHES, name)
        ours, theirs, factor = [], [], []
        faces, iters, mem = None, None, None
        for _ in range(runs):
            with tempfile.TemporaryDirectory() as d:
                _, r, cmd = meshfix_flow(path, ['--laplacian', 'cotan', '--time-step', str(delta),
                                                '--max-iters', str(steps)], d)
                f = r['files'][0]
                fl = f['flow']
                t = fl['timings_s']
                iters = fl['iterations']
                faces = f['input']['faces']
                ours.append((t.get('mass', 0) + t.get('factor', 0) + t.get('solve', 0) + t.get('normalize', 0))
                            / max(iters, 1))
                factor.append(t.get('factor', 0.0))
                if mem is None:
                    mem = peak_rss_mib(cmd)
            if name.startswith('derived_'):
                continue  # the port takes minutes per step at 1 M faces
            p = port(path, ['--delta', str(delta), '--max-iter', str(steps)])
            if 'seconds' in p:
                s = p['seconds']
                n = max(p['iterations'], 1)
                theirs.append((s['massmatrix']['total'] + s['solve']['total'] + s['normalize']['total']) / n)
        th = med(theirs) if theirs else None
        print('| %s | %d | %d | %.4f | %s | %s | %.4f | %s |' % (
            name, faces, iters, med(ours), '—' if th is None else '%.4f' % th,
            '—' if th is None else '%.1f×' % (th / med(ours)), med(factor),
            '—' if mem is None else '%.0f' % mem))


def shared_mesh_paths():
    return sorted(os.path.join(MESHES, n) for n in os.listdir(MESHES) if n.lower().endswith(EXTS))


def end_to_end(runs, delta):
    print('\n### `flow --until-embedded` over all of ../shared/meshes (default settings; the port at '
          '`--normalize-first --delta %g --until-embedded`, up to 100 steps), medians of %d runs\n'
          % (delta, runs))
    walls, ports, ours_embedded, port_embedded, r = [], [], None, None, None
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as d:
            wall, r, _ = meshfix_flow(MESHES, ['--until-embedded'], d)
            walls.append(wall)
        total, emb = 0.0, 0
        for path in shared_mesh_paths():
            p = port(path, ['--delta', str(delta), '--until-embedded'])
            if 'seconds' in p:
                total += p['seconds']['total_wall']
                emb += bool(p.get('embedded'))
        ports.append(total)
        port_embedded = emb
    ours_embedded = sum(1 for f in r['files'] if f.get('flow', {}).get('embedded'))
    n = len(r['files'])
    print('| tool | meshes | embedded after | seconds (whole folder) | port / meshfix |')
    print('|---|---|---|---|---|')
    print('| meshfix `flow --until-embedded` (one process, all cores) | %d | %d | %.2f | |' % (n, ours_embedded, med(walls)))
    print('| cmcf_igl.py (gptoolbox port, one call per mesh, in-process) | %d | %d | %.2f | %.1f× |' % (
        n, port_embedded, med(ports), med(ports) / med(walls)))
    print('\nPer mesh (meshfix, default settings):\n')
    print('| mesh | faces | input pairs | stop reason | iterations | output pairs | seconds |')
    print('|---|---|---|---|---|---|---|')
    for f in r['files']:
        fl = f.get('flow') or {}
        inp = (f.get('input') or {}).get('self_intersections') or {}
        out = (f.get('output') or {}).get('self_intersections') or {}
        print('| %s | %s | %s | %s | %s | %s | %.2f |' % (
            os.path.basename(f['path']), (f.get('input') or {}).get('faces'), inp.get('pairs'),
            fl.get('stop_reason', f.get('error', {}).get('kind')), fl.get('iterations'),
            out.get('pairs'), f.get('elapsed_s', 0.0)))


PYMESHFIX = r'''
import sys, json, numpy as np
sys.path.insert(0, sys.argv[3])
from meshutil import load_mesh, write_off
import pymeshfix
V, F = load_mesh(sys.argv[1])
try:
    v, f = pymeshfix.clean_from_arrays(V, F)
except Exception as e:
    v, f = np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
write_off(sys.argv[2], np.asarray(v), np.asarray(f, dtype=np.int64))
print(json.dumps({"faces_in": len(F), "faces_out": int(len(f))}))
'''


def pymeshfix_compare():
    print('\n### pymeshfix (MeshFix repair) beside `meshfix flow --until-embedded` on the '
          'self-intersecting shared meshes\n')
    with tempfile.TemporaryDirectory() as d:
        check = json.loads(subprocess.run([MESHFIX, 'check', MESHES, '-q', '--no-timings', '--fail-on', 'none'],
                                          capture_output=True, text=True).stdout)
        bad = [f['path'] for f in check['files']
               if f['status'] == 'ok' and f['input']['self_intersections']['pairs'] > 0]
        _, flow, _ = meshfix_flow(MESHES, ['--until-embedded'], d)
        flows = {os.path.basename(f['path']): f for f in flow['files']}
        print('| mesh | faces | pymeshfix: faces kept | pymeshfix: pairs after (exact) | meshfix flow: faces kept | meshfix flow: pairs after |')
        print('|---|---|---|---|---|---|')
        ok_p = ok_m = 0
        shares_p, shares_m = [], []
        for path in bad:
            name = os.path.basename(path)
            out = os.path.join(d, name + '.pymeshfix.off')
            p = subprocess.run([sys.executable, '-c', PYMESHFIX, path, out, PEERS], capture_output=True, text=True)
            info = json.loads(p.stdout)
            if info['faces_out'] > 0:
                c = json.loads(subprocess.run([MESHFIX, 'check', out, '-q', '--no-timings', '--fail-on', 'none'],
                                              capture_output=True, text=True).stdout)
                pairs = c['files'][0]['input']['self_intersections']['pairs']
            else:
                pairs = None  # an empty mesh
            f = flows.get(name, {})
            mo = (f.get('output') or {})
            mpairs = (mo.get('self_intersections') or {}).get('pairs')
            mfaces = mo.get('faces')
            share_p = info['faces_out'] / info['faces_in']
            share_m = (mfaces or 0) / f['input']['faces'] if f.get('input') else 0.0
            shares_p.append(share_p)
            shares_m.append(share_m)
            ok_p += pairs == 0
            ok_m += mpairs == 0
            print('| %s | %d | %.0f %% | %s | %.0f %% | %s |' % (
                name, info['faces_in'], 100 * share_p, 'empty mesh' if pairs is None else pairs,
                100 * share_m, mpairs))
        print('| **embedded** | %d meshes | median %.0f %% kept | **%d** | median %.0f %% kept | **%d** |' % (
            len(bad), 100 * med(shares_p), ok_p, 100 * med(shares_m), ok_m))


def main(runs, quick):
    delta = 1e-3
    names = ['vhacd_venus-original.off'] if quick else ['vhacd_venus-original.off', 'vhacd_crank.off',
                                                       'derived_igea_loop1.ply']
    per_step(runs, names, delta, 5)
    # The port takes ~5 min over the folder: one run (a ratio of ~20x is far above noise).
    end_to_end(1, delta)
    pymeshfix_compare()


if __name__ == '__main__':
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3, '--quick' in sys.argv)
