"""Conservative upper bounds of a light-tree node's contribution to a gather
point (Lightcuts 2005, section 4.1): I_C * M_ub * G_ub with V_ub = 1
(NodeBounds), and of a gather-tree node's with a light-tree node's, the
pairs of the product graph (PairBounds).

Every bound holds for every light position in the node's box and every
emission normal in its cone, so a cluster can never hide more light than
its bound; core/tests/test_lightcuts.py checks this against brute force.

Angles are bounded with boxes: the largest cosine between a unit axis and
any vector in a box is found by expressing the box in a frame whose z is
the axis (the box's bounding box in that frame, from its centre and half
extents): with z_max its largest z and x_min^2, y_min^2 the smallest squares
over it, cos <= z_max / sqrt(x_min^2 + y_min^2 + z_max^2), or 0 if z_max <= 0.
"""
from __future__ import annotations

import numpy as np

from ..bsdf.microfacet import max_d, max_k
from ..gather.tree import GatherTree
from ..lights.points import DIRECTIONAL, ORIENTED
from ..lights.tree import LightTree
from ..sampling import frames
from ..scene import LUMINANCE

_BIG = 1e30  # stands for an unbounded factor (a gather point inside a light box)


def max_cosine(frame: np.ndarray, centre: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Upper bound (P,) of max(0, cos) between frame[:, 2] and any vector in
    the box centre +- half (P, 3), from the origin."""
    c = np.einsum("pij,pj->pi", frame, centre)
    h = np.einsum("pij,pj->pi", np.abs(frame), half)
    z = c[:, 2] + h[:, 2]
    xy = np.maximum(np.abs(c[:, :2]) - h[:, :2], 0.0)
    r2 = np.einsum("pi,pi->p", xy, xy)
    return np.where(z > 0, z / np.sqrt(np.maximum(r2 + z * z, 1e-300)), 0.0)


def widen(cos_ub: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Bound of max(0, cos) once the angle bounded by cos_ub may shrink by
    up to `half` (P,) radians (an axis anywhere in a cone of that half-angle)."""
    if not np.any(half > 0):
        return cos_ub
    theta = np.arccos(np.clip(cos_ub, -1.0, 1.0)) - half
    wide = np.where(theta <= 0, 1.0, np.where(theta < 0.5 * np.pi,
                                              np.cos(np.minimum(theta, 0.5 * np.pi)), 0.0))
    return np.where(half > 0, wide, cos_ub)


class NodeBounds:
    """Per-node constants of a LightTree for bounding: box centre, half
    extents and diagonal, emission-cone frames."""

    def __init__(self, tree: LightTree):
        self.tree = tree
        self.centre = 0.5 * (tree.lo + tree.hi)
        self.half_extent = 0.5 * (tree.hi - tree.lo)
        self.diagonal = 2.0 * np.linalg.norm(self.half_extent, axis=1)
        self.cone_frame = frames(tree.axis)

    def terms(self, centre: np.ndarray, half: np.ndarray,
              cones: list[tuple[np.ndarray, np.ndarray]], node: np.ndarray):
        """Bounds over every pair of a gather cluster and a light node, for
        gather boxes centre +- half (P, 3) (zero half for single points)
        against nodes (P,). The vectors from gather points to lights lie in
        the Minkowski box (light box - gather box). Returns G_ub (P,), the
        bound of G (1 / (d^2 + falloff) clamped as the lights clamp it,
        times the emitter's cosine and spread for ORIENTED, 1 for
        DIRECTIONAL), and for each gather-side cone (frame (P, 3, 3) whose z
        is the cone axis, half-angle (P,) radians) the bound of
        max(0, cos(a, w)) over axes a in the cone and directions w to the
        lights."""
        t = self.tree
        kind = t.kind[node]
        directional = kind == DIRECTIONAL
        # DIRECTIONAL: the box of directions itself, wherever the gather point is.
        rel = np.where(directional[:, None], self.centre[node], self.centre[node] - centre)
        box = self.half_extent[node] + np.where(directional[:, None], 0.0, half)
        cosines = [widen(max_cosine(f, rel, box), h) for f, h in cones]
        g = np.ones(len(node))
        positional = ~directional
        if positional.any():
            gap = np.maximum(np.abs(rel) - box, 0.0)
            d2 = np.maximum(np.einsum("pi,pi->p", gap, gap) + t.falloff_min[node],
                            t.clamp_min[node])
            inv = np.where(d2 > 0, 1.0 / np.maximum(d2, 1e-300), _BIG)
            g = np.where(positional, np.minimum(inv, _BIG), 1.0)
        oriented = np.nonzero(kind == ORIENTED)[0]
        if len(oriented):
            nd = node[oriented]
            # Directions from the lights to the gather points, against the cone.
            c = max_cosine(self.cone_frame[nd], -rel[oriented], box[oriented])
            emit = widen(c, t.half[nd])
            g[oriented] *= emit * t.emit_max[nd]
        return g, cosines


class PairBounds:
    """Bounds of (gather node, light node) pairs in luminance of the radiance
    contribution: G_ub * sum over lobes of lobe_ub * (I_B . strength_A,lobe),
    with the diffuse lobe bounded by the normal cone's cosine and the GGX
    lobes by D over the mirror cone and alpha range, 1 / (4 min n.wo) and
    the largest Schlick factor."""

    def __init__(self, gather: GatherTree, node_bounds: NodeBounds):
        self.gather, self.nodes = gather, node_bounds
        self.weight = gather.strength * LUMINANCE  # (N, L, 3)
        self.centre = 0.5 * (gather.lo + gather.hi)
        self.half = 0.5 * (gather.hi - gather.lo)
        self.diagonal = 2.0 * np.linalg.norm(self.half, axis=1)
        self.normal_frame = frames(gather.normal_axis)
        if gather.glossy:
            cos_o = np.maximum(gather.cos_o_min, 1e-6)
            self.mirror_frame = frames(gather.mirror_axis)
            self.spec_scale = 1.0 / (4.0 * cos_o)
            self.k_max = max_k(cos_o)

    def __call__(self, gn: np.ndarray, node: np.ndarray) -> np.ndarray:
        t, g = self.nodes.tree, self.gather
        cones = [(self.normal_frame[gn], g.normal_half[gn])]
        if g.glossy:
            cones.append((self.mirror_frame[gn], g.mirror_half[gn]))
        geo, cosines = self.nodes.terms(self.centre[gn], self.half[gn], cones, node)
        intensity = t.intensity[node]
        m = cosines[0] * np.einsum("pi,pi->p", intensity, self.weight[gn, 0])
        if g.glossy:
            d = max_d(cosines[1], g.alpha_lo[gn], g.alpha_hi[gn]) * self.spec_scale[gn]
            d = np.where(cosines[0] > 0, d, 0.0)
            m += d * (np.einsum("pi,pi->p", intensity, self.weight[gn, 1])
                      + self.k_max[gn] * np.einsum("pi,pi->p", intensity, self.weight[gn, 2]))
        return geo * m

    def gather_is_wider(self, gn: np.ndarray, node: np.ndarray) -> np.ndarray:
        """Which side of each pair to split: True where the gather cluster
        subtends the larger angle (its box seen from the light box, plus its
        normal and mirror cones) than the light cluster seen from it."""
        t, g = self.nodes.tree, self.gather
        light_diag, gather_diag = self.nodes.diagonal[node], self.diagonal[gn]
        dist = np.linalg.norm(self.nodes.centre[node] - self.centre[gn], axis=1)
        dist = np.maximum(dist, 0.5 * (light_diag + gather_diag) + 1e-12)
        directional = t.kind[node] == DIRECTIONAL
        cone = g.normal_half[gn]
        if g.glossy:
            cone = cone + g.mirror_half[gn]
        gather_angle = np.where(directional, 0.0, gather_diag / dist) + cone
        light_angle = np.where(directional, light_diag, light_diag / dist)
        return gather_angle > light_angle
