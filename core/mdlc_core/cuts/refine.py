"""Cuts through the product graph of gather trees and the light tree
(Multidimensional Lightcuts 2006); Lightcuts (2005) is the case of
one-point gather trees.

A node of the product graph is a pair (gather cluster A, light cluster B);
a cut is a set of pairs that partitions every gather point x light point
pair of a group (a pixel). A pair contributes sum over lobes l of
strength_A[l] * I_B * u_l, where u is the pair term (M G V per unit
strength and intensity, shadow ray included) of A's representative gather
point and B's representative light (the light tree's representative set
is the group's; A's set is picked by the light representative). The cut
starts at (gather root, light root) per light tree and is refined in rounds, vectorised over all groups of a band:
every pair whose error bound exceeds error_ratio * max(group estimate,
floor) (for MDLC's pixels also times min(1, sqrt(pixel_pairs / cut size)),
settings.CutSettings; the bounds are bounds.PairBounds) is split on one
side, the side whose cluster looks larger from the other (angular size of
the box plus normal or mirror cone). The child that
keeps both representatives keeps u; the other child costs one pair
evaluation and one shadow ray, and all of a round's shadow rays go to
Embree in one batch. Pairs of two leaves are exact and leave the working
set. Pairs under the threshold are parked; when nothing is left to split,
parked pairs are checked again against the final estimates (an estimate can
fall as shadows are found) and reopened if needed, so on return every
inexact pair of every cut is under the threshold or the cut has `max_cut`
pairs.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..gather.points import ShadingPoints
from ..gather.tree import GatherTree, point_trees
from ..lights.points import LightPoints
from ..lights.tree import LightTree
from ..scene import LUMINANCE
from ..settings import CutSettings
from ..trace.shadow import shadow_rays
from ..trace.tracer import Tracer, surface_steps
from .bounds import NodeBounds, PairBounds
from .pair_terms import shading_terms


BEST_FIRST = 0.125  # a round splits the pairs within this factor of the group's largest bound


@dataclass
class CutResult:
    """Per group (G,): radiance (G, 3); cut_size, pairs in its cut;
    error_bound, the sum of the bounds of its inexact pairs (an upper bound
    of |radiance - exact| in luminance); shadow_rays traced for it."""
    radiance: np.ndarray
    cut_size: np.ndarray
    error_bound: np.ndarray
    shadow_rays: np.ndarray


class PairTerms:
    """Evaluates u, the lobe terms M G V per unit intensity (K, L), for
    (gather point, light point) pairs, shadow rays included."""

    def __init__(self, points: ShadingPoints, lights: LightPoints, tracer: Tracer):
        self.points = points
        self.steps = surface_steps(points.position, points.geometric_normal)
        self.lights, self.tracer = lights, tracer
        self.timed = bool((lights.time >= 0).any())

    def visible_terms(self, g: np.ndarray, light: np.ndarray):
        """(u (K, L), traced (K,) bool: a shadow ray was needed)."""
        u, w, dist = shading_terms(self.points, g, self.lights, light)
        if self.timed:  # a pair counts only when its times match
            lt = self.lights.time[light]
            u *= ((lt < 0) | (lt == self.points.time[g]))[:, None]
        traced = u.max(axis=1) > 0
        lit = np.nonzero(traced)[0]
        if len(lit):
            j = g[lit]
            pts = self.points
            o, wl, tmax = shadow_rays(pts, j, self.steps[j], w[lit], dist[lit],
                                      self.lights.position[light[lit]])
            u[lit[self.tracer.occluded(o, wl, tmax, pts.time[j])]] = 0.0
        return u, traced


def shade_cuts(points: ShadingPoints, gather: GatherTree, floor: np.ndarray,
               lights: LightPoints, tree: LightTree, node_bounds: NodeBounds, tracer: Tracer,
               settings: CutSettings, pixel_pairs: float | None = None,
               roots: np.ndarray | None = None) -> CutResult:
    """Radiance reaching the eye through each group of gather points, by a
    cut through the product of its gather tree and the light tree.

    floor (G,) is the absolute floor of each group in the gather points'
    units (the sum of its S_j x settings.floor). Pairs may keep a bound of
    error_ratio x the group's estimate, times min(1, sqrt(pixel_pairs /
    cut size)) when pixel_pairs is given (MDLC). roots (G, K), padded with
    -1, are the light-tree roots each group's cut starts from (default:
    every root for every group).
    """
    groups = gather.groups
    total = np.zeros((groups, 3))
    cut = np.zeros(groups, np.int64)
    rays = np.zeros(groups, np.int64)
    error = np.zeros(groups)
    active = np.nonzero(gather.roots >= 0)[0]
    if len(active) == 0 or len(tree.roots) == 0 or (roots is not None and (roots < 0).all()):
        return CutResult(total, cut, error, rays)
    pairs = PairTerms(points, lights, tracer)
    bound = PairBounds(gather, node_bounds)
    eps, max_cut = settings.error_ratio, max(1, settings.max_cut)
    light_set = gather.rep_set % len(tree.rep)
    gather_sets = len(gather.rep)

    def threshold():
        """Per group (G,): the largest bound a cut pair may keep."""
        level = eps * np.maximum(total @ LUMINANCE, floor)
        if pixel_pairs is None:
            return level
        return level * np.minimum(1.0, np.sqrt(pixel_pairs / np.maximum(cut, 1)))

    def light_rep(gn, ln):
        return tree.rep[light_set[gather.group_of(gn)], ln]

    def gather_rep(gn, light):
        """The gather representative of pairs whose light representative is
        `light`: the set is drawn from the light point and the group."""
        k = (light * 2654435761 + gather.group_of(gn) * 40503) % gather_sets
        return gather.rep[k, gn]

    def evaluate(gn, ln):
        light = light_rep(gn, ln)
        u, traced = pairs.visible_terms(gather_rep(gn, light), light)
        rays[:] += np.bincount(gather.group_of(gn[traced]), minlength=groups)
        return u

    def contribution(gn, ln, u):
        return np.einsum("klc,kc,kl->kc", gather.strength[gn], tree.intensity[ln], u)

    def add(group, value):
        for c in range(3):
            total[:, c] += np.bincount(group, weights=value[:, c], minlength=groups)

    def inexact(gn, ln):
        return (gather.left[gn] >= 0) | (tree.left[ln] >= 0)

    # The initial cut: (gather root, light root) for every light tree.
    if roots is None:
        roots = np.broadcast_to(tree.roots, (groups, len(tree.roots)))
    mine = roots[active] >= 0
    gn = np.repeat(gather.roots[active], mine.sum(axis=1))
    ln = roots[active][mine]
    u = evaluate(gn, ln)
    add(gather.group_of(gn), contribution(gn, ln, u))
    cut[active] += mine.sum(axis=1)
    keep = inexact(gn, ln)
    gn, ln, u = gn[keep], ln[keep], u[keep]
    b = bound(gn, ln)
    parked = []
    while True:
        while len(gn):
            group = gather.group_of(gn)
            split = b > threshold()[group]
            split &= cut[group] < max_cut
            # Nearly best-first, as the strict heap: a round splits only the
            # pairs within BEST_FIRST of their group's largest bound; the
            # others wait in the working set for a later round.
            top = np.zeros(groups)
            np.maximum.at(top, group[split], b[split])
            waiting = split & (b < BEST_FIRST * top[group])
            split &= ~waiting
            split = _limit_to_room(split, group, b, max_cut - cut)
            rest = ~split & ~waiting
            parked.append((gn[rest], ln[rest], u[rest], b[rest]))
            wait = (gn[waiting], ln[waiting], u[waiting], b[waiting])
            gn, ln, u, group = gn[split], ln[split], u[split], group[split]
            if len(gn) == 0:
                break
            gather_side = gather.left[gn] >= 0
            light_side = tree.left[ln] >= 0
            gather_side &= ~light_side | bound.gather_is_wider(gn, ln)
            first = np.where(gather_side, gather.left[gn], tree.left[ln])
            second = np.where(gather_side, gather.right[gn], tree.right[ln])
            on_gather = np.where(gather_side, first, gn)  # valid indices on both sides
            on_light = np.where(gather_side, ln, first)
            light = light_rep(gn, ln)
            keeps_first = np.where(gather_side,
                                   gather_rep(on_gather, light) == gather_rep(gn, light),
                                   light_rep(gn, on_light) == light)
            kept = np.where(keeps_first, first, second)
            new = np.where(keeps_first, second, first)
            kg, kl = np.where(gather_side, kept, gn), np.where(gather_side, ln, kept)
            ng, nl = np.where(gather_side, new, gn), np.where(gather_side, ln, new)
            u_new = evaluate(ng, nl)
            # The kept pair carries u on; the new one is evaluated.
            add(group, contribution(kg, kl, u) + contribution(ng, nl, u_new)
                - contribution(gn, ln, u))
            cut += np.bincount(group, minlength=groups)
            gn, ln = np.concatenate([kg, ng]), np.concatenate([kl, nl])
            u = np.concatenate([u, u_new])
            keep = inexact(gn, ln)  # exact pairs leave the working set
            gn, ln, u = gn[keep], ln[keep], u[keep]
            b = np.concatenate([bound(gn, ln), wait[3]])
            gn, ln = np.concatenate([gn, wait[0]]), np.concatenate([ln, wait[1]])
            u = np.concatenate([u, wait[2]])
        if not parked:
            break
        # Estimates moved since some pairs were parked: check them again.
        gn, ln, u, b = (np.concatenate(a) for a in zip(*parked))
        group = gather.group_of(gn)
        reopen = (b > threshold()[group]) & (cut[group] < max_cut)
        if not reopen.any():
            error = np.bincount(group, weights=b, minlength=groups)
            break
        parked = [(gn[~reopen], ln[~reopen], u[~reopen], b[~reopen])]
        gn, ln, u, b = gn[reopen], ln[reopen], u[reopen], b[reopen]
    return CutResult(total, cut, error, rays)


def shade_lightcuts(points: ShadingPoints, floor: np.ndarray, lights: LightPoints,
                    tree: LightTree, node_bounds: NodeBounds, tracer: Tracer,
                    settings: CutSettings) -> CutResult:
    """Lightcuts (2005): one cut through the light tree per gather point
    (results per point), from the trees of light points that exist at the
    point's time instant; floor (P,) as for shade_cuts."""
    return shade_cuts(points, point_trees(points), floor, lights, tree, node_bounds, tracer,
                      settings, roots=roots_at(tree, points.time))


def roots_at(tree: LightTree, time: np.ndarray) -> np.ndarray:
    """(len(time), roots): the light-tree roots that gather points at the
    time instants `time` see (the always-existing trees and those of their
    instant), -1 elsewhere."""
    seen = (tree.root_time[None, :] < 0) | (tree.root_time[None, :] == time[:, None])
    return np.where(seen, tree.roots[None, :], -1)


def _limit_to_room(split: np.ndarray, g: np.ndarray, b: np.ndarray,
                   room: np.ndarray) -> np.ndarray:
    """Keep at most room[g] splits per group, those of largest bound."""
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
