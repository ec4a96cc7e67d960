"""Layer-by-layer deposition of heterogeneous ellipsoids (or equivalent spheres).

Declare a mixture, a container and call :func:`deposit`::

    from ellipack.deposit import *
    mix = Mixture([Family('small', 0.5, Fixed(2e-3), Prolate(2)),
                   Family('large', 0.5, Fixed(4e-3), Oblate(2))])
    res = deposit(mix, Box((0, 0, 0), (0.03, 0.03, 0.06)), targetHeight=0.02,
                  layerThickness=0.008, seed=1, vibration=Vibration(Gamma=1.5, frequency=60))

Conventions (all lengths in m, times in s):

* equivalent diameter d = 2 (abc)^(1/3) (the volume-equivalent sphere diameter);
* ``Spheroid(r)``: r = polar / equatorial semi-axis; the polar axis is the body's
  local x axis: semi-axes (r s, s, s) with s = d/2 / r^(1/3).  r > 1 is prolate,
  r < 1 oblate.  ``Prolate(r)`` = ``Spheroid(r)`` and ``Oblate(r)`` = ``Spheroid(1/r)``
  (r >= 1 for both), so an oblate grain of ratio 2 is a disc of thickness half its
  diameter.  ``Triaxial(a, b, c)``: semi-axes proportional to (a, b, c);
* the ratio of a spheroid may itself be a distribution (``Prolate(Uniform(1.5, 3))``).

Protocol of :func:`deposit` (see doc/workflow.md): each layer holds the grain
volume of a layer of ``layerThickness`` at packing fraction 0.6; its grains (largest
first) get random non-overlapping positions (exact Perram-Wertheim test,
``ellipack.overlap``, after a bounding-sphere grid prefilter) and uniformly random
orientations in a slab above the current pack; gravity drops them; the scene runs
until the :class:`Stability` criterion holds (optionally with a
:class:`Vibration` of the container), then the next layer comes.  Deposition stops
when the pack reaches ``targetHeight``; optional final vibration; a final relaxation
without vibration leaves every grain at rest (maximum speed and unbalanced force
below the thresholds).  Everything random comes from one ``numpy.random.Generator``
seeded with ``seed``: same seed, same packing.
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ['Fixed', 'Uniform', 'Normal', 'LogNormal', 'Spheroid', 'Prolate', 'Oblate', 'Triaxial',
           'Sphere', 'Family', 'Mixture', 'Box', 'Cylinder', 'Vibration', 'Stability',
           'DepositResult', 'deposit', 'grainMaterial', 'DEFAULT_YOUNG', 'DEFAULT_DENSITY',
           'DEFAULT_FRICTION', 'DEFAULT_DAMPING']

#: default grain material: FrictMat with these (Pa, kg/m³, friction coefficient)
DEFAULT_YOUNG = 2e6
DEFAULT_DENSITY = 2650.
DEFAULT_FRICTION = 0.5
DEFAULT_POISSON = 0.3
#: NewtonIntegrator's numerical damping during deposition
DEFAULT_DAMPING = 0.3
#: packing fraction assumed to size a layer's grain volume, and to size the placement slab
_PHI_LAYER = 0.6
_PHI_SLAB = 0.2

_PALETTE = [(0.90, 0.35, 0.20), (0.20, 0.45, 0.85), (0.30, 0.70, 0.30), (0.85, 0.70, 0.15),
            (0.60, 0.30, 0.70), (0.20, 0.70, 0.75), (0.55, 0.55, 0.55)]


def _pos(name, x):
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise TypeError('%s must be a number, got %r' % (name, x))
    x = float(x)
    if not (math.isfinite(x) and x > 0):
        raise ValueError('%s must be finite and > 0, got %r' % (name, x))
    return x


# ---------------------------------------------------------------- distributions
class _Dist:
    def sample(self, rng) -> float:
        raise NotImplementedError

    def max(self) -> float:
        raise NotImplementedError


@dataclass(frozen=True)
class Fixed(_Dist):
    """Always ``value``."""
    value: float

    def __post_init__(self):
        _pos('Fixed.value', self.value)

    def sample(self, rng):
        return float(self.value)

    def max(self):
        return float(self.value)


@dataclass(frozen=True)
class Uniform(_Dist):
    """Uniform on [lo, hi], 0 < lo <= hi."""
    lo: float
    hi: float

    def __post_init__(self):
        _pos('Uniform.lo', self.lo), _pos('Uniform.hi', self.hi)
        if self.hi < self.lo:
            raise ValueError('Uniform.hi must be >= Uniform.lo, got %r < %r' % (self.hi, self.lo))

    def sample(self, rng):
        return float(rng.uniform(self.lo, self.hi))

    def max(self):
        return float(self.hi)


@dataclass(frozen=True)
class Normal(_Dist):
    """Normal(mean, sd) truncated to [mean - 3 sd, mean + 3 sd] (which must be > 0)."""
    mean: float
    sd: float

    def __post_init__(self):
        _pos('Normal.mean', self.mean)
        if not (math.isfinite(self.sd) and self.sd >= 0):
            raise ValueError('Normal.sd must be finite and >= 0, got %r' % (self.sd,))
        if self.mean - 3 * self.sd <= 0:
            raise ValueError('Normal: mean - 3 sd must be > 0 (sizes are positive), got %r'
                             % (self.mean - 3 * self.sd))

    def sample(self, rng):
        while True:
            x = rng.normal(self.mean, self.sd)
            if abs(x - self.mean) <= 3 * self.sd:
                return float(x)

    def max(self):
        return float(self.mean + 3 * self.sd)


@dataclass(frozen=True)
class LogNormal(_Dist):
    """median · exp(sigma · N(0,1)), truncated at ±3 sigma."""
    median: float
    sigma: float

    def __post_init__(self):
        _pos('LogNormal.median', self.median)
        if not (math.isfinite(self.sigma) and self.sigma >= 0):
            raise ValueError('LogNormal.sigma must be finite and >= 0, got %r' % (self.sigma,))

    def sample(self, rng):
        while True:
            z = rng.normal()
            if abs(z) <= 3:
                return float(self.median * math.exp(self.sigma * z))

    def max(self):
        return float(self.median * math.exp(3 * self.sigma))


def _dist(name, x):
    if isinstance(x, _Dist):
        return x
    return Fixed(_pos(name, x))


# ---------------------------------------------------------------- shapes
class _Shape:
    def semiAxes(self, d, rng):
        raise NotImplementedError

    def maxElongation(self):
        """Largest semi-axis / (d/2), an upper bound over the distribution."""
        raise NotImplementedError


@dataclass(frozen=True)
class Spheroid(_Shape):
    """Spheroid with polar/equatorial ratio ``ratio`` (> 1 prolate, < 1 oblate, 1 sphere);
    polar axis = local x. ``ratio`` may be a distribution."""
    ratio: object = 1.0

    def __post_init__(self):
        object.__setattr__(self, 'ratio', _dist('ratio', self.ratio))

    def _axes(self, d, r):
        s = 0.5 * d / r ** (1. / 3)
        return (r * s, s, s)

    def semiAxes(self, d, rng):
        return self._axes(d, self.ratio.sample(rng))

    def maxElongation(self):
        r = self.ratio
        hi = r.max()
        lo = r.lo if isinstance(r, Uniform) else (r.value if isinstance(r, Fixed) else 1e-3)
        return max(max(self._axes(2., hi)), max(self._axes(2., lo)))


def Prolate(ratio):
    """Prolate spheroid, ratio = long/short axis >= 1 (may be a distribution of values >= 1)."""
    r = _dist('Prolate.ratio', ratio)
    if isinstance(r, Fixed) and r.value < 1:
        raise ValueError('Prolate.ratio must be >= 1, got %r (use Oblate)' % r.value)
    return Spheroid(r)


class _Inverse(_Dist):
    def __init__(self, d):
        self.d = d

    def sample(self, rng):
        return 1. / self.d.sample(rng)

    def max(self):
        return 1.

    def __repr__(self):
        return '1/%r' % (self.d,)


def Oblate(ratio):
    """Oblate spheroid, ratio = diameter/thickness >= 1 (may be a distribution of values >= 1)."""
    r = _dist('Oblate.ratio', ratio)
    if isinstance(r, Fixed):
        if r.value < 1:
            raise ValueError('Oblate.ratio must be >= 1, got %r (use Prolate)' % r.value)
        return Spheroid(1. / r.value)
    sph = Spheroid(1.)
    object.__setattr__(sph, 'ratio', _Inverse(r))
    object.__setattr__(sph, '_oblateMax', r.max())
    return sph


def Sphere():
    """Spherical grains (an ellipsoid with equal semi-axes)."""
    return Spheroid(1.0)


@dataclass(frozen=True)
class Triaxial(_Shape):
    """Semi-axes proportional to (a, b, c), scaled to the equivalent diameter."""
    a: float
    b: float
    c: float

    def __post_init__(self):
        for n in 'abc':
            _pos('Triaxial.' + n, getattr(self, n))

    def semiAxes(self, d, rng):
        k = 0.5 * d / (self.a * self.b * self.c) ** (1. / 3)
        return (k * self.a, k * self.b, k * self.c)

    def maxElongation(self):
        return max(self.semiAxes(2., None))


def _maxElong(shape):
    if hasattr(shape, '_oblateMax'):
        return shape._oblateMax ** (1. / 3)
    return shape.maxElongation()


# ---------------------------------------------------------------- families, mixture
@dataclass
class Family:
    """A grain family: ``volumeFraction`` of the solid volume, a distribution of the
    equivalent diameter d [m] and a shape. ``material``: a YADE material (default: the
    FrictMat of :func:`grainMaterial`); ``color``: RGB for pictures."""
    name: str
    volumeFraction: float
    diameter: object
    shape: object = field(default_factory=Sphere)
    material: object = None
    color: Optional[Sequence[float]] = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise TypeError('Family.name must be a non-empty string, got %r' % (self.name,))
        self.volumeFraction = _pos('Family(%s).volumeFraction' % self.name, self.volumeFraction)
        self.diameter = _dist('Family(%s).diameter' % self.name, self.diameter)
        if not isinstance(self.shape, _Shape):
            raise TypeError('Family(%s).shape must be Spheroid/Prolate/Oblate/Triaxial/Sphere, got %r'
                            % (self.name, self.shape))

    def boundingRadius(self):
        """Largest bounding-sphere radius a grain of this family can have [m]."""
        return 0.5 * self.diameter.max() * _maxElong(self.shape)


class Mixture:
    """Families whose volume fractions sum to 1 (within 1e-6)."""

    def __init__(self, families):
        families = list(families)
        if not families or not all(isinstance(f, Family) for f in families):
            raise TypeError('Mixture needs a non-empty list of Family, got %r' % (families,))
        names = [f.name for f in families]
        if len(set(names)) != len(names):
            raise ValueError('Mixture: family names must be unique, got %r' % names)
        tot = sum(f.volumeFraction for f in families)
        if abs(tot - 1) > 1e-6:
            raise ValueError('Mixture: volume fractions must sum to 1, got %g' % tot)
        self.families = families

    def boundingRadius(self):
        return max(f.boundingRadius() for f in self.families)

    def maxDiameter(self):
        return max(f.diameter.max() for f in self.families)

    def describe(self):
        return [{'name': f.name, 'volumeFraction': f.volumeFraction, 'diameter': repr(f.diameter),
                 'shape': repr(f.shape)} for f in self.families]


# ---------------------------------------------------------------- containers
@dataclass
class Box:
    """Rectangular box [lo, hi] (m), open at the top: 5 ``utils.wall`` planes (infinite
    planes, fixed). z is vertical."""
    lo: Sequence[float]
    hi: Sequence[float]

    def __post_init__(self):
        self.lo = [float(x) for x in self.lo]
        self.hi = [float(x) for x in self.hi]
        if len(self.lo) != 3 or len(self.hi) != 3:
            raise TypeError('Box.lo and Box.hi must have 3 components')
        if not all(h > l for l, h in zip(self.lo, self.hi)):
            raise ValueError('Box: hi must exceed lo on every axis, got lo=%r hi=%r' % (self.lo, self.hi))

    @property
    def floor(self):
        return self.lo[2]

    @property
    def height(self):
        return self.hi[2] - self.lo[2]

    def area(self):
        return (self.hi[0] - self.lo[0]) * (self.hi[1] - self.lo[1])

    def build(self, material):
        from yade import utils
        col = (0.7, 0.7, 0.7)
        ws = [utils.wall(self.lo[2], axis=2, sense=1, color=col, material=material)]
        for ax in (0, 1):
            ws.append(utils.wall(self.lo[ax], axis=ax, sense=1, color=col, material=material))
            ws.append(utils.wall(self.hi[ax], axis=ax, sense=-1, color=col, material=material))
        return ws

    def randomPoint(self, rng, R, zlo, zhi):
        return (rng.uniform(self.lo[0] + R, self.hi[0] - R), rng.uniform(self.lo[1] + R, self.hi[1] - R),
                rng.uniform(zlo, zhi))

    def lateralFits(self, R):
        return all(self.hi[a] - self.lo[a] > 2 * R for a in (0, 1))

    def contains(self, p, tol=0.):
        return all(self.lo[a] - tol <= p[a] <= self.hi[a] + tol for a in range(2)) and p[2] >= self.lo[2] - tol

    def info(self):
        return {'kind': 'box', 'lo': list(self.lo), 'hi': list(self.hi)}

    topLimited = False


@dataclass
class Cylinder:
    """Vertical cylinder of facets (``geom.facetCylinder``, side and bottom, open top):
    ``center`` = (x, y, z of the floor) [m], radius [m], height [m], ``segments`` sides.
    Grains are placed inside the inscribed circle radius·cos(π/segments)."""
    center: Sequence[float]
    radius: float
    height: float
    segments: int = 24

    def __post_init__(self):
        self.center = [float(x) for x in self.center]
        if len(self.center) != 3:
            raise TypeError('Cylinder.center must have 3 components (x, y, z of the floor)')
        self.radius = _pos('Cylinder.radius', self.radius)
        self.height = _pos('Cylinder.height', self.height)
        if not isinstance(self.segments, int) or self.segments < 5:
            raise ValueError('Cylinder.segments must be an int >= 5, got %r' % (self.segments,))

    @property
    def floor(self):
        return self.center[2]

    @property
    def inner(self):
        return self.radius * math.cos(math.pi / self.segments)

    def area(self):
        return math.pi * self.inner ** 2

    def build(self, material):
        from yade import geom
        c = self.center
        return geom.facetCylinder((c[0], c[1], c[2] + 0.5 * self.height), self.radius, self.height,
                                  segmentsNumber=self.segments, wallMask=6, fixed=True,
                                  color=(0.7, 0.7, 0.7), material=material)

    def randomPoint(self, rng, R, zlo, zhi):
        rmax = self.inner - R
        r = rmax * math.sqrt(rng.uniform())
        t = rng.uniform(0, 2 * math.pi)
        return (self.center[0] + r * math.cos(t), self.center[1] + r * math.sin(t), rng.uniform(zlo, zhi))

    def lateralFits(self, R):
        return self.inner > R

    def contains(self, p, tol=0.):
        return (math.hypot(p[0] - self.center[0], p[1] - self.center[1]) <= self.radius + tol
                and self.floor - tol <= p[2] <= self.floor + self.height + tol)

    def info(self):
        return {'kind': 'cylinder', 'center': self.center[:2], 'radius': self.radius,
                'zlo': self.floor, 'zhi': self.floor + self.height}

    topLimited = True


# ---------------------------------------------------------------- protocol options
@dataclass
class Vibration:
    """Vertical (``axis``) sinusoidal vibration of the container (``VibrationEngine``):
    peak acceleration ``Gamma`` g, ``frequency`` [Hz], ``cycles`` (ramp of ``rampCycles``
    up and down included); after each layer (``perLayer``) and/or once at the end
    (``final``)."""
    Gamma: float = 1.5
    frequency: float = 60.
    cycles: float = 10.
    axis: Sequence[float] = (0, 0, 1)
    perLayer: bool = False
    final: bool = True
    rampCycles: float = 2.

    def __post_init__(self):
        if not (math.isfinite(self.Gamma) and self.Gamma >= 0):
            raise ValueError('Vibration.Gamma must be >= 0, got %r' % (self.Gamma,))
        _pos('Vibration.frequency', self.frequency)
        _pos('Vibration.cycles', self.cycles)
        if not (0 <= self.rampCycles <= self.cycles / 2):
            raise ValueError('Vibration.rampCycles must be in [0, cycles/2], got %r' % (self.rampCycles,))


@dataclass
class Stability:
    """When a layer has settled: ``utils.unbalancedForce() <= unbalancedForce`` and total
    kinetic energy <= ``kineticEnergy`` × (grain weight × mean equivalent diameter)
    (dimensionless). Final rest additionally needs every grain speed <= ``maxVelocity``
    [m/s].  At most ``maxSteps`` steps per settling stage (then a warning in the log)."""
    unbalancedForce: float = 0.05
    kineticEnergy: float = 1e-4
    maxVelocity: float = 5e-3
    maxSteps: int = 200000
    checkEvery: int = 500

    def __post_init__(self):
        _pos('Stability.unbalancedForce', self.unbalancedForce)
        _pos('Stability.kineticEnergy', self.kineticEnergy)
        _pos('Stability.maxVelocity', self.maxVelocity)
        if not isinstance(self.maxSteps, int) or self.maxSteps <= 0:
            raise ValueError('Stability.maxSteps must be an int > 0, got %r' % (self.maxSteps,))


def grainMaterial(young=DEFAULT_YOUNG, density=DEFAULT_DENSITY, friction=DEFAULT_FRICTION,
                  poisson=DEFAULT_POISSON, label=None):
    """FrictMat for grains: Young modulus [Pa], density [kg/m³], friction coefficient."""
    from yade.wrapper import FrictMat
    m = FrictMat(young=young, density=density, poisson=poisson, frictionAngle=math.atan(friction))
    if label:
        m.label = label
    return m


@dataclass
class DepositResult:
    """What :func:`deposit` returns; the packed scene stays in ``O``."""
    bodiesByFamily: dict
    containerIds: list
    container: object
    mixture: object
    spheres: bool
    layers: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)
    steps: int = 0
    seed: int = 0
    atRest: bool = False

    @property
    def familyOf(self):
        """body id -> family index"""
        return {i: k for k, f in enumerate(self.mixture.families) for i in self.bodiesByFamily[f.name]}

    def snapshot(self, O=None):
        from .analysis import snapshot_from_scene
        return snapshot_from_scene(O, container=self.container.info(), families=self.familyOf)

    def info(self):
        return {'spheres': self.spheres, 'seed': self.seed, 'steps': self.steps, 'atRest': self.atRest,
                'n_grains': {k: len(v) for k, v in self.bodiesByFamily.items()},
                'timings': self.timings, 'layers': self.layers, 'container': self.container.info(),
                'mixture': self.mixture.describe()}


# ---------------------------------------------------------------- driver
def _grainGeometry(O, ids):
    pos = np.array([list(O.bodies[i].state.pos) for i in ids]).reshape(-1, 3)
    R = np.array([_bodyRadius(O.bodies[i]) for i in ids])
    return pos, R


def _bodyRadius(b):
    s = b.shape
    return s.radius if hasattr(s, 'radius') else max(s.semiAxes)


def _packTop(O, ids, floor):
    """Pack height above the floor: 98th percentile of grain tops (robust to a few
    bouncing grains), and the highest grain top (m)."""
    if not ids:
        return 0., 0.
    pos, R = _grainGeometry(O, ids)
    tops = pos[:, 2] + R - floor
    return float(np.percentile(tops, 98)), float(tops.max())


def _maxSpeed(O, ids):
    return max((O.bodies[i].state.vel.norm() for i in ids), default=0.)


class _Placer:
    """Grid of bounding spheres of the grains placed in the current slab."""

    def __init__(self, cell):
        self.cell, self.grid, self.items = cell, {}, []

    def _key(self, p):
        return tuple(int(math.floor(x / self.cell)) for x in p)

    def fits(self, p, R, q, s, spheres):
        import ellipack
        from yade.minieigenHP import Vector3
        k = self._key(p)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for j in self.grid.get((k[0] + dx, k[1] + dy, k[2] + dz), ()):
                        pj, Rj, qj, sj = self.items[j]
                        d2 = sum((a - b) ** 2 for a, b in zip(p, pj))
                        if d2 >= (R + Rj) ** 2:
                            continue
                        if spheres:
                            return False
                        if ellipack.overlap(Vector3(*p), q, Vector3(*s), Vector3(*pj), qj, Vector3(*sj)):
                            return False
        return True

    def add(self, p, R, q, s):
        self.items.append((p, R, q, s))
        self.grid.setdefault(self._key(p), []).append(len(self.items) - 1)


def _quat(rot):
    from yade.minieigenHP import Quaternion
    x, y, z, w = rot.as_quat()
    return Quaternion(w, x, y, z)


_OPTION_NAMES = None


def deposit(mixture, container, targetHeight, layerThickness, seed=0, vibration=None, stability=None,
            checkpointDir=None, resume=False, spheres=False, progress=print, dtSafety=0.3,
            accuracy='balanced', damping=DEFAULT_DAMPING, wallMaterial=None, maxTries=2000, O=None):
    """Deposit ``mixture`` into ``container`` layer by layer up to ``targetHeight`` [m].

    :param targetHeight: sets the grain volume: 0.6 × container area × targetHeight (the
        height reached is reported: about targetHeight × 0.6 / φ)
    :param layerThickness: settled thickness of one layer [m]: n = ceil(targetHeight /
        layerThickness) layers of equal grain volume; must be >= 2 × the largest bounding
        radius. Ellipsoids and spheres (same seed) get the same list of grains.
    :param seed: seed of the numpy Generator behind every random choice
    :param vibration: :class:`Vibration` or None (no vibration)
    :param stability: :class:`Stability` (default thresholds: ``Stability()``)
    :param checkpointDir: folder for ``layer_KKK.yade.gz`` + ``state.json`` after each layer;
        with a checkpoint folder every layer continues from the reloaded file, so a run
        resumed with ``resume=True`` is the same as an uninterrupted one
    :param spheres: use volume-equivalent YADE spheres instead of ellipsoids (same sampling)
    :param progress: callable receiving progress lines (None: silent)
    :param dtSafety: O.dt = dtSafety × ``ellipack.criticalTimeStep()``
    :param accuracy: contact-solver preset (``ellipack.engines``)
    :param damping: NewtonIntegrator damping (default 0.3)
    :param maxTries: random positions tried per grain before giving up (ValueError)
    :return: :class:`DepositResult`; the packed scene stays in ``O``
    """
    import ellipack
    from yade import utils
    from yade.wrapper import Omega
    O = O or Omega()
    t_start = time.time()
    # ---- validation
    if not isinstance(mixture, Mixture):
        raise TypeError('mixture must be a Mixture, got %r' % (mixture,))
    if not isinstance(container, (Box, Cylinder)):
        raise TypeError('container must be a Box or a Cylinder, got %r' % (container,))
    targetHeight = _pos('targetHeight', targetHeight)
    layerThickness = _pos('layerThickness', layerThickness)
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
    if vibration is not None and not isinstance(vibration, Vibration):
        raise TypeError('vibration must be a Vibration or None, got %r' % (vibration,))
    stability = Stability() if stability is None else stability
    if not isinstance(stability, Stability):
        raise TypeError('stability must be a Stability, got %r' % (stability,))
    dtSafety = _pos('dtSafety', dtSafety)
    if dtSafety > 1:
        raise ValueError('dtSafety must be <= 1, got %r' % dtSafety)
    if accuracy not in ('fast', 'balanced', 'exact'):
        raise ValueError("accuracy must be 'fast', 'balanced' or 'exact', got %r" % (accuracy,))
    if not (0 <= damping < 1):
        raise ValueError('damping must be in [0, 1), got %r' % (damping,))
    if resume and not checkpointDir:
        raise ValueError('resume=True needs checkpointDir')
    say = progress or (lambda s: None)
    nLayers = int(math.ceil(targetHeight / layerThickness))
    area = container.area()
    floor = container.floor
    fam_names = [f.name for f in mixture.families]

    state_path = os.path.join(checkpointDir, 'state.json') if checkpointDir else None
    resumed = bool(resume and state_path and os.path.exists(state_path))
    if resumed:
        with open(state_path) as fh:
            st = json.load(fh)
        O.load(st['file'])
        rng, prng = np.random.default_rng(), np.random.default_rng()
        rng.bit_generator.state, prng.bit_generator.state = st['rng'], st['rngPlace']
        byFam, vol_f, cont_ids, layers = st['bodiesByFamily'], st['volumes'], st['containerIds'], st['layers']
        k0, steps, t_layers = st['layer'] + 1, st['steps'], st['elapsed']
        say('resumed from %s after layer %d' % (st['file'], st['layer'] + 1))
    else:
        O.reset()
        # two streams: grain sampling (identical for ellipsoids and spheres) and placement
        rng, prng = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2)]
        wmat = wallMaterial or grainMaterial(label='walls')
        O.materials.append(wmat)
        mats = {}
        for f in mixture.families:
            m = f.material or grainMaterial()
            m.label = 'grains_' + f.name
            O.materials.append(m)
            mats[f.name] = m
        cont_ids = list(O.bodies.append(container.build(wmat)))
        byFam = {n: [] for n in fam_names}
        vol_f = {n: 0. for n in fam_names}
        layers, k0, steps, t_layers = [], 0, 0, 0.
    weights = np.array([f.volumeFraction for f in mixture.families])
    colors = {f.name: tuple(f.color) if f.color else _PALETTE[k % len(_PALETTE)]
              for k, f in enumerate(mixture.families)}

    def all_ids():
        return [i for n in fam_names for i in byFam[n]]

    def setup_engines(with_vib):
        extra = []
        if with_vib:
            extra = [ellipack.VibrationEngine(ids=cont_ids, Gamma=vibration.Gamma, frequency=vibration.frequency,
                                              cycles=vibration.cycles, rampCycles=vibration.rampCycles,
                                              axis=tuple(vibration.axis), label='vibration')]
        shapes = {'Sphere' if spheres else 'Ellipsoid', 'Wall' if isinstance(container, Box) else 'Facet'}
        O.engines = ellipack.engines(O, shapes=shapes, damping=damping, accuracy=accuracy, extra=extra)
        O.dt = dtSafety * ellipack.criticalTimeStep(O)
        ellipack.checkTimeStep(O, dtSafety * 1.0000001)
        return extra[0] if extra else None

    def weight_scale():
        ids = all_ids()
        if not ids:
            return 1.
        m = sum(O.bodies[i].state.mass for i in ids)
        d = np.mean([2 * (O.bodies[i].state.mass / O.bodies[i].mat.density * 3 / (4 * math.pi)) ** (1. / 3)
                     for i in ids])
        return m * 9.81 * d

    def settle(vib_engine, final=False):
        """Run until stable (and the vibration, if any, is over); return steps run."""
        n = 0
        scale = weight_scale()
        while n < stability.maxSteps:
            O.run(stability.checkEvery, True)
            n += stability.checkEvery
            if vib_engine is not None and not vib_engine.finished:
                continue
            ok = (utils.unbalancedForce() <= stability.unbalancedForce
                  and utils.kineticEnergy() <= stability.kineticEnergy * scale)
            if ok and final:
                ok = _maxSpeed(O, all_ids()) <= stability.maxVelocity
            if ok:
                return n, True
        say('warning: not stable after %d steps (unbalanced force %.3g)' % (n, utils.unbalancedForce()))
        return n, False

    def save_checkpoint(k):
        os.makedirs(checkpointDir, exist_ok=True)
        fn = os.path.join(checkpointDir, 'layer_%03d.yade.gz' % k)
        O.engines = [e for e in O.engines if not isinstance(e, ellipack.VibrationEngine)]   # none in checkpoints
        O.save(fn)
        st = {'file': fn, 'layer': k, 'rng': rng.bit_generator.state, 'rngPlace': prng.bit_generator.state, 'bodiesByFamily': byFam,
              'volumes': vol_f, 'containerIds': cont_ids, 'layers': layers, 'steps': steps,
              'elapsed': t_layers, 'seed': seed, 'spheres': spheres}
        tmp = state_path + '.tmp'
        with open(tmp, 'w') as fh:
            json.dump(st, fh)
        os.replace(tmp, state_path)
        O.load(fn)                                   # both runs continue from the file

    # ---- layers
    k = k0
    h98, htop = _packTop(O, all_ids(), floor)
    if not resumed:
        layers = []
    Vlayer = _PHI_LAYER * area * targetHeight / nLayers
    while k < nLayers:
        t0 = time.time()
        # sample the grains of the layer (volume bookkeeping keeps the fractions)
        grains, Vl = [], 0.
        while Vl < Vlayer:
            Vtot = sum(vol_f.values())
            deficit = weights * (Vtot + 1e-30) - np.array([vol_f[n] for n in fam_names])
            fi = int(np.argmax(deficit)) if Vtot > 0 else int(np.argmax(weights))
            f = mixture.families[fi]
            d = f.diameter.sample(rng)
            s = f.shape.semiAxes(d, rng)
            rot = Rotation.random(random_state=rng)
            v = math.pi / 6 * d ** 3
            vol_f[f.name] += v
            Vl += v
            grains.append((f.name, d, s, rot))
        grains.sort(key=lambda g: -g[1])
        zlo = floor + htop + Rmax * 0.5 + (Rmax if k == 0 else 0.)
        zlo = max(zlo, floor)
        slabH = max(Vl / (_PHI_SLAB * area), 2 * Rmax)
        zhi = zlo + slabH
        if container.topLimited and zhi > floor + container.height:
            raise ValueError('layer %d needs a placement slab up to %.4g m, above the container top %.4g m: '
                             'use thinner layers or a taller container' % (k + 1, zhi, floor + container.height))
        placer = _Placer(2 * Rmax)
        # by label: after a checkpoint reload O.materials holds new instances
        mats = {m.label[len('grains_'):]: m for m in O.materials if m.label.startswith('grains_')}
        new = []
        for name, d, s, rot in grains:
            R = 0.5 * d if spheres else max(s)
            q = _quat(rot)
            for t in range(maxTries):
                if t and t % 100 == 0:              # crowded slab: let it grow upwards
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
                b = utils.sphere(p, 0.5 * d, material=mats[name], color=colors[name])
            else:
                b = ellipack.ellipsoid(p, s, orientation=q, material=mats[name], color=colors[name])
            new.append((name, b))
        ids = O.bodies.append([b for _, b in new])
        for (name, _), i in zip(new, ids):
            byFam[name].append(i)
        vib = setup_engines(vibration is not None and vibration.perLayer)
        n, ok = settle(vib)
        steps += n
        h98, htop = _packTop(O, all_ids(), floor)
        Vg = sum(O.bodies[i].state.mass / O.bodies[i].mat.density for i in all_ids())
        phi = Vg / (area * h98) if h98 > 0 else 0.
        dt_l = time.time() - t0
        t_layers += dt_l
        layers.append({'layer': k + 1, 'grains_added': len(ids), 'grains': len(all_ids()), 'steps': n,
                       'stable': ok, 'height': h98, 'phi_bulk': phi, 'wall_time': dt_l})
        say('layer %d of %d: %d grains (+%d), pack height %.4g m, phi %.3f, %d steps, %.1f s elapsed'
            % (k + 1, nLayers, len(all_ids()), len(ids), h98, phi, n, time.time() - t_start))
        if checkpointDir:
            save_checkpoint(k)
        k += 1
    # ---- final vibration and relaxation
    t0 = time.time()
    if vibration is not None and vibration.final:
        vib = setup_engines(True)
        n, _ = settle(vib)
        steps += n
        say('final vibration: %d steps (Gamma %g, f %g Hz, %g cycles)' % (n, vibration.Gamma,
                                                                          vibration.frequency, vibration.cycles))
    setup_engines(False)
    n, ok = settle(None, final=True)
    steps += n
    t_final = time.time() - t0
    h98, htop = _packTop(O, all_ids(), floor)
    say('final relaxation: %d steps, at rest: %s, max speed %.3g m/s, unbalanced force %.3g, pack height %.4g m'
        % (n, ok, _maxSpeed(O, all_ids()), utils.unbalancedForce(), h98))
    return DepositResult(bodiesByFamily={k_: list(v) for k_, v in byFam.items()}, containerIds=cont_ids,
                         container=container, mixture=mixture, spheres=spheres, layers=layers,
                         timings={'layers': t_layers, 'final': t_final, 'total': time.time() - t_start,
                                  'dt': O.dt, 'steps': steps},
                         steps=steps, seed=int(seed), atRest=ok)
