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


def deposit(mixture, container, targetHeight, layerThickness, seed=0, vibration=None, stability=None,
            spheres=False, progress=print, dtSafety=0.3, accuracy='balanced', damping=None,
            wallMaterial=None, maxTries=2000, reallocate=0, split=None):
    """:func:`ellipack.deposit.deposit` under ``yade.mpy``: call it on every rank of
    ``mpiexec -n N yade -n -x script.py`` (N >= 2: rank 0 holds the container, ranks
    1 … N-1 the grains) with the same arguments.

    Same parameters as the serial function (no checkpoints), plus ``reallocate``:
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
    import ellipack
    from . import deposit as serial
    from yade import utils
    t_start = time.time()
    sess = Session(split, reallocate)
    mp, master, nWorkers = sess.mp, sess.master, sess.nWorkers
    O = _omega()
    if damping is None:
        damping = serial.DEFAULT_DAMPING
    # ---- validation: the same on every rank (same arguments), so every rank raises
    if not isinstance(mixture, serial.Mixture):
        raise TypeError('mixture must be a Mixture, got %r' % (mixture,))
    if not isinstance(container, (serial.Box, serial.Cylinder)):
        raise TypeError('container must be a Box or a Cylinder, got %r' % (container,))
    if isinstance(container, serial.Cylinder) and vibration is not None:
        raise ValueError('ellipack.mpi.deposit: a vibrated Cylinder is not supported (its facets are not '
                         'present in every subdomain, so a VibrationEngine cannot move them there); '
                         'use a Box, or no vibration')
    targetHeight = serial._pos('targetHeight', targetHeight)
    layerThickness = serial._pos('layerThickness', layerThickness)
    if targetHeight > container.height:
        raise ValueError('targetHeight %g m is above the container height %g m' % (targetHeight, container.height))
    Rmax = mixture.boundingRadius()
    if layerThickness < 2 * Rmax:
        raise ValueError('layerThickness %g m is too thin for the largest grain (bounding diameter %g m)'
                         % (layerThickness, 2 * Rmax))
    if not container.lateralFits(Rmax):
        raise ValueError('container too narrow for the largest grain (bounding radius %g m)' % Rmax)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise TypeError('seed must be a non-negative int, got %r' % (seed,))
    if vibration is not None and not isinstance(vibration, serial.Vibration):
        raise TypeError('vibration must be a Vibration or None, got %r' % (vibration,))
    stability = serial.Stability() if stability is None else stability
    if not isinstance(stability, serial.Stability):
        raise TypeError('stability must be a Stability, got %r' % (stability,))
    dtSafety = serial._pos('dtSafety', dtSafety)
    if dtSafety > 1:
        raise ValueError('dtSafety must be <= 1, got %r' % dtSafety)
    if accuracy not in ('fast', 'balanced', 'exact'):
        raise ValueError("accuracy must be 'fast', 'balanced' or 'exact', got %r" % (accuracy,))
    if not (0 <= damping < 1):
        raise ValueError('damping must be in [0, 1), got %r' % (damping,))

    say = (progress or (lambda s: None)) if master else (lambda s: None)
    nLayers = int(math.ceil(targetHeight / layerThickness))
    area = container.area()
    floor = container.floor
    fam_names = [f.name for f in mixture.families]
    gravity = (0., 0., -9.81)
    lo, hi = _lo(container), _hi(container)
    log = {'ranks': mp.numThreads, 'workers': nWorkers, 'reallocate': int(reallocate),
           'split': getattr(sess.split, '__name__', repr(sess.split)), 'stages': []}
    S = {}                                   # the master's bookkeeping

    def start():
        O.reset()
        S['rng'], S['prng'] = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2)]
        wmat = wallMaterial or serial.grainMaterial(label='walls')
        O.materials.append(wmat)
        for f in mixture.families:
            m = f.material or serial.grainMaterial()
            m.label = 'grains_' + f.name
            O.materials.append(m)
        S['cont'] = list(O.bodies.append(container.build(wmat)))
        S['byFam'] = {n: [] for n in fam_names}
        S['vol'] = {n: 0. for n in fam_names}
        S['colors'] = {f.name: tuple(f.color) if f.color else serial._PALETTE[k % len(serial._PALETTE)]
                       for k, f in enumerate(mixture.families)}

    def all_ids():
        return [i for n in fam_names for i in S['byFam'][n]]

    def add_layer(k):
        """Sample and place layer k exactly as the serial deposit does (same streams)."""
        rng, prng, vol_f = S['rng'], S['prng'], S['vol']
        weights = np.array([f.volumeFraction for f in mixture.families])
        Vlayer = serial._PHI_LAYER * area * targetHeight / nLayers
        h98, htop = serial._packTop(O, all_ids(), floor)
        grains, Vl = [], 0.
        while Vl < Vlayer:
            Vtot = sum(vol_f.values())
            deficit = weights * (Vtot + 1e-30) - np.array([vol_f[n] for n in fam_names])
            fi = int(np.argmax(deficit)) if Vtot > 0 else int(np.argmax(weights))
            f = mixture.families[fi]
            d = f.diameter.sample(rng)
            s = f.shape.semiAxes(d, rng)
            rot = serial.Rotation.random(random_state=rng)
            v = math.pi / 6 * d ** 3
            vol_f[f.name] += v
            Vl += v
            grains.append((f.name, d, s, rot))
        grains.sort(key=lambda g: -g[1])
        zlo = max(floor + htop + Rmax * 0.5 + (Rmax if k == 0 else 0.), floor)
        zhi = zlo + max(Vl / (serial._PHI_SLAB * area), 2 * Rmax)
        if container.topLimited and zhi > floor + container.height:
            raise ValueError('layer %d needs a placement slab up to %.4g m, above the container top %.4g m: '
                             'use thinner layers or a taller container' % (k + 1, zhi, floor + container.height))
        placer = serial._Placer(2 * Rmax)
        mats = {m.label[len('grains_'):]: m for m in O.materials if m.label.startswith('grains_')}
        new = []
        for name, d, s, rot in grains:
            R = 0.5 * d if spheres else max(s)
            q = serial._quat(rot)
            for t in range(maxTries):
                if t and t % 100 == 0:
                    zhi += 2 * R
                    if container.topLimited and zhi > floor + container.height:
                        zhi = floor + container.height
                p = container.randomPoint(prng, R, zlo + R, zhi - R)
                if placer.fits(p, R, q, s, spheres):
                    break
            else:
                raise ValueError('layer %d: could not place a grain of family %r without overlap after '
                                 'maxTries=%d tries (slab %.4g..%.4g m); use thinner layers or a larger '
                                 'container' % (k + 1, name, maxTries, zlo, zhi))
            placer.add(p, R, q, s)
            if spheres:
                b = utils.sphere(p, 0.5 * d, material=mats[name], color=S['colors'][name])
            else:
                b = ellipack.ellipsoid(p, s, orientation=q, material=mats[name], color=S['colors'][name])
            new.append((name, b))
        ids = O.bodies.append([b for _, b in new])
        for (name, _), i in zip(new, ids):
            S['byFam'][name].append(i)
        return len(ids)

    def set_engines(with_vib):
        """Master: the serial engine list of the stage and the time step; returns the
        energy scale of the stability criterion."""
        extra = []
        if with_vib:
            extra = [ellipack.VibrationEngine(ids=S['cont'], Gamma=vibration.Gamma, frequency=vibration.frequency,
                                              cycles=vibration.cycles, rampCycles=vibration.rampCycles,
                                              axis=tuple(vibration.axis), label='vibration')]
        shapes = {'Sphere' if spheres else 'Ellipsoid', 'Wall' if isinstance(container, serial.Box) else 'Facet'}
        O.engines = ellipack.engines(O, shapes=shapes, gravity=gravity, damping=damping, accuracy=accuracy,
                                     extra=extra)
        O.dt = dtSafety * ellipack.criticalTimeStep(O)
        ellipack.checkTimeStep(O, dtSafety * 1.0000001)
        ids = all_ids()
        m = sum(O.bodies[i].state.mass for i in ids)
        d = np.mean([2 * (O.bodies[i].state.mass / O.bodies[i].mat.density * 3 / (4 * math.pi)) ** (1. / 3)
                     for i in ids])
        return m * 9.81 * d

    def settle(with_vib, final, what):
        scale = sess.collective(lambda: set_engines(with_vib))
        counts = sess.begin(lo, hi)
        n, ok, unb, vmax = 0, False, math.nan, math.nan
        while n < stability.maxSteps:
            sess.run(stability.checkEvery)
            n += stability.checkEvery
            unb, ek, vmax, owned = sess.sums(gravity)
            vib_done = sess.collective(lambda: all(e.finished for e in O.engines
                                                   if isinstance(e, ellipack.VibrationEngine)))
            if not vib_done:
                continue
            ok = unb <= stability.unbalancedForce and ek <= stability.kineticEnergy * scale
            if ok and final:
                ok = vmax <= stability.maxVelocity
            if ok:
                break
        check = sess.end()
        if master:
            log['stages'].append({'stage': what, 'steps': n, 'stable': bool(ok), 'grains_per_worker': counts,
                                  'unbalancedForce': unb, 'maxSpeed': vmax, 'check': check})
            if not ok:
                say('warning: not stable after %d steps (unbalanced force %.3g)' % (n, unb))
        return n, ok, unb, vmax

    sess.collective(start)
    layers, steps = [], 0
    for k in range(nLayers):
        t0 = time.time()
        added = sess.collective(lambda: add_layer(k))
        n, ok, _, _ = settle(vibration is not None and vibration.perLayer, False, 'layer %d' % (k + 1))
        steps += n
        if master:
            ids = all_ids()
            h98, _ = serial._packTop(O, ids, floor)
            Vg = sum(O.bodies[i].state.mass / O.bodies[i].mat.density for i in ids)
            phi = Vg / (area * h98) if h98 > 0 else 0.
            counts = log['stages'][-1]['grains_per_worker']
            layers.append({'layer': k + 1, 'grains_added': added, 'grains': len(ids), 'steps': n, 'stable': ok,
                           'height': h98, 'phi_bulk': phi, 'wall_time': time.time() - t0,
                           'grains_per_worker': counts})
            say('layer %d of %d: %d grains (+%d), pack height %.4g m, phi %.3f, %d steps, %.1f s elapsed '
                '(%d ranks, grains per worker %s)' % (k + 1, nLayers, len(ids), added, h98, phi, n,
                                                     time.time() - t_start, mp.numThreads, counts))
    t_layers = time.time() - t_start
    t0 = time.time()
    if vibration is not None and vibration.final:
        n, _, _, _ = settle(True, False, 'final vibration')
        steps += n
        say('final vibration: %d steps (Gamma %g, f %g Hz, %g cycles)' % (n, vibration.Gamma, vibration.frequency,
                                                                          vibration.cycles))
    n, ok, unb, vmax = settle(False, True, 'final relaxation')
    steps += n
    t_final = time.time() - t0
    if not master:
        return MpiDepositResult(mp.rank, {'total': time.time() - t_start})
    h98, _ = serial._packTop(O, all_ids(), floor)
    say('final relaxation: %d steps, at rest: %s, max speed %.3g m/s, unbalanced force %.3g, pack height %.4g m'
        % (n, ok, vmax, unb, h98))
    res = serial.DepositResult(bodiesByFamily={k_: list(v) for k_, v in S['byFam'].items()}, containerIds=S['cont'],
                               container=container, mixture=mixture, spheres=spheres, layers=layers,
                               timings={'layers': t_layers, 'final': t_final, 'total': time.time() - t_start,
                                        'dt': O.dt, 'steps': steps},
                               steps=steps, seed=int(seed), atRest=ok)
    res.mpi = log
    return res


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
