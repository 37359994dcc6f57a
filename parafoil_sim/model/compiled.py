"""The one definition compiled: numba over :mod:`.dynamics` and the engines' loops.

Nothing is rewritten for speed. Each function named in ``dynamics.COMPILED`` and
``kernels.COMPILED`` is compiled from its own code object, in a namespace where the functions
it calls are their compiled selves (and ``prange`` is numba's), so the compiled model is the
Python definition, evaluated by LLVM. ``cache=True`` keeps the machine code next to the
sources (or in numba's user cache when that is not writable), so a command pays the
compilation once per install and afterwards only loads it.

:func:`engine` returns the compiled functions; ``engine(python=True)`` the very same
functions uncompiled, for the tests that spy on the definition. ``build(overrides)``
compiles a variant with some module constants replaced (e.g. g = 0 for the closed form),
without the cache.
"""

import types

from . import atmosphere, dynamics, kernels

_ENGINES: dict = {}


def _rebind(function, namespace):
    clone = types.FunctionType(
        function.__code__, namespace, function.__name__, function.__defaults__
    )
    clone.__qualname__ = function.__qualname__
    clone.__module__ = function.__module__
    clone.__doc__ = function.__doc__
    return clone


def build(overrides=None, cache=True, python=False) -> types.SimpleNamespace:
    """Compile (or, with ``python=True``, rebind uncompiled) the model and its engines."""
    overrides = dict(overrides or {})
    compiled = {}
    if python:

        def jit(function, parallel=False):
            return function

        prange = range
    else:
        import numba

        def jit(function, parallel=False):
            return numba.njit(cache=cache, parallel=parallel, error_model='numpy')(function)

        prange = numba.prange
    for module, names, parallel in (
        (atmosphere, ('density_at_kgpm3',), ()),
        (dynamics, dynamics.COMPILED, ()),
        (kernels, kernels.COMPILED, kernels.PARALLEL),
    ):
        namespace = dict(vars(module))
        namespace.update(compiled)
        namespace.update(overrides)
        namespace['prange'] = prange
        for name in names:
            clone = _rebind(getattr(module, name), namespace)
            namespace[name] = compiled[name] = jit(clone, parallel=name in parallel)
    return types.SimpleNamespace(**compiled)


def engine(python: bool = False) -> types.SimpleNamespace:
    """The model's functions, compiled (default, cached) or as plain Python (``python``)."""
    if python:
        # Plain Python: the module functions themselves, so a spy set on dynamics sees calls.
        functions = {name: getattr(dynamics, name) for name in dynamics.COMPILED}
        functions.update({name: getattr(kernels, name) for name in kernels.COMPILED})
        return types.SimpleNamespace(**functions)
    if 'compiled' not in _ENGINES:
        _ENGINES['compiled'] = build()
    return _ENGINES['compiled']


#: Set to True (tests) to run every engine on the uncompiled definition.
PURE_PYTHON = False


def current() -> types.SimpleNamespace:
    """The engine the solver, stepper and batch use now."""
    return engine(python=PURE_PYTHON)
