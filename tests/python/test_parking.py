"""Parked collider candidates (Ig2_Ellipsoid_Ellipsoid_ScGeom.parking, ParkedCandidates.hpp):
a candidate proven apart is skipped by YADE's loop until its bodies could have closed the
margin, and every result stays bitwise the one without parking."""
import hashlib
import math
import os
import struct
import subprocess
import textwrap

import numpy as np
import pytest
import ellipack
from yade.minieigenHP import Quaternion
from yade.wrapper import FrictMat, Ig2_Ellipsoid_Ellipsoid_ScGeom, InteractionLoop

from support import falling_pile

mm = 1e-3


def _pile(O, layers=4):
    """The falling pile of test_interaction_order (support.falling_pile), without the sorter:
    candidates are made, parked, woken and erased all along."""
    falling_pile(O, side=6, layers=layers, sortInteractions=False)


def _functor(O):
    return next(f for e in O.engines if isinstance(e, InteractionLoop) for f in e.geomDispatcher.functors
                if isinstance(f, Ig2_Ellipsoid_Ellipsoid_ScGeom))


def _digest(O):
    """SHA-1 of every body's position, orientation, velocities, force and torque, and of the
    real contacts (ids, normal, depth)."""
    h = hashlib.sha1()
    for b in O.bodies:
        st = b.state
        v = list(st.pos) + [st.ori[i] for i in range(4)] + list(st.vel) + list(st.angVel) + list(O.forces.f(b.id)) + list(O.forces.t(b.id))
        h.update(struct.pack('<%dd' % len(v), *v))
    for i in sorted(O.interactions, key=lambda i: (i.id1, i.id2)):
        h.update(struct.pack('<2i4d', i.id1, i.id2, *i.geom.normal, i.geom.penetrationDepth))
    return h.hexdigest()


def _run(O, steps, parking, every=50):
    """Run from the saved state; the digest every `every` steps, the largest number of pairs
    parked at once, the solves."""
    O.loadTmp('pile')
    f = _functor(O)
    f.parking = parking
    f.resetCounters()
    digests, most = [], 0
    for n in range(steps):
        O.step()
        most = max(most, f.nParked)
        if (n + 1) % every == 0:
            digests.append(_digest(O))
    return digests, most, f.nSolves, f.nWoken, O.interactions.countReal()


def test_parking_changes_no_result(O):
    _pile(O)
    O.saveTmp('pile')
    off = _run(O, 1500, False)
    on = _run(O, 1500, True)
    assert off[1] == 0 and off[3] == 0
    # the same bodies, forces and contacts at every 50th step, bit for bit
    assert on[0] == off[0]
    assert on[4] == off[4] and on[4] > 3
    # and it did something: pairs parked, woken (and some of those made contacts: the
    # contacts are the same), far fewer solves
    assert on[1] > 100 and on[3] > 100
    assert on[2] < 0.8 * off[2]


def _two_at_rest(O, x2, ori2=None):
    """Two prolate ellipsoids (2 x 1 x 1 mm), at rest, no gravity; body 2 at (x2, 0, 0)."""
    mat = FrictMat(young=2e6, poisson=0.3, density=2650, frictionAngle=0.5)
    O.materials.append(mat)
    a = O.bodies.append(ellipack.ellipsoid((0, 0, 0), (2 * mm, 1 * mm, 1 * mm), material=mat))
    b = O.bodies.append(ellipack.ellipsoid((x2, 0, 0), (2 * mm, 1 * mm, 1 * mm), orientation=ori2 or Quaternion((0, 0, 1), 0), material=mat))
    O.engines = ellipack.engines(O, damping=0.3, gravity=(0, 0, 0), verletDist=0.5 * mm)
    O.dt = 1e-6
    f = _functor(O)
    for _ in range(3):
        O.step()
    # a candidate (the boxes overlap through the sweep), apart, parked
    assert len(O.interactions.all()) == 1 and O.interactions.countReal() == 0
    assert f.nParked == 1
    return a, b, f


def test_a_body_moved_from_python_wakes_its_parked_pairs(O):
    """Tip to tip 0.2 mm apart: parked; moved into a 0.1 mm overlap from Python between
    steps, they touch at the next step."""
    a, b, f = _two_at_rest(O, 4.2 * mm)
    O.bodies[b].state.pos = (3.9 * mm, 0, 0)
    O.step()
    i = O.interactions[a, b]
    assert i.isReal and i.geom.penetrationDepth == pytest.approx(0.1 * mm, rel=1e-6)


def test_a_body_turned_in_place_wakes_its_parked_pairs(O):
    """Body 2 side on (long axis along y) 0.2 mm from body 1's tip: parked. Turned in place
    from Python to lie along x, its tip reaches 0.8 mm into body 1: it touches at the next
    step (no translation: only the rotation term of the bound wakes it)."""
    a, b, f = _two_at_rest(O, 3.2 * mm, Quaternion((0, 0, 1), math.pi / 2))
    O.bodies[a].state.ori = Quaternion((0, 0, 1), 0)  # rewritten unchanged: stays parked
    O.step()
    assert f.nParked == 1 and O.interactions.countReal() == 0
    O.bodies[b].state.ori = Quaternion((0, 0, 1), 0)
    O.step()
    i = O.interactions[a, b]
    assert i.isReal and i.geom.penetrationDepth == pytest.approx(0.8 * mm, rel=1e-6)


def _run_pair(O, parking, steps, **engines):
    """The two bodies of the scene at rest but for their velocities, no gravity, dt 1e-5 s:
    `steps` steps with parking on or off; the pair is parked (on) or not (off) after them."""
    O.engines = ellipack.engines(O, damping=0, gravity=(0, 0, 0), **engines)
    O.dt = 1e-5
    f = _functor(O)
    f.parking = parking
    for _ in range(steps):
        O.step()
    assert f.nParked == (1 if parking else 0)
    return f


def _first_contact_after_losing_the_callback(O, parking, lose):
    """Two prolates side by side, 0.12 mm apart (their boxes overlap), closing at 0.028 m/s:
    parked after 20 steps; then parking is switched off and the loop loses its parking
    callback (`lose`); the first step with a contact is returned."""
    q = Quaternion((0, 0, 1), math.pi / 4)
    O.bodies.append(ellipack.ellipsoid((0, 0, 0), (2 * mm, 1 * mm, 1 * mm), orientation=q))
    b = ellipack.ellipsoid((1.5 * mm, -1.5 * mm, 0), (2 * mm, 1 * mm, 1 * mm), orientation=q)
    b.state.vel = (-0.02, 0.02, 0)
    O.bodies.append(b)
    f = _run_pair(O, parking, 20)
    # the documented way: parking off first, which wakes every parked pair at once (a loop
    # that loses its callback with pairs parked leaves them skipped: doc/performance.md)
    f.parking = False
    assert f.nParked == 0
    lose(O)
    for _ in range(1000):
        O.step()
        if O.interactions.countReal():
            return O.iter
    return None


@pytest.mark.parametrize('lose', ['callbacks emptied', 'callbacks reassigned', 'engines replaced'])
def test_parking_off_before_the_loop_loses_its_callback_misses_nothing(O, lose):
    from yade.wrapper import SumIntrForcesCb

    def emptied(O):
        next(e for e in O.engines if isinstance(e, InteractionLoop)).callbacks = []

    def reassigned(O):
        next(e for e in O.engines if isinstance(e, InteractionLoop)).callbacks = [SumIntrForcesCb()]

    def replaced(O):  # a hand-made list: YADE's own engines, no parking callback
        from yade.wrapper import (ForceResetter, InsertionSortCollider, Bo1_Ellipsoid_Aabb, Ip2_FrictMat_FrictMat_FrictPhys,
                                  Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator)
        O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Ellipsoid_Aabb()], verletDist=0.25 * mm),
                     InteractionLoop([Ig2_Ellipsoid_Ellipsoid_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                                     [Law2_ScGeom_FrictPhys_CundallStrack(sphericalBodies=False)]),
                     NewtonIntegrator(damping=0, gravity=(0, 0, 0), exactAsphericalRot=True)]

    how = {'callbacks emptied': emptied, 'callbacks reassigned': reassigned, 'engines replaced': replaced}[lose]
    first = []
    for parking in (False, True):
        O.reset()
        first.append(_first_contact_after_losing_the_callback(O, parking, how))
    assert first[0] is not None and first[1] == first[0]


def test_a_non_unit_orientation_set_from_python_is_not_trusted(O):
    """The rotation bound holds for unit quaternions; a body given |q| = 1.5 (the same
    rotation, a stretched shape matrix) wakes its pairs and touches as without parking."""
    res = []
    for parking in (False, True):
        O.reset()
        O.bodies.append(ellipack.ellipsoid((0, 0, 0), (2 * mm, 0.2 * mm, 0.2 * mm)))
        O.bodies.append(ellipack.ellipsoid((0, 3.5 * mm, 0), (2 * mm, 1 * mm, 1 * mm), orientation=Quaternion((0, 0, 1), math.pi)))
        _run_pair(O, parking, 5, verletDist=2 * mm)
        o = O.bodies[1].state.ori
        O.bodies[1].state.ori = Quaternion(1.5 * o[3], 1.5 * o[0], 1.5 * o[1], 1.5 * o[2])
        O.step()
        res.append(O.interactions.countReal())
    assert res == [1, 1]


def test_semi_axes_changed_from_python_wake_parked_pairs(O):
    a, b, f = _two_at_rest(O, 4.2 * mm)
    O.bodies[a].shape.semiAxes = (2.3 * mm, 1 * mm, 1 * mm)  # 0.1 mm overlap
    O.step()
    i = O.interactions[a, b]
    assert i.isReal and i.geom.penetrationDepth == pytest.approx(0.1 * mm, rel=1e-6)


def test_switching_parking_off_wakes_every_pair(O):
    """Switched off after 300 steps, the functor solves in the next step exactly what it
    solves in that step of a run that never parked."""
    _pile(O, layers=2)
    O.saveTmp('pile')
    solves = []
    for parking in (False, True):
        O.loadTmp('pile')
        f = _functor(O)
        f.parking = parking
        for _ in range(300):
            O.step()
        assert (f.nParked > 10) == parking
        f.parking = False
        f.resetCounters()
        O.step()
        assert f.nParked == 0
        solves.append((f.nSolves, f.nSeparated, f.nIterations, _digest(O)))
    assert solves[1] == solves[0] and solves[0][0] > 10


def test_a_reloaded_scene_continues_as_without_parking(O, tmp_path):
    """Saved while pairs are parked (the parking is not saved), reloaded: the run from the
    file is the same with parking and without. (A run from a file is not bitwise the run that
    went on without saving, parking or not: YADE's collider starts afresh after a load.)"""
    _pile(O, layers=2)
    for _ in range(400):
        O.step()
    assert _functor(O).nParked > 10
    fn = str(tmp_path / 'parked.yade.gz')
    O.save(fn)
    res = []
    for parking in (True, False):
        O.load(fn)
        f = _functor(O)
        f.parking = parking
        most = 0
        for _ in range(300):
            O.step()
            most = max(most, f.nParked)
        res.append((_digest(O), most > 10))
    assert res[0][0] == res[1][0] and res[0][1] and not res[1][1]


_THREADS = textwrap.dedent('''
    import math, sys
    import numpy as np
    import ellipack
    from yade import O, utils
    from yade.wrapper import FrictMat, InteractionLoop
    from yade.minieigenHP import Quaternion
    mm = 1e-3
    rng = np.random.default_rng(5)
    mat = FrictMat(young=2e6, poisson=0.3, density=2650, frictionAngle=0.5)
    O.materials.append(mat)
    O.bodies.append(utils.aabbWalls([(0, 0, 0), (20 * mm, 20 * mm, 60 * mm)], thickness=2 * mm, material=mat))
    for k in range(150):
        c = (2.5 * mm + 5 * mm * (k % 4), 2.5 * mm + 5 * mm * ((k // 4) % 4), 3 * mm + 4 * mm * (k // 16))
        q = rng.normal(size=4); q /= np.linalg.norm(q)
        O.bodies.append(ellipack.ellipsoid(c, (2 * mm, 1.2 * mm, 0.8 * mm), orientation=Quaternion(*q), material=mat))
    O.engines = ellipack.engines(O, damping=0.2)
    O.dt = 0.3 * ellipack.criticalTimeStep(O)
    f = [f for e in O.engines if isinstance(e, InteractionLoop) for f in e.geomDispatcher.functors if hasattr(f, 'nParked')][0]
    f.parking = sys.argv[1] == 'on'
    most = 0
    for n in range(3000):
        O.step()
        most = max(most, f.nParked)
    print('POS', most, ' '.join('%.17g' % x for b in O.bodies if b.dynamic for x in b.state.pos))
''')


def test_two_threads_park_and_give_the_same_result(tmp_path):
    """With two OpenMP threads (each parks into its own list) the pour is the one without
    parking, to the round-off of the threads' force sums."""
    script = tmp_path / 'threads.py'
    script.write_text(_THREADS)
    res = {}
    for mode in ('on', 'off'):
        out = subprocess.run(['yade', '-j', '2', '-n', '-x', str(script), mode], capture_output=True, text=True, timeout=600,
                             stdin=subprocess.DEVNULL, env=dict(os.environ))
        assert out.returncode == 0, out.stderr[-3000:]
        line = [l for l in out.stdout.splitlines() if l.startswith('POS')][-1].split()
        res[mode] = (int(line[1]), np.array([float(x) for x in line[2:]]))
    assert res['on'][0] > 5 and res['off'][0] == 0
    assert np.allclose(res['on'][1], res['off'][1], rtol=0, atol=1e-6 * 2 * mm)
