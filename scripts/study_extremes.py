"""Extreme grains in a scene, run to rest: 1:20 needles, 20:1 discs, and a two-size
mixture of size ratio 10 (volume ratio 1000), each deposited with the default protocol of
``deposit`` (FrictMat E = 2 MPa, μ = 0.5, damping 0.3, dt = 0.3 × criticalTimeStep, no
vibration). Checks, reported per case (issue 10): grains escaped from the box (0), NaN in
any position, velocity or orientation (0), the largest overlap (penetration depth of a real
interaction) over the smallest semi-axis in the scene (< 5 %), and the contact solver's
counters summed over the whole deposition (solves, not converged, degenerate).

  nice /usr/bin/python3 scripts/study_extremes.py --case needles [--seed 1] [--out out/extremes]
  /usr/bin/python3 scripts/study_extremes.py --table [--out out/extremes]

Sizes (one layer each, ``targetHeight`` < the layer thickness, so that the grain count stays
small; the box is wider than the longest grain):

* ``needles``: Prolate(20), d = 2 mm (length 14.7 mm, thickness 0.74 mm), box 17 × 17 mm;
* ``discs``: Oblate(20), d = 3 mm (diameter 8.1 mm, thickness 0.41 mm), box 33 × 33 mm;
* ``sizes10``: prolate 1.5 grains of d = 1 mm (15 % of the volume) and d = 10 mm (85 %),
  box 26 × 26 mm.
"""
import argparse
import glob
import json
import math
import os
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')
mm = 1e-3


def _cpu():
    """CPU time of this process so far [s] (user + system): a cost figure that a shared host's
    load does not inflate."""
    import resource
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def case(name):
    from ellipack.deposit import Box, Family, Fixed, Mixture, Oblate, Prolate
    if name == 'needles':
        mix = Mixture([Family('needle20', 1.0, Fixed(2 * mm), Prolate(20))])
        side, frac = 17 * mm, 0.4
    elif name == 'discs':
        mix = Mixture([Family('disc20', 1.0, Fixed(3 * mm), Oblate(20))])
        side, frac = 33 * mm, 0.8
    elif name == 'sizes10':
        mix = Mixture([Family('d1_prolate1.5', 0.15, Fixed(1 * mm), Prolate(1.5)),
                       Family('d10_prolate1.5', 0.85, Fixed(10 * mm), Prolate(1.5))])
        side, frac = 26 * mm, 1.0
    else:
        raise ValueError('unknown case %r (needles, discs, sizes10)' % name)
    R = mix.boundingRadius()
    layer = 2.05 * R
    return mix, Box((0, 0, 0), (side, side, 6 * layer)), frac * layer, layer


def diag():
    """Print the state of a settling scene (PyRunner with --diag): kinetic energy, unbalanced
    force, fastest grain, and the deepest contact (bodies, wall or not, the two grains'
    axis alignment |u1·u2| and where along each long axis the contact point lies)."""
    import numpy as np
    from yade import utils
    from yade.wrapper import Omega
    O = Omega()
    vmax, imax = 0., -1
    for b in O.bodies:
        if b is not None and b.dynamic and b.state.vel.norm() > vmax:
            vmax, imax = b.state.vel.norm(), b.id
    deep = None
    for i in O.interactions:
        if i.isReal and (deep is None or i.geom.penetrationDepth > deep.geom.penetrationDepth):
            deep = i
    msg = 'DIAG step %d KE %.3g unb %.3g vmax %.3g (#%d)' % (O.iter, utils.kineticEnergy(), utils.unbalancedForce(),
                                                           vmax, imax)
    if deep is not None:
        b1, b2 = O.bodies[deep.id1], O.bodies[deep.id2]
        parts = []
        for b in (b1, b2):
            if b.dynamic and hasattr(b.shape, 'semiAxes'):
                s = np.array(b.shape.semiAxes)
                k = int(np.argmax(s))
                R = np.array(b.state.ori.toRotationMatrix())
                u = R[:, k]
                x = (np.array(deep.geom.contactPoint) - np.array(b.state.pos)) @ u / s[k]
                parts.append((u, x, b.state.vel.norm(), b.state.angVel.norm()))
        msg += ' | deepest %d-%d pen %.3g m' % (deep.id1, deep.id2, deep.geom.penetrationDepth)
        msg += ' wall' if len(parts) < 2 else ' |u1.u2| %.3f' % abs(parts[0][0] @ parts[1][0])
        msg += ' along-axis %s speeds %s spins %s' % ([round(p[1], 3) for p in parts],
                                                       ['%.3g' % p[2] for p in parts], ['%.3g' % p[3] for p in parts])
    print(msg, flush=True)


def run(name, seed, out, diag_every=0, scale=1.0, young=None):
    import numpy as np
    import ellipack
    from ellipack.deposit import deposit
    from yade.wrapper import Omega
    O = Omega()
    mix, box, target, layer = case(name)
    target *= scale
    wallMaterial = None
    if young:
        from ellipack.deposit import Family, Mixture, grainMaterial
        mix = Mixture([Family(f.name, f.volumeFraction, f.diameter, f.shape, material=grainMaterial(young=young))
                       for f in mix.families])
        wallMaterial = grainMaterial(young=young, label='walls')
    counters = {'nSolves': 0, 'nNotConverged': 0, 'nDegenerate': 0, 'nIterations': 0}
    current = []                        # the Ig2 functors in use (their counters are read when replaced)

    def harvest():
        for f in current:
            for k in counters:
                counters[k] += int(getattr(f, k))
        current.clear()

    def hook(O_, eng):
        """deposit's onEngines hook: sum the replaced functors' counters, add the diagnostics"""
        harvest()
        for e in eng:
            if type(e).__name__ == 'InteractionLoop':
                current.extend(f for f in e.geomDispatcher.functors if hasattr(f, 'nSolves'))
        if diag_every:
            from yade.wrapper import PyRunner
            O_.engines = list(eng[:-1]) + [PyRunner(iterPeriod=diag_every,
                                                    command='import study_extremes; study_extremes.diag()'), eng[-1]]
    t0 = time.time()
    res = deposit(mix, box, target, layer, seed=seed, O=O, wallMaterial=wallMaterial, onEngines=hook, progress=lambda s: print('[%s] %s' % (name, s), flush=True))
    harvest()
    wall = time.time() - t0
    ids = [i for v in res.bodiesByFamily.values() for i in v]
    smallest = min(min(O.bodies[i].shape.semiAxes) for i in ids)
    nan = 0
    escaped = 0
    for i in ids:
        s = O.bodies[i].state
        vals = list(s.pos) + list(s.vel) + list(s.angVel) + [s.ori[k] for k in range(4)]
        if not all(math.isfinite(v) for v in vals):
            nan += 1
        elif not box.contains(s.pos, tol=0.):
            escaped += 1
    pen = [float(i.geom.penetrationDepth) for i in O.interactions if i.isReal]
    row = {'case': name, 'seed': seed, 'n_grains': len(ids), 'escaped': escaped, 'nan': nan,
           'max_overlap_m': max(pen, default=0.), 'smallest_semi_axis_m': smallest,
           'max_overlap_over_smallest_semi_axis': max(pen, default=0.) / smallest,
           'at_rest': res.atRest, 'steps': res.steps, 'dt': O.dt, 'wall_s': wall, 'cpu_s': _cpu(), 'counters': counters,
           'young': young, 'mixture': mix.describe(), 'box': box.info(), 'targetHeight': target, 'layerThickness': layer}
    snap = res.snapshot(O)
    from ellipack import analysis
    try:
        row['phi'] = analysis.packing_fraction(snap)
    except ValueError as e:             # a box a few grains wide may have no interior window
        row['phi'] = None
        row['phi_note'] = str(e)
    os.makedirs(out, exist_ok=True)
    if diag_every:
        diag()
    O.engines = [e for e in O.engines if type(e).__name__ != 'PyRunner']
    O.save(os.path.join(out, '%s_s%d.yade.gz' % (name, seed)))      # the final scene, to look into
    with open(os.path.join(out, '%s_s%d.json' % (name, seed)), 'w') as fh:
        json.dump(row, fh, indent=1)
    print(json.dumps({k: row[k] for k in ('case', 'n_grains', 'escaped', 'nan', 'max_overlap_over_smallest_semi_axis',
                                          'at_rest', 'steps', 'wall_s', 'counters')}), flush=True)
    return row


def table(out):
    rows = [json.load(open(p)) for p in sorted(glob.glob(os.path.join(out, '*.json')))]
    lines = ['| case | seed | grains | escaped | NaN | max overlap / smallest semi-axis | at rest | steps | '
             'solves | not converged | degenerate | wall [s] |', '|---|---|---|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        c = r['counters']
        lines.append('| %s | %d | %d | %d | %d | %.4f | %s | %d | %d | %d | %d | %.0f |'
                     % (r['case'], r['seed'], r['n_grains'], r['escaped'], r['nan'],
                        r['max_overlap_over_smallest_semi_axis'], r['at_rest'], r['steps'], c['nSolves'],
                        c['nNotConverged'], c['nDegenerate'], r['wall_s']))
    return '\n'.join(lines)


if __name__ == '__main__':
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--case', choices=('needles', 'discs', 'sizes10'))
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--out', default='out/extremes')
    ap.add_argument('--table', action='store_true')
    ap.add_argument('--diag', type=int, default=0, help='print the settling state every N steps')
    ap.add_argument('--scale', type=float, default=1.0, help='multiply the grain count')
    ap.add_argument('--young', type=float, default=None, help='Young modulus of grains and walls [Pa] '
                    '(default: deposit\'s FrictMat, 2 MPa)')
    a = ap.parse_args()
    if a.case:
        run(a.case, a.seed, a.out, a.diag, a.scale, a.young)
    if a.table or not a.case:
        print(table(a.out))
