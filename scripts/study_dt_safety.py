"""What the time step does to a packing: case (a) of the main job at several
``dtSafety`` (O.dt = dtSafety × ``ellipack.criticalTimeStep()``), the same seeds at
each, ellipsoids and their spheres; mean ± standard error over seeds and the
difference to the smallest dtSafety paired by seed (the same seed places the same first
layer). doc/scale.md §1 has the table, the measured cost of ``main.py --dt-safety``.

  /usr/bin/python3 scripts/study_dt_safety.py run --out out/dt_safety [--scale 0.5] [--seeds 1-8] [--dt 0.3,0.6] [--jobs 2]
  /usr/bin/python3 scripts/study_dt_safety.py table out/dt_safety [--json FILE]

Each run is one ``scripts/main.py --worker`` process (one thread; pictures included),
``<out>/dt<k>_s<seed>/a/<kind>/row.json``; ``run`` skips the runs whose row exists, so an
interrupted study resumes. Needs the package on PYTHONPATH (``build/py``).
"""
import argparse
import glob
import json
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

from ellipack.validation import mean_se, seed_list  # YADE-free

HERE = os.path.dirname(os.path.abspath(__file__))
QUANTITIES = ('phi', 'void_ratio', 'Z', 'Z_all', 'S_orientation', 'steps', 'cpu_deposit_s')


def run(a):
    dts = [float(x) for x in a.dt.split(',')]
    # longest first: the ellipsoids at the smallest time step
    tasks = [(k, s, sph) for sph in (False, True) for k in sorted(dts) for s in seed_list(a.seeds)]
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')

    def one(t):
        k, s, sph = t
        d = os.path.join(a.out, 'dt%g_s%d' % (k, s))
        kind = 'spheres' if sph else 'ellipsoids'
        if os.path.exists(os.path.join(d, 'a', kind, 'row.json')):
            return 0
        os.makedirs(d, exist_ok=True)
        cmd = [sys.executable, os.path.join(HERE, 'main.py'), '--worker', '--out', d, '--cases', 'a',
               '--scale', repr(a.scale), '--seed', str(s), '--dt-safety', repr(k)] + (['--spheres'] if sph else [])
        with open(os.path.join(d, 'log_%s.txt' % kind), 'w') as log:
            rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env)
        print('dtSafety %g seed %d %s: exit %d' % (k, s, kind, rc), flush=True)
        return rc

    with ThreadPoolExecutor(a.jobs) as pool:
        rcs = list(pool.map(one, tasks))
    table(a.out, None)
    return 1 if any(rc not in (0, 3) for rc in rcs) else 0    # 3: numbers written, a picture failed


def table(out, json_path):
    rows = {}
    for p in glob.glob(os.path.join(out, 'dt*_s*', 'a', '*', 'row.json')):
        with open(p) as fh:
            r = json.load(fh)
        m = re.fullmatch(r'dt([0-9.e+-]+)_s([0-9]+)', os.path.basename(os.path.dirname(os.path.dirname(os.path.dirname(p)))))
        if m:
            rows.setdefault((r['kind'], r['dt_safety']), {})[int(m.group(2))] = r
    if not rows:
        raise SystemExit('no row.json under %s' % out)
    res = {}
    for kind in ('ellipsoids', 'spheres'):
        dts = sorted(k for (kd, k) in rows if kd == kind)
        if not dts:
            continue
        ref = rows[(kind, dts[0])]
        print('\n%s (%s)\n' % (kind, ', '.join('dtSafety %g: %d seeds' % (k, len(rows[(kind, k)])) for k in dts)))
        hdr = '| quantity | ' + ' | '.join('dtSafety %g' % k for k in dts) + ''.join(
            ' | %g − %g (paired)' % (k, dts[0]) for k in dts[1:]) + ' |'
        print(hdr)
        print('|' + '---|' * (1 + 2 * len(dts) - 1))
        for q in QUANTITIES:
            cells, d = [], {}
            for k in dts:
                v = [r[q] for r in rows[(kind, k)].values() if r.get(q) is not None]
                if not v:
                    break
                m, s, n = mean_se(v)
                d[str(k)] = {'mean': m, 'se': s, 'n': n}
                cells.append('%.4g ± %.2g' % (m, s))
            else:
                for k in dts[1:]:
                    other = rows[(kind, k)]
                    common = sorted(set(ref) & set(other))
                    m, s, n = mean_se([other[x][q] - ref[x][q] for x in common])
                    d['%g-%g' % (k, dts[0])] = {'mean': m, 'se': s, 'n': n, 'beyond_2se': bool(abs(m) > 2 * s)}
                    cells.append('%+.4g ± %.2g%s' % (m, s, ' **(> 2 SE)**' if abs(m) > 2 * s else ''))
                print('| %s | %s |' % (q, ' | '.join(cells)))
                res.setdefault(kind, {})[q] = d
    # the shape effect the main job measures: ellipsoids − spheres, paired by seed, at each dtSafety
    dts = sorted(set(k for (kd, k) in rows if kd == 'ellipsoids') & set(k for (kd, k) in rows if kd == 'spheres'))
    if dts:
        print('\nellipsoids − spheres, paired by seed\n')
        print('| quantity | ' + ' | '.join('dtSafety %g' % k for k in dts)
              + ''.join(' | change %g − %g' % (k, dts[0]) for k in dts[1:]) + ' |')
        print('|' + '---|' * (2 * len(dts)))
        for q in ('phi', 'Z'):
            gap = {k: {x: rows[('ellipsoids', k)][x][q] - rows[('spheres', k)][x][q]
                       for x in set(rows[('ellipsoids', k)]) & set(rows[('spheres', k)])} for k in dts}
            cells, d = [], {}
            for k in dts:
                m, se, n = mean_se(list(gap[k].values()))
                d[str(k)] = {'mean': m, 'se': se, 'n': n}
                cells.append('%+.4g ± %.2g' % (m, se))
            for k in dts[1:]:
                common = sorted(set(gap[k]) & set(gap[dts[0]]))
                m, se, n = mean_se([gap[k][x] - gap[dts[0]][x] for x in common])
                d['%g-%g' % (k, dts[0])] = {'mean': m, 'se': se, 'n': n, 'beyond_2se': bool(abs(m) > 2 * se)}
                cells.append('%+.4g ± %.2g%s' % (m, se, ' **(> 2 SE)**' if abs(m) > 2 * se else ''))
            print('| %s | %s |' % (q, ' | '.join(cells)))
            res.setdefault('ellipsoids_minus_spheres', {})[q] = d
    if json_path:
        with open(json_path, 'w') as fh:
            json.dump(res, fh, indent=1)
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    sub = ap.add_subparsers(dest='cmd', required=True)
    r = sub.add_parser('run')
    r.add_argument('--out', default='out/dt_safety')
    r.add_argument('--scale', type=float, default=0.5)
    r.add_argument('--seeds', default='1-8')
    r.add_argument('--dt', default='0.3,0.6', help='comma-separated dtSafety values; the smallest is the reference')
    r.add_argument('--jobs', type=int, default=os.cpu_count() or 1)
    t = sub.add_parser('table')
    t.add_argument('out')
    t.add_argument('--json', default=None)
    a = ap.parse_args(argv)
    return run(a) if a.cmd == 'run' else table(a.out, a.json)


if __name__ == '__main__':
    sys.exit(main())
