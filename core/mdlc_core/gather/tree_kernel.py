"""The compiled build of gather trees (gather/tree.py holds the layout):
per group, a kd split of its gather points, then the nodes' bounds from
the leaves up, then the effective children that skip one-child nodes.

Groups are independent and built one after another into arrays the
caller allocates (the kernels allocate nothing). A node's points split
first by kind, surface points from volume points, when both children can
hold their share (a subtree of capacity c, a power of two, holds c / 2 on
each side), else at the median of the widest axis of their 6-D keys:
ceil(m / 2) of m points to the left, floor(m / 2) to the right, both
within c / 2. Splitting by kind first keeps fog pixels' cuts small: a
cluster of both kinds is bounded by the larger of a cosine and a phase
function over the union of their boxes. Representative
draws use a counter-based hash of (seed, group, node, set), so the build
needs no random stream and is the same in any order.
"""
from __future__ import annotations

import math

import numpy as np

from ..jit import inline, jit
from ..sampling import hash_uniform

EMPTY = -1.0  # cone half-angle of an empty node


@inline
def _select(perm, key, axis, lo, hi, nth):
    """Reorder perm[lo:hi] so that perm[nth] holds the point whose key
    value on `axis` would be there sorted, smaller or equal ones before it
    and larger or equal ones after (quickselect, median-of-three pivots)."""
    while hi - lo > 1:
        mid = (lo + hi - 1) >> 1
        a, b, c = key[perm[lo], axis], key[perm[mid], axis], key[perm[hi - 1], axis]
        pivot = max(min(a, b), min(max(a, b), c))
        i, j = lo, hi - 1
        while i <= j:
            while key[perm[i], axis] < pivot:
                i += 1
            while key[perm[j], axis] > pivot:
                j -= 1
            if i <= j:
                perm[i], perm[j] = perm[j], perm[i]
                i += 1
                j -= 1
        if nth <= j:
            hi = j + 1
        elif nth >= i:
            lo = i
        else:
            return


@inline
def _kd_leaves(perm, key, volume, start, m, size, stack, leaf_point):
    """Place the m points perm[start:start + m] in the leaf slots of one
    group's heap (leaf_point[k] = point of leaf slot size + k, -1 empty).
    A node holding both surface and volume points (volume (P,)) splits
    them apart when its children's capacity allows (their bounds differ
    in kind: a cosine, a phase function), else at the median."""
    for k in range(size):
        leaf_point[k] = -1
    if m == 0:
        return
    stack[0, 0], stack[0, 1], stack[0, 2] = 1, start, start + m  # node, its points' range
    top = 1
    while top > 0:
        top -= 1
        node, lo, hi = stack[top, 0], stack[top, 1], stack[top, 2]
        if hi - lo == 1:  # the leftmost leaf slot below node
            while node < size:
                node *= 2
            leaf_point[node - size] = perm[lo]
            continue
        m = hi - lo
        cap = size
        t = node
        while t > 1:
            t >>= 1
            cap >>= 1
        surface = 0
        for t in range(lo, hi):
            if not volume[perm[t]]:
                surface += 1
        if 0 < surface < m and m - cap // 2 <= surface <= cap // 2:
            i, j = lo, hi - 1  # surface points first, then volume points
            while i < j:
                if not volume[perm[i]]:
                    i += 1
                elif volume[perm[j]]:
                    j -= 1
                else:
                    perm[i], perm[j] = perm[j], perm[i]
            half = lo + surface
        else:
            axis, widest = 0, -1.0
            for d in range(key.shape[1]):
                low, high = math.inf, -math.inf
                for t in range(lo, hi):
                    v = key[perm[t], d]
                    low = min(low, v)
                    high = max(high, v)
                if high - low > widest:
                    axis, widest = d, high - low
            half = lo + (m + 1) // 2
            _select(perm, key, axis, lo, hi, half - 1)
        stack[top, 0], stack[top, 1], stack[top, 2] = 2 * node, lo, half
        stack[top + 1, 0], stack[top + 1, 1], stack[top + 1, 2] = 2 * node + 1, half, hi
        top += 2


@inline
def _merge_cone(ax, hx, a, b, i):
    """ax[i], hx[i] = the smallest cone around the cones of nodes a and b
    (half-angle EMPTY: no cone)."""
    ha, hb = hx[a], hx[b]
    if ha < 0.0:
        ax[i, 0], ax[i, 1], ax[i, 2], hx[i] = ax[b, 0], ax[b, 1], ax[b, 2], hb
        return
    if hb < 0.0:
        ax[i, 0], ax[i, 1], ax[i, 2], hx[i] = ax[a, 0], ax[a, 1], ax[a, 2], ha
        return
    cos_t = min(max(ax[a, 0] * ax[b, 0] + ax[a, 1] * ax[b, 1] + ax[a, 2] * ax[b, 2], -1.0), 1.0)
    theta = math.acos(cos_t)
    if theta + hb <= ha:
        ax[i, 0], ax[i, 1], ax[i, 2], hx[i] = ax[a, 0], ax[a, 1], ax[a, 2], ha
        return
    if theta + ha <= hb:
        ax[i, 0], ax[i, 1], ax[i, 2], hx[i] = ax[b, 0], ax[b, 1], ax[b, 2], hb
        return
    half = min(0.5 * (ha + hb + theta), math.pi)
    px = ax[b, 0] - ax[a, 0] * cos_t
    py = ax[b, 1] - ax[a, 1] * cos_t
    pz = ax[b, 2] - ax[a, 2] * cos_t
    pn = math.sqrt(px * px + py * py + pz * pz)
    if pn > 1e-12 and half < math.pi:  # rotate a's axis towards b's by half - ha
        c, s = math.cos(half - ha), math.sin(half - ha) / pn
        x, y, z = ax[a, 0] * c + px * s, ax[a, 1] * c + py * s, ax[a, 2] * c + pz * s
    else:
        x, y, z = ax[a, 0], ax[a, 1], ax[a, 2]
    norm = max(math.sqrt(x * x + y * y + z * z), 1e-30)
    ax[i, 0], ax[i, 1], ax[i, 2], hx[i] = x / norm, y / norm, z / norm, half


@jit
def build_nodes(key, position, normal, coefficient, volume, phase_g, mirror, alpha, cos_o,
                luminance, start, counts, size, seed, perm, stack, leaf_point, eff,
                lo, hi, strength, lum, count, n_axis, n_half, m_axis, m_half, a_lo, a_hi,
                c_min, phase_lo, phase_hi, surface, rep, left, right, roots):
    """Fill the flat node arrays of gather/tree.GatherTree (N = groups x 2
    size, prefilled with the empty node's values) for the points grouped
    by start/counts (groups,), keys key (P, 6); perm (P,) a work copy of
    the point indices, stack (64, 3), leaf_point (size,) and eff (2 size,)
    work arrays.
    mirror, alpha, cos_o describe glossy points (m_axis has rows only when
    coefficient has 3 lobes)."""
    width = 2 * size
    lobes = coefficient.shape[1]
    glossy = lobes == 3
    sets = rep.shape[0]
    for g in range(len(counts)):
        base = g * width
        _kd_leaves(perm, key, volume, start[g], counts[g], size, stack, leaf_point)
        for k in range(size):
            j = leaf_point[k]
            i = base + size + k
            if j < 0:
                continue
            for d in range(3):
                lo[i, d] = position[j, d]
                hi[i, d] = position[j, d]
            s = 0.0
            for lobe in range(lobes):
                for c in range(3):
                    strength[i, lobe, c] = coefficient[j, lobe, c]
                    s += coefficient[j, lobe, c] * luminance[c]
            lum[i] = s
            count[i] = 1
            is_volume = volume[j]
            if is_volume:
                phase_lo[i] = phase_g[j]
                phase_hi[i] = phase_g[j]
            else:
                surface[i] = 1
            if not is_volume or phase_g[j] > 0.0:  # isotropic points have no axis
                for d in range(3):
                    n_axis[i, d] = normal[j, d]
                n_half[i] = 0.0
            if glossy and not is_volume:  # volume points have no glossy lobe
                for d in range(3):
                    m_axis[i, d] = mirror[j, d]
                m_half[i] = 0.0
                a_lo[i] = alpha[j]
                a_hi[i] = alpha[j]
                c_min[i] = cos_o[j]
            for r in range(sets):
                rep[r, i] = j
        for node in range(size - 1, 0, -1):
            i, a, b = base + node, base + 2 * node, base + 2 * node + 1
            for d in range(3):
                lo[i, d] = min(lo[a, d], lo[b, d])
                hi[i, d] = max(hi[a, d], hi[b, d])
            for lobe in range(lobes):
                for c in range(3):
                    strength[i, lobe, c] = strength[a, lobe, c] + strength[b, lobe, c]
            lum[i] = lum[a] + lum[b]
            count[i] = count[a] + count[b]
            phase_lo[i] = min(phase_lo[a], phase_lo[b])
            phase_hi[i] = max(phase_hi[a], phase_hi[b])
            surface[i] = surface[a] + surface[b]
            _merge_cone(n_axis, n_half, a, b, i)
            if glossy:
                _merge_cone(m_axis, m_half, a, b, i)
                a_lo[i] = min(a_lo[a], a_lo[b])
                a_hi[i] = max(a_hi[a], a_hi[b])
                c_min[i] = min(c_min[a], c_min[b])
            if count[i] == 0:
                continue
            # a child keeps its parent's representative with probability
            # strength_child / strength_parent (in luminance; by count if dark)
            share = lum[a] / lum[i] if lum[i] > 0.0 else count[a] / count[i]
            for r in range(sets):
                rep[r, i] = rep[r, a] if hash_uniform(seed, g, node, r) < share else rep[r, b]
        # effective nodes: a node with one non-empty child stands for that child
        for node in range(size, width):
            eff[node] = base + node if count[base + node] > 0 else -1
        for node in range(size - 1, 0, -1):
            ea, eb = eff[2 * node], eff[2 * node + 1]
            if ea >= 0 and eb >= 0:
                left[base + node] = ea
                right[base + node] = eb
                eff[node] = base + node
            else:
                eff[node] = max(ea, eb)
        roots[g] = eff[1]
        for i in range(base, base + width):
            if count[i] == 0:  # never referenced; finite for the bound arrays
                for d in range(3):
                    lo[i, d] = 0.0
                    hi[i, d] = 0.0
