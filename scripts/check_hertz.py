"""Numbers of doc/contacts.md, "Hertz–Mindlin for ellipsoids": the scenes of
tests/python/test_hertz.py, printed instead of asserted.

    OMP_NUM_THREADS=1 PYTHONPATH=build/py /usr/bin/python3 scripts/check_hertz.py
"""
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'tests', 'python'))
import ellipack  # noqa: E402
import test_hertz as T  # noqa: E402
from ellipack import ellipsoid  # noqa: E402
from yade import O, utils  # noqa: E402
from yade.minieigenHP import Quaternion, Vector3  # noqa: E402


def crossed(alpha_deg, delta_rel, hertz=True):
    O.reset()
    T.material(O)
    s1, s2 = (0.03, 0.01, 0.01), (0.024, 0.006, 0.006)
    delta, alpha = delta_rel * s2[1], math.radians(alpha_deg)
    O.bodies.append([ellipsoid((0, 0, 0), s1),
                     ellipsoid((0, 0, s1[2] + s2[2] - delta), s2, orientation=Quaternion(Vector3(0, 0, 1), alpha))])
    O.engines = ellipack.engines(law='hertz', gravity=(0, 0, 0), damping=0)
    for f in T._loop(O).geomDispatcher.functors:
        if hasattr(f, 'hertzRadii'):
            f.hertzRadii = hertz
    O.dt = 1e-7
    O.step()
    A, B = T.relative_curvature((s1[2] / s1[0] ** 2, 1 / s1[1]), (s2[2] / s2[0] ** 2, 1 / s2[1]), alpha)
    P, _ = T.hertz_elliptical(A, B, delta)
    Re = 0.5 / math.sqrt(A * B)
    return B / A, O.interactions[0, 1].phys.normalForce.norm() / P - 1, 4 / 3 * T.ESTAR * math.sqrt(Re) * delta ** 1.5 / P - 1


print('crossed prolates: alpha, delta/b, B/A, Fn/closed form - 1, plain-Re Hertz/closed form - 1')
for a in (0, 25, 60, 90):
    for d in (1e-4, 3e-3):
        ratio, err, plain = crossed(a, d)
        print('  %2d  %.0e  %6.2f  %+.1e  %+.2f %%' % (a, d, ratio, err, 100 * plain))
print('support distances as radii (hertzRadii=False): Fn/closed form - 1')
for a in (0, 25, 90):
    print('  %2d  %+.1f %%' % (a, 100 * crossed(a, 1e-4, hertz=False)[1]))

print('ellipsoid on a wall, random orientations: B/A, Fn/closed form - 1')
for k in range(4):
    rng = np.random.default_rng(100 + k)
    O.reset()
    T.material(O)
    s = (0.02, 0.012, 0.007)
    q = rng.normal(size=4)
    ori = Quaternion(*(q / np.linalg.norm(q)))
    Rm = np.array([[ori.toRotationMatrix()[r, c] for c in range(3)] for r in range(3)])
    nb = Rm.T @ np.array([0, 0, -1.0])
    h = math.sqrt(((np.array(s) * nb) ** 2).sum())
    delta = 2e-4 * s[2]
    i = T.pressed_once(O, [utils.wall(0, axis=2, sense=1), ellipsoid((0, 0, h - delta), s, orientation=ori)])
    k1, k2 = T.ellipsoid_curvatures(s, np.array(s) ** 2 * nb / h)
    P, _ = T.hertz_elliptical(k1 / 2, k2 / 2, delta)
    print('  %d  %.2f  %+.1e' % (k, k2 / k1, i.phys.normalForce.norm() / P - 1))

print('sphere limit vs YADE spheres (r1 = 10 mm, r2 = 6 mm): max relative differences')
r1, r2 = 0.01, 0.006
p1, p2 = (0, 0, 0), (r1 + r2 - 0.004 ** 2 / (2 * (r1 + r2)) + 1e-4, 0.004, 0.001)


def ellipsoids():
    es = [ellipsoid(p1, (r1,) * 3), ellipsoid(p2, (r2,) * 3)]
    for e in es:
        e.aspherical = False
    return es


for fr, ratcheting in ((0, True), (0.5, False)):
    O.reset()
    a = T._collision(O, lambda: [utils.sphere(p1, r1), utils.sphere(p2, r2)], friction=fr, sphere_ratcheting=ratcheting)
    O.reset()
    b = T._collision(O, ellipsoids, friction=fr)
    t = a[:, 0] > 0
    fn = a[:, 2].max()
    print('  friction %.1f (YADE avoidGranularRatcheting=%s): %d contact steps; kno %.1e, kso %.1e, Fn %.1e, Fs %.1e '
          '(of max Fn), positions %.1e r1, spins %.1e'
          % (fr, ratcheting, t.sum(), np.abs(b[t, 0] / a[t, 0] - 1).max(), np.abs(b[t, 1] / a[t, 1] - 1).max(),
             np.abs(b[:, 2] - a[:, 2]).max() / fn, np.abs(b[:, 3] - a[:, 3]).max() / fn,
             np.abs(b[:, 4:10] - a[:, 4:10]).max() / r1,
             np.abs(b[:, 10:] - a[:, 10:]).max() / max(np.abs(a[:, 10:]).max(), 1e-300)))
