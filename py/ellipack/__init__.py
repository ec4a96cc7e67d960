"""ellipack: true ellipsoidal particles for YADE.

The package is layered; each layer imports only the layers above it in this list:

* :mod:`ellipack.core` — the **YADE-free core**: the description of a packing
  (``mixture``, ``containers``, ``protocol`` options), its data (``snapshot``,
  ``geometry``, ``windows``, ``files``), the measures (``structure``, gathered with the
  rest in ``analysis``; ``validation``), pictures and files (``vtkdata``, ``render``,
  ``export``, ``plots``, ``frames``), ``multisphere`` and ``specimen`` (index void
  ratios, density targets, homogeneity, fabric). NumPy and SciPy (VTK,
  Matplotlib); never YADE: a saved snapshot is analysed on any machine.
* :mod:`ellipack.reference` — the reference comparisons with LIGGGHTS (``liggghts``,
  ``liggghts_dump``): YADE-free too.
* :mod:`ellipack.scene` — the **scene layer**, which runs YADE: ``bridge``, ``bodies``,
  ``engines``, ``placement``, ``settling``, ``density``, ``deposit``, ``record``, ``view``,
  ``energy``, ``pipeline``, ``studies``. Importing it boots YADE.
* :mod:`ellipack.mpi` — the deposition under YADE's MPI decomposition (``yade.mpy``).

Every module keeps its short name: ``ellipack.deposit`` is ``ellipack.scene.deposit``,
``ellipack.analysis`` is ``ellipack.core.analysis`` (the table :data:`MODULES`).

Loading YADE and ellipack's C++ classes (``Ellipsoid``, ``Bo1_Ellipsoid_Aabb``, ...):

* in a YADE script (``yade -n -x``, yade-batch jobs), where ``yade`` is already
  imported, ``import ellipack`` registers them at once, so ``from yade.wrapper import
  Ellipsoid`` works after it;
* in plain ``/usr/bin/python3``, ``import ellipack`` does not boot YADE (it only puts
  YADE's Python folder on ``sys.path``). The classes are registered as soon as the
  program imports ``yade`` itself (an import hook runs :func:`load` right after YADE
  has booted), or when it calls :func:`load`, runs ``from ellipack import *``, first
  uses a YADE-backed name (``ellipack.ellipsoid``, ``ellipack.Ellipsoid``,
  ``ellipack.engines``, ...) or imports a scene-layer module; each of these boots
  YADE if it is not running.
"""
import importlib as _importlib
import importlib.util as _importlib_util
import os as _os
import sys as _sys
import types as _types

from . import _buildinfo

__version__ = _buildinfo.VERSION

#: names of ellipack's YADE classes (all present in yade.wrapper once loaded)
CLASSES = ('Bo1_Ellipsoid_Aabb', 'ContactPointTorque', 'Ellipsoid', 'EllipsoidBoundGuard', 'EllipsoidIGeomFunctor',
           'EllipsoidParkingCb', 'Ig2_Box_Ellipsoid_ScGeom', 'Ig2_Box_Ellipsoid_ScGeom6D', 'Ig2_Ellipsoid_Ellipsoid_ScGeom',
           'Ig2_Ellipsoid_Ellipsoid_ScGeom6D', 'Ig2_Facet_Ellipsoid_ScGeom', 'Ig2_Facet_Ellipsoid_ScGeom6D',
           'Ig2_Sphere_Ellipsoid_ScGeom', 'Ig2_Sphere_Ellipsoid_ScGeom6D', 'Ig2_Wall_Ellipsoid_ScGeom',
           'Ig2_Wall_Ellipsoid_ScGeom6D', 'Ig2_Wall_Sphere_ScGeom6D', 'InteractionSorter', 'VibrationEngine')
if getattr(_buildinfo, 'HAVE_GL', False):      # built with YADE's OpenGL view (doc/view.md)
    CLASSES = tuple(sorted(CLASSES + ('Gl1_Ellipsoid',)))

#: the modules of each layer: ``ellipack.<name>`` is ``ellipack.<layer>.<name>``
LAYERS = {
    'core': ('_checks', '_compat', 'defaults', 'geometry', 'gradation', 'mixture', 'containers', 'protocol', 'snapshot', 'files', 'windows',
             'validation', 'structure', 'analysis', 'vtkdata', 'render', 'export', 'plots', 'frames', 'exchange',
             'multisphere', 'specimen', 'liquefaction'),
    'reference': ('liggghts', 'liggghts_dump'),
    'scene': ('bridge', 'bodies', 'engines', 'placement', 'settling', 'density', 'deposit', 'periodic', 'cyclic',
              'record', 'view', 'energy', 'pipeline', 'studies'),
}
#: short module name -> its place in the layers (the names of the flat package of old)
MODULES = dict([(m, layer + '.' + m) for layer, mods in LAYERS.items() for m in mods]
               + [('mpisession', 'mpi.session')])

# YADE-backed functions: name -> module defining it
_FUNCTIONS = {'ellipsoid': 'scene.bodies', 'massProperties': 'scene.bodies', 'contact': '_ellipack',
              'overlap': '_ellipack', 'timeStepLength': '_ellipack', 'engines': 'scene.engines',
              'criticalTimeStep': 'scene.engines', 'checkTimeStep': 'scene.engines',
              'addInteractionSorter': 'scene.engines', 'inertiaScaleOf': 'scene.engines'}

__all__ = list(CLASSES) + ['ellipsoid', 'massProperties', 'contact', 'overlap', 'engines',
                           'addInteractionSorter', 'criticalTimeStep', 'checkTimeStep', 'timeStepLength',
                           'inertiaScaleOf']


def _yade_on_path():
    """Debian's /usr/lib/python3/dist-packages/yade link is dangling: put YADE's own
    Python folder on the path (the yade executable does the same). Boots nothing."""
    if 'yade' not in _sys.modules:
        p = _os.path.join(_buildinfo.YADE_LIBDIR, 'py')
        if p not in _sys.path:
            _sys.path.insert(1, p)


def load():
    """Boot YADE if it is not running (plain Python), register ellipack's classes into
    ``yade.wrapper`` and bind the YADE-backed names of this package. Idempotent; returns
    the package."""
    scene = _importlib.import_module('.scene', __name__)      # boots YADE, registers
    g = globals()
    for name, mod in _FUNCTIONS.items():
        g[name] = getattr(_importlib.import_module('.' + mod, __name__), name)
    missing = [n for n in CLASSES if not hasattr(scene.wrapper, n)]
    if missing:
        raise ImportError('ellipack: classes %s are not registered in yade.wrapper' % missing)
    for name in CLASSES:
        g[name] = getattr(scene.wrapper, name)
    g['_ellipack'] = scene._ellipack
    return _sys.modules[__name__]


def __getattr__(name):
    # PEP 562: a YADE-backed name (or __all__'s names for `from ellipack import *`) loads YADE
    if name in _FUNCTIONS or name in CLASSES:
        load()
        return globals()[name]
    if name in MODULES:              # ellipack.view, ellipack.analysis, ...: the module (a scene one boots YADE)
        return _importlib.import_module('.' + name, __name__)
    raise AttributeError('module %r has no attribute %r' % (__name__, name))


class _Package(_types.ModuleType):
    """The package module. Importing the submodule ``ellipack.engines`` binds it as an
    attribute of the package; the package's name ``engines`` is the function
    :func:`ellipack.engines.engines` (as it always was): the submodule stays in
    ``sys.modules`` and the name is bound by :func:`load`."""

    def __setattr__(self, name, value):
        if name in _FUNCTIONS and isinstance(value, _types.ModuleType):
            return
        super().__setattr__(name, value)


class _LoadAfterYade:
    """Loader of the ``yade`` package that runs :func:`load` once YADE has booted."""

    def __init__(self, loader):
        self.loader = loader

    def __getattr__(self, name):           # everything else: the real loader's
        return getattr(self.loader, name)

    def create_module(self, spec):
        return self.loader.create_module(spec)

    def exec_module(self, module):
        self.loader.exec_module(module)
        _remove_hook()
        try:
            load()
        except Exception as e:     # yade itself imported fine: keep it, say why ellipack is not there
            import warnings
            warnings.warn('ellipack could not register its classes after YADE booted: %s' % e)


class _YadeImportHook:
    """Import hook: when the program imports ``yade`` after ellipack (plain Python),
    ellipack's classes are registered right after YADE boots, as if ``yade`` had been
    imported first. Finds nothing itself: no YADE, no effect."""

    ellipack_yade_hook = True

    @staticmethod
    def find_spec(name, path=None, target=None):
        if name != 'yade':
            return None
        for finder in [f for f in _sys.meta_path if not getattr(f, 'ellipack_yade_hook', False)]:
            spec = finder.find_spec(name, path, target) if hasattr(finder, 'find_spec') else None
            if spec is not None:
                break
        else:
            return None
        if spec.loader is None or not hasattr(spec.loader, 'exec_module'):
            return spec
        spec.loader = _LoadAfterYade(spec.loader)
        return spec


class _ModuleAlias:
    """Import finder and loader of the short module names (:data:`MODULES`):
    ``import ellipack.deposit`` imports ``ellipack.scene.deposit`` and binds the same
    module object under both names (one module, one state)."""

    ellipack_alias = True

    def __init__(self, target=None):
        self.target = target

    @classmethod
    def find_spec(cls, name, path=None, target=None):
        prefix = __name__ + '.'
        if not name.startswith(prefix) or name[len(prefix):] not in MODULES:
            return None
        return _importlib_util.spec_from_loader(name, cls(prefix + MODULES[name[len(prefix):]]))

    def create_module(self, spec):
        return _importlib.import_module(self.target)

    def exec_module(self, module):
        pass

    def get_code(self, name):
        # ``python3 -m ellipack.export``: runpy runs the layered module's code as __main__
        return _importlib_util.find_spec(self.target).loader.get_code(self.target)


def _remove_hook():
    _sys.meta_path[:] = [f for f in _sys.meta_path if not getattr(f, 'ellipack_yade_hook', False)]


_sys.modules[__name__].__class__ = _Package
if not any(getattr(f, 'ellipack_alias', False) for f in _sys.meta_path):
    _sys.meta_path.insert(0, _ModuleAlias)
_yade_on_path()
_remove_hook()                                  # (a reload installs it once)
if _sys.modules.get('yade') is not None:       # a YADE script: register at once
    load()
else:
    _sys.meta_path.insert(0, _YadeImportHook)
