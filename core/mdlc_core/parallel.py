"""Thread pools for work that releases the GIL (Embree queries, large numpy
operations). Two workers by default, one per core of the target machine;
MDLC_THREADS overrides it.

Two levels: `band_pool` runs independent image bands; `map_ranges` splits a
batch (a ray query) over the cores no band is using. While every core runs
a band, a band's batch runs inline (that band already owns a core); when
some band workers are idle (the last bands of a frame, small images), its
batch is split so the idle cores trace too. On any other thread a batch is
split over all cores. One piece always runs on the calling thread; the
others go to `ray_pool`.
"""
from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor, wait

import numpy as np

THREADS = max(1, int(os.environ.get("MDLC_THREADS", os.cpu_count() or 2)))
MIN_RANGE = 4096  # fewest items worth a piece of its own (rays)
_BAND_PREFIX = "mdlc-band"
_RAY_PREFIX = "mdlc-ray"
_lock = threading.Lock()
_pools: dict[str, ThreadPoolExecutor] = {}
_running_bands = 0


class _BandPool(ThreadPoolExecutor):
    """A ThreadPoolExecutor that counts the tasks running on it."""

    def submit(self, fn, /, *args, **kwargs):
        def counted():
            global _running_bands
            with _lock:
                _running_bands += 1
            try:
                return fn(*args, **kwargs)
            finally:
                with _lock:
                    _running_bands -= 1
        return super().submit(counted)


def _pool(prefix: str) -> ThreadPoolExecutor:
    with _lock:
        if prefix not in _pools:
            kind = _BandPool if prefix == _BAND_PREFIX else ThreadPoolExecutor
            _pools[prefix] = kind(max_workers=THREADS, thread_name_prefix=prefix)
        return _pools[prefix]


def band_pool() -> ThreadPoolExecutor:
    return _pool(_BAND_PREFIX)


def running_bands() -> int:
    """Bands running now on the band pool."""
    return _running_bands


def split_ranges(n: int, parts: int, minimum: int = 1) -> list[tuple[int, int]]:
    """Split range(n) into at most `parts` contiguous (start, stop) pieces of at
    least `minimum` items each (one piece if n is small)."""
    parts = max(1, min(parts, n // max(1, minimum)))
    edges = np.linspace(0, n, parts + 1).astype(np.int64)
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def cores_for_batch() -> int:
    """How many cores a batch started on this thread may use now: one on a
    band worker while every other core runs a band too, else the cores no band
    holds (all of them off the band pool); a ray-pool worker never splits."""
    name = threading.current_thread().name
    if name.startswith(_RAY_PREFIX):
        return 1
    if name.startswith(_BAND_PREFIX):
        return max(1, THREADS - running_bands() + 1)
    return THREADS


def map_ranges(fn, n: int, minimum: int = MIN_RANGE) -> list:
    """Call fn(start, stop) on pieces of range(n), one per available core (see
    `cores_for_batch`); results in order. The first piece runs on the calling
    thread."""
    ranges = split_ranges(n, cores_for_batch(), minimum)
    if len(ranges) <= 1:
        return [fn(a, b) for a, b in ranges]
    pool = _pool(_RAY_PREFIX)
    futures = [pool.submit(fn, a, b) for a, b in ranges[1:]]
    try:
        first = fn(*ranges[0])
    finally:
        wait(futures)  # no piece may still be writing when we return or raise
    return [first] + [f.result() for f in futures]
