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
from ..lights.points import LightPoints
from ..bsdf.microfacet import max_k
from ..sampling import frames
from ..scene import LUMINANCE
from ..trace.tracer import surface_steps

LightArrays = namedtuple("LightArrays", [
    "kind", "position", "normal", "intensity", "falloff_offset", "min_distance2",
    "spread_tan", "spread_norm", "spot_cos_half", "spot_to_local", "spot_smooth", "time"])
LightNodes = namedtuple("LightNodes", [
    "kind", "intensity", "centre", "half", "diagonal", "cone_frame", "cone_half", "emit_max",
    "falloff_min", "clamp_min", "left", "right", "rep"])
GatherPoints = namedtuple("GatherPoints", [
    "position", "normal", "geometric_normal", "wo", "alpha", "time", "steps", "terminator",
    "cutoff"])
GatherNodes = namedtuple("GatherNodes", [
    "lobes", "width", "strength", "weight", "centre", "half", "diagonal", "normal_frame",
    "normal_half", "mirror_frame", "mirror_half", "alpha_lo", "alpha_hi", "spec_scale", "k_max",
    "rep", "left", "right", "roots", "rep_set"])


def _f(x, shape=None):
    return np.ascontiguousarray(x if shape is None else np.broadcast_to(x, shape), np.float64)


def _i(x):
    return np.ascontiguousarray(x, np.int64)


def light_arrays(lights: LightPoints) -> LightArrays:
    return LightArrays(np.ascontiguousarray(lights.kind, np.int8), _f(lights.position),
                       _f(lights.normal), _f(lights.intensity), _f(lights.falloff_offset),
                       _f(lights.min_distance2), _f(lights.spread_tan), _f(lights.spread_norm),
                       _f(lights.spot_cos_half), _f(lights.spot_to_local), _f(lights.spot_smooth),
                       np.ascontiguousarray(lights.time, np.int32))


def light_nodes(tree: LightTree) -> LightNodes:
    half = 0.5 * (tree.hi - tree.lo)
    return LightNodes(np.ascontiguousarray(tree.kind, np.int8), _f(tree.intensity),
                      _f(0.5 * (tree.lo + tree.hi)), _f(half),
                      _f(2.0 * np.linalg.norm(half, axis=1)), _f(frames(tree.axis)),
                      _f(tree.half), _f(tree.emit_max), _f(tree.falloff_min),
                      _f(tree.clamp_min), _i(tree.left), _i(tree.right), _i(tree.rep))


def gather_points(points: ShadingPoints) -> GatherPoints:
    n = len(points)
    smooth = points.terminator is not None
    return GatherPoints(_f(points.position), _f(points.normal), _f(points.geometric_normal),
                        _f(points.wo), _f(points.alpha),
                        np.ascontiguousarray(points.time, np.int32),
                        _f(surface_steps(points.position, points.geometric_normal)),
                        _f(points.terminator if smooth else np.zeros((n, 3))),
                        _f(points.terminator_cutoff if smooth else np.zeros(n)))


def gather_weight(gather: GatherTree) -> np.ndarray:
    """(N, L, 3) the nodes' strengths weighted for luminance: what the pair
    bounds multiply the light nodes' intensities with."""
    return gather.strength * LUMINANCE


def gather_nodes(gather: GatherTree) -> GatherNodes:
    half = 0.5 * (gather.hi - gather.lo)
    if gather.glossy:
        cos_o = np.maximum(gather.cos_o_min, 1e-6)
        glossy = (_f(frames(gather.mirror_axis)), _f(gather.mirror_half), _f(gather.alpha_lo),
                  _f(gather.alpha_hi), _f(1.0 / (4.0 * cos_o)), _f(max_k(cos_o)))
    else:  # unread: the kernels test lobes == 3 first
        glossy = (np.zeros((1, 3, 3)),) + tuple(np.zeros(1) for _ in range(5))
    return GatherNodes(gather.strength.shape[1], gather.width, _f(gather.strength),
                       _f(gather_weight(gather)), _f(0.5 * (gather.lo + gather.hi)), _f(half),
                       _f(2.0 * np.linalg.norm(half, axis=1)), _f(frames(gather.normal_axis)),
                       _f(gather.normal_half), *glossy, _i(gather.rep), _i(gather.left),
                       _i(gather.right), _i(gather.roots), _i(gather.rep_set))
