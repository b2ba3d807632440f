"""Deterministic point sets on the unit square, disk, sphere and cone, the
maps from the unit square to directions, and orthonormal frames to place
them about an axis.

Every set is reproducible from (count, seed): re-rendering a frame gives the
same image, and a scene change moves points only where its data changed.
"""
from __future__ import annotations

import math

import numpy as np

from .jit import inline, jit

_GOLDEN = (1.0 + 5.0 ** 0.5) / 2.0
_M1, _M2 = np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
_M0, _M3 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xD6E8FEB86659FD93)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)


@inline
def hash_uniform(seed, a, b, c):
    """A uniform number in [0, 1) from four integers (compiled code):
    splitmix64's finaliser of their mix, in unsigned 64-bit arithmetic
    (wrapping); the same on every machine and in every process."""
    x = np.uint64(seed) * _M0 + np.uint64(a) * _M1 + np.uint64(b) * _M2 + np.uint64(c) * _M3
    x = (x ^ (x >> _S30)) * _M1
    x = (x ^ (x >> _S27)) * _M2
    x = x ^ (x >> _S31)
    return float(x >> _S11) * (1.0 / 9007199254740992.0)


def rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(np.uint64(seed) & np.uint64(0xFFFFFFFF))


def stratified_square(count: int, seed: int) -> np.ndarray:
    """`count` points in [0, 1)^2: jittered on a near-square grid (n x m >=
    count strata, the first `count` in a shuffled order). Shape (count, 2)."""
    nx = max(1, int(np.ceil(np.sqrt(count))))
    ny = max(1, int(np.ceil(count / nx)))
    g = rng(seed)
    cells = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij"), -1).reshape(-1, 2)
    if len(cells) > count:
        cells = cells[np.sort(g.permutation(len(cells))[:count])]
    jitter = g.random((count, 2))
    return (cells + jitter) / np.array([nx, ny], np.float64)


def concentric_disk(u: np.ndarray) -> np.ndarray:
    """Shirley-Chiu map from [0,1)^2 to the unit disk (area preserving)."""
    a = 2.0 * u - 1.0
    x, y = a[:, 0], a[:, 1]
    big_x = np.abs(x) > np.abs(y)
    r = np.where(big_x, x, y)
    safe_x = np.where(x == 0, 1.0, x)
    safe_y = np.where(y == 0, 1.0, y)
    phi = np.where(big_x, (np.pi / 4) * (y / safe_x), (np.pi / 2) - (np.pi / 4) * (x / safe_y))
    r = np.where((x == 0) & (y == 0), 0.0, r)
    return np.stack([r * np.cos(phi), r * np.sin(phi)], axis=1)


def regular_polygon(u: np.ndarray, blades: int, rotation: float) -> np.ndarray:
    """Uniform points (N, 2) in the regular polygon with `blades` corners on
    the unit circle, the first at angle `rotation`: pick a triangle (centre
    and one edge) by u[:, 0], then a uniform point in it."""
    k = np.minimum((u[:, 0] * blades).astype(np.int64), blades - 1)
    v = u[:, 0] * blades - k  # the rest of u0, uniform in [0, 1)
    a0 = rotation + 2.0 * np.pi * k / blades
    a1 = a0 + 2.0 * np.pi / blades
    s = np.sqrt(u[:, 1])  # uniform in the triangle (0, c0, c1)
    c0 = np.stack([np.cos(a0), np.sin(a0)], axis=1)
    c1 = np.stack([np.cos(a1), np.sin(a1)], axis=1)
    return s[:, None] * ((1.0 - v)[:, None] * c0 + v[:, None] * c1)


def fibonacci_sphere(count: int, seed: int) -> np.ndarray:
    """`count` near-uniform unit vectors (spherical Fibonacci lattice with a
    seeded rotation). Shape (count, 3)."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = 2.0 * np.pi * (i / _GOLDEN + rng(seed).random())
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def radical_inverse(i: np.ndarray) -> np.ndarray:
    """Base-2 radical inverse (van der Corput) of non-negative integers."""
    i = np.asarray(i, np.uint64)
    out = np.zeros(i.shape)
    scale = 0.5
    while np.any(i):
        out += (i & np.uint64(1)) * scale
        i = i >> np.uint64(1)
        scale *= 0.5
    return out


def sobol_02(count: int) -> tuple[np.ndarray, np.ndarray]:
    """The first `count` points of the first two Sobol' dimensions (van der
    Corput, and the Pascal-matrix dimension) as 32-bit integers (x, y),
    each of shape (count,): a (0, 2)-sequence in base 2, so every prefix of
    2^m points has exactly one point in each 2^-m strip along either axis
    and in each elementary box of area 2^-m. XOR-ing the bits with any mask
    (random digit scrambling) keeps that."""
    i = np.arange(count, dtype=np.uint64)
    x = np.zeros(count, np.uint64)
    y = np.zeros(count, np.uint64)
    v = np.uint64(1 << 31)
    for bit in range(max(1, int(count - 1).bit_length())):
        on = ((i >> np.uint64(bit)) & np.uint64(1)).astype(bool)
        x[on] ^= np.uint64(1 << (31 - bit))
        y[on] ^= v
        v = v ^ (v >> np.uint64(1))
    return x, y


def projected_disk_ball(count: int, seed: int) -> np.ndarray:
    """`count` points in the unit ball whose projection onto *any* plane is
    uniform over the unit disk: radial density 1 / sqrt(1 - r^2) (with
    r = sin t, t has density sin^2 t on [0, pi/2]). Directions follow the
    Fibonacci sphere (z = 1 - 2 i / n, azimuth i / golden ratio), radii the
    base-2 radical inverse of i, with a seeded rotation: a well-spread 3-D set
    (the golden ratio again would correlate radius with azimuth). Shape (count, 3)."""
    dirs = fibonacci_sphere(count, seed)
    t_table = np.linspace(0.0, np.pi / 2, 2049)
    cdf = (2.0 * t_table - np.sin(2.0 * t_table)) / np.pi
    u = (radical_inverse(np.arange(count)) + rng(seed + 1).random()) % 1.0
    return dirs * np.sin(np.interp(u, cdf, t_table))[:, None]


def uniform_cone(count: int, cos_max: float, seed: int) -> np.ndarray:
    """`count` directions uniformly (by solid angle, stratified) inside the cone
    around +Z with half-angle acos(cos_max). Shape (count, 3)."""
    u = stratified_square(count, seed)
    d = concentric_disk(u)
    r2 = np.sum(d * d, axis=1)
    cos_t = 1.0 - r2 * (1.0 - cos_max)
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t * cos_t))
    rr = np.sqrt(np.where(r2 > 0, r2, 1.0))
    return np.stack([d[:, 0] / rr * sin_t, d[:, 1] / rr * sin_t, cos_t], axis=1)


def cone_directions(u: np.ndarray, cos_max) -> np.ndarray:
    """Directions (N, 3) uniform by solid angle in the cone around +Z with
    half-angle acos(cos_max) (scalar or (N,); -1 is the whole sphere), from
    points u (N, 2) of the unit square."""
    z = 1.0 - u[:, 0] * (1.0 - cos_max)
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = 2.0 * np.pi * u[:, 1]
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)


def cosine_hemisphere(u: np.ndarray) -> np.ndarray:
    """Cosine-distributed directions (N, 3) about +Z from points u (N, 2)."""
    r = np.sqrt(u[:, 0])
    phi = 2.0 * np.pi * u[:, 1]
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(0.0, 1.0 - u[:, 0]))], 1)


@jit
def _to_frames(local, axis, out):
    """out[i] = local[i] in the frame (t1, t2, axis[i]): t1 = axis x h
    normalised, h the unit x (unit y where |axis_x| >= 0.9), t2 = axis x t1."""
    for i in range(len(local)):
        ax, ay, az = axis[i, 0], axis[i, 1], axis[i, 2]
        first = abs(ax) < 0.9
        hx, hy = (1.0, 0.0) if first else (0.0, 1.0)
        tx, ty, tz = -az * hy, az * hx, ax * hy - ay * hx  # axis x helper
        inv = 1.0 / max(math.sqrt(tx * tx + ty * ty + tz * tz), 1e-30)
        tx, ty, tz = tx * inv, ty * inv, tz * inv
        sx, sy, sz = ay * tz - az * ty, az * tx - ax * tz, ax * ty - ay * tx  # axis x t1
        x, y, z = local[i, 0], local[i, 1], local[i, 2]
        out[i, 0] = x * tx + y * sx + z * ax
        out[i, 1] = x * ty + y * sy + z * ay
        out[i, 2] = x * tz + y * sz + z * az


def to_frames(local: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Vectors local (N, 3), given with z along each unit axis (N, 3), in
    world coordinates (the frames of `frames`; compiled)."""
    local = np.ascontiguousarray(local, np.float64)
    axis = np.ascontiguousarray(np.broadcast_to(axis, local.shape), np.float64)
    out = np.empty_like(local)
    _to_frames(local, axis, out)
    return out


def frames(axis: np.ndarray) -> np.ndarray:
    """Orthonormal frames (N, 3, 3) whose rows are (t1, t2, axis) for unit
    axes (N, 3): the images of the unit x, y and z under to_frames."""
    axis = np.asarray(axis, np.float64)
    return np.stack([to_frames(np.broadcast_to(e, axis.shape), axis) for e in np.eye(3)], axis=1)


def stable_seed(*parts) -> int:
    """A 32-bit seed from strings and numbers, stable across processes
    (Python's hash() is salted per process)."""
    h = 2166136261
    for p in parts:
        for byte in str(p).encode():
            h = ((h ^ byte) * 16777619) & 0xFFFFFFFF
    return h
