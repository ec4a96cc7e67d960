"""Tests of ellipack.analysis against analytic configurations (no YADE: this file
runs where YADE is not installed).

Every expected number is computed independently of the code under test
(lattices, slice integrals of the quadratic form by numerical quadrature, Monte
Carlo with its own sampler).
"""

import json

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from ellipack import analysis as A


# ---------------------------------------------------------------- helpers

def lattice_snapshot(kind="sc", n=10, d=1.0):
    """Touching spheres of diameter d on an SC or FCC lattice filling a box
    container, with contacts at the nearest-neighbour distance."""
    if kind == "sc":
        a = d
        basis = np.zeros((1, 3))
    elif kind == "fcc":
        a = d * np.sqrt(2.0)
        basis = 0.5 * np.array([[0, 0, 0], [1, 1, 0], [1, 0, 1], [0, 1, 1]], float)
    else:
        raise ValueError(kind)
    g = np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"), -1).reshape(-1, 3)
    centers = ((g[:, None, :] + basis[None]) * a).reshape(-1, 3)
    N = len(centers)
    pairs = np.array(sorted(cKDTree(centers).query_pairs(d * 1.0001)))
    nrm = centers[pairs[:, 1]] - centers[pairs[:, 0]]
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    lo = centers.min(0) - d / 2
    hi = centers.max(0) + d / 2
    return A.Snapshot(np.arange(N), centers, np.full((N, 3), d / 2),
                      np.broadcast_to(np.eye(3), (N, 3, 3)), contact_pairs=pairs,
                      contact_normals=nrm, contact_points=centers[pairs[:, 0]] + nrm * d / 2,
                      container={"kind": "box", "lo": tuple(lo), "hi": tuple(hi)}), a


def one_grain(center, semi, R):
    return A.Snapshot([7], [center], [semi], [R])


def slab_volume(semi, R, c, axis, z0, z1):
    """Volume of the ellipsoid (x - c)^T A (x - c) <= 1, A = R S^-2 R^T, between the
    planes x_axis = z0 and z1, by numerical quadrature of its slice areas: the slice
    at x_axis = c_axis + t is the ellipse (u - u*)^T A_uu (u - u*) <= 1 - t^2 (A^-1)_kk^-1
    of area pi (1 - t^2 / (A^-1)_kk) / sqrt(det A_uu) (Schur complement; own
    derivation, no code shared with the cap formula of the code)."""
    A = R @ np.diag(1 / np.asarray(semi, float) ** 2) @ R.T
    h2 = np.linalg.inv(A)[axis, axis]
    other = [i for i in range(3) if i != axis]
    det_uu = np.linalg.det(A[np.ix_(other, other)])
    area = lambda t: np.pi * max(1 - t * t / h2, 0.0) / np.sqrt(det_uu)
    h = np.sqrt(h2)
    t0, t1 = np.clip([z0 - c[axis], z1 - c[axis]], -h, h)
    return quad(area, t0, t1, epsabs=0, epsrel=1e-13)[0]


def mc_fraction_inside(center, semi, R, lo, hi, n, seed):
    """Monte Carlo oracle: uniform points in the ellipsoid by rejection from
    its bounding cube in body coordinates (own sampler, no code shared)."""
    rng = np.random.default_rng(seed)
    s = np.asarray(semi)
    hits = inside = 0
    while hits < n:
        u = rng.uniform(-1, 1, size=(n, 3))
        u = u[(u * u).sum(1) <= 1.0]
        x = center + (u * s) @ np.asarray(R).T
        inside += ((x >= lo) & (x <= hi)).all(1).sum()
        hits += len(u)
    return inside / hits, hits


# ---------------------------------------------------------------- volumes

def test_volume_and_equivalent_diameter():
    s = np.array([[1.0, 2.0, 3.0], [0.5, 0.5, 0.5]])
    assert A.ellipsoid_volume(s) == pytest.approx([8 * np.pi, np.pi / 6])
    assert A.equivalent_diameter(s) == pytest.approx([2 * 6 ** (1 / 3), 1.0])


def test_aabb_half_extents_rotated():
    R = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    h = A.aabb_half_extents([[3.0, 1.0, 2.0]], [R])
    assert h[0] == pytest.approx([1.0, 3.0, 2.0])
    R45 = Rotation.from_euler("z", 45, degrees=True).as_matrix()
    h = A.aabb_half_extents([[3.0, 1.0, 2.0]], [R45])
    assert h[0] == pytest.approx([np.sqrt(5.0), np.sqrt(5.0), 2.0])


def test_slice_integral_oracle_gives_the_volume():
    R = Rotation.random(random_state=9).as_matrix()
    semi = np.array([0.3, 0.7, 1.1])
    for axis in range(3):
        assert slab_volume(semi, R, np.zeros(3), axis, -9, 9) == pytest.approx(4 / 3 * np.pi * semi.prod(),
                                                                                rel=1e-13)


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("side", ["lo", "hi"])
def test_one_plane_cut_matches_slice_integral(axis, side):
    rng = np.random.default_rng(10 + axis)
    semi = np.array([0.3, 0.7, 1.1])
    for k in range(5):
        R = Rotation.random(random_state=100 * axis + k).as_matrix()
        c = rng.uniform(-0.2, 0.2, 3)
        lo, hi = np.full(3, -5.0), np.full(3, 5.0)
        hsupp = np.sqrt((R @ np.diag(semi ** 2) @ R.T)[axis, axis])
        cut = c[axis] + rng.uniform(-0.95, 0.95) * hsupp
        (lo if side == "lo" else hi)[axis] = cut
        expected = slab_volume(semi, R, c, axis, lo[axis], hi[axis])
        got = A.volume_inside_window(one_grain(c, semi, R), lo, hi)
        assert got == pytest.approx(expected, rel=1e-12, abs=1e-14)


def test_slab_two_parallel_planes_matches_slice_integral():
    semi = np.array([0.4, 0.4, 1.2])
    R = Rotation.from_euler("xy", [30, 50], degrees=True).as_matrix()
    c = np.array([0.1, -0.05, 0.2])
    lo, hi = np.array([-5, -0.3, -5.0]), np.array([5, 0.25, 5.0])
    got = A.volume_inside_window(one_grain(c, semi, R), lo, hi)
    assert got == pytest.approx(slab_volume(semi, R, c, 1, lo[1], hi[1]), rel=1e-12)


# Stated accuracy of volume_inside_window for grains cut by 2+ planes.
STATED_ABS_FRACTION_ERROR = 1e-7


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_corner_cut_matches_monte_carlo(seed):
    rng = np.random.default_rng(seed)
    semi = rng.uniform(0.3, 1.2, 3)
    R = Rotation.random(random_state=seed).as_matrix()
    c = np.zeros(3)
    h = np.linalg.norm(R @ np.diag(semi), axis=1)
    lo = rng.uniform(-0.5, 0.0, 3) * h          # corner inside the grain
    hi = np.array([10.0, 10.0, 10.0])
    hi[0] = lo[0] + 0.6 * h[0]                   # and an edge on the other side
    vol = A.volume_inside_window(one_grain(c, semi, R), lo, hi)
    f = vol / (4 / 3 * np.pi * semi.prod())
    p, n = mc_fraction_inside(c, semi, R, lo, hi, 2_000_000, seed)
    sigma = np.sqrt(p * (1 - p) / n)
    assert abs(f - p) < STATED_ABS_FRACTION_ERROR + 5 * sigma, (f, p, sigma)


def test_boxes_tiling_space_sum_to_full_volume():
    """Stated accuracy on edges/corners: 27 boxes tiling space cut a grain by
    up to 6 planes; the pieces must add up to the whole volume."""
    rng = np.random.default_rng(5)
    edges = np.array([-3.0, -0.31, 0.17, 3.0])
    for k in range(10):
        semi = rng.uniform(0.2, 1.0, 3)
        R = Rotation.random(random_state=50 + k).as_matrix()
        snap = one_grain(rng.uniform(-0.2, 0.2, 3), semi, R)
        tot = 0.0
        for i in range(3):
            for j in range(3):
                for l in range(3):
                    lo = edges[[i, j, l]]
                    hi = edges[[i + 1, j + 1, l + 1]]
                    tot += A.volume_inside_window(snap, lo, hi)
        full = 4 / 3 * np.pi * semi.prod()
        # 27 pieces, each within the stated accuracy
        assert abs(tot - full) / full < 27 * STATED_ABS_FRACTION_ERROR


def test_grain_outside_near_corner_has_zero_volume():
    # sphere of radius 1 at (1.5,1.5,0): its AABB overlaps the window,
    # the sphere itself does not (distance to the window edge 0.8 sqrt 2 > 1)
    snap = one_grain([1.5, 1.5, 0.0], [1.0, 1.0, 1.0], np.eye(3))
    lo, hi = np.array([-5.0, -5.0, -5.0]), np.array([0.7, 0.7, 5.0])
    assert A.volume_inside_window(snap, lo, hi) == pytest.approx(0.0, abs=1e-10)


# ---------------------------------------------------------------- packing fraction

def test_sc_lattice_packing_fraction():
    snap, a = lattice_snapshot("sc", 10)
    assert A.packing_fraction(snap) == pytest.approx(np.pi / 6, rel=1e-9)
    # window not aligned with the lattice but an integer number of cells wide
    lo = np.array([2.13, 1.71, 2.37])
    phi = A.packing_fraction(snap, (lo, lo + 5 * a))
    assert phi == pytest.approx(np.pi / 6, rel=1e-7)
    assert A.void_ratio(snap, (lo, lo + 5 * a)) == pytest.approx((1 - np.pi / 6) / (np.pi / 6), rel=1e-6)
    assert A.void_ratio(0.5) == pytest.approx(1.0)


def test_fcc_lattice_packing_fraction():
    snap, a = lattice_snapshot("fcc", 8)
    lo = np.array([2.3, 2.9, 3.1]) * a / 2
    phi = A.packing_fraction(snap, (lo, lo + 3 * a))
    assert phi == pytest.approx(np.pi / (3 * np.sqrt(2)), rel=1e-7)


def test_default_window_is_away_from_walls_and_top():
    snap, a = lattice_snapshot("sc", 10)
    lo, hi = A.default_window(snap)
    assert lo == pytest.approx([1.5, 1.5, 1.5])
    assert hi == pytest.approx([7.5, 7.5, 7.5])
    # container taller than the pack: the top follows the pack surface
    snap.container = {"kind": "box", "lo": (-0.5, -0.5, -0.5), "hi": (9.5, 9.5, 30.0)}
    assert A.default_window(snap)[1][2] == pytest.approx(7.5)
    snap.container = {"kind": "cylinder", "center": (4.5, 4.5), "radius": 5.0,
                      "zlo": -0.5, "zhi": 9.5}
    lo, hi = A.default_window(snap)
    assert hi[0] - lo[0] == pytest.approx(2 * 3.0 / np.sqrt(2))


def test_packing_profile_sc():
    snap, a = lattice_snapshot("sc", 10)
    z, phi = A.packing_fraction_profile(snap, nbins=10)   # slabs = lattice layers
    assert len(z) == 10
    assert z == pytest.approx(np.arange(10.0))
    assert phi == pytest.approx(np.full(10, np.pi / 6), rel=1e-9)
    z, phi = A.packing_fraction_profile(snap, nbins=20)   # half layers: symmetric caps
    assert phi == pytest.approx(np.full(20, np.pi / 6), rel=1e-9)


# ---------------------------------------------------------------- contacts

def test_sc_coordination_is_six_inside():
    snap, a = lattice_snapshot("sc", 8)
    co = A.coordination(snap, window="default", exclude_rattlers=False)
    assert co["Z"] == pytest.approx(6.0)
    assert co["distribution"]["count"][6] == co["n_grains"]
    # whole sample: 2M/N with the surface deficit, no rattler (>= 3 contacts)
    n = 8
    M = 3 * n * n * (n - 1)
    co = A.coordination(snap, exclude_rattlers=False)
    assert co["Z_all"] == pytest.approx(2 * M / n ** 3)
    # frictionless rule: corner grains have 3 < 4 contacts: they are rattlers, and then
    # their neighbours on the edges drop to 3, ... the whole SC cube erodes away
    co = A.coordination(snap, min_contacts=4, walls=False)
    assert co["n_rattlers"] == n ** 3 and np.isnan(co["Z"])
    co = A.coordination(snap, min_contacts=3)
    assert co["n_rattlers"] == 0 and co["Z"] == pytest.approx(co["Z_all"])
    # default (frictional) rule: >= 2 contacts, walls count: no rattler in the lattice
    co = A.coordination(snap)
    assert co["n_rattlers"] == 0 and co["min_contacts"] == 2 and co["walls_counted"]


def test_fcc_coordination_is_twelve_inside():
    snap, a = lattice_snapshot("fcc", 6)
    co = A.coordination(snap, window="default")
    assert co["Z"] == pytest.approx(12.0)
    assert co["n_rattlers"] == 0


def test_rattlers_removed_iteratively():
    # tetrahedron-like core 0..4 fully connected (4 contacts each), a chain
    # 5-6 hanging on it (6 has 1 contact, 5 has 2 -> both rattlers once 6
    # is removed), grain 7 has 4 contacts but two are with rattlers 5, 6.
    core = [(i, j) for i in range(5) for j in range(i + 1, 5)]
    pairs = core + [(0, 5), (4, 5), (5, 6), (6, 7), (5, 7), (7, 1), (7, 2)]
    r = A.find_rattlers(9, pairs, min_contacts=4)
    assert r.tolist() == [False] * 5 + [True, True, True, True]   # 8: no contact
    # wall contacts rescue grain 7 (2 walls + 2 core contacts)
    wc = np.zeros(9, int)
    wc[7] = 2
    r = A.find_rattlers(9, pairs, 4, wall_counts=wc)
    assert r[7] == False and r[5] and r[6]  # noqa: E712
    snap = A.Snapshot(np.arange(9), np.zeros((9, 3)), np.ones((9, 3)), None,
                      contact_pairs=pairs, wall_contacts=[7, 7])
    co = A.coordination(snap, min_contacts=4, walls=False)
    assert co["n_rattlers"] == 4
    assert co["Z_nonrattler"] == pytest.approx(4.0)          # the 5-clique
    assert co["Z_all"] == pytest.approx(2 * len(pairs) / 9)
    assert co["Z_with_walls"] == pytest.approx((2 * len(pairs) + 2) / 9)
    co = A.coordination(snap, min_contacts=4, walls=True)
    assert co["n_rattlers"] == 3                              # 7 rescued
    # default frictional rule (>= 2 contacts, walls count): only the isolated grain 8
    co_default = A.coordination(snap)
    assert co_default["rattler_mask"].tolist() == [False] * 8 + [True]
    # 10 clique pairs + (7,1), (7,2), both ends counted, + 2 wall contacts
    assert co["Z_nonrattler"] == pytest.approx((2 * 12 + 2) / 6)
    k = np.bincount(np.array(pairs).ravel(), minlength=9)
    assert co["distribution"]["count"].sum() == 9
    n0, n1 = (k == 0).sum(), (k == 1).sum()
    co = A.coordination(snap, walls=False)
    assert co["Z_mechanical"] == pytest.approx((k.sum() - n1) / (9 - n0 - n1))


# ---------------------------------------------------------------- g(r)

def test_rdf_sc_peaks_and_coordination_shells():
    snap, a = lattice_snapshot("sc", 14)
    g = A.rdf(snap, rmax=1.9)
    dr = g["dr"]
    assert dr == pytest.approx(0.02)
    r, gr = g["r"], g["g"]
    big = r[gr > 0.5 * gr.max() / 10]
    # the only non-empty shells are at 1, sqrt 2, sqrt 3
    for shell in (1.0, np.sqrt(2), np.sqrt(3)):
        assert np.any(np.abs(big - shell) <= dr)
    assert np.all(np.min(np.abs(big[:, None] - np.array([1, np.sqrt(2), np.sqrt(3)])), 1) <= dr)
    # integrated: rho * int g 4 pi r^2 dr = 6, 6+12, 6+12+8
    rho = g["number_density"]
    n_of_r = np.cumsum(rho * gr * 4 / 3 * np.pi * np.diff(g["edges"] ** 3))
    for rcut, nexp in ((1.2, 6), (1.6, 18), (1.85, 26)):
        assert n_of_r[np.searchsorted(r, rcut)] == pytest.approx(nexp, rel=1e-9)
        assert g["coordination_integral"][np.searchsorted(r, rcut)] == pytest.approx(nexp)
    assert rho == pytest.approx(1.0)


def test_rdf_ideal_gas_is_one():
    rng = np.random.default_rng(0)
    N = 60000
    L = 30.0
    c = rng.uniform(0, L, (N, 3))
    snap = A.Snapshot(np.arange(N), c, np.full((N, 3), 0.5), None,
                      container={"kind": "box", "lo": (0, 0, 0), "hi": (L, L, L)})
    g = A.rdf(snap, dr=0.1, rmax=3.0, window=((0, 0, 0), (L, L, L)))
    sel = g["r"] > 1.0
    assert np.mean(g["g"][sel]) == pytest.approx(1.0, abs=0.01)
    assert np.all(np.abs(g["g"][sel] - 1) < 0.15)


# ---------------------------------------------------------------- orientation

def prolates(R, semi=(0.2, 0.2, 0.6)):
    N = len(R)
    return A.Snapshot(np.arange(N), np.zeros((N, 3)), np.tile(semi, (N, 1)), R)


def test_nematic_aligned_and_horizontal():
    N = 50
    o = A.orientation_order(prolates(np.tile(np.eye(3), (N, 1, 1))))
    assert o["S"] == pytest.approx(1.0)
    assert o["lambda_max"] == pytest.approx(1.0)
    assert np.abs(o["director"]) == pytest.approx([0, 0, 1])
    # long axis horizontal with random azimuth: rotate body z to the xy plane
    phi = np.random.default_rng(1).uniform(0, 2 * np.pi, N)
    R = (Rotation.from_euler("z", phi) * Rotation.from_euler("y", 90, degrees=True)).as_matrix()
    o = A.orientation_order(prolates(R))
    assert o["S"] == pytest.approx(-0.5)
    # oblate grains lying flat: short axis vertical -> S = 1
    o = A.orientation_order(prolates(R, semi=(0.5, 0.5, 0.2)))
    assert o["S"] == pytest.approx(-0.5)  # short axis (body z) is horizontal here
    o = A.orientation_order(prolates(np.tile(np.eye(3), (N, 1, 1)), semi=(0.5, 0.5, 0.2)))
    assert o["S"] == pytest.approx(1.0)
    # triaxial: longest axis (body x here) used
    o = A.orientation_order(prolates(np.tile(np.eye(3), (N, 1, 1)), semi=(0.9, 0.5, 0.2)))
    assert o["S"] == pytest.approx(-0.5)
    # spheres have no axis
    assert A.orientation_order(prolates(np.tile(np.eye(3), (N, 1, 1)), semi=(1, 1, 1)))["n_used"] == 0


def test_nematic_isotropic_is_near_zero():
    N = 4000
    o = A.orientation_order(prolates(Rotation.random(N, random_state=3).as_matrix()))
    assert abs(o["S"]) < 3 / np.sqrt(5 * N)
    assert np.trace(o["Q"]) == pytest.approx(0.0, abs=1e-12)
    assert o["lambda_max"] < 0.1


# ---------------------------------------------------------------- fabric

def test_fabric_isotropic_and_uniaxial():
    rng = np.random.default_rng(4)
    n = rng.normal(size=(20000, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    snap = A.Snapshot([0], [[0, 0, 0]], [[1, 1, 1]], None)
    f = A.fabric_tensor(snap, normals=n)
    assert np.trace(f["F"]) == pytest.approx(1.0)
    assert f["F"] == pytest.approx(np.eye(3) / 3, abs=0.01)
    assert f["a"] < 0.05
    # all vertical: F = e_z e_z, a_ij = 15/2 (F - I/3): a_zz = 5
    f = A.fabric_tensor(snap, normals=np.tile([0, 0, -1.0], (10, 1)))
    assert f["F"] == pytest.approx(np.diag([0, 0, 1.0]))
    assert f["a_vertical"] == pytest.approx(5.0)
    assert f["a"] == pytest.approx(5.0)
    # SC lattice: normals along the 3 axes equally
    s, _ = lattice_snapshot("sc", 5)
    assert A.fabric_tensor(s)["F"] == pytest.approx(np.eye(3) / 3)


# ---------------------------------------------------------------- I/O

def test_npz_round_trip_and_summary(tmp_path):
    snap, a = lattice_snapshot("fcc", 5)
    snap.rotations = Rotation.random(snap.n_grains, random_state=1).as_matrix()
    snap.semi_axes = snap.semi_axes * [1.0, 0.8, 0.6]
    snap.family = np.arange(snap.n_grains) % 3
    snap.wall_contacts = np.array([0, 1, 1])
    p = tmp_path / "s.npz"
    snap.to_npz(p)
    s2 = A.Snapshot.from_npz(p)
    for k in ("ids", "centers", "semi_axes", "rotations", "family", "velocities",
              "contact_pairs", "contact_normals", "wall_contacts"):
        np.testing.assert_array_equal(getattr(s2, k), getattr(snap, k))
    assert s2.container["kind"] == "box"
    assert s2.container["lo"] == pytest.approx(snap.container["lo"])
    # all grains turned alike (a periodic packing) and a window two FCC cells wide, not
    # aligned with the lattice: the grains (inside the touching spheres, no overlap)
    # fill it at exactly the lattice value 4 V / a^3
    s2.rotations[:] = Rotation.from_euler("zyx", [20, 35, 50], degrees=True).as_matrix()
    lo = np.array([1.3, 1.1, 0.9]) * a
    summ = A.summary(s2, window=(lo, lo + 2 * a))
    phi = 4 * (4 / 3 * np.pi * 0.5 * 0.4 * 0.3) / a ** 3
    assert summ["n_grains"] == snap.n_grains
    assert summ["families"] == {0: 167, 1: 167, 2: 166}
    assert summ["packing_fraction"] == pytest.approx(phi, rel=1e-9)
    assert summ["void_ratio"] == pytest.approx((1 - phi) / phi, rel=1e-8)
    assert summ["window"]["lo"] == pytest.approx(lo) and summ["window"]["margin"] is None
    A.write_json(summ, tmp_path / "s.json")
    back = json.loads((tmp_path / "s.json").read_text())
    assert back["packing_fraction"] == pytest.approx(summ["packing_fraction"])
    assert len(back["profile"]["phi"]) == 20
    A.write_csv(tmp_path / "g.csv", {"r": summ["rdf"]["r"], "g": summ["rdf"]["g"]}, comment="g(r)")
    lines = (tmp_path / "g.csv").read_text().splitlines()
    assert lines[0] == "# g(r)" and lines[1] == "r,g"
    assert len(lines) == 2 + len(summ["rdf"]["r"])
    files = A.write_summary_csvs(summ, str(tmp_path / "run"))
    assert [f.rsplit("_", 1)[1] for f in files] == ["rdf.csv", "coordination.csv", "profile.csv"]
    prof = np.loadtxt(files[2], delimiter=",", skiprows=2)       # comment, header
    assert prof[:, 1] == pytest.approx(summ["profile"]["phi"])


def test_subset_reindexes_contacts():
    snap, a = lattice_snapshot("sc", 4)
    keep = snap.centers[:, 2] < 1.5
    sub = snap.subset(keep)
    assert sub.n_grains == 32
    assert sub.n_contacts == 2 * 24 + 16
    assert sub.contact_pairs.max() < 32
