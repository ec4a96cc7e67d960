"""Rolling resistance with a static limit (``ellipack.engines(law='rolling')``).

A prolate spheroid lying on its side, or a sphere, on a plane tilted by θ (gravity tilted,
the floor a YADE Wall) rolls without slipping about its axis of circular cross-section.
Under YADE's cohesive-frictional law without cohesion the contact's bending moment is
limited to η r |Fn| (r = the contact radius: the support distance b), so Newton's laws for
rolling without slipping give the centre's acceleration

    a = g (sin θ − η cos θ) / (1 + I / (m b²)),   I = 0.4 m b² (about the rolling axis),

and no motion at all once η > tan θ (the bending spring holds the grain). The three
numbers are asserted against that formula, for an ellipsoid (ellipack's Wall–Ellipsoid
functor producing ScGeom6D) and for a sphere (ellipack's Ig2_Wall_Sphere_ScGeom6D, which
YADE lacks). Then: with η = 0 the law is the linear law of ``law='frict'`` (same
trajectories in a falling pile), a saved rolling scene continues exactly as the
uninterrupted run, and bad materials raise ValueError.
"""
import math

import numpy as np
import pytest

TAN = 0.05                     # slope tan θ
E, NU, RHO = 2e6, 0.3, 2650.
B = 1e-3                       # semi-axis across the rolling axis (sphere radius) [m]


def _roller(O, shape, eta):
    """One grain at rest on the floor (at its static overlap), gravity tilted by θ along +x."""
    import ellipack
    from ellipack.deposit import grainMaterial
    from yade import utils
    mat = O.materials.append(grainMaterial(young=E, poisson=NU, density=RHO, friction=0.5, rolling=eta))
    O.bodies.append(utils.wall(0, axis=2, sense=1, material=mat))
    th = math.atan(TAN)
    g = 9.81
    if shape == 'ellipsoid':
        # long axis along y, across the slope: it rolls about y
        b = ellipack.ellipsoid((0, 0, B), (B, 2 * B, B), material=mat)
    else:
        b = utils.sphere((0, 0, B), B, material=mat)
    O.bodies.append(b)
    m = b.state.mass
    # static overlap under the normal load: kn = E h (wall and grain radii both h = B)
    b.state.pos = (0, 0, B - m * g * math.cos(th) / (E * B))
    O.engines = ellipack.engines(O, law='rolling', damping=0.0, gravity=(g * math.sin(th), 0, -g * math.cos(th)))
    O.dt = 0.2 * ellipack.criticalTimeStep(O)
    return b, g, th


def _acceleration(O, b):
    """Mean acceleration of the centre along the slope between t = 10 ms and 40 ms."""
    O.run(int(round(0.01 / O.dt)), True)
    x1, t1 = b.state.vel[0], O.time
    O.run(int(round(0.03 / O.dt)), True)
    return (b.state.vel[0] - x1) / (O.time - t1)


@pytest.mark.parametrize('shape', ['ellipsoid', 'sphere'])
def test_free_rolling_matches_newton(O, shape):
    b, g, th = _roller(O, shape, eta=0.0)
    a = _acceleration(O, b)
    expected = g * math.sin(th) / 1.4
    assert abs(a / expected - 1) < 0.02, (a, expected)
    # it rolls (spins at v / b about the rolling axis), it does not slide
    axis = 1
    assert abs(abs(b.state.angVel[axis]) * B / b.state.vel[0] - 1) < 0.02


@pytest.mark.parametrize('shape', ['ellipsoid', 'sphere'])
def test_rolling_resistance_at_its_limit_slows_rolling(O, shape):
    eta = 0.5 * TAN
    b, g, th = _roller(O, shape, eta=eta)
    a = _acceleration(O, b)
    expected = g * (math.sin(th) - eta * math.cos(th)) / 1.4
    assert abs(a / expected - 1) < 0.03, (a, expected)


@pytest.mark.parametrize('shape', ['ellipsoid', 'sphere'])
def test_rolling_resistance_above_the_slope_holds_the_grain(O, shape):
    b, g, th = _roller(O, shape, eta=2 * TAN)
    x0 = b.state.pos[0]
    xs = []
    for k in range(50):
        O.run(int(round(0.001 / O.dt)), True)
        xs.append(b.state.pos[0] - x0)
    free = 0.5 * g * math.sin(th) / 1.4 * O.time ** 2          # 4.4e-4 m of free rolling in 50 ms
    # the elastic rolling and shear springs take the load (undamped: the grain oscillates
    # about that equilibrium by nanometres) and nothing creeps: the second 25 ms move it
    # no further than the first
    assert max(abs(x) for x in xs) < 1e-3 * free
    assert abs(np.mean(xs[25:]) - np.mean(xs[:25])) < 1e-4 * free
    assert all(type(i.geom).__name__ == 'ScGeom6D' for i in O.interactions if i.isReal)


def _pile(O, law, n=24, seed=5, eta=0.0):
    import ellipack
    from ellipack.deposit import grainMaterial
    from yade import utils
    from yade.minieigenHP import Quaternion
    rng = np.random.default_rng(seed)
    kw = {'rolling': eta} if law == 'rolling' else {}
    mat = O.materials.append(grainMaterial(young=E, poisson=NU, density=RHO, friction=0.5, **kw))
    L = 6e-3
    for ax, pos, sense in ((0, 0, 1), (0, L, -1), (1, 0, 1), (1, L, -1), (2, 0, 1)):
        O.bodies.append(utils.wall(pos, axis=ax, sense=sense, material=mat))
    for k in range(n):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        c = (1.5e-3 + 3e-3 * (k % 2) + rng.uniform(-2e-4, 2e-4), 1.5e-3 + 3e-3 * ((k // 2) % 2) + rng.uniform(-2e-4, 2e-4),
             1.3e-3 + 2.6e-3 * (k // 4))
        i = O.bodies.append(ellipack.ellipsoid(c, (1.26e-3, 0.63e-3, 0.63e-3), orientation=Quaternion(*q), material=mat))
        O.bodies[i].state.vel = tuple(rng.uniform(-0.5, 0.5, 3))   # thrown: impacts, sliding, rolling from the start
    O.engines = ellipack.engines(O, law=law, damping=0.3)
    O.dt = 0.3 * ellipack.criticalTimeStep(O)


def _state(O):
    return np.array([list(b.state.pos) + list(b.state.angVel) for b in O.bodies if b.dynamic])


def _run_pile(O, law, eta=0.0, steps=2500):
    O.reset()
    _pile(O, law, eta=eta)
    pairs = set()
    for k in range(steps // 100):
        O.run(100, True)
        pairs |= {(i.id1, i.id2) for i in O.interactions if i.isReal}
    return _state(O), pairs


def test_zero_resistance_is_the_linear_law(O):
    ref, pairs = _run_pile(O, 'frict')
    assert len(pairs) >= 10                # grains hit walls and each other, slide and spin
    got, pairs0 = _run_pile(O, 'rolling', eta=0.0)
    assert pairs0 == pairs
    # the same dynamics up to round-off (the two laws add the same terms in another order;
    # a tumbling pile amplifies 1e-16 by ~1e3 in these 2500 steps)
    assert np.abs(got[:, :3] - ref[:, :3]).max() < 1e-12                          # m, of mm-sized grains
    assert np.abs(got[:, 3:] - ref[:, 3:]).max() < 1e-6                           # rad/s, of ~10 rad/s
    # and a real rolling resistance changes them, far beyond that round-off
    res, _ = _run_pile(O, 'rolling', eta=0.1)
    assert np.abs(res[:, 3:] - ref[:, 3:]).max() > 1e-2


def test_rolling_scene_reloads_exactly(O, tmp_path):
    """The saved scene holds the whole contact state (ScGeom6D orientations, the
    incremental bending and twisting moments): the next steps from the file equal those
    of the run that saved it. (Later, the collider, rebuilt from scratch on load, creates
    candidates at other steps and the warm starts differ in round-off: as for every law,
    exact continuation means continuing from the file, as ``deposit``'s checkpoints do.)"""
    _pile(O, 'rolling', eta=0.1)
    O.run(9000, True)
    assert any(type(i.geom).__name__ == 'ScGeom6D' and np.linalg.norm(i.phys.moment_bending) > 0
               for i in O.interactions if i.isReal)
    f = str(tmp_path / 'rolling.yade.gz')
    O.save(f)
    O.run(3, True)
    straight = _state(O)
    O.load(f)
    O.run(3, True)
    assert np.array_equal(_state(O), straight)


def test_materials_must_match_the_law(O):
    import ellipack
    from ellipack.deposit import grainMaterial
    from yade import utils
    frict = O.materials.append(grainMaterial())
    O.bodies.append(utils.wall(0, axis=2, sense=1, material=frict))
    O.bodies.append(ellipack.ellipsoid((0, 0, 2e-3), (1e-3, 2e-3, 1e-3), material=frict))
    with pytest.raises(ValueError, match="law='rolling' needs every body's material"):
        ellipack.engines(O, law='rolling')
    rolling = O.materials.append(grainMaterial(rolling=0.1))
    O.bodies[1].mat = O.materials[rolling]
    O.bodies[0].mat = O.materials[rolling]
    with pytest.raises(ValueError, match="use law='rolling'"):
        ellipack.engines(O, law='frict')
    for bad in ({'rolling': -0.1}, {'rolling': float('nan')}, {'twisting': 0.1}, {'rolling': 0.1, 'rollingStiffness': -1}):
        with pytest.raises(ValueError, match='grainMaterial'):
            grainMaterial(**bad)


def test_vibration_damping_is_checked():
    from ellipack.deposit import Vibration
    assert Vibration(damping=0.05).damping == 0.05
    for bad in (1.0, -0.1, float('nan'), 'x'):
        with pytest.raises(ValueError, match='Vibration.damping'):
            Vibration(damping=bad)
