"""Batched ray queries on Embree (trace/embree.py: one BVH per mesh,
placed by instance transforms), split across threads.

All inputs are arrays of N rays: origins (N, 3), directions (N, 3) (unit
length), tmax (N,) in metres. Embree has no tmin: callers move origins off
surfaces with `offset_origins`.
"""
from __future__ import annotations

import threading
import time

import numpy as np
from ..parallel import map_ranges
from . import embree
from .geometry import Geometry

MISS = -1
RAY_EPSILON = 2e-5  # origin offset per unit of coordinate magnitude


def surface_steps(points: np.ndarray, geometric_normals: np.ndarray) -> np.ndarray:
    """The offset (N, 3) that moves a ray origin off its surface: along the
    geometric normal, scaled with the coordinates' magnitude (float32
    spacing) so it works for scenes of any size."""
    scale = 1.0 + np.abs(points).max(axis=1, keepdims=True)
    return geometric_normals * (RAY_EPSILON * scale)


def offset_origins(points: np.ndarray, geometric_normals: np.ndarray,
                   directions: np.ndarray, steps: np.ndarray | None = None) -> np.ndarray:
    """Move ray origins off the surface they start on, to the side the ray
    leaves by; `steps` (from surface_steps) may be passed when precomputed."""
    if steps is None:
        steps = surface_steps(points, geometric_normals)
    side = np.einsum("ij,ij->i", geometric_normals, directions) >= 0.0
    return np.where(side[:, None], points + steps, points - steps)


class _RayScene:
    """One Embree scene of instances over some placements (trace/embree.py)
    and, per instance, the Geometry rows it holds: hits become (row,
    barycentrics of the row's corners)."""

    def __init__(self, parts: list, start: np.ndarray, mirrored: np.ndarray):
        self.bvh = embree.InstanceBVH(parts)
        self.start = start.astype(np.int64)
        self.mirrored = mirrored.astype(bool)
        self.empty = len(parts) == 0

    def intersect(self, o, d, tmax, clock):
        n = len(o)
        prim = np.full(n, MISS, np.int64)
        t = np.full(n, np.inf, np.float64)
        u = np.zeros(n, np.float64)
        v = np.zeros(n, np.float64)
        if self.empty or n == 0:
            return prim, t, u, v

        def run(a, b):
            t0 = time.perf_counter()
            inst, p, tt, bu, bv = embree.intersect(self.bvh, o[a:b], d[a:b], tmax[a:b])
            clock(time.perf_counter() - t0)
            hit = inst >= 0
            k = inst[hit]
            prim[a:b][hit] = self.start[k] + p[hit]
            t[a:b] = tt
            # A mirrored placement's rows list its corners reversed.
            flip = self.mirrored[k]
            u[a:b][hit] = bu[hit]
            v[a:b][hit] = np.where(flip, 1.0 - bu[hit] - bv[hit], bv[hit])

        map_ranges(run, n)
        return prim, t, u, v

    def occluded(self, o, d, tmax, clock):
        n = len(o)
        if self.empty or n == 0:
            return np.zeros(n, bool)
        out = np.empty(n, bool)

        def run(a, b):
            t0 = time.perf_counter()
            out[a:b] = embree.occluded(self.bvh, o[a:b], d[a:b], tmax[a:b])
            clock(time.perf_counter() - t0)

        map_ranges(run, n)
        return out


class _TimedScenes:
    """The placements one kind of ray sees: the static ones in one scene
    and those of moving instances in one scene per time instant (each
    moving instance is placed once per instant)."""

    def __init__(self, bvhs: "_BVHs", visible: np.ndarray, when: np.ndarray):
        self.static = bvhs.scene(visible & (when < 0))
        self.moving = {int(t): bvhs.scene(visible & (when == t))
                       for t in np.unique(when[visible & (when >= 0)])}

    def _by_time(self, time, n):
        """(scene, ray indices) for each time instant present in `time`."""
        if not self.moving or time is None:
            return []
        order = np.argsort(time, kind="stable")
        ts, starts = np.unique(time[order], return_index=True)
        ends = np.append(starts[1:], n)
        return [(self.moving[int(t)], order[a:b]) for t, a, b in zip(ts, starts, ends)
                if int(t) in self.moving]

    def intersect(self, o, d, tmax, time, clock):
        prim, t, u, v = self.static.intersect(o, d, tmax, clock)
        for scene, idx in self._by_time(time, len(o)):
            limit = np.minimum(tmax[idx], t[idx]).astype(np.float32)
            p2, t2, u2, v2 = scene.intersect(o[idx], d[idx], limit, clock)
            closer = (p2 >= 0) & (t2 < t[idx])
            k = idx[closer]
            prim[k], t[k], u[k], v[k] = p2[closer], t2[closer], u2[closer], v2[closer]
        return prim, t, u, v

    def occluded(self, o, d, tmax, time, clock):
        out = self.static.occluded(o, d, tmax, clock)
        for scene, idx in self._by_time(time, len(o)):
            out[idx] |= scene.occluded(o[idx], d[idx], tmax[idx], clock)
        return out

    def occluded_by_moving(self, o, d, tmax, clock):
        """True where moving triangles lie within (0, tmax) at any instant."""
        out = np.zeros(len(o), bool)
        for scene in self.moving.values():
            out |= scene.occluded(o, d, tmax, clock)
        return out


class _BVHs:
    """The triangle BVHs of a Geometry's placements: one per mesh in its
    own coordinates, shared by every placement whose rows are the mesh's
    own triangles (placed by its matrix), and one in world space for each
    other placement (degenerate only once transformed). Mesh BVHs of an
    earlier _BVHs whose mesh is the same object are taken over."""

    def __init__(self, geometry: Geometry, meshes: list, previous: "_BVHs | None"):
        pl = geometry.placed
        self.placed = pl
        self.by_mesh = {}  # id(mesh) -> (mesh, TriangleBVH)
        self.reused = 0
        old = previous.by_mesh if previous is not None else {}
        self.parts = []
        for k in range(len(pl.mesh)):
            if pl.tri_count[k] == 0:
                self.parts.append(None)
                continue
            if pl.shared[k]:
                mesh = meshes[pl.mesh[k]]
                key = id(mesh)
                if key not in self.by_mesh:
                    if key in old and old[key][0] is mesh:
                        self.by_mesh[key] = old[key]
                        self.reused += 1
                    else:
                        keep = pl.mesh_keep[int(pl.mesh[k])]
                        self.by_mesh[key] = (mesh, embree.TriangleBVH(mesh.positions,
                                                                      mesh.triangles[keep]))
                self.parts.append((self.by_mesh[key][1], pl.matrix[k]))
            else:
                rows = geometry.triangles[pl.tri_start[k]:pl.tri_start[k] + pl.tri_count[k]]
                low, high = int(rows.min()), int(rows.max()) + 1
                self.parts.append((embree.TriangleBVH(geometry.vertices[low:high], rows - low),
                                   np.eye(4)))

    def scene(self, select: np.ndarray) -> _RayScene:
        """The _RayScene of the placements `select` (K,) bool."""
        pl = self.placed
        ks = [k for k in np.nonzero(select)[0] if self.parts[k] is not None]
        return _RayScene([self.parts[k] for k in ks], pl.tri_start[ks],
                         pl.mirrored[ks] & pl.shared[ks])


class Tracer:
    """Closest-hit queries for eye rays and occlusion queries for shadow rays.

    geometry: the world-space Geometry (its placements say which mesh,
    matrix and visibility each instance has; `meshes`, Scene.meshes, hold
    their own triangles). Hits are Geometry rows. Each kind of ray sees
    the placements visible to it (camera or shadow); when both agree, one
    set of Embree scenes serves both. previous: an earlier Tracer whose
    mesh BVHs are taken over for meshes that are the same objects (an
    edit that moves instances rebuilds only the scenes of instances).
    Queries take `time` (N,), the time instant of each ray, which only
    matters when something moves. boundaries: the scenes of the placements
    that bound media (Placements.boundary), walked by volume/walk.py; None
    when there are none. The ray counters (camera_rays,
    shadow_rays, light_rays) and `seconds`, the thread seconds spent inside
    Embree per kind of ray ("camera", "shadow", "light"), are safe to update
    from several threads.
    """

    def __init__(self, geometry: Geometry, meshes: list, previous: "Tracer | None" = None):
        pl = geometry.placed
        self.bvhs = _BVHs(geometry, meshes, previous.bvhs if previous is not None else None)
        self.camera = _TimedScenes(self.bvhs, pl.camera, pl.time)
        if np.array_equal(pl.camera, pl.shadow):
            self.shadow = self.camera
        else:
            self.shadow = _TimedScenes(self.bvhs, pl.shadow, pl.time)
        self.boundaries = _TimedScenes(self.bvhs, pl.boundary, pl.time) if pl.boundary.any() \
            else None
        self.shadow_rays = 0
        self.camera_rays = 0
        self.light_rays = 0
        self.seconds = dict(camera=0.0, shadow=0.0, light=0.0)
        self._count_lock = threading.Lock()  # bands trace from several threads

    def boundary_arrays(self) -> tuple:
        """The boundary scenes as volume/walk.py reads them: (handles (S,)
        uint64, scene time (S,) int32 (-1: always), offset (S,) int64 into
        starts, starts (I,) int64 the first Geometry row of each instance)."""
        b = self.boundaries
        scenes = [] if b is None else [(b.static, -1)] + [(s, t) for t, s in b.moving.items()]
        scenes = [(s, t) for s, t in scenes if not s.empty]
        handles = np.array([s.bvh.handle for s, _ in scenes], np.uint64)
        times = np.array([t for _, t in scenes], np.int32)
        sizes = np.array([len(s.start) for s, _ in scenes], np.int64)
        offset = np.cumsum(sizes) - sizes
        starts = (np.concatenate([s.start for s, _ in scenes]) if scenes
                  else np.zeros(0, np.int64)).astype(np.int64)
        return handles, times, offset.astype(np.int64), starts

    def _count(self, kind: str, n: int) -> None:
        with self._count_lock:
            setattr(self, kind, getattr(self, kind) + n)

    def _clock(self, kind: str):
        """A callback adding thread seconds inside Embree to seconds[kind]."""
        def add(seconds: float) -> None:
            with self._count_lock:
                self.seconds[kind] += seconds
        return add

    @staticmethod
    def _prepare(o, d, tmax):
        """Contiguous float32 copies for Embree, one pass per array (none when
        the caller already passes contiguous float32); tmax is clamped to the
        largest finite float32 (Embree wants a finite tfar)."""
        t = np.empty(len(tmax), np.float32)
        np.minimum(tmax, 3.0e38, out=t, casting="unsafe")
        return np.ascontiguousarray(o, np.float32), np.ascontiguousarray(d, np.float32), t

    def intersect(self, origins, directions, tmax, time=None):
        """Closest camera-visible hit: (triangle id or -1, t, u, v), where the
        hit point is (1 - u - v) v0 + u v1 + v v2."""
        self._count("camera_rays", len(origins))
        return self.camera.intersect(*self._prepare(origins, directions, tmax), time,
                                     self._clock("camera"))

    def intersect_light(self, origins, directions, tmax, time=None):
        """Closest hit among shadow-casting triangles, for rays traced from
        lights (VPL paths): what blocks light is also what reflects it."""
        self._count("light_rays", len(origins))
        return self.shadow.intersect(*self._prepare(origins, directions, tmax), time,
                                     self._clock("light"))

    def occluded(self, origins, directions, tmax, time=None):
        """True where a shadow-casting triangle lies within (0, tmax)."""
        self._count("shadow_rays", len(origins))
        return self.shadow.occluded(*self._prepare(origins, directions, tmax), time,
                                    self._clock("shadow"))

    def light_blocked_by_moving(self, origins, directions, tmax):
        """True where a moving shadow-casting triangle lies within (0, tmax)
        at any time instant: light path segments that would change with
        time (one ray per segment and instant with moving geometry)."""
        self._count("light_rays", len(origins) * len(self.shadow.moving))
        return self.shadow.occluded_by_moving(*self._prepare(origins, directions, tmax),
                                              self._clock("light"))
