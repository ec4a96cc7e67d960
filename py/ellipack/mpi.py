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
import sys
import time

import numpy as np

__all__ = ['deposit', 'columns', 'stripes', 'mpi_engines', 'stability_sums', 'rank', 'size', 'MpiDepositResult']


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
    aspect ratio of the horizontal extent [lo, hi]); grains are split by quantiles of x
    into px slabs, then each slab by quantiles of y. Grains fall mostly vertically, so the
    columns keep their grains while a layer settles.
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


def _configure(mp, reallocate):
    mp.COLOR_OUTPUT = False
    mp.VERBOSE_OUTPUT = False
    mp.YADE_TIMING = False
    mp.DOMAIN_DECOMPOSITION = False      # the split function assigns the grains
    mp.ERASE_REMOTE_MASTER = True
    mp.MERGE_W_INTERACTIONS = True       # the merge brings the contacts (and their history) back
    mp.REALLOCATE_FREQUENCY = int(reallocate)


class Session:
    """One mpy session on the master's current scene, on every rank collectively:
    :meth:`begin` (master: the engine list in mpy order, grains given to workers by
    ``split``), :meth:`run` (``mpy.mpirun``; the first call splits the scene),
    :meth:`sums` (stability figures summed over ranks), :meth:`end` (ownership check,
    ``mpy.mergeScene``, master: every grain back to subdomain 0, the serial engine list).
    Errors raised on the master during :meth:`begin` are raised on every rank."""

    def __init__(self, split=None, reallocate=0):
        if isinstance(reallocate, bool) or not isinstance(reallocate, (int, np.integer)) or reallocate < 0:
            raise ValueError('reallocate must be an int >= 0, got %r' % (reallocate,))
        self.mp = _mpy()
        if self.mp.numThreads is None or self.mp.numThreads < 2:
            raise ValueError('yade.mpy runs need at least 2 MPI ranks (master + workers), got %r: run '
                             '"mpiexec -n 3 yade -n -x script.py"' % (self.mp.numThreads,))
        # every rank runs this module, so it has imported ellipack (the plugin) before any split
        loaded = self.mp.comm.allgather(hasattr(sys.modules['yade.wrapper'], 'Ellipsoid'))
        if not all(loaded):
            raise RuntimeError('ellipack is not loaded on ranks %s' % [r for r, x in enumerate(loaded) if not x])
        self.split = split or columns
        self.reallocate = reallocate
        self.master = self.mp.rank == 0
        self.nWorkers = self.mp.numThreads - 1

    def collective(self, fn):
        """``fn()`` on the master, its result on every rank; an exception on the master
        is raised on every rank (same type and message), so that no rank waits forever."""
        mp = self.mp
        out, err = None, None
        if self.master:
            try:
                out = fn()
            except Exception as e:          # re-raised below, on every rank
                err = (type(e), str(e))
        err = mp.comm.bcast(err, root=0)
        if err is not None:
            raise err[0](err[1])
        return mp.comm.bcast(out, root=0)

    def begin(self, lo, hi):
        """Collective. Master: engines in mpy order, each dynamic body to a worker by
        ``split`` over [lo, hi] (horizontal extent), the rest to the master. Returns the
        grains per worker."""
        _configure(self.mp, self.reallocate)

        def prepare():
            O = _omega()
            self.serialEngines = list(O.engines)
            O.engines = mpi_engines(self.serialEngines)
            import ellipack
            for e in O.engines:
                if isinstance(e, ellipack.VibrationEngine):
                    # start time and rest positions fixed now (what the engine takes when it first
                    # runs), so that a worker holding only some of the walls moves them alike
                    if math.isnan(e.t0):
                        e.t0 = O.time
                    if len(e.restPositions) == 0:
                        e.restPositions = [O.bodies[i].state.pos for i in e.ids]
            ids = [b.id for b in O.bodies if b is not None and b.dynamic and not b.isSubdomain]
            if not ids:
                raise ValueError('no dynamic bodies to distribute')
            sub = np.asarray(self.split([O.bodies[i].state.pos for i in ids], self.nWorkers, lo, hi))
            if sub.shape != (len(ids),) or sub.min() < 1 or sub.max() > self.nWorkers:
                raise ValueError('split must give each grain a subdomain in 1..%d' % self.nWorkers)
            self.assigned = {}
            self.shapes = {i: _shape_key(O.bodies[i]) for i in ids}
            for b in O.bodies:
                if b is not None:
                    b.subdomain = 0
            for i, k in zip(ids, sub):
                O.bodies[i].subdomain = int(k)
                self.assigned[i] = int(k)
            # contacts between two subdomains (the master's walls included): mpy's split
            # erases them (each rank erases the bodies it does not own, then imports copies
            # of those it needs, without their interactions); kept here, restored in run()
            self.boundary = [(i.id1, i.id2, i.geom.dict(), i.phys.dict()) for i in O.interactions if i.isReal
                             and O.bodies[i.id1].subdomain != O.bodies[i.id2].subdomain]
            return np.bincount(sub, minlength=self.nWorkers + 1)[1:].tolist()
        self.t0 = time.time()
        self.split_done = False
        self.counts = self.collective(prepare)
        return self.counts

    def _split(self):
        """Collective: ``mpy.splitScene()``, then every worker gives the contacts between
        its grains and other subdomains' bodies back the state they had in the master's
        scene (normal, shear force: the contact history a serial run keeps). The contacts
        are re-created in C++ (``utils.createInteraction``) and their attributes set
        from the saved ones: geometry and physics objects made in Python and handed to
        the scene would be released by InteractionLoop's threads without the GIL."""
        mp = self.mp
        boundary = mp.comm.bcast(self.boundary if self.master else None, root=0)
        mp.splitScene()
        O = _omega()
        restored = 0
        if not self.master:
            from yade import utils
            r = mp.rank
            for id1, id2, geom, phys in boundary:
                if id1 >= len(O.bodies) or id2 >= len(O.bodies):
                    continue
                b1, b2 = O.bodies[id1], O.bodies[id2]
                if b1 is None or b2 is None or r not in (b1.subdomain, b2.subdomain):
                    continue
                I = utils.createInteraction(id1, id2)
                I.geom.updateAttrs(geom)
                I.phys.updateAttrs(phys)
                restored += 1
        self.restored = mp.comm.reduce(restored, op=mp.MPI.SUM, root=0)
        if not self.master:
            _worker_vibration(O)
        self.split_done = True

    def run(self, nSteps):
        """Collective: ``mpy.mpirun(nSteps)`` (the first call splits the scene)."""
        if not self.split_done:
            self._split()
        self.mp.mpirun(int(nSteps), withMerge=False)

    def sums(self, gravity):
        """Collective: :func:`stability_sums` over all ranks; returns (unbalanced force,
        kinetic energy, largest grain speed, grains owned)."""
        mp = self.mp
        loc = stability_sums(_omega(), gravity)
        tot = np.empty_like(loc)
        mp.comm.Allreduce(loc, tot, op=mp.MPI.SUM)
        vmax = mp.comm.allreduce(float(loc[5]), op=mp.MPI.MAX)
        unb = (tot[0] / tot[1]) / (tot[2] / tot[3]) if tot[1] > 0 and tot[3] > 0 and tot[2] > 0 else math.nan
        return float(unb), float(tot[4]), vmax, int(tot[6])

    def end(self):
        """Collective: check that every grain is owned by exactly one worker, merge the
        scene into the master, forget the split. Master: every body back to subdomain 0
        and the serial engine list; returns the check (dict) on the master, None
        elsewhere. Raises RuntimeError on every rank if a grain was lost, duplicated or
        changed its shape."""
        mp = self.mp
        O = _omega()
        expected = self.collective(lambda: sorted(self.assigned))
        mine = [b.id for b in O.bodies if b is not None and not b.isSubdomain and b.subdomain == mp.rank
                and b.dynamic]
        every = mp.comm.gather(mine, root=0)
        t_run = time.time() - self.t0
        mp.mergeScene()
        if self.master:
            for b in list(O.bodies):
                if b is not None and b.isSubdomain:
                    O.bodies.erase(b.id)
        O.splitted = False
        O.splittedOnce = False

        def check():
            flat = [i for lst in every for i in lst]
            lost = [i for i in expected if O.bodies[i] is None]
            changed = [i for i in expected if O.bodies[i] is not None
                       and _shape_key(O.bodies[i]) != self.shapes[i]]
            c = {'owned': [len(x) for x in every[1:]], 'duplicated': len(flat) - len(set(flat)),
                 'missing': len(set(expected) - set(flat)), 'foreign': len(set(flat) - set(expected)),
                 'migrated': sum(1 for r, lst in enumerate(every) for i in lst if self.assigned.get(i) != r),
                 'lost_after_merge': len(lost), 'shape_changed': len(changed),
                 'bodies_in_master': sum(1 for b in O.bodies if b is not None and b.dynamic),
                 'boundary_contacts': len(self.boundary), 'boundary_restored': self.restored,
                 'run_time': t_run, 'merge_time': time.time() - self.t0 - t_run}
            for b in O.bodies:
                if b is not None:
                    b.subdomain = 0
            O.engines = self.serialEngines
            if c['duplicated'] or c['missing'] or c['foreign'] or lost or changed:
                raise RuntimeError('yade.mpy run: grains lost, duplicated or changed across subdomains: %r' % (c,))
            return c
        c = self.collective(check)
        return c if self.master else None


def run(nSteps, split=None, reallocate=0):
    """Run the master's current scene for ``nSteps`` under ``yade.mpy`` and merge it
    back (call on every rank of ``mpiexec -n N yade -n -x script.py``). The master's
    scene afterwards is an ordinary serial scene (all bodies subdomain 0, its engines).
    Returns the ownership check (dict) on the master, None on the workers."""
    s = Session(split, reallocate)

    def extent():
        O = _omega()
        pos = np.array([list(b.state.pos) for b in O.bodies if b is not None and b.dynamic]).reshape(-1, 3)
        return (pos[:, :2].min(axis=0).tolist(), pos[:, :2].max(axis=0).tolist()) if len(pos) else ([0, 0], [1, 1])
    lo, hi = s.collective(extent)
    s.begin(lo, hi)
    s.run(nSteps)
    return s.end()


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
            spheres=False, progress=print, dtSafety=0.3, accuracy='balanced', damping=None,
            wallMaterial=None, maxTries=2000, reallocate=0, split=None):
    """:func:`ellipack.deposit.deposit` under ``yade.mpy``: call it on every rank of
    ``mpiexec -n N yade -n -x script.py`` (N >= 2: rank 0 holds the container, ranks
    1 … N-1 the grains) with the same arguments.

    Same parameters and protocol as the serial function (no checkpoints; the same seed
    gives the same grains and placements), plus ``reallocate``:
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
    sess = Session(split, reallocate)
    if isinstance(container, serial.Cylinder) and vibration is not None:
        raise ValueError('ellipack.mpi.deposit: a vibrated Cylinder is not supported (its facets are not '
                         'present in every subdomain, so a VibrationEngine cannot move them there); '
                         'use a Box, or no vibration')
    if damping is None:
        damping = serial.DEFAULT_DAMPING
    # the same arguments on every rank: every rank raises the same error
    targetHeight, layerThickness, Rmax, stability, dtSafety = serial._validate(
        mixture, container, targetHeight, layerThickness, seed, vibration, stability, dtSafety, accuracy, damping,
        None, False)
    say = (progress or (lambda s: None)) if sess.master else (lambda s: None)
    run = _mpi_deposition_class()(sess, mixture, container, vibration, stability, bool(spheres), dtSafety,
                                  accuracy, damping, None, say)
    run.sphereMode = 'matched' if spheres == 'matched' else 'yade'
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
                               steps=st.steps, seed=int(seed), atRest=ok)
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
