"""ellipack main job: the users' two reference tests as vibrated packings of
heterogeneous ellipsoids, each compared with volume-equivalent spheres.

  (a) two sizes: d = 2 mm prolate 2:1 and d = 4 mm oblate 2:1, 50/50 by volume;
  (b) three sizes 1 : 1.5 : 5 (d = 1.5, 2.25, 7.5 mm), prolate 1.5, oblate 1.5, prolate 1.5.

Run with ``bash scripts/main.sh`` (builds first) or
``/usr/bin/python3 scripts/main.py [--scale S] [--out DIR] [--cases a,b] [--no-spheres]``;
``--scale`` multiplies the container cross-section (grain count ~ scale).
Outputs: ``out/main/<case>/`` (summary JSON + CSVs, PNGs, VTK) and
``out/main/results.json``, ``out/main/results.md``.
"""
import os
import sys

os.environ.setdefault('OMP_NUM_THREADS', '1')   # yade does this; plain python does not
import argparse
import json
import platform
import time

import numpy as np

import ellipack  # noqa: F401  (boots YADE, registers the classes)
from ellipack import analysis, export, plots
from ellipack.deposit import (Box, Family, Fixed, Mixture, Oblate, Prolate, Stability, Vibration,
                              deposit)
from yade.wrapper import Omega

O = Omega()
mm = 1e-3


def cases(scale):
    side = 24 * mm * np.sqrt(scale)
    a = dict(title='(a) two sizes, ratio 2 (prolate 2 mm / oblate 4 mm)',
             mixture=Mixture([Family('d2_prolate2', 0.5, Fixed(2 * mm), Prolate(2.0)),
                              Family('d4_oblate2', 0.5, Fixed(4 * mm), Oblate(2.0))]),
             container=Box((0, 0, 0), (side, side, 25 * mm)), targetHeight=14 * mm, layerThickness=7 * mm)
    b = dict(title='(b) three sizes 1 : 1.5 : 5 (1.5, 2.25, 7.5 mm)',
             mixture=Mixture([Family('d1.5_prolate1.5', 0.35, Fixed(1.5 * mm), Prolate(1.5)),
                              Family('d2.25_oblate1.5', 0.35, Fixed(2.25 * mm), Oblate(1.5)),
                              Family('d7.5_prolate1.5', 0.30, Fixed(7.5 * mm), Prolate(1.5))]),
             container=Box((0, 0, 0), (side * 0.85, side * 0.85, 30 * mm)), targetHeight=16 * mm,
             layerThickness=16 * mm)
    return {'a': a, 'b': b}


VIBRATION = Vibration(Gamma=1.5, frequency=60., cycles=8, rampCycles=2, perLayer=False, final=True)
STABILITY = Stability()


def per_step_cost(n=300):
    """Wall time of one step of the packed scene at rest [s] (vibration off)."""
    t = time.time()
    O.run(n, True)
    return (time.time() - t) / n


def run_case(key, c, spheres, outdir, seed):
    kind = 'spheres' if spheres else 'ellipsoids'
    d = os.path.join(outdir, key, kind)
    os.makedirs(d, exist_ok=True)
    print('\n=== case %s, %s: %s' % (key, kind, c['title']), flush=True)
    t0 = time.time()
    res = deposit(c['mixture'], c['container'], c['targetHeight'], c['layerThickness'], seed=seed,
                  vibration=VIBRATION, stability=STABILITY, spheres=spheres,
                  progress=lambda s: print('  ' + s, flush=True))
    t_dep = time.time() - t0
    snap = res.snapshot(O)
    # measurement window: the container shrunk by 2 mean equivalent diameters (the default
    # 2 x largest diameter leaves no window with the 7.5 mm grains of case b)
    dmean = float(np.mean(analysis.equivalent_diameter(snap.semi_axes)))
    window = analysis.default_window(snap, margin=2 * dmean)
    summ = analysis.summary(snap, window=window)
    summ['window_margin_m'] = 2 * dmean
    # rattlers: wall contacts count as constraints (without them the rattler pruning of
    # analysis.coordination removes the whole wall-supported packing)
    co = analysis.coordination(snap, walls=True, min_contacts=2)
    summ['coordination'] = {k: v for k, v in co.items() if k not in ('rattler_mask', 'counts')}
    summ['deposit'] = res.info()
    analysis.write_json(summ, os.path.join(d, 'summary.json'))
    analysis.write_summary_csvs(summ, os.path.join(d, 'summary'))
    snap.to_npz(os.path.join(d, 'snapshot.npz'))
    export.write_vtk(snap, os.path.join(d, 'grains.vtp'))
    export.write_vtk_surfaces(snap, os.path.join(d, 'surfaces.vtp'), resolution=10)
    if summ.get('rdf'):
        plots.plot_rdf(summ['rdf'], os.path.join(d, 'rdf.png'), title='g(r), %s %s' % (key, kind))
    plots.plot_coordination_distribution(co, os.path.join(d, 'coordination.png'),
                                         title='contact numbers, %s %s' % (key, kind))
    z, p = summ['profile']['z'], summ['profile']['phi']
    plots.plot_packing_profile(z, p, os.path.join(d, 'phi_profile.png'), phi_bulk=summ['packing_fraction'],
                               title='packing fraction, %s %s' % (key, kind))
    try:
        dmax = float(np.max(analysis.equivalent_diameter(snap.semi_axes)))
        export.render_png(snap, os.path.join(d, 'side.png'), view='side', color_by='family',
                          title='%s %s: side view' % (key, kind))
        export.render_png(snap, os.path.join(d, 'slice.png'), view='side', color_by='family', slice=dmax,
                          title='%s %s: vertical slice %.1f mm' % (key, kind, dmax / mm))
        export.render_png(snap, os.path.join(d, 'velocity.png'), view='side', color_by='velocity',
                          slice=dmax, title='%s %s: speed in the slice' % (key, kind))
    except Exception as e:  # pictures must not lose the numbers
        print('  render_png failed: %s' % e, flush=True)
    t_all = time.time() - t0
    cost = per_step_cost()
    row = {'case': key, 'kind': kind, 'n_grains': snap.n_grains, 'phi': summ['packing_fraction'],
           'void_ratio': summ['void_ratio'], 'Z': summ['coordination']['Z'],
           'Z_all': summ['coordination']['Z_all'], 'rattlers': summ['coordination']['rattler_fraction'],
           'S_orientation': summ['orientation']['S'], 'height_m': res.layers[-1]['height'] if res.layers else None,
           'steps': res.steps, 'dt_s': res.timings['dt'], 'at_rest': res.atRest,
           'wall_deposit_s': t_dep, 'wall_total_s': t_all, 'step_cost_s': cost}
    print('  -> phi %.4f  e %.4f  Z %.3f  (%d grains, %d steps, %.1f s, %.3g ms/step)'
          % (row['phi'], row['void_ratio'], row['Z'], row['n_grains'], row['steps'], t_dep, 1e3 * cost),
          flush=True)
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--scale', type=float, default=float(os.environ.get('ELLIPACK_MAIN_SCALE', 1.0)))
    ap.add_argument('--out', default='out/main')
    ap.add_argument('--cases', default='a,b')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--no-spheres', action='store_true')
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    t0 = time.time()
    rows = []
    cs = cases(args.scale)
    for key in args.cases.split(','):
        for spheres in ((False,) if args.no_spheres else (False, True)):
            rows.append(run_case(key, cs[key], spheres, args.out, args.seed))
    total = time.time() - t0
    hdr = '| case | grains | kind | phi | void ratio | Z | Z (all) | steps | wall time [s] | ms/step |'
    lines = [hdr, '|' + '---|' * 10]
    for r in rows:
        lines.append('| %s | %d | %s | %.4f | %.4f | %.3f | %.3f | %d | %.1f | %.3f |'
                     % (r['case'], r['n_grains'], r['kind'], r['phi'], r['void_ratio'], r['Z'], r['Z_all'],
                        r['steps'], r['wall_deposit_s'], 1e3 * r['step_cost_s']))
    ratios = {}
    for key in args.cases.split(','):
        e = [r for r in rows if r['case'] == key and r['kind'] == 'ellipsoids']
        s = [r for r in rows if r['case'] == key and r['kind'] == 'spheres']
        if e and s:
            ratios[key] = {'step_cost_ratio': e[0]['step_cost_s'] / s[0]['step_cost_s'],
                           'wall_time_ratio': e[0]['wall_deposit_s'] / s[0]['wall_deposit_s']}
    table = '\n'.join(lines)
    print('\n' + table)
    for k, v in ratios.items():
        print('case %s: per-step cost ellipsoids/spheres %.2f, deposition wall time ratio %.2f'
              % (k, v['step_cost_ratio'], v['wall_time_ratio']))
    print('total wall time %.1f s' % total)
    meta = {'date': time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime()), 'machine': platform.node(),
            'cpus': os.cpu_count(), 'OMP_NUM_THREADS': os.environ.get('OMP_NUM_THREADS'),
            'scale': args.scale, 'seed': args.seed, 'total_wall_s': total,
            'vibration': VIBRATION.__dict__, 'stability': STABILITY.__dict__}
    analysis.write_json({'meta': meta, 'rows': rows, 'ratios': ratios}, os.path.join(args.out, 'results.json'))
    with open(os.path.join(args.out, 'results.md'), 'w') as fh:
        fh.write('# ellipack main job\n\n%s, %s, %d CPUs, scale %g, seed %d, total %.1f s\n\n%s\n\n'
                 % (meta['date'], meta['machine'], meta['cpus'], args.scale, args.seed, total, table))
        for k, v in ratios.items():
            fh.write('* case %s: per-step cost ellipsoids/spheres %.2f, deposition wall-time ratio %.2f\n'
                     % (k, v['step_cost_ratio'], v['wall_time_ratio']))
    return rows


if __name__ == '__main__':
    main()
