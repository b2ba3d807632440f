"""Light trees (Lightcuts 2005): one binary tree per light kind over the
light points, stored as flat node arrays shared by all kinds.

Node i < M is light point i (a leaf); internal nodes follow. Every node
holds the summed RGB intensity of its lights, a bounding box of their
positions (DIRECTIONAL: of their unit directions), a cone bounding their
emission normals (ORIENTED; half-angle pi elsewhere), the largest emission
factor any of its lights reaches along its normal (ORIENTED spread), the
smallest falloff offset. Representatives are not part of the tree: a cut
draws a node's representative light in proportion to luminance as it
needs one, by a hashed walk of a few levels down the node's subtree and
one of the representatives cuts/arrays.light_nodes stores for the node
reached (cuts/refine.py, Stochastic Lightcuts, Yuksel 2019), so that
every pixel has its own and their errors are noise rather than an offset
that all pixels share.

Two builders, measured in tools/bench_lightcuts.py:
- "agglomerative": parallel locally-ordered clustering (Walter et al. 2008,
  Meister and Bittner 2018): clusters in Morton order, each one's nearest
  neighbour under the Lightcuts metric I (diag^2 + c^2 (1 - cos half)^2)
  within a window; mutual nearest neighbours merge, in rounds.
- "morton": adjacent pairs of the Morton order, level by level; a balanced
  tree built in a few array passes, with looser clusters.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scene import LUMINANCE
from .points import DIRECTIONAL, KINDS, OMNI, ORIENTED, LightPoints

WINDOW = 8  # agglomerative: neighbours searched on each side in Morton order


@dataclass
class LightTree:
    """Flat node arrays (N nodes, M = number of light points leaves first).

    lo, hi (N, 3) box; intensity (N, 3) summed RGB; lum (N,) its luminance;
    axis (N, 3), half (N,) emission cone (radians, pi = every direction;
    for OMNI nodes the cone of their phase lobes' axes, pi with isotropic
    points); emit_max (N,) bound on the emission factor along the axis (1
    without spread; OMNI: the largest phase |g|, 0 for isotropic points)
    and phase_lo (N,) the smallest phase |g| of OMNI nodes; falloff_min, clamp_min (N,) m^2, the smallest falloff offset and
    d^2 clamp of its lights; kind (N,); left, right (N,) children or -1;
    roots: one node
    per kind (and, for light points that exist at one time instant only, per
    kind and instant) present; root_time (roots,) that instant, -1 for the
    trees of light points that always exist.
    """
    lo: np.ndarray
    hi: np.ndarray
    intensity: np.ndarray
    lum: np.ndarray
    axis: np.ndarray
    half: np.ndarray
    emit_max: np.ndarray
    falloff_min: np.ndarray
    clamp_min: np.ndarray
    kind: np.ndarray
    left: np.ndarray
    right: np.ndarray
    roots: np.ndarray
    root_time: np.ndarray
    phase_lo: np.ndarray

    def __len__(self) -> int:
        return len(self.lum)


def _expand_bits(v: np.ndarray) -> np.ndarray:
    """Spread the low 21 bits of v so two zero bits follow each one."""
    v = v.astype(np.uint64) & np.uint64(0x1FFFFF)
    for shift, mask in ((32, 0x1F00000000FFFF), (16, 0x1F0000FF0000FF), (8, 0x100F00F00F00F00F),
                        (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)):
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v


def morton_order(points: np.ndarray) -> np.ndarray:
    """Indices sorting points (N, 3) along a 63-bit Morton curve of their box."""
    if len(points) == 0:
        return np.zeros(0, np.int64)
    lo, hi = points.min(axis=0), points.max(axis=0)
    q = ((points - lo) / np.maximum(hi - lo, 1e-30) * 2097151.0).astype(np.uint64)
    code = (_expand_bits(q[:, 0]) << np.uint64(2)) | (_expand_bits(q[:, 1]) << np.uint64(1)) \
        | _expand_bits(q[:, 2])
    return np.argsort(code, kind="stable")


def merge_cones(a1, h1, a2, h2):
    """Smallest cone (axis, half-angle) around the union of two cones, per row."""
    cos_t = np.clip(np.einsum("...i,...i->...", a1, a2), -1.0, 1.0)
    theta = np.arccos(cos_t)
    first = theta + h2 <= h1
    second = (theta + h1 <= h2) & ~first
    half = np.minimum(0.5 * (h1 + h2 + theta), np.pi)
    # Rotate a1 towards a2 by (half - h1), in the plane of the two axes.
    perp = a2 - a1 * cos_t[..., None]
    pn = np.linalg.norm(perp, axis=-1, keepdims=True)
    rot = (half - h1)[..., None]
    axis = a1 * np.cos(rot) + perp / np.maximum(pn, 1e-30) * np.sin(rot)
    axis = np.where((pn > 1e-12) & (half < np.pi)[..., None], axis, a1)
    axis /= np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), 1e-30)
    axis = np.where(first[..., None], a1, np.where(second[..., None], a2, axis))
    half = np.where(first, h1, np.where(second, h2, half))
    return axis, half


def _metric(lum, lo, hi, half, c2):
    """Lightcuts' cluster cost I (diag^2 + c^2 (1 - cos half)^2)."""
    d = hi - lo
    return lum * (np.einsum("...i,...i->...", d, d) + c2 * (1.0 - np.cos(half)) ** 2)


class _Builder:
    """Growing node arrays; leaves first."""

    def __init__(self, lights: LightPoints, capacity: int):
        m = len(lights)
        self.n = m
        directional = lights.kind == DIRECTIONAL
        self.lo = np.zeros((capacity, 3))
        self.hi = np.zeros((capacity, 3))
        self.lo[:m] = self.hi[:m] = lights.position
        self.intensity = np.zeros((capacity, 3))
        self.intensity[:m] = lights.intensity
        self.lum = np.zeros(capacity)
        self.lum[:m] = lights.intensity @ LUMINANCE
        oriented = lights.kind == ORIENTED
        lobe = (lights.kind == OMNI) & (lights.phase_g > 0)  # volume VPLs' phase lobes
        self.axis = np.zeros((capacity, 3))
        self.axis[:m] = np.where((oriented | lobe)[:, None], lights.normal, [0.0, 0.0, 1.0])
        self.half = np.full(capacity, np.pi)
        self.half[:m] = np.where(oriented | lobe, 0.0, np.pi)
        self.emit_max = np.ones(capacity)
        spread = np.isfinite(lights.spread_tan)
        self.emit_max[:m] = np.where(spread, np.where(spread, lights.spread_tan, 0.0)
                                     * lights.spread_norm, 1.0)
        omni = lights.kind == OMNI
        self.emit_max[:m] = np.where(omni, lights.phase_g, self.emit_max[:m])
        self.phase_lo = np.zeros(capacity)
        self.phase_lo[:m] = np.where(omni, lights.phase_g, 0.0)
        self.falloff_min = np.zeros(capacity)
        self.falloff_min[:m] = np.where(directional, 0.0, lights.falloff_offset)
        self.clamp_min = np.zeros(capacity)
        self.clamp_min[:m] = np.where(directional, 0.0, lights.min_distance2)
        self.kind = np.zeros(capacity, np.int8)
        self.kind[:m] = lights.kind
        self.left = np.full(capacity, -1, np.int64)
        self.right = np.full(capacity, -1, np.int64)

    def merge(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """New parents of node pairs (a[k], b[k]); returns their indices."""
        k = len(a)
        idx = np.arange(self.n, self.n + k)
        self.n += k
        self.lo[idx] = np.minimum(self.lo[a], self.lo[b])
        self.hi[idx] = np.maximum(self.hi[a], self.hi[b])
        self.intensity[idx] = self.intensity[a] + self.intensity[b]
        self.lum[idx] = self.lum[a] + self.lum[b]
        self.axis[idx], self.half[idx] = merge_cones(self.axis[a], self.half[a],
                                                     self.axis[b], self.half[b])
        self.emit_max[idx] = np.maximum(self.emit_max[a], self.emit_max[b])
        self.phase_lo[idx] = np.minimum(self.phase_lo[a], self.phase_lo[b])
        self.falloff_min[idx] = np.minimum(self.falloff_min[a], self.falloff_min[b])
        self.clamp_min[idx] = np.minimum(self.clamp_min[a], self.clamp_min[b])
        self.kind[idx] = self.kind[a]
        self.left[idx], self.right[idx] = a, b
        return idx

    def finish(self, roots: list[int], root_time: list[int]) -> LightTree:
        n = self.n
        return LightTree(self.lo[:n], self.hi[:n], self.intensity[:n], self.lum[:n],
                         self.axis[:n], self.half[:n], self.emit_max[:n], self.falloff_min[:n],
                         self.clamp_min[:n], self.kind[:n], self.left[:n], self.right[:n],
                         np.array(roots, np.int64), np.array(root_time, np.int32),
                         self.phase_lo[:n])


def _build_morton(b: _Builder, nodes: np.ndarray, c2: float) -> int:
    """Pair neighbours of the Morton order level by level; returns the root."""
    while len(nodes) > 1:
        pairs = len(nodes) // 2
        parents = b.merge(nodes[0:2 * pairs:2], nodes[1:2 * pairs:2])
        nodes = np.concatenate([parents, nodes[2 * pairs:]])
    return int(nodes[0])


def _build_agglomerative(b: _Builder, nodes: np.ndarray, c2: float) -> int:
    """Parallel locally-ordered clustering; returns the root."""
    while len(nodes) > 1:
        n = len(nodes)
        r = min(WINDOW, n - 1)
        off = np.arange(1, r + 1)
        i = np.arange(n)[:, None]
        j = i + off[None, :]  # forward neighbours; backward ones are their transposes
        valid = j < n
        jj = np.minimum(j, n - 1)
        a, c = nodes[i], nodes[jj]
        cost = _metric(b.lum[a] + b.lum[c], np.minimum(b.lo[a], b.lo[c]),
                       np.maximum(b.hi[a], b.hi[c]),
                       merge_cones(b.axis[a], b.half[a], b.axis[c], b.half[c])[1], c2)
        cost = np.where(valid, cost, np.inf)
        # Best partner of each cluster over both sides of the window.
        best_fwd = cost.min(axis=1)
        arg_fwd = i[:, 0] + 1 + cost.argmin(axis=1)
        best = best_fwd.copy()
        partner = arg_fwd.copy()
        for k in range(r):  # backward: cluster j's cost to j - k - 1
            src = np.arange(n - k - 1)
            cst = cost[src, k]
            dst = src + k + 1
            better = cst < best[dst]
            best[dst[better]] = cst[better]
            partner[dst[better]] = src[better]
        mutual = (partner[partner] == np.arange(n)) & (np.arange(n) < partner)
        first = np.nonzero(mutual)[0]
        if len(first) == 0:  # ties can leave no mutual pair: merge the cheapest
            first = np.array([int(np.argmin(best))])
            second = partner[first]
            first, second = np.minimum(first, second), np.maximum(first, second)
        else:
            second = partner[first]
        parents = b.merge(nodes[first], nodes[second])
        keep = np.ones(n, bool)
        keep[second] = False
        nodes = nodes.copy()
        nodes[first] = parents  # the parent takes the first one's place in the order
        nodes = nodes[keep]
    return int(nodes[0])


BUILDERS = {"agglomerative": _build_agglomerative, "morton": _build_morton}


def build_light_tree(lights: LightPoints, builder: str = "agglomerative") -> LightTree:
    """One tree per light kind over every light point with positive luminance
    (the others can never contribute and stay out of every cut), and one
    per kind and time instant over the points that exist at one instant."""
    m = len(lights)
    b = _Builder(lights, max(1, 2 * m))
    roots, root_time = [], []
    build = BUILDERS[builder]
    for time in np.unique(np.append(lights.time, -1)):
        for kind in KINDS:
            members = np.nonzero((lights.kind == kind) & (b.lum[:m] > 0)
                                 & (lights.time == time))[0]
            if len(members) == 0:
                continue
            members = members[morton_order(lights.position[members])]
            extent = lights.position[members].max(0) - lights.position[members].min(0)
            c2 = float(extent @ extent) if kind == ORIENTED else 0.0
            roots.append(build(b, members, c2))
            root_time.append(int(time))
    return b.finish(roots, root_time)
