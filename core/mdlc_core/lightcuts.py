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

from .bounds import NodeBounds, frames
from .light_tree import LUMINANCE, LightTree
from .lights import LightPoints
from .shading import pair_terms
from .tracer import Tracer, shadow_rays, surface_steps


@dataclass
class CutSettings:
    """error_ratio: largest error bound of a cut node relative to the gather
    point's estimate; floor: radiance (W/(m^2 sr), display white = 1) below
    which the threshold is taken relative to the floor instead, so black
    regions do not refine to the limit; max_cut: most nodes per cut."""
    error_ratio: float = 0.02
    floor: float = 1e-3
    max_cut: int = 1000


@dataclass
class CutResult:
    """radiance (P, 3); cut_size (P,) nodes in each gather point's cut;
    error_bound (P,) sum of the bounds of its non-leaf cut nodes (an upper
    bound of |radiance - exact| in luminance)."""
    radiance: np.ndarray
    cut_size: np.ndarray
    error_bound: np.ndarray


class _Pairs:
    """Evaluates u = M G V per unit intensity for (gather, light) pairs."""

    def __init__(self, position, normal, geometric_normal, lights: LightPoints, tracer: Tracer):
        self.position, self.normal, self.gnormal = position, normal, geometric_normal
        self.steps = surface_steps(position, geometric_normal)
        self.lights, self.tracer = lights, tracer

    def visible_terms(self, g: np.ndarray, light: np.ndarray) -> np.ndarray:
        u, w, dist = pair_terms(self.position[g], self.normal[g], self.lights, light)
        lit = np.nonzero(u > 0)[0]
        if len(lit):
            j = g[lit]
            o, wl, tmax = shadow_rays(self.position[j], self.gnormal[j], self.steps[j], w[lit],
                                      dist[lit], self.lights.position[light[lit]])
            u[lit[self.tracer.occluded(o, wl, tmax)]] = 0.0
        return u


def shade_lightcuts(position: np.ndarray, normal: np.ndarray, geometric_normal: np.ndarray,
                    coefficient: np.ndarray, floor: np.ndarray, lights: LightPoints,
                    tree: LightTree, node_bounds: NodeBounds, tracer: Tracer,
                    settings: CutSettings) -> CutResult:
    """Radiance reaching the eye from P gather points through lightcuts.

    coefficient (P, 3) is S_j * albedo / pi (as for shade_exact); floor (P,)
    is the absolute floor in the gather point's units (S_j * settings.floor).
    """
    p = len(position)
    total = np.zeros((p, 3))  # sum over the cut of I_C * u
    cut = np.zeros(p, np.int64)
    error = np.zeros(p)
    if p == 0 or len(tree.roots) == 0:
        return CutResult(total, cut, error)
    pairs = _Pairs(position, normal, geometric_normal, lights, tracer)
    nframe = frames(normal)
    coef_lum = coefficient * LUMINANCE  # bound in luminance: I_C . (coef * LUMINANCE)
    eps, max_cut = settings.error_ratio, max(1, settings.max_cut)

    def bound(g, node):
        b = node_bounds.geometric(position[g], nframe[g], node)
        return b * np.einsum("pi,pi->p", tree.intensity[node], coef_lum[g])

    def threshold():
        """Per gather point (P,): the largest bound a cut node may keep."""
        return eps * np.maximum(np.einsum("pi,pi->p", total, coef_lum), floor)

    # The initial cut: every tree root for every gather point.
    g = np.repeat(np.arange(p), len(tree.roots))
    node = np.tile(tree.roots, p)
    u = pairs.visible_terms(g, tree.rep[node])
    np.add.at(total, g, tree.intensity[node] * u[:, None])
    cut += len(tree.roots)
    leaf = tree.left[node] < 0
    g, node, u = g[~leaf], node[~leaf], u[~leaf]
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
            keeps_left = tree.rep[left] == tree.rep[node]
            kept = np.where(keeps_left, left, right)
            new = np.where(keeps_left, right, left)
            u_new = pairs.visible_terms(g, tree.rep[new])
            # The kept child carries u on; the new one replaces u by u_new.
            delta = tree.intensity[new] * (u_new - u)[:, None]
            for c in range(3):
                total[:, c] += np.bincount(g, weights=delta[:, c], minlength=p)
            cut += np.bincount(g, minlength=p)
            g = np.concatenate([g, g])
            node = np.concatenate([kept, new])
            u = np.concatenate([u, u_new])
            inner = tree.left[node] >= 0  # leaves are exact: out of the working set
            g, node, u = g[inner], node[inner], u[inner]
            b = bound(g, node)
        # Estimates moved since some nodes were parked: check them again.
        g, node, u, b = (np.concatenate(a) for a in zip(*parked)) if parked else [np.zeros(0)] * 4
        g, node = g.astype(np.int64), node.astype(np.int64)
        reopen = (b > threshold()[g]) & (cut[g] < max_cut)
        if not reopen.any():
            error = np.bincount(g, weights=b, minlength=p)
            break
        parked = [(g[~reopen], node[~reopen], u[~reopen], b[~reopen])]
        g, node, u, b = g[reopen], node[reopen], u[reopen], b[reopen]
    return CutResult(coefficient * total, cut, error)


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
