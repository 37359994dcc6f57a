"""The guidance's functions of floats compiled: numba, as the model's (:mod:`..model.compiled`).

Nothing is rewritten for speed. Each function named is compiled from its own code object
(the model's ``_rebind``), in a namespace where the functions it calls are their compiled
selves, so the compiled tick is the Python definition the one-flight classes run, evaluated by
LLVM. The machine code is cached (``cache=True``) in a folder keyed by a hash of every source
the compiled code reads, beside the model's (numba checks a cached function only against its
own file, so a caller would keep the code it inlined from an older callee otherwise). numba is
imported when :func:`build` first runs: a process that flies one drop (the ``homing_guidance``
node, ``fly_guided``) never imports it.
"""

import hashlib
from pathlib import Path
import sys
from types import ModuleType
from typing import Sequence

from ..model import compiled as model_compiled

#: Where the compiled functions come from: (module, names in it, callees first).
Sources = Sequence[tuple[ModuleType, Sequence[str]]]

_BUILT: dict = {}  # by the sources' key: compiled once a process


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
    numba = model_compiled._import_numba()
    compiled: dict = {}
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(folder)  # read when each function is decorated
    try:
        for module, names in sources:
            namespace = dict(vars(module))
            namespace.update(compiled)
            for name in names:
                clone = model_compiled._rebind(getattr(module, name), namespace)
                namespace[name] = compiled[name] = numba.njit(cache=True, error_model='numpy')(
                    clone
                )
    finally:
        numba.config.CACHE_DIR = previous
    engine = _BUILT[folder] = model_compiled.Engine(**compiled)
    return engine
