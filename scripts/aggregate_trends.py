"""Tables and plots of the issue-10 trend studies (scripts/study_trends.py jobs).

  /usr/bin/python3 scripts/aggregate_trends.py out/trends [--doc doc/results]

Per point (study, α, Γ): mean ± standard error of φ and Z over seeds, the seeds, and
whether any job's window was flagged (validation.window_quality). φ(α): the maxima on
the oblate (α < 1) and prolate (α > 1) sides, as the grid point with the largest mean and,
where both neighbours exist, the vertex of the parabola through the three points in ln α.
Writes <out>/trends.csv, phi_alpha.png, phi_gamma.png (and copies them to --doc).
"""
import argparse
import csv
import glob
import json
import math
import os
import shutil
import sys

import numpy as np


def mean_se(v):
    v = np.asarray(v, float)
    return float(v.mean()), (float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else float('nan'))


def points(rows, study, key):
    by = {}
    for r in rows:
        if r['study'] == study:
            by.setdefault(r[key], []).append(r)
    out = []
    for x in sorted(by):
        rs = by[x]
        pm, pse = mean_se([r['phi'] for r in rs])
        zm, zse = mean_se([r['Z'] for r in rs])
        sm, sse = mean_se([r['steps'] for r in rs])
        tm = mean_se([r['steps'] * r['dt'] for r in rs]) if all('dt' in r for r in rs) else (float('nan'),) * 2
        out.append({'x': x, 'n': len(rs), 'phi': pm, 'phi_se': pse, 'Z': zm, 'Z_se': zse, 'steps': sm, 'steps_se': sse, 'time': tm[0], 'time_se': tm[1],
                    'S': mean_se([r['S'] for r in rs])[0], 'grains': mean_se([r['n_grains'] for r in rs])[0],
                    'cpu_s': mean_se([r['cpu_s'] for r in rs])[0],
                    'seeds': sorted(r['seed'] for r in rs), 'flagged': sum(not r['window_ok'] for r in rs),
                    'at_rest': sum(bool(r['at_rest']) for r in rs), 'commits': sorted({r['commit'] for r in rs})})
    return out


def _err(se):
    """An error bar: none (0) where one seed gives no standard error."""
    return se if math.isfinite(se) else 0.


def gamma_zero_from_alpha(rows):
    """The Γ = 0 point of φ(Γ) is a poured pack: the φ(α) job of the same ratio and seed is
    the same computation (same mixture, box, height, seed; no vibration; one thread, so
    bitwise the same run), so a gamma study without its own Γ = 0 jobs takes those."""
    have = {(r['ratio'], r['seed']) for r in rows if r['study'] == 'gamma' and r['Gamma'] == 0}
    ratios = {r['ratio'] for r in rows if r['study'] == 'gamma'}
    out = []
    for r in rows:
        if r['study'] == 'alpha' and r['ratio'] in ratios and (r['ratio'], r['seed']) not in have:
            out.append(dict(r, study='gamma', Gamma=0.0, id=r['id'] + ' (alpha job)'))
    return out


EXTRA = (('at rest', lambda p: '%d/%d' % (p['at_rest'], p['n'])),
         ('time to rest [s]', lambda p: '%.3f ± %.3f' % (p['time'], p['time_se']) if math.isfinite(p['time']) else '-'))


def markdown(pts, key, extra=()):
    """A markdown table of the points: mean ± standard error over seeds."""
    head = '| %s | seeds | grains | φ | Z | S | steps to rest | CPU s / job |%s' % (key, ''.join(' %s |' % e for e, _ in extra))
    lines = [head, '|' + '---|' * (8 + len(extra))]
    for p in pts:
        lines.append('| %g | %d | %.0f | %.4f ± %.4f | %.3f ± %.3f | %.2f | %.0f ± %.0f | %.0f |%s'
                     % (p['x'], p['n'], p['grains'], p['phi'], p['phi_se'], p['Z'], p['Z_se'], p['S'], p['steps'],
                        p['steps_se'], p['cpu_s'], ''.join(' %s |' % f(p) for _, f in extra)))
    return '\n'.join(lines)


def maximum(pts, side):
    sel = [p for p in pts if (p['x'] < 1 if side == 'oblate' else p['x'] > 1)]
    if not sel:
        return None
    k = int(np.argmax([p['phi'] for p in sel]))
    best = {'alpha_grid': sel[k]['x'], 'phi': sel[k]['phi'], 'phi_se': sel[k]['phi_se']}
    if 0 < k < len(sel) - 1:
        x = np.log([sel[k - 1]['x'], sel[k]['x'], sel[k + 1]['x']])
        y = [sel[k - 1]['phi'], sel[k]['phi'], sel[k + 1]['phi']]
        a, b, _ = np.polyfit(x, y, 2)
        if a < 0:
            best['alpha_parabola'] = float(math.exp(-b / (2 * a)))
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('outdir', nargs='?', default='out/trends')
    ap.add_argument('--doc', default=None, help='also copy the CSV and plots here')
    a = ap.parse_args()
    rows = [json.load(open(p)) for p in sorted(glob.glob(os.path.join(a.outdir, '*', '*.json')))]
    refused = [r for r in rows if r.get('phi') is None]
    for r in refused:
        print('refused (no window): %s %s' % (r['id'], r.get('window_reasons')))
    rows = [r for r in rows if r.get('phi') is not None]
    if not rows:
        sys.exit('no study results under %s' % a.outdir)
    rows += gamma_zero_from_alpha(rows)
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    written = []
    with open(os.path.join(a.outdir, 'trends.csv'), 'w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['study', 'alpha', 'Gamma', 'n_seeds', 'phi_mean', 'phi_se', 'Z_mean', 'Z_se', 'windows_flagged',
                    'at_rest', 'commits'])
        for study, key in (('alpha', 'ratio'), ('gamma', 'Gamma')):   # vibwhy: vibration_why.csv
            if study == 'gamma':
                for ratio in sorted({r['ratio'] for r in rows if r['study'] == 'gamma'}):
                    for p in points([r for r in rows if r['study'] == 'gamma' and r['ratio'] == ratio], study, key):
                        w.writerow([study, ratio, p['x'], p['n'], p['phi'], p['phi_se'], p['Z'], p['Z_se'],
                                    p['flagged'], p['at_rest'], ' '.join(p['commits'])])
            else:
                for p in points(rows, study, key):
                    w.writerow([study, p['x'], '', p['n'], p['phi'], p['phi_se'], p['Z'], p['Z_se'], p['flagged'],
                                p['at_rest'], ' '.join(p['commits'])])
    written.append(os.path.join(a.outdir, 'trends.csv'))
    vw = [r for r in rows if r['study'] == 'vibwhy']
    if vw:
        groups = {}
        for r in vw:
            groups.setdefault((r['Gamma'], r['cycles'], r['damping'], r.get('vib_damping', r['damping']), r['wall_mu']),
                              []).append(r)
        with open(os.path.join(a.outdir, 'vibration_why.csv'), 'w', newline='') as fh:
            w = csv.writer(fh)
            w.writerow(['Gamma', 'cycles', 'damping', 'vib_damping', 'wall_mu', 'n_seeds', 'phi_mean', 'phi_se', 'Z_mean',
                        'Z_se'])
            for k in sorted(groups):
                pm, pse = mean_se([r['phi'] for r in groups[k]])
                zm, zse = mean_se([r['Z'] for r in groups[k]])
                w.writerow(list(k) + [len(groups[k]), pm, pse, zm, zse])
        written.append(os.path.join(a.outdir, 'vibration_why.csv'))
        with open(written[-1]) as fh:
            print(fh.read())
    pa = points(rows, 'alpha', 'ratio')
    if pa:
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
        x = [p['x'] for p in pa]
        ax1.errorbar(x, [p['phi'] for p in pa], yerr=[_err(p['phi_se']) for p in pa], fmt='o-', capsize=3, label='ellipack')
        ax2.errorbar(x, [p['Z'] for p in pa], yerr=[_err(p['Z_se']) for p in pa], fmt='s-', capsize=3, color='C1')
        for ax in (ax1, ax2):
            ax.set_xscale('log')
            ax.set_xticks([0.1, 0.25, 0.5, 1, 2, 4, 7])
            ax.set_xticklabels(['0.1', '0.25', '0.5', '1', '2', '4', '7'])
            ax.set_xlabel('aspect ratio α (polar / equatorial)')
            ax.axvline(1, color='0.8', lw=0.8)
            ax.grid(alpha=0.3, which='both')
        for xm in (0.6, 1.8):
            ax1.axvline(xm, color='C3', ls=':', lw=1)
        ax1.text(0.6, ax1.get_ylim()[0], ' Zhou 2011\n maximum', color='C3', fontsize=7, va='bottom')
        ax1.text(1.8, ax1.get_ylim()[0], ' Zhou 2011\n maximum', color='C3', fontsize=7, va='bottom')
        ax1.set_ylabel('φ (window), mean ± s.e.')
        ax2.set_ylabel('Z (non-rattlers), mean ± s.e.')
        fig.suptitle('Poured spheroids: φ(α) and Z(α)', fontsize=10)
        fig.tight_layout()
        fig.savefig(os.path.join(a.outdir, 'phi_alpha.png'), dpi=120)
        written.append(os.path.join(a.outdir, 'phi_alpha.png'))
        print('phi(alpha) maxima:', json.dumps({s: maximum(pa, s) for s in ('oblate', 'prolate')}))
        print(markdown(pa, 'α', extra=EXTRA))
    gr = [r for r in rows if r['study'] == 'gamma']
    if gr:
        fig, ax = plt.subplots(figsize=(6, 4))
        for k, ratio in enumerate(sorted({r['ratio'] for r in gr})):
            pg = points([r for r in gr if r['ratio'] == ratio], 'gamma', 'Gamma')
            print('phi(Gamma), ratio %g:' % ratio)
            print(markdown(pg, 'Γ', extra=EXTRA))
            ax.errorbar([p['x'] for p in pg], [p['phi'] for p in pg], yerr=[_err(p['phi_se']) for p in pg], fmt='o-',
                        capsize=3, label='spheres' if ratio == 1 else 'prolate %g' % ratio)
        for yv, lab in ((0.636, 'An 2009, total feeding'), (0.663, 'An 2009, batch-wise')):
            ax.axhline(yv, color='0.5', ls=':', lw=1)
            ax.text(0, yv, lab, fontsize=7, va='bottom', color='0.4')
        ax.set_xlabel('Γ (peak acceleration / g)')
        ax.set_ylabel('φ (window), mean ± s.e.')
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(a.outdir, 'phi_gamma.png'), dpi=120)
        written.append(os.path.join(a.outdir, 'phi_gamma.png'))
    with open(os.path.join(a.outdir, 'trends.csv')) as fh:
        print(fh.read())
    if a.doc:
        os.makedirs(a.doc, exist_ok=True)
        for p in written:
            shutil.copy(p, a.doc)


if __name__ == '__main__':
    main()
