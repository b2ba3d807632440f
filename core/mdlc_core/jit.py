"""The numba decorators of the core and where their compiled code is cached.

`jit`: nopython, nogil (band threads run compiled kernels side by side),
numpy's error model (a division by zero gives inf or NaN as the vectorised
code does, instead of raising) and no reference counting (`_nrt=False`:
kernels allocate nothing, and counting the references of every array in
the namedtuples they take cost more than the arithmetic). `inline`: the
same, inlined into the caller at numba IR level, for helpers that take
those namedtuples (a call would copy them). `vectorize`: a numpy ufunc
over a scalar compiled function.

Compiled code is cached on disk, in MDLC_CACHE_DIR (the Blender add-on sets
it to its user directory) or the user's cache directory, under a key made
of the core's sources, numba's version and the Python version: numba only
checks the file of the function it caches, and a kernel inlines helpers of
other files, so any change of the core starts a new cache.
"""
from __future__ import annotations

import hashlib
import os
import sys

import numba

_PACKAGE = os.path.dirname(os.path.abspath(__file__))


def _user_cache() -> str:
    if sys.platform == "win32":
        return os.environ.get("LOCALAPPDATA") or os.path.expanduser("~")
    if sys.platform == "darwin":
        return os.path.expanduser("~/Library/Caches")
    return os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache")


def source_key() -> str:
    """A digest of every Python source of the core, numba's and Python's versions."""
    h = hashlib.sha256(f"{numba.__version__} {sys.version_info[:2]}".encode())
    for root, dirs, files in sorted(os.walk(_PACKAGE)):
        dirs.sort()
        for name in sorted(files):
            if name.endswith(".py"):
                with open(os.path.join(root, name), "rb") as f:
                    h.update(name.encode() + f.read())
    return h.hexdigest()[:16]


def cache_dir() -> str:
    base = os.environ.get("MDLC_CACHE_DIR") or os.path.join(_user_cache(), "mdlc")
    return os.path.join(base, "numba-" + source_key())


CACHE_DIR = cache_dir()
_OPTIONS = dict(cache=True, nogil=True, error_model="numpy", _nrt=False)


def _cached(compile_):
    """A decorator applying compile_ with numba's cache in CACHE_DIR: numba
    picks a function's cache directory when it decorates it, so the setting
    is changed for that moment only (other numba users keep theirs)."""
    def decorate(fn):
        saved = numba.config.CACHE_DIR
        numba.config.CACHE_DIR = CACHE_DIR
        try:
            return compile_(fn)
        finally:
            numba.config.CACHE_DIR = saved
    return decorate


jit = _cached(numba.njit(**_OPTIONS))
inline = _cached(numba.njit(inline="always", **_OPTIONS))


def vectorize(signature: str):
    """A numpy ufunc over a scalar compiled function, for vectorised code
    that needs the kernels' formulas on arrays."""
    return _cached(numba.vectorize([signature], nopython=True, cache=True))
