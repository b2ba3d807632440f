"""The compiled cut refinement (Multidimensional Lightcuts 2006; Lightcuts
2005 with one-point gather trees): per group of gather points (a pixel) a
max-heap of the cut's inexact pairs, refined largest bound first.

Resumable, so that Embree traces every shadow ray of a step in one batch:
`refine_step` runs a window of groups side by side; each group splits
pairs while its largest bound exceeds the threshold, up to PENDING shadow
rays and SPLITS pairs per step, then `shade_cuts` traces the step's rays
(one embreex call) and hands the results to the next step. A pair whose shadow
ray is still in flight counts as visible in the group's estimate (an
upper estimate: the threshold can only be too high, so a split it allows
is one the exact estimate allows too); a group ends only when none is in
flight and its largest bound is under the threshold (or the cut is full),
so the stopping rule is the paper's.

A pair is a record: gather node, light node, the seed of its light
representative and that light point, and u, the lobe terms (M G V per
unit strength and intensity) of its representative pair, which the child that keeps both
representatives carries on (it reuses the record); the other child is
evaluated, with one shadow ray when its unoccluded term is not zero. Pairs
of two leaves are exact and leave the heap.

Light representatives (Stochastic Lightcuts, Yuksel 2019): a node's
representative under a seed is drawn in proportion to luminance by a
walk of arrays.WALK_LEVELS levels down its subtree, each child taken with
its luminance share by a hash of (seed, node), and then one of the
arrays.REP_SETS representatives stored for the node it reached (a walk to the leaf, one
dependent load per level, made the sun room 45% slower). A split keeps
the record in the child that holds the representative: that light is a
draw in proportion to luminance within the child too. A
group's pairs start from its seed (one per pixel, or per gather point for
Lightcuts); the other child of a gather split takes another seed, so that
one light node's pairs with a pixel's gather nodes weigh it by different
representatives. Representatives stored in the tree (8 sets shared by
every pixel) made errors that every pixel of a set shared: the Cornell
box's smooth walls were 2.5% too bright at the default error ratio, and
-2.7% to +2.5% with other tree seeds (tools/cornell_cut.py).

Memory: every group in the window owns a region of CAP = max_cut + roots
records and heap slots; the window is sized so that its regions fit
WINDOW_BYTES (kernel state per band worker).
"""
from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from ..gather.points import ShadingPoints
from ..gather.tree import GatherTree, point_trees
from ..jit import inline, jit
from ..lights.tree import LightTree
from ..passes import NO_CHAIN, SLOTS, lobe_slot
from ..sampling import hash_uniform
from ..scene import LUMINANCE
from ..settings import CutSettings
from ..trace.tracer import Tracer
from .arrays import N_INTENSITY, WALK_LEVELS, LightArrays, LightNodes, gather_nodes, gather_points
from .bounds import gather_is_wider, pair_bound
from .pair_terms import pair_counts, pair_term, shadow_ray

# A group refines long stretches at a time and few groups share a step: the
# light nodes and records a group touches stay in cache between its splits
# (tools/profile_render.py sky-room, cuts of 4,000 pairs: 0.46 us of
# bookkeeping a pair, 0.62 with --window 64 --pending 64).
PENDING = 512  # shadow rays a group may queue per step
SPLITS = 1024  # most splits of one group per step
WINDOW_BYTES = 192 << 20  # most state of one window (regions of max_cut records)
WINDOW = 8  # groups refined side by side (yet up to 4,096 rays a batch)
IN_HEAP, IN_FLIGHT = 1, 2  # record flags

CutConfig = namedtuple("CutConfig", [
    "error_ratio", "floor", "pixel_pairs", "max_cut", "roots", "luminance", "light_seeds",
    "gather_sets", "pending", "splits", "groups", "passes", "media"])
CutState = namedtuple("CutState", [
    # per group
    "total", "cut", "rays", "error", "group_total", "pass_total",
    # per window slot
    "group", "pending", "heap_len", "free_len", "fresh",
    # per slot region (slot x cap)
    "heap_bound", "heap_rec", "rec_gather", "rec_light", "rec_seed", "rec_rep", "rec_u", "rec_flags", "free",
    # per record with media (else one row of ones): the shadow ray's transmittance
    "rec_tr",
    # the step's shadow rays
    "ray_origin", "ray_direction", "ray_tmax", "ray_time", "ray_slot", "ray_rec",
    # scalars: [next group to start, groups finished]
    "counters"])


@dataclass
class CutResult:
    """Per group (G,): radiance (G, 3); cut_size, pairs in its cut;
    error_bound, the sum of the bounds of its inexact pairs (an upper bound
    of |radiance - exact| in luminance); shadow_rays traced for it;
    light_groups (G, K, 3) the part of radiance of each of K light groups
    (each pair's estimate counts in its representative's group), None
    without groups; light_passes (G, passes.SLOTS, 3) the part of radiance
    of each light pass (each lobe's estimate counts in the pass of its
    gather representative's chain and its light representative: VPLs are
    indirect), None unless asked for."""
    radiance: np.ndarray
    cut_size: np.ndarray
    error_bound: np.ndarray
    shadow_rays: np.ndarray
    light_groups: np.ndarray | None = None
    light_passes: np.ndarray | None = None


def new_state(groups: int, window: int, cap: int, lobes: int, roots: int,
              light_groups: int = 0, light_passes: bool = False, media: bool = False
              ) -> CutState:
    """Zeroed state for `groups` groups refined `window` at a time, each in
    a region of `cap` records and heap slots, with room for every shadow
    ray a step can queue, per group the radiance of each light group and
    (light_passes) of each light pass, and (media) per record the
    transmittance of its shadow ray."""
    rays = window * (PENDING + roots + 1)
    return CutState(
        np.zeros((groups, 3)), np.zeros(groups, np.int64), np.zeros(groups, np.int64),
        np.zeros(groups), np.zeros((groups if light_groups else 0, max(1, light_groups), 3)),
        np.zeros((groups if light_passes else 0, SLOTS, 3)),
        np.full(window, -1, np.int64), np.zeros(window, np.int64), np.zeros(window, np.int64),
        np.zeros(window, np.int64), np.zeros(window, np.int64),
        np.zeros(window * cap), np.zeros(window * cap, np.int32),
        np.zeros(window * cap, np.int64), np.zeros(window * cap, np.int64),
        np.zeros(window * cap, np.int64), np.zeros(window * cap, np.int64),
        np.zeros((window * cap, lobes)), np.zeros(window * cap, np.int8),
        np.zeros(window * cap, np.int32), np.ones((window * cap if media else 1, 3)),
        np.zeros((rays, 3), np.float32), np.zeros((rays, 3), np.float32),
        np.zeros(rays, np.float32), np.zeros(rays, np.int32), np.zeros(rays, np.int64),
        np.zeros(rays, np.int64), np.zeros(2, np.int64))


# ---------------------------------------------------------------- heap
# A 4-ary max-heap (a node's children share a cache line; half the levels
# of a binary heap). A split replaces the top by one child and pushes the
# other: one sift down and one (short) sift up, where a pop and two pushes
# took two of each.


@inline
def _heap_push(hb, hr, base, n, bound, rec):
    """Push (bound, rec) on the max-heap hb/hr[base:base + n]; returns n + 1."""
    i = n
    while i > 0:
        parent = (i - 1) >> 2
        if hb[base + parent] >= bound:
            break
        hb[base + i] = hb[base + parent]
        hr[base + i] = hr[base + parent]
        i = parent
    hb[base + i] = bound
    hr[base + i] = rec
    return n + 1


@inline
def _heap_sift(hb, hr, base, n, bound, rec):
    """Put (bound, rec) at the top of the heap of n entries in place of its
    top, and sift it down."""
    i = 0
    while True:
        child = 4 * i + 1
        if child >= n:
            break
        best, value = child, hb[base + child]
        for k in range(child + 1, min(child + 4, n)):
            if hb[base + k] > value:
                best, value = k, hb[base + k]
        if value <= bound:
            break
        hb[base + i] = value
        hr[base + i] = hr[base + best]
        i = best
    hb[base + i] = bound
    hr[base + i] = rec


@inline
def _heap_pop(hb, hr, base, n):
    """Remove the top of the heap of n entries (read it before); returns n - 1."""
    n -= 1
    if n > 0:
        _heap_sift(hb, hr, base, n, hb[base + n], hr[base + n])
    return n


# ---------------------------------------------------------------- pairs


@inline
def _add_contribution(st, cfg, gp, lp, g, gt, a, lt, b, rec, sign):
    """total[g] += sign x sum over lobes of strength_a,l x I_b x u_l x T
    (record rec's terms u and, with media, its shadow ray's transmittance
    T) (and the same split into light groups and passes, when asked for)."""
    u = st.rec_u[rec]
    tr = st.rec_tr[rec * cfg.media]
    for c in range(3):
        s = 0.0
        for lobe in range(gt.lobes):
            s += gt.strength[a, lobe, c] * u[lobe]
        st.total[g, c] += sign * s * lt.node[b, N_INTENSITY + c] * tr[c]
    if cfg.groups > 0 or cfg.passes:
        _add_split(st, cfg, gp, lp, g, gt, a, lt, b, st.rec_rep[rec], u, tr, sign)


@jit
def _add_split(st, cfg, gp, lp, g, gt, a, lt, b, light, u, tr, sign):
    """The pair's contribution to the light group of its light
    representative and, lobe by lobe, to the light passes of its
    representatives (passes.py). Called, not inlined: only renders that
    split their light take it."""
    k = lp.group[light] if cfg.groups > 0 else -1
    chain = gp.chain[_gather_rep(gt, cfg, g, a, light)] if cfg.passes else NO_CHAIN
    for c in range(3):
        scale = sign * lt.node[b, N_INTENSITY + c] * tr[c]
        for lobe in range(gt.lobes):
            value = scale * gt.strength[a, lobe, c] * u[lobe]
            if k >= 0:
                st.group_total[g, k, c] += value
            if cfg.passes:
                st.pass_total[g, lobe_slot(chain, lobe, lp.indirect[light]), c] += value


@inline
def _descend(lt, b, seed):
    """The light point representing light node b under `seed`: a walk of
    WALK_LEVELS levels down b's subtree (each child by its luminance share,
    by a hash of (seed, node)), then one of the stored representatives of
    the node reached, picked by the same hash."""
    for _ in range(WALK_LEVELS):
        if lt.child[b, 0] < 0:
            break
        b = lt.child[b, 0] if hash_uniform(seed, 0, b, 0) < lt.left_share[b] else lt.child[b, 1]
    return lt.rep[b, int(hash_uniform(seed, 4, b, 0) * lt.rep.shape[1])]


@jit
def light_representatives(lt, nodes, seeds, out):
    """out[k] = the light point representing node nodes[k] under seeds[k]
    (_descend; for tests and tools)."""
    for k in range(len(nodes)):
        out[k] = _descend(lt, nodes[k], seeds[k])


@inline
def _other_seed(seed, node):
    """The light seed of the new child `node` of a gather split: the two
    children then weigh the light node with independent representatives,
    whose errors average out within the pixel instead of adding up."""
    return int(hash_uniform(seed, 1, node, 0) * 9007199254740992.0)


@inline
def _gather_rep(gt, cfg, g, a, light):
    """The gather representative of pairs whose light representative is
    `light`: the set is drawn from the light point and the group."""
    k = (light * 2654435761 + g * 40503) % cfg.gather_sets
    return gt.rep[k, a]


@inline
def _evaluate(gp, gt, lp, lt, cfg, st, s, g, a, b, rec, nray):
    """Fill record rec with the pair (a, b)'s unoccluded terms; queue its
    shadow ray when they are not zero. Returns the new ray count."""
    light = _descend(lt, b, st.rec_seed[rec])
    st.rec_rep[rec] = light
    j = _gather_rep(gt, cfg, g, a, light)
    u = st.rec_u[rec]
    st.rec_gather[rec] = a
    st.rec_light[rec] = b
    st.rec_flags[rec] = 0
    if cfg.media:
        st.rec_tr[rec, :] = 1.0
    if not pair_counts(gp, j, lp, light):
        u[:] = 0.0  # the light point exists at another instant, or bounced too often
        return nray
    lobes = gt.lobes if gt.lobes == 3 and gt.spec_scale[a] > 0.0 else 1  # GGX if the node has it
    wx, wy, wz, dist = pair_term(gp, j, lp, light, lobes, u)
    for lobe in range(lobes, gt.lobes):
        u[lobe] = 0.0
    lit = False
    for lobe in range(gt.lobes):
        if u[lobe] > 0.0:
            lit = True
    if not lit:
        return nray
    ox, oy, oz, wx, wy, wz, tmax = shadow_ray(gp, j, wx, wy, wz, dist, lp, light)
    st.ray_origin[nray, 0] = ox
    st.ray_origin[nray, 1] = oy
    st.ray_origin[nray, 2] = oz
    st.ray_direction[nray, 0] = wx
    st.ray_direction[nray, 1] = wy
    st.ray_direction[nray, 2] = wz
    st.ray_tmax[nray] = tmax
    st.ray_time[nray] = gp.time[j]
    st.ray_slot[nray] = s
    st.ray_rec[nray] = rec
    st.rec_flags[rec] = IN_FLIGHT
    st.pending[s] += 1
    st.rays[g] += 1
    return nray + 1


@inline
def _alloc(st, s, cap):
    """A free record of slot s: a released one, else the next never used."""
    if st.free_len[s] > 0:
        st.free_len[s] -= 1
        return s * cap + st.free[s * cap + st.free_len[s]]
    st.fresh[s] += 1
    return s * cap + st.fresh[s] - 1


@inline
def _release(st, s, cap, rec):
    st.free[s * cap + st.free_len[s]] = rec - s * cap
    st.free_len[s] += 1


@inline
def _place(gt, lt, st, s, cap, rec, on_top):
    """Put an evaluated record in the heap if its pair is inexact, in place
    of the heap's top when on_top (the pair it was split from), else pushed;
    an exact one leaves (its record stays until its shadow ray returns, and
    on_top, the top is popped)."""
    a, b = st.rec_gather[rec], st.rec_light[rec]
    base = s * cap
    if gt.left[a] >= 0 or lt.child[b, 0] >= 0:
        st.rec_flags[rec] = st.rec_flags[rec] | IN_HEAP
        bound = pair_bound(gt, a, lt, b)
        if on_top:
            _heap_sift(st.heap_bound, st.heap_rec, base, st.heap_len[s], bound, rec)
        else:
            st.heap_len[s] = _heap_push(st.heap_bound, st.heap_rec, base, st.heap_len[s],
                                        bound, rec)
        return
    if on_top:
        st.heap_len[s] = _heap_pop(st.heap_bound, st.heap_rec, base, st.heap_len[s])
    if st.rec_flags[rec] == 0:
        _release(st, s, cap, rec)


@inline
def _threshold(cfg, st, g):
    lum = (st.total[g, 0] * cfg.luminance[0] + st.total[g, 1] * cfg.luminance[1]
           + st.total[g, 2] * cfg.luminance[2])
    level = cfg.error_ratio * max(lum, cfg.floor[g])
    if cfg.pixel_pairs[g] > 0.0:
        level *= min(1.0, np.sqrt(cfg.pixel_pairs[g] / max(st.cut[g], 1)))
    return level


@inline
def _start(gp, gt, lp, lt, cfg, st, s, g, cap, nray):
    """Open group g in window slot s: its initial cut, (gather root, light
    root) per light tree it starts from."""
    st.group[s] = g
    st.pending[s] = 0
    st.heap_len[s] = 0
    st.free_len[s] = 0
    st.fresh[s] = 0
    a = gt.roots[g]
    for r in range(cfg.roots.shape[1]):
        b = cfg.roots[g, r]
        if b < 0 or a < 0:
            continue
        rec = _alloc(st, s, cap)
        st.rec_seed[rec] = cfg.light_seeds[g]
        nray = _evaluate(gp, gt, lp, lt, cfg, st, s, g, a, b, rec, nray)
        _add_contribution(st, cfg, gp, lp, g, gt, a, lt, b, rec, 1.0)
        st.cut[g] += 1
        _place(gt, lt, st, s, cap, rec, False)
    return nray


@inline
def _split(gp, gt, lp, lt, cfg, st, s, g, cap, nray):
    """Split the pair on top of slot s's heap on the side whose cluster
    looks larger; returns the new ray count."""
    rec = st.heap_rec[s * cap]  # the top: it stays there until _place replaces or pops it
    a, b = st.rec_gather[rec], st.rec_light[rec]
    on_gather = gt.left[a] >= 0 and (lt.child[b, 0] < 0 or gather_is_wider(gt, a, lt, b))
    light = st.rec_rep[rec]
    _add_contribution(st, cfg, gp, lp, g, gt, a, lt, b, rec, -1.0)
    if on_gather:
        first, second = gt.left[a], gt.right[a]
        j = _gather_rep(gt, cfg, g, a, light)
        keeps_first = _gather_rep(gt, cfg, g, first, light) == j
    else:
        first, second = lt.child[b, 0], lt.child[b, 1]
        keeps_first = lt.new_id[light] < second  # in the first child's subtree
    kept, new = (first, second) if keeps_first else (second, first)
    ka, kb = (kept, b) if on_gather else (a, kept)
    na, nb = (new, b) if on_gather else (a, new)
    st.rec_gather[rec] = ka  # the kept child carries u (and a shadow ray in flight) on
    st.rec_light[rec] = kb
    st.rec_flags[rec] = st.rec_flags[rec] & IN_FLIGHT
    _add_contribution(st, cfg, gp, lp, g, gt, ka, lt, kb, rec, 1.0)
    other = _alloc(st, s, cap)
    st.rec_seed[other] = _other_seed(st.rec_seed[rec], new) if on_gather else st.rec_seed[rec]
    nray = _evaluate(gp, gt, lp, lt, cfg, st, s, g, na, nb, other, nray)
    _add_contribution(st, cfg, gp, lp, g, gt, na, lt, nb, other, 1.0)
    st.cut[g] += 1
    for r in range(2):  # one loop, not two inlined copies of the bound (compile time)
        _place(gt, lt, st, s, cap, rec if r == 0 else other, r == 0)
    return nray


@inline
def _finish(st, s, cap):
    """Close slot s's group: its error bound is the sum of its heap's bounds."""
    g = st.group[s]
    e = 0.0
    for k in range(st.heap_len[s]):
        e += st.heap_bound[s * cap + k]
    st.error[g] = e
    st.group[s] = -1
    st.counters[1] += 1


@jit
def refine_step(gp, gt, lp, lt, cfg, st, occluded, transmittance, nprev, cap):
    """One step: apply the previous step's shadow-ray results (occluded,
    and with media their transmittance (rgb), for its first nprev rays),
    refine every group of the window, open new groups in free slots.
    Returns the number of rays queued in st.ray_*."""
    for r in range(nprev):
        s, rec = st.ray_slot[r], st.ray_rec[r]
        st.pending[s] -= 1
        st.rec_flags[rec] = st.rec_flags[rec] & IN_HEAP
        g = st.group[s]
        a, b = st.rec_gather[rec], st.rec_light[rec]
        if occluded[r]:
            _add_contribution(st, cfg, gp, lp, g, gt, a, lt, b, rec, -1.0)
            st.rec_u[rec][:] = 0.0
        elif cfg.media and (transmittance[r, 0] < 1.0 or transmittance[r, 1] < 1.0
                            or transmittance[r, 2] < 1.0):
            _add_contribution(st, cfg, gp, lp, g, gt, a, lt, b, rec, -1.0)
            for c in range(3):
                st.rec_tr[rec, c] = transmittance[r, c]
            _add_contribution(st, cfg, gp, lp, g, gt, a, lt, b, rec, 1.0)
        if st.rec_flags[rec] == 0:  # exact, out of the heap: done with
            _release(st, s, cap, rec)
    groups = len(gt.roots)
    nray = 0
    window = len(st.group)
    for s in range(window):
        if st.group[s] < 0:
            if st.counters[0] >= groups:
                continue
            g = st.counters[0]
            st.counters[0] += 1
            nray = _start(gp, gt, lp, lt, cfg, st, s, g, cap, nray)
        g = st.group[s]
        splits = 0
        while (splits < cfg.splits and st.pending[s] < cfg.pending and st.heap_len[s] > 0
               and st.cut[g] < cfg.max_cut
               and st.heap_bound[s * cap] > _threshold(cfg, st, g)):
            nray = _split(gp, gt, lp, lt, cfg, st, s, g, cap, nray)
            splits += 1
        if st.pending[s] == 0 and splits < cfg.splits:
            if (st.heap_len[s] == 0 or st.cut[g] >= cfg.max_cut
                    or st.heap_bound[s * cap] <= _threshold(cfg, st, g)):
                _finish(st, s, cap)
    return nray



def shade_cuts(points: ShadingPoints, gather: GatherTree, floor: np.ndarray,
               lights: LightArrays, tree: LightNodes, tracer: Tracer, settings: CutSettings,
               roots: np.ndarray, pixel_pairs=None,
               light_groups: int = 0, light_passes: bool = False, media=None) -> CutResult:
    """Radiance reaching the eye through each group of gather points, by a
    cut through the product of its gather tree and the light tree (tree:
    the light tree's LightNodes, lights: its light points' LightArrays).

    floor (G,) is the absolute floor of each group in the gather points'
    units (the sum of its S_j x settings.floor). Pairs may keep a bound of
    error_ratio x the group's estimate, times min(1, sqrt(pixel_pairs /
    cut size)) when pixel_pairs is given (MDLC; a number, or one per
    group). roots (G, K), padded with
    -1, are the light-tree roots each group's cut starts from; light_groups:
    the number of light groups to split the radiance into (lights.group);
    light_passes: split it into the light passes too; media: the scene's
    volume.tracing.MediaTracer (None without media), which attenuates
    shadow rays by the media they cross."""
    groups = gather.groups
    gt = gather_nodes(gather)
    cap = settings.max_cut + roots.shape[1] + 1
    window = int(min(max(groups, 1), WINDOW, max(16, WINDOW_BYTES // (cap * (33 + 8 * gt.lobes)))))
    st = new_state(groups, window, cap, gt.lobes, roots.shape[1], light_groups, light_passes,
                   media is not None)
    cfg = CutConfig(float(settings.error_ratio), np.ascontiguousarray(floor, np.float64),
                    np.ascontiguousarray(np.broadcast_to(
                        np.asarray(0.0 if pixel_pairs is None else pixel_pairs, np.float64),
                        (groups,))), int(max(1, settings.max_cut)),
                    np.ascontiguousarray(roots, np.int64), LUMINANCE,
                    np.ascontiguousarray(gt.light_seed, np.int64),
                    int(gt.rep.shape[0]), PENDING, SPLITS, int(light_groups), bool(light_passes),
                    int(media is not None))
    gp = gather_points(points)
    occluded = np.zeros(0, np.bool_)
    transmittance = np.ones((0, 3))
    n = 0
    while True:
        n = refine_step(gp, gt, lights, tree, cfg, st, occluded, transmittance, n, cap)
        if n == 0 and st.counters[1] >= groups:
            break
        if n:
            rays = st.ray_origin[:n], st.ray_direction[:n], st.ray_tmax[:n], st.ray_time[:n]
            occluded = tracer.occluded(*rays)
            if media is not None:
                transmittance = media.transmittance(*rays, occluded)
    return CutResult(st.total, st.cut, st.error, st.rays,
                     st.group_total if light_groups else None,
                     st.pass_total if light_passes else None)


def shade_lightcuts(points: ShadingPoints, floor: np.ndarray, lights: LightArrays,
                    tree: LightNodes, light_tree: LightTree, tracer: Tracer,
                    settings: CutSettings, light_groups: int = 0,
                    light_passes: bool = False, media=None) -> CutResult:
    """Lightcuts (2005): one cut through the light tree per gather point
    (results per point), from the trees of light points that exist at the
    point's time instant; floor (P,) as for shade_cuts."""
    return shade_cuts(points, point_trees(points), floor, lights, tree, tracer, settings,
                      roots_at(light_tree, tree.new_id[light_tree.roots], points.time),
                      light_groups=light_groups, light_passes=light_passes, media=media)


def roots_at(tree: LightTree, roots: np.ndarray, time: np.ndarray) -> np.ndarray:
    """(len(time), roots): of the light-tree roots (tree.roots, numbered as
    in `roots`), those that gather points at the time instants `time` see
    (the always-existing trees and those of their instant), -1 elsewhere."""
    seen = (tree.root_time[None, :] < 0) | (tree.root_time[None, :] == time[:, None])
    return np.where(seen, roots[None, :], -1)
