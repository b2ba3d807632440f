"""Media queries on batches of rays, split across threads: the
transmittance of shadow rays and, along eye segments, transmittance,
emission and distance samples (volume/walk.py does the walking).

Arrays are those of trace/tracer.py: origins, directions (N, 3), tmax
(N,) metres (inf: to infinity), time (N,) instants.
"""
from __future__ import annotations

import threading
import time as clock

import numpy as np

from ..parallel import map_ranges
from ..trace import embree
from ..trace.geometry import Geometry
from ..trace.tracer import Tracer
from . import walk
from .media import MediaTable


def _rays(o, d, tmax, time):
    """Rays as the walks take them: float32 origins and directions, float64
    tmax, int32 time instants (0 without)."""
    return (np.ascontiguousarray(o, np.float32), np.ascontiguousarray(d, np.float32),
            np.ascontiguousarray(tmax, np.float64),
            np.ascontiguousarray(time if time is not None else np.zeros(len(o)), np.int32))


class MediaTracer:
    """A MediaTable with the tracer's boundary scenes. Counts the rays it
    walks (shadow_rays, eye_rays) and the thread seconds (`seconds`)."""

    def __init__(self, media: MediaTable, tracer: Tracer, geometry: Geometry):
        self.media = media
        self._boundaries = walk.Boundaries(
            embree._INTERSECT, *tracer.boundary_arrays(),
            np.ascontiguousarray(geometry.vertices, np.float32),
            np.ascontiguousarray(geometry.triangles, np.int64),
            np.ascontiguousarray(media.row_medium, np.int32))
        self._arrays = media.kernel_arrays()
        self.shadow_rays = 0
        self.eye_rays = 0
        self.seconds = 0.0
        self._lock = threading.Lock()

    def _count(self, name: str, n: int, seconds: float) -> None:
        with self._lock:
            setattr(self, name, getattr(self, name) + n)
            self.seconds += seconds

    def transmittance(self, o, d, tmax, time, occluded) -> np.ndarray:
        """(N, 3) the media's transmittance along shadow rays (0 where
        occluded)."""
        n = len(o)
        out = np.zeros((n, 3))
        if n == 0:
            return out
        o32, d32, t, when = _rays(o, d, tmax, time)
        occ = np.ascontiguousarray(occluded, np.bool_)

        def run(a, b):
            t0 = clock.perf_counter()
            record = embree.scratch()
            walk.transmittance_loop(self._boundaries, self._arrays, o32[a:b], d32[a:b], t[a:b],
                                    when[a:b], occ[a:b], out[a:b],
                                    walk.scratch(len(self.media.extinction), record))
            self._count("shadow_rays", b - a, clock.perf_counter() - t0)

        map_ranges(run, n)
        return out

    def eye_segments(self, o, d, tmax, time, samples: np.ndarray):
        """Along eye segments: (through (N, 3) transmittance, emitted (N, 3)
        radiance the media emit along them, dist (N, K) distance samples for
        the uniform stratified numbers samples (N, K) (inf: none), weight
        (N, K, 3) T sigma_s / (pdf K) and phase_g (N, K) anisotropy there);
        see walk.eye_media_loop."""
        n, k = samples.shape
        through, emitted = np.ones((n, 3)), np.zeros((n, 3))
        dist, weight, phase_g = np.full((n, k), np.inf), np.zeros((n, k, 3)), np.zeros((n, k))
        if n == 0:
            return through, emitted, dist, weight, phase_g
        o32, d32, t, when = _rays(o, d, tmax, time)
        u_k = np.ascontiguousarray(samples, np.float64)

        def run(a, b):
            t0 = clock.perf_counter()
            record = embree.scratch()
            walk.eye_media_loop(self._boundaries, self._arrays, o32[a:b], d32[a:b], t[a:b],
                                when[a:b], u_k[a:b], dist[a:b], weight[a:b], phase_g[a:b],
                                through[a:b], emitted[a:b],
                                walk.scratch(len(self.media.extinction), record))
            self._count("eye_rays", b - a, clock.perf_counter() - t0)

        map_ranges(run, n)
        return through, emitted, dist, weight, phase_g

    def inside(self, points: np.ndarray, medium: int) -> np.ndarray:
        """(N,) whether the medium holds each point (N, 3) (the static
        boundaries: time instant -1)."""
        n = len(points)
        out = np.zeros(n, np.bool_)
        if n == 0:
            return out
        p32 = np.ascontiguousarray(points, np.float32)

        def run(a, b):
            walk.inside_loop(self._boundaries, self._arrays, p32[a:b], int(medium), out[a:b],
                             walk.scratch(len(self.media.extinction), embree.scratch()))

        map_ranges(run, n)
        return out
