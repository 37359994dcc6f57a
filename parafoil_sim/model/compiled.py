"""The one definition compiled: numba over :mod:`.dynamics` and the engines' loops.

Nothing is rewritten for speed. Each function named in ``dynamics.COMPILED``,
``guided.COMPILED``, ``kernels.COMPILED``, ``rigid_body.COMPILED`` (and those of
``kinematics``, ``fleet`` and ``philox_normals``) is compiled from its
own code object, in a namespace where the functions it calls are their compiled selves
(and ``prange`` is numba's), so the compiled model is the Python definition, evaluated by
LLVM. A specialised copy (``kernels.SPECIALISED``: the batch's peak-only loop) is the same
code compiled again with some module constants frozen, never a second text; a rebound copy
(``kernels.REBOUND``: the guided solver's ``integrate_guided``) the same code compiled again
with some of the functions it calls bound to others (the guided equations in place of the
opening's). ``cache=True``
keeps the machine code next to the sources (or in numba's user cache when that is not
writable), so a command pays the compilation once per install and afterwards only loads it.

:func:`engine` returns the compiled functions, :func:`plain_python` the very same functions
uncompiled, for the tests that spy on the definition and for a one-drop command. Which one
runs is the caller's choice, passed to the engines as their ``engine`` argument (the
compiled one by default); nothing here is a mode. ``build(overrides)`` compiles a variant
with some module constants replaced (e.g. g = 0 for the closed form), without the cache.
Warming the engines up is :mod:`.warm_up`'s, above them.
"""

import hashlib
import os
from pathlib import Path
import sys
import types

from . import (
    atmosphere,
    dynamics,
    fleet,
    guided,
    input_specs,
    kernels,
    kinematics,
    philox_normals,
    rigid_body,
)


def import_numba():
    """numba, imported when the first compiled engine is built (a plain one never needs it)."""
    import numba

    # The batch's drops are independent and short: numba's own queue of threads, which does
    # not spin while it waits (OpenMP's does, and steals CPU from a shared machine).
    numba.config.THREADING_LAYER = 'workqueue'
    return numba


#: An implementation of the model: the functions of ``dynamics.COMPILED`` and
#: ``kernels.COMPILED`` as attributes (compiled by :func:`engine`, plain by
#: :func:`plain_python`). The solver, the stepper and the batch take one as ``engine``.
Engine = types.SimpleNamespace

_ENGINES: dict = {}  # the compiled engine, built once a process


def cache_dir() -> Path:
    """Where the compiled model is cached: one folder per content of the model's sources.

    numba checks a cached function only against its own source file, so a caller in
    ``kernels.py`` would keep the code it inlined from an older ``dynamics.py`` (or the
    columns it froze from an older ``input_specs.py``). Keying the folder by a hash of every
    source the compiled code reads makes any edit compile afresh. The folder is
    ``__pycache__`` beside the sources when writable, else ``$NUMBA_CACHE_DIR`` or
    ``~/.cache/parafoil_sim``.
    """
    sources = (atmosphere, input_specs, dynamics, guided, kernels, rigid_body)
    sources += (kinematics, fleet, philox_normals)
    sources += (sys.modules[__name__],)
    digest = hashlib.sha256(b''.join(Path(m.__file__).read_bytes() for m in sources))
    name = f'numba-{digest.hexdigest()[:16]}'
    here = Path(__file__).resolve().parent / '__pycache__'
    fallback = Path(os.environ.get('NUMBA_CACHE_DIR') or Path.home() / '.cache' / 'parafoil_sim')
    for base in (here, fallback):
        try:
            base.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(base, os.W_OK):
            return base / name
    return fallback / name


def rebind(function, namespace):
    """``function``'s own code object in ``namespace`` (where its callees are compiled).

    The one way a definition is compiled here, and by the guidance's batch
    (:mod:`parafoil_sim.guidance.compiled`).
    """
    clone = types.FunctionType(
        function.__code__, namespace, function.__name__, function.__defaults__
    )
    clone.__qualname__ = function.__qualname__
    clone.__module__ = function.__module__
    clone.__doc__ = function.__doc__
    return clone


def build(overrides=None, cache=True, python=False) -> Engine:
    """Compile (or, with ``python=True``, rebind uncompiled) the model and its engines."""
    overrides = dict(overrides or {})
    compiled = {}
    if python:

        def jit(function, parallel=False, inline=False):
            return function

        prange = range
    else:
        numba = import_numba()

        def jit(function, parallel=False, inline=False):
            return numba.njit(
                cache=cache,
                parallel=parallel,
                error_model='numpy',
                inline='always' if inline else 'never',
            )(function)

        prange = numba.prange
    if cache and not python:
        previous = numba.config.CACHE_DIR
        numba.config.CACHE_DIR = str(cache_dir())  # read when each function is decorated
    try:
        _compile_all(compiled, overrides, jit, prange)
    finally:
        if cache and not python:
            numba.config.CACHE_DIR = previous
    # what the fleet's kernels take a sequence of per-drop constants as (:mod:`.fleet`)
    compiled['sequence'] = list if python else _typed_list
    return Engine(**compiled)


def _compile_all(compiled, overrides, jit, prange) -> None:
    # module, the functions it compiles, those run in parallel, those inlined into callers
    for module, names, parallel, inlined in (
        (atmosphere, ('density_at_kgpm3', 'density_near_kgpm3', 'pressure_at_pa'), (), ()),
        (dynamics, dynamics.COMPILED, (), dynamics.INLINED),
        (guided, guided.COMPILED, (), ()),
        (kernels, kernels.COMPILED, kernels.PARALLEL, ()),
        (rigid_body, rigid_body.COMPILED, (), ()),
        (kinematics, kinematics.COMPILED, (), ()),
        (fleet, fleet.COMPILED, (), ()),
        (philox_normals, philox_normals.COMPILED, (), ()),
    ):
        namespace = dict(vars(module))
        namespace.update(compiled)
        namespace.update(overrides)
        namespace['prange'] = prange
        for name in names:
            clone = rebind(getattr(module, name), namespace)
            namespace[name] = compiled[name] = jit(
                clone, parallel=name in parallel, inline=name in inlined
            )
    compiled.update(_specialised(compiled, overrides, jit, prange))


def _typed_list(items):
    """A numba typed list of ``items`` (the per-drop constants the fleet's kernels take)."""
    from numba.typed import List

    return List(items)


def _specialised(compiled, overrides, jit, prange) -> dict:
    """The copies of :data:`.kernels.SPECIALISED`: the same code, some constants frozen.

    Each copy's functions are compiled from their own code objects, as every other, in a
    namespace where the constants named take the copy's values and the functions copied
    call each other's copies; a qualified name of their own keeps their cache apart.
    """
    copies = {}
    for copy, (names, constants) in _copies(compiled):
        namespace = dict(vars(kernels))
        namespace.update(compiled)
        namespace.update(overrides)
        namespace.update(constants)
        namespace['prange'] = prange
        for name in names:
            clone = rebind(getattr(kernels, name), namespace)
            clone.__qualname__ = f'{name}__{copy}'
            namespace[name] = jit(clone, parallel=name in kernels.PARALLEL)
        copies[copy] = namespace[names[-1]]
    return copies


def _copies(compiled) -> list:
    """The copies to build: :data:`.kernels.SPECIALISED`'s, then :data:`.kernels.REBOUND`'s.

    A rebound copy is one function with some of its callees bound to other functions (each
    its own compiled self), as a specialised copy has constants frozen.
    """
    copies = list(kernels.SPECIALISED.items())
    for copy, (name, bound) in kernels.REBOUND.items():
        functions = {callee: compiled[target] for callee, target in bound.items()}
        copies.append((copy, ((name,), functions)))
    return copies


def engine() -> Engine:
    """The compiled model and its engines' loops: built (or loaded from the cache) once."""
    if 'compiled' not in _ENGINES:
        _ENGINES['compiled'] = build()
    return _ENGINES['compiled']


def plain_python() -> Engine:
    """The same functions uncompiled: the module functions themselves.

    For the tests that spy on the definition (a spy set on :mod:`.dynamics` sees every call)
    and for a command that solves one drop: numba's import and first call cost about 0.6 s,
    the drop itself some 0.1 s uncompiled and 2 ms compiled, so the plain definition is the
    faster way to one answer. Results agree to rounding (the tests hold them to 1e-12).
    """
    functions = {name: getattr(dynamics, name) for name in dynamics.COMPILED}
    functions.update({name: getattr(guided, name) for name in guided.COMPILED})
    functions.update({name: getattr(kernels, name) for name in kernels.COMPILED})
    functions.update({name: getattr(rigid_body, name) for name in rigid_body.COMPILED})
    functions.update({name: getattr(kinematics, name) for name in kinematics.COMPILED})
    functions.update({name: getattr(fleet, name) for name in fleet.COMPILED})
    functions.update({name: getattr(philox_normals, name) for name in philox_normals.COMPILED})
    functions['sequence'] = list
    functions.update(_specialised(functions, {}, lambda function, parallel=False: function, range))
    return Engine(**functions)
