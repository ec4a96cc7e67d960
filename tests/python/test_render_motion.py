"""Pictures of packings in motion: tessellation by size on screen, velocity arrows.
YADE-free (VTK under xvfb-run)."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ellipack.render import render_png, screen_resolution
from ellipack.snapshot import Snapshot
from ellipack.vtkdata import _unit_sphere, surface_polydata
from vtk.util.numpy_support import vtk_to_numpy

mm = 1e-3


def mixed_snapshot(n=60, seed=3):
    """Grains of 1.5 and 7.5 mm (case b's extremes) in a 30 mm box."""
    rng = np.random.default_rng(seed)
    d = np.where(np.arange(n) % 5 == 0, 7.5 * mm, 1.5 * mm)
    s = np.c_[d * 1.5 ** (2 / 3), d * 1.5 ** (-1 / 3), d * 1.5 ** (-1 / 3)] / 2   # prolate 1.5, volume of d
    c = np.c_[rng.uniform(4, 26, n), rng.uniform(4, 26, n), rng.uniform(4, 20, n)] * mm
    R = Rotation.random(n, random_state=seed).as_matrix()
    v = rng.normal(size=(n, 3)) * 0.05
    return Snapshot(np.arange(n), c, s, R, (d > 2 * mm).astype(int), v,
                    container={'kind': 'box', 'lo': [0, 0, 0], 'hi': [0.03, 0.03, 0.036]})


def test_screen_resolution_bounds_the_outline_error():
    snap = mixed_snapshot()
    from ellipack.vtkdata import container_polydata
    size = (1200, 900)
    n = screen_resolution(snap, 'side', size, cpd=container_polydata(snap.container))
    # the scale of the picture: the container (36 mm tall, 30 mm wide) fills the view
    from ellipack.render import _bounds, _view_extent
    half, *_ = _view_extent(_bounds(snap, container_polydata(snap.container)), 'side', size)
    r_px = snap.semi_axes.max(axis=1) * size[1] / (2 * half)
    sag = r_px * (1 - np.cos(np.pi / n))
    assert sag.max() <= 0.3 + 1e-12
    assert set(n[snap.family == 1]) != set(n[snap.family == 0])
    assert n[snap.family == 1].min() > n[snap.family == 0].max()          # large grains finer
    assert np.all(n % 4 == 0) and n.min() >= 8
    # the fixed resolution 12 of before left the 7.5 mm grains' outlines > 2 px off: faceted
    assert (r_px[snap.family == 1] * (1 - math.cos(math.pi / 12))).min() > 2


def test_mixed_resolution_surfaces_lie_on_the_ellipsoids():
    snap = mixed_snapshot(20)
    res = np.where(snap.family == 1, 40, 8)
    pd = surface_polydata(snap, res)
    x = vtk_to_numpy(pd.GetPoints().GetData())
    grain = vtk_to_numpy(pd.GetCellData().GetArray('grain'))
    fam = vtk_to_numpy(pd.GetCellData().GetArray('family'))
    assert np.array_equal(fam, snap.family[grain])
    # triangles per grain = those of its unit sphere
    counts = np.bincount(grain, minlength=snap.n_grains)
    for k in range(snap.n_grains):
        assert counts[k] == len(_unit_sphere(int(res[k]))[1]) - 1
    # every vertex of every cell lies on its grain's surface: (x−c)ᵀ R S⁻² Rᵀ (x−c) = 1
    conn = vtk_to_numpy(pd.GetPolys().GetConnectivityArray())
    off = vtk_to_numpy(pd.GetPolys().GetOffsetsArray())
    cell_of_vertex = np.repeat(np.arange(len(off) - 1), np.diff(off))
    g = grain[cell_of_vertex]
    q = np.einsum('nji,nj->ni', snap.rotations[g], x[conn] - snap.centers[g]) / snap.semi_axes[g]
    assert np.abs((q ** 2).sum(axis=1) - 1).max() < 1e-12


def _grain_pixels(im):
    """Non-white pixels below the title and left of the legend (white background)."""
    m = im.min(axis=2) < 240
    m[: int(0.12 * im.shape[0])] = False
    m[:, int(0.84 * im.shape[1]):] = False
    return m


def _read(path):
    from PIL import Image
    return np.asarray(Image.open(path).convert('RGB'))


def test_large_grain_outline_is_smooth_with_screen_resolution(tmp_path):
    """One large spheroid seen side on: the area of its picture is the ellipse's, π a c
    in pixels, within 1 % with the tessellation by size on screen; the fixed 12 of
    before lost > 3 % (a 12-gon)."""
    a, c = 6 * mm, 4 * mm
    snap = Snapshot(np.array([0]), np.array([[0., 0., 0.]]), np.array([[a, a, c]]), np.eye(3)[None],
                    np.array([0]), np.zeros((1, 3)))
    size = (800, 600)
    from ellipack.render import _bounds, _view_extent
    half, *_ = _view_extent(_bounds(snap, None), 'side', size)
    ppm = size[1] / (2 * half)
    exact = math.pi * a * c * ppm ** 2
    auto = _grain_pixels(_read(render_png(snap, tmp_path / 'auto.png', size=size, in_process=False))).sum()
    fixed = _grain_pixels(_read(render_png(snap, tmp_path / 'fixed.png', size=size, resolution=12, in_process=False))).sum()
    assert auto == pytest.approx(exact, rel=0.01)
    assert fixed < 0.97 * exact


def test_velocity_arrows_point_along_the_motion(tmp_path):
    """A grain moving +x and one moving −x: arrows (black) are drawn over them, on the
    side each grain moves to."""
    s = 3 * mm
    snap = Snapshot(np.array([0, 1]), np.array([[-10 * mm, 0, 0], [10 * mm, 0, 0]]), np.full((2, 3), s),
                    np.repeat(np.eye(3)[None], 2, axis=0), np.array([0, 0]), np.array([[0.2, 0, 0], [-0.2, 0, 0]]))
    size = (800, 600)
    plain = _read(render_png(snap, tmp_path / 'plain.png', size=size, color_by='velocity', in_process=False))
    arrows = _read(render_png(snap, tmp_path / 'arrows.png', size=size, color_by='velocity', arrows=True,
                              in_process=False))
    def inside(m):
        m = m.copy()
        m[: int(0.12 * size[1])] = False          # not the title
        m[:, int(0.84 * size[0]):] = False        # not the legend
        return m
    grain = inside(plain.min(axis=2) < 245)       # non-white: the two grains
    ys, xs = np.nonzero(grain)
    mid = 0.5 * (xs.min() + xs.max())
    c_left, c_right = xs[xs < mid].mean(), xs[xs >= mid].mean()
    dark = lambda im: im.max(axis=2) < 50
    new = inside(dark(arrows) & ~dark(plain))     # what the arrows add
    ys, xs = np.nonzero(new)
    left, right = xs[xs < mid], xs[xs >= mid]
    assert len(left) > 100 and len(right) > 100
    # grain 0 (left) moves +x: its arrow lies right of its centre; grain 1 moves −x
    assert left.mean() > c_left + 5 and right.mean() < c_right - 5
    # and reaches beyond the grain (1.5 diameters long, the grain's radius is 1/2 diameter)
    assert left.max() > xs.min() and left.max() > np.nonzero(grain)[1][np.nonzero(grain)[1] < mid].max()
