"""Compare two sets of packings statistically: mean ± standard error of each, their
difference unpaired and paired by seed (doc/scale.md §4 was computed with it).

    PYTHONPATH=build/py /usr/bin/python3 scripts/compare_packings.py --a 'out/mpy_s*' --b 'out/serial_s*' --b 'out/pert_s*' \\
        --names mpy,serial [--regions] [--json compare.json]

Each run is a folder holding ``summary.json`` (as ``scripts/mpi_deposit.py`` and
``scripts/sphere_limit.py`` write it: ``phi``, ``Z``, ``Z_all``, ``steps``, …) and, for
``--regions``, ``snapshot.npz``; or a study job's row ``NAME.json`` with its snapshot
``NAME.npz`` beside it (``scripts/study_trends.py``; select the rows by their file names,
e.g. ``'out/trends/inertia/*inertia=2.5*.json'``). A run's seed is its summary's ``seed``,
else the number after ``_s`` at the end of its name. Runs of one set that agree in every figure
are one deterministic run found twice (e.g. the same seed in two result folders): counted
once. ``--a``/``--b`` may be given several times (their runs pooled); folders without a
summary are skipped with a message.

Figures: those of the summaries, and with ``--regions`` the packing fraction of regions
of a box container, from the snapshots (YADE is not needed):
``column`` = grain volume / (floor area × h98), h98 the 98th percentile of the grains'
tops above the floor; ``window`` = the default measurement window
(``ellipack.windows.default_window``: the summaries' ``phi``); ``full_width`` = the slab
between the window's heights across the whole box; ``wall_band`` = that slab without the
window (the grains within the window margin of the walls).

Printed: one line per figure with each set's mean ± SE (n), the unpaired difference
A − B ± SE and, over the seeds both sets have, the paired difference (per seed: A's mean −
B's mean), each in standard errors; ``*`` marks a difference beyond 2 standard errors.
"""
import argparse
import glob
import json
import math
import os
import re

import numpy as np

from ellipack import files
from ellipack.validation import difference, mean_se, paired_difference

SUMMARY_FIGURES = ('phi', 'Z', 'Z_all', 'S', 'steps', 'time', 'n_grains')
REGIONS = ('column', 'window', 'full_width', 'wall_band')


def seed_of(folder, summary):
    s = summary.get('seed')
    if isinstance(s, int) and not isinstance(s, bool):
        return s
    name = os.path.basename(os.path.normpath(folder))
    m = re.search(r'_s(\d+)$', name[:-len('.json')] if name.endswith('.json') else name)
    if m is None:
        raise ValueError('%s: no seed (neither "seed" in summary.json nor _s<N> at the end of the folder name)' % folder)
    return int(m.group(1))


def region_fractions(snap):
    """φ of the regions of a box container (see the module doc)."""
    from ellipack.containers import Box, from_info
    from ellipack.geometry import aabb_half_extents
    from ellipack.windows import default_window, volume_inside_window
    box = from_info(snap.container)
    if not isinstance(box, Box):
        raise ValueError('--regions needs packings in a box container, got %r' % (snap.container,))
    g = snap.gravity_axis
    if g != 2:
        raise ValueError('--regions: gravity along z only, got axis %d' % g)
    lo, hi = np.asarray(box.lo, float), np.asarray(box.hi, float)
    tops = snap.centers[:, 2] + aabb_half_extents(snap.semi_axes, snap.rotations)[:, 2]
    h98 = float(np.percentile(tops, 98)) - lo[2]
    volume = float((4. / 3. * math.pi * snap.semi_axes.prod(axis=1)).sum())
    w = default_window(snap)
    wlo, whi = np.asarray(w.lo, float), np.asarray(w.hi, float)
    flo, fhi = wlo.copy(), whi.copy()
    flo[:2], fhi[:2] = lo[:2], hi[:2]
    v_win, v_full = volume_inside_window(snap, wlo, whi), volume_inside_window(snap, flo, fhi)
    a_win, a_full = float(np.prod(whi - wlo)), float(np.prod(fhi - flo))
    return {'column': volume / (box.area() * h98), 'window': v_win / a_win, 'full_width': v_full / a_full,
            'wall_band': (v_full - v_win) / (a_full - a_win)}


def load_set(patterns, regions):
    """The runs of the folders matching ``patterns``: {seed: [figures, ...]}, and the
    folders skipped or merged (messages)."""
    folders = sorted({f for p in patterns for f in glob.glob(p)
                      if os.path.isdir(f) or (os.path.isfile(f) and f.endswith('.json'))})
    runs, notes = {}, []
    for f in folders:
        if os.path.isdir(f):
            path, snap_path = os.path.join(f, 'summary.json'), os.path.join(f, 'snapshot.npz')
        else:
            path, snap_path = f, f[:-len('.json')] + '.npz'
        if not os.path.isfile(path):
            notes.append('%s: no summary.json, skipped' % f)
            continue
        with open(path) as fh:
            summ = json.load(fh)
        fig = {k: float(summ[k]) for k in SUMMARY_FIGURES
               if isinstance(summ.get(k), (int, float)) and not isinstance(summ.get(k), bool)}
        if 'time' not in fig and 'steps' in fig and isinstance(summ.get('dt'), float):
            fig['time'] = fig['steps'] * summ['dt']           # physical time [s]
        key = tuple(sorted(fig.items()))
        seed = seed_of(f, summ)
        same = [r for r in runs.get(seed, []) if r['_key'] == key]
        if same:
            notes.append('%s: the same figures as %s (one deterministic run), counted once' % (f, same[0]['_folder']))
            continue
        if regions:
            from ellipack.snapshot import Snapshot
            if not os.path.isfile(snap_path):
                raise ValueError('%s: --regions needs %s' % (f, snap_path))
            fig.update(region_fractions(Snapshot.from_npz(snap_path)))
        fig['_key'], fig['_folder'] = key, f
        runs.setdefault(seed, []).append(fig)
    return runs, notes


def compare(a, b, figures):
    """Rows of the comparison of run sets ``a`` and ``b`` ({seed: [figures]})."""
    rows = []
    for q in figures:
        va = [r[q] for rs in a.values() for r in rs if q in r]
        vb = [r[q] for rs in b.values() for r in rs if q in r]
        if not va or not vb:
            continue
        ma, sa, na = mean_se(va)
        mb, sb, nb = mean_se(vb)
        d, sd, _, _ = difference(va, vb)
        pa = {s: [r[q] for r in rs if q in r] for s, rs in a.items()}
        pb = {s: [r[q] for r in rs if q in r] for s, rs in b.items()}
        pd, psd, pn = paired_difference({s: v for s, v in pa.items() if v}, {s: v for s, v in pb.items() if v})
        rows.append({'figure': q, 'a': [ma, sa, na], 'b': [mb, sb, nb], 'difference': [d, sd],
                     'paired': [pd, psd, pn]})
    return rows


def _se_units(d, se):
    return d / se if se > 0 else (0. if d == 0 else math.copysign(math.inf, d))


def table(rows, names):
    digits = {'phi': 4, 'column': 4, 'window': 4, 'full_width': 4, 'wall_band': 4, 'Z': 3, 'Z_all': 3, 'S': 3,
              'steps': 0, 'time': 4, 'n_grains': 1}
    out = ['| figure | %s | %s | %s − %s | paired by seed |' % (names[0], names[1], names[0], names[1]),
           '|---|---|---|---|---|']
    for r in rows:
        k = digits.get(r['figure'], 4)

        def pm(m, s):
            return ('%.*f ± %.*f' % (k, m, k, s)) if np.isfinite(s) else '%.*f' % (k, m)

        def diff(d, s):
            u = _se_units(d, s)
            return '%+.*f ± %.*f (%.1f SE)%s' % (k, d, k, s, u, ' *' if abs(u) > 2 else '')
        out.append('| %s | %s (%d) | %s (%d) | %s | %s (%d seeds) |' % (
            r['figure'], pm(*r['a'][:2]), r['a'][2], pm(*r['b'][:2]), r['b'][2], diff(*r['difference']),
            diff(*r['paired'][:2]), r['paired'][2]))
    return '\n'.join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--a', action='append', required=True, metavar='GLOB', help='folders of set A (repeatable)')
    ap.add_argument('--b', action='append', required=True, metavar='GLOB', help='folders of set B (repeatable)')
    ap.add_argument('--names', default='A,B', help='names of the two sets, comma-separated')
    ap.add_argument('--regions', action='store_true', help='also φ of column, window, full-width slab, wall band')
    ap.add_argument('--json', help='write the rows to this file')
    args = ap.parse_args(argv)
    names = args.names.split(',')
    if len(names) != 2 or not all(names):
        ap.error('--names: two names, comma-separated, got %r' % args.names)
    (a, na), (b, nb) = load_set(args.a, args.regions), load_set(args.b, args.regions)
    for note in na + nb:
        print('note:', note)
    for name, s, pats in ((names[0], a, args.a), (names[1], b, args.b)):
        if not s:
            ap.error('set %s: no run in %s' % (name, ' '.join(pats)))
    rows = compare(a, b, SUMMARY_FIGURES + (REGIONS if args.regions else ()))
    print(table(rows, names))
    if args.json:
        files.write_json({'names': names, 'a': args.a, 'b': args.b, 'rows': rows}, args.json)
    return rows


if __name__ == '__main__':
    main()
