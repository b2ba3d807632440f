"""Gather trees (Multidimensional Lightcuts 2006): one binary tree per group
of gather points (a pixel's eye samples), built in batch for a whole band.

Each group's tree is a kd-tree over 6-D keys (position, shading normal x
`scale`, the paper's scene diagonal / 8), split at the median of the
widest axis, so the tree is balanced and built in log2(samples) vectorised
passes. Nodes are stored flat: group g owns nodes [g W, (g + 1) W) with
W = 2 S (S = the largest group padded to a power of two), in heap layout
(local node 1 is the root, i has children 2i and 2i + 1, S + k is the k-th
leaf slot). Empty slots pad the groups; `left`/`right` skip the nodes
they leave with one child, so every node with children has two non-empty
ones, and a node holding one gather point is a leaf.

Every node holds what the pair bounds need: the box of its positions, a
cone of its shading normals, its summed strength (the lobe coefficients of
its gather points, S_j x material weight, (L, 3) per node), and for glossy
points a cone of mirror directions, the range of GGX alpha and the smallest
n . wo; for volume points (ShadingPoints.volume) the range of their
anisotropy, their phase axes in the normal cone (isotropic ones have
none) and no part in the glossy cones. It has R representatives, independent draws among its gather
points in proportion to luminance of strength (a child keeps its
parent's with probability strength_child / strength_parent): a pair of the
product graph picks one set by its light representative, so the pairs of a
gather cluster with different light clusters test visibility from
different gather points instead of sharing one point's shadows.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bsdf.microfacet import reflect
from ..lights.tree import merge_cones
from ..sampling import rng
from ..scene import LUMINANCE
from .points import ShadingPoints

EMPTY = -1.0  # cone half-angle of an empty node


@dataclass
class GatherTree:
    """Flat node arrays over the groups' trees (N = groups x width nodes).

    lo, hi (N, 3) position box (m); strength (N, L, 3); lum (N,) its
    luminance summed over lobes; count (N,) gather points; normal_axis (N,
    3), normal_half (N,) radians; for glossy points (L = 3) mirror_axis,
    mirror_half, alpha_lo, alpha_hi, cos_o_min (N,), else None; phase_lo,
    phase_hi (N,) the range of the volume points' |anisotropy| (-1: none);
    surface (N,) surface points (not volume); rep (R, N) representative gather points (indices into the
    ShadingPoints, -1 empty); left, right (N,) children or -1; roots
    (groups,) root node per group (-1 for a group without gather points);
    rep_set (groups,) the light tree's representative set of the group (that
    of its first gather point).
    """
    lo: np.ndarray
    hi: np.ndarray
    strength: np.ndarray
    lum: np.ndarray
    count: np.ndarray
    normal_axis: np.ndarray
    normal_half: np.ndarray
    mirror_axis: np.ndarray | None
    mirror_half: np.ndarray | None
    alpha_lo: np.ndarray | None
    alpha_hi: np.ndarray | None
    cos_o_min: np.ndarray | None
    phase_lo: np.ndarray
    phase_hi: np.ndarray
    surface: np.ndarray
    rep: np.ndarray
    left: np.ndarray
    right: np.ndarray
    roots: np.ndarray
    rep_set: np.ndarray
    width: int

    @property
    def groups(self) -> int:
        return len(self.roots)

    def group_of(self, node: np.ndarray) -> np.ndarray:
        return node // self.width

    @property
    def glossy(self) -> bool:
        return self.mirror_axis is not None


def _kd_order(slots: np.ndarray, key: np.ndarray) -> np.ndarray:
    """Reorder each row of slots (G, S) (indices into key, -1 empty) so that
    halving it recursively splits at the median of the widest key axis."""
    groups, size = slots.shape
    seg = size
    order = slots
    while seg > 1:
        o = order.reshape(groups, -1, seg)
        valid = o >= 0
        k = key[np.maximum(o, 0)]  # (G, parts, seg, 6)
        lo = np.where(valid[..., None], k, np.inf).min(axis=2)
        hi = np.where(valid[..., None], k, -np.inf).max(axis=2)
        extent = np.where(hi >= lo, hi - lo, 0.0)
        axis = extent.argmax(axis=-1)
        value = np.take_along_axis(k, axis[:, :, None, None], axis=3)[..., 0]
        value = np.where(valid, value, np.inf)  # empty slots sort last
        perm = np.argsort(value, axis=2, kind="stable")
        order = np.take_along_axis(o, perm, axis=2).reshape(groups, size)
        seg //= 2
    return order


def build_gather_trees(points: ShadingPoints, group: np.ndarray, groups: int, scale: float,
                       seed: int = 0, representatives: int = 16) -> GatherTree:
    """Trees over `points` grouped by `group` (P,), ascending, values in
    [0, groups); scale (m) weighs normals against positions in the split key."""
    p, lobes = len(points), points.lobes
    counts = np.bincount(group, minlength=groups)
    size = 1 << int(np.ceil(np.log2(max(1, counts.max(initial=1)))))
    width = 2 * size
    start = np.cumsum(counts) - counts
    slots = np.full((groups, size), -1, np.int64)
    slots[group, np.arange(p) - start[group]] = np.arange(p)
    key = np.concatenate([points.position, points.normal * scale], axis=1)
    order = _kd_order(slots, key)

    glossy = lobes == 3
    n = groups * width
    lo = np.full((groups, width, 3), np.inf)
    hi = np.full((groups, width, 3), -np.inf)
    strength = np.zeros((groups, width, lobes, 3))
    count = np.zeros((groups, width), np.int64)
    n_axis = np.zeros((groups, width, 3))
    n_axis[..., 2] = 1.0
    n_half = np.full((groups, width), EMPTY)
    sets = max(1, representatives) if size > 1 else 1
    rep = np.full((sets, groups, width), -1, np.int64)
    leaf = slice(size, width)
    valid = order >= 0
    j = np.maximum(order, 0)
    lo[:, leaf] = np.where(valid[..., None], points.position[j], np.inf)
    hi[:, leaf] = np.where(valid[..., None], points.position[j], -np.inf)
    strength[:, leaf] = np.where(valid[..., None, None], points.coefficient[j], 0.0)
    count[:, leaf] = valid
    volume = valid & points.volume[j]
    surface = (valid & ~volume).astype(np.int64)
    p_lo = np.where(volume, points.phase_g[j], np.inf)
    p_hi = np.where(volume, points.phase_g[j], -1.0)
    axis = valid & (~volume | (points.phase_g[j] > 0))  # isotropic points have no axis
    n_axis[:, leaf] = np.where(axis[..., None], points.normal[j], n_axis[:, leaf])
    n_half[:, leaf] = np.where(axis, 0.0, EMPTY)
    rep[:, :, leaf] = order
    phase_lo = np.full((groups, width), np.inf)
    phase_hi = np.full((groups, width), -1.0)
    n_surface = np.zeros((groups, width), np.int64)
    phase_lo[:, leaf], phase_hi[:, leaf], n_surface[:, leaf] = p_lo, p_hi, surface
    if glossy:
        m_axis = n_axis.copy()
        m_half = n_half.copy()
        a_lo = np.full((groups, width), np.inf)
        a_hi = np.full((groups, width), -np.inf)
        c_min = np.full((groups, width), np.inf)
        mirror = reflect(points.wo, points.normal)
        cos_o = np.einsum("pi,pi->p", points.normal, points.wo)
        shiny = surface > 0  # volume points have no glossy lobe
        m_axis[:, leaf] = np.where(shiny[..., None], mirror[j], m_axis[:, leaf])
        m_half[:, leaf] = np.where(shiny, 0.0, EMPTY)
        a_lo[:, leaf] = np.where(shiny, points.alpha[j], np.inf)
        a_hi[:, leaf] = np.where(shiny, points.alpha[j], -np.inf)
        c_min[:, leaf] = np.where(shiny, cos_o[j], np.inf)
    lum = strength.sum(axis=2) @ LUMINANCE
    gen = rng(seed + 11)

    def merged_cone(axis, half, a, b):
        ax, hf = merge_cones(axis[:, a], np.maximum(half[:, a], 0.0),
                             axis[:, b], np.maximum(half[:, b], 0.0))
        ea, eb = half[:, a] < 0, half[:, b] < 0
        ax = np.where(ea[..., None], axis[:, b], np.where(eb[..., None], axis[:, a], ax))
        hf = np.where(ea, half[:, b], np.where(eb, half[:, a], hf))
        return ax, hf

    level = size // 2
    while level >= 1:  # nodes [level, 2 level) from children [2 level, 4 level)
        i = np.arange(level, 2 * level)
        a, b = 2 * i, 2 * i + 1
        lo[:, i] = np.minimum(lo[:, a], lo[:, b])
        hi[:, i] = np.maximum(hi[:, a], hi[:, b])
        strength[:, i] = strength[:, a] + strength[:, b]
        lum[:, i] = lum[:, a] + lum[:, b]
        count[:, i] = count[:, a] + count[:, b]
        phase_lo[:, i] = np.minimum(phase_lo[:, a], phase_lo[:, b])
        phase_hi[:, i] = np.maximum(phase_hi[:, a], phase_hi[:, b])
        n_surface[:, i] = n_surface[:, a] + n_surface[:, b]
        n_axis[:, i], n_half[:, i] = merged_cone(n_axis, n_half, a, b)
        if glossy:
            m_axis[:, i], m_half[:, i] = merged_cone(m_axis, m_half, a, b)
            a_lo[:, i] = np.minimum(a_lo[:, a], a_lo[:, b])
            a_hi[:, i] = np.maximum(a_hi[:, a], a_hi[:, b])
            c_min[:, i] = np.minimum(c_min[:, a], c_min[:, b])
        share = np.where(lum[:, i] > 0, lum[:, a] / np.maximum(lum[:, i], 1e-300),
                         count[:, a] / np.maximum(count[:, i], 1))
        pick = gen.random((sets,) + share.shape) < share
        rep[:, :, i] = np.where(pick, rep[:, :, a], rep[:, :, b])
        level //= 2

    # Effective nodes: a node with one non-empty child stands for that child.
    base = np.arange(groups)[:, None] * width
    eff = np.full((groups, width), -1, np.int64)
    eff[:, leaf] = np.where(valid, base + np.arange(size, width), -1)
    left = np.full((groups, width), -1, np.int64)
    right = np.full((groups, width), -1, np.int64)
    level = size // 2
    while level >= 1:
        i = np.arange(level, 2 * level)
        ea, eb = eff[:, 2 * i], eff[:, 2 * i + 1]
        both = (ea >= 0) & (eb >= 0)
        eff[:, i] = np.where(both, base + i, np.maximum(ea, eb))
        left[:, i] = np.where(both, ea, -1)
        right[:, i] = np.where(both, eb, -1)
        level //= 2
    roots = eff[:, 1].copy()
    empty = count == 0
    lo[empty] = hi[empty] = 0.0  # never referenced; finite for the bound arrays

    def flat(x):
        return None if x is None else x.reshape((n,) + x.shape[2:])

    return GatherTree(flat(lo), flat(hi), flat(strength), flat(lum), flat(count), flat(n_axis),
                      flat(n_half), flat(m_axis) if glossy else None,
                      flat(m_half) if glossy else None, flat(a_lo) if glossy else None,
                      flat(a_hi) if glossy else None, flat(c_min) if glossy else None,
                      flat(phase_lo), flat(phase_hi), flat(n_surface), rep.reshape(sets, n), flat(left), flat(right), roots,
                      points.rep_set[np.minimum(start, max(0, p - 1))], width)


def point_trees(points: ShadingPoints) -> GatherTree:
    """One single-leaf tree per gather point: the product-graph cut of these
    is the Lightcuts (2005) cut of each point."""
    return build_gather_trees(points, np.arange(len(points)), len(points), 0.0)
