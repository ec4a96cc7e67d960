"""Foundation: loading, the Ellipsoid shape, its bound, body helper, save/load, layout."""
import math
import subprocess
import sys

import numpy as np
import pytest

import ellipack
from ellipack import ellipsoid, Ellipsoid, Bo1_Ellipsoid_Aabb, EllipsoidBoundGuard
from yade import system
from yade.minieigenHP import Quaternion, Vector3
from yade import utils
from yade.wrapper import (Body, FrictMat, ForceResetter, InsertionSortCollider, InteractionLoop, NewtonIntegrator,
                          Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack, State)

RNG_SEED = 20261213


def random_quaternion(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return Quaternion(*q)


def rotation(q):
    m = q.toRotationMatrix()
    return np.array([[m[i, j] for j in range(3)] for i in range(3)])


# --- loading ---------------------------------------------------------------------------

def test_classes_registered_in_yade():
    import yade.wrapper
    for name in ('Ellipsoid', 'Bo1_Ellipsoid_Aabb'):
        assert hasattr(yade.wrapper, name)
    assert 'Ellipsoid' in system.childClasses('Shape')
    assert 'Bo1_Ellipsoid_Aabb' in system.childClasses('BoundFunctor')
    assert set(ellipack.CLASSES) == {'Ellipsoid', 'Bo1_Ellipsoid_Aabb', 'EllipsoidIGeomFunctor',
                                     'Ig2_Ellipsoid_Ellipsoid_ScGeom', 'Ig2_Sphere_Ellipsoid_ScGeom',
                                     'Ig2_Wall_Ellipsoid_ScGeom', 'Ig2_Box_Ellipsoid_ScGeom',
                                     'Ig2_Facet_Ellipsoid_ScGeom', 'VibrationEngine', 'EllipsoidBoundGuard',
                                     # the same producing ScGeom6D (law='rolling'), and Wall-Sphere's
                                     'Ig2_Ellipsoid_Ellipsoid_ScGeom6D', 'Ig2_Sphere_Ellipsoid_ScGeom6D',
                                     'Ig2_Wall_Ellipsoid_ScGeom6D', 'Ig2_Box_Ellipsoid_ScGeom6D',
                                     'Ig2_Facet_Ellipsoid_ScGeom6D', 'Ig2_Wall_Sphere_ScGeom6D',
                                     'InteractionSorter', 'ContactPointTorque',
                                     # the per-step wake of the parked candidates (doc/performance.md)
                                     'EllipsoidParkingCb'} | (
                                         {'Gl1_Ellipsoid'} if ellipack._buildinfo.HAVE_GL else set())


def test_import_in_fresh_process_twice_and_star():
    code = ("import ellipack, importlib; from ellipack import *; import ellipack as e2; "
            "importlib.reload(e2); "
            "print(sorted(ellipack._ellipack.registeredClasses)); print(Ellipsoid(semiAxes=(1,2,3)).semiAxes)")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert lines[-2] == str(sorted(ellipack.CLASSES))
    assert lines[-1].startswith('Vector3(1,2,3)')


def test_yade_executable_runs_script(tmp_path):
    script = tmp_path / 's.py'
    script.write_text("from ellipack import *\nO.bodies.append(ellipsoid((0,0,0),(1,2,3)))\n"
                      "O.run(3, True)\nprint('ITER', O.iter, O.bodies[0].shape.semiAxes[2])\n")
    out = subprocess.run(['yade', '-n', '-x', str(script)], capture_output=True, text=True, timeout=300,
                         stdin=subprocess.DEVNULL)
    assert out.returncode == 0, out.stderr[-2000:]
    assert 'ITER 3 3.0' in out.stdout


# --- shape validation --------------------------------------------------------------------

@pytest.mark.parametrize('bad', [(0, 1, 1), (1, -1, 1), (1, 1, float('nan')), (float('inf'), 1, 1)])
def test_bad_semi_axes_raise(O, bad):
    with pytest.raises(ValueError, match='semiAxes'):
        ellipsoid((0, 0, 0), bad)
    with pytest.raises(ValueError, match='semiAxes'):
        Ellipsoid(semiAxes=bad)
    e = Ellipsoid(semiAxes=(1, 2, 3))
    with pytest.raises(ValueError, match='semiAxes'):
        e.semiAxes = bad
    assert tuple(e.semiAxes) == (1, 2, 3)   # unchanged by the refused assignment


def test_semi_axes_getter_is_a_copy():
    e = Ellipsoid(semiAxes=(1, 2, 3))
    v = e.semiAxes
    v[0] = -5
    assert e.semiAxes[0] == 1


def test_bad_helper_arguments_raise(O):
    with pytest.raises(TypeError, match='semiAxes'):
        ellipsoid((0, 0, 0), (1, 2))
    with pytest.raises(ValueError, match='center'):
        ellipsoid((0, float('nan'), 0), (1, 1, 1))
    with pytest.raises(ValueError, match='orientation'):
        ellipsoid((0, 0, 0), (1, 1, 1), orientation=(0, 0, 0, 0))
    with pytest.raises(ValueError, match='density'):
        ellipsoid((0, 0, 0), (1, 1, 1), material=FrictMat(density=0))


def test_constructor_unset_shape_and_explicit_semi_axes():
    # Ellipsoid() is the unset shape (NaN), as YADE's Sphere() has radius NaN: YADE's own
    # suite constructs every class without arguments (test_yade_suite.py)
    assert all(math.isnan(x) for x in Ellipsoid().semiAxes)
    with pytest.raises(ValueError, match='semiAxes'):
        Ellipsoid((1, 2))
    with pytest.raises(ValueError, match='both as positional and keyword'):
        Ellipsoid((1, 2, 3), semiAxes=(1, 2, 3))
    with pytest.raises(ValueError, match='at most one positional'):
        Ellipsoid((1, 2, 3), (1, 2, 3))
    assert tuple(Ellipsoid((1, 2, 3)).semiAxes) == (1, 2, 3)
    assert tuple(Ellipsoid(semiAxes=(1, 2, 3), color=(0, 1, 0)).color) == (0, 1, 0)
    e = Ellipsoid()
    with pytest.raises(ValueError, match='semiAxes'):     # an unset shape cannot be set back to NaN
        e.semiAxes = (float('nan'),) * 3
    e.semiAxes = (1, 2, 3)
    assert tuple(e.semiAxes) == (1, 2, 3)


def test_unset_and_set_shapes_round_trip_through_serialization(O):
    O.miscParams = [Ellipsoid(), Ellipsoid((0.5, 1.25, 3.0))]
    O.saveTmp('unset', quiet=True)
    O.reset()
    O.loadTmp('unset', quiet=True)
    unset, full = O.miscParams
    assert all(math.isnan(x) for x in unset.semiAxes)
    assert tuple(full.semiAxes) == (0.5, 1.25, 3.0)


def _unset_body_scene(O, guard):
    """Body 0 with an unset Ellipsoid, body 1 a valid one at the same place (they would overlap)."""
    O.bodies.append(Body(shape=Ellipsoid(), state=State(mass=1, inertia=(1, 1, 1))))
    O.bodies.append(ellipsoid((0, 0, 0), (1, 2, 3)))
    O.engines = ([ForceResetter()] + ([EllipsoidBoundGuard()] if guard else [])
                 + [InsertionSortCollider([Bo1_Ellipsoid_Aabb()], verletDist=0.1),
                    InteractionLoop([ellipack.Ig2_Ellipsoid_Ellipsoid_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                                    [Law2_ScGeom_FrictPhys_CundallStrack()]),
                    NewtonIntegrator()])
    O.dt = 1e-5


def test_unset_shape_in_a_scene_stops_the_guarded_run(O):
    """The guard raises at the first step, before the collider sees the body: nothing moves.
    O.step() (what ellipack's own loops use: scene.settling.runSteps) raises in this thread.
    O.run(n, True) runs the step in YADE's worker thread and re-raises only if that thread
    is still running when pyOmega::wait first looks (YADE 2023.02a, yadeWrapper.cpp: wait()
    returns at once when isRunning() is already false, without reading workerThrew): a race
    of YADE's that a step failing at once can lose, so only its outcome is asserted there."""
    _unset_body_scene(O, guard=True)
    pos = [tuple(b.state.pos) for b in O.bodies]
    with pytest.raises(RuntimeError, match=r'EllipsoidBoundGuard: body #0: Ellipsoid.semiAxes must be finite and > 0.*nan'):
        O.step()
    assert O.iter == 0 and len(O.interactions) == 0
    assert [tuple(b.state.pos) for b in O.bodies] == pos
    try:
        O.run(1, True)
    except RuntimeError as x:
        assert 'EllipsoidBoundGuard: body #0' in str(x)
    O.wait()
    assert O.iter == 0 and len(O.interactions) == 0 and O.bodies[1].bound is None


def test_unset_shape_without_guard_gets_no_bound_and_no_contact(O, capfd):
    _unset_body_scene(O, guard=False)
    O.run(3, True)
    assert O.bodies[0].bound is None and O.bodies[1].bound is not None
    assert len(O.interactions) == 0                       # never a collider pair: no NaN reaches a contact
    assert all(math.isfinite(x) for x in O.bodies[1].state.pos)
    err = capfd.readouterr().err
    assert err.count('body #0 has an Ellipsoid without valid semiAxes') == 1   # said once, not every step
    # an explicit interaction: the functor refuses it (YADE raises), nothing is written
    with pytest.raises(RuntimeError, match='returned false'):
        utils.createInteraction(0, 1)
    with pytest.raises(ValueError, match='semiAxes'):
        ellipack.massProperties(O.bodies[0].shape.semiAxes)


# --- mass, inertia, bounding box ------------------------------------------------------------

def test_mass_and_inertia_closed_form(O):
    rng = np.random.default_rng(RNG_SEED)
    O.materials.append(FrictMat(density=2650, label='sand'))
    for _ in range(50):
        s = rng.uniform(0.01, 1.0, 3)
        b = ellipsoid(rng.uniform(-1, 1, 3), s, orientation=random_quaternion(rng), material='sand')
        m = 2650 * 4 / 3 * math.pi * s[0] * s[1] * s[2]
        a2, b2, c2 = s ** 2
        assert b.aspherical
        assert b.state.mass == pytest.approx(m, rel=1e-14)
        assert np.allclose(list(b.state.inertia), [m / 5 * (b2 + c2), m / 5 * (a2 + c2), m / 5 * (a2 + b2)],
                           rtol=1e-14, atol=0)
        v, mass, inertia = ellipack.massProperties(s, 2650)
        assert mass == pytest.approx(m, rel=1e-14)


def _bound_scene(O, bodies, verletDist=0.0, rotationSafe=True, guard=False):
    """[ForceResetter, (EllipsoidBoundGuard,) InsertionSortCollider, NewtonIntegrator]"""
    O.bodies.append(bodies)
    bo1 = Bo1_Ellipsoid_Aabb(rotationSafe=rotationSafe)
    O.engines = ([ForceResetter()] + ([EllipsoidBoundGuard()] if guard else [])
                 + [InsertionSortCollider([bo1], verletDist=verletDist), NewtonIntegrator()])
    O.dt = 1e-5
    return bo1


def test_tight_box_closed_form_contains_surface_and_touches_faces(O):
    rng = np.random.default_rng(RNG_SEED + 1)
    bodies = []
    for _ in range(40):
        s = rng.uniform(0.05, 1.0, 3)
        bodies.append(ellipsoid(rng.uniform(-5, 5, 3), s, orientation=random_quaternion(rng)))
    _bound_scene(O, bodies)
    O.run(1, True)   # collider runs twice on step 0: the second bounding is the tight one
    O.run(1, True)
    u = rng.normal(size=(4000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    for b in O.bodies:
        R = rotation(b.state.ori)
        s = np.array(b.shape.semiAxes)
        c = np.array(b.state.pos)
        half = np.sqrt(((R * s[None, :]) ** 2).sum(axis=1))
        lo, hi = np.array(b.bound.min), np.array(b.bound.max)
        assert np.allclose(lo, c - half, rtol=0, atol=1e-12)
        assert np.allclose(hi, c + half, rtol=0, atol=1e-12)
        pts = c + (u * s) @ R.T                         # sampled surface points
        assert (pts >= lo - 1e-12).all() and (pts <= hi + 1e-12).all()
        # the extreme surface point along each world axis lies on the face
        M = R @ np.diag(s ** 2) @ R.T
        for i in range(3):
            e = np.zeros(3); e[i] = 1
            p = c + M @ e / math.sqrt(e @ M @ e)
            assert p[i] == pytest.approx(hi[i], abs=1e-12)


def test_aabb_enlarge_factor(O):
    b = ellipsoid((0, 0, 0), (1, 2, 3))
    O.bodies.append(b)
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Ellipsoid_Aabb(aabbEnlargeFactor=1.5)], verletDist=0),
                 NewtonIntegrator()]
    O.run(2, True)
    assert np.allclose(list(b.bound.max), [1.5, 3.0, 4.5], atol=1e-14)


def test_periodic_sheared_cell_box_contains_ellipsoid(O):
    O.periodic = True
    O.cell.hSize = ((10, 3, 0), (0, 10, 0), (0, 0, 10))    # sheared cell
    rng = np.random.default_rng(RNG_SEED + 2)
    bodies = [ellipsoid(rng.uniform(2, 8, 3), rng.uniform(0.1, 1.0, 3), orientation=random_quaternion(rng))
              for _ in range(20)]
    _bound_scene(O, bodies)
    O.run(2, True)
    unshear = np.array([[O.cell.unshearTrsf[i, j] for j in range(3)] for i in range(3)])
    u = rng.normal(size=(3000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    for b in O.bodies:
        R = rotation(b.state.ori)
        s = np.array(b.shape.semiAxes)
        pts = (np.array(b.state.pos) + (u * s) @ R.T) @ unshear.T
        lo, hi = np.array(b.bound.min), np.array(b.bound.max)
        assert (pts >= lo - 1e-12).all() and (pts <= hi + 1e-12).all()
        # tight: the sampled extremes come within 2 % of the box size
        assert np.all(pts.max(axis=0) > hi - 0.02 * (hi - lo))
        assert np.all(pts.min(axis=0) < lo + 0.02 * (hi - lo))


def _needle_overlap(b1, b2, n=400):
    """True if points of b1's long axis lie inside b2 (sufficient for overlap)."""
    R1, R2 = rotation(b1.state.ori), rotation(b2.state.ori)
    s1, s2 = np.array(b1.shape.semiAxes), np.array(b2.shape.semiAxes)
    t = np.linspace(-s1[0], s1[0], n)
    pts = np.array(b1.state.pos) + t[:, None] * R1[:, 0][None, :]
    q = (pts - np.array(b2.state.pos)) @ R2
    return bool((((q / s2) ** 2).sum(axis=1) < 1).any())


def _spinning_needles(O, rotationSafe, guard=False, drift=0.01):
    """Two needles 1.5 apart, tips sweeping through each other's reach; slow common
    drift so the collider (verletDist>0) is not re-run every step (none: spinning in
    place). With ``guard`` an EllipsoidBoundGuard runs before the collider."""
    needles = [ellipsoid((0, 0, 0), (1, 0.05, 0.05), orientation=Quaternion((0, 0, 1), math.pi / 2)),
               ellipsoid((1.5, 0, 0), (1, 0.05, 0.05), orientation=Quaternion((0, 0, 1), math.pi / 2))]
    _bound_scene(O, needles, verletDist=0.05, rotationSafe=rotationSafe, guard=guard)
    collider = O.engines[-2]
    O.engines[-1].gravity = (0, 0, 0)
    O.dt = 1e-4
    for i, b in enumerate(O.bodies):
        b.state.vel = (0, 0, drift)
        w = 2 * math.pi * 50 * (1 if i == 0 else -1)   # 50 rev/s: 1.8° per step
        b.state.angMom = Vector3(0, 0, b.state.inertia[2] * w)
    # Without the guard the pair must already be a candidate when it overlaps. The guard
    # re-runs the collider at the start of the next step, before the InteractionLoop that
    # sees these positions: there the pair must be a candidate after that next step.
    missed = overlapping = 0
    was_overlapping = False
    for step in range(600):
        O.step()
        if guard and was_overlapping and not O.interactions.has(0, 1):
            missed += 1
        was_overlapping = _needle_overlap(O.bodies[0], O.bodies[1]) or _needle_overlap(O.bodies[1], O.bodies[0])
        overlapping += was_overlapping
        if not guard and was_overlapping and not O.interactions.has(0, 1):
            missed += 1
    return overlapping, missed, collider.numAction


def test_spinning_needles_never_miss_a_contact(O):
    overlapping, missed, collider_runs = _spinning_needles(O, rotationSafe=True)
    assert overlapping > 20          # the needles do cross
    assert collider_runs < 100        # the collider runs rarely (verlet mode is really on)
    assert missed == 0


def test_spinning_needles_tight_boxes_would_miss(O):
    # the same scene with tight boxes misses contacts: what rotationSafe protects against
    overlapping, missed, _ = _spinning_needles(O, rotationSafe=False)
    assert overlapping > 20 and missed > 0


@pytest.mark.parametrize('drift', [0.01, 0.0])
def test_spinning_needles_tight_boxes_with_guard_never_miss(O, drift):
    # tight boxes are safe when the guard re-runs the collider as a box is left, also for
    # grains spinning in place (no translation at all for the collider's own trigger)
    overlapping, missed, collider_runs = _spinning_needles(O, rotationSafe=False, guard=True, drift=drift)
    guard = O.engines[1]
    assert overlapping > 20 and missed == 0
    assert guard.nTriggered > 0 and collider_runs >= guard.nTriggered


def test_guard_leaves_resting_tight_boxes_alone_and_cuts_candidates(O):
    # a grain that neither moves nor turns keeps its tight box: no collider run forced
    # (the guard's box is bitwise the bound's); near-touching elongated grains at a
    # 45-degree angle have overlapping sphere boxes but disjoint tight ones
    rng = np.random.default_rng(RNG_SEED + 5)
    counts = {}
    for safe in (True, False):
        O.reset()
        bodies = []
        for i in range(6):
            for j in range(6):
                q = Quaternion((0, 0, 1), math.pi / 4 + 0.1 * rng.uniform(-1, 1))
                bodies.append(ellipsoid((1.2 * i, 1.2 * j, 0), (0.8, 0.15, 0.15), orientation=q))
        _bound_scene(O, bodies, verletDist=0.02, rotationSafe=safe, guard=True)
        O.engines[-1].gravity = (0, 0, 0)
        for b in O.bodies:
            b.state.vel = (1e-4, 0, 0)              # a swept bound, slow drift, no rotation
        for _ in range(50):
            O.step()
        counts[safe] = len(O.interactions)
        assert O.engines[1].nTriggered == 0
        assert not [i for i in O.interactions if i.isReal]
    assert counts[False] < counts[True] / 2


# --- free rigid-body rotation --------------------------------------------------------------

def _free_spin(O, w_body, dt, steps=10000):
    """Torque-free ellipsoid spun with body-frame angular velocity w_body; returns the
    initial and final world angular momentum and kinetic energy, and the final body."""
    O.reset()
    b = ellipsoid((0, 0, 0), (0.3, 0.2, 0.1), orientation=Quaternion((1, 2, 3), 0.7))
    O.bodies.append(b)
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Ellipsoid_Aabb()], verletDist=0.01),
                 NewtonIntegrator(gravity=(0, 0, 0), damping=0)]
    O.dt = dt
    R = rotation(b.state.ori)
    I = np.array(b.state.inertia)
    L0 = R @ (I * w_body)
    b.state.angMom = Vector3(*L0)
    E0 = 0.5 * (I * w_body ** 2).sum()
    O.run(steps, True)
    L = np.array(b.state.angMom)
    Rt = rotation(b.state.ori)
    wb = (Rt.T @ L) / I
    E = 0.5 * (I * wb ** 2).sum()
    return L0, L, E0, E


def test_torque_free_spin_about_principal_axis(O):
    # stable axis (largest inertia): angular momentum and energy conserved to round-off
    L0, L, E0, E = _free_spin(O, np.array([0, 0, 20.0]), 1e-4)
    assert np.allclose(L, L0, rtol=0, atol=1e-13 * np.linalg.norm(L0))
    assert abs(E - E0) / E0 < 1e-12


def test_torque_free_spin_about_generic_axis(O):
    # Angular momentum is conserved exactly (no torque); YADE's aspherical integrator
    # (NewtonIntegrator.exactAsphericalRot) is first order in the energy: over 1e4 steps
    # (|w|dt = 1.8e-3 at dt=1e-4) the drift is < 5e-3 and halves with dt.
    w = np.array([3.0, 15.0, 8.0])
    L0, L, E0, E1 = _free_spin(O, w, 1e-4)
    assert np.allclose(L, L0, rtol=0, atol=1e-13 * np.linalg.norm(L0))
    d1 = abs(E1 - E0) / E0
    _, L, _, E2 = _free_spin(O, w, 0.5e-4, steps=20000)
    d2 = abs(E2 - E0) / E0
    assert d1 < 5e-3
    assert 1.8 < d1 / d2 < 2.2


# --- save / load ---------------------------------------------------------------------------

@pytest.mark.parametrize('ext', ['.xml', '.yade', '.xml.bz2'])
def test_save_load_round_trip(O, tmp_path, ext):
    rng = np.random.default_rng(RNG_SEED + 3)
    O.materials.append(FrictMat(density=1234.5, young=1e7, label='m'))
    for _ in range(5):
        O.bodies.append(ellipsoid(rng.uniform(-1, 1, 3), rng.uniform(0.1, 1, 3), orientation=random_quaternion(rng),
                                  color=rng.uniform(0, 1, 3), wire=True, highlight=True, material='m'))
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Ellipsoid_Aabb(aabbEnlargeFactor=1.25, rotationSafe=False)]),
                 NewtonIntegrator()]
    O.dt = 1.5e-5
    O.run(3, True)
    before = [(b.shape.dict(), b.state.pos, b.state.ori, b.state.vel, b.state.angMom, b.state.mass, b.state.inertia,
               b.aspherical) for b in O.bodies]
    f = str(tmp_path / ('scene' + ext))
    O.save(f)
    O.reset()
    O.load(f)
    after = [(b.shape.dict(), b.state.pos, b.state.ori, b.state.vel, b.state.angMom, b.state.mass, b.state.inertia,
              b.aspherical) for b in O.bodies]
    assert before == after
    assert all(type(b.shape).__name__ == 'Ellipsoid' for b in O.bodies)
    bo1 = O.engines[1].boundDispatcher.functors[0]
    assert isinstance(bo1, Bo1_Ellipsoid_Aabb)
    assert bo1.aabbEnlargeFactor == 1.25 and bo1.rotationSafe is False
    assert 'semiAxes' in O.bodies[0].shape.dict()
    O.run(2, True)   # the loaded scene runs


# --- binary layout -------------------------------------------------------------------------

def test_layout_values_written_in_python_read_back_in_cpp(O):
    O.dt = 1.2345678901234567e-5
    b = ellipsoid((1.25, -2.5, 3.75), (0.3, 0.2, 0.1), color=(0.1, 0.2, 0.3))
    O.bodies.append(ellipsoid((0, 0, 0), (1, 1, 1)))
    O.bodies.append(b)
    b.state.vel = (7.5, -8.25, 9.125)
    probe = ellipack._ellipack._layoutProbe(b.id)
    assert probe['dt'] == O.dt
    assert probe['pos'] == b.state.pos and probe['vel'] == b.state.vel
    assert probe['color'] == b.shape.color and probe['semiAxes'] == b.shape.semiAxes
    assert probe['mass'] == b.state.mass and probe['inertia'] == b.state.inertia
    f = Bo1_Ellipsoid_Aabb(aabbEnlargeFactor=1.75)
    assert ellipack._ellipack._boFunctorEnlargeFactor(f) == 1.75
