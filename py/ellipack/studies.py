"""Helpers of the yade-batch studies (scripts/study_*.py): run one job, write one row.

A job writes ``<outdir>/<id>.json`` with its parameters and results (packing
fraction, void ratio, coordination, orientation order, grains, steps, wall time);
:func:`collect` reads them all back for ``scripts/aggregate_studies.py``.
"""
import glob
import json
import os
import time

import numpy as np

from . import analysis
from .deposit import deposit

__all__ = ['run_job', 'collect', 'job_id']


def job_id(O=None, default='interactive'):
    """``O.tags['d.id']`` in a yade-batch job, ``default`` otherwise."""
    if O is None:
        from yade.wrapper import Omega
        O = Omega()
    try:
        return O.tags['d.id'] or default
    except Exception:
        return default


def run_job(study, params, mixture, container, targetHeight, layerThickness, outdir, seed=1,
            spheres=False, vibration=None, stability=None, O=None, **kw):
    """Deposit, analyse and write ``<outdir>/<study>/<id>.json``; return the row (dict)."""
    from yade.wrapper import Omega
    O = O or Omega()
    jid = job_id(O)
    t0 = time.time()
    res = deposit(mixture, container, targetHeight, layerThickness, seed=seed, spheres=bool(spheres),
                  vibration=vibration, stability=stability, O=O,
                  progress=lambda s: print('[%s] %s' % (jid, s), flush=True), **kw)
    wall = time.time() - t0
    snap = res.snapshot(O)
    dmean = float(np.mean(analysis.equivalent_diameter(snap.semi_axes)))
    window = analysis.default_window(snap, margin=2 * dmean)
    phi = analysis.packing_fraction(snap, window)
    co = analysis.coordination(snap)   # frictional rattlers: < 2 contacts, walls count (the defaults)
    oo = analysis.orientation_order(snap)
    s = np.sort(snap.semi_axes, axis=1)
    row = dict(params)
    row.update({'study': study, 'id': jid, 'kind': 'sphere' if spheres else 'ellipsoid',
                'aspect_ratio': float(np.mean(s[:, 2] / s[:, 0])), 'phi': phi, 'void_ratio': (1 - phi) / phi,
                'Z': co['Z'], 'Z_all': co['Z_all'], 'rattler_fraction': co['rattler_fraction'],
                'S': oo['S'], 'n_grains': snap.n_grains, 'steps': res.steps, 'at_rest': res.atRest,
                'height_m': res.layers[-1]['height'], 'wall_s': wall, 'window_margin_m': 2 * dmean})
    d = os.path.join(outdir, study)
    os.makedirs(d, exist_ok=True)
    analysis.write_json(row, os.path.join(d, '%s.json' % jid))
    print('[%s] phi %.4f e %.4f Z %.3f (%d grains, %.1f s)' % (jid, phi, row['void_ratio'], row['Z'],
                                                                 snap.n_grains, wall), flush=True)
    return row


def collect(outdir, studies=None):
    """All rows written by :func:`run_job` under ``outdir`` (optionally only ``studies``)."""
    rows = []
    for p in sorted(glob.glob(os.path.join(outdir, '*', '*.json'))):
        with open(p) as fh:
            r = json.load(fh)
        if studies is None or r.get('study') in studies:
            rows.append(r)
    return rows
