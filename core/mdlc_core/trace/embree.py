"""Embree 4, the library embreex ships, through ctypes: triangle scenes
built from numpy arrays, scenes of instances (two-level BVHs: a mesh's BVH
is built once and placed by a transform per instance, so moving an
instance rebuilds only the top level), and ray queries in compiled loops
(numba, nogil) that call rtcIntersect1 and rtcOccluded1 directly.

embreex's own API builds one flat scene and has neither instances nor
geometry updates; its library has both. Functions are called through
their addresses (an intrinsic turns an integer into a call), so the
compiled loops stay cacheable on disk.

Rays are float32 (RTCRay: origin, tnear = 0, direction, time, tfar,
mask, id, flags; RTCHit follows at byte 48: normal, u, v, primID,
geomID, instID), one 96-byte record per query in a scratch buffer of
the calling thread.
"""
from __future__ import annotations

import ctypes
import glob
import os

import embreex
import embreex.rtcore_scene  # noqa: F401  (loads the library and its TBB)
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from ..jit import inline, jit

INVALID = 0xFFFFFFFF  # RTC_INVALID_GEOMETRY_ID
_TRIANGLE, _INSTANCE = 0, 121  # RTCGeometryType
_INDEX, _VERTEX = 0, 1  # RTCBufferType
_UINT3, _FLOAT3, _FLOAT3X4_COLUMN_MAJOR = 0x5003, 0x9003, 0x9234  # RTCFormat


def _library_path() -> str:
    """Embree's shared library inside the embreex installation: beside the
    package on Linux (embreex.libs/libembree4-*.so.4) and Windows
    (embreex.libs/embree4.dll), inside it on macOS (.dylibs)."""
    package = os.path.dirname(os.path.abspath(embreex.__file__))
    patterns = [os.path.join(package, "..", "embreex.libs", "*embree4*"),
                os.path.join(package, ".dylibs", "*embree4*"),
                os.path.join(package, "*embree4*")]
    for pattern in patterns:
        found = sorted(glob.glob(pattern))
        if found:
            return found[0]
    raise ImportError(f"Embree's library is not in the embreex installation at {package}")


_lib = ctypes.CDLL(_library_path())
_P = ctypes.c_size_t  # pointers and handles pass as integers


def _fn(name, result, *args):
    f = getattr(_lib, name)
    f.restype, f.argtypes = result, list(args)
    return f


_new_device = _fn("rtcNewDevice", _P, ctypes.c_char_p)
_device_error = _fn("rtcGetDeviceError", ctypes.c_int, _P)
_new_scene = _fn("rtcNewScene", _P, _P)
_release_scene = _fn("rtcReleaseScene", None, _P)
_commit_scene = _fn("rtcCommitScene", None, _P)
_new_geometry = _fn("rtcNewGeometry", _P, _P, ctypes.c_int)
_new_buffer = _fn("rtcSetNewGeometryBuffer", _P, _P, ctypes.c_int, ctypes.c_uint, ctypes.c_int,
                  _P, _P)
_commit_geometry = _fn("rtcCommitGeometry", None, _P)
_attach = _fn("rtcAttachGeometry", ctypes.c_uint, _P, _P)
_release_geometry = _fn("rtcReleaseGeometry", None, _P)
_instanced_scene = _fn("rtcSetGeometryInstancedScene", None, _P, _P)
_set_transform = _fn("rtcSetGeometryTransform", None, _P, ctypes.c_uint, ctypes.c_int, _P)
_INTERSECT = ctypes.cast(_lib.rtcIntersect1, ctypes.c_void_p).value
_OCCLUDED = ctypes.cast(_lib.rtcOccluded1, ctypes.c_void_p).value

_device = _new_device(None)


def _check(what: str) -> None:
    code = _device_error(_device)
    if code:
        raise RuntimeError(f"Embree failed to {what} (RTCError {code})")


class TriangleBVH:
    """A committed Embree scene of one triangle geometry: vertices (V, 3)
    and triangles (T, 3) indices; its primID is the row of `triangles`."""

    def __init__(self, vertices: np.ndarray, triangles: np.ndarray):
        self.handle = _new_scene(_device)
        if len(triangles):
            g = _new_geometry(_device, _TRIANGLE)
            v = np.ascontiguousarray(vertices, np.float32)
            i = np.ascontiguousarray(triangles, np.uint32)
            ctypes.memmove(_new_buffer(g, _VERTEX, 0, _FLOAT3, 12, len(v)), v.ctypes.data, v.nbytes)
            ctypes.memmove(_new_buffer(g, _INDEX, 0, _UINT3, 12, len(i)), i.ctypes.data, i.nbytes)
            _commit_geometry(g)
            _attach(self.handle, g)
            _release_geometry(g)
        _commit_scene(self.handle)
        _check("build a triangle scene")

    def __del__(self):
        if getattr(self, "handle", None):
            _release_scene(self.handle)


class InstanceBVH:
    """A committed Embree scene of instances: parts[k] = (TriangleBVH, 4x4
    object-to-world matrix); a hit's instID is k. Keeps its parts alive."""

    def __init__(self, parts: list):
        self.handle = _new_scene(_device)
        self.parts = [bvh for bvh, _ in parts]
        for bvh, matrix in parts:
            g = _new_geometry(_device, _INSTANCE)
            _instanced_scene(g, bvh.handle)
            xfm = np.ascontiguousarray(np.asarray(matrix, np.float32)[:3, :4].T)
            _set_transform(g, 0, _FLOAT3X4_COLUMN_MAJOR, xfm.ctypes.data)
            _commit_geometry(g)
            _attach(self.handle, g)
            _release_geometry(g)
        _commit_scene(self.handle)
        _check("build a scene of instances")

    def __len__(self) -> int:
        return len(self.parts)

    def __del__(self):
        if getattr(self, "handle", None):
            _release_scene(self.handle)


@intrinsic
def _call(typingctx, fn, scene, record):
    """fn(scene, record, NULL) for a C function at address fn (integers)."""
    sig = types.void(types.uintp, types.uintp, types.uintp)

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        ftype = ir.FunctionType(ir.VoidType(), [i64, i64, i64])
        f = builder.inttoptr(args[0], ftype.as_pointer())
        builder.call(f, [args[1], args[2], ir.Constant(i64, 0)])
        return context.get_dummy_value()
    return sig, codegen


def scratch() -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """A 96-byte ray-and-hit record aligned to 16 bytes, for one thread:
    (buffer kept alive, float32 view, uint32 view, address)."""
    buf = np.zeros(32, np.float32)
    start = (-buf.ctypes.data % 16) // 4
    f = buf[start:start + 24]
    return buf, f, f.view(np.uint32), f.ctypes.data


@inline
def _set_ray(f, u, o, d, tmax, k):
    f[0], f[1], f[2], f[3] = o[k, 0], o[k, 1], o[k, 2], 0.0
    f[4], f[5], f[6], f[7] = d[k, 0], d[k, 1], d[k, 2], 0.0
    f[8] = tmax[k]
    u[9], u[10], u[11] = INVALID, 0, 0


@jit
def occluded_loop(fn, scene, o, d, tmax, out, f, u, record):
    """out[k] = whether scene has a hit within (0, tmax[k]) on ray k."""
    for k in range(len(o)):
        _set_ray(f, u, o, d, tmax, k)
        _call(fn, scene, record)
        out[k] = not f[8] >= 0.0  # tfar = -inf when occluded


@jit
def intersect_loop(fn, scene, o, d, tmax, inst, prim, t, bu, bv, f, u, record):
    """The closest hit of each ray: instance (instID; -1: miss), primID,
    t and Embree's barycentrics u, v (hit = (1 - u - v) a + u b + v c)."""
    for k in range(len(o)):
        _set_ray(f, u, o, d, tmax, k)
        u[17], u[18], u[19] = INVALID, INVALID, INVALID
        _call(fn, scene, record)
        if u[18] != INVALID:
            inst[k], prim[k], t[k], bu[k], bv[k] = u[19], u[17], f[8], f[15], f[16]
        else:
            inst[k], prim[k], t[k], bu[k], bv[k] = -1, -1, np.inf, 0.0, 0.0


def occluded(bvh: InstanceBVH, o, d, tmax) -> np.ndarray:
    """Occlusion of rays (float32 contiguous o, d (N, 3), tmax (N,))."""
    out = np.zeros(len(o), np.bool_)
    if len(bvh) and len(o):
        _, f, u, record = scratch()
        occluded_loop(_OCCLUDED, bvh.handle, o, d, tmax, out, f, u, record)
    return out


def intersect(bvh: InstanceBVH, o, d, tmax):
    """Closest hits of rays: (instance (N,) int64, -1: miss; primID; t
    float64 (inf: miss); u, v float64)."""
    n = len(o)
    inst, prim = np.full(n, -1, np.int64), np.full(n, -1, np.int64)
    t, bu, bv = np.full(n, np.inf), np.zeros(n), np.zeros(n)
    if len(bvh) and n:
        _, f, u, record = scratch()
        intersect_loop(_INTERSECT, bvh.handle, o, d, tmax, inst, prim, t, bu, bv, f, u, record)
    return inst, prim, t, bu, bv
