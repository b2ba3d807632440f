"""Thread pools for work that releases the GIL (Embree queries, large numpy
operations). Two workers by default, one per core of the target machine;
MDLC_THREADS overrides it.

Two levels: `band_pool` runs independent image bands; inside a band,
`map_ranges` runs inline (the band already owns a core), while on any other
thread it splits a batch across the `ray_pool`.
"""
from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

THREADS = max(1, int(os.environ.get("MDLC_THREADS", os.cpu_count() or 2)))
_BAND_PREFIX = "mdlc-band"
_pools: dict[str, ThreadPoolExecutor] = {}


def _pool(prefix: str) -> ThreadPoolExecutor:
    if prefix not in _pools:
        _pools[prefix] = ThreadPoolExecutor(max_workers=THREADS, thread_name_prefix=prefix)
    return _pools[prefix]


def band_pool() -> ThreadPoolExecutor:
    return _pool(_BAND_PREFIX)


def split_ranges(n: int, parts: int, minimum: int = 1) -> list[tuple[int, int]]:
    """Split range(n) into at most `parts` contiguous (start, stop) pieces of at
    least `minimum` items each (one piece if n is small)."""
    parts = max(1, min(parts, n // max(1, minimum)))
    edges = np.linspace(0, n, parts + 1).astype(np.int64)
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def map_ranges(fn, n: int, minimum: int = 4096) -> list:
    """Call fn(start, stop) on pieces of range(n), one per core; results in order."""
    in_band = threading.current_thread().name.startswith(_BAND_PREFIX)
    ranges = split_ranges(n, 1 if in_band else THREADS, minimum)
    if len(ranges) <= 1:
        return [fn(a, b) for a, b in ranges]
    return list(_pool("mdlc-ray").map(lambda r: fn(*r), ranges))
