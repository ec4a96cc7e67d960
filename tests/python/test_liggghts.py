"""ellipack.liggghts: decks LIGGGHTS runs, the contact model matched to YADE's, clumps,
the dump reader, and the errors. Small LIGGGHTS runs (seconds); skipped without the
``liggghts`` binary (Debian package ``liggghts``), except the error tests."""
import math
import os
import shutil

import numpy as np
import pytest

from ellipack import liggghts as lg

HAVE = shutil.which('liggghts') is not None
needs_liggghts = pytest.mark.skipif(not HAVE, reason='liggghts not installed (Debian package liggghts)')
BOX = {'kind': 'box', 'lo': [0., 0., 0.], 'hi': [0.01, 0.01, 0.05]}
R = 1e-3
MODEL = lg.ContactModel(tc=4e-4, en=0.5, mu=0.5)
MASS = MODEL.density * 4 / 3 * math.pi * R ** 3


def test_missing_binary_names_the_debian_package(tmp_path):
    with pytest.raises(lg.LiggghtsNotFound, match="Debian package 'liggghts'"):
        lg.find_binary('liggghts-no-such-binary')
    with pytest.raises(lg.LiggghtsNotFound, match='apt-get install liggghts'):
        lg.run_deck(str(tmp_path / 'in.x'), binary=str(tmp_path / 'nothing'))


@needs_liggghts
def test_failed_run_shows_log_tail_and_leaves_no_dump(tmp_path):
    deck = tmp_path / 'in.bad'
    (tmp_path / 'final.dump').write_text('stale')
    deck.write_text('atom_style granular\nunits si\nthis_is_not_a_command 1 2 3\n')
    with pytest.raises(lg.LiggghtsRunError) as e:
        lg.run_deck(str(deck))
    assert 'this_is_not_a_command' in str(e.value) or 'Unknown command' in str(e.value)
    assert not (tmp_path / 'final.dump').exists()


def test_contact_model_values():
    K = (math.pi ** 2 + math.log(0.5) ** 2) / 4e-4 ** 2
    assert MODEL.kn(2., 2.) == pytest.approx(K * 1.0)
    assert MODEL.kn(2.) == pytest.approx(K * 1.0)         # wall: half the grain's mass
    # a pair of equal grains: the damped oscillator of reduced mass m* restitutes en
    ms = 1.0
    w0 = math.sqrt(MODEL.kn(2 * ms, 2 * ms) / ms)
    zeta = MODEL.cn(2 * ms, 2 * ms) / (2 * math.sqrt(MODEL.kn(2 * ms, 2 * ms) * ms))
    assert math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2)) == pytest.approx(0.5, rel=1e-12)
    assert math.pi / (w0 * math.sqrt(1 - zeta ** 2)) == pytest.approx(4e-4, rel=1e-12)
    # LIGGGHTS multiplies gamman by its own m*: m1 m2/(m1+m2), m1 against a wall
    assert MODEL.gamman(3., 5.) * (15. / 8.) == pytest.approx(MODEL.cn(3., 5.))
    assert MODEL.gamman(3.) * 3. == pytest.approx(MODEL.cn(3.))
    with pytest.raises(ValueError, match='en'):
        lg.ContactModel(en=1.0)


@pytest.mark.parametrize('semi', [(2., 1., 1.), (1., 2., 2.), (3., 1., 1.), (1., 3., 3.)])
def test_clump_holds_volume_and_aspect_ratio(semi):
    c = lg.fit_clump(semi)
    assert c.aspect_ratio == pytest.approx(semi[0] / semi[1], rel=1e-9)
    assert c.volume_ratio == pytest.approx(1.0, abs=2e-3)
    # independent Monte Carlo: union volume, and how much of the spheroid the clump covers
    rng = np.random.default_rng(3)
    half = np.array([max(semi)] * 3) * 1.05
    p = rng.uniform(-half, half, size=(400000, 3))
    inside_c = np.zeros(len(p), bool)
    for ci, ri in zip(c.centers, c.radii):
        inside_c |= ((p - ci) ** 2).sum(axis=1) <= ri * ri
    inside_e = ((p / np.array(semi)) ** 2).sum(axis=1) <= 1
    box = np.prod(2 * half)
    v_ell = 4 / 3 * math.pi * np.prod(semi)
    assert inside_c.mean() * box == pytest.approx(v_ell, rel=0.01)
    assert (inside_c & inside_e).mean() * box > 0.9 * v_ell    # the shapes overlap by > 90 %


def _layer(points, htop=0.):
    gs = [lg.Grain(0, (R, R, R), tuple(p), R) for p in points]
    z = [p[2] for p in points]
    return lg.Layer(gs, htop, min(z) - R, max(z) + R)


@needs_liggghts
def test_stacked_spheres_rest_at_the_spring_compressions(tmp_path):
    """Two spheres on the floor, one above the other: at rest the floor spring carries 2mg
    (kn = K m/2) and the pair spring mg (kn = K m/2): z1 = r − 4g/K, z2 = z1 + 2r − 2g/K."""
    L = _layer([(0.005, 0.005, 0.0015), (0.005, 0.005, 0.0042)])
    deck = lg.write_deck(str(tmp_path), [L], BOX, [MASS], MODEL, MODEL.dt(), check_every=200,
                         kinetic_energy=1e-12, max_velocity=1e-6)
    res = lg.run_deck(deck)
    assert res['at_rest']
    snap = lg.snapshot_from_dump(res['dump'], BOX)
    K = (math.pi ** 2 + math.log(0.5) ** 2) / MODEL.tc ** 2
    z = np.sort(snap.centers[:, 2])
    assert z[0] == pytest.approx(R - 4 * 9.81 / K, abs=2e-9)
    assert z[1] - z[0] == pytest.approx(2 * R - 2 * 9.81 / K, abs=2e-9)
    assert snap.n_contacts == 1 and len(snap.wall_contacts) == 1
    assert np.allclose(snap.semi_axes, R)


@needs_liggghts
def test_rebound_matches_yade(tmp_path, O):
    """One sphere dropped 4 mm on the floor, dt = tc/200: the trajectory (printed every
    80 steps) in LIGGGHTS and in YADE (ViscElMat, same tc, en) agree — the same free fall,
    the first rebound's apex within 0.5 % (measured 0.35 %; at dt = tc/50 the two
    integration schemes differ by 1.4 % in apex, wall restitution 0.641 vs 0.646)."""
    import ellipack
    from yade import utils
    z0 = 0.005
    L = _layer([(0.005, 0.005, z0)])
    every = 80
    deck = lg.write_deck(str(tmp_path), [L], BOX, [MASS], MODEL, MODEL.dt(0.005), check_every=every,
                         kinetic_energy=1e-12, max_steps=16000)
    lg.run_deck(deck)
    by_step = {}
    for line in open(tmp_path / 'log.liggghts'):
        f = line.split()
        if len(f) == 5 and f[0].isdigit() and f[1] == '1':
            by_step[int(f[0])] = float(f[3]) - R           # sphere top - r = centre height
    top_l = [by_step[s] for s in sorted(by_step) if s > 0 and s % every == 0]
    mat = MODEL.yade_material()
    O.materials.append(mat)
    O.bodies.append(utils.wall(0, axis=2, sense=1, material=mat))
    O.bodies.append(utils.sphere((0.005, 0.005, z0), R, material=mat))
    O.engines = ellipack.engines(O, law='viscoelastic', damping=0.)
    O.dt = MODEL.dt(0.005)
    top_y = []
    for _ in range(len(top_l)):
        O.run(every, True)
        top_y.append(O.bodies[1].state.pos[2])
    top_l, top_y = np.array(top_l), np.array(top_y)
    hit = int(np.argmin(top_y))                               # first impact
    apex_l, apex_y = top_l[hit:].max() - R, top_y[hit:].max() - R
    assert apex_y > 0.05 * (z0 - R)                          # it did bounce
    assert apex_l == pytest.approx(apex_y, rel=0.005)
    assert np.abs(top_l[:hit] - top_y[:hit]).max() < 1e-6   # same free fall


@needs_liggghts
def test_multisphere_layer_is_inserted_and_read_back(tmp_path):
    semi = (2 * R / 2 ** (1 / 3), R / 2 ** (1 / 3), R / 2 ** (1 / 3))
    clump = lg.fit_clump(semi)
    grains = [lg.Grain(0, semi, (0.005, 0.005, 0.005), clump.bounding_radius) for _ in range(12)]
    L = lg.Layer(grains, 0., 0.002, 0.02)
    mass = MODEL.density * 4 / 3 * math.pi * np.prod(semi)
    deck = lg.write_deck(str(tmp_path), [L], BOX, [mass], MODEL, MODEL.dt(), kind='multisphere', clumps=[clump])
    res = lg.run_deck(deck)
    snap = lg.snapshot_from_dump(res['dump'], BOX, 'multisphere', [semi])
    assert snap.n_grains == 12
    assert res['at_rest']
    assert np.allclose(snap.semi_axes, semi)
    lo, hi = np.array(BOX['lo']), np.array(BOX['hi'])
    assert ((snap.centers > lo) & (snap.centers < hi)).all()
    # settled rods lie flat: their axes are close to horizontal, centres low
    axes = snap.rotations[:, :, 0]
    assert np.median(np.abs(axes[:, 2])) < 0.5
    assert snap.centers[:, 2].min() < 1.2 * semi[1]


def test_dump_reader_rebuilds_clumps(tmp_path):
    """A hand-written dump of two 3-sphere rods: centres, axes, one contact, a wall contact."""
    rows, k = [], 1
    for mol, (c, u) in enumerate([((0.003, 0.005, 0.00099), (1, 0, 0)), ((0.005, 0.005, 0.0026), (0, 1, 0))]):
        for t in (-1, 0, 1):
            p = np.array(c) + 0.001 * t * np.array(u)
            rows.append('%d 1 %d %r %r %r 0.001 0 0 0' % (k, mol + 1, *p))
            k += 1
    (tmp_path / 'd').write_text('ITEM: TIMESTEP\n7\nITEM: NUMBER OF ATOMS\n6\nITEM: BOX BOUNDS ff ff mm\n'
                                '0 0.01\n0 0.01\n0 0.05\nITEM: ATOMS id type mol x y z radius vx vy vz\n'
                                + '\n'.join(rows) + '\n')
    snap = lg.snapshot_from_dump(str(tmp_path / 'd'), BOX, 'multisphere', [(0.002, 0.001, 0.001)])
    assert snap.n_grains == 2
    assert np.allclose(snap.centers, [(0.003, 0.005, 0.00099), (0.005, 0.005, 0.0026)])
    assert abs(snap.rotations[0][:, 0] @ [1, 0, 0]) == pytest.approx(1)
    assert abs(snap.rotations[1][:, 0] @ [0, 1, 0]) == pytest.approx(1)
    assert snap.n_contacts == 1                     # rod 1 lies across the end of rod 0
    assert sorted(snap.wall_contacts.tolist()) == [0]   # only rod 0 touches the floor


def test_deck_refuses_bad_input(tmp_path):
    L = _layer([(0.005, 0.005, 0.002)])
    with pytest.raises(ValueError, match='kind'):
        lg.write_deck(str(tmp_path), [L], BOX, [MASS], MODEL, 1e-5, kind='ellipsoids')
    with pytest.raises(ValueError, match='boxes only'):
        lg.write_deck(str(tmp_path), [L], {'kind': 'cylinder'}, [MASS], MODEL, 1e-5)
    with pytest.raises(ValueError, match='one Clump per family'):
        lg.write_deck(str(tmp_path), [L], BOX, [MASS], MODEL, 1e-5, kind='multisphere')
    with pytest.raises(ValueError, match='spheroid'):
        lg.fit_clump((1., 2., 3.))
