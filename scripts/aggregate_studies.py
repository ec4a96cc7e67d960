"""Collect the yade-batch study results (out/studies/<study>/<id>.json) into
out/studies/studies.csv and plot packing fraction against aspect ratio
(out/studies/phi_vs_aspect_ratio.png) and against size ratio
(out/studies/phi_vs_size_ratio.png).

  /usr/bin/python3 scripts/aggregate_studies.py [out/studies]
"""
import csv
import os
import sys

from ellipack import plots
from ellipack.files import collect   # YADE-free: runs anywhere the result files are

outdir = sys.argv[1] if len(sys.argv) > 1 else 'out/studies'
rows = collect(outdir)
if not rows:
    sys.exit('no study results under %s' % outdir)
cols = []
for r in rows:
    cols += [k for k in r if k not in cols]
path = os.path.join(outdir, 'studies.csv')
with open(path, 'w', newline='') as fh:
    w = csv.DictWriter(fh, cols)
    w.writeheader()
    w.writerows(rows)
print('%d rows -> %s' % (len(rows), path))
ar = [r for r in rows if r['study'] == 'aspect_ratio']
if ar:
    # x: longest/shortest axis of the nominal spheroid (for the spheres too: their ellipsoid
    # counterpart); the spheres of a prolate and of an oblate run share x: one series each, so that the
    # line does not zigzag between them; the ratio-1 spheres start both series
    pr = []
    for r in ar:
        x = max(r['ratio'], 1 / r['ratio'])
        if r['kind'] == 'sphere':
            shapes = ['prolate', 'oblate'] if r['ratio'] == 1 else ['prolate' if r['ratio'] > 1 else 'oblate']
            pr += [dict(r, kind='equivalent spheres of %s' % sh, x=x) for sh in shapes]
        else:
            kind = 'prolate' if r['ratio'] > 1 else ('oblate' if r['ratio'] < 1 else 'sphere (ellipsoid code)')
            pr.append(dict(r, kind=kind, x=x))
    plots.plot_phi_vs_aspect_ratio(pr, os.path.join(outdir, 'phi_vs_aspect_ratio.png'), x='x',
                                   title='Packing fraction against aspect ratio')
vr = [r for r in rows if r['study'] == 'volume_ratio']
if vr:
    plots.plot_phi_vs_aspect_ratio(vr, os.path.join(outdir, 'phi_vs_size_ratio.png'), x='sizeRatio',
                                   title='Bidisperse packings: packing fraction against size ratio D/d')
for r in rows:
    print('%-13s %-10s %-24s phi %.4f Z %.3f N %d %.0f s' % (r['study'], r['kind'], r['id'], r['phi'], r['Z'],
                                                           r['n_grains'], r['wall_s']))
