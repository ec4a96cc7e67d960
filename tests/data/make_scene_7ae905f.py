"""Made tests/data/scene_7ae905f.yade.gz with the build of commit 7ae905f (YADE's binary
archive): three ellipsoids at rest on a wall, ellipack.engines() (linear law), 30000 steps.
  PYTHONPATH=<build of 7ae905f>/py /usr/bin/python3 tests/data/make_scene_7ae905f.py out.yade.gz
Kept to check that scenes saved by earlier ellipack builds still load (test_scene.py)."""
import sys

import ellipack
ellipack.load()
from yade import O, utils  # noqa: E402
from ellipack.deposit import grainMaterial  # noqa: E402

mat = O.materials.append(grainMaterial())
O.bodies.append(utils.wall(0, axis=2, sense=1, material=mat))
for k, (x, y) in enumerate(((0, 0), (3e-3, 0), (0, 3e-3))):
    O.bodies.append(ellipack.ellipsoid((x, y, 1.5e-3 + k * 1e-3), (1.2e-3, 0.8e-3, 0.6e-3), material=mat))
O.engines = ellipack.engines(O)
O.dt = 0.3 * ellipack.criticalTimeStep(O)
O.run(30000, True)
print('real contacts', sum(1 for i in O.interactions if i.isReal), [tuple(b.state.pos) for b in O.bodies])
O.save(sys.argv[1])
