"""VibrationEngine: closed-form motion, no drift, exact rest, ramp, counters, contact
physics on a vibrating floor, validation, save/load."""
import math

import numpy as np
import pytest

import ellipack
from ellipack import VibrationEngine
from yade import utils
from yade.minieigenHP import Vector3
from yade.wrapper import (Bo1_Box_Aabb, Bo1_Sphere_Aabb, ForceResetter, FrictMat, HarmonicMotionEngine,
                          Ig2_Box_Sphere_ScGeom, InsertionSortCollider, InteractionLoop,
                          Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator,
                          PyRunner)

LD = np.longdouble
TWO_PI = 2 * LD('3.14159265358979323846264338327950288')
G = 9.81


# --- an independent reference in long double (80-bit on x86-64) ------------------------------

def smootherstep(x):
    return x ** 3 * (10 - 15 * x + 6 * x * x)


def ramp_ref(t, t0, f, T=math.inf, nr=1.0):
    tau = LD(t) - LD(t0)
    if not (0 < tau < T):
        return LD(0)
    Tr = LD(nr) / LD(f)
    if Tr > 0 and tau < Tr:
        return smootherstep(tau / Tr)
    if Tr > 0 and LD(T) - tau < Tr:
        return smootherstep((LD(T) - tau) / Tr)
    return LD(1)


def u_ref(t, t0, A, f, T=math.inf, nr=1.0):
    """u(t) = A r(t) sin(2 pi f (t - t0)), long double."""
    tau = LD(t) - LD(t0)
    return LD(A) * ramp_ref(t, t0, f, T, nr) * np.sin(TWO_PI * LD(f) * tau)


def ulp(x):
    return float(np.spacing(abs(float(x))))


def floor_scene(O, engine, rest=(0.0, 0.0, 0.25), newton='after'):
    """One non-dynamic box moved by *engine*; *newton*: where NewtonIntegrator is."""
    O.bodies.append(utils.box(rest, (0.5, 0.5, 0.05), fixed=True))
    engine.ids = [0]
    pre = [ForceResetter(), InsertionSortCollider([Bo1_Box_Aabb()]), InteractionLoop([], [], [])]
    if newton == 'after':
        O.engines = pre + [engine, NewtonIntegrator(gravity=(0, 0, -G))]
    elif newton == 'before':
        O.engines = pre + [NewtonIntegrator(gravity=(0, 0, -G)), engine]
    else:
        O.engines = pre + [engine]
    return O.bodies[0]


# --- closed form ------------------------------------------------------------------------------

@pytest.mark.parametrize('newton', ['after', 'before', 'none'])
def test_displacement_velocity_and_gamma_match_closed_form(O, newton):
    f, Gamma, cycles, nr = 25.0, 2.0, 6, 1.5
    e = VibrationEngine(Gamma=Gamma, frequency=f, cycles=cycles, rampCycles=nr)
    A = Gamma * G / (2 * math.pi * f) ** 2
    assert e.amplitude == pytest.approx(A, rel=1e-15)
    assert e.duration == pytest.approx(cycles / f, rel=1e-15)
    b = floor_scene(O, e, newton=newton)
    O.dt = 1e-5                                  # 4000 steps per period, 24000 in all
    rest = np.array(b.state.pos)
    T = cycles / f
    worst_pos = worst_vel = 0.0
    while O.time < T + 3 * O.dt:
        for _ in range(96):                   # O.step: O.run(n, True) polls every 40 ms
            O.step()
        t_prev = O.time
        O.step()
        t = O.time
        z = u_ref(t, 0.0, A, f, T, nr)
        assert b.state.pos[0] == rest[0] and b.state.pos[1] == rest[1]
        worst_pos = max(worst_pos, abs(float(LD(b.state.pos[2]) - (LD(rest[2]) + z))))
        # mean velocity over the step just made (what the next contact law sees)
        v = (z - u_ref(t_prev, 0.0, A, f, T, nr)) / LD(O.dt)
        worst_vel = max(worst_vel, abs(float(LD(b.state.vel[2]) - v)))
        assert e.displacement == pytest.approx(float(z), abs=4e-15 * A)   # phase rounding: ulp(2 pi) * A
    assert worst_pos <= 4 * ulp(rest[2]) + 4e-15 * A, worst_pos
    # a velocity is a difference of two displacements over dt: their round-off / dt
    assert worst_vel <= 8e-15 * A / O.dt, worst_vel
    assert e.finished and not e.active


def test_peak_acceleration_is_gamma_g_and_velocity_is_the_midpoint_derivative(O):
    f, Gamma = 30.0, 2.5
    e = VibrationEngine(Gamma=Gamma, frequency=f, cycles=10, rampCycles=1)
    b = floor_scene(O, e)
    O.dt = 2e-5
    n_per = int(round(1 / (f * O.dt)))
    O.run(3 * n_per, True)                       # past the ramp
    z, t, vz = [], [], []
    for _ in range(n_per + 2):
        O.step()
        z.append(b.state.pos[2]); t.append(O.time); vz.append(b.state.vel[2])
    z = np.array(z, dtype=LD)
    acc = (z[2:] - 2 * z[1:-1] + z[:-2]) / LD(O.dt) ** 2
    assert float(np.max(np.abs(acc))) == pytest.approx(Gamma * G, rel=2e-5)
    # the mean velocity of a step is u' at the step's midpoint to O(dt²)
    A, w = e.amplitude, 2 * math.pi * f
    for ti, vi in zip(t, vz):
        assert vi == pytest.approx(e.velocityAt(ti - O.dt / 2), abs=A * w ** 3 * O.dt ** 2 / 20)
    assert e.Gamma == Gamma and e.gammaGiven


# --- drift --------------------------------------------------------------------------------------

def _drift_run(O, engine, sign, A, f, checkpoints=(10 ** 5, 10 ** 6)):
    """Position errors of a facet moved by *engine* (u = sign * A sin(wt)): at each
    checkpoint (a whole number of periods) and the largest over the following period."""
    O.bodies.append(utils.facet([(0, 0, 0.5), (1, 0, 0.5), (0, 1, 0.5)], fixed=True))
    engine.ids = [0]
    O.engines = [ForceResetter(), engine, NewtonIntegrator(gravity=(0, 0, -G))]
    O.dt = 1e-5
    rest = O.bodies[0].state.pos[2]
    per = int(round(1 / (f * O.dt)))

    def err():
        return abs(float(LD(O.bodies[0].state.pos[2]) - (LD(rest) + sign * u_ref(O.time, 0.0, A, f, nr=0))))

    at, window = [], []
    for n in checkpoints:
        O.run(n - O.iter, True)
        at.append(err())
        w = 0.0
        for _ in range(per):
            O.step()
            w = max(w, err())
        window.append(w)
    return rest, at, window


def test_no_drift_after_a_million_steps(O):
    A, f = 1e-3, 50.0
    rest, at, window = _drift_run(O, VibrationEngine(amplitude=A, frequency=f, rampCycles=0), 1, A, f)
    print('VibrationEngine position error at 1e5, 1e6 steps:', at, 'max over the next period:', window)
    # round-off of one addition at |pos| ~ 0.5 (ulp 1.1e-16), not growing with the step count
    assert max(at + window) <= max(1e-12 * A, 4 * ulp(rest)), (at, window)


def test_harmonic_motion_engine_is_off_in_the_same_test(O):
    # YADE's own engine integrates velocities sampled at the start of each step: its
    # position is off by up to A w dt (3.1e-6 m here: u_n - A sin = A w dt (1 - cos wt)/2 ...),
    # and round-off accumulates -- why VibrationEngine exists. (Its default phase gives u = -A sin(wt).)
    A, f = 1e-3, 50.0
    rest, at, window = _drift_run(O, HarmonicMotionEngine(A=(0, 0, A), f=(0, 0, f)), -1, A, f)
    print('HarmonicMotionEngine position error at 1e5, 1e6 steps:', at, 'max over the next period:', window)
    assert min(window) > 0.9 * A * 2 * math.pi * f * 1e-5          # lag: up to A w dt
    assert at[1] > 10 * 4 * ulp(rest) and at[1] > 10 * at[0]        # round-off grows


# --- start, end, ramp, counters ----------------------------------------------------------------

@pytest.mark.parametrize('newton', ['after', 'before', 'none'])
def test_exact_rest_after_the_end(O, newton):
    e = VibrationEngine(amplitude=2e-3, frequency=40.0, cycles=3, rampCycles=1)
    b = floor_scene(O, e, rest=(0.1, -0.2, 0.3), newton=newton)
    rest = b.state.pos
    O.dt = 1e-5
    n_end = int(math.ceil(3 / 40.0 / O.dt))
    O.run(n_end - 10, True)
    assert e.active and b.state.pos != rest
    O.run(12, True)                    # the first step at or past the end restores the rest
    assert e.finished and not e.active and e.restApplied
    assert tuple(b.state.pos) == tuple(rest)          # bitwise
    assert tuple(b.state.vel) == (0.0, 0.0, 0.0)
    assert e.completedCycles == 3 and e.displacement == 0 and e.ramp == 0
    O.run(500, True)
    assert tuple(b.state.pos) == tuple(rest) and tuple(b.state.vel) == (0.0, 0.0, 0.0)


def _velocity_history(O, nr):
    f, A, cycles = 20.0, 1e-3, 4
    e = VibrationEngine(amplitude=A, frequency=f, cycles=cycles, rampCycles=nr, t0=0.01)
    b = floor_scene(O, e)
    O.dt = 1e-5
    v = []
    while O.time < 0.01 + cycles / f + 5 * O.dt:
        O.step()
        v.append(b.state.vel[2])
    return np.array(v), A * (2 * math.pi * f), A * (2 * math.pi * f) ** 2, O.dt


def test_ramp_is_smooth_at_start_and_end(O):
    v, Aw, Aw2, dt = _velocity_history(O, 1.0)
    jumps = np.abs(np.diff(np.concatenate([[0.0], v, [0.0]])))
    # C² smootherstep: |u''| <= 1.75 A w² (ramp terms included), so no step changes v by more
    assert jumps.max() <= 1.75 * Aw2 * dt, (jumps.max(), Aw2 * dt)
    moving = np.nonzero(v)[0]
    first, last = moving[0], moving[-1]
    assert abs(first - round(0.01 / dt)) <= 1                                       # starts at t0
    # starts and stops with zero velocity and acceleration: the first/last steps barely move
    assert abs(v[first]) < 1e-9 * Aw and abs(v[last]) < 1e-9 * Aw
    assert abs(v[first + 1] - v[first]) < 1e-5 * Aw2 * dt


def test_abrupt_start_without_ramp_is_detected(O):
    # negative control for the smoothness test: rampCycles=0 starts with v ~ A w at once
    v, Aw, Aw2, dt = _velocity_history(O, 0.0)
    jumps = np.abs(np.diff(np.concatenate([[0.0], v])))
    assert jumps.max() > 0.99 * Aw


def test_completed_cycles_phase_and_explicit_start(O):
    f, t0 = 10.0, 0.0123
    e = VibrationEngine(amplitude=1e-3, frequency=f, cycles=5, rampCycles=1, t0=t0)
    b = floor_scene(O, e)
    rest = b.state.pos
    O.dt = 1e-4
    O.run(100, True)
    assert not e.active and e.completedCycles == 0 and e.phase == 0 and b.state.pos == rest
    while O.time < t0 + 5 / f - 40 * O.dt:
        for _ in range(37):
            O.step()
        c = (O.time - t0) * f
        if abs(c - round(c)) < 1e-9:
            continue                                  # on a cycle boundary: either count is right
        assert e.completedCycles == math.floor(c)
        ph = 2 * math.pi * (c - math.floor(c))
        assert e.phase == pytest.approx(ph, abs=1e-12)
        assert e.ramp == pytest.approx(float(ramp_ref(O.time, t0, f, 5 / f, 1)), abs=1e-14)
        assert e.active
    O.run(80, True)
    assert e.completedCycles == 5 and e.finished
    assert min(e.phase, 2 * math.pi - e.phase) < 1e-9


def test_default_start_is_first_run_time(O):
    e = VibrationEngine(amplitude=1e-3, frequency=10.0)
    O.bodies.append(utils.box((0, 0, 0), (1, 1, 1), fixed=True))
    O.engines = [ForceResetter(), NewtonIntegrator()]
    O.dt = 1e-4
    O.run(37, True)
    t_start = O.time
    e.ids = [0]
    O.engines = [ForceResetter(), e, NewtonIntegrator()]
    assert math.isnan(e.t0) and not e.active
    O.run(1, True)
    assert e.t0 == t_start and list(e.restPositions) == [Vector3(0, 0, 0)]
    assert e.active and e.endTime == math.inf


# --- amplitude / Gamma, duration / cycles -----------------------------------------------------

def test_the_quantity_set_last_is_kept():
    e = VibrationEngine()
    e.Gamma = 2.0                      # before frequency: amplitude follows once f is known
    assert math.isnan(e.amplitude)
    e.frequency = 10.0
    assert e.amplitude == pytest.approx(2 * G / (2 * math.pi * 10) ** 2, rel=1e-15)
    e.frequency = 20.0                 # Gamma kept
    assert e.Gamma == 2.0 and e.amplitude == pytest.approx(2 * G / (2 * math.pi * 20) ** 2, rel=1e-15)
    e.amplitude = 1e-3                 # now amplitude kept
    e.frequency = 10.0
    assert e.amplitude == 1e-3 and e.Gamma == pytest.approx(1e-3 * (2 * math.pi * 10) ** 2 / G, rel=1e-15)
    e.g = 1.62                         # the Moon
    assert e.amplitude == 1e-3 and e.Gamma == pytest.approx(1e-3 * (2 * math.pi * 10) ** 2 / 1.62, rel=1e-15)
    e.cycles = 8
    assert e.duration == pytest.approx(0.8, rel=1e-15)
    e.frequency = 4.0
    assert e.cycles == 8 and e.duration == pytest.approx(2.0, rel=1e-15)
    e.duration = 1.0
    e.frequency = 10.0
    assert e.duration == 1.0 and e.cycles == pytest.approx(10, rel=1e-15)
    a = VibrationEngine(Gamma=3.0, frequency=15.0)
    b = VibrationEngine(frequency=15.0, Gamma=3.0)
    assert a.amplitude == b.amplitude
    VibrationEngine(frequency=10.0, duration=0.5, cycles=5.0)      # both, consistent: fine


# --- validation --------------------------------------------------------------------------------

NAN = float('nan')


@pytest.mark.parametrize('kw,match', [
    (dict(frequency=0.0, amplitude=1e-3), r'VibrationEngine\.frequency\b'),
    (dict(frequency=-5.0, amplitude=1e-3), r'VibrationEngine\.frequency\b'),
    (dict(frequency=NAN, amplitude=1e-3), r'VibrationEngine\.frequency\b'),
    (dict(frequency=math.inf, amplitude=1e-3), r'VibrationEngine\.frequency\b'),
    (dict(frequency=10.0, amplitude=-1e-3), r'VibrationEngine\.amplitude\b'),
    (dict(frequency=10.0, amplitude=NAN), r'VibrationEngine\.amplitude\b'),
    (dict(frequency=10.0, amplitude=math.inf), r'VibrationEngine\.amplitude\b'),
    (dict(frequency=10.0, Gamma=-1.0), r'VibrationEngine\.Gamma\b'),
    (dict(frequency=10.0, Gamma=NAN), r'VibrationEngine\.Gamma\b'),
    (dict(frequency=10.0, Gamma=2.0, amplitude=1e-3), 'amplitude or Gamma'),
    (dict(frequency=10.0, amplitude=1e-3, axis=(0, 0, 0)), r'VibrationEngine\.axis\b'),
    (dict(frequency=10.0, amplitude=1e-3, axis=(NAN, 0, 1)), r'VibrationEngine\.axis\b'),
    (dict(frequency=10.0, amplitude=1e-3, duration=-1.0), r'VibrationEngine\.duration\b'),
    (dict(frequency=10.0, amplitude=1e-3, duration=0.0), r'VibrationEngine\.duration\b'),
    (dict(frequency=10.0, amplitude=1e-3, duration=NAN), r'VibrationEngine\.duration\b'),
    (dict(frequency=10.0, amplitude=1e-3, cycles=-2.0), r'VibrationEngine\.cycles\b'),
    (dict(frequency=10.0, amplitude=1e-3, duration=1.0, cycles=3.0), 'inconsistent'),
    (dict(frequency=10.0, amplitude=1e-3, cycles=4.0, rampCycles=2.5), r'VibrationEngine\.rampCycles\b'),
    (dict(frequency=10.0, amplitude=1e-3, duration=0.4, rampCycles=2.5), r'VibrationEngine\.rampCycles\b'),
    (dict(frequency=10.0, amplitude=1e-3, rampCycles=-1.0), r'VibrationEngine\.rampCycles\b'),
    (dict(frequency=10.0, amplitude=1e-3, g=0.0), r'VibrationEngine\.g\b'),
    (dict(frequency=10.0, amplitude=1e-3, t0=math.inf), r'VibrationEngine\.t0\b'),
    (dict(frequency=10.0, amplitude=1e-3, ids=[0, 1], restPositions=[(0, 0, 0)]), r'VibrationEngine\.restPositions\b'),
])
def test_bad_parameters_raise_value_error(kw, match):
    with pytest.raises(ValueError, match=match):
        VibrationEngine(**kw)


@pytest.mark.parametrize('attr,value', [('frequency', -1.0), ('frequency', NAN), ('amplitude', -1.0),
                                        ('amplitude', NAN), ('Gamma', NAN), ('axis', (0, 0, 0)),
                                        ('cycles', -3.0), ('rampCycles', 3.0), ('g', -9.81)])
def test_bad_attribute_raises_and_leaves_engine_unchanged(attr, value):
    e = VibrationEngine(amplitude=1e-3, frequency=10.0, cycles=5.0, axis=(0, 0, 2), t0=0.0)
    before = e.dict()
    with pytest.raises(ValueError, match=r'VibrationEngine\.%s\b' % attr):
        setattr(e, attr, value)
    assert e.dict() == before
    assert tuple(e.axis) == (0, 0, 1)                # normalized


def test_time_step_too_large_raises(O):
    e = VibrationEngine(amplitude=1e-3, frequency=1000.0)
    floor_scene(O, e)
    O.dt = 2e-4                                    # 5 steps per period
    with pytest.raises(RuntimeError, match='time step too large'):
        O.step()
    assert O.iter == 0
    O.dt = 1e-5                                    # fixed: runs
    O.run(10, True)
    assert O.iter == 10


def test_error_while_running_stops_the_simulation_and_reraises(O):
    # Not at the first step: YADE's O.wait() returns without re-raising when the worker
    # thread has already stopped before wait() looks (an error in the very first step).
    e = VibrationEngine(amplitude=1e-3, frequency=1000.0)
    floor_scene(O, e)
    O.engines = O.engines[:3] + [PyRunner(iterPeriod=1, command='if O.iter == 3000: O.dt = 2e-4')] + O.engines[3:]
    O.dt = 1e-5
    with pytest.raises(RuntimeError, match='time step too large'):
        O.run(20000, True)
    assert O.iter == 3000 and not O.running


@pytest.mark.parametrize('kw,msg', [(dict(frequency=10.0), 'amplitude nor Gamma'), (dict(), 'frequency'),
                                    (dict(frequency=10.0, amplitude=1e-3, ids=[5]), 'body #5')])
def test_incomplete_engine_raises_when_run(O, kw, msg):
    O.bodies.append(utils.box((0, 0, 0), (1, 1, 1), fixed=True))
    O.engines = [ForceResetter(), VibrationEngine(**kw), NewtonIntegrator()]
    O.dt = 1e-5
    with pytest.raises(RuntimeError, match=msg):
        O.step()                                   # synchronous (see the test above)


# --- contact physics: a sphere in a vibrating box ---------------------------------------------

def _box_with_sphere(O, axis, Gamma, f=30.0, cycles=8, blockRotation=False):
    O.materials.append(FrictMat(young=1e7, poisson=0.5, frictionAngle=math.atan(0.5), density=2600, label='m'))
    R, L, h = 0.005, 0.05, 0.005
    walls = [utils.box((0, 0, -h), (L, L, h), fixed=True, material='m'),            # floor, top at z=0
             utils.box((L + h, 0, L), (h, L, L), fixed=True, material='m'),
             utils.box((-L - h, 0, L), (h, L, L), fixed=True, material='m'),
             utils.box((0, L + h, L), (L, h, L), fixed=True, material='m'),
             utils.box((0, -L - h, L), (L, h, L), fixed=True, material='m')]
    ids = O.bodies.append(walls)
    s = utils.sphere((0, 0, R), R, material='m')
    if blockRotation:
        s.state.blockedDOFs = 'XYZ'
    sid = O.bodies.append(s)
    newton = NewtonIntegrator(gravity=(0, 0, -G), damping=0.8)
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Box_Aabb(), Bo1_Sphere_Aabb()]),
                 InteractionLoop([Ig2_Box_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                                 [Law2_ScGeom_FrictPhys_CundallStrack()]), newton]
    O.dt = 1e-5
    O.run(4000, True)                              # settle on the floor
    newton.damping = 0.0
    e = VibrationEngine(ids=ids, axis=axis, Gamma=Gamma, frequency=f, cycles=cycles, rampCycles=2, t0=O.time)
    O.engines = O.engines[:-1] + [e, newton]
    return e, s, ids[0]


def _in_contact(O, a, b):
    if not O.interactions.has(a, b):
        return False
    i = O.interactions[a, b]
    return i.isReal and i.geom.penetrationDepth > 0


def test_sphere_on_floor_below_gamma_one_stays_in_contact(O):
    e, s, floor = _box_with_sphere(O, (0, 0, 1), 0.5)
    m = s.state.mass
    fmin = math.inf
    while not e.finished:
        O.step()
        assert _in_contact(O, floor, s.id), O.time
        fmin = min(fmin, O.interactions[floor, s.id].phys.normalForce.norm())
    # contact force m (g + u''): >= m g (1 - Gamma) = 0.5 m g at the plateau
    assert 0.45 * m * G < fmin < 0.55 * m * G


def test_sphere_on_floor_above_gamma_one_takes_off_each_cycle(O):
    e, s, floor = _box_with_sphere(O, (0, 0, 1), 3.0)
    was, takeoffs, acc_at_takeoff, airborne, steps = True, 0, [], 0, 0
    dt = O.dt
    while not e.finished:
        O.step()
        now = _in_contact(O, floor, s.id)
        steps += 1
        airborne += not now
        if was and not now:
            takeoffs += 1
            t = O.time
            acc_at_takeoff.append((e.velocityAt(t + dt / 2) - e.velocityAt(t - dt / 2)) / dt)
        was = now
    # The contact is elastic (no normal damping), so after the first flights the bouncing
    # is irregular (here 4 take-offs, airborne 85 % of the time): count loosely.
    assert takeoffs >= 3 and airborne > 0.2 * steps
    # the first take-off happens when the floor decelerates at g (the sphere is left behind)
    assert -1.1 * G < acc_at_takeoff[0] < -0.95 * G, acc_at_takeoff[:3]


def test_horizontal_shaking_below_friction_limit_carries_the_sphere(O):
    # Sticking contact: the shear force comes from the relative velocity the contact law
    # sees; if the floor's velocity were not its real mean velocity the sphere would slide.
    e, s, floor = _box_with_sphere(O, (1, 0, 0), 0.2, blockRotation=True)
    x0 = s.state.pos[0]
    worst = 0.0
    while not e.finished:
        O.step()
        assert _in_contact(O, floor, s.id)
        worst = max(worst, abs((s.state.pos[0] - x0) - e.displacement))
    assert worst < 0.02 * e.amplitude, (worst, e.amplitude)


def test_horizontal_shaking_rolling_sphere_moves_two_sevenths(O):
    # a free solid sphere rolling without slip on an accelerating floor: a = 2/7 a_floor
    e, s, floor = _box_with_sphere(O, (1, 0, 0), 0.2)
    x0 = s.state.pos[0]
    worst = 0.0
    while not e.finished:
        O.step()
        worst = max(worst, abs((s.state.pos[0] - x0) - 2 / 7 * e.displacement))
    assert worst < 0.03 * e.amplitude, (worst, e.amplitude)


# --- save / load ------------------------------------------------------------------------------

@pytest.mark.parametrize('ext', ['.xml', '.yade'])
def test_save_load_round_trip_continues_identically(O, tmp_path, ext):
    e = VibrationEngine(Gamma=1.7, frequency=25.0, cycles=4, rampCycles=1.25, axis=(1, 2, 3), label='vib')
    b = floor_scene(O, e, rest=(0.1, 0.2, 0.3))
    O.dt = 1e-5
    O.run(3333, True)
    f = str(tmp_path / ('scene' + ext))
    O.save(f)
    attrs = e.dict()
    O.run(5000, True)
    ref = (tuple(b.state.pos), tuple(b.state.vel), O.time)
    O.reset()
    O.load(f)
    e2 = O.engines[3]
    assert type(e2).__name__ == 'VibrationEngine'
    assert e2.dict() == attrs                     # every attribute, rest positions, t0, flags
    assert e2.gammaGiven and not math.isnan(e2.t0) and len(e2.restPositions) == 1
    O.run(5000, True)
    b2 = O.bodies[0]
    assert (tuple(b2.state.pos), tuple(b2.state.vel), O.time) == ref
