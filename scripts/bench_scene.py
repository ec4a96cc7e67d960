"""Scene-level cost of ellipack's ellipsoids against YADE's spheres (doc/performance.md).

A pouring scene is run for every variant side by side: N grains of equal volume
(equivalent diameter d = 2 mm) placed at random without overlap and with random
orientations in a column above a box of 10 d x 10 d (five ``utils.wall`` planes, as
``deposit`` builds a Box), fall and settle. Every variant has the same material
(E, rho, friction: deposit's defaults), the same damping and the same ``O.dt``
(0.3 x the critical time step of the most demanding variant, the 4:1 prolate);
one thread.

Variants (``--variants``, default all):

* ``spheres``: YADE spheres with YADE's own engine list (Bo1_Sphere_Aabb,
  Ig2_Sphere_Sphere_ScGeom, CundallStrack, collider verletDist = 0.5 r);
* ``spheres-asph``: the same spheres flagged ``aspherical`` with
  ``sphericalBodies=False`` and ``exactAsphericalRot=True``: what YADE itself costs
  for any aspherical body (the floor);
* ``e1:1:1``, ``p2:1``, ``o1:2``, ``p4:1`` with a preset suffix (``-fast``,
  ``-balanced``, ``-exact``): ellipack ellipsoids (sphere-shaped, prolate 2:1,
  oblate 1:2, prolate 4:1) with ``ellipack.engines(accuracy=...)``;
* ``clumps3``: what a YADE user takes instead of a 2:1 prolate: YADE clumps of 3 spheres on the
  axis (``clump3``: a middle sphere of the equatorial radius and two end spheres of the
  spheroid's cross-section radius where they reach its tips, scaled so that the union has the
  spheroid's volume; mass and inertia of that union), YADE's sphere engines with their defaults;
* any of them with a suffix ``@F`` (e.g. ``p2:1-balanced@0.1``): the collider's
  ``verletDist`` set to F x the equivalent radius (the sweep trade, doc/performance.md).

Protocol (short enough for a shared 2-core machine): each shape is poured once for
``--prepare-steps`` steps (Balanced; the spheres with YADE's engines) and the state is
saved; every variant then loads its shape's state (the presets of one shape and both
sphere rows share it: ``configure`` sets the preset or the aspherical flags), runs
``--warmup`` untimed steps and times ``--steps`` steps. ``--repeats`` rounds in fresh
processes, interleaved (round-robin over ``--builds`` and variants), give the median
per step and the ratio to YADE spheres of the same round (median over rounds). The
same window is then counted under ``valgrind --tool=callgrind``: ``--cg-steps`` steps
after the warm-up (``Scene::moveToNextTimeStep`` inclusive, counts zeroed after the
warm-up), per engine and per function. ``--builds name=PYTHONPATH,...`` compares
several builds of ellipack (before/after) on the same saved states. Preset errors:
the p2:1 state is re-solved contact by contact with every preset from each
interaction's previous normal and compared with Exact (depth / Lref, normal angle).
``--rest-seeds`` runs the whole pour until deposit's rest criterion holds (steps to
rest, phi, Z over seeds).

The whole pour (issue 27; ``--pour STEPS``, 80000 there, instead of the windows): every
variant pours from step 0 for STEPS steps from its shape's cloud (CLOUD_GROUPS: the sphere
rows and 1:1:1 share one, the 2:1 prolates and the clumps another, placed without overlap for
both), the same dt and material; ``--chunk`` steps (1000) are timed at a time around
``O.step()`` calls (wall and CPU time of the process), each chunk recorded with the contacts
and interactions per grain. ``--repeats`` rounds (>= 1; 3 or more for the median) in fresh
processes, interleaved over ``--builds`` and variants; per variant the median total and the
median over rounds of the ratio to the same build's YADE spheres of the same round, for the
whole pour and for each of ``--pour-stages`` stages (2: the two halves), and a SHA-1 of the
final state (bitwise the same in every round and build?). ``--markdown`` prints its tables.

    /usr/bin/python3 scripts/bench_scene.py --out bench.json      # doc/performance.md
    /usr/bin/python3 scripts/bench_scene.py --grains 300 --prepare-steps 5000 --steps 200 --variants spheres,p2:1-balanced
    /usr/bin/python3 scripts/bench_scene.py --pour 80000 --repeats 3 --builds before=DIR,after=DIR --out pour.json  # issue 27
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')

from ellipack.protocol import DEFAULT_DAMPING, DEFAULT_DT_SAFETY, GRAVITY  # noqa: E402  (YADE-free: the deposition's)

D_EQ = 2e-3               # equivalent diameter [m]
BOX_WIDTH = 10 * D_EQ     # box cross-section [m]
PHI_COLUMN = 0.2          # packing fraction of the initial column
SHAPES = {'spheres': None, 'spheres-asph': None, 'e1:1:1': 1.0, 'p2:1': 2.0, 'o1:2': 0.5, 'p4:1': 4.0}
PRESETS = ('fast', 'balanced', 'exact')
ALL_VARIANTS = ['spheres', 'spheres-asph', 'clumps3'] + ['%s-%s' % (s, p) for s in ('e1:1:1', 'p2:1', 'o1:2', 'p4:1') for p in PRESETS]
#: the variants of the window measurement (--steps) and of the whole pour (--pour) when --variants is not given
WINDOW_VARIANTS = 'spheres,spheres-asph,e1:1:1-balanced,p2:1-balanced,p2:1-exact,o1:2-balanced,p4:1-balanced'
POUR_VARIANTS = 'spheres,spheres-asph,clumps3,e1:1:1-balanced,p2:1-balanced,p2:1-exact,o1:2-balanced,p4:1-balanced'
#: the goals of issue 27 (wall time of the whole pour x YADE spheres), for the Balanced rows
GOALS = {'e1:1:1': 1.2, 'p2:1': 1.7, 'o1:2': 1.9, 'p4:1': 2.2}
#: 'clumps3' (YADE clumps of 3 spheres along the axis standing in for the 2:1 prolate): its aspect ratio
CLUMP_RATIO = 2.0
#: deposit's final-rest criterion (ellipack.deposit.Stability defaults)
REST = dict(unbalancedForce=0.05, kineticEnergy=1e-4, maxVelocity=5e-3)


def verlet_factor(v):
    """The collider sweep of a variant 'NAME@F': verletDist = F x the equivalent radius (None: the default)."""
    return float(v.split('@', 1)[1]) if '@' in v else None


def split_variant(v):
    """('p2:1', 'balanced') for 'p2:1-balanced', ('spheres', None) for the sphere rows (a suffix
    '@F' sets the collider's verletDist to F x the equivalent radius, see verlet_factor)."""
    if '@' in v:
        f = verlet_factor(v)
        if not (f > 0 and math.isfinite(f)):
            raise ValueError('variant %r: the verletDist factor after @ must be > 0' % v)
        v = v.split('@', 1)[0]
    if v in ('spheres', 'spheres-asph', 'clumps3'):
        return v, None
    shape, _, preset = v.rpartition('-')
    if shape not in SHAPES or preset not in PRESETS:
        raise ValueError('unknown variant %r (known: %s)' % (v, ', '.join(ALL_VARIANTS)))
    return shape, preset


def semi_axes(ratio):
    """Spheroid of equivalent diameter D_EQ (ellipack.geometry.spheroid_semi_axes)."""
    from ellipack.geometry import spheroid_semi_axes
    return spheroid_semi_axes(D_EQ, ratio)


def clump3():
    """The 3-sphere clump of the 2:1 prolate of equivalent diameter D_EQ (body frame, axis x):
    ellipack.multisphere.spheroid_clump with one sphere per side (a middle sphere of the
    equatorial radius, two end spheres of the cross-section radius where they reach the tips:
    exactly the spheroid's length and width), then scaled uniformly so that the union of the
    three spheres has the spheroid's volume (ellipack.multisphere.fit_clump). Returns
    (centres (3, 3), radii (3,)) [m]."""
    from ellipack.multisphere import fit_clump
    c = fit_clump(semi_axes(CLUMP_RATIO), spacing=2.0)   # spacing >= X / r_end (1.5 at 2:1): one sphere per side
    if len(c.radii) != 3 or abs(c.volume_ratio - 1) > 1e-9:
        raise RuntimeError('clump3: expected 3 spheres of the spheroid\'s volume, got %d (volume ratio %r)' % (len(c.radii), c.volume_ratio))
    return c.centers, c.radii


def axial_union_props(xs, radii):
    """Volume, and inertia per unit density about the centroid (axial, transverse), of a union
    of spheres centred on the x axis, symmetric about x = 0 [m^3, m^5]: Gauss-Legendre between
    the breakpoints of the largest cross-section radius a(x) (V = int pi a^2, I_axial =
    int pi a^4 / 2, I_transverse = int pi a^2 (a^2 / 4 + x^2)); exact to round-off."""
    import numpy as np
    xs, r = np.asarray(xs, float), np.asarray(radii, float)
    if abs(np.sum(xs * r ** 3)) > 1e-12 * np.sum(np.abs(xs) * r ** 3 + r ** 4):
        raise ValueError('axial_union_props: the spheres must be symmetric about x = 0')
    bps = set(np.concatenate([xs - r, xs + r]).tolist())
    for i in range(len(r)):
        for j in range(i + 1, len(r)):
            d = xs[j] - xs[i]
            if d != 0:
                bps.add(xs[i] + (d * d + r[i] ** 2 - r[j] ** 2) / (2 * d))
    x0, x1 = (xs - r).min(), (xs + r).max()
    bps = np.array(sorted(b for b in bps if x0 <= b <= x1))
    g, w = np.polynomial.legendre.leggauss(64)
    vol = ia = it = 0.
    for lo, hi in zip(bps[:-1], bps[1:]):
        x = 0.5 * (hi - lo) * g + 0.5 * (lo + hi)
        a2 = np.max(r[None, :] ** 2 - (x[:, None] - xs[None, :]) ** 2, axis=1).clip(0)
        h = 0.5 * (hi - lo)
        vol += h * np.sum(w * math.pi * a2)
        ia += h * np.sum(w * math.pi * a2 * a2 / 2)
        it += h * np.sum(w * math.pi * a2 * (a2 / 4 + x * x))
    return float(vol), float(ia), float(it)


def material():
    from yade.wrapper import FrictMat
    return FrictMat(young=2e6, poisson=0.3, density=2650., frictionAngle=math.atan(0.5), label='grain')


def place(n, ratio, seed):
    """Centres and orientation quaternions (w, x, y, z) of n non-overlapping grains in the
    column above the box (exact overlap test, ellipack.overlap)."""
    import numpy as np
    import ellipack
    from yade.minieigenHP import Quaternion, Vector3
    rng = np.random.default_rng(seed)
    s = semi_axes(ratio if ratio is not None else 1.0)
    rb = max(s)
    vol = 4. / 3 * math.pi * (D_EQ / 2) ** 3
    height = n * vol / (BOX_WIDTH ** 2 * PHI_COLUMN)
    cs, qs = np.zeros((0, 3)), []
    while len(qs) < n:
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        R = np.array(Quaternion(*q).toRotationMatrix())
        half = np.sqrt(((R * np.array(s)) ** 2).sum(axis=1))          # tight box of the grain
        lo = half + 1e-5
        hi = np.array([BOX_WIDTH, BOX_WIDTH, height]) - half - 1e-5
        c = lo + rng.random(3) * (hi - lo)
        near = np.nonzero(np.linalg.norm(cs - c, axis=1) < 2 * rb)[0] if len(cs) else []
        if any(ellipack.overlap(Vector3(*c), Quaternion(*q), Vector3(*s), Vector3(*cs[j]), Quaternion(*qs[j]), Vector3(*s))
               for j in near):
            continue
        cs = np.vstack([cs, c])
        qs.append(q)
    return cs, qs


#: the clouds of the pour: the variants of a group start from the very same poses, placed without overlap
#: for every geometry of the group ('sphere': diameter D_EQ, 'clumps3', a spheroid's ratio; the sphere
#: rows and the 1:1:1 ellipsoids are one geometry). One cloud for all shapes cannot be made at the
#: column's solid fraction 0.2: a pose must then clear the union of a 4:1 needle and a 1:2 disc
#: (place_cloud of every shape stalls at 173 of 200 grains after 400 000 tries); every group is placed
#: with the same seed, column and procedure instead.
CLOUD_GROUPS = {'s1': [1.0], 'p2': [2.0, 'clumps3'], 'o1_2': [0.5], 'p4': [4.0]}


def cloud_group(variant):
    """The cloud (CLOUD_GROUPS) a variant's pour starts from."""
    shape, _ = split_variant(variant)
    if shape.startswith('spheres') or shape == 'e1:1:1':
        return 's1'
    return {'clumps3': 'p2', 'p2:1': 'p2', 'o1:2': 'o1_2', 'p4:1': 'p4'}[shape]


def place_cloud(n, kinds, seed):
    """One cloud for several shapes: centres and orientation quaternions (w, x, y, z) of n
    grains in the column above the box (as :func:`place`) such that no two overlap for ANY of
    the shapes ``kinds`` (CLOUD_GROUPS values) placed at these poses: spheres of diameter D_EQ,
    spheroids of ratio r (exact overlap test, ellipack.overlap), the 3-sphere clump (sphere by
    sphere). Every variant of a pour then starts from the very same poses. Returns (centres
    (n, 3), quaternions (n, 4)) as lists."""
    import numpy as np
    import ellipack
    from yade.minieigenHP import Quaternion, Vector3
    rng = np.random.default_rng(seed)
    kinds = list(dict.fromkeys(kinds))
    cc, cr = clump3() if 'clumps3' in kinds else (None, None)
    reach = []
    for k in kinds:
        reach.append(D_EQ / 2 if k == 'sphere' else float(np.max(np.linalg.norm(cc, axis=1) + cr)) if k == 'clumps3' else max(semi_axes(k)))
    rb = max(reach)
    vol = 4. / 3 * math.pi * (D_EQ / 2) ** 3
    height = n * vol / (BOX_WIDTH ** 2 * PHI_COLUMN)
    cs, qs, Rs = np.zeros((0, 3)), [], []
    tries = 0

    def apart(k, c, q, R, j):
        if k == 'sphere':
            return np.linalg.norm(c - cs[j]) >= D_EQ
        if k == 'clumps3':
            a, b = c + cc @ R.T, cs[j] + cc @ Rs[j].T
            return bool(np.all(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2) >= cr[:, None] + cr[None, :]))
        sa = semi_axes(k)
        return not ellipack.overlap(Vector3(*c), Quaternion(*q), Vector3(*sa), Vector3(*cs[j]), Quaternion(*qs[j]), Vector3(*sa))

    while len(qs) < n:
        tries += 1
        if tries > 2000 * n:
            raise RuntimeError('place_cloud: %d of %d grains placed after %d tries (column %.3g m high for %s): too few grains '
                               'for a column the longest grain fits in' % (len(qs), n, tries, height, kinds))
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        R = np.array(Quaternion(*q).toRotationMatrix())
        half = np.zeros(3)                                               # tight box of the grain, every shape
        for k in kinds:
            if k == 'sphere':
                h = np.full(3, D_EQ / 2)
            elif k == 'clumps3':
                h = np.max(np.abs(cc @ R.T) + cr[:, None], axis=0)
            else:
                h = np.sqrt(((R * np.array(semi_axes(k))) ** 2).sum(axis=1))
            half = np.maximum(half, h)
        lo = half + 1e-5
        hi = np.array([BOX_WIDTH, BOX_WIDTH, height]) - half - 1e-5
        c = lo + rng.random(3) * (hi - lo)   # drawn before the test: one shape's cloud is place()'s, draw for draw
        if np.any(hi < lo):                  # this orientation does not fit into the column
            continue
        near = np.nonzero(np.linalg.norm(cs - c, axis=1) < 2 * rb)[0] if len(cs) else []
        if not all(apart(k, c, q, R, j) for j in near for k in kinds):
            continue
        cs = np.vstack([cs, c])
        qs.append(q)
        Rs.append(R)
    return cs.tolist(), [list(map(float, q)) for q in qs]


def add_clumps(O, cs, qs, mat):
    """The 3-sphere clumps (clump3) at the poses (cs, qs), appended with YADE's
    BodyContainer.appendClumped; each clump's mass and inertia are then set to those of the
    union of its spheres (axial_union_props: the spheroid's mass, its volume being the
    spheroid's) in YADE's principal frame of the clump. Returns the ids of the clumps."""
    import numpy as np
    from yade import utils
    from yade.minieigenHP import Quaternion, Vector3
    cc, cr = clump3()
    vol, ia, it = axial_union_props(cc[:, 0], cr)
    rho = mat.density
    ids = []
    for c, q in zip(cs, qs):
        R = np.array(Quaternion(*q).toRotationMatrix())
        members = [utils.sphere(tuple(np.asarray(c) + R @ m), r, material=mat) for m, r in zip(cc, cr)]
        cid, _ = O.bodies.appendClumped(members)
        st = O.bodies[cid].state
        axial = int(np.argmin([st.inertia[k] for k in range(3)]))   # prolate: the smallest principal moment is the axis
        st.mass = rho * vol
        st.inertia = Vector3(*[rho * (ia if k == axial else it) for k in range(3)])
        ids.append(cid)
    return ids


def build(variant, n, seed, dt, cloud=None):
    """Scene of one variant; returns the ids of the grains."""
    import ellipack
    from yade import O, utils
    from yade.minieigenHP import Quaternion
    from yade.wrapper import (ForceResetter, InsertionSortCollider, InteractionLoop, NewtonIntegrator, Bo1_Sphere_Aabb,
                              Bo1_Wall_Aabb, Ig2_Sphere_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom,
                              Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack)
    shape, preset = split_variant(variant)
    O.reset()
    mat = material()
    O.materials.append(mat)
    for ax in (0, 1):
        O.bodies.append(utils.wall(0, axis=ax, sense=1, material=mat))
        O.bodies.append(utils.wall(BOX_WIDTH, axis=ax, sense=-1, material=mat))
    O.bodies.append(utils.wall(0, axis=2, sense=1, material=mat))
    if cloud is not None:
        cs, qs = cloud['centres'], cloud['orientations']
        if len(cs) != n:
            raise ValueError('the cloud has %d grains, %d asked' % (len(cs), n))
    elif shape == 'clumps3':
        cs, qs = place_cloud(n, CLOUD_GROUPS['p2'], seed)   # the pour's cloud of the 2:1 prolate and its clumps
    else:
        cs, qs = place(n, SHAPES[shape], seed)
    if shape == 'clumps3':
        # YADE's own engines for clumps of spheres: the sphere list with the defaults (CundallStrack's
        # sphericalBodies=True: the members are spheres; exactAsphericalRot=True for the aspherical clumps)
        ids = add_clumps(O, cs, qs, mat)
        O.engines = [ForceResetter(),
                     InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()], label='collider'),
                     InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                                     [Law2_ScGeom_FrictPhys_CundallStrack()], label='interactionLoop'),
                     NewtonIntegrator(gravity=(0, 0, -GRAVITY), damping=DEFAULT_DAMPING, label='newton')]
    elif preset is None:
        ids = [O.bodies.append(utils.sphere(tuple(c), D_EQ / 2, material=mat)) for c in cs]
        asph = shape == 'spheres-asph'
        for i in ids:
            O.bodies[i].aspherical = asph
        O.engines = [ForceResetter(),
                     InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()], label='collider'),
                     InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                                     [Law2_ScGeom_FrictPhys_CundallStrack(sphericalBodies=not asph)], label='interactionLoop'),
                     NewtonIntegrator(gravity=(0, 0, -GRAVITY), damping=DEFAULT_DAMPING, exactAsphericalRot=asph,
                                      label='newton')]
    else:
        s = semi_axes(SHAPES[shape])
        ids = [O.bodies.append(ellipack.ellipsoid(tuple(c), s, orientation=Quaternion(*q), material=mat)) for c, q in zip(cs, qs)]
        O.engines = ellipack.engines(damping=DEFAULT_DAMPING, accuracy=preset)
    if verlet_factor(variant):
        next(e for e in O.engines if e.__class__.__name__ == 'InsertionSortCollider').verletDist = verlet_factor(variant) * D_EQ / 2
    O.dt = dt
    return ids


def common_dt():
    """0.3 x the critical time step of the most demanding variant (the 4:1 prolate)."""
    import ellipack
    from yade import O
    O.reset()
    O.materials.append(material())
    for r in (1.0, 2.0, 0.5, 4.0):
        O.bodies.append(ellipack.ellipsoid((0, 0, 10 * len(O.bodies) * D_EQ), semi_axes(r)))
    dt = DEFAULT_DT_SAFETY * ellipack.criticalTimeStep()
    O.reset()
    return dt


def ig2_functors(O):
    loop = next(e for e in O.engines if e.__class__.__name__ == 'InteractionLoop')
    return [f for f in loop.geomDispatcher.functors if hasattr(f, 'nSolves')]


def rest_state(O, ids, scale):
    """(unbalanced force, kinetic energy / (weight x d), translational kinetic energy / (weight x d),
    largest grain speed [m/s], largest spin [rad/s])."""
    from yade import utils
    st = [O.bodies[i].state for i in ids]
    ket = sum(0.5 * x.mass * x.vel.squaredNorm() for x in st)
    return (utils.unbalancedForce(), utils.kineticEnergy() / scale, ket / scale, max(x.vel.norm() for x in st),
            max(x.angVel.norm() for x in st))


def at_rest(r, translational=False):
    """deposit's final-rest criterion (ellipack.deposit.Stability defaults) on a rest_state:
    unbalanced force, kinetic energy, every grain slower than maxVelocity. With
    ``translational`` the kinetic energy of translation only: YADE spheres (no rolling or
    twisting resistance) can spin in place for ever with a settled packing around them."""
    return r[0] <= REST['unbalancedForce'] and r[2 if translational else 1] <= REST['kineticEnergy'] and r[3] <= REST['maxVelocity']


def first_rest(series, translational=False):
    """First check from which on the rest criterion holds to the end of the series (None: never)."""
    rest = None
    for row in reversed(series):
        if not at_rest(row[1:], translational):
            break
        rest = row[0]
    return rest


def packing(O):
    """phi in deposit's default window and Z (non-rattler backbone, walls counting); NaN for
    a scene of clumps (the snapshot would take their member spheres for grains)."""
    if any(b.isClump for b in O.bodies):
        return float('nan'), float('nan'), float('nan')
    from ellipack import analysis
    from ellipack.scene import snapshotFromScene
    snap = snapshotFromScene(O, container={'kind': 'box', 'lo': [0, 0, 0], 'hi': [BOX_WIDTH, BOX_WIDTH, 1.0]})
    try:
        phi = analysis.packing_fraction(snap)
    except ValueError:
        phi = float('nan')
    z = analysis.coordination(snap)
    return phi, float(z['Z']), float(z['Z_all'])


def run_one(a):
    """One timed run of one variant (fresh process); prints its JSON as the last line."""
    import ellipack  # noqa: F401
    from ellipack.settling import timedSteps   # O.step() windows (O.run's 40 ms wait poll quantises them)
    from yade import O
    ids = build(a.one, a.grains, a.seed, a.dt)
    scale = sum(O.bodies[i].state.mass for i in ids) * 9.81 * D_EQ
    for f in ig2_functors(O):
        f.resetCounters()
    coll = next(e for e in O.engines if e.__class__.__name__ == 'InsertionSortCollider')
    checkpoints = sorted({int(round(w * a.steps)) for w in a.windows})
    seconds, done, saved = 0., 0, {}
    candidates, real, series = [], [], []
    steps = a.until_rest or a.steps
    while done < steps:
        stop = min([steps] + [c for c in checkpoints if c > done] + [(done // a.check + 1) * a.check])
        seconds += timedSteps(O, stop - done)[0]
        done = stop
        if done % a.check == 0:
            candidates.append(len(O.interactions))
            real.append(O.interactions.countReal())
            series.append((done,) + rest_state(O, ids, scale))
            # --until-rest: stop once both criteria have held for a.confirm checks
            if a.until_rest and len(series) > a.confirm and all(at_rest(r[1:], True) and at_rest(r[1:]) for r in series[-a.confirm:]):
                break
        if done in checkpoints and a.save:
            fn = os.path.join(a.save, '%s_%d.yade.gz' % (a.one.replace(':', '_'), done))
            O.save(fn)
            saved[done] = fn
    rest, restT = first_rest(series), first_rest(series, True)
    phi, z, z_all = packing(O)
    f = ig2_functors(O)
    out = {'variant': a.one, 'grains': a.grains, 'steps': a.steps, 'dt': O.dt, 'seconds': seconds,
           'secondsPerStep': seconds / done, 'stepsRun': done, 'restStep': rest, 'restStepTranslational': restT, 'series': series, 'phi': phi, 'Z': z, 'Z_all': z_all,
           'colliderRuns': coll.numAction, 'meanInteractions': sum(candidates) / max(1, len(candidates)),
           'meanReal': sum(real) / max(1, len(real)), 'saved': saved}
    if f:
        out.update({k: sum(getattr(x, k) for x in f) for k in ('nSolves', 'nIterations', 'nNotConverged', 'nSeparated', 'nDegenerate')})
    print(json.dumps(out))


def grain_contacts(O):
    """Distinct pairs of grains (a clump counts once; walls count) with a real interaction."""
    pairs = set()
    for i in O.interactions:
        if not i.isReal:
            continue
        g1, g2 = (O.bodies[k].clumpId if O.bodies[k].isClumpMember else k for k in (i.id1, i.id2))
        pairs.add((min(g1, g2), max(g1, g2)))
    return len(pairs)


def state_sha1(O):
    """SHA-1 of every body's position, orientation, velocity and angular velocity (bit for bit)."""
    import hashlib
    import struct
    h = hashlib.sha1()
    for b in O.bodies:
        st = b.state
        v = [st.pos[k] for k in range(3)] + [st.ori[k] for k in range(4)] + [st.vel[k] for k in range(3)] + [st.angVel[k] for k in range(3)]
        h.update(struct.pack('<i13d', b.id, *[float(x) for x in v]))
    return h.hexdigest()


def run_pour(a):
    """The whole pour of one variant from the shared cloud (fresh process): --steps steps in
    chunks of --chunk steps, each timed around O.step() calls (wall and CPU time of this
    process); prints the JSON of the run as the last line."""
    import ellipack  # noqa: F401
    from ellipack.settling import timedSteps   # O.step() in a loop (O.run(n, True) returns in 40 ms ticks)
    from yade import O
    with open(a.cloud) as fh:
        cloud = json.load(fh)
    ids = build(a.pour_one, a.grains, None, a.dt, cloud=cloud)
    n = len(ids)
    clumps = split_variant(a.pour_one)[0] == 'clumps3'
    for f in ig2_functors(O):
        f.resetCounters()
    coll = next(e for e in O.engines if e.__class__.__name__ == 'InsertionSortCollider')
    chunks, done = [], 0
    while done < a.steps:
        k = min(a.chunk, a.steps - done)
        wall, cpu = timedSteps(O, k)
        done += k
        real = O.interactions.countReal()
        chunks.append({'steps': done, 'wall': wall, 'cpu': cpu, 'realPerGrain': real / n, 'interactionsPerGrain': len(O.interactions) / n,
                       'contactsPerGrain': (grain_contacts(O) if clumps else real) / n})
    phi, z, z_all = packing(O)
    out = {'variant': a.pour_one, 'grains': n, 'bodies': len(O.bodies), 'steps': done, 'chunk': a.chunk, 'dt': O.dt,
           'wall': sum(c['wall'] for c in chunks), 'cpu': sum(c['cpu'] for c in chunks), 'chunks': chunks,
           'phi': phi, 'Z': z, 'Z_all': z_all, 'colliderRuns': coll.numAction, 'stateSha1': state_sha1(O)}
    f = ig2_functors(O)
    if f:
        out.update({k: sum(getattr(x, k) for x in f) for k in ('nSolves', 'nIterations', 'nNotConverged', 'nSeparated', 'nDegenerate')})
    print(json.dumps(out))


def stage_bounds(steps, stages, chunk):
    """(first, last) step of each of ``stages`` stages of a pour of ``steps`` steps, on chunk boundaries."""
    chunks = -(-steps // chunk)
    ends = [min(steps, chunk * (chunks * k // stages)) for k in range(stages + 1)]
    return list(zip(ends[:-1], ends[1:]))


def stage_sum(res, key, lo, hi):
    """Sum of a chunk record over the chunks that end in (lo, hi]."""
    return sum(c[key] for c in res['chunks'] if lo < c['steps'] <= hi)


def pour_main(a, variants, builds, log):
    """The whole pour (--pour STEPS) of every variant from one shared cloud, --repeats rounds
    in fresh processes interleaved over builds and variants; per variant the median total
    and the median over rounds of the ratio to the same build's spheres of the same round
    (whole pour and per stage)."""
    import numpy as np
    import ellipack  # noqa: F401
    dt = common_dt()
    work = a.states or tempfile.mkdtemp(prefix='bench_pour_')
    os.makedirs(work, exist_ok=True)
    clouds = {}
    for g in sorted({cloud_group(v) for v in variants}):
        fn = os.path.join(work, 'cloud_%s_n%d_s%d.json' % (g, a.grains, a.seed))
        if not os.path.exists(fn):
            t = time.perf_counter()
            cs, qs = place_cloud(a.grains, CLOUD_GROUPS[g], a.seed)
            with open(fn, 'w') as fh:
                json.dump({'grains': a.grains, 'seed': a.seed, 'kinds': CLOUD_GROUPS[g], 'centres': cs, 'orientations': qs}, fh)
            log('cloud %s of %d grains (no overlap for %s) in %.0f s: %s' % (g, a.grains, CLOUD_GROUPS[g], time.perf_counter() - t, fn))
        clouds[g] = fn
    cc, cr = clump3()
    vol, ia, it = axial_union_props(cc[:, 0], cr)
    out = {'mode': 'pour', 'grains': a.grains, 'pourSteps': a.pour, 'chunk': a.chunk, 'stages': stage_bounds(a.pour, a.pour_stages, a.chunk),
           'repeats': a.repeats, 'dt': dt, 'seed': a.seed, 'builds': builds, 'variants': variants, 'clouds': clouds, 'cloudGroups': CLOUD_GROUPS,
           'clump3': {'centres': cc.tolist(), 'radii': cr.tolist(), 'volume': vol, 'spheroidVolume': math.pi / 6 * D_EQ ** 3,
                      'inertiaPerDensity': [ia, it, it]},
           'date': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime()), 'cpus': os.cpu_count(), 'loadBefore': os.getloadavg()}
    runs = {(b, v): [] for b, _ in builds for v in variants}
    t0 = time.perf_counter()
    for r in range(a.repeats):
        for b, path in builds:
            for v in variants:
                res = spawn(['--pour-one', v, '--cloud', clouds[cloud_group(v)], '--grains', str(a.grains), '--steps', str(a.pour), '--chunk', str(a.chunk),
                             '--dt', repr(dt)], path)
                runs[(b, v)].append(res)
                log('%-6s %-16s round %d: wall %.2f s, CPU %.2f s (%.4f ms/step), %.2f contacts/grain at the end  [%.0f s so far]' % (
                    b, v, r, res['wall'], res['cpu'], 1e3 * res['wall'] / res['steps'], res['chunks'][-1]['contactsPerGrain'],
                    time.perf_counter() - t0))
    table = {}
    for (b, v), rs in runs.items():
        row = {'wall': float(np.median([x['wall'] for x in rs])), 'cpu': float(np.median([x['cpu'] for x in rs])),
               'wallAll': [x['wall'] for x in rs], 'cpuAll': [x['cpu'] for x in rs],
               'stateSha1': [x['stateSha1'] for x in rs], 'phi': rs[0]['phi'], 'Z': rs[0]['Z'],
               'contactsPerGrainEnd': rs[0]['chunks'][-1]['contactsPerGrain'], 'realPerGrainEnd': rs[0]['chunks'][-1]['realPerGrain'],
               'interactionsPerGrainMean': float(np.mean([c['interactionsPerGrain'] for c in rs[0]['chunks']])),
               # contacts per grain at the end of each stage (the pour is deterministic: round 0 stands for all)
               'contactsPerGrainStage': [[c for c in rs[0]['chunks'] if c['steps'] <= hi][-1]['contactsPerGrain'] for _, hi in out['stages']]}
        row['sameStateEveryRound'] = len(set(row['stateSha1'])) == 1
        row['sameStateAsFirstBuild'] = set(row['stateSha1']) == {x['stateSha1'] for x in runs[(builds[0][0], v)]}
        for name, refv in (('', 'spheres'), ('Clumps3', 'clumps3')):
            ref = runs.get((b, refv))
            if not ref:
                continue
            for key in ('wall', 'cpu'):
                per = [x[key] / s[key] for x, s in zip(rs, ref)]
                row['%sRatio%sPerRound' % (key, name)] = per
                row['%sRatio%s' % (key, name)] = float(np.median(per))
                stages = [[stage_sum(x, key, lo, hi) / stage_sum(s, key, lo, hi) for lo, hi in out['stages']] for x, s in zip(rs, ref)]
                row['%sRatio%sPerStagePerRound' % (key, name)] = stages
                row['%sRatio%sPerStage' % (key, name)] = [float(np.median(col)) for col in zip(*stages)]
        table['%s %s' % (b, v)] = row
    out['table'] = table
    out['seconds'] = time.perf_counter() - t0
    out['loadAfter'] = os.getloadavg()
    write_result(out, runs, a.out)


def configure(O, variant):
    """Turn a loaded state of a variant's shape into the variant: the preset of the
    ellipsoid functors, or the aspherical flags of the sphere rows."""
    shape, preset = split_variant(variant)
    from ellipack.scene import engines as _engines
    if hasattr(_engines, 'parkingCallbacks'):   # a state saved by a build without parking gets it
        for e in O.engines:
            if e.__class__.__name__ == 'InteractionLoop':
                _engines.parkingCallbacks(e)
    if verlet_factor(variant):   # a new sweep from the next step on (the collider runs then)
        coll = next(e for e in O.engines if e.__class__.__name__ == 'InsertionSortCollider')
        coll.verletDist, coll.doSort = verlet_factor(variant) * D_EQ / 2, True
    if preset is not None:
        from ellipack import scene
        if preset not in scene.accuracies():   # 'fast' exists only in builds before its removal
            raise ValueError('variant %s: this build has no accuracy %r (it has %s)' % (variant, preset, scene.accuracies()))
        for f in ig2_functors(O):
            f.accuracy = preset
        return
    if shape == 'clumps3':   # its state is its own (no other variant shares it)
        return
    asph = shape == 'spheres-asph'
    for b in O.bodies:
        if b.shape.__class__.__name__ == 'Sphere':
            b.aspherical = asph
    for e in O.engines:
        if e.__class__.__name__ == 'InteractionLoop':
            for law in e.lawDispatcher.functors:
                law.sphericalBodies = not asph
        elif e.__class__.__name__ == 'NewtonIntegrator':
            e.exactAsphericalRot = asph


def state_shape(variant):
    """The shape whose saved state a variant starts from (the presets of one shape and
    both sphere rows share a state)."""
    shape, _ = split_variant(variant)
    return 'spheres' if shape.startswith('spheres') else shape


def run_prepare(a):
    """Pour one shape for --steps steps (Balanced for ellipsoids) and save the state."""
    import ellipack  # noqa: F401
    from yade import O
    variant = a.prepare if a.prepare in ('spheres', 'clumps3') else a.prepare + '-balanced'
    ids = build(variant, a.grains, a.seed, a.dt)
    scale = sum(O.bodies[i].state.mass for i in ids) * 9.81 * D_EQ
    t = time.perf_counter()
    O.run(a.steps, True)
    seconds = time.perf_counter() - t
    O.save(a.save)
    phi, z, z_all = packing(O)
    print(json.dumps({'shape': a.prepare, 'steps': a.steps, 'seconds': seconds, 'state': a.save, 'rest': rest_state(O, ids, scale),
                      'phi': phi, 'Z': z, 'Z_all': z_all, 'real': O.interactions.countReal(), 'interactions': len(O.interactions)}))


def run_window(a):
    """Load a saved state, make it the variant, run --warmup steps, then time --steps
    steps; prints the JSON of the timed window as the last line."""
    import ellipack  # noqa: F401
    from ellipack.settling import timedSteps
    from yade import O
    O.load(a.load)
    configure(O, a.one)
    O.run(a.warmup, True)
    for f in ig2_functors(O):
        f.resetCounters()
    coll = next(e for e in O.engines if e.__class__.__name__ == 'InsertionSortCollider')
    runs0 = coll.numAction
    seconds, cpu = timedSteps(O, a.steps)
    out = {'variant': a.one, 'steps': a.steps, 'seconds': seconds, 'secondsPerStep': seconds / a.steps,
           'cpuSecondsPerStep': cpu / a.steps, 'colliderRuns': coll.numAction - runs0,
           'interactions': len(O.interactions), 'real': O.interactions.countReal()}
    f = ig2_functors(O)
    if f:
        out.update({k: sum(getattr(x, k) for x in f) for k in ('nSolves', 'nIterations', 'nNotConverged', 'nSeparated', 'nDegenerate')})
    print(json.dumps(out))


def run_steps(a):
    """The callgrind target: for each (state, variant) of --load/--one (comma-separated
    lists), load the state, make it the variant, run --warmup steps, then --cg-steps
    steps between two calls of resetCounters (a function the steps never call; callgrind
    --dump-before it): dumps 2, 4, ... hold exactly the counted windows."""
    import ellipack
    from yade import O
    mark = ellipack.Ig2_Ellipsoid_Ellipsoid_ScGeom()
    for fn, v in zip(a.load.split(','), a.one.split(',')):
        O.load(fn)
        configure(O, v)
        O.run(a.warmup, True)
        mark.resetCounters()    # dump: loading and warm-up (discarded)
        O.run(a.cg_steps, True)
        mark.resetCounters()    # dump: the window


def write_result(out, runs, path):
    """Print the result JSON (with every run) and write it to path if given."""
    out['runs'] = {'%s %s' % k: v for k, v in runs.items()}
    print(json.dumps(out, indent=1))
    if path:
        with open(path, 'w') as fh:
            json.dump(out, fh, indent=1)


def spawn(args, pythonpath=None):
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    if pythonpath:
        env['PYTHONPATH'] = pythonpath
    p = subprocess.run([sys.executable, os.path.abspath(__file__)] + args, stdout=subprocess.PIPE, text=True, env=env, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


#: profile categories: (name, substrings of the inclusive functions summed)
CATEGORIES = [
    ('InteractionLoop', ['yade::InteractionLoop::action()']),
    ('Ig2 ellipsoid functors', ['yade::Ig2_Ellipsoid_Ellipsoid_ScGeom::go(', 'yade::Ig2_Wall_Ellipsoid_ScGeom::go(',
                                'yade::Ig2_Sphere_Ellipsoid_ScGeom::go(', 'yade::Ig2_Box_Ellipsoid_ScGeom::go(',
                                'yade::Ig2_Facet_Ellipsoid_ScGeom::go(',
                                # the wall, sphere, box and facet functors' go() is the template base's
                                'yade::EllipsoidIGeomFunctorOf<']),
    ('  kernel (solver)', ['ellipack::kernel::detail::contactCore<', 'ellipack::kernel::contactSphereSphere<',
                           'ellipack::kernel::detail::polytopeEllipsoid<']),
    ('  prepare in a functor (cache missed)', ['yade::Ellipsoid::prepareLocal(']),
    ('  fill + ScGeom::precompute', ['yade::EllipsoidIGeomFunctor::fill(']),
    ('    ScGeom::precompute (YADE)', ['yade::ScGeom::precompute(']),
    ('Ig2 sphere functors (YADE)', ['yade::Ig2_Sphere_Sphere_ScGeom::go(', 'yade::Ig2_Wall_Sphere_ScGeom::go(']),
    ('Ip2 (YADE)', ['yade::Ip2_FrictMat_FrictMat_FrictPhys::go(']),
    ('Law2 (YADE)', ['yade::Law2_ScGeom_FrictPhys_CundallStrack::go(']),
    ('NewtonIntegrator (YADE)', ['yade::NewtonIntegrator::action()']),
    ('collider (YADE, incl. bound functors)', ['yade::InsertionSortCollider::action()']),
    ('  Bo1_Ellipsoid_Aabb', ['yade::Bo1_Ellipsoid_Aabb::go(']),
    ('EllipsoidBoundGuard', ['yade::EllipsoidBoundGuard::action()']),
    ('  prepare (per-body cache)', ['ellipack::kernel::reorient<']),
    ('ForceResetter (YADE)', ['yade::ForceResetter::action()']),
]


def _annotate(fn, steps):
    ann = subprocess.run(['callgrind_annotate', '--inclusive=yes', '--threshold=99.9', fn], stdout=subprocess.PIPE, text=True,
                         check=True).stdout
    funcs = {}
    for line in ann.splitlines():
        m = re.match(r'^\s*([\d,]+)\s+(?:\(\s*[\d.]+%\)\s+)?(.*)$', line)
        if not m or 'PROGRAM TOTALS' in line:
            continue
        name = m.group(2).split(' [')[0]
        name = name.split(':', 1)[1] if name.startswith(('???:', '/')) or name.split(':', 1)[0].endswith(('.cpp', '.hpp', '.h', '.c', '.S')) else name
        funcs[name] = max(funcs.get(name, 0), int(m.group(1).replace(',', '')))
    total = next(v for k, v in funcs.items() if 'yade::Scene::moveToNextTimeStep' in k)
    # a function counts if its name contains a pattern (templates carry their return type first); thunks are not counted twice
    cats = {c: sum(v for k, v in funcs.items() if not k.startswith('non-virtual thunk') and any(p in k for p in pats)) / steps
            for c, pats in CATEGORIES}
    top = {k: v / steps for k, v in sorted(funcs.items(), key=lambda kv: -kv[1])[:40]}
    return {'IrPerStep': total / steps, 'categories': cats, 'top': top}


def callgrind(states, variants, steps, warmup, outdir, tag, pythonpath=None):
    """Instructions of `steps` steps of each variant from its saved state after `warmup`
    steps (Scene::moveToNextTimeStep, inclusive), all in one valgrind process: per step,
    per profile category and the functions with the largest inclusive counts."""
    base = os.path.join(outdir, tag.replace(':', '_') + '.cg')
    cmd = ['valgrind', '--tool=callgrind', '--callgrind-out-file=' + base, '--toggle-collect=yade::Scene::moveToNextTimeStep*',
           '--dump-before=yade::EllipsoidIGeomFunctor::resetCounters*', sys.executable, os.path.abspath(__file__), '--load', ','.join(states),
           '--one', ','.join(variants), '--cg', '--cg-steps', str(steps), '--warmup', str(warmup)]
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    if pythonpath:
        env['PYTHONPATH'] = pythonpath
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True, env=env)
    return {v: _annotate('%s.%d' % (base, 2 * (k + 1)), steps) for k, v in enumerate(variants)}


def preset_errors(states):
    """Depth and normal error of each preset against Exact, contact by contact, from each
    real ellipsoid-ellipsoid interaction's previous normal (its warm start in the scene)."""
    import numpy as np
    import ellipack
    from yade import O
    from ellipack import scene
    out = {p: {'depth': [], 'angle': [], 'iterations': [], 'capped': 0} for p in PRESETS if p in scene.accuracies()}
    for fn in states:
        O.load(fn)
        for i in O.interactions:
            if not i.isReal:
                continue
            b1, b2 = O.bodies[i.id1], O.bodies[i.id2]
            if b1.shape.__class__.__name__ != 'Ellipsoid' or b2.shape.__class__.__name__ != 'Ellipsoid':
                continue
            args = (b1.state.pos, b1.state.ori, b1.shape.semiAxes, b2.state.pos, b2.state.ori, b2.shape.semiAxes)
            warm = i.geom.normal
            lref = min(min(b1.shape.semiAxes), min(b2.shape.semiAxes))
            ref = ellipack.contact(*args, accuracy='exact', warmNormal=warm)
            for p in out:
                r = ellipack.contact(*args, accuracy=p, warmNormal=warm)
                out[p]['depth'].append(abs(r['distance'] - ref['distance']) / lref)
                c = max(-1., min(1., sum(r['normal'][k] * ref['normal'][k] for k in range(3))))
                out[p]['angle'].append(math.acos(c))
                out[p]['iterations'].append(r['iterations'])
                out[p]['capped'] += r['status'] == 'iterationCap'
    res = {}
    for p, v in out.items():
        d, g = np.array(v['depth']), np.array(v['angle'])
        res[p] = {'contacts': len(d), 'depthMedian': float(np.median(d)) if len(d) else None,
                  'depthMax': float(d.max()) if len(d) else None, 'angleMedian': float(np.median(g)) if len(d) else None,
                  'angleMax': float(g.max()) if len(d) else None, 'meanIterations': float(np.mean(v['iterations'])) if len(d) else None,
                  'iterationCap': v['capped']}
    return res


def summary(rows, key):
    import numpy as np
    v = np.array([r[key] for r in rows if r.get(key) is not None], float)
    if len(v) == 0:
        return None
    return {'mean': float(v.mean()), 'se': float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else None, 'n': int(len(v)),
            'all': v.tolist(), 'missing': len(rows) - len(v)}


def goal_cell(variant, ratio, clumps=None):
    """The issue-27 goal of a row and whether the wall ratio meets it ('–' for rows without one)."""
    shape, preset = split_variant(variant)
    if preset != 'balanced' or shape not in GOALS:
        return '–'
    g = GOALS[shape]
    cell = '≤ %.1f: %s' % (g, 'met' if ratio is not None and ratio <= g else 'not met')
    if shape == 'p2:1' and clumps is not None:
        cell += ' (%.2f × clumps3; ≤ 0.8 asked)' % clumps
    return cell


def markdown_pour(out):
    """The current table of doc/performance.md from a --pour result JSON, and the stages."""
    t = out['table']
    builds = [b for b, _ in out['builds']]
    variants = out['variants']
    pre = (lambda b: '%s: ' % b) if len(builds) > 1 else (lambda b: '')
    f2 = lambda x: '%.2f' % x if x is not None else '–'  # noqa: E731
    lines = ['Whole pour of %d grains, %d steps (dt %.3g s, chunks of %d steps timed around O.step()) from the cloud of each shape, '
             'wall and CPU time against YADE spheres of the same build and round (median over %d rounds, interleaved in fresh '
             'processes):' % (out['grains'], out['pourSteps'], out['dt'], out['chunk'], out['repeats']), '']
    head = ['variant']
    for b in builds:
        head += [pre(b) + 'wall × spheres', pre(b) + 'CPU × spheres']
    head += ['goal (issue 27, wall)']
    lines += ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    last = builds[-1]
    for v in variants:
        row = [v]
        for b in builds:
            r = t['%s %s' % (b, v)]
            row += [f2(r.get('wallRatio')), f2(r.get('cpuRatio'))]
        r = t['%s %s' % (last, v)]
        row.append(goal_cell(v, r.get('wallRatio'), r.get('wallRatioClumps3')))
        lines.append('| ' + ' | '.join(row) + ' |')
    lines.append('')
    stages = out['stages']
    sname = ['steps %d–%d' % (lo, hi) for lo, hi in stages]
    head = ['variant', 'wall [s] (median)', 'CPU [s] (median)', 'wall / step [ms]'] + ['wall × spheres, ' + x for x in sname] + \
        ['contacts / grain at %d' % hi for _, hi in stages] + ['interactions / grain (mean)', 'end state: same every round' +
                                                              (', same as %s' % builds[0] if len(builds) > 1 else '')]
    lines += ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for b in builds:
        for v in variants:
            r = t['%s %s' % (b, v)]
            st = r.get('wallRatioPerStage') or [None] * len(stages)
            same = ('yes' if r['sameStateEveryRound'] else 'no') + ((', yes' if r['sameStateAsFirstBuild'] else ', no') if len(builds) > 1 else '')
            lines.append('| ' + ' | '.join([pre(b) + v, '%.2f' % r['wall'], '%.2f' % r['cpu'], '%.4f' % (1e3 * r['wall'] / out['pourSteps'])] +
                                           [f2(x) for x in st] + ['%.2f' % x for x in r['contactsPerGrainStage']] +
                                           ['%.2f' % r['interactionsPerGrainMean'], same]) + ' |')
    lines.append('')
    return '\n'.join(lines)


def markdown(out):
    """The tables of doc/performance.md from a result JSON (--markdown FILE)."""
    if out.get('mode') == 'pour':
        return markdown_pour(out)
    t = out['table']
    builds = [b for b, _ in out['builds']]
    variants = []
    for k in t:
        v = k.split(' ', 1)[1]
        if v not in variants:
            variants.append(v)
    n = out['grains']
    head = ['variant', 'real contacts / grain']
    for b in builds:
        head += ['%s: Ir/step' % b, '%s: Ir vs spheres' % b, '%s: wall vs spheres (median of %d)' % (b, out['repeats'])]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for v in variants:
        row = [v, '%.2f' % (t['%s %s' % (builds[-1], v)].get('real', float('nan')) / n)]
        for b in builds:
            r = t.get('%s %s' % (b, v), {})
            cg = r.get('callgrind', {})
            row += ['%.3g M' % (cg['IrPerStep'] / 1e6) if cg else '–', '%.2f' % cg['ratio'] if 'ratio' in cg else '–',
                    '%.2f' % r['ratio'] if 'ratio' in r else '–']
        lines.append('| ' + ' | '.join(row) + ' |')
    lines.append('')
    cats = None
    for v in variants:
        cg = t['%s %s' % (builds[-1], v)].get('callgrind')
        if cg:
            cats = list(cg['categories'])
            break
    if cats:
        head = ['instructions per grain-step (%s)' % builds[-1]] + variants
        lines += ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
        for c in cats:
            lines.append('| ' + ' | '.join([c.replace('  ', '&nbsp;&nbsp;')] + ['%.0f' % (t['%s %s' % (builds[-1], v)]['callgrind']['categories'][c] / n)
                                                                             for v in variants]) + ' |')
        lines.append('| ' + ' | '.join(['whole step'] + ['%.0f' % (t['%s %s' % (builds[-1], v)]['callgrind']['IrPerStep'] / n) for v in variants]) + ' |')
        lines.append('')
    head = ['solver counters per step (timed window)'] + ['%s %s' % (b, v) for b in builds for v in variants if 'nSolves' in t.get('%s %s' % (b, v), {})
                                                          and t['%s %s' % (b, v)]['nSolves'] is not None]
    keys = [k for k in head[1:]]
    if keys:
        lines += ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
        for c in ('nSolves', 'nSeparated', 'nIterations', 'nNotConverged'):
            lines.append('| ' + ' | '.join([c] + ['%.0f' % (t[k][c] / out['steps']) for k in keys]) + ' |')
        lines.append('')
    return '\n'.join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--grains', type=int, default=1000)
    ap.add_argument('--prepare-steps', type=int, default=20000, help='steps of the pour that makes each shape\'s saved state')
    ap.add_argument('--steps', type=int, default=1000, help='timed steps of a window (from the saved state)')
    ap.add_argument('--warmup', type=int, default=20, help='untimed steps after loading, before a window')
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--variants', default=None, help='comma-separated (default: %s; with --pour: %s)' % (WINDOW_VARIANTS, POUR_VARIANTS))
    ap.add_argument('--pour', type=int, default=0, metavar='STEPS',
                    help='measure the whole pour instead: STEPS steps of every variant from step 0, from its shape\'s cloud (issue 27: 80000)')
    ap.add_argument('--chunk', type=int, default=1000, help='steps of a timed chunk of the pour')
    ap.add_argument('--pour-stages', type=int, default=2, help='stages of the pour with their own ratio (2: first and second half)')
    ap.add_argument('--builds', default='',
                    help='name=PYTHONPATH,... of the builds compared in the same sitting (default: the current PYTHONPATH, named "this")')
    ap.add_argument('--states', default=None, help='folder of saved states to reuse (made there if missing)')
    ap.add_argument('--cg-steps', type=int, default=20)
    ap.add_argument('--no-callgrind', action='store_true')
    ap.add_argument('--rest-seeds', type=int, default=0, help='steps-to-rest study: seeds per variant (0: none)')
    ap.add_argument('--rest-variants', default='spheres,e1:1:1-balanced,p2:1-balanced,o1:2-balanced,p4:1-balanced')
    ap.add_argument('--rest-cap', type=int, default=300000, help='largest number of steps of a steps-to-rest run')
    ap.add_argument('--check', type=int, default=1000, help='steps between rest checks (steps-to-rest study)')
    ap.add_argument('--out', default=None, help='JSON file for all results')
    ap.add_argument('--one', help=argparse.SUPPRESS)
    ap.add_argument('--dt', type=float, help=argparse.SUPPRESS)
    ap.add_argument('--save', help=argparse.SUPPRESS)
    ap.add_argument('--load', help=argparse.SUPPRESS)
    ap.add_argument('--pour-one', help=argparse.SUPPRESS)
    ap.add_argument('--cloud', help=argparse.SUPPRESS)
    ap.add_argument('--prepare', help=argparse.SUPPRESS)
    ap.add_argument('--cg', action='store_true', help=argparse.SUPPRESS)
    ap.add_argument('--windows', default='2', help=argparse.SUPPRESS)
    ap.add_argument('--until-rest', type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument('--confirm', type=int, default=3, help=argparse.SUPPRESS)
    ap.add_argument('--errors', nargs='*', help=argparse.SUPPRESS)
    ap.add_argument('--markdown', help='print the tables of doc/performance.md from a result JSON and exit')
    a = ap.parse_args()
    if a.markdown:
        with open(a.markdown) as fh:
            print(markdown(json.load(fh)))
        return
    a.windows = [float(w) for w in a.windows.split(',')]
    if a.prepare:
        return run_prepare(a)
    if a.load and a.one:
        return run_steps(a) if a.cg else run_window(a)
    if a.pour_one:
        return run_pour(a)
    if a.one:
        return run_one(a)
    if a.errors is not None:
        print(json.dumps(preset_errors(a.errors)))
        return
    if a.variants is None:
        a.variants = POUR_VARIANTS if a.pour else WINDOW_VARIANTS
    variants = [v.strip() for v in a.variants.split(',') if v.strip()]
    rest_variants = [v.strip() for v in a.rest_variants.split(',') if v.strip()] if a.rest_seeds else []
    for v in variants + rest_variants:
        split_variant(v)
    builds = [tuple(b.split('=', 1)) for b in a.builds.split(',') if b] or [('this', os.environ.get('PYTHONPATH'))]
    if a.pour:
        if a.pour < 0 or a.chunk <= 0 or not 1 <= a.pour_stages <= a.pour // a.chunk or a.repeats < 1:
            raise ValueError('--pour %d: needs --chunk > 0, 1 <= --pour-stages <= pour / chunk and --repeats >= 1' % a.pour)
        return pour_main(a, variants, builds, lambda *x: print(*x, file=sys.stderr, flush=True))
    import numpy as np
    import ellipack  # noqa: F401
    dt = common_dt()
    work = tempfile.mkdtemp(prefix='bench_scene_')
    states_dir = a.states or work
    os.makedirs(states_dir, exist_ok=True)
    log = lambda *x: print(*x, file=sys.stderr, flush=True)  # noqa: E731
    out = {'grains': a.grains, 'prepareSteps': a.prepare_steps, 'steps': a.steps, 'warmup': a.warmup, 'repeats': a.repeats, 'dt': dt, 'seed': a.seed,
           'cgSteps': a.cg_steps, 'builds': builds, 'date': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime()), 'cpus': os.cpu_count(),
           'loadBefore': os.getloadavg()}
    # 1. one saved state per shape: the pour of --prepare-steps steps (first build, Balanced)
    states, prepared = {}, {}
    for shape in sorted({state_shape(v) for v in variants}):
        fn = os.path.join(states_dir, 'state_%s_n%d_s%d_p%d.yade.gz' % (shape.replace(':', '_'), a.grains, a.seed, a.prepare_steps))
        if not os.path.exists(fn):
            prepared[shape] = spawn(['--prepare', shape, '--grains', str(a.grains), '--seed', str(a.seed), '--steps', str(a.prepare_steps),
                                     '--dt', repr(dt), '--save', fn], builds[0][1])
            log('state %-8s %d steps in %.0f s: phi %.4f, Z %.3f, %d real contacts' % (
                shape, a.prepare_steps, prepared[shape]['seconds'], prepared[shape]['phi'], prepared[shape]['Z'], prepared[shape]['real']))
        states[shape] = fn
    out['states'], out['prepared'] = states, prepared
    # 2. timed windows, interleaved (round-robin over builds and variants)
    runs = {(b, v): [] for b, _ in builds for v in variants}
    for r in range(a.repeats):
        for b, path in builds:
            for v in variants:
                res = spawn(['--load', states[state_shape(v)], '--one', v, '--steps', str(a.steps), '--warmup', str(a.warmup)], path)
                runs[(b, v)].append(res)
                log('%-6s %-16s round %d: %.4f ms/step' % (b, v, r, 1e3 * res['secondsPerStep']))
    ref = (builds[-1][0], 'spheres')   # the same-round spheres of the last build: YADE's code, the same in every build
    table = {}
    for (b, v), rs in runs.items():
        if not rs:
            continue
        row = {k: rs[0].get(k) for k in ('interactions', 'real', 'colliderRuns', 'nSolves', 'nIterations', 'nNotConverged', 'nSeparated')}
        row['secondsPerStep'] = float(np.median([x['secondsPerStep'] for x in rs]))
        row['all'] = [x['secondsPerStep'] for x in rs]
        if ref in runs:
            row['ratioPerRound'] = [x['secondsPerStep'] / s['secondsPerStep'] for x, s in zip(rs, runs[ref])]
            row['ratio'] = float(np.median(row['ratioPerRound']))
        table['%s %s' % (b, v)] = row
    out['table'] = table
    # 3. instruction counts of the same steps
    if not a.no_callgrind:
        for b, path in builds:
            cg = callgrind([states[state_shape(v)] for v in variants], variants, a.cg_steps, a.warmup, work, b, path)
            for v in variants:
                key = '%s %s' % (b, v)
                table.setdefault(key, {})['callgrind'] = cg[v]
                log('%-6s %-16s %.4e Ir/step' % (b, v, cg[v]['IrPerStep']))
        sref = '%s spheres' % builds[-1][0]
        if sref in table:
            for row in table.values():
                if 'callgrind' in row:
                    row['callgrind']['ratio'] = row['callgrind']['IrPerStep'] / table[sref]['callgrind']['IrPerStep']
    # 4. errors of each preset in the prolate scene, contact by contact against Exact
    if 'p2:1' in states:
        out['presetErrors'] = spawn(['--errors', states['p2:1']], builds[-1][1])
    # 5. steps to rest over seeds (the whole pour, --rest-cap steps at most)
    if rest_variants:
        rest = {}
        common = ['--grains', str(a.grains), '--check', str(a.check), '--dt', repr(dt)]
        for seed in range(1, a.rest_seeds + 1):
            for v in rest_variants:
                res = spawn(['--one', v, '--steps', str(a.rest_cap), '--until-rest', str(a.rest_cap), '--seed', str(seed)] + common, builds[-1][1])
                res.pop('series', None)
                rest.setdefault(v, []).append(res)
                log('rest %-16s seed %d: %s steps (translation %s), phi %.4f, Z %.3f' % (v, seed, res['restStep'], res['restStepTranslational'],
                                                                                       res['phi'], res['Z']))
        out['rest'] = {v: {'restStep': summary(rs, 'restStep'), 'restStepTranslational': summary(rs, 'restStepTranslational'),
                           'phi': summary(rs, 'phi'), 'Z': summary(rs, 'Z'), 'cap': a.rest_cap} for v, rs in rest.items()}
    out['loadAfter'] = os.getloadavg()
    write_result(out, runs, a.out)


if __name__ == '__main__':
    main()
