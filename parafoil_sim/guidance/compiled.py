"""The guidance's functions of floats compiled: numba, as the model's (:mod:`..model.compiled`).

Nothing is rewritten for speed. Each function named is compiled from its own code object
(the model's ``compiled.rebind``), in a namespace where the functions it calls are their compiled
selves, so the compiled tick is the Python definition the one-flight classes run, evaluated by
LLVM. The machine code is cached (``cache=True``) in a folder keyed by a hash of every source
the compiled code reads, beside the model's (numba checks a cached function only against its
own file, so a caller would keep the code it inlined from an older callee otherwise). numba is
imported when :func:`build` first runs: a process that flies one drop (the ``homing_guidance``
node, ``fly_guided``) never imports it.

One function differs, by necessity: Python's ``math.hypot`` is its own, correctly rounded
(since 3.10), numba's the C library's, which differs from it in the last bit for about 0.2 %
of arguments (and the wind estimate's solve can grow a last-bit difference to 1e-10 in a
command). The compiled code reads ``math`` as a copy of the math module whose ``hypot`` is
:func:`correctly_rounded_hypot` (exact products, a Newton step on the square root):
correctly rounded too, it agrees with Python's on every argument the tests try
(test/guidance/test_homing_batch.py), and the compiled tick is the Python tick to the bit.
"""

import hashlib
import math
from pathlib import Path
import sys
from types import ModuleType
from typing import Sequence

from ..model import compiled as model_compiled

#: Where the compiled functions come from: (module, names in it, callees first).
Sources = Sequence[tuple[ModuleType, Sequence[str]]]

_BUILT: dict = {}  # by the sources' key: compiled once a process

#: Veltkamp's constant, 2^27 + 1: splits a double into two halves of 26 bits.
_SPLIT = 134217729.0
#: Below this (2^-1000) a hypot is first scaled up by 2^600, exactly, out of the subnormals.
_TINY, _UP = 2.0**-1000, 2.0**600


def _halves(a):
    t = _SPLIT * a
    high = t - (t - a)
    return high, a - high


def _exact_product(a, b):
    """``(p, e)`` with ``p = fl(a b)`` and ``p + e = a b`` exactly (Dekker)."""
    p = a * b
    ah, al = _halves(a)
    bh, bl = _halves(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def correctly_rounded_hypot(x, y):
    """``sqrt(x^2 + y^2)`` correctly rounded, as Python's ``math.hypot`` (module docstring).

    Scaled by a power of 2 to [0.5, 1); the sum of squares kept to twice the precision; the
    root corrected by one Newton step on that sum.
    """
    x, y = abs(x), abs(y)
    if x < y:
        x, y = y, x
    if math.isinf(x):
        return x
    if math.isnan(x) or math.isnan(y):
        return math.nan
    if y == 0.0:
        return x
    up = _UP if x < _TINY else 1.0
    x, y = x * up, y * up
    _, exponent = math.frexp(x)
    scale = math.ldexp(1.0, -exponent)
    x, y = x * scale, y * scale
    px, ex = _exact_product(x, x)
    py, ey = _exact_product(y, y)
    square = px + py
    low = ((px - square) + py) + (ex + ey)
    root = math.sqrt(square + low)
    pr, er = _exact_product(root, root)
    root += (((square - pr) + low) - er) / (2.0 * root)
    return root / scale / up


#: The functions of this module the compiled ``math`` takes, callees first.
_MATH = ('_halves', '_exact_product', 'correctly_rounded_hypot')


def cache_dir(sources: Sources) -> Path:
    """The cache folder of ``sources``: beside the model's, named by a hash of their files."""
    modules = [module for module, _ in sources] + [sys.modules[__name__]]
    digest = hashlib.sha256(b''.join(Path(m.__file__).read_bytes() for m in modules))
    return model_compiled.cache_dir().parent / f'numba-guidance-{digest.hexdigest()[:16]}'


def build(sources: Sources) -> model_compiled.Engine:
    """The functions of ``sources`` compiled (or loaded from the cache), once a process."""
    folder = cache_dir(sources)
    if folder in _BUILT:
        return _BUILT[folder]
    numba = model_compiled.import_numba()

    def jit(function, namespace):
        clone = model_compiled.rebind(function, namespace)
        return numba.njit(cache=True, error_model='numpy')(clone)

    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(folder)  # read when each function is decorated
    try:
        own = dict(vars(sys.modules[__name__]))
        for name in _MATH:
            own[name] = jit(own[name], own)
        compiled_math = ModuleType('math', 'math, but for a correctly rounded hypot (compiled)')
        compiled_math.__dict__.update(vars(math))
        compiled_math.hypot = own['correctly_rounded_hypot']
        compiled: dict = {'correctly_rounded_hypot': compiled_math.hypot}
        for module, names in sources:
            namespace = dict(vars(module))
            namespace.update(compiled)
            namespace['math'] = compiled_math
            for name in names:
                namespace[name] = compiled[name] = jit(getattr(module, name), namespace)
    finally:
        numba.config.CACHE_DIR = previous
    engine = _BUILT[folder] = model_compiled.Engine(**compiled)
    return engine
