"""Ellipsoid contacts inside YADE: physics scenes with assertions on numbers."""
import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import ellipack
from ellipack import ellipsoid, engines, criticalTimeStep
from yade import utils, geom
from yade.minieigenHP import Quaternion, Vector3
from yade.wrapper import (FrictMat, ForceResetter, InsertionSortCollider, InteractionLoop, NewtonIntegrator,
                          Bo1_Sphere_Aabb, Bo1_Box_Aabb, Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_FrictPhys,
                          Law2_ScGeom_FrictPhys_CundallStrack, HarmonicMotionEngine, Ig2_Ellipsoid_Ellipsoid_ScGeom,
                          Ig2_Sphere_Ellipsoid_ScGeom, Bo1_Ellipsoid_Aabb, Sphere)

from time_step_reference import brute_time_step_length, spheroid_time_step_length

SEED = 4242


def engine(O, cls):
    """The first engine of class ``cls`` (engine lists with ellipsoids start with a guard)."""
    return next(e for e in O.engines if isinstance(e, cls))


def rot(q):
    m = q.toRotationMatrix()
    return np.array([[m[i, j] for j in range(3)] for i in range(3)])


def support_height(b):
    """Support distance of an ellipsoid body along -z (its lowest point below the centre)."""
    R = rot(b.state.ori)
    s = np.array(b.shape.semiAxes)
    return math.sqrt(((R[2, :] * s) ** 2).sum())


def settle(O, maxSteps, chunk=2000, unbalanced=1e-4):
    for _ in range(maxSteps // chunk):
        O.run(chunk, True)
        if utils.unbalancedForce() < unbalanced and max(b.state.vel.norm() for b in O.bodies if b.dynamic) < 1e-4:
            return True
    return False


def material(O, young=1e7, friction=0.5, density=2650.):
    O.materials.append(FrictMat(young=young, poisson=0.3, density=density, frictionAngle=friction, label='grain'))


# 1 ---------------------------------------------------------------------------------------
@pytest.mark.parametrize('k', range(4))
def test_ellipsoid_settles_on_wall_at_support_distance_with_weight(O, k):
    rng = np.random.default_rng(SEED + k)
    material(O, young=1e6)
    O.bodies.append(utils.wall(0, axis=2, sense=1))
    q = rng.normal(size=4)
    b = ellipsoid((0, 0, 0.3), (0.1, 0.06, 0.035), orientation=Quaternion(*(q / np.linalg.norm(q))))
    O.bodies.append(b)
    O.engines = engines(damping=0.4)
    O.dt = 0.3 * criticalTimeStep()
    assert settle(O, 60000)
    i = O.interactions[0, 1]
    weight = b.state.mass * 9.81
    assert O.forces.f(0)[2] == pytest.approx(-weight, rel=1e-4)
    pd = i.geom.penetrationDepth
    assert 0 < pd < 2e-2 * 0.035                      # small overlap of the linear law
    assert pd == pytest.approx(weight / i.phys.kn, rel=1e-3)
    # centre height = exact support distance along the wall normal (from the orientation)
    # minus the overlap that carries the weight in the linear law (weight / kn)
    assert b.state.pos[2] == pytest.approx(support_height(b) - weight / i.phys.kn, abs=1e-3 * pd)
    assert list(i.geom.normal) == [0, 0, 1]
    assert i.geom.contactPoint[2] == pytest.approx(-pd / 2, abs=1e-12)


# 2 ---------------------------------------------------------------------------------------
def test_ellipsoid_on_its_tip_falls_and_lies_flat(O):
    material(O, young=1e6)
    O.bodies.append(utils.wall(0, axis=2, sense=1))
    a, c = 0.1, 0.03
    tilt = math.radians(5)
    b = ellipsoid((0, 0, a - 1e-6), (c, c, a), orientation=Quaternion((1, 0, 0), tilt))
    O.bodies.append(b)
    O.engines = engines(damping=0.2)
    O.dt = 0.3 * criticalTimeStep()
    z0 = b.state.pos[2]
    assert settle(O, 200000)
    axis = rot(b.state.ori)[:, 2]
    assert abs(axis[2]) < 1e-3                        # long axis horizontal
    assert support_height(b) == pytest.approx(c, rel=1e-6)    # lowest centre of mass: resting on a short axis
    pd = O.interactions[0, 1].geom.penetrationDepth
    assert b.state.pos[2] == pytest.approx(c - pd, abs=1e-9)
    assert z0 - b.state.pos[2] > 0.06


# 3 ---------------------------------------------------------------------------------------
SPHERE_LIMIT_SCRIPT = textwrap.dedent('''
    import json, math, numpy as np
    import ellipack
    from ellipack import ellipsoid, engines
    from yade import O, utils
    from yade.wrapper import *

    def run(mode, settleSteps):
        O.reset()
        O.materials.append(FrictMat(young=1e6, poisson=0.3, density=2650, frictionAngle=0.4))
        rng = np.random.default_rng(7)
        O.bodies.append(utils.aabbWalls([(0, 0, 0), (0.2, 0.2, 1.0)], thickness=0.02))
        r = 0.01
        pts = []
        while len(pts) < 200:
            p = rng.uniform([r, r, r], [0.2 - r, 0.2 - r, 0.9])
            if all(np.linalg.norm(p - q) > 2.05 * r for q in pts):
                pts.append(p)
        radii = rng.uniform(0.8, 1.2, len(pts)) * r
        for p, rr in zip(pts, radii):
            b = utils.sphere(p, rr, color=(1, 0, 0)) if mode == 'sphere' else ellipsoid(p, (rr, rr, rr))
            if mode == 'ellipsoid-spherical-rotation':
                b.aspherical = False
            O.bodies.append(b)
        for b in O.bodies:
            if b.dynamic:
                b.state.vel = tuple(rng.normal(0, 0.05, 3))
        shapes = {'Box', 'Sphere'} if mode == 'sphere' else {'Box', 'Ellipsoid'}
        O.engines = engines(shapes=shapes, damping=0.4, verletDist=0.25 * r)
        if mode == 'sphere':   # same kinematics as the ellipsoid functors: no ratcheting correction
            for f in [e for e in O.engines if type(e).__name__ == 'InteractionLoop'][0].geomDispatcher.functors:
                f.avoidGranularRatcheting = False
        O.dt = 1e-4
        grains = [b for b in O.bodies if b.dynamic]
        traj = []
        for k in range(10):
            O.run(100, True)
            traj.append([list(b.state.pos) for b in grains])
        for k in range(settleSteps // 4000):
            O.run(4000, True)
            if utils.unbalancedForce() < 0.01:
                break
        from ellipack import analysis
        from ellipack.scene import snapshotFromScene
        snap = snapshotFromScene(O, container={'kind': 'box', 'lo': (0, 0, 0), 'hi': (0.2, 0.2, 1.0)})
        # the pack is ~3.5 diameters high: a window over the lower 2 diameters (walls included,
        # the same for both runs)
        phi = analysis.packing_fraction(snap, window=((0, 0, 0.002), (0.2, 0.2, 0.022)))
        contacts = [i for i in O.interactions if i.isReal and O.bodies[i.id1].dynamic and O.bodies[i.id2].dynamic]
        out = {'traj': traj, 'phi': phi, 'z': 2 * len(contacts) / len(grains), 'unb': utils.unbalancedForce()}
        if mode != 'sphere':
            # every grain-grain contact of the settled pack against the sphere closed form:
            # one more step with the integrator off, so that the geometry is of these positions
            [e for e in O.engines if type(e).__name__ == 'NewtonIntegrator'][0].dead = True
            O.step()
            err = 0.0
            for i in O.interactions:
                b1, b2 = O.bodies[i.id1], O.bodies[i.id2]
                if not (i.isReal and b1.dynamic and b2.dynamic):
                    continue
                d = np.array(b2.state.pos) - np.array(b1.state.pos)
                dist = np.linalg.norm(d)
                depth = b1.shape.semiAxes[0] + b2.shape.semiAxes[0] - dist
                err = max(err, abs(i.geom.penetrationDepth - depth) / r,
                          np.abs(np.array(i.geom.normal) - d / dist).max())
            out['geomErr'] = err
        return out

    res = {m: run(m, 40000) for m in ('sphere', 'ellipsoid-spherical-rotation', 'ellipsoid')}
    print('RESULT', json.dumps(res))
''')


def test_sphere_limit_deposition_reproduces_yade_spheres(tmp_path):
    script = tmp_path / 'sphere_limit.py'
    script.write_text(SPHERE_LIMIT_SCRIPT)
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    import json
    res = json.loads([l for l in out.stdout.splitlines() if l.startswith('RESULT')][-1][len('RESULT '):])
    sph, same, ell = (np.array(res[m]['traj']) for m in ('sphere', 'ellipsoid-spherical-rotation', 'ellipsoid'))
    r = 0.01
    # with YADE's spherical rotation integrator, the ellipsoid functors reproduce YADE's
    # sphere functors to round-off through the first 1000 steps (falls, impacts, friction)
    assert np.abs(sph - same).max() < 1e-10 * r
    # with the aspherical integrator (isotropic inertia) the spin is integrated at another
    # time level; impacts amplify the difference: trajectories stay within 5e-3 r
    # (measured 1.4e-3 r) over the same steps
    assert np.abs(sph - ell).max() < 5e-3 * r
    # end state, all three runs settled. Once round-off has grown each run is another
    # realisation, so a packing fraction is compared within the scatter between seeds:
    # measured with this script over the placement seeds 1, 2, 3, 4, 5, 7 (mean ± sd):
    # spheres phi 0.5292 ± 0.0032 (seed 7: 0.5277); ellipsoids with YADE's spherical
    # integrator minus spheres +0.0004 ± 0.0035 (standard error 0.0014; seed 7: +0.0039),
    # within 3 sd; Z within 8 %. A 3 % error in the ellipsoids' volume fails this (the former
    # bound, 3 × 0.0162 on the aspherical run, allowed 9 % of phi and passed it).
    same = res['ellipsoid-spherical-rotation']
    assert abs(same['phi'] - res['sphere']['phi']) <= 3 * 0.0035
    assert abs(res['sphere']['phi'] - 0.5292) <= 3 * 0.0032
    # the aspherical integrator's packs scatter three times as much (ellipsoid minus sphere
    # +0.0004 ± 0.0115): one seed cannot test their packing fraction; their settled contacts
    # are checked one by one against the sphere closed form (measured 5e-16), as are the others
    assert same['geomErr'] < 1e-12 and res['ellipsoid']['geomErr'] < 1e-12
    for m in ('ellipsoid-spherical-rotation', 'ellipsoid'):
        assert res[m]['z'] == pytest.approx(res['sphere']['z'], rel=0.1)
        assert res[m]['unb'] < 0.05
    assert res['sphere']['unb'] < 0.05


# 4 ---------------------------------------------------------------------------------------
def _collision(O, dt, oblique):
    O.reset()
    O.materials.append(FrictMat(young=1e7, poisson=0.3, density=2650, frictionAngle=0))
    b1 = ellipsoid((0, 0, 0), (0.1, 0.05, 0.03), orientation=Quaternion((0, 1, 1), 0.4))
    b2 = ellipsoid((0.3, 0.04 if oblique else 0, 0.02 if oblique else 0), (0.08, 0.04, 0.06),
                   orientation=Quaternion((1, 0, 1), 1.1) if oblique else Quaternion.Identity)
    O.bodies.append([b1, b2])
    b1.state.vel = (0.5, 0, 0)
    b2.state.vel = (-0.3, 0, 0)
    O.engines = engines(gravity=(0, 0, 0), damping=0)
    O.dt = dt

    def totals():
        P = sum((b.state.mass * np.array(b.state.vel) for b in O.bodies), np.zeros(3))
        L = sum((np.cross(np.array(b.state.pos), b.state.mass * np.array(b.state.vel)) + np.array(b.state.angMom)
                 for b in O.bodies), np.zeros(3))
        E = sum(0.5 * b.state.mass * b.state.vel.squaredNorm() + 0.5 * b.state.angVel.dot(b.state.angMom)
                for b in O.bodies)
        return P, L, E
    P0, L0, E0 = totals()
    touched = False
    for _ in range(40000):
        O.step()
        real = O.interactions.has(0, 1) and O.interactions[0, 1].isReal
        if touched and not real:
            break                       # end of the first impact
        touched = touched or real
    assert touched and not real
    P, L, E = totals()
    return P0, L0, E0, P, L, E


@pytest.mark.parametrize('oblique', [False, True])
def test_elastic_collision_conserves_momentum_and_energy(O, oblique):
    P0, L0, E0, P, L, E1 = _collision(O, 2e-5, oblique)
    scale = np.linalg.norm(P0) + 0.1
    assert np.allclose(P, P0, rtol=0, atol=1e-13 * scale)
    assert np.allclose(L, L0, rtol=0, atol=1e-12 * (np.linalg.norm(L0) + 0.1))
    if oblique:   # an eccentric contact makes the bodies spin
        assert max(np.linalg.norm(np.array(b.state.angVel)) for b in O.bodies) > 0.1
    err1 = abs(E1 / E0 - 1)
    *_, E2 = _collision(O, 1e-5, oblique)
    err2 = abs(E2 / E0 - 1)
    assert err1 < 2e-3
    assert err2 < 0.7 * err1 or err2 < 1e-6


# 5 ---------------------------------------------------------------------------------------
@pytest.mark.parametrize('container', ['box', 'cylinder'])
def test_shaken_ellipsoids_never_leave_container(O, container):
    material(O, young=1e6)
    rng = np.random.default_rng(SEED)
    R, H = 0.1, 0.3
    if container == 'box':
        walls = utils.aabbWalls([(-R, -R, 0), (R, R, H)], thickness=0.02)
    else:
        walls = geom.facetCylinder((0, 0, H / 2), R, H, segmentsNumber=24, wallMask=7)
    ids = O.bodies.append(walls)
    n = 0
    while n < 60:
        p = rng.uniform([-0.7 * R, -0.7 * R, 0.03], [0.7 * R, 0.7 * R, H - 0.03])
        q = rng.normal(size=4)
        O.bodies.append(ellipsoid(p, (0.02, 0.01, 0.006), orientation=Quaternion(*(q / np.linalg.norm(q)))))
        n += 1
    shaker = HarmonicMotionEngine(ids=ids, A=(0.005, 0.003, 0.008), f=(20, 15, 25), fi=(0, 0, 0))
    O.engines = engines(damping=0.1, extra=[shaker])
    O.dt = 0.3 * criticalTimeStep()
    grains = [b for b in O.bodies if b.shape.__class__.__name__ == 'Ellipsoid']
    lo_z = 0
    mean_speed = []
    for _ in range(30):
        O.run(500, True)
        for b in grains:
            x, y, z = b.state.pos
            if container == 'box':
                assert abs(x) < R + 0.02 and abs(y) < R + 0.02
            else:
                assert math.hypot(x, y) < R + 0.01
            assert z > lo_z - 0.02
        mean_speed.append(np.mean([b.state.vel.norm() for b in grains]))
    # really shaken: over the last 10 checks (t = 0.84..1.26 s) the grains keep a mean
    # speed of the order of the walls' speed amplitude (0.28..1.26 m/s): measured median
    # 0.73 (box) and 0.65 m/s (cylinder); with the shaker off the same scene has settled
    # to below 5e-4 m/s by then (scratch run of this scene, 2026-12-16)
    assert np.median(mean_speed[-10:]) > 0.05


# 6 ---------------------------------------------------------------------------------------
@pytest.mark.parametrize('mode', ['sphere', 'ellipsoid'])
def test_sphere_ellipsoid_contact_matches_constructed_geometry(O, mode):
    """A sphere (a YADE Sphere, or an ellipsoid with equal axes) of radius r placed on
    the outward normal n0 of an ellipsoid's surface point x0, its centre at distance
    r - delta from x0: for a convex body x0 is the point nearest the centre, so the
    penetration depth is delta, the normal (from the sphere, id1, to the ellipsoid) is
    -n0 and the contact point is x0 - delta/2 n0, midway between the surfaces
    (constructed forward: no distance solver in the expectation)."""
    rng = np.random.default_rng(SEED + 9)
    for _ in range(20):
        r = rng.uniform(0.02, 0.1)
        s = rng.uniform(0.02, 0.12, 3)
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        Rm = rot(Quaternion(*q))
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        x0 = Rm @ (s * u)                                  # on the surface (centre at 0)
        n0 = Rm @ (u / s)
        n0 /= np.linalg.norm(n0)                           # outward normal there
        delta = rng.uniform(1e-3, 0.3) * r
        c = x0 + (r - delta) * n0
        O.reset()
        material(O)
        sph = utils.sphere(tuple(c), r) if mode == 'sphere' else ellipsoid(tuple(c), (r, r, r))
        O.bodies.append([sph, ellipsoid((0, 0, 0), s, orientation=Quaternion(*q))])
        O.engines = engines(shapes={'Sphere', 'Ellipsoid'} if mode == 'sphere' else {'Ellipsoid'}, accuracy='exact')
        g = utils.createInteraction(0, 1).geom
        tol = 1e-9 * s.max()
        assert g.penetrationDepth == pytest.approx(delta, abs=tol)
        assert np.allclose(np.array(g.normal), -n0, atol=1e-9)
        assert np.allclose(np.array(g.contactPoint), x0 - 0.5 * delta * n0, atol=tol)
        assert g.refR1 == pytest.approx(r, rel=1e-12)


# 7 ---------------------------------------------------------------------------------------
def test_spinning_needles_contacts_found_with_full_engine_list(O):
    material(O, friction=0)
    needles = [ellipsoid((0, 0, 0), (1, 0.05, 0.05), orientation=Quaternion((0, 0, 1), math.pi / 2)),
               ellipsoid((1.5, 0, 0), (1, 0.05, 0.05), orientation=Quaternion((0, 0, 1), math.pi / 2))]
    O.bodies.append(needles)
    O.engines = engines(gravity=(0, 0, 0), damping=0, verletDist=0.05)
    O.dt = 1e-5
    for i, b in enumerate(O.bodies):
        b.state.vel = (0, 0, 0.01)
        b.state.angMom = Vector3(0, 0, b.state.inertia[2] * 2 * math.pi * 20 * (1 if i == 0 else -1))
    overlapping = missed = 0
    was_overlapping = False
    for _ in range(1500):
        O.step()
        # positions that overlapped after the previous step are evaluated in this step
        i = O.interactions[0, 1] if O.interactions.has(0, 1) else None
        if was_overlapping and (i is None or not i.isReal):
            missed += 1
        b1, b2 = O.bodies
        was_overlapping = ellipack.overlap(b1.state.pos, b1.state.ori, b1.shape.semiAxes,
                                           b2.state.pos, b2.state.ori, b2.shape.semiAxes)
        overlapping += was_overlapping
    assert overlapping > 20
    assert missed == 0
    assert engine(O, InsertionSortCollider).numAction < 500


# robustness and bookkeeping ----------------------------------------------------------------
def test_missing_functor_behaves_as_in_yade(O):
    material(O)
    O.bodies.append(utils.box((0, 0, 0), (0.5, 0.5, 0.05), fixed=True))
    O.bodies.append(ellipsoid((0, 0, 0.07), (0.05, 0.03, 0.03)))
    O.engines = engines(shapes={'Ellipsoid'}) 
    engine(O, InsertionSortCollider).boundDispatcher.functors = [Bo1_Ellipsoid_Aabb(), Bo1_Box_Aabb()]
    O.dt = 1e-5
    O.run(100, True)    # no Ig2 for (Box, Ellipsoid): YADE keeps going, nothing real
    assert not [i for i in O.interactions if i.isReal]
    assert O.bodies[1].state.pos[2] < 0.07


def test_counters_and_accuracy_setting(O):
    f = Ig2_Ellipsoid_Ellipsoid_ScGeom(accuracy='exact')
    assert f.accuracy == 'exact'
    with pytest.raises(ValueError, match='accuracy'):
        f.accuracy = 'precise'
    with pytest.raises(ValueError, match='tolerance'):
        Ig2_Ellipsoid_Ellipsoid_ScGeom(tolerance=float('nan'))
    material(O)
    O.bodies.append([ellipsoid((0, 0, 0), (0.1, 0.05, 0.05), orientation=Quaternion((1, 2, 3), 0.5)),
                     ellipsoid((0.08, 0.01, 0), (0.1, 0.05, 0.05), orientation=Quaternion((3, 1, 0), 1.0))])
    O.engines = engines(gravity=(0, 0, 0))
    O.dt = 1e-5
    O.run(10, True)
    g = engine(O, InteractionLoop).geomDispatcher.functors[0]
    assert O.interactions[0, 1].isReal
    assert g.nSolves >= 10 and g.nIterations >= g.nSolves and g.nNotConverged == 0
    g.resetCounters()
    assert g.nSolves == 0
    with pytest.raises(ValueError, match='law'):
        engines(law='plastic')
    with pytest.raises(ValueError, match='verletDist'):
        engines(verletDist=0)


def test_candidate_apart_keeps_separating_normal_and_becomes_contact(O, tmp_path):
    material(O)
    s = (0.1, 0.03, 0.03)
    qa, qb = Quaternion((0, 0, 1), 0.3), Quaternion((0, 1, 0), 0.2)
    # bounding spheres overlap (centre distance 0.09 < 0.2), the bodies do not
    O.bodies.append([ellipsoid((0, 0, 0), s, orientation=qa), ellipsoid((0, 0.09, 0), s, orientation=qb)])
    O.engines = engines(gravity=(0, 0, 0))
    O.dt = 1e-6
    O.step()
    g = [f for f in engine(O, InteractionLoop).geomDispatcher.functors if isinstance(f, Ig2_Ellipsoid_Ellipsoid_ScGeom)][0]
    g.parking = False  # the kept normal's own test at every step (parked, the pair would be skipped: test_parking.py)
    i = O.interactions[0, 1]
    ref = ellipack.contact((0, 0, 0), qa, s, (0, 0.09, 0), qb, s, accuracy='exact')
    assert ref['distance'] > 0
    assert not i.isReal and i.phys is None
    # the hint is the minimum-distance normal (the cold solve converged before proving separation,
    # or stopped on a separating normal: either way g(n) > 0)
    n = np.array(i.geom.normal)
    assert abs(np.linalg.norm(n) - 1) < 1e-12 and n.dot([0, 1, 0]) > 0.5
    assert g.nSolves == 1 and g.nSeparated == 1
    its = g.nIterations
    O.step()
    assert g.nSolves == 2 and g.nSeparated == 2 and g.nIterations == its   # proven apart from the hint: 0 Newton steps
    assert not O.interactions[0, 1].isReal and len([x for x in O.interactions if x.isReal]) == 0
    # saved and reloaded with the hint
    O.save(str(tmp_path / 'hint.yade'))
    O.load(str(tmp_path / 'hint.yade'))
    i = O.interactions[0, 1]
    assert not i.isReal and list(i.geom.normal) == list(n)
    # push body 1 into contact: the candidate becomes a real contact with the kernel's depth
    O.bodies[1].state.pos = (0, 0.05, 0)
    O.step()
    i = O.interactions[0, 1]
    ref = ellipack.contact(O.bodies[0].state.pos, O.bodies[0].state.ori, s, O.bodies[1].state.pos,
                           O.bodies[1].state.ori, s, accuracy='exact')
    assert ref['distance'] < 0 and i.isReal
    assert i.geom.penetrationDepth == pytest.approx(ref['penetrationDepth'], rel=1e-6)
    assert np.array(i.geom.normal) == pytest.approx(np.array(ref['normal']), abs=1e-6)


def test_critical_time_step_follows_a_scaled_rotational_inertia(O):
    """criticalTimeStep reads each ellipsoid's state.inertia: a 4:1 prolate with its inertia
    x 2.5 (deposit(inertiaScale=2.5)) gets the step of that inertia (L/r_eq 0.428 -> 0.553),
    from an independent sampling of the surface and the spheroid's one-dimensional maximum
    in mpmath (to the kernel's 1e-10); the solid one's is unchanged bitwise; a sphere's
    does not depend on it."""
    material(O, young=1e8, density=2000)
    c = math.sqrt(1e8 / 2000)
    s = (0.02, 0.005, 0.005)
    O.bodies.append(ellipsoid((0, 0, 0), s))
    solid = criticalTimeStep()
    assert solid * c == pytest.approx(brute_time_step_length(s), rel=2e-5)
    assert solid * c == pytest.approx(spheroid_time_step_length(s[0], s[1]), rel=1e-10)
    b = O.bodies[0]
    b.state.inertia = b.state.inertia * 2.5
    assert ellipack.inertiaScaleOf(b) == pytest.approx((2.5, 2.5, 2.5), rel=1e-12)
    scaled = criticalTimeStep()
    assert scaled * c == pytest.approx(brute_time_step_length(s, k=2.5), rel=2e-5)
    assert scaled * c == pytest.approx(spheroid_time_step_length(s[0], s[1], k=2.5), rel=1e-10)
    b.state.inertia = b.state.inertia / 2.5
    assert criticalTimeStep() == solid
    O.reset()
    material(O, young=1e8, density=2000)
    O.bodies.append(ellipsoid((0, 0, 0), (0.01, 0.01, 0.01)))
    O.bodies[0].state.inertia = O.bodies[0].state.inertia * 3
    assert criticalTimeStep() * c == pytest.approx(0.01, rel=1e-13)
    with pytest.raises(ValueError, match='inertiaScale'):
        ellipack.timeStepLength(s, (1, 0, 1))


def test_critical_time_step_sphere_limit_and_elongated(O):
    material(O, young=1e8, density=2000)
    O.bodies.append([utils.sphere((0, 0, 0), 0.01), ellipsoid((1, 0, 0), (0.01, 0.01, 0.01))])
    assert criticalTimeStep() == pytest.approx(utils.PWaveTimeStep(), rel=1e-12)
    c = math.sqrt(1e8 / 2000)
    for s in [(0.2, 0.01, 0.01), (0.01, 0.2, 0.2), (0.02, 0.01, 0.01), (0.03, 0.02, 0.01)]:
        O.reset()
        material(O, young=1e8, density=2000)
        O.bodies.append(ellipsoid((1, 0, 0), s))
        L = criticalTimeStep() * c
        # the grid's maximum is below the true one: L from the grid is an upper bound
        assert L == pytest.approx(brute_time_step_length(s), rel=2e-5)
        assert L <= brute_time_step_length(s) * (1 + 1e-12)
        assert ellipack.timeStepLength(s) == pytest.approx(L, rel=1e-14)
    # a 1:20 needle: about a quarter of the P-wave time of its equivalent sphere
    req = (0.2 * 0.01 * 0.01) ** (1 / 3)
    O.reset()
    material(O, young=1e8, density=2000)
    O.bodies.append(ellipsoid((1, 0, 0), (0.2, 0.01, 0.01)))
    assert 0.2 * req / c < criticalTimeStep() < 0.25 * req / c
    with pytest.raises(ValueError, match='dt'):
        O.dt = 10 * criticalTimeStep()
        ellipack.checkTimeStep()
    with pytest.raises(ValueError, match='semiAxes'):
        ellipack.timeStepLength((0.1, float('nan'), 0.1))


def _threads_script(tmp_path):
    script = tmp_path / 'threads.py'
    script.write_text(textwrap.dedent('''
        import os
        import numpy as np
        from ellipack import *
        from yade import O, utils
        from yade.wrapper import *
        from yade.minieigenHP import Quaternion
        O.materials.append(FrictMat(young=1e6, poisson=0.3, density=2650, frictionAngle=0.5))
        O.bodies.append(utils.aabbWalls([(0, 0, 0), (0.2, 0.2, 0.5)], thickness=0.02))
        rng = np.random.default_rng(3)
        for k in range(150):
            q = rng.normal(size=4); q /= np.linalg.norm(q)
            O.bodies.append(ellipsoid((0.025 + 0.05 * (k % 4), 0.025 + 0.05 * ((k // 4) % 4), 0.03 + 0.04 * (k // 16)),
                                      (0.02, 0.012, 0.008), orientation=Quaternion(*q)))
        O.engines = engines(damping=0.2)
        O.dt = 0.3 * criticalTimeStep()
        O.run(3000, True)
        print('POS', ' '.join('%.17g' % x for b in O.bodies if b.dynamic for x in b.state.pos))
        O.save(str(os.environ['ELLIPACK_TEST_STATE']))
    '''))
    return script


def _count_script(tmp_path):
    """One step from a saved state (bitwise the same start whatever the threads: the same
    solves), printing the solve counters."""
    script = tmp_path / 'count.py'
    script.write_text(textwrap.dedent('''
        import os
        import ellipack
        from yade import O
        from yade.wrapper import InteractionLoop
        O.load(os.environ['ELLIPACK_TEST_STATE'])
        fs = [f for e in O.engines if isinstance(e, InteractionLoop) for f in e.geomDispatcher.functors if hasattr(f, 'nSolves')]
        for f in fs:
            f.resetCounters()
        O.run(1, True)
        print('COUNTS', ' '.join(str(sum(getattr(f, k) for f in fs)) for k in ('nSolves', 'nIterations', 'nSeparated', 'nNotConverged', 'nDegenerate')))
    '''))
    return script


def test_two_threads_give_same_result_as_one(tmp_path):
    script = _threads_script(tmp_path)
    res, counts = [], []
    state = str(tmp_path / 'settled.yade.gz')
    env = dict(os.environ, ELLIPACK_TEST_STATE=state)
    for j in ('2', '1'):
        out = subprocess.run(['yade', '-j', j, '-n', '-x', str(script)], capture_output=True, text=True, timeout=600,
                             stdin=subprocess.DEVNULL, env=env)
        assert out.returncode == 0, out.stderr[-3000:]
        line = [l for l in out.stdout.splitlines() if l.startswith('POS')][-1]
        res.append(np.array([float(x) for x in line.split()[1:]]))
    assert np.allclose(res[0], res[1], rtol=0, atol=1e-6 * 0.02)
    # the solve counters (one slot per thread, summed when read) count every solve of a step
    # once, whether one thread or two made them
    for j in ('1', '2'):
        out = subprocess.run(['yade', '-j', j, '-n', '-x', str(_count_script(tmp_path))], capture_output=True, text=True, timeout=600,
                             stdin=subprocess.DEVNULL, env=env)
        assert out.returncode == 0, out.stderr[-3000:]
        counts.append([int(x) for x in [l for l in out.stdout.splitlines() if l.startswith('COUNTS')][-1].split()[1:]])
    assert counts[0][0] > 200 and counts[0][1] > 0 and counts[0][2] > 0
    assert counts[1] == counts[0]
