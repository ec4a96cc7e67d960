"""Tests of ellipack.export (VTK files, headless PNG) and ellipack.plots."""

import os

import numpy as np
import pytest
import vtk
from scipy.spatial.transform import Rotation
from vtk.util.numpy_support import vtk_to_numpy

from ellipack import analysis as A
from ellipack import export as E
from ellipack import plots as P


def small_snapshot(n=40, seed=0, container="box"):
    rng = np.random.default_rng(seed)
    c = rng.uniform(0, 4, (n, 3))
    s = np.c_[rng.uniform(0.1, 0.2, n), rng.uniform(0.2, 0.3, n), rng.uniform(0.3, 0.4, n)]
    cont = ({"kind": "box", "lo": (-0.5, -0.5, -0.5), "hi": (4.5, 4.5, 4.5)} if container == "box"
            else {"kind": "cylinder", "center": (2.0, 2.0), "radius": 3.0, "zlo": -0.5, "zhi": 4.5})
    return A.Snapshot(np.arange(100, 100 + n), c, s, Rotation.random(n, random_state=seed).as_matrix(),
                      family=np.arange(n) % 3, velocities=rng.normal(size=(n, 3)), container=cont)


def read(path):
    r = vtk.vtkXMLPolyDataReader() if str(path).endswith(".vtp") else vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(str(path))
    r.Update()
    return r.GetOutput()


@pytest.mark.parametrize("ext", [".vtp", ".vtu"])
def test_write_vtk_points_and_arrays(tmp_path, ext):
    snap = small_snapshot()
    files = E.write_vtk(snap, tmp_path / f"grains{ext}")
    assert len(files) == 2 and all(os.path.exists(f) for f in files)
    d = read(files[0])
    assert d.GetNumberOfPoints() == snap.n_grains
    np.testing.assert_allclose(vtk_to_numpy(d.GetPoints().GetData()), snap.centers)
    pd = d.GetPointData()
    ncomp = {"id": 1, "family": 1, "semiAxes": 3, "eqDiameter": 1, "velocity": 3,
             "orientation": 4, "rotation": 9, "shapeTensor": 9, "shapeTensorSym": 9}
    for name, k in ncomp.items():
        a = pd.GetArray(name)
        assert a is not None, name
        assert a.GetNumberOfComponents() == k and a.GetNumberOfTuples() == snap.n_grains, name
    np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("id")), snap.ids)
    np.testing.assert_allclose(vtk_to_numpy(pd.GetArray("semiAxes")), snap.semi_axes)
    np.testing.assert_allclose(vtk_to_numpy(pd.GetArray("eqDiameter")),
                               2 * np.cbrt(snap.semi_axes.prod(1)))
    # quaternion (w, x, y, z) gives back the rotation
    q = vtk_to_numpy(pd.GetArray("orientation"))
    R = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()
    np.testing.assert_allclose(R, snap.rotations, atol=1e-12)
    box = read(files[1])
    assert box.GetBounds() == pytest.approx((-0.5, 4.5, -0.5, 4.5, -0.5, 4.5))


@pytest.mark.parametrize("array,extract", [("shapeTensor", False), ("shapeTensorSym", True)])
def test_shape_tensor_glyphs_are_the_ellipsoids(tmp_path, array, extract):
    """ParaView's Tensor Glyph (vtkTensorGlyph) with a unit sphere must draw
    each grain: its bounds equal the grain's exact bounding box."""
    snap = small_snapshot(n=5, seed=3)
    E.write_vtk(snap, tmp_path / "g.vtp")
    d = read(tmp_path / "g.vtp")
    d.GetPointData().SetActiveTensors(array)
    h = A.aabb_half_extents(snap.semi_axes, snap.rotations)
    sphere = vtk.vtkSphereSource()
    sphere.SetRadius(1.0)
    sphere.SetThetaResolution(200)
    sphere.SetPhiResolution(200)
    for i in range(snap.n_grains):
        one = vtk.vtkPolyData()
        pts = vtk.vtkPoints()
        pts.InsertNextPoint(d.GetPoint(i))
        one.SetPoints(pts)
        t = vtk.vtkDoubleArray()
        t.SetNumberOfComponents(9)
        t.InsertNextTuple(d.GetPointData().GetArray(array).GetTuple(i))
        one.GetPointData().SetTensors(t)
        tg = vtk.vtkTensorGlyph()
        tg.SetInputData(one)
        tg.SetSourceConnection(sphere.GetOutputPort())
        tg.SetExtractEigenvalues(extract)
        tg.ColorGlyphsOff()
        tg.ThreeGlyphsOff()
        tg.SymmetricOff()
        tg.ClampScalingOff()
        tg.SetScaleFactor(1.0)
        tg.Update()
        b = np.array(tg.GetOutput().GetBounds())
        c = snap.centers[i]
        np.testing.assert_allclose(b[0::2], c - h[i], atol=2e-3 * h[i].max())
        np.testing.assert_allclose(b[1::2], c + h[i], atol=2e-3 * h[i].max())


def test_surfaces_unit_sphere_and_ellipsoids(tmp_path):
    snap = A.Snapshot([1], [[0.0, 0.0, 0.0]], [[1.0, 1.0, 1.0]], None, family=[4],
                      velocities=[[3.0, 4.0, 0.0]])
    E.write_vtk_surfaces(snap, tmp_path / "s.vtp", resolution=16)
    d = read(tmp_path / "s.vtp")
    assert d.GetBounds() == pytest.approx((-1, 1, -1, 1, -1, 1), abs=1e-9)
    assert d.GetNumberOfPolys() > 100
    assert vtk_to_numpy(d.GetCellData().GetArray("velocityMagnitude")) == pytest.approx(5.0)
    assert set(vtk_to_numpy(d.GetCellData().GetArray("family"))) == {4}
    assert not os.path.exists(tmp_path / "s_container.vtp")     # no container
    # every vertex lies on its ellipsoid; cells are grouped per grain
    snap = small_snapshot(n=12, seed=2, container="cylinder")
    files = E.write_vtk_surfaces(snap, tmp_path / "e.vtp", resolution=10)
    d = read(files[0])
    x = vtk_to_numpy(d.GetPoints().GetData()).reshape(snap.n_grains, -1, 3)
    u = np.einsum("gji,gpj->gpi", snap.rotations, x - snap.centers[:, None]) / snap.semi_axes[:, None]
    np.testing.assert_allclose(np.linalg.norm(u, axis=2), 1.0, rtol=1e-9)
    grain = vtk_to_numpy(d.GetCellData().GetArray("grain"))
    assert np.bincount(grain).tolist() == [d.GetNumberOfCells() // 12] * 12
    cyl = read(files[1])
    assert cyl.GetBounds() == pytest.approx((-1, 5, -1, 5, -0.5, 4.5), abs=1e-9)


def _png(path):
    r = vtk.vtkPNGReader()
    r.SetFileName(str(path))
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    a = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)
    return w, h, a[..., :3].astype(int)


def test_render_png_headless(tmp_path, monkeypatch):
    """Without DISPLAY, render_png runs under xvfb-run; the picture has the
    requested size and shows coloured grains on the white background."""
    monkeypatch.delenv("DISPLAY", raising=False)
    snap = small_snapshot(n=60)
    out = E.render_png(snap, tmp_path / "side.png", view="side", color_by="family",
                       size=(640, 480))
    w, h, a = _png(out)
    assert (w, h) == (640, 480)
    nonwhite = (a < 250).any(axis=2).mean()
    coloured = (a.max(axis=2) - a.min(axis=2) > 60).mean()       # not grey/black/white
    assert nonwhite > 0.05 and coloured > 0.02, (nonwhite, coloured)
    # from written files, with a cut and another colouring
    E.write_vtk(snap, tmp_path / "g.vtp")
    out = E.render_png(str(tmp_path / "g.vtp"), tmp_path / "cut.png", view="iso",
                       color_by="velocity", slice=1.5, size=(500, 400))
    w, h, a = _png(out)
    assert (w, h) == (500, 400) and (a < 250).any(axis=2).mean() > 0.02
    E.write_vtk_surfaces(snap, tmp_path / "s.vtp", resolution=8)
    out = E.render_png(str(tmp_path / "s.vtp"), tmp_path / "top.png", view="top", color_by="size",
                       size=(300, 300))
    assert _png(out)[:2] == (300, 300)


def test_family_legend_labels(tmp_path, monkeypatch):
    # the legend names the families (index k = mixture family k), numbers without names
    lut, _ = E._lookup_table("family", np.array([0, 2, 1, 0]), ["small", "mid", "large"])
    assert [lut.GetAnnotation(k) for k in range(3)] == ["small", "mid", "large"]
    lut, _ = E._lookup_table("family", np.array([0, 2, 1, 0]))
    assert [lut.GetAnnotation(k) for k in range(3)] == ["0", "1", "2"]
    # the names reach the headless child: only the legend text differs between the pictures
    monkeypatch.delenv("DISPLAY", raising=False)
    snap = small_snapshot(n=60)
    kw = dict(view="side", color_by="family", size=(640, 480), title="t")
    _, _, plain = _png(E.render_png(snap, tmp_path / "plain.png", **kw))
    names = ["grains_a", "grains_b", "grains_c"]
    _, _, named = _png(E.render_png(snap, tmp_path / "named.png", family_names=names, **kw))
    diff = (plain != named).any(axis=2)
    assert diff.any()
    cols = np.nonzero(diff.any(axis=0))[0]
    assert cols.min() > 0.5 * 640                 # right of the grains: the legend


def test_render_png_rejects_bad_options(tmp_path):
    with pytest.raises(ValueError):
        E.render_png(small_snapshot(), tmp_path / "x.png", view="diagonal")
    with pytest.raises(ValueError):
        E.render_png(small_snapshot(), tmp_path / "x.png", color_by="colour")


def test_plots_write_pngs(tmp_path):
    snap = small_snapshot(n=300, seed=5)
    g = A.rdf(snap, window=((0, 0, 0), (4, 4, 4)), rmax=0.9)
    snap.contact_pairs = np.array([(i, i + 1) for i in range(299)] + [(0, 2), (5, 9)])
    co = A.coordination(snap)
    z, phi = A.packing_fraction_profile(snap, nbins=8, window=((0, 0, 0), (4, 4, 4)))
    rows = [{"aspect_ratio": ar, "phi": 0.6 + 0.05 * np.log(ar), "kind": k, "std": 0.002}
            for ar in (1, 1.5, 2, 3) for k in ("ellipsoid", "sphere")]
    A.write_csv(tmp_path / "sweep.csv", {k: [r[k] for r in rows] for k in rows[0]}, comment="sweep")
    files = [P.plot_rdf(g, tmp_path / "rdf.png"),
             P.plot_coordination_distribution(co, tmp_path / "z.png"),
             P.plot_packing_profile(z, phi, tmp_path / "phi.png", phi_bulk=0.1, d=g["d_mean"]),
             P.plot_phi_vs_aspect_ratio(rows, tmp_path / "ar.png", err="std"),
             P.plot_phi_vs_aspect_ratio(tmp_path / "sweep.csv", tmp_path / "ar2.png")]
    for f in files:
        w, h, a = _png(f)
        assert w > 300 and h > 300 and (a < 250).any(axis=2).mean() > 0.01
