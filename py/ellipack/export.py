"""VTK files for ParaView and PNG pictures of packings, with VTK.

* :func:`write_vtk` -- one point per grain (``.vtp`` or ``.vtu``) with the
  arrays ParaView needs to draw glyphs (``shapeTensor`` for Tensor Glyph),
  plus the container in ``<stem>_container.vtp``;
* :func:`write_vtk_surfaces` -- a tessellated surface of every grain in one
  ``vtkPolyData`` (cell data per grain);
* :func:`render_png` -- an off-screen picture.  VTK needs an X display here:
  without ``DISPLAY`` the rendering runs in a child process under
  ``xvfb-run -a`` (this file's command line, see ``python3 export.py -h``).

Only NumPy and VTK are imported; this file runs as a plain script too, so
the headless child does not boot YADE through the package ``__init__``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import vtk
from vtk.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray, vtk_to_numpy

if __package__:
    from . import analysis as _an
else:  # run as a file (headless child): load the sibling module directly
    import importlib.util as _ilu

    _spec = _ilu.spec_from_file_location(
        "_ellipack_analysis", os.path.join(os.path.dirname(os.path.abspath(__file__)), "analysis.py"))
    _an = _ilu.module_from_spec(_spec)
    sys.modules[_spec.name] = _an          # dataclasses look their module up
    _spec.loader.exec_module(_an)

Snapshot = _an.Snapshot

__all__ = ["write_vtk", "write_vtk_surfaces", "write_container", "grain_polydata",
           "surface_polydata", "container_polydata", "render_png"]


# --------------------------------------------------------------------------
# data sets
# --------------------------------------------------------------------------

def _arr(a, name):
    v = numpy_to_vtk(np.ascontiguousarray(a), deep=True)
    v.SetName(name)
    return v


def _quat_wxyz(R):
    from scipy.spatial.transform import Rotation
    q = Rotation.from_matrix(R).as_quat()          # x, y, z, w
    return np.ascontiguousarray(q[:, [3, 0, 1, 2]]) if len(R) else np.zeros((0, 4))


def _vtk_tensor(M):
    """(N,3,3) -> (N,9) in VTK's order, component i + 3 j = M[i, j], so that
    ``vtkTensorGlyph`` with ExtractEigenvalues off takes column j of M."""
    return np.ascontiguousarray(np.transpose(M, (0, 2, 1)).reshape(-1, 9))


def grain_polydata(snap: Snapshot) -> vtk.vtkPolyData:
    """One vertex per grain at its centre, with point data:

    ``id`` (YADE id), ``family``, ``semiAxes`` [m] (body frame), ``eqDiameter``
    [m], ``velocity`` [m/s], ``orientation`` (unit quaternion, w x y z),
    ``rotation`` (R_WB, 9 components), ``shapeTensor`` = R diag(s) (columns =
    body axes scaled by the semi-axes: ParaView Tensor Glyph with "Extract
    eigenvalues" OFF and a unit-radius sphere source draws the ellipsoid) and
    ``shapeTensorSym`` = R diag(s) R^T (same ellipsoid with "Extract
    eigenvalues" ON, ParaView's default).  Tensors use VTK's component order.
    """
    n = snap.n_grains
    pd = vtk.vtkPolyData()
    pts = vtk.vtkPoints()
    pts.SetData(_arr(snap.centers.astype(float), "centers"))
    pd.SetPoints(pts)
    verts = vtk.vtkCellArray()
    verts.SetData(numpy_to_vtkIdTypeArray(np.arange(n + 1, dtype=np.int64), deep=True),
                  numpy_to_vtkIdTypeArray(np.arange(n, dtype=np.int64), deep=True))
    pd.SetVerts(verts)
    R, s = snap.rotations, snap.semi_axes
    M = R * s[:, None, :]
    data = pd.GetPointData()
    for a in (_arr(snap.ids.astype(np.int64), "id"), _arr(snap.family.astype(np.int32), "family"),
              _arr(s, "semiAxes"), _arr(_an.equivalent_diameter(s), "eqDiameter"),
              _arr(snap.velocities, "velocity"), _arr(_quat_wxyz(R), "orientation"),
              _arr(_vtk_tensor(R), "rotation"), _arr(_vtk_tensor(M), "shapeTensor"),
              _arr(_vtk_tensor(M @ np.transpose(R, (0, 2, 1))), "shapeTensorSym")):
        data.AddArray(a)
    data.SetActiveScalars("family")
    data.SetActiveVectors("velocity")
    data.SetActiveTensors("shapeTensor")
    return pd


def _unit_sphere(resolution: int):
    src = vtk.vtkSphereSource()
    src.SetRadius(1.0)
    src.SetOutputPointsPrecision(vtk.vtkAlgorithm.DOUBLE_PRECISION)
    src.SetThetaResolution(max(int(resolution), 3))
    src.SetPhiResolution(max(int(resolution) // 2 + 1, 3))
    src.Update()
    sp = src.GetOutput()
    p = vtk_to_numpy(sp.GetPoints().GetData()).astype(float)
    polys = sp.GetPolys()
    offsets = vtk_to_numpy(polys.GetOffsetsArray()).astype(np.int64)
    conn = vtk_to_numpy(polys.GetConnectivityArray()).astype(np.int64)
    return p, offsets, conn


def surface_polydata(snap: Snapshot, resolution: int = 16, mask=None) -> vtk.vtkPolyData:
    """Triangulated surfaces of the grains (all, or those in ``mask``).

    Each grain is ``vtkSphereSource`` (radius 1) mapped by x = c + R S u,
    normals by (R S)^-T; cell data ``family``, ``id``, ``grain`` (index in
    the snapshot), ``eqDiameter`` [m], ``velocityMagnitude`` [m/s].
    """
    idx = np.arange(snap.n_grains) if mask is None else np.arange(snap.n_grains)[mask]
    u, off, conn = _unit_sphere(resolution)
    g, P, T = len(idx), len(u), len(off) - 1
    B = snap.rotations[idx] * snap.semi_axes[idx][:, None, :]
    x = snap.centers[idx][:, None, :] + np.einsum("gij,pj->gpi", B, u)
    nrm = np.einsum("gij,pj->gpi", snap.rotations[idx] / snap.semi_axes[idx][:, None, :], u)
    nrm /= np.linalg.norm(nrm, axis=2, keepdims=True)
    pd = vtk.vtkPolyData()
    pts = vtk.vtkPoints()
    pts.SetData(_arr(x.reshape(-1, 3), "points"))
    pd.SetPoints(pts)
    all_conn = (conn[None, :] + P * np.arange(g)[:, None]).reshape(-1)
    all_off = np.concatenate([(off[:-1][None, :] + len(conn) * np.arange(g)[:, None]).reshape(-1),
                              [len(conn) * g]])
    cells = vtk.vtkCellArray()
    cells.SetData(numpy_to_vtkIdTypeArray(all_off.astype(np.int64), deep=True),
                  numpy_to_vtkIdTypeArray(all_conn.astype(np.int64), deep=True))
    pd.SetPolys(cells)
    pd.GetPointData().SetNormals(_arr(nrm.reshape(-1, 3), "Normals"))
    rep = lambda a: np.repeat(a, T, axis=0)
    cd = pd.GetCellData()
    for a in (_arr(rep(snap.family[idx].astype(np.int32)), "family"),
              _arr(rep(snap.ids[idx].astype(np.int64)), "id"),
              _arr(rep(idx.astype(np.int64)), "grain"),
              _arr(rep(_an.equivalent_diameter(snap.semi_axes[idx])), "eqDiameter"),
              _arr(rep(np.linalg.norm(snap.velocities[idx], axis=1)), "velocityMagnitude")):
        cd.AddArray(a)
    cd.SetActiveScalars("family")
    return pd


def container_polydata(container, resolution: int = 96):
    """Container outline as lines: the 12 edges of a box, or the rims and 8
    generatrices of a cylinder (axis z).  None if no container."""
    if not container:
        return None
    if container["kind"] == "box":
        src = vtk.vtkOutlineSource()
        lo, hi = container["lo"], container["hi"]
        src.SetBounds(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])
        src.Update()
        return src.GetOutput()
    if container["kind"] == "cylinder":
        cx, cy = container["center"]
        r, z0, z1 = container["radius"], container["zlo"], container["zhi"]
        ang = 2 * np.pi * np.arange(resolution) / resolution
        ring = np.c_[cx + r * np.cos(ang), cy + r * np.sin(ang)]
        p = np.vstack([np.c_[ring, np.full(resolution, z0)], np.c_[ring, np.full(resolution, z1)]])
        lines = vtk.vtkCellArray()
        for k in (0, resolution):
            lines.InsertNextCell(resolution + 1)
            for i in range(resolution + 1):
                lines.InsertCellPoint(k + i % resolution)
        for i in range(0, resolution, max(resolution // 8, 1)):
            lines.InsertNextCell(2)
            lines.InsertCellPoint(i)
            lines.InsertCellPoint(resolution + i)
        pd = vtk.vtkPolyData()
        pts = vtk.vtkPoints()
        pts.SetData(_arr(p, "points"))
        pd.SetPoints(pts)
        pd.SetLines(lines)
        return pd
    raise ValueError(f"unknown container kind {container['kind']!r}")


# --------------------------------------------------------------------------
# files
# --------------------------------------------------------------------------

def _write(data, path):
    path = str(path)
    if path.endswith(".vtu"):
        ug = vtk.vtkAppendFilter()          # polydata -> unstructured grid
        ug.AddInputData(data)
        ug.Update()
        data = ug.GetOutput()
        w = vtk.vtkXMLUnstructuredGridWriter()
    elif path.endswith(".vtp"):
        w = vtk.vtkXMLPolyDataWriter()
    else:
        raise ValueError(f"{path}: use a .vtp or .vtu file name")
    w.SetFileName(path)
    w.SetInputData(data)
    w.SetDataModeToAppended()
    w.SetCompressorTypeToZLib()
    if w.Write() != 1:
        raise OSError(f"VTK could not write {path}")
    return path


def _container_path(path):
    stem, _ = os.path.splitext(str(path))
    return stem + "_container.vtp"


def write_container(container, path):
    """Write the container outline (:func:`container_polydata`) to ``path``
    (.vtp); returns the path, or None without a container."""
    pd = container_polydata(container)
    return None if pd is None else _write(pd, path)


def write_vtk(snap: Snapshot, path, container: bool = True):
    """Write the grains (:func:`grain_polydata`) to ``path`` (``.vtp`` or
    ``.vtu``) and, if the snapshot has one and ``container``, the container
    to ``<stem>_container.vtp``.  Returns the list of files written.

    In ParaView: Tensor Glyph filter, tensors ``shapeTensor``, glyph type
    Sphere with radius 1, "Extract eigenvalues" off, scale factor 1.
    """
    out = [_write(grain_polydata(snap), path)]
    if container and snap.container:
        out.append(write_container(snap.container, _container_path(path)))
    return out


def write_vtk_surfaces(snap: Snapshot, path, resolution: int = 16, container: bool = True):
    """Write the tessellated grain surfaces (:func:`surface_polydata`) to
    ``path`` (.vtp/.vtu) and the container next to it; returns the files."""
    out = [_write(surface_polydata(snap, resolution), path)]
    if container and snap.container:
        out.append(write_container(snap.container, _container_path(path)))
    return out


def _read_polydata(path):
    path = str(path)
    if not os.path.exists(path):
        raise FileNotFoundError(path)
    r = vtk.vtkXMLPolyDataReader() if path.endswith(".vtp") else vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    out = r.GetOutput()
    if path.endswith(".vtu"):
        gf = vtk.vtkGeometryFilter()
        gf.SetInputData(out)
        gf.Update()
        out = gf.GetOutput()
    return out


def _snapshot_from_grain_file(pd, container=None):
    """Inverse of :func:`grain_polydata` (for rendering a written file)."""
    d = pd.GetPointData()
    get = lambda n: vtk_to_numpy(d.GetArray(n))
    n = pd.GetNumberOfPoints()
    R = get("rotation").reshape(n, 3, 3).transpose(0, 2, 1)
    return Snapshot(get("id"), vtk_to_numpy(pd.GetPoints().GetData()), get("semiAxes"), R,
                    get("family"), get("velocity"), container=container)


# --------------------------------------------------------------------------
# pictures
# --------------------------------------------------------------------------

_COLOR_BY = {"family": ("family", "family"), "size": ("eqDiameter", "d_eq [m]"),
             "velocity": ("velocityMagnitude", "|v| [m/s]")}

# colour-blind-safe qualitative palette (Okabe & Ito 2008) for families
_FAMILY_RGB = np.array([[0, 114, 178], [230, 159, 0], [0, 158, 115], [204, 121, 167],
                        [86, 180, 233], [213, 94, 0], [240, 228, 66], [0, 0, 0]]) / 255.0


def _lookup_table(name, values, family_names=None):
    lut = vtk.vtkLookupTable()
    if name == "family":
        fams = np.unique(values.astype(int)) if len(values) else np.array([0])
        lut.SetNumberOfTableValues(len(fams))
        lut.IndexedLookupOn()
        for k, f in enumerate(fams):
            r, g, b = _FAMILY_RGB[k % len(_FAMILY_RGB)]
            lut.SetTableValue(k, r, g, b, 1.0)
            label = str(int(f))
            if family_names is not None and 0 <= int(f) < len(family_names):
                label = str(family_names[int(f)])
            lut.SetAnnotation(vtk.vtkVariant(int(f)), label)
        lut.Build()
        return lut, (float(fams.min()), float(fams.max()))
    lo, hi = (float(values.min()), float(values.max())) if len(values) else (0.0, 1.0)
    if hi <= lo:
        hi = lo + (abs(lo) * 1e-6 or 1.0)
    ctf = vtk.vtkColorTransferFunction()     # perceptually uniform: viridis end points
    ctf.SetColorSpaceToLab()
    stops = [(0.0, (0.267, 0.005, 0.329)), (0.25, (0.229, 0.322, 0.546)),
             (0.5, (0.128, 0.567, 0.551)), (0.75, (0.369, 0.789, 0.383)), (1.0, (0.993, 0.906, 0.144))]
    for t, rgb in stops:
        ctf.AddRGBPoint(lo + t * (hi - lo), *rgb)
    n = 256
    lut.SetNumberOfTableValues(n)
    for k in range(n):
        lut.SetTableValue(k, *ctf.GetColor(lo + (hi - lo) * k / (n - 1)), 1.0)
    lut.SetTableRange(lo, hi)
    lut.Build()
    return lut, (lo, hi)


_VIEWS = {  # direction from the focal point to the camera, view-up
    "side": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
    "front": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "top": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
    "iso": ((1.0, -1.3, 0.8), (0.0, 0.0, 1.0)),
}


def _slab_mask(snap, view, thickness):
    """Grains whose centre lies within ``thickness``/2 of the mid-plane
    normal to the viewing direction (the cut shown by ``slice``)."""
    d = np.asarray(_VIEWS[view][0])
    ax = int(np.argmax(np.abs(d)))
    mid = 0.5 * (snap.centers[:, ax].min() + snap.centers[:, ax].max())
    if snap.container and snap.container["kind"] == "cylinder" and ax < 2:
        mid = snap.container["center"][ax]
    elif snap.container and snap.container["kind"] == "box":
        mid = 0.5 * (snap.container["lo"][ax] + snap.container["hi"][ax])
    return np.abs(snap.centers[:, ax] - mid) <= 0.5 * thickness


def _display_available():
    return bool(os.environ.get("DISPLAY"))


def _python():
    exe = sys.executable
    return exe if exe and os.path.basename(exe).startswith("python") else "/usr/bin/python3"


def render_png(snapshot_or_vtp, path, view: str = "side", color_by: str = "family", slice=None,
               size=(1200, 900), title=None, resolution: int = 12, in_process=None, family_names=None):
    """Render grains to a PNG of ``size`` (width, height) pixels.

    ``snapshot_or_vtp``: a :class:`~ellipack.analysis.Snapshot`, a snapshot
    ``.npz``, a grain file of :func:`write_vtk` or a surface file of
    :func:`write_vtk_surfaces`.  ``view``: 'side' (looking along +y, z up),
    'front' (along -x), 'top' (down -z) or 'iso'.  ``color_by``: 'family'
    (categorical), 'size' (equivalent diameter [m]) or 'velocity' (|v|
    [m/s]), with a colour legend.  ``slice``: thickness [m] of the slab,
    normal to the viewing direction ('iso': normal to y) through the middle
    of the container, whose grains (by centre) are shown -- a cut through
    the packing.
    ``title``: text at the top (default: grain count and colouring).
    ``family_names``: legend labels of families 0, 1, ... (default: the numbers).

    Without ``DISPLAY`` (or ``in_process=False``) the picture is made by a
    child ``xvfb-run -a python3 export.py render ...``; a snapshot is handed
    over in a temporary ``.npz``.  Returns ``path``.
    """
    if view not in _VIEWS:
        raise ValueError(f"view must be one of {sorted(_VIEWS)}")
    if color_by not in _COLOR_BY:
        raise ValueError(f"color_by must be one of {sorted(_COLOR_BY)}")
    if family_names is not None:
        family_names = [str(n) for n in family_names]
    if in_process is None:
        in_process = _display_available()
    if not in_process:
        return _render_in_child(snapshot_or_vtp, path, view, color_by, slice, size, title, resolution,
                                family_names)

    cpd = None
    if isinstance(snapshot_or_vtp, (str, os.PathLike)):
        src = str(snapshot_or_vtp)
        if src.endswith(".npz"):
            snap, surf = Snapshot.from_npz(src), None
            cpd = container_polydata(snap.container)
        else:
            pd = _read_polydata(src)
            cpath = _container_path(src)
            cpd = _read_polydata(cpath) if os.path.exists(cpath) else None
            if pd.GetNumberOfPolys() > 0:
                snap, surf = None, pd
            else:
                snap, surf = _snapshot_from_grain_file(pd), None
    else:
        snap, surf = snapshot_or_vtp, None
        cpd = container_polydata(snap.container)
    if snap is not None:
        mask = None if slice is None else _slab_mask(snap, view, float(slice))
        surf = surface_polydata(snap, resolution, mask)
    elif slice is not None:
        raise ValueError("slice needs a snapshot or a grain file, not a surface file")

    array, label = _COLOR_BY[color_by]
    values = surf.GetCellData().GetArray(array)
    if values is None:
        raise ValueError(f"no cell array {array!r} to colour by")
    vals = vtk_to_numpy(values)
    lut, rng = _lookup_table(color_by, vals, family_names)

    mapper = vtk.vtkPolyDataMapper()
    mapper.SetInputData(surf)
    mapper.SetScalarModeToUseCellFieldData()
    mapper.SelectColorArray(array)
    mapper.SetLookupTable(lut)
    mapper.UseLookupTableScalarRangeOn() if color_by == "family" else mapper.SetScalarRange(*rng)
    mapper.ScalarVisibilityOn()
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    actor.GetProperty().SetSpecular(0.25)
    actor.GetProperty().SetSpecularPower(20)

    ren = vtk.vtkRenderer()
    ren.SetBackground(1.0, 1.0, 1.0)
    ren.AddActor(actor)
    if cpd is not None:
        cm = vtk.vtkPolyDataMapper()
        cm.SetInputData(cpd)
        cm.ScalarVisibilityOff()
        ca = vtk.vtkActor()
        ca.SetMapper(cm)
        ca.GetProperty().SetColor(0.35, 0.35, 0.35)
        ca.GetProperty().SetLineWidth(max(1.0, size[1] / 450.0))
        ren.AddActor(ca)

    bar = vtk.vtkScalarBarActor()
    bar.SetLookupTable(lut)
    bar.SetTitle(label)
    bar.SetNumberOfLabels(5)
    bar.SetMaximumWidthInPixels(int(0.12 * size[0]))
    bar.GetPositionCoordinate().SetValue(0.86, 0.08)
    bar.SetWidth(0.12)
    bar.SetHeight(0.72)
    bar.UnconstrainedFontSizeOn()
    bar.SetVerticalTitleSeparation(int(0.02 * size[1]))
    fs = max(int(size[1] / 40), 10)
    for tp, f in ((bar.GetTitleTextProperty(), fs), (bar.GetLabelTextProperty(), int(0.85 * fs)),
                  (bar.GetAnnotationTextProperty(), fs)):
        tp.SetColor(0.0, 0.0, 0.0)
        tp.SetFontSize(f)
        tp.ItalicOff()
        tp.ShadowOff()
    if color_by == "family":
        bar.SetDrawAnnotations(True)
        bar.SetNumberOfLabels(0)
    ren.AddViewProp(bar)

    n_shown = surf.GetCellData().GetArray("grain")
    n_shown = len(np.unique(vtk_to_numpy(n_shown))) if n_shown is not None else surf.GetNumberOfCells()
    text = vtk.vtkTextActor()
    if title is None:
        title = f"{n_shown} grains, {view} view, colour: {label}"
        if slice is not None:
            title += f", slab {float(slice):.3g} m"
    text.SetInput(title)
    tp = text.GetTextProperty()
    tp.SetFontSize(max(int(size[1] / 36), 12))
    tp.SetColor(0.0, 0.0, 0.0)
    tp.SetJustificationToCentered()
    tp.SetVerticalJustificationToTop()
    text.GetPositionCoordinate().SetCoordinateSystemToNormalizedViewport()
    text.SetPosition(0.45, 0.97)
    ren.AddViewProp(text)

    cam = ren.GetActiveCamera()
    b = np.array(surf.GetBounds(), float)
    if cpd is not None:
        bc = np.array(cpd.GetBounds(), float)
        b[0::2], b[1::2] = np.minimum(b[0::2], bc[0::2]), np.maximum(b[1::2], bc[1::2])
    focal = 0.5 * (b[0::2] + b[1::2])
    d, up = (np.asarray(v, float) for v in _VIEWS[view])
    d /= np.linalg.norm(d)
    diag = np.linalg.norm(b[1::2] - b[0::2])
    right = np.cross(up, d)
    corners = np.array(np.meshgrid(*b.reshape(3, 2), indexing="ij")).reshape(3, -1).T
    ext_r = np.ptp(corners @ right)
    ext_u = np.ptp(corners @ up)
    aspect = 0.8 * size[0] / size[1]        # ~20 % of the width is the legend
    half = 0.6 * max(ext_u, ext_r / aspect)
    # shift the scene left of the legend and below the title
    focal = focal + 0.1 * half * size[0] / size[1] * right + 0.06 * half * up
    cam.SetFocalPoint(*focal)
    cam.SetPosition(*(focal + 3.0 * diag * d))
    cam.SetViewUp(*up)
    if view == "iso":
        ren.ResetCamera(*b)
        cam.Zoom(1.05)
    else:
        cam.ParallelProjectionOn()
        cam.SetParallelScale(half)
    ren.ResetCameraClippingRange(*b)

    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(int(size[0]), int(size[1]))
    win.SetMultiSamples(0)
    win.AddRenderer(ren)
    win.Render()
    w2i = vtk.vtkWindowToImageFilter()
    w2i.SetInput(win)
    w2i.SetInputBufferTypeToRGB()
    w2i.ReadFrontBufferOff()
    w2i.Update()
    writer = vtk.vtkPNGWriter()
    writer.SetFileName(str(path))
    writer.SetInputConnection(w2i.GetOutputPort())
    writer.Write()
    win.Finalize()
    return str(path)


def _render_in_child(src, path, view, color_by, slice, size, title, resolution, family_names=None):
    xvfb = shutil.which("xvfb-run")
    if xvfb is None:
        raise RuntimeError("no DISPLAY and no xvfb-run: install xvfb or set DISPLAY")
    with tempfile.TemporaryDirectory(prefix="ellipack-render-") as tmp:
        if not isinstance(src, (str, os.PathLike)):
            npz = os.path.join(tmp, "snapshot.npz")
            src.to_npz(npz)
            src = npz
        cmd = [xvfb, "-a", "-s", "-screen 0 1920x1200x24", _python(), os.path.abspath(__file__),
               "render", str(src), str(path), "--view", view, "--color-by", color_by,
               "--size", str(int(size[0])), str(int(size[1])), "--resolution", str(int(resolution))]
        if slice is not None:
            cmd += ["--slice", repr(float(slice))]
        if title is not None:
            cmd += ["--title", str(title)]
        if family_names is not None:
            cmd += ["--family-names", json.dumps(list(family_names))]
        res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0 or not os.path.exists(path):
        raise RuntimeError(f"headless rendering failed ({res.returncode}): {' '.join(cmd)}\n"
                           f"{res.stdout}\n{res.stderr}")
    return str(path)


def main(argv=None):
    """Command line: ``python3 export.py render SRC OUT.png [options]`` and
    ``python3 export.py vtk SNAPSHOT.npz OUT.vtp [--surfaces]``."""
    p = argparse.ArgumentParser(prog="ellipack.export", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("render", help="render a snapshot .npz or a .vtp/.vtu to PNG")
    r.add_argument("src")
    r.add_argument("png")
    r.add_argument("--view", default="side", choices=sorted(_VIEWS))
    r.add_argument("--color-by", default="family", choices=sorted(_COLOR_BY))
    r.add_argument("--slice", type=float, default=None, help="slab thickness [m]")
    r.add_argument("--size", type=int, nargs=2, default=(1200, 900), metavar=("W", "H"))
    r.add_argument("--title", default=None)
    r.add_argument("--resolution", type=int, default=12)
    r.add_argument("--family-names", default=None, help="JSON list of legend labels of families 0, 1, ...")
    v = sub.add_parser("vtk", help="write ParaView files from a snapshot .npz")
    v.add_argument("npz")
    v.add_argument("out")
    v.add_argument("--surfaces", action="store_true")
    v.add_argument("--resolution", type=int, default=16)
    a = p.parse_args(argv)
    if a.cmd == "render":
        # the child is meant to have a display (xvfb-run); never recurse
        render_png(a.src, a.png, a.view, a.color_by, a.slice, tuple(a.size), a.title,
                   a.resolution, in_process=True,
                   family_names=None if a.family_names is None else json.loads(a.family_names))
    else:
        snap = Snapshot.from_npz(a.npz)
        files = (write_vtk_surfaces(snap, a.out, a.resolution) if a.surfaces
                 else write_vtk(snap, a.out))
        print("\n".join(files))
    return 0


if __name__ == "__main__":
    sys.exit(main())
