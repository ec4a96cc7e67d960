"""ellipack: true ellipsoidal particles for YADE.

Two layers:

* the **YADE-free core** — :mod:`~ellipack.geometry`, :mod:`~ellipack.snapshot`,
  :mod:`~ellipack.windows`, :mod:`~ellipack.analysis`, :mod:`~ellipack.files`,
  :mod:`~ellipack.export`, :mod:`~ellipack.plots`, :mod:`~ellipack.mixture`,
  :mod:`~ellipack.containers`, :mod:`~ellipack.protocol` — needs NumPy and SciPy (VTK
  for export, Matplotlib for plots) and never imports YADE: saved snapshots are
  analysed anywhere;
* the **scene layer** — :mod:`~ellipack.scene` (boots YADE, registers the classes,
  snapshots of a scene), :mod:`~ellipack.bodies`, :mod:`~ellipack.engines`,
  :mod:`~ellipack.placement`, :mod:`~ellipack.deposit`, :mod:`~ellipack.pipeline`,
  :mod:`~ellipack.studies`, :mod:`~ellipack.energy` — runs YADE scenes. Data flows one way: scene → Snapshot →
  files and pictures.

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
import os as _os
import sys as _sys
import types as _types

from . import _buildinfo

__version__ = _buildinfo.VERSION

#: names of ellipack's YADE classes (all present in yade.wrapper once loaded)
CLASSES = ('Bo1_Ellipsoid_Aabb', 'Ellipsoid', 'EllipsoidBoundGuard', 'EllipsoidIGeomFunctor',
           'Ig2_Box_Ellipsoid_ScGeom', 'Ig2_Box_Ellipsoid_ScGeom6D', 'Ig2_Ellipsoid_Ellipsoid_ScGeom',
           'Ig2_Ellipsoid_Ellipsoid_ScGeom6D', 'Ig2_Facet_Ellipsoid_ScGeom', 'Ig2_Facet_Ellipsoid_ScGeom6D',
           'Ig2_Sphere_Ellipsoid_ScGeom', 'Ig2_Sphere_Ellipsoid_ScGeom6D', 'Ig2_Wall_Ellipsoid_ScGeom',
           'Ig2_Wall_Ellipsoid_ScGeom6D', 'Ig2_Wall_Sphere_ScGeom6D', 'InteractionSorter', 'VibrationEngine')
if getattr(_buildinfo, 'HAVE_GL', False):      # built with YADE's OpenGL view (doc/view.md)
    CLASSES = tuple(sorted(CLASSES + ('Gl1_Ellipsoid',)))

# YADE-backed functions: name -> module defining it
_FUNCTIONS = {'ellipsoid': 'bodies', 'massProperties': 'bodies', 'contact': '_ellipack',
              'overlap': '_ellipack', 'timeStepLength': '_ellipack', 'engines': 'engines',
              'criticalTimeStep': 'engines', 'checkTimeStep': 'engines', 'addInteractionSorter': 'engines',
              'inertiaScaleOf': 'engines'}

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


def _remove_hook():
    _sys.meta_path[:] = [f for f in _sys.meta_path if not getattr(f, 'ellipack_yade_hook', False)]


_sys.modules[__name__].__class__ = _Package
_yade_on_path()
_remove_hook()                                  # (a reload installs it once)
if _sys.modules.get('yade') is not None:       # a YADE script: register at once
    load()
else:
    _sys.meta_path.insert(0, _YadeImportHook)
