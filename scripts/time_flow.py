#!/usr/bin/env python3
"""Wall-clock of `meshfix flow --until-embedded` over a folder beside the gptoolbox port's plain flow.

    <peers-venv>/bin/python scripts/time_flow.py FOLDER [--meshfix-args "..."] [--no-port] [--json T.json]

meshfix: one process over the whole folder (`flow --until-embedded FOLDER --out <tmp> -q
--fail-on none` plus --meshfix-args), wall clock. The port: ../shared/peers/cmcf_igl.py
`--normalize-first --delta 1e-3 --until-embedded` once per mesh (as scripts/bench_flow.py's
end-to-end table), wall clock of each process summed and its in-process `total_wall` summed,
with how many come out embedded (by the port's own libigl first-only test).
"""
import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_flow  # noqa: E402  (MESHFIX, PEERS, port())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0], epilog=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('folder')
    ap.add_argument('--meshfix-args', default='')
    ap.add_argument('--no-port', action='store_true')
    ap.add_argument('--json')
    a = ap.parse_args()
    res = dict(folder=os.path.abspath(a.folder))
    with tempfile.TemporaryDirectory() as d:
        cmd = [bench_flow.MESHFIX, 'flow', '--until-embedded', a.folder, '--out', os.path.join(d, 'out'),
               '--report', os.path.join(d, 'r.json'), '-q', '--fail-on', 'none'] + shlex.split(a.meshfix_args)
        t = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True)
        res['meshfix'] = dict(cmd=' '.join(cmd), wall=time.perf_counter() - t, exit=p.returncode)
        with open(os.path.join(d, 'r.json')) as f:
            r = json.load(f)
        res['meshfix']['files'] = len(r['files'])
        res['meshfix']['embedded_flow'] = sum(1 for e in r['files'] if (e.get('flow') or {}).get('embedded'))
        res['meshfix']['output_pairs_zero'] = sum(
            1 for e in r['files'] if ((e.get('output') or {}).get('self_intersections') or {}).get('pairs') == 0)
    print('meshfix: %.1f s wall, %d files, %d with output pairs 0' % (
        res['meshfix']['wall'], res['meshfix']['files'], res['meshfix']['output_pairs_zero']), flush=True)
    if not a.no_port:
        wall = inproc = 0.0
        emb, n, errs = 0, 0, []
        for name in sorted(os.listdir(a.folder)):
            if not name.lower().endswith(bench_flow.EXTS):
                continue
            t = time.perf_counter()
            q = bench_flow.port(os.path.join(a.folder, name), ['--delta', '1e-3', '--until-embedded'])
            dt = time.perf_counter() - t
            wall += dt
            n += 1
            if 'seconds' in q:
                inproc += q['seconds']['total_wall']
                emb += bool(q.get('embedded'))
            else:
                errs.append(name)
            print('  port %-34s %7.1f s  %s' % (name, dt, q.get('stop', q.get('error', ''))[:60]), flush=True)
        res['port'] = dict(files=n, wall=wall, in_process=inproc, embedded=emb, errors=errs)
        print('port: %.1f s wall (%.1f s in process), %d files, %d embedded, errors %s' % (
            wall, inproc, n, emb, errs or 'none'))
    if a.json:
        with open(a.json, 'w') as f:
            json.dump(res, f, indent=1)


if __name__ == '__main__':
    main()
