"""Engine lists and time steps for scenes with ellipsoids.

``engines()`` returns what a scene needs and nothing more: bound and geometry
functors only for the shapes present, the collider's ``verletDist`` set for
ellipsoids (YADE's automatic value looks at spheres only), the contact law told
that bodies are not spherical, and YADE's aspherical rotation integration.
"""
import functools
import math

from .scene import wrapper as _w, check_accuracy, grain_semi_axes
from . import _ellipack
from .geometry import equivalent_diameter

#: contact laws an engine list can be built with: (Ip2 class, Law2 class, law options for ellipsoids)
LAWS = {
    # linear normal spring + Coulomb friction; torques from the contact point
    'frict': ('Ip2_FrictMat_FrictMat_FrictPhys', 'Law2_ScGeom_FrictPhys_CundallStrack', {'sphericalBodies': False}),
    # visco-elastic: YADE's law computes torques from the contact point for any shape
    'viscoelastic': ('Ip2_ViscElMat_ViscElMat_ViscElPhys', 'Law2_ScGeom_ViscElPhys_Basic', {}),
    # Hertz-Mindlin: torques from the contact point (non-periodic scenes only); its Hertz
    # radius radius1*radius2/(radius1+radius2) is, for ellipsoids, that of Hertz's elliptical
    # contact from both surfaces' curvatures (Ig2 hertzRadii=True; doc/contacts.md)
    'hertz': ('Ip2_FrictMat_FrictMat_MindlinPhys', 'Law2_ScGeom_MindlinPhys_Mindlin', {}),
}

_BOUND = {'Ellipsoid': 'Bo1_Ellipsoid_Aabb', 'Sphere': 'Bo1_Sphere_Aabb', 'Facet': 'Bo1_Facet_Aabb',
          'Box': 'Bo1_Box_Aabb', 'Wall': 'Bo1_Wall_Aabb'}
# (shape of body 1, shape of body 2) -> Ig2 functor
_GEOM = {('Ellipsoid', 'Ellipsoid'): 'Ig2_Ellipsoid_Ellipsoid_ScGeom',
         ('Sphere', 'Ellipsoid'): 'Ig2_Sphere_Ellipsoid_ScGeom',
         ('Wall', 'Ellipsoid'): 'Ig2_Wall_Ellipsoid_ScGeom',
         ('Box', 'Ellipsoid'): 'Ig2_Box_Ellipsoid_ScGeom',
         ('Facet', 'Ellipsoid'): 'Ig2_Facet_Ellipsoid_ScGeom',
         ('Sphere', 'Sphere'): 'Ig2_Sphere_Sphere_ScGeom',
         ('Wall', 'Sphere'): 'Ig2_Wall_Sphere_ScGeom',
         ('Box', 'Sphere'): 'Ig2_Box_Sphere_ScGeom',
         ('Facet', 'Sphere'): 'Ig2_Facet_Sphere_ScGeom'}
_DYNAMIC_SHAPES = ('Ellipsoid', 'Sphere')


def sceneShapes(O=None):
    """Set of shape class names of the bodies in the scene."""
    O = O or _w.Omega()
    return {b.shape.__class__.__name__ for b in O.bodies if b is not None and b.shape is not None}


def _min_equivalent_radius(O):
    """Smallest equivalent radius (abc)^(1/3) (radius for spheres) over the grains [m]."""
    req = math.inf
    for b in O.bodies:
        if b is None:
            continue
        name = b.shape.__class__.__name__
        if name == 'Ellipsoid':
            req = min(req, 0.5 * float(equivalent_diameter(grain_semi_axes(b))))
        elif name == 'Sphere':
            req = min(req, b.shape.radius)
    return req


def engines(O=None, shapes=None, law='frict', gravity=(0, 0, -9.81), damping=0.2, accuracy='balanced',
            verletDist=None, extra=(), label=True, tightBounds=True, spheres='yade'):
    """Engine list for a scene with ellipsoids (and spheres, walls, boxes, facets).

    :param shapes: shape class names present (default: those of ``O.bodies``)
    :param law: ``'frict'`` (FrictPhys + CundallStrack), ``'viscoelastic'`` or ``'hertz'``
        (YADE's Hertz–Mindlin with the radius of Hertz's elliptical contact, from the
        curvature of both surfaces; not in periodic scenes); doc/contacts.md says which to choose
    :param accuracy: contact-solver preset of the ellipsoid functors (``'balanced'``,
        ``'exact'``: ``ellipack.scene.accuracies()``; cost and error in doc/kernel.md and
        doc/performance.md)
    :param verletDist: collider sweep distance [m]; default 0.25 × the smallest
        equivalent radius (abc)^(1/3) of the grains
    :param extra: engines inserted before NewtonIntegrator (e.g. a VibrationEngine)
    :param tightBounds: with ellipsoids, give them tight boxes (``Bo1_Ellipsoid_Aabb.rotationSafe
        = False``) guarded by an ``EllipsoidBoundGuard`` that re-runs the collider when a
        rotating grain leaves its box (default); False: bounding-sphere boxes whenever the
        bound is swept (about 3 × more collider candidates, no guard). Both miss no contact.
    :param spheres: how YADE spheres are treated: ``'yade'`` (YADE's defaults: spherical
        rotation integration with the angular acceleration damped by ``cundallDamp2nd``,
        the sphere functors' ratcheting correction, the law's torque from the radius) or
        ``'matched'`` (integrated, damped and loaded as ellipack's ellipsoids: the scene's
        dynamic spheres are flagged ``aspherical`` — NewtonIntegrator's aspherical
        rotation, torque damped by ``cundallDamp1st`` —, ``avoidGranularRatcheting`` /
        ``noRatch`` off in the sphere functors and the law's torque from the contact point,
        ``sphericalBodies=False``), so that a sphere run differs from an ellipsoid run
        only in shape (doc/validation.md §1)
    :return: [ForceResetter, InsertionSortCollider, InteractionLoop, *extra, NewtonIntegrator],
        with an ``EllipsoidBoundGuard`` before the collider when ellipsoids are present and
        ``tightBounds``; the collider, loop and integrator are labelled ``collider``,
        ``interactionLoop``, ``newton`` (``label=True``) — use the labels, not indices
    """
    O = O or _w.Omega()
    if law not in LAWS:
        raise ValueError('law must be one of %s, got %r' % (sorted(LAWS), law))
    check_accuracy(accuracy)
    if spheres not in ('yade', 'matched'):
        raise ValueError("spheres must be 'yade' or 'matched', got %r" % (spheres,))
    shapes = set(sceneShapes(O) if shapes is None else shapes)
    unknown = shapes - set(_BOUND)
    if unknown:
        raise ValueError('ellipack.engines knows no functors for shapes %s (supported: %s)'
                         % (sorted(unknown), sorted(_BOUND)))
    if not shapes & set(_DYNAMIC_SHAPES):
        raise ValueError('the scene has no ellipsoids or spheres (shapes: %s)' % sorted(shapes))
    bounds = [getattr(_w, _BOUND[s])() for s in sorted(shapes)]
    geoms = []
    for (s1, s2), name in sorted(_GEOM.items(), key=lambda kv: kv[1]):
        if s1 in shapes and s2 in shapes:
            f = getattr(_w, name)()
            if hasattr(f, 'accuracy'):
                f.accuracy = accuracy
            if law == 'hertz' and hasattr(f, 'hertzRadii'):
                f.hertzRadii = True
            geoms.append(f)
    if law == 'hertz' and 'Ellipsoid' in shapes and O.periodic:
        raise ValueError("law='hertz' with ellipsoids needs a non-periodic scene: in periodic cells "
                         "Law2_ScGeom_MindlinPhys_Mindlin takes torque arms from the radii, not the contact point")
    ip2, law2, opts = LAWS[law]
    lawFunctor = getattr(_w, law2)()
    if 'Ellipsoid' in shapes or spheres == 'matched':
        for k, v in opts.items():
            setattr(lawFunctor, k, v)
    if spheres == 'matched' and 'Sphere' in shapes:
        for f in geoms:
            for attr in ('avoidGranularRatcheting', 'noRatch'):
                if hasattr(f, attr):
                    setattr(f, attr, False)
        for b in O.bodies:
            if b is not None and b.dynamic and b.shape.__class__.__name__ == 'Sphere':
                b.aspherical = True
    if verletDist is None:
        req = _min_equivalent_radius(O)
        verletDist = 0.25 * req if math.isfinite(req) else -0.5
    if not (isinstance(verletDist, (int, float)) and math.isfinite(verletDist)):
        raise ValueError('verletDist must be a finite number [m], got %r' % (verletDist,))
    if 'Ellipsoid' in shapes and verletDist <= 0:
        raise ValueError('verletDist must be > 0 for ellipsoids (YADE disables the Verlet sweep '
                         'when it finds no spheres), got %r' % (verletDist,))
    newton = _w.NewtonIntegrator(gravity=gravity, damping=damping, exactAsphericalRot=True)
    collider = _w.InsertionSortCollider(bounds, verletDist=verletDist)
    loop = _w.InteractionLoop(geoms, [getattr(_w, ip2)()], [lawFunctor])
    if label:
        collider.label, loop.label, newton.label = 'collider', 'interactionLoop', 'newton'
    guard = []
    if 'Ellipsoid' in shapes and tightBounds:
        for b in bounds:
            if isinstance(b, _w.Bo1_Ellipsoid_Aabb):
                b.rotationSafe = False
        guard = [_w.EllipsoidBoundGuard(label='boundGuard' if label else '')]
    return [_w.ForceResetter()] + guard + [collider, loop] + list(extra) + [newton]


@functools.lru_cache(maxsize=4096)
def _timeStepLength(semiAxes):
    return _ellipack.timeStepLength(semiAxes)


def _bodyCriticalTimeStep(b):
    """P-wave-like critical time step of one body [s]; None for bodies without one."""
    mat = b.mat
    young = getattr(mat, 'young', None)
    if not young or not (young > 0) or not (mat.density > 0):
        return None
    c = math.sqrt(young / mat.density)
    name = b.shape.__class__.__name__
    if name == 'Sphere':
        return b.shape.radius / c               # = yade.utils.PWaveTimeStep for spheres
    if name != 'Ellipsoid':
        return None
    return _timeStepLength(tuple(b.shape.semiAxes)) / c


def criticalTimeStep(O=None):
    """Critical time step of a scene with ellipsoids and spheres [s], in the sense of
    ``yade.utils.PWaveTimeStep`` (which sees spheres only): the minimum over bodies of
    L/sqrt(E/ρ), with L the radius for a sphere and ``ellipack.timeStepLength(semiAxes)``
    for an ellipsoid: L = sqrt(abc / q), q the largest value over the surface of
    h (1 + m (x×n)ᵀ I⁻¹ (x×n)), where a contact at the surface point x with normal n has
    the stiffness of its support distance h (the ScGeom radius) and drives translation
    and rotation (generalised inverse mass 1/m + (x×n)ᵀI⁻¹(x×n)). Equal to the radius
    for a sphere; 0.65 r_eq for a 2:1 prolate, 0.23 r_eq for a 20:1 needle (r_eq the
    equivalent radius). Stability measured in doc/contacts.md. Use a fraction of it
    (e.g. 0.3) as ``O.dt``."""
    O = O or _w.Omega()
    dts = [dt for dt in (_bodyCriticalTimeStep(b) for b in O.bodies if b is not None) if dt is not None]
    if not dts:
        raise ValueError('criticalTimeStep: no sphere or ellipsoid with an elastic material (young, density > 0)')
    return min(dts)


def checkTimeStep(O=None, safety=1.0):
    """Raise ValueError if ``O.dt`` is not finite and positive or exceeds
    ``safety`` × criticalTimeStep(O)."""
    O = O or _w.Omega()
    dt = O.dt
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError('O.dt must be finite and > 0 [s], got %r' % (dt,))
    crit = criticalTimeStep(O)
    if dt > safety * crit:
        raise ValueError('O.dt = %g s exceeds %g × the critical time step %g s of this scene'
                         % (dt, safety, crit))
    return crit
