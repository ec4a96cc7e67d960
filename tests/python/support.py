"""Helpers shared by the Python tests (not a test file itself)."""
import os
import textwrap

# a sitecustomize that makes YADE (and ellipack's YADE extension) unimportable, as on
# a laptop without YADE; on PYTHONPATH it also reaches the xvfb-run child of render_png
NO_YADE = textwrap.dedent('''
    import sys

    class _NoYade:
        def find_spec(self, name, path=None, target=None):
            if name == 'yade' or name.startswith('yade.') or name == 'ellipack._ellipack':
                raise ImportError('no YADE on this machine (test)')
            return None

    sys.meta_path.insert(0, _NoYade())
''')


def no_yade_env(folder):
    """An environment for a child Python in which YADE cannot be imported (a
    sitecustomize in ``folder`` first on PYTHONPATH)."""
    (folder / 'sitecustomize.py').write_text(NO_YADE)
    return dict(os.environ, PYTHONPATH=str(folder) + os.pathsep + os.environ.get('PYTHONPATH', ''))


class Stop(Exception):
    """Raised by :func:`interrupt_at` to cut a run short (a simulated interruption)."""


def interrupt_at(prefix):
    """A ``progress`` callable that raises :class:`Stop` at the first line starting with
    ``prefix`` (e.g. ``'layer 2 of'``): a deposition interrupted there."""
    def progress(line):
        if line.startswith(prefix):
            raise Stop()
    return progress


def falling_pile(O, seed=7, side=7, layers=5, cell=2.8e-3, speed=0.1, sortInteractions=True):
    """Ellipsoids (prolate and oblate, random orientations) on a jittered lattice above
    the floor of a box of walls, thrown at random (``speed`` [m/s] per component): they
    collide, fall (gravity 100 m/s², to be quick) and pile up, so the collider creates and
    erases interactions all along. Ids follow the lattice in a random order, as in a
    deposited layer. (Tests of the interaction order and of the parking.)"""
    import math
    import numpy as np
    import ellipack
    from yade import utils
    from yade.minieigenHP import Quaternion
    from yade.wrapper import FrictMat
    mm = 1e-3
    rng = np.random.default_rng(seed)
    mat = FrictMat(young=2e6, poisson=0.3, density=2650, frictionAngle=math.atan(0.5))
    O.materials.append(mat)
    L = side * cell
    O.bodies.append([utils.wall(0, axis=2, sense=1, material=mat)]
                    + [utils.wall(x, axis=a, sense=s, material=mat) for a in (0, 1) for x, s in ((0, 1), (L, -1))])
    sites = [(i, j, k) for i in range(side) for j in range(side) for k in range(layers)]
    rng.shuffle(sites)
    bodies = []
    for n, (i, j, k) in enumerate(sites):
        pos = (np.array((i, j, k)) + 0.5 + rng.uniform(-0.1, 0.1, 3)) * cell
        s = (1.3 * mm, 0.65 * mm, 0.65 * mm) if n % 2 else (1.2 * mm, 1.2 * mm, 0.6 * mm)
        q = Quaternion(tuple(rng.normal(size=3)), rng.uniform(0, 2 * math.pi))
        b = ellipack.ellipsoid(tuple(pos), s, orientation=q, material=mat)
        b.state.vel = tuple(rng.normal(0, speed, 3))
        bodies.append(b)
    O.bodies.append(bodies)
    O.engines = ellipack.engines(O, damping=0.3, gravity=(0, 0, -100), sortInteractions=sortInteractions)
    O.dt = 0.3 * ellipack.criticalTimeStep(O)
