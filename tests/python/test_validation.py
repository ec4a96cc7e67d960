"""ellipack.validation: seed statistics, g(r) peak, window size checks, φ uncertainty."""
import math

import numpy as np
import pytest

from ellipack import analysis, validation


def lattice(n=10, d=1.0):
    """Simple cubic lattice of spheres of diameter d, spacing d, in [0, n d]^3: φ = π/6."""
    g = (np.arange(n) + 0.5) * d
    c = np.array(np.meshgrid(g, g, g, indexing='ij')).reshape(3, -1).T
    return analysis.Snapshot(None, c, np.full((len(c), 3), d / 2), None,
                             container={'kind': 'box', 'lo': [0, 0, 0], 'hi': [n * d] * 3})


def test_mean_se():
    m, se, n = validation.mean_se([1, 2, 3, 4, float('nan')])
    assert (m, n) == (2.5, 4)
    assert se == pytest.approx(math.sqrt(5 / 3) / 2)
    assert math.isnan(validation.mean_se([1.0])[1])


def test_difference_and_paired_difference():
    d, se, na, nb = validation.difference([0.60, 0.62], [0.58, 0.60, 0.62, 0.60])
    assert (na, nb) == (2, 4)
    assert d == pytest.approx(0.01)
    # SE_a = 0.01; SE_b = sqrt(0.0008 / 3) / 2
    assert se == pytest.approx(math.sqrt(0.01 ** 2 + 0.0008 / 3 / 4))
    # per seed: 0.60 - mean(0.58, 0.60) = 0.01 and 0.62 - 0.60 = 0.02; seed 3 is in one set only
    m, se, n = validation.paired_difference({1: 0.60, 2: 0.62, 3: 0.9}, {1: [0.58, 0.60], 2: [0.60]})
    assert n == 2 and m == pytest.approx(0.015) and se == pytest.approx(0.005)
    # a scatter the two sets share by seed cancels in the pairing, not in the unpaired difference
    base = {s: 0.1 * (-1) ** s * s for s in range(1, 9)}
    a = {s: v + 0.01 for s, v in base.items()}
    d, se, _, _ = validation.difference(list(a.values()), list(base.values()))
    m, pse, n = validation.paired_difference(a, base)
    assert d == pytest.approx(0.01) and se > 0.1
    assert (m, n) == (pytest.approx(0.01), 8) and pse == pytest.approx(0, abs=1e-12)


def test_seed_list():
    assert validation.seed_list('1-4,9') == [1, 2, 3, 4, 9]
    assert validation.seed_list('7') == [7]
    for bad, what in (('3-1', 'descending'), ('1,x', "'x' is not an integer"), ('1-3,2', 'repeated'),
                      ('', 'not an integer')):
        with pytest.raises(ValueError, match=what):
            validation.seed_list(bad)


def test_first_peak_finds_a_sampled_peak():
    x = 0.01 + 0.02 * np.arange(150)
    g = 1 + 2 * np.exp(-((x - 1.047) / 0.05) ** 2)
    h, pos = validation.first_peak(x, g)
    assert pos == pytest.approx(1.047, abs=0.002)
    assert h == pytest.approx(3.0, abs=0.02)
    with pytest.raises(ValueError):
        validation.first_peak(x[:10], g[:10])


def test_window_quality_flags_narrow_and_small_windows():
    s = lattice()
    narrow = validation.window_quality(s, ([4, 4, 1], [6, 6, 9]))      # 2 d wide
    assert not narrow['ok'] and narrow['width_d'] == pytest.approx(2.0)
    assert any('wide' in r for r in narrow['reasons'])
    good = validation.window_quality(s, ([2, 2, 2], [8, 8, 8]))        # 6 d, 216 grains
    assert good['ok'] and good['grains'] == pytest.approx(216, rel=1e-6)
    few = validation.window_quality(s, ([3, 3, 3], [7, 7, 7]), min_grains=100)   # 4 d, 64 grains
    assert not few['ok'] and len(few['reasons']) == 1 and 'grains' in few['reasons'][0]


def test_phi_uncertainty_on_a_lattice_and_a_gas():
    s = lattice()
    pu = validation.phi_uncertainty(s, ([1, 1, 1], [9, 9, 9]), n_sub=4)   # slabs of 2 whole cells
    assert pu['phi'] == pytest.approx(math.pi / 6, abs=1e-6)
    assert pu['se'] == pytest.approx(0, abs=1e-6)
    assert pu['slab_d'] == pytest.approx(2.0)
    # random (overlapping) gas of small spheres: the slabs scatter, SE > 0
    rng = np.random.default_rng(1)
    c = rng.uniform(0, 10, size=(1000, 3))
    gas = analysis.Snapshot(None, c, np.full((1000, 3), 0.3), None)
    pg = validation.phi_uncertainty(gas, ([1, 1, 1], [9, 9, 9]), n_sub=8)
    expect = 1000 * 4 / 3 * math.pi * 0.3 ** 3 / 1000
    assert pg['phi'] == pytest.approx(expect, rel=0.1)
    assert 0 < pg['se'] < 0.1 * pg['phi']


def test_rdf_near_of_a_lattice_counts_the_six_neighbours():
    """Simple cubic lattice, spacing d: the first shell (r = d) holds 6 neighbours, none
    closer; with a window 2 cells tall (too thin for analysis.rdf's first shell)."""
    s = lattice(12)
    g = validation.rdf_near(s, ([2, 2, 5], [10, 10, 7]), rmax_d=1.2)
    r, gg = g['r_over_d'], g['g']
    assert gg[r < 0.95].sum() == 0
    shell = (r > 0.95) & (r < 1.05)
    rho = 1.0
    n = (gg[shell] * rho * 4 / 3 * math.pi * ((r[shell] + 0.01) ** 3 - (r[shell] - 0.01) ** 3)).sum()
    assert n == pytest.approx(6, rel=1e-6)
    h, pos = validation.first_peak(r, gg)
    assert pos == pytest.approx(1.0, abs=0.011)


def test_summary_flags_a_small_window():
    """analysis.summary carries the window check and phi's sub-window standard error."""
    s = lattice()
    small = analysis.summary(s, window=([4, 4, 4], [6, 6, 6]), arrays=False)
    assert small['window_quality']['ok'] is False and small['window_quality']['reasons']
    big = analysis.summary(s, window=([1, 1, 1], [9, 9, 9]), arrays=False)
    assert big['window_quality']['ok'] is True
    assert big['packing_fraction'] == pytest.approx(math.pi / 6, abs=1e-6)
    assert big['packing_fraction_se'] == pytest.approx(0, abs=1e-6)
