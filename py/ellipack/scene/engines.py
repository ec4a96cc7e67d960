"""Engine lists and time steps for scenes with ellipsoids.

``engines()`` returns what a scene needs and nothing more: bound and geometry
functors only for the shapes present, the collider's ``verletDist`` set for
ellipsoids (YADE's automatic value looks at spheres only), the contact law told
that bodies are not spherical, and YADE's aspherical rotation integration.
"""
import functools
import math

from yade import wrapper as _w

from .. import _ellipack
from ..core import defaults
from ..core.geometry import equivalent_diameter
from .bridge import checkAccuracy, grainSemiAxes

#: contact laws an engine list can be built with: (Ip2 class, Law2 class, law options for ellipsoids)
LAWS = {
    # linear normal spring + Coulomb friction; torques from the contact point
    'frict': ('Ip2_FrictMat_FrictMat_FrictPhys', 'Law2_ScGeom_FrictPhys_CundallStrack', {'sphericalBodies': False}),
    # visco-elastic: YADE's law computes torques from the contact point for any shape
    'viscoelastic': ('Ip2_ViscElMat_ViscElMat_ViscElPhys', 'Law2_ScGeom_ViscElPhys_Basic', {}),
    # Hertz-Mindlin: torques from the contact point (in periodic cells YADE's law takes them
    # from the radii: with ellipsoids a ContactPointTorque engine puts them back at the
    # contact point, doc/periodic.md); its Hertz radius radius1*radius2/(radius1+radius2) is,
    # for ellipsoids, that of Hertz's elliptical contact from both surfaces' curvatures (Ig2
    # hertzRadii=True; doc/contacts.md)
    'hertz': ('Ip2_FrictMat_FrictMat_MindlinPhys', 'Law2_ScGeom_MindlinPhys_Mindlin', {}),
    # the linear law of 'frict' plus rolling and twisting resistance with static (plastic)
    # limits: YADE's cohesive-frictional law without cohesion, on ScGeom6D; grains and walls
    # need CohFrictMat with momentRotationLaw (ellipack.deposit.grainMaterial(rolling=η));
    # forces at the contact point for any shape, moments from the incremental relative rotation
    'rolling': ('Ip2_CohFrictMat_CohFrictMat_CohFrictPhys', 'Law2_ScGeom6D_CohFrictPhys_CohesionMoment', {}),
}
#: options of a law's functor that every scene gets (LAWS' own apply to non-spherical bodies)
_LAW_ALWAYS = {'rolling': {'useIncrementalForm': True, 'always_use_moment_law': True}}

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
# the same producing ScGeom6D, for laws with contact moments (law='rolling'): YADE's for
# spheres, ellipack's for ellipsoids and for Wall-Sphere (YADE has none)
_GEOM6D = {k: v + '6D' for k, v in _GEOM.items()}
_DYNAMIC_SHAPES = ('Ellipsoid', 'Sphere')


def _checkMaterials(O, law):
    """law='rolling' needs CohFrictMat with momentRotationLaw on every body (else YADE's
    Ip2 finds no functor, or the pair gets no moment); any other law would silently ignore
    such materials' rolling resistance. Raise ValueError naming the materials."""
    bad, rolling = set(), set()
    for b in O.bodies:
        if b is None:
            continue
        m = b.mat
        name = '%s %r' % (type(m).__name__, m.label)
        isRolling = type(m).__name__ == 'CohFrictMat' and bool(m.momentRotationLaw)
        if law == 'rolling' and not isRolling:
            bad.add(name)
        if law != 'rolling' and isRolling:
            rolling.add(name)
    if bad:
        raise ValueError("law='rolling' needs every body's material to be a CohFrictMat with momentRotationLaw=True "
                         "(ellipack.deposit.grainMaterial(rolling=eta)); these are not: %s" % ', '.join(sorted(bad)))
    if rolling:
        raise ValueError("materials %s ask for rolling resistance (CohFrictMat.momentRotationLaw) but law=%r "
                         "ignores it: use law='rolling'" % (', '.join(sorted(rolling)), law))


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
            req = min(req, 0.5 * float(equivalent_diameter(grainSemiAxes(b))))
        elif name == 'Sphere':
            req = min(req, b.shape.radius)
    return req


def engines(O=None, shapes=None, law='frict', gravity=(0, 0, -defaults.GRAVITY), damping=defaults.ENGINES_DAMPING,
            accuracy=defaults.ACCURACY, verletDist=None, extra=(), label=True, tightBounds=True, spheres='yade',
            sortInteractions=False):
    """Engine list for a scene with ellipsoids (and spheres, walls, boxes, facets).

    :param shapes: shape class names present (default: those of ``O.bodies``)
    :param law: ``'frict'`` (FrictPhys + CundallStrack), ``'viscoelastic'``, ``'hertz'``
        (YADE's Hertz–Mindlin with the radius of Hertz's elliptical contact, from the
        curvature of both surfaces; with ellipsoids a ``ContactPointTorque`` engine after the
        InteractionLoop, label ``contactPointTorque``, which puts the law's torques at the
        contact point in periodic cells and does nothing in aperiodic ones) or ``'rolling'`` (the linear law
        of ``'frict'`` with rolling and twisting resistance limited by η × radius × |Fn|:
        YADE's ``Law2_ScGeom6D_CohFrictPhys_CohesionMoment`` without cohesion, incremental
        form, on ``ScGeom6D``; every material a ``CohFrictMat`` from
        ``ellipack.deposit.grainMaterial(rolling=η)``); doc/contacts.md says which to choose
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
    :param sortInteractions: put an ``InteractionSorter`` after the collider (in a running
        scene: :func:`addInteractionSorter`), which keeps
        the interactions in spatial order so that each OpenMP thread of the InteractionLoop
        works on a compact region. Measured (doc/scale.md §3): with two threads 5 % faster
        at 16 000 grains (two threads then 1.60 × one), no gain at 9 000, 4 000 and 1 000;
        with one thread no gain at 16 000 and 9 000, and 2–26 % slower at 4 000 and 1 000 (the
        loop then reads the interactions out of memory order). So it is off by default: a
        choice for threaded runs of more than ~10⁴ grains. It changes no contact
    :return: [ForceResetter, InsertionSortCollider, (InteractionSorter,) InteractionLoop,
        (ContactPointTorque,) *extra, NewtonIntegrator], with an ``EllipsoidBoundGuard`` before the collider when
        ellipsoids are present and ``tightBounds``; the collider, sorter, loop and integrator
        are labelled ``collider``, ``interactionSorter``, ``interactionLoop``, ``newton``
        (``label=True``) — use the labels, not indices
    """
    O = O or _w.Omega()
    if law not in LAWS:
        raise ValueError('law must be one of %s, got %r' % (sorted(LAWS), law))
    checkAccuracy(accuracy)
    if spheres not in ('yade', 'matched'):
        raise ValueError("spheres must be 'yade' or 'matched', got %r" % (spheres,))
    if not isinstance(sortInteractions, bool):
        raise ValueError('sortInteractions must be True or False, got %r' % (sortInteractions,))
    shapes = set(sceneShapes(O) if shapes is None else shapes)
    unknown = shapes - set(_BOUND)
    if unknown:
        raise ValueError('ellipack.engines knows no functors for shapes %s (supported: %s)'
                         % (sorted(unknown), sorted(_BOUND)))
    if not shapes & set(_DYNAMIC_SHAPES):
        raise ValueError('the scene has no ellipsoids or spheres (shapes: %s)' % sorted(shapes))
    _checkMaterials(O, law)
    bounds = [getattr(_w, _BOUND[s])() for s in sorted(shapes)]
    geoms = []
    for (s1, s2), name in sorted(_GEOM.items(), key=lambda kv: kv[1]):
        if s1 in shapes and s2 in shapes:
            if law == 'rolling':
                name = _GEOM6D[(s1, s2)]
            f = getattr(_w, name)()
            if hasattr(f, 'accuracy'):
                f.accuracy = accuracy
            if law == 'hertz' and hasattr(f, 'hertzRadii'):
                f.hertzRadii = True
            geoms.append(f)
    ip2, law2, opts = LAWS[law]
    lawFunctor = getattr(_w, law2)()
    if 'Ellipsoid' in shapes or spheres == 'matched':
        for k, v in opts.items():
            setattr(lawFunctor, k, v)
    for k, v in _LAW_ALWAYS.get(law, {}).items():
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
    parkingCallbacks(loop)
    if label:
        collider.label, loop.label, newton.label = 'collider', 'interactionLoop', 'newton'
    guard = []
    if 'Ellipsoid' in shapes and tightBounds:
        for b in bounds:
            if isinstance(b, _w.Bo1_Ellipsoid_Aabb):
                b.rotationSafe = False
        guard = [_w.EllipsoidBoundGuard(label='boundGuard' if label else '')]
    sorter = [_w.InteractionSorter(label='interactionSorter' if label else '')] if sortInteractions else []
    # in periodic cells Law2_ScGeom_MindlinPhys_Mindlin takes its torque arms from the radii,
    # right for spheres only (doc/periodic.md): always there with ellipsoids, as O.periodic
    # may be set after this list is made (nothing to do in aperiodic scenes)
    arms = ([_w.ContactPointTorque(label='contactPointTorque' if label else '')]
            if law == 'hertz' and 'Ellipsoid' in shapes else [])
    return [_w.ForceResetter()] + guard + [collider] + sorter + [loop] + arms + list(extra) + [newton]


def addInteractionSorter(O=None, order='space'):
    """The scene's ``InteractionSorter``, put right after its ``InsertionSortCollider``
    if it has none (a scene built with ``engines(sortInteractions=False)`` or saved
    before the sorter existed): what ``engines(sortInteractions=True)`` would have
    placed, for an engine list that is already running. Sets its ``order``
    (``'space'`` or ``'memory'``). Raises ValueError if the engine list has no
    InsertionSortCollider, or more than one of either."""
    O = O or _w.Omega()
    fresh = _w.InteractionSorter(order=order)     # a bad order raises here, before any change
    eng = list(O.engines)
    colliders = [k for k, e in enumerate(eng) if isinstance(e, _w.InsertionSortCollider)]
    sorters = [e for e in eng if isinstance(e, _w.InteractionSorter)]
    if len(colliders) != 1 or len(sorters) > 1:
        raise ValueError('addInteractionSorter needs exactly one InsertionSortCollider and at most one '
                         'InteractionSorter in O.engines, found %d and %d' % (len(colliders), len(sorters)))
    if sorters:
        sorters[0].order = order
        return sorters[0]
    O.engines = eng[:colliders[0] + 1] + [fresh] + eng[colliders[0] + 1:]
    return fresh


@functools.lru_cache(maxsize=4096)
def _timeStepLength(semiAxes, inertiaScale=(1., 1., 1.)):
    return _ellipack.timeStepLength(semiAxes, inertiaScale)


def inertiaScaleOf(b):
    """A body's principal inertia about its axes as a multiple of the solid ellipsoid's of
    its mass and semi-axes (m/5 (b²+c², a²+c², a²+b²)): (1, 1, 1) for a body made by
    :func:`ellipack.ellipsoid` (within 1e-9, so rounding does not count as scaling);
    ``deposit(inertiaScale=k)`` makes it (k, k, k)."""
    s, m, inertia = tuple(b.shape.semiAxes), b.state.mass, tuple(b.state.inertia)
    if not m > 0:                       # no dynamics of its own: the solid ellipsoid's time step
        return (1., 1., 1.)
    solid = _ellipack.massProperties(s, 1.0)
    k = tuple(inertia[i] / (m / solid[0] * solid[1][i]) for i in range(3))
    if all(abs(x - 1) <= 1e-9 for x in k):
        return (1., 1., 1.)
    if not all(math.isfinite(x) and x > 0 for x in k):
        raise ValueError('body #%d: inertia %r and mass %r give no positive finite inertia scale' % (b.id, inertia, m))
    # to 12 digits: the grains of one scale share one cached time step (rounding noise of the
    # inertia would make each its own ~50 µs kernel call)
    return tuple(float('%.12g' % x) for x in k)


#: overlap, as a fraction of a grain's smallest semi-axis, up to which the time step of a
#: Hertz-Mindlin scene holds (criticalTimeStep): twice the 5 % that a settled packing is
#: checked against (doc/validation.md, Extremes)
HERTZ_OVERLAP = 0.1


def hertzPlaneRadius(k1, k2):
    """Hertz radius R_H [m] of a surface with principal curvatures ``k1``, ``k2`` [1/m]
    pressed on a flat one: P = 4/3 E* sqrt(R_H) δ^(3/2) is Hertz's elliptical load–approach
    curve (Johnson, Contact Mechanics, §4.2). Computed by the C++ functors' own
    kernel/Hertz.hpp (``_ellipack.hertzRadius``). A sphere of radius r gives r. ValueError
    for curvatures that are not positive and finite."""
    return _ellipack.hertzRadius(float(k1), float(k2))


@functools.lru_cache(maxsize=4096)
def _hertzStiffnessFactor(semiAxes, poisson, overlap):
    """Upper bound of kn_Hertz / kn_linear for one ellipsoid at an overlap ``overlap`` ×
    its smallest semi-axis, with kn_linear = E h the stiffness criticalTimeStep assumes
    (h the support distance) and kn_Hertz = dF/dδ = 2 E* sqrt(R_H δ) of ``law='hertz'``
    (curvature radii, Ig2 ``hertzRadii``). The ratio is largest at the vertex of the
    smallest semi-axis s3 (the flattest point, h = s3, principal radii s1²/s3, s2²/s3)
    against a flat wall of the same material (E* = E / (2 (1 - ν²)); two grains face on
    face have half that R_H): sqrt(R_H overlap s3) / ((1 - ν²) s3). At least 1."""
    s1, s2, s3 = sorted(semiAxes, reverse=True)
    RH = hertzPlaneRadius(s3 / s1 ** 2, s3 / s2 ** 2)
    return max(1., math.sqrt(RH * overlap * s3) / ((1 - poisson ** 2) * s3))


def usesHertz(O=None):
    """True if an InteractionLoop of the scene runs a Hertz-Mindlin law (``Law2_ScGeom_MindlinPhys_*``)."""
    O = O or _w.Omega()
    for e in O.engines:
        disp = getattr(e, 'lawDispatcher', None)
        if disp is not None and any(f.__class__.__name__.startswith('Law2_ScGeom_MindlinPhys') for f in disp.functors):
            return True
    return False


def _bodyCriticalTimeStep(b, hertzOverlap=None):
    """P-wave-like critical time step of one body [s]; None for bodies without one. With
    ``hertzOverlap`` (a Hertz-Mindlin scene) an ellipsoid's is divided by
    sqrt(_hertzStiffnessFactor)."""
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
    s = tuple(b.shape.semiAxes)
    dt = _timeStepLength(s, inertiaScaleOf(b)) / c
    if hertzOverlap:
        dt /= math.sqrt(_hertzStiffnessFactor(s, float(getattr(mat, 'poisson', 0.)), float(hertzOverlap)))
    return dt


def criticalTimeStep(O=None, hertz=None, hertzOverlap=HERTZ_OVERLAP):
    """Critical time step of a scene with ellipsoids and spheres [s], in the sense of
    ``yade.utils.PWaveTimeStep`` (which sees spheres only): the minimum over bodies of
    L/sqrt(E/ρ), with L the radius for a sphere and ``ellipack.timeStepLength(semiAxes)``
    for an ellipsoid: L = sqrt(abc / q), q the largest value over the surface of
    h (1 + m (x×n)ᵀ I⁻¹ (x×n)), where a contact at the surface point x with normal n has
    the stiffness of its support distance h (the ScGeom radius) and drives translation
    and rotation (generalised inverse mass 1/m + (x×n)ᵀI⁻¹(x×n)). Equal to the radius
    for a sphere; 0.65 r_eq for a 2:1 prolate, 0.23 r_eq for a 20:1 needle (r_eq the
    equivalent radius). Stability measured in doc/contacts.md. Use a fraction of it
    (e.g. 0.3) as ``O.dt``. An ellipsoid's ``I`` is its ``state.inertia``: a scaled
    rotational inertia (``deposit(inertiaScale=k)``, :func:`inertiaScaleOf`) lengthens the
    time step of elongated and flat grains (4:1 prolate: 0.428 r_eq at k = 1, 0.553 r_eq at
    k = 2.5); the mass is taken as ρV.

    :param hertz: the scene's contacts are Hertz-Mindlin (``engines(law='hertz')``); None:
        True when ``O.engines`` run a ``Law2_ScGeom_MindlinPhys_*`` law (:func:`usesHertz`).
        Hertz's stiffness 2E*sqrt(R_H δ) grows with the overlap δ and, from the curvature
        radii, exceeds E h on the flat faces of discs and the sides of needles (a 20:1 disc
        face at δ = 0.1 × its half-thickness: 6.9 × E h), so each ellipsoid's time step is
        divided by the square root of that factor at δ = ``hertzOverlap`` × its smallest
        semi-axis (1 for spheres and grains up to aspect ratio ~3: nothing changes there)"""
    O = O or _w.Omega()
    if hertz is None:
        hertz = usesHertz(O)
    if hertz and not (isinstance(hertzOverlap, (int, float)) and 0 < hertzOverlap < 1):
        raise ValueError('hertzOverlap must be a number in (0, 1) (fraction of the smallest semi-axis), got %r'
                         % (hertzOverlap,))
    ov = hertzOverlap if hertz else None
    dts = [dt for dt in (_bodyCriticalTimeStep(b, ov) for b in O.bodies if b is not None) if dt is not None]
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


def parkingCallbacks(loop):
    """Give the InteractionLoop ``loop`` the per-step wake of the collider candidates its
    ellipsoid–ellipsoid functors park (an :yref:`EllipsoidParkingCb` per functor, unless the
    loop has some already; ``engines()`` does it): without it they park nothing. For loops
    made by hand, or saved by an ellipack without parking. Returns the loop."""
    if not any(isinstance(cb, _w.EllipsoidParkingCb) for cb in loop.callbacks):
        new = [_w.EllipsoidParkingCb(functor=g) for g in loop.geomDispatcher.functors if isinstance(g, _w.Ig2_Ellipsoid_Ellipsoid_ScGeom)]
        if new:
            loop.callbacks = list(loop.callbacks) + new
    return loop
