"""Lightcuts (Walter et al. 2005): each gather point sums a cut through the
light tree instead of every light point.

A cut node C contributes coefficient * I_C * u, where u is the pair term
(M G V per unit intensity, shadow ray included) of C's representative.
The cut starts at the roots and is refined in rounds, vectorised over all
gather points of a band: every node whose error bound exceeds
error_ratio * max(estimate, floor) is replaced by its children. The child
that keeps the representative keeps u; the other child's representative
costs one pair evaluation and one shadow ray, and all of a round's shadow
rays go to Embree in one batch. Nodes under the threshold are parked; when
nothing is left to split, parked nodes are checked again against the final
estimates (an estimate can fall as shadows are found) and reopened if
needed, so on return every non-leaf node of every cut is under the
threshold or the cut has `max_cut` nodes.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bounds import NodeBounds
from .light_tree import LightTree
from .lights import LightPoints
from .microfacet import max_d, max_k, reflect
from .sampling import frames
from .scene import LUMINANCE
from .shading import ShadingPoints, shading_terms
from .tracer import Tracer, shadow_rays, surface_steps


@dataclass
class CutSettings:
    """error_ratio: largest error bound of a cut node relative to the gather
    point's estimate; floor: radiance (W/(m^2 sr), display white = 1) below
    which the threshold is taken relative to the floor instead, so black
    regions do not refine to the limit; max_cut: most nodes per cut;
    representatives: independent representative sets in the light tree."""
    error_ratio: float = 0.02
    floor: float = 1e-3
    max_cut: int = 1000
    representatives: int = 8


@dataclass
class CutResult:
    """radiance (P, 3); cut_size (P,) nodes in each gather point's cut;
    error_bound (P,) sum of the bounds of its non-leaf cut nodes (an upper
    bound of |radiance - exact| in luminance)."""
    radiance: np.ndarray
    cut_size: np.ndarray
    error_bound: np.ndarray


class PairTerms:
    """Evaluates u, the lobe terms M G V per unit intensity (K, L), for
    (gather, light) pairs, shadow rays included."""

    def __init__(self, points: ShadingPoints, lights: LightPoints, tracer: Tracer):
        self.points = points
        self.steps = surface_steps(points.position, points.geometric_normal)
        self.lights, self.tracer = lights, tracer

    def visible_terms(self, g: np.ndarray, light: np.ndarray) -> np.ndarray:
        u, w, dist = shading_terms(self.points, g, self.lights, light)
        lit = np.nonzero(u.max(axis=1) > 0)[0]
        if len(lit):
            j = g[lit]
            pts = self.points
            o, wl, tmax = shadow_rays(pts.position[j], pts.geometric_normal[j], self.steps[j],
                                      w[lit], dist[lit], self.lights.position[light[lit]])
            u[lit[self.tracer.occluded(o, wl, tmax)]] = 0.0
        return u


class PairBounds:
    """Bounds of (gather point, node) pairs in luminance of the radiance
    contribution: G_ub * sum over lobes of lobe_ub * (I_C . weight_lobe)."""

    def __init__(self, points: ShadingPoints, node_bounds: NodeBounds):
        self.points, self.nodes = points, node_bounds
        self.weight = points.coefficient * LUMINANCE  # (P, L, 3)
        self.frames = [frames(points.normal)]
        if points.lobes == 3:
            cos_o = np.maximum(np.einsum("pi,pi->p", points.normal, points.wo), 1e-6)
            self.frames.append(frames(reflect(points.wo, points.normal)))
            self.spec_scale = 1.0 / (4.0 * cos_o)
            self.k_max = max_k(cos_o)

    def __call__(self, g: np.ndarray, node: np.ndarray) -> np.ndarray:
        tree = self.nodes.tree
        geo, cosines = self.nodes.terms(self.points.position[g], [f[g] for f in self.frames],
                                        node)
        intensity = tree.intensity[node]
        m = cosines[0] * np.einsum("pi,pi->p", intensity, self.weight[g, 0])
        if len(cosines) == 2:
            d = max_d(cosines[1], self.points.alpha[g]) * self.spec_scale[g]
            d = np.where(cosines[0] > 0, d, 0.0)
            m += d * (np.einsum("pi,pi->p", intensity, self.weight[g, 1])
                      + self.k_max[g] * np.einsum("pi,pi->p", intensity, self.weight[g, 2]))
        return geo * m


def shade_lightcuts(points: ShadingPoints, floor: np.ndarray, lights: LightPoints,
                    tree: LightTree, node_bounds: NodeBounds, tracer: Tracer,
                    settings: CutSettings) -> CutResult:
    """Radiance reaching the eye from P gather points through lightcuts.

    floor (P,) is the absolute floor in the gather points' units (S_j x
    settings.floor, like the coefficients).
    """
    p, lobes = len(points), points.lobes
    total = np.zeros((p, 3, lobes))  # sum over the cut of I_C (x) u
    cut = np.zeros(p, np.int64)
    error = np.zeros(p)
    if p == 0 or len(tree.roots) == 0:
        return CutResult(np.zeros((p, 3)), cut, error)
    pairs = PairTerms(points, lights, tracer)
    bound = PairBounds(points, node_bounds)
    weight = bound.weight
    eps, max_cut = settings.error_ratio, max(1, settings.max_cut)

    def threshold():
        """Per gather point (P,): the largest bound a cut node may keep."""
        return eps * np.maximum(np.einsum("pcl,plc->p", total, weight), floor)

    def add(g, intensity, u):
        """total[g] += intensity (x) u, summed over repeated g."""
        for c in range(3):
            for lobe in range(lobes):
                total[:, c, lobe] += np.bincount(g, weights=intensity[:, c] * u[:, lobe],
                                                 minlength=p)

    # The initial cut: every tree root for every gather point.
    g = np.repeat(np.arange(p), len(tree.roots))
    node = np.tile(tree.roots, p)
    rep_set = points.rep_set % len(tree.rep)

    def rep_of(g, node):
        return tree.rep[rep_set[g], node]

    u = pairs.visible_terms(g, rep_of(g, node))
    add(g, tree.intensity[node], u)
    cut += len(tree.roots)
    inner = tree.left[node] >= 0
    g, node, u = g[inner], node[inner], u[inner]
    b = bound(g, node)
    parked = []
    while True:
        while len(g):
            split = b > threshold()[g]
            split &= cut[g] < max_cut
            split = _limit_to_room(split, g, b, max_cut - cut)
            parked.append((g[~split], node[~split], u[~split], b[~split]))
            g, node, u = g[split], node[split], u[split]
            if len(g) == 0:
                break
            left, right = tree.left[node], tree.right[node]
            keeps_left = rep_of(g, left) == rep_of(g, node)
            kept = np.where(keeps_left, left, right)
            new = np.where(keeps_left, right, left)
            u_new = pairs.visible_terms(g, rep_of(g, new))
            # The kept child carries u on; the new one replaces u by u_new.
            add(g, tree.intensity[new], u_new - u)
            cut += np.bincount(g, minlength=p)
            g = np.concatenate([g, g])
            node = np.concatenate([kept, new])
            u = np.concatenate([u, u_new])
            inner = tree.left[node] >= 0  # leaves are exact: out of the working set
            g, node, u = g[inner], node[inner], u[inner]
            b = bound(g, node)
        if not parked:
            break
        # Estimates moved since some nodes were parked: check them again.
        g, node, u, b = (np.concatenate(a) for a in zip(*parked))
        reopen = (b > threshold()[g]) & (cut[g] < max_cut)
        if not reopen.any():
            error = np.bincount(g, weights=b, minlength=p)
            break
        parked = [(g[~reopen], node[~reopen], u[~reopen], b[~reopen])]
        g, node, u, b = g[reopen], node[reopen], u[reopen], b[reopen]
    radiance = np.einsum("pcl,plc->pc", total, points.coefficient)
    return CutResult(radiance, cut, error)


def _limit_to_room(split: np.ndarray, g: np.ndarray, b: np.ndarray,
                   room: np.ndarray) -> np.ndarray:
    """Keep at most room[g] splits per gather point, those of largest bound."""
    count = np.bincount(g[split], minlength=len(room))
    over = count > room
    if not over.any():
        return split
    idx = np.nonzero(split & over[g])[0]
    order = idx[np.lexsort((-b[idx], g[idx]))]
    gs = g[order]
    start = np.searchsorted(gs, gs, side="left")
    rank = np.arange(len(order)) - start
    split = split.copy()
    split[order[rank >= room[gs]]] = False
    return split
