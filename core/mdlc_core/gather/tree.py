"""Gather trees (Multidimensional Lightcuts 2006): one binary tree per group
of gather points (a pixel's eye samples), built in batch for a whole band.

Each group's tree is a kd-tree over 6-D keys (position, shading normal x
`scale`, the paper's scene diagonal / 8), split at the median of the
widest axis (gather/tree_kernel.py, compiled), so the tree is balanced.
Nodes are stored flat: group g owns nodes [g W, (g + 1) W) with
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
from ..scene import LUMINANCE
from .points import ShadingPoints
from .tree_kernel import EMPTY, build_nodes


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
    light_seed (groups,) the seed of the group's light representatives (that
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
    light_seed: np.ndarray
    width: int

    @property
    def groups(self) -> int:
        return len(self.roots)

    def group_of(self, node: np.ndarray) -> np.ndarray:
        return node // self.width

    @property
    def glossy(self) -> bool:
        return self.mirror_axis is not None


def build_gather_trees(points: ShadingPoints, group: np.ndarray, groups: int, scale: float,
                       seed: int = 0, representatives: int = 16) -> GatherTree:
    """Trees over `points` grouped by `group` (P,), ascending, values in
    [0, groups); scale (m) weighs normals against positions in the split key.
    Built by the compiled gather/tree_kernel.build_nodes."""
    p, lobes = len(points), points.lobes
    counts = np.bincount(group, minlength=groups).astype(np.int64)
    size = 1 << int(np.ceil(np.log2(max(1, counts.max(initial=1)))))
    width = 2 * size
    n = groups * width
    start = (np.cumsum(counts) - counts).astype(np.int64)
    key = np.ascontiguousarray(np.concatenate([points.position, points.normal * scale], axis=1),
                               np.float64)
    glossy = lobes == 3
    sets = max(1, representatives) if size > 1 else 1
    lo, hi = np.full((n, 3), np.inf), np.full((n, 3), -np.inf)
    strength, lum = np.zeros((n, lobes, 3)), np.zeros(n)
    count, surface = np.zeros(n, np.int64), np.zeros(n, np.int64)
    n_axis = np.zeros((n, 3))
    n_axis[:, 2] = 1.0
    n_half = np.full(n, EMPTY)
    phase_lo, phase_hi = np.full(n, np.inf), np.full(n, -1.0)
    rep = np.full((sets, n), -1, np.int64)
    left, right = np.full(n, -1, np.int64), np.full(n, -1, np.int64)
    roots = np.full(groups, -1, np.int64)
    g = n if glossy else 1  # rows of the glossy arrays (one unread row without)
    m_axis = np.zeros((g, 3))
    m_axis[:, 2] = 1.0
    m_half = np.full(g, EMPTY)
    a_lo, a_hi, c_min = np.full(g, np.inf), np.full(g, -np.inf), np.full(g, np.inf)
    if glossy:
        mirror = reflect(points.wo, points.normal)
        cos_o = np.einsum("pi,pi->p", points.normal, points.wo)
    else:
        mirror, cos_o = np.zeros((1, 3)), np.zeros(1)
    f64 = np.ascontiguousarray
    build_nodes(key, f64(points.position, np.float64), f64(points.normal, np.float64),
                f64(points.coefficient, np.float64), f64(points.volume, np.bool_),
                f64(points.phase_g, np.float64), f64(mirror, np.float64),
                f64(points.alpha, np.float64), f64(cos_o, np.float64), LUMINANCE, start, counts,
                size, int(seed) + 11, np.arange(p, dtype=np.int64), np.zeros((64, 3), np.int64),
                np.zeros(size, np.int64), np.zeros(width, np.int64), lo, hi, strength, lum,
                count, n_axis, n_half, m_axis, m_half, a_lo, a_hi, c_min, phase_lo, phase_hi,
                surface, rep, left, right, roots)
    return GatherTree(lo, hi, strength, lum, count, n_axis, n_half,
                      m_axis if glossy else None, m_half if glossy else None,
                      a_lo if glossy else None, a_hi if glossy else None,
                      c_min if glossy else None, phase_lo, phase_hi, surface, rep, left, right,
                      roots, points.light_seed[np.minimum(start, max(0, p - 1))], width)


def point_trees(points: ShadingPoints) -> GatherTree:
    """One single-leaf tree per gather point: the product-graph cut of these
    is the Lightcuts (2005) cut of each point."""
    return build_gather_trees(points, np.arange(len(points)), len(points), 0.0)
