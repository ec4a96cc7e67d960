"""Deposition driver: determinism, checkpoint/resume, rest, spheres, fractions, errors."""
import math

import numpy as np
import pytest

import ellipack  # noqa: F401
from ellipack.deposit import (Box, Cylinder, Family, Fixed, LogNormal, Mixture, Normal, Oblate, Prolate,
                              Sphere, Stability, Triaxial, Uniform, Vibration, deposit)

mm = 1e-3


def tiny_mixture():
    return Mixture([Family('p', 0.5, Fixed(3 * mm), Prolate(2)),
                    Family('o', 0.5, Uniform(3.5 * mm, 4.5 * mm), Oblate(1.5))])


def positions(O):
    return np.array([list(b.state.pos) + list(b.state.ori) for b in O.bodies if b.dynamic])


def run_tiny(O, **kw):
    args = dict(targetHeight=8 * mm, layerThickness=4 * mm * 1.6, seed=7, progress=None,
                stability=Stability(maxSteps=20000))
    args.update(kw)
    return deposit(tiny_mixture(), Box((0, 0, 0), (12 * mm, 12 * mm, 40 * mm)), **args)


def test_same_seed_same_packing(O):
    run_tiny(O)
    a = positions(O)
    run_tiny(O)
    b = positions(O)
    assert len(a) > 20
    assert np.array_equal(a, b)
    run_tiny(O, seed=8)
    c = positions(O)
    assert len(c) != len(a) or not np.allclose(a, c)


def test_checkpoint_resume_equals_uninterrupted(O, tmp_path):
    run_tiny(O, checkpointDir=str(tmp_path / 'full'))
    full = positions(O)

    class Stop(Exception):
        pass

    def interrupt(line):
        if line.startswith('layer 2 of'):
            raise Stop()
    with pytest.raises(Stop):
        run_tiny(O, checkpointDir=str(tmp_path / 'cut'), progress=interrupt)
    O.reset()
    res = run_tiny(O, checkpointDir=str(tmp_path / 'cut'), resume=True)
    assert (tmp_path / 'cut' / 'layer_000.yade.gz').exists()
    assert len(res.layers) == 2
    assert np.array_equal(positions(O), full)


def test_vibrated_deposit_at_rest_in_container(O):
    mix = Mixture([Family('p', 0.5, Fixed(3 * mm), Prolate(2)), Family('o', 0.5, Fixed(4 * mm), Oblate(2))])
    box = Box((0, 0, 0), (22 * mm, 22 * mm, 50 * mm))
    st = Stability()
    res = deposit(mix, box, targetHeight=13 * mm, layerThickness=6.5 * mm, seed=3, progress=None,
                  vibration=Vibration(Gamma=1.5, frequency=60, cycles=4, rampCycles=1, perLayer=True, final=True),
                  stability=st)
    from yade import utils
    ids = [i for v in res.bodiesByFamily.values() for i in v]
    assert 150 <= len(ids) <= 300
    assert res.atRest
    vmax = max(O.bodies[i].state.vel.norm() for i in ids)
    assert vmax <= st.maxVelocity
    assert utils.unbalancedForce() <= st.unbalancedForce
    for i in ids:
        p = O.bodies[i].state.pos
        assert box.contains(p), tuple(p)
    # walls back at rest after the vibration
    for i in res.containerIds:
        assert O.bodies[i].state.vel.norm() == 0
    snap = res.snapshot(O)
    from ellipack import analysis
    hi_top = max(res.layers[-1]['height'], 1e-3)
    phi = analysis.packing_fraction(snap, analysis.default_window(snap, margin=4 * mm))
    assert 0.5 <= phi <= 0.72, phi
    # family volume fractions: within one largest grain of the target
    vol = {k: sum(O.bodies[i].state.mass / O.bodies[i].mat.density for i in v)
           for k, v in res.bodiesByFamily.items()}
    tot = sum(vol.values())
    vbig = math.pi / 6 * (4 * mm) ** 3
    for k in vol:
        assert abs(vol[k] / tot - 0.5) <= vbig / tot + 1e-12
    assert hi_top > 0


def test_spheres_are_volume_equivalent(O):
    run_tiny(O)
    ve = sorted(b.state.mass for b in O.bodies if b.dynamic)
    e_shapes = {b.shape.__class__.__name__ for b in O.bodies if b.dynamic}
    run_tiny(O, spheres=True)
    vs = sorted(b.state.mass for b in O.bodies if b.dynamic)
    s_shapes = {b.shape.__class__.__name__ for b in O.bodies if b.dynamic}
    assert e_shapes == {'Ellipsoid'} and s_shapes == {'Sphere'}
    assert len(ve) == len(vs)
    assert np.allclose(ve, vs, rtol=1e-12)
    assert math.isclose(sum(ve), sum(vs), rel_tol=1e-12)


def test_shapes_are_volume_equivalent():
    rng = np.random.default_rng(0)
    for shape in (Prolate(3), Oblate(4), Triaxial(3, 2, 1), Sphere(), Prolate(Uniform(1.5, 3))):
        a, b, c = shape.semiAxes(2e-3, rng)
        assert math.isclose(2 * (a * b * c) ** (1 / 3), 2e-3, rel_tol=1e-12)
    a, b, c = Prolate(2).semiAxes(1, rng)
    assert math.isclose(a / b, 2) and b == c
    a, b, c = Oblate(2).semiAxes(1, rng)
    assert math.isclose(b / a, 2) and b == c
    d = [LogNormal(1e-3, 0.2).sample(rng) for _ in range(2000)]
    assert abs(np.median(d) / 1e-3 - 1) < 0.03
    d = [Normal(1e-3, 1e-4).sample(rng) for _ in range(2000)]
    assert abs(np.mean(d) / 1e-3 - 1) < 0.01 and min(d) >= 0.7e-3


def test_bad_parameters(O):
    box = Box((0, 0, 0), (12 * mm, 12 * mm, 20 * mm))
    mix = tiny_mixture()
    with pytest.raises(ValueError, match='sum to 1'):
        Mixture([Family('a', 0.5, 1e-3), Family('b', 0.4, 1e-3)])
    with pytest.raises(ValueError, match='diameter'):
        Family('a', 1, -1e-3)
    with pytest.raises(ValueError, match='Fixed.value'):
        Fixed(0)
    with pytest.raises(ValueError, match='Uniform.hi'):
        Uniform(2, 1)
    with pytest.raises(TypeError, match='shape'):
        Family('a', 1, 1e-3, shape='prolate')
    with pytest.raises(ValueError, match='Prolate.ratio'):
        Prolate(0.5)
    with pytest.raises(ValueError, match='Box'):
        Box((0, 0, 0), (1, -1, 1))
    with pytest.raises(ValueError, match='segments'):
        Cylinder((0, 0, 0), 1e-2, 1e-2, segments=3)
    with pytest.raises(ValueError, match='targetHeight'):
        deposit(mix, box, targetHeight=30 * mm, layerThickness=8 * mm, progress=None)
    with pytest.raises(ValueError, match='layerThickness'):
        deposit(mix, box, targetHeight=10 * mm, layerThickness=2 * mm, progress=None)
    with pytest.raises(TypeError):
        deposit(mix, box, targetHeight=10 * mm, layerThickness=8 * mm, bogus=1)
    with pytest.raises(TypeError, match='vibration'):
        deposit(mix, box, targetHeight=10 * mm, layerThickness=8 * mm, vibration=3, progress=None)
    with pytest.raises(ValueError, match='Vibration.frequency'):
        Vibration(frequency=0)
    with pytest.raises(ValueError, match='resume'):
        deposit(mix, box, targetHeight=10 * mm, layerThickness=8 * mm, resume=True, progress=None)
    # too many grains for the slab under a cylinder top: clear error
    with pytest.raises(ValueError, match='container top|could not place'):
        deposit(mix, Cylinder((0, 0, 0), 8 * mm, 12 * mm), targetHeight=11 * mm, layerThickness=11 * mm,
                progress=None)
