"""Gl1_Ellipsoid in YADE's own Qt/OpenGL view, checked as a user would: ``yade`` with
the GUI under ``xvfb-run``, a scene of ellipsoids drawn and saved by ``GLViewer.saveSnapshot``
(through ``ellipack.view.snapshot``), and the pictures measured: the grains are there,
in their own colours, with the shape and orientation of their semi-axes; an empty scene
shows none of it."""
import json
import os
import shutil
import subprocess
import textwrap

import numpy as np
import pytest

import ellipack.view

pytestmark = [
    pytest.mark.skipif(not ellipack.view.HAVE_GL, reason='ellipack built without Gl1_Ellipsoid (Debian packages qtbase5-dev libgl-dev '
                       'libglu1-mesa-dev freeglut3-dev were missing at build time)'),
    pytest.mark.skipif(shutil.which('xvfb-run') is None, reason='xvfb-run (Debian package xvfb) is not installed'),
]

SCRIPT = textwrap.dedent('''
    import json, sys
    from yade import qt, O            # the renderer exists before ellipack is imported,
    import ellipack                   # as in `yade script.py`: ellipack must make it draw ellipsoids
    from ellipack import ellipsoid, Gl1_Ellipsoid
    from yade.minieigenHP import Quaternion, Vector3
    out = sys.argv[1]
    v = qt.View()
    v.axes, v.timeDisp, v.ortho = False, '', True
    v.viewDir, v.upVector = Vector3(0, 0, -1), Vector3(0, 1, 0)
    def shot(name):
        v.fitAABB(Vector3(-1, -0.6, -0.3), Vector3(1, 0.6, 0.3))
        return ellipack.view.snapshot(out + '/' + name + '.jpg', view=v, center=False)
    shots = {'empty': shot('empty')}
    # red: long axis along y (turned 90 deg about z); blue: long axis along x
    O.bodies.append(ellipsoid((-0.45, 0, 0), (0.3, 0.1, 0.1), orientation=Quaternion(Vector3(0, 0, 1), 1.5707963267948966), color=(1, 0, 0)))
    O.bodies.append(ellipsoid((0.45, 0, 0), (0.3, 0.1, 0.1), color=(0, 0, 1)))
    shots['solid'] = shot('solid')
    Gl1_Ellipsoid.wire = True
    shots['wire'] = shot('wire')
    Gl1_Ellipsoid.wire = False
    Gl1_Ellipsoid.quality = 3
    shots['fine'] = shot('fine')
    print('SHOTS ' + json.dumps(shots))
    sys.stdout.flush()
    import os; os._exit(0)
''')


def _masks(path):
    from PIL import Image
    im = np.asarray(Image.open(path).convert('RGB')).astype(float)
    r, g, b = im[..., 0], im[..., 1], im[..., 2]
    red = (r > 60) & (r > 2.5 * np.maximum(g, b))
    blue = (b > 60) & (b > 2.5 * np.maximum(r, g))
    return red, blue, im


def _extent(mask):
    ys, xs = np.nonzero(mask)
    return xs.min(), xs.max(), ys.min(), ys.max()


@pytest.fixture(scope='module')
def shots(tmp_path_factory):
    d = tmp_path_factory.mktemp('gl1')
    (d / 'view.py').write_text(SCRIPT)
    cmd = ['xvfb-run', '-a', '-s', '-screen 0 1280x1024x24', 'yade', '-x', str(d / 'view.py'), str(d)]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=str(d))
    lines = [l for l in out.stdout.splitlines() if l.startswith('SHOTS ')]
    assert lines, 'no snapshots: rc %d\n%s\n%s' % (out.returncode, out.stdout[-3000:], out.stderr[-3000:])
    shots = json.loads(lines[-1][len('SHOTS '):])
    for p in shots.values():
        assert os.path.getsize(p) > 1000
    print('Gl1 snapshots:', shots)
    return shots


def test_empty_scene_has_no_grain_colours(shots):
    red, blue, im = _masks(shots['empty'])
    assert red.sum() == 0 and blue.sum() == 0
    # YADE's background (0.2, 0.2, 0.2)
    assert np.median(im.reshape(-1, 3), axis=0) == pytest.approx([51, 51, 51], abs=6)


def test_solid_ellipsoids_drawn_in_their_colours_shapes_and_orientations(shots):
    red, blue, im = _masks(shots['solid'])
    n = red.size
    # both grains cover a good part of the picture (ellipse area π a b in the fitted view)
    assert red.sum() > 0.02 * n and blue.sum() > 0.02 * n
    # red on the left half, blue on the right half
    h, w = red.shape
    assert red[:, : w // 2].sum() > 0.99 * red.sum()
    assert blue[:, w // 2:].sum() > 0.99 * blue.sum()
    # red stands upright (long axis turned to y), blue lies along x: extents in the ratio a/b = 3
    x0, x1, y0, y1 = _extent(red)
    assert (y1 - y0) / (x1 - x0) == pytest.approx(3, rel=0.12)
    x0, x1, y0, y1 = _extent(blue)
    assert (x1 - x0) / (y1 - y0) == pytest.approx(3, rel=0.12)
    # and the area of an ellipse of those extents (a filled, smooth outline, not a box or a wire)
    assert blue.sum() == pytest.approx(np.pi / 4 * (x1 - x0) * (y1 - y0), rel=0.1)
    # lit: shading varies over the grain
    assert im[blue][:, 2].std() > 10


def test_wire_mode_draws_lines_only(shots):
    red_s, blue_s, _ = _masks(shots['solid'])
    red_w, blue_w, _ = _masks(shots['wire'])
    for solid, wire in ((blue_s, blue_w), (red_s, red_w)):
        assert 0.05 * solid.sum() < wire.sum() < 0.8 * solid.sum()
        # the same outline (within the dark rim of the shaded solid) ...
        xs, xw = _extent(solid), _extent(wire)
        assert abs((xs[1] - xs[0]) - (xw[1] - xw[0])) <= 0.12 * (xs[1] - xs[0])
        assert abs((xs[3] - xs[2]) - (xw[3] - xw[2])) <= 0.12 * (xs[3] - xs[2])
        # ... but background between the lines: inside the inner part of the ellipse (semi-axes
        # × 0.7) the solid covers every pixel, the wire frame leaves gaps
        x0, x1, y0, y1 = xs
        yy, xx = np.mgrid[0:solid.shape[0], 0:solid.shape[1]]
        inner = (((xx - (x0 + x1) / 2) / (0.35 * (x1 - x0))) ** 2 + ((yy - (y0 + y1) / 2) / (0.35 * (y1 - y0))) ** 2) < 1
        assert solid[inner].mean() > 0.99
        assert wire[inner].mean() < 0.7


def test_quality_changes_the_mesh_not_the_grain(shots):
    _, blue_s, _ = _masks(shots['solid'])
    _, blue_f, _ = _masks(shots['fine'])
    assert blue_f.sum() == pytest.approx(blue_s.sum(), rel=0.03)
