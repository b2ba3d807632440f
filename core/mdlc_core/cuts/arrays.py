"""The flat arrays the compiled kernels read, as namedtuples (numba passes
them as records of arrays): light points, light-tree nodes, gather points
and gather-tree nodes, with every dtype fixed (float64, int64, int8/int32
where stated) so one compiled version serves every scene.

Built once per render for the lights (`light_arrays`, `light_nodes`) and per
band for the gather side (`gather_points`, `gather_nodes`).
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np

from ..gather.points import ShadingPoints
from ..gather.tree import GatherTree
from ..lights.tree import LightTree
from ..lights.points import VPL_SOURCE, LightPoints
from ..bsdf.microfacet import max_k
from ..sampling import frames, hash_uniform
from ..scene import LUMINANCE
from ..jit import jit
from ..trace.tracer import surface_steps

# Light points: one row of `point` per light point (what a pair term reads,
# in two cache lines), columns:
L_POSITION, L_NORMAL, L_FALLOFF, L_MIN_D2, L_SPREAD_TAN, L_SPREAD_NORM = 0, 3, 6, 7, 8, 9
L_SPOT_COS, L_SPOT_SMOOTH, L_KIND, L_TIME, L_PHASE_G, L_BOUNCE = 10, 11, 12, 13, 14, 15
LightArrays = namedtuple("LightArrays", ["point", "spot_to_local", "intensity", "group",
                                         "indirect"])
# Light-tree nodes: one row of `node` per node (what a pair bound reads),
# columns:
N_CENTRE, N_HALF, N_INTENSITY, N_FALLOFF, N_CLAMP, N_CONE_COS = 0, 3, 6, 9, 10, 11
N_EMIT, N_DIAGONAL, N_KIND, N_PHASE_LO, N_CONE_SIN = 12, 13, 14, 15, 16
N_COLUMNS = 17
LightNodes = namedtuple("LightNodes", ["node", "cone_frame", "child", "left_share", "rep",
                                       "new_id"])
# A cut draws a light node's representative (cuts/refine.py) by a walk of
# WALK_LEVELS levels seeded per pixel, then takes one of the REP_SETS
# representatives stored for the node it reached.
WALK_LEVELS, REP_SETS = 4, 8
GatherPoints = namedtuple("GatherPoints", [
    "position", "normal", "geometric_normal", "wo", "alpha", "time", "steps", "terminator",
    "cutoff", "chain", "volume", "phase_g", "bounce_limit"])
GatherNodes = namedtuple("GatherNodes", [
    "lobes", "width", "strength", "weight", "centre", "half", "diagonal", "normal_frame",
    "normal_half", "normal_cos", "normal_sin", "mirror_frame", "mirror_half", "mirror_cos",
    "mirror_sin", "alpha_lo", "alpha_hi", "spec_scale", "k_max",
    "phase_lo", "phase_hi", "surface", "rep", "left", "right", "roots", "light_seed"])


def _f(x):
    return np.ascontiguousarray(x, np.float64)


def _i(x):
    return np.ascontiguousarray(x, np.int64)


def light_arrays(lights: LightPoints) -> LightArrays:
    """point (M, 16) float64 with the L_* columns (kind and time as floats),
    spot_to_local (M, 3, 3), intensity (M, 3), group (M,) light groups,
    indirect (M,) int8, 1 for VPLs (their light is indirect light)."""
    point = np.zeros((len(lights), 16))
    point[:, L_POSITION:L_POSITION + 3] = lights.position
    point[:, L_NORMAL:L_NORMAL + 3] = lights.normal
    point[:, L_FALLOFF] = lights.falloff_offset
    point[:, L_MIN_D2] = lights.min_distance2
    point[:, L_SPREAD_TAN] = lights.spread_tan
    point[:, L_SPREAD_NORM] = lights.spread_norm
    point[:, L_SPOT_COS] = lights.spot_cos_half
    point[:, L_SPOT_SMOOTH] = lights.spot_smooth
    point[:, L_KIND] = lights.kind
    point[:, L_TIME] = lights.time
    point[:, L_PHASE_G] = lights.phase_g
    point[:, L_BOUNCE] = lights.bounce
    return LightArrays(point, _f(lights.spot_to_local), _f(lights.intensity), _i(lights.group),
                       np.ascontiguousarray(lights.source == VPL_SOURCE, np.int8))


@jit
def _preorder(left, right, roots, order, stack):
    """order[k] = the k-th node of a depth-first walk of every tree (a
    node, then its left subtree, then its right one); returns the count.
    stack: scratch of len(left) + 1."""
    k = 0
    for r in roots:
        top = 0
        stack[0] = r
        while top >= 0:
            node = stack[top]
            top -= 1
            order[k] = node
            k += 1
            if left[node] >= 0:
                stack[top + 1] = right[node]
                stack[top + 2] = left[node]
                top += 2
    return k


def light_nodes(tree: LightTree) -> LightNodes:
    """The light tree renumbered depth first (a cut descends from the roots,
    so a node's children sit next to it in memory): node (N, N_COLUMNS)
    float64 with the N_* columns (box centre and half extents, summed
    intensity, smallest falloff offset and distance clamp, the cosine and
    sine of the emission cone's half-angle (bounds.widen), largest emission
    factor (OMNI: the largest phase |g|), box diagonal,
    kind, the smallest phase |g| of OMNI nodes), cone_frame (N, 3, 3) of
    the emission cones, child (N, 2) (-1: a leaf; the first child is the
    next node, its subtree ends where the second's starts), left_share (N,)
    the first child's share of the node's luminance, rep (N, REP_SETS)
    int32 light points (indices as in LightPoints) under the node, each set
    drawn in proportion to luminance (the first child's with probability
    left_share, by hash_uniform(set, 2, node, 0)); a leaf's are its light
    point. new_id (len(tree),)
    the new number of each node of the tree (-1 for nodes under no root:
    lights of zero power, left out; light point i is tree node i)."""
    order = np.zeros(len(tree), np.int64)
    n = _preorder(_i(tree.left), _i(tree.right), _i(tree.roots), order,
                  np.zeros(len(tree) + 1, np.int64))
    order = order[:n]
    new_id = np.full(len(tree), -1, np.int64)
    new_id[order] = np.arange(n)
    half = 0.5 * (tree.hi - tree.lo)[order]
    node = np.zeros((n, N_COLUMNS))
    node[:, N_CENTRE:N_CENTRE + 3] = 0.5 * (tree.lo + tree.hi)[order]
    node[:, N_HALF:N_HALF + 3] = half
    node[:, N_INTENSITY:N_INTENSITY + 3] = tree.intensity[order]
    node[:, N_FALLOFF] = tree.falloff_min[order]
    node[:, N_CLAMP] = tree.clamp_min[order]
    node[:, N_CONE_COS] = np.cos(tree.half[order])
    node[:, N_CONE_SIN] = np.sin(tree.half[order])
    node[:, N_EMIT] = tree.emit_max[order]
    node[:, N_DIAGONAL] = 2.0 * np.linalg.norm(half, axis=1)
    node[:, N_KIND] = tree.kind[order]
    node[:, N_PHASE_LO] = tree.phase_lo[order]
    left, right = tree.left[order], tree.right[order]
    inner = left >= 0
    child = np.stack([np.where(inner, new_id[left], -1),
                      np.where(inner, new_id[right], -1)], axis=1)
    lum = tree.lum[order]
    share = np.where(inner, tree.lum[np.maximum(left, 0)] / np.where(lum > 0, lum, 1.0), 0.0)
    light = np.where(inner, -1, order)  # leaves are the tree's first nodes, one per light point
    child, share = _i(child), _f(share)
    rep = np.zeros((n, REP_SETS), np.int32)
    _representatives(child, share, light, rep)
    return LightNodes(node, _f(frames(tree.axis[order])), child, share, rep, new_id)


@jit
def _representatives(child, share, light, rep):
    """rep (N, R): a leaf's light point; an inner node's set r, that of its
    first child when hash_uniform(r, 2, node, 0) < its share, else the
    second's (children come after their parent, so a backward pass)."""
    for b in range(len(child) - 1, -1, -1):
        for r in range(rep.shape[1]):
            if child[b, 0] < 0:
                rep[b, r] = light[b]
            elif hash_uniform(r, 2, b, 0) < share[b]:
                rep[b, r] = rep[child[b, 0], r]
            else:
                rep[b, r] = rep[child[b, 1], r]


def gather_points(points: ShadingPoints) -> GatherPoints:
    n = len(points)
    smooth = points.terminator is not None
    return GatherPoints(_f(points.position), _f(points.normal), _f(points.geometric_normal),
                        _f(points.wo), _f(points.alpha),
                        np.ascontiguousarray(points.time, np.int32),
                        _f(surface_steps(points.position, points.geometric_normal)),
                        _f(points.terminator if smooth else np.zeros((n, 3))),
                        _f(points.terminator_cutoff if smooth else np.zeros(n)),
                        np.ascontiguousarray(points.chain, np.int8),
                        np.ascontiguousarray(points.volume, np.int8), _f(points.phase_g),
                        np.ascontiguousarray(points.bounce_limit, np.int32))


def gather_weight(gather: GatherTree) -> np.ndarray:
    """(N, L, 3) the nodes' strengths weighted for luminance: what the pair
    bounds multiply the light nodes' intensities with."""
    return gather.strength * LUMINANCE


def gather_nodes(gather: GatherTree) -> GatherNodes:
    """The gather tree's nodes for the kernels: cone half-angles (radians)
    with their cosines and sines (bounds.widen); spec_scale is 0 for nodes
    whose specular strengths are all zero (the bounds and pair terms then
    skip the GGX lobes)."""
    half = 0.5 * (gather.hi - gather.lo)
    normal_half = np.maximum(gather.normal_half, 0.0)
    if gather.glossy:
        shiny = (gather.surface > 0) & (gather.strength[:, 1:] > 0).any(axis=(1, 2))
        cos_o = np.where(shiny, np.maximum(gather.cos_o_min, 1e-6), 1.0)
        mirror_half = np.maximum(gather.mirror_half, 0.0)
        glossy = (_f(frames(gather.mirror_axis)), _f(mirror_half), _f(np.cos(mirror_half)),
                  _f(np.sin(mirror_half)), _f(np.where(shiny, gather.alpha_lo, 1.0)),
                  _f(np.where(shiny, gather.alpha_hi, 1.0)),
                  _f(np.where(shiny, 1.0 / (4.0 * cos_o), 0.0)), _f(max_k(cos_o)))
    else:  # unread: the kernels test lobes == 3 first
        glossy = (np.zeros((1, 3, 3)),) + tuple(np.zeros(1) for _ in range(7))
    return GatherNodes(gather.strength.shape[1], gather.width, _f(gather.strength),
                       _f(gather_weight(gather)), _f(0.5 * (gather.lo + gather.hi)), _f(half),
                       _f(2.0 * np.linalg.norm(half, axis=1)), _f(frames(gather.normal_axis)),
                       _f(normal_half), _f(np.cos(normal_half)), _f(np.sin(normal_half)),
                       *glossy,
                       _f(np.where(gather.phase_hi >= 0, gather.phase_lo, -1.0)),
                       _f(gather.phase_hi), _i(gather.surface), _i(gather.rep), _i(gather.left),
                       _i(gather.right), _i(gather.roots), _i(gather.light_seed))
