"""The deposition protocol: vibration and stability options (plain data, no YADE),
and the settling loop that runs a YADE scene until the stability criterion holds
(:func:`settle` imports YADE when it is called, never at import)."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from ._checks import positive
from .geometry import equivalent_diameter

__all__ = ['Vibration', 'Stability', 'settle', 'runSteps', 'timedSteps', 'DEFAULT_DAMPING', 'DEFAULT_DT_SAFETY', 'GRAVITY']

#: NewtonIntegrator's numerical damping during deposition
DEFAULT_DAMPING = 0.3
#: O.dt = DEFAULT_DT_SAFETY × ellipack.criticalTimeStep() during deposition
DEFAULT_DT_SAFETY = 0.3
#: gravity [m/s²] of the deposition scenes (along -z)
GRAVITY = 9.81


@dataclass
class Vibration:
    """Vertical (``axis``) sinusoidal vibration of the container (``VibrationEngine``):
    peak acceleration ``Gamma`` g, ``frequency`` [Hz], ``cycles`` (ramp of ``rampCycles``
    up and down included); after each layer (``perLayer``) and/or once at the end
    (``final``). ``damping``: NewtonIntegrator's damping while the container vibrates
    (None: the deposit's own ``damping``; numerical damping also damps the grains'
    response to the shaking, doc/validation.md §3)."""
    Gamma: float = 1.5
    frequency: float = 60.
    cycles: float = 10.
    axis: Sequence[float] = (0, 0, 1)
    perLayer: bool = False
    final: bool = True
    rampCycles: float = 2.
    damping: Optional[float] = None

    def __post_init__(self):
        if not (math.isfinite(self.Gamma) and self.Gamma >= 0):
            raise ValueError('Vibration.Gamma must be >= 0, got %r' % (self.Gamma,))
        positive('Vibration.frequency', self.frequency)
        positive('Vibration.cycles', self.cycles)
        if not (0 <= self.rampCycles <= self.cycles / 2):
            raise ValueError('Vibration.rampCycles must be in [0, cycles/2], got %r' % (self.rampCycles,))
        if self.damping is not None and not (isinstance(self.damping, (int, float)) and 0 <= self.damping < 1):
            raise ValueError('Vibration.damping must be None or in [0, 1), got %r' % (self.damping,))


@dataclass
class Stability:
    """When a layer has settled: ``utils.unbalancedForce() <= unbalancedForce`` and total
    kinetic energy <= ``kineticEnergy`` × (grain weight × mean equivalent diameter)
    (dimensionless). Final rest additionally needs every grain speed <= ``maxVelocity``
    [m/s].  At most ``maxSteps`` steps per settling stage (then a warning in the log),
    checked every ``checkEvery`` steps."""
    unbalancedForce: float = 0.05
    kineticEnergy: float = 1e-4
    maxVelocity: float = 5e-3
    maxSteps: int = 200000
    checkEvery: int = 500

    def __post_init__(self):
        positive('Stability.unbalancedForce', self.unbalancedForce)
        positive('Stability.kineticEnergy', self.kineticEnergy)
        positive('Stability.maxVelocity', self.maxVelocity)
        if not isinstance(self.maxSteps, int) or self.maxSteps <= 0:
            raise ValueError('Stability.maxSteps must be an int > 0, got %r' % (self.maxSteps,))
        if not isinstance(self.checkEvery, int) or self.checkEvery <= 0:
            raise ValueError('Stability.checkEvery must be an int > 0, got %r' % (self.checkEvery,))


def max_speed(O, ids):
    """Largest speed of the bodies ``ids`` [m/s] (0 for none)."""
    return max((O.bodies[i].state.vel.norm() for i in ids), default=0.)


def energy_scale(O, ids):
    """Weight × mean equivalent diameter of the grains ``ids`` [J] (1 for none): the
    unit of :attr:`Stability.kineticEnergy`."""
    if not ids:
        return 1.
    from .scene import grain_semi_axes
    m = sum(O.bodies[i].state.mass for i in ids)
    d = float(np.mean(equivalent_diameter([grain_semi_axes(O.bodies[i]) for i in ids])))
    return m * GRAVITY * d


def runSteps(O, n):
    """Advance the scene ``O`` by ``n`` steps in this thread (``O.step()``; the same
    arithmetic as ``O.run(n, True)``). ``O.run(n, True)`` returns through YADE's
    ``pyOmega::wait``, which polls every 40 ms: a run of n steps then ends up to 40 ms
    after its last step, and a timed window comes out in 40 ms quanta."""
    for _ in range(int(n)):
        O.step()


def timedSteps(O, n):
    """:func:`runSteps` of ``n`` steps; returns (wall, CPU time of this process) [s]."""
    w, c = time.perf_counter(), time.process_time()
    runSteps(O, n)
    return time.perf_counter() - w, time.process_time() - c


def settle(O, stability, ids, vibration=None, final=False, say=None):
    """Run the scene ``O`` by ``stability.checkEvery`` steps until the grains ``ids``
    are stable (and the ``vibration`` engine, if any, has finished); with ``final``
    also every grain slower than ``stability.maxVelocity``. At most
    ``stability.maxSteps`` steps (then a warning through ``say``). Returns (steps run,
    stable)."""
    from yade import utils
    n = 0
    scale = energy_scale(O, ids)
    while n < stability.maxSteps:
        runSteps(O, stability.checkEvery)
        n += stability.checkEvery
        if vibration is not None and not vibration.finished:
            continue
        ok = (utils.unbalancedForce() <= stability.unbalancedForce
              and utils.kineticEnergy() <= stability.kineticEnergy * scale)
        if ok and final:
            ok = max_speed(O, ids) <= stability.maxVelocity
        if ok:
            return n, True
    if say:
        say('warning: not stable after %d steps (unbalanced force %.3g)' % (n, utils.unbalancedForce()))
    return n, False
