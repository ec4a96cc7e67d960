"""Deposition of ellipsoids under YADE's MPI domain decomposition (``yade.mpy``).

Run the same script on every rank::

    mpiexec -n 3 yade -n -x scripts/mpi_deposit.py        # as root add: --allow-run-as-root
    # (or OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1); more ranks than
    # cores: --oversubscribe

Rank 0 (mpy's *master*) holds the container; ranks 1 … n-1 each own a column of grains
(``Body.subdomain``). The protocol is that of :func:`ellipack.deposit.deposit` (same
grains for the same seed, same placement, stability criterion, vibration); what changes:

* every settling stage (a layer, the final vibration, the final relaxation) is one mpy
  session: the master builds the scene, assigns grains to workers by columns
  (:func:`columns`), ``mpy.mpirun`` splits it (the scene is broadcast; every rank must
  have imported ``ellipack`` before, or it cannot deserialise an Ellipsoid), the ranks
  run in chunks of ``Stability.checkEvery`` steps and check the criterion with
  collective sums over *owned* bodies (:func:`stability_sums`: a subdomain also holds
  copies of its neighbours' grains), and ``mpy.mergeScene`` brings everything back to
  the master, where the next layer is placed;
* the :class:`EllipsoidBoundGuard` and the :class:`VibrationEngine` run after
  NewtonIntegrator (:func:`mpi_engines`): mpy decides at the end of each step, after
  NewtonIntegrator, whether the subdomains collide together; a guard running before
  the collider would make one subdomain's collider run alone. The vibration engine sets
  the walls' positions from the closed form on every rank (workers do not integrate the
  master's walls).

Bodies travel between ranks as whole serialised Body objects (shape, state, material,
interactions): at the split, when mirror copies are imported after a collision
detection, when ``REALLOCATE_FREQUENCY`` > 0 migrates grains between subdomains, and at
the merge; every time step only positions and velocities of the copies are sent
(``SEND_SHAPES`` is not used by that path: rigid shapes do not change). doc/scale.md
has the measured comparison with serial runs and the commands.
"""
from __future__ import annotations

import math
import time

import numpy as np

__all__ = ['deposit', 'run', 'Session', 'grain_extent', 'columns', 'stripes', 'mpi_engines', 'stability_sums',
           'rank', 'size', 'MpiDepositResult']


def _mpy():
    from yade import mpy
    return mpy


def rank():
    """This process's MPI rank (0: master)."""
    return _mpy().rank


def size():
    """Number of MPI processes (master + workers)."""
    return _mpy().numThreads


def _omega():
    # the Omega object mpy keeps its flags on (splitted, splittedOnce, subD)
    return _mpy().O


def columns(positions, nWorkers, lo, hi):
    """Subdomain (1 … nWorkers) of each grain: vertical columns of equal grain counts.

    The workers are arranged in px × py columns (px·py = nWorkers, px/py closest to the
    aspect ratio of the horizontal extent [lo, hi]; on a tie the fewest slabs along x, so
    2 workers in a square box get px = 1, py = 2: two columns side by side along y);
    grains are split by quantiles of x into px slabs, then each slab by quantiles of y.
    Grains fall mostly vertically, so the columns keep their grains while a layer settles.
    """
    pos = np.asarray(positions, dtype=float).reshape(-1, 3)
    if not isinstance(nWorkers, (int, np.integer)) or nWorkers < 1:
        raise ValueError('nWorkers must be an int >= 1, got %r' % (nWorkers,))
    Lx, Ly = float(hi[0] - lo[0]), float(hi[1] - lo[1])
    best = None
    for px in range(1, nWorkers + 1):
        if nWorkers % px:
            continue
        py = nWorkers // px
        score = abs(math.log((Lx / px) / (Ly / py)))
        if best is None or score < best[0]:
            best = (score, px, py)
    _, px, py = best
    sub = np.zeros(len(pos), dtype=int)
    order = np.argsort(pos[:, 0], kind='stable')
    for ix, slab in enumerate(np.array_split(order, px)):
        yorder = slab[np.argsort(pos[slab, 1], kind='stable')]
        for iy, cell in enumerate(np.array_split(yorder, py)):
            sub[cell] = 1 + ix * py + iy
    return sub


def stripes(positions, nWorkers, lo, hi, nStripes=4):
    """Subdomain of each grain: ``nStripes`` × nWorkers stripes along x, dealt to the
    workers in turn, so that every subdomain spans the whole box. A deliberately poor
    split: with ``reallocate`` > 0 mpy's median filter migrates the grains lying beyond
    the median plane between two subdomains' centres to the other one (whole bodies, with
    their shapes) at the first collision detection."""
    pos = np.asarray(positions, dtype=float).reshape(-1, 3)
    w = (float(hi[0]) - float(lo[0])) / (nStripes * nWorkers)
    k = np.clip(((pos[:, 0] - float(lo[0])) / w).astype(int), 0, nStripes * nWorkers - 1)
    return 1 + k % nWorkers


def mpi_engines(engines):
    """The serial engine list rearranged for mpy: EllipsoidBoundGuard and VibrationEngine
    moved after NewtonIntegrator (see the module doc)."""
    from yade.wrapper import NewtonIntegrator
    import ellipack
    late = [e for e in engines if isinstance(e, (ellipack.EllipsoidBoundGuard, ellipack.VibrationEngine))]
    rest = [e for e in engines if all(e is not x for x in late)]
    k = [i for i, e in enumerate(rest) if isinstance(e, NewtonIntegrator)]
    if len(k) != 1:
        raise ValueError('mpi_engines needs exactly one NewtonIntegrator, found %d' % len(k))
    return rest[:k[0] + 1] + late + rest[k[0] + 1:]


def stability_sums(O, gravity):
    """This rank's share of the stability figures, over the grains it owns
    (``b.subdomain == rank``) and the interactions it is the one to count (the larger
    owner rank of the two bodies: a pair across two subdomains is computed in both).
    Returns a float array [Σ|F+mg|, n dynamic, Σ|Fn+Fs|, n real interactions, kinetic
    energy, max speed, n owned grains]; summed over the ranks (max speed: the maximum)
    they give what ``utils.unbalancedForce()``, ``utils.kineticEnergy()`` and the largest
    grain speed give for the whole scene in a serial run."""
    from yade.minieigenHP import Vector3
    r = O._sceneObj.subdomain
    g = Vector3(*gravity)
    sumF = nDyn = ek = vmax = 0.
    owner = {}
    for b in O.bodies:
        if b is None:
            continue
        owner[b.id] = b.subdomain
        if b.isSubdomain or b.subdomain != r or not b.dynamic:
            continue
        st = b.state
        sumF += (O.forces.f(b.id) + g * st.mass).norm()
        nDyn += 1
        v = st.vel
        w = st.ori.conjugate() * st.angVel          # body frame: inertia is diagonal there
        I = st.inertia
        ek += 0.5 * (st.mass * v.squaredNorm() + I[0] * w[0] ** 2 + I[1] * w[1] ** 2 + I[2] * w[2] ** 2)
        vmax = max(vmax, v.norm())
    sumFc = nI = 0.
    for i in O.interactions:
        if i.isReal and max(owner.get(i.id1, -1), owner.get(i.id2, -1)) == r:
            sumFc += (i.phys.normalForce + i.phys.shearForce).norm()
            nI += 1
    return np.array([sumF, nDyn, sumFc, nI, ek, vmax, nDyn])


class MpiDepositResult:
    """What :func:`deposit` returns on the workers (the DepositResult is the master's):
    the rank and its wall time."""

    def __init__(self, rank, timings):
        self.rank, self.timings = rank, timings


def __getattr__(name):
    # Session and run live in ellipack.mpisession (which imports the helpers above):
    # loaded on first use, so that either module can be imported first
    if name in ('Session', 'run', 'grain_extent', '_configure'):
        from . import mpisession
        return getattr(mpisession, name)
    raise AttributeError('module %r has no attribute %r' % (__name__, name))


def _mpi_deposition_class():
    from .deposit import _Deposition

    class _MpiDeposition(_Deposition):
        """The serial protocol's steps with the settling done by a :class:`Session` per
        stage: master-only steps run through :meth:`Session.collective` (so their
        errors reach every rank), the book-keeping (``self.st``) lives on the master."""

        def __init__(self, sess, *args):
            super().__init__(_omega(), *args)
            self.sess = sess
            self.log = {'ranks': sess.mp.numThreads, 'workers': sess.nWorkers, 'reallocate': sess.reallocate,
                        'split': getattr(sess.split, '__name__', repr(sess.split)), 'stages': []}

        def start(self, seed, wallMaterial):
            self.sess.collective(lambda: (_Deposition.start(self, seed, wallMaterial), None)[1])

        def setEngines(self, vibrate):
            # the vibration engine stays in the master's scene; every rank gets a flag
            return self.sess.collective(lambda: _Deposition.setEngines(self, vibrate) is not None) or None

        def settle(self, vibrate, final=False):
            import ellipack
            from .protocol import GRAVITY, energy_scale
            sess, stab, O = self.sess, self.stability, self.O
            scale = sess.collective(lambda: energy_scale(O, self.st.ids()))
            lo, hi = _lo(self.container), _hi(self.container)
            counts = sess.begin(lo, hi)
            n, ok, unb, vmax = 0, False, math.nan, math.nan
            while n < stab.maxSteps:
                sess.run(stab.checkEvery)
                n += stab.checkEvery
                unb, ek, vmax, _ = sess.sums((0., 0., -GRAVITY))
                if vibrate and not sess.collective(lambda: all(
                        e.finished for e in O.engines if isinstance(e, ellipack.VibrationEngine))):
                    continue
                ok = unb <= stab.unbalancedForce and ek <= stab.kineticEnergy * scale
                if ok and final:
                    ok = vmax <= stab.maxVelocity
                if ok:
                    break
            check = sess.end()
            if sess.master:
                self.log['stages'].append({'steps': n, 'stable': bool(ok), 'final': bool(final),
                                           'vibrated': bool(vibrate), 'grains_per_worker': counts,
                                           'unbalancedForce': unb, 'maxSpeed': vmax, 'check': check})
                if not ok:
                    self.say('warning: not stable after %d steps (unbalanced force %.3g)' % (n, unb))
            self.last = (unb, vmax)
            return n, ok

        def addLayer(self, k, nLayers, volume, Rmax, htop, maxTries, t_start):
            t0 = time.time()
            added = self.sess.collective(lambda: len(self.placeLayer(k, volume, Rmax, htop, maxTries)))
            n, ok = self.settle(self.setEngines(self.vibration is not None and self.vibration.perLayer))
            return self.sess.collective(lambda: self.recordLayer(k, nLayers, added, n, ok, t0, t_start))

        def recordLayer(self, k, nLayers, added, n, ok, t0, t_start):
            htop = _Deposition.recordLayer(self, k, nLayers, added, n, ok, t0, t_start)
            self.st.layers[-1]['grains_per_worker'] = self.log['stages'][-1]['grains_per_worker']
            return htop

        def finish(self):
            from .deposit import _packTop
            t0, v = time.time(), self.vibration
            if v is not None and v.final:
                n, _ = self.settle(self.setEngines(True))
                self.sess.collective(lambda: setattr(self.st, 'steps', self.st.steps + n))
                self.say('final vibration: %d steps (Gamma %g, f %g Hz, %g cycles)'
                         % (n, v.Gamma, v.frequency, v.cycles))
            self.setEngines(False)
            n, ok = self.settle(None, final=True)
            if self.sess.master:
                self.st.steps += n
                h98, _ = _packTop(self.O, self.st.ids(), self.container.floor)
                self.say('final relaxation: %d steps, at rest: %s, max speed %.3g m/s, unbalanced force %.3g, '
                         'pack height %.4g m (%d MPI ranks)' % (n, ok, self.last[1], self.last[0], h98,
                                                                 self.sess.mp.numThreads))
            return ok, time.time() - t0

    return _MpiDeposition


def deposit(mixture, container, targetHeight, layerThickness, seed=0, vibration=None, stability=None,
            spheres=False, progress=print, dtSafety=None, accuracy='balanced', damping=None,
            wallMaterial=None, maxTries=2000, reallocate=0, split=None, inertiaScale=1.0):
    """:func:`ellipack.deposit.deposit` under ``yade.mpy``: call it on every rank of
    ``mpiexec -n N yade -n -x script.py`` (N >= 2: rank 0 holds the container, ranks
    1 … N-1 the grains) with the same arguments.

    Same parameters and protocol as the serial function (incl. ``inertiaScale``; no checkpoints; the same seed
    gives the same grains and placements; ``dtSafety`` and ``damping`` None: the serial
    function's defaults), plus ``reallocate``:
    ``mpy.REALLOCATE_FREQUENCY`` (0: grains stay in the subdomain they were given at the
    start of each stage; k > 0: every k-th collision detection mpy migrates grains
    between neighbouring subdomains, whole bodies with their shapes), and ``split``:
    ``f(positions, nWorkers, lo, hi)`` -> subdomain (1 … nWorkers) of each grain, applied
    at the start of every stage (default :func:`columns`).

    :return: on the master the :class:`ellipack.deposit.DepositResult` (the merged scene
        is in ``O``, every grain back to ``subdomain`` 0, serial engines) with an extra
        attribute ``mpi`` (ranks, grains per worker and the ownership checks per stage);
        on the workers a :class:`MpiDepositResult`
    """
    from . import deposit as serial
    t_start = time.time()
    if spheres not in (False, True, 'yade', 'matched'):
        raise ValueError("spheres must be False, True, 'yade' or 'matched', got %r" % (spheres,))
    from .mpisession import Session
    sess = Session(split, reallocate)
    if isinstance(container, serial.Cylinder) and vibration is not None:
        raise ValueError('ellipack.mpi.deposit: a vibrated Cylinder is not supported (its facets are not '
                         'present in every subdomain, so a VibrationEngine cannot move them there); '
                         'use a Box, or no vibration')
    if damping is None:
        damping = serial.DEFAULT_DAMPING
    if dtSafety is None:
        dtSafety = serial.DEFAULT_DT_SAFETY
    # the same arguments on every rank: every rank raises the same error
    targetHeight, layerThickness, Rmax, stability, dtSafety, inertiaScale = serial._validate(
        mixture, container, targetHeight, layerThickness, seed, vibration, stability, dtSafety, accuracy, damping,
        None, False, inertiaScale)
    say = (progress or (lambda s: None)) if sess.master else (lambda s: None)
    run = _mpi_deposition_class()(sess, mixture, container, vibration, stability, bool(spheres), dtSafety,
                                  accuracy, damping, None, say)
    run.sphereMode = 'matched' if spheres == 'matched' else 'yade'
    run.inertiaScale = inertiaScale
    run.start(seed, wallMaterial)
    nLayers = int(math.ceil(targetHeight / layerThickness))
    volume = serial._PHI_LAYER * container.area() * targetHeight / nLayers
    htop = 0.
    for k in range(nLayers):
        htop = run.addLayer(k, nLayers, volume, Rmax, htop, maxTries, t_start)
    ok, t_final = run.finish()
    if not sess.master:
        return MpiDepositResult(sess.mp.rank, {'total': time.time() - t_start})
    st, O = run.st, _omega()
    res = serial.DepositResult(bodiesByFamily={k: list(v) for k, v in st.bodiesByFamily.items()},
                               containerIds=st.containerIds, container=container, mixture=mixture,
                               spheres=bool(spheres), layers=st.layers,
                               timings={'layers': st.elapsed, 'final': t_final, 'total': time.time() - t_start,
                                        'dt': O.dt, 'steps': st.steps},
                               steps=st.steps, seed=int(seed), atRest=ok, inertiaScale=run.inertiaScale)
    res.mpi = run.log
    return res


def _worker_vibration(O):
    """A worker's scene holds only the master's walls near its grains (mpy erases the
    others at the split and imports copies when they come close), but a VibrationEngine
    must find every body of its ``ids``: before each VibrationEngine, a PyRunner run at
    every step gives it the walls present on this rank with their rest positions
    (:func:`vibration_present`)."""
    from yade.wrapper import PyRunner
    import ellipack
    engines, out = list(O.engines), []
    for e in engines:
        if isinstance(e, ellipack.VibrationEngine):
            ids = [int(i) for i in e.ids]
            rest = [tuple(float(x) for x in r) for r in e.restPositions]
            out.append(PyRunner(iterPeriod=1, label='vibrationPresent',
                                command='import ellipack.mpi; ellipack.mpi.vibration_present(%r, %r)' % (ids, rest)))
            vibration_present(ids, rest, e)
        out.append(e)
    if len(out) != len(engines):
        O.engines = out


def vibration_present(ids, rest, engine=None):
    """Restrict the scene's VibrationEngine to the bodies of ``ids`` (rest positions
    ``rest``) that exist in this rank's scene (mpy worker); unchanged if they already are."""
    import ellipack
    from yade.minieigenHP import Vector3
    O = _omega()
    e = engine
    if e is None:
        e = next(x for x in O.engines if isinstance(x, ellipack.VibrationEngine))
    n = len(O.bodies)
    keep = [k for k, i in enumerate(ids) if i < n and O.bodies[i] is not None]
    sub = [ids[k] for k in keep]
    if list(e.ids) != sub:
        e.restPositions = []
        e.ids = sub
        e.restPositions = [Vector3(*rest[k]) for k in keep]


def _shape_key(b):
    s = b.shape
    return s.radius if hasattr(s, 'radius') else tuple(s.semiAxes)


def _lo(container):
    if hasattr(container, 'lo'):
        return container.lo[:2]
    c, r = container.center, container.radius
    return [c[0] - r, c[1] - r]


def _hi(container):
    if hasattr(container, 'hi'):
        return container.hi[:2]
    c, r = container.center, container.radius
    return [c[0] + r, c[1] + r]
