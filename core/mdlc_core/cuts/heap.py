"""The strict max-heap lightcut of Walter et al. 2005, one gather point at a
time in plain Python: always refine the node of largest bound, stop when it
is under error_ratio x max(estimate, floor) or the cut is full. Slow; it is
the yardstick for the round-based refinement in cuts/refine.py (same
bounds, same representatives), used by tests and tools/bench_lightcuts.py.
"""
from __future__ import annotations

import heapq

import numpy as np

from ..gather.points import ShadingPoints
from ..gather.tree import point_trees
from ..lights.points import LightPoints
from ..lights.tree import LightTree
from ..settings import CutSettings
from ..trace.tracer import Tracer
from .bounds import NodeBounds, PairBounds
from .refine import PairTerms


def heap_cuts(points: ShadingPoints, floor: np.ndarray, lights: LightPoints, tree: LightTree,
              node_bounds: NodeBounds, tracer: Tracer, settings: CutSettings,
              which: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Radiance (K, 3) and cut sizes (K,) of the gather points `which`."""
    pairs = PairTerms(points, lights, tracer)
    gather = point_trees(points)
    bound = PairBounds(gather, node_bounds)
    radiance = np.zeros((len(which), 3))
    sizes = np.zeros(len(which), np.int64)
    for k, gi in enumerate(which):
        g1 = np.array([gi])
        rep = tree.rep[points.rep_set[gi] % len(tree.rep)]

        def terms(node):
            return pairs.visible_terms(g1, rep[[node]])[0][0]

        def push(heap, node, u):
            if tree.left[node] >= 0:
                heapq.heappush(heap, (-bound(gather.roots[g1], np.array([node]))[0], int(node), u))

        total = np.zeros((3, points.lobes))
        heap, size = [], 0
        for root in tree.roots:
            u = terms(root)
            total += np.outer(tree.intensity[root], u)
            size += 1
            push(heap, root, u)
        weight = bound.weight[gather.roots[gi]]
        while heap and size < settings.max_cut:
            worst, node, u = heap[0]
            estimate = np.einsum("cl,lc->", total, weight)
            if -worst <= settings.error_ratio * max(estimate, floor[gi]):
                break
            heapq.heappop(heap)
            left, right = tree.left[node], tree.right[node]
            kept, new = (left, right) if rep[left] == rep[node] else (right, left)
            u_new = terms(new)
            total += np.outer(tree.intensity[new], u_new - u)
            size += 1
            push(heap, kept, u)
            push(heap, new, u_new)
        radiance[k] = np.einsum("cl,lc->c", total, points.coefficient[gi])
        sizes[k] = size
    return radiance, sizes
