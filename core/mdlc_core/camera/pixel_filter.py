"""Pixel reconstruction filter with Cycles' shapes (intern/cycles/scene/film.cpp).

Cycles importance-samples its filter; we use filter-weighted stratified
samples over the whole footprint instead. The expected pixel value is the
same, but for Blackman-Harris only about a quarter of the samples' weight
is effective ((mean f)^2 / mean f^2 per axis, squared), so edges are
noisier than Cycles' at equal samples. The 2-D filter is separable,
f(x) f(y), as in Cycles.
"""
from __future__ import annotations

import numpy as np


def blackman_harris(v: np.ndarray, width: float) -> np.ndarray:
    """Cycles' filter_func_blackman_harris over v in [-width/2, width/2]."""
    v = 2.0 * np.pi * (v / width + 0.5)
    return 0.35875 - 0.48829 * np.cos(v) + 0.14128 * np.cos(2 * v) - 0.01168 * np.cos(3 * v)


class PixelFilter:
    """kind: 'BLACKMAN_HARRIS', 'GAUSSIAN' or 'BOX'; width: Blender's
    filter_size in pixels. `support` is the footprint's full width in pixels."""

    def __init__(self, kind: str = "BLACKMAN_HARRIS", width: float = 1.5):
        self.kind = kind
        self.width = max(float(width), 1e-3)
        if kind == "BLACKMAN_HARRIS":
            self.support = 2.0 * self.width  # Cycles doubles the width for this filter
        elif kind == "GAUSSIAN":
            self.support = 3.0 * self.width  # and triples it for the Gaussian
        else:
            self.support = self.width

    def profile(self, x: np.ndarray) -> np.ndarray:
        """1-D filter value at offsets x (pixels) inside the support."""
        if self.kind == "BLACKMAN_HARRIS":
            return np.maximum(blackman_harris(x, self.support), 0.0)
        if self.kind == "GAUSSIAN":
            return np.exp(-2.0 * (x * 6.0 / self.support) ** 2)
        return np.ones_like(x)

    def weights(self, ox: np.ndarray, oy: np.ndarray) -> np.ndarray:
        """Separable filter value f(ox) f(oy) at offsets in pixels (0 outside)."""
        half = self.support / 2
        inside = (np.abs(ox) <= half) & (np.abs(oy) <= half)
        return np.where(inside, self.profile(ox) * self.profile(oy), 0.0)
