"""Pixel reconstruction filter with Cycles' shapes (intern/cycles/scene/film.cpp).

Samples are drawn per axis (the 2-D filter is separable, f(x) f(y), as in
Cycles) from a defensive mixture: 70% the filter's own profile, as Cycles
importance-samples it, and 30% uniform over the support, each sample
weighted by f / density and the weights normalised per pixel. Pure filter
sampling leaves the faint pixels beside a silhouette against black (lit
only through the filter's tails) with a few samples each; pure uniform
sampling wastes about three quarters of the weight on Blackman-Harris. At
64x36 and 1024 samples against Cycles at 4096, the mixture measures 2.80%
and 2.19% on the deforming and rotating motion scenes, filter sampling
alone 3.30% and 3.81%, Cycles itself at 1024 samples 2.83% and 2.22%.
"""
from __future__ import annotations

import numpy as np


def blackman_harris(v: np.ndarray, width: float) -> np.ndarray:
    """Cycles' filter_func_blackman_harris over v in [-width/2, width/2]."""
    v = 2.0 * np.pi * (v / width + 0.5)
    return 0.35875 - 0.48829 * np.cos(v) + 0.14128 * np.cos(2 * v) - 0.01168 * np.cos(3 * v)


TABLE_SIZE = 1024  # steps of the 1-D cumulative table (Cycles uses 1024 too)
UNIFORM_SHARE = 0.3  # of the sampling density spread evenly over the support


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
        # The sampling table, built once: the profile's mean over the
        # support and the mixture's cumulative distribution on a grid.
        self._grid = np.linspace(-self.support / 2, self.support / 2, TABLE_SIZE + 1)
        self._mean = self.profile(self._grid).mean()
        g = self._density(self._grid)
        cdf = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]))])
        self._cdf = cdf / cdf[-1]

    def profile(self, x: np.ndarray) -> np.ndarray:
        """1-D filter value at offsets x (pixels) inside the support."""
        if self.kind == "BLACKMAN_HARRIS":
            return np.maximum(blackman_harris(x, self.support), 0.0)
        if self.kind == "GAUSSIAN":
            return np.exp(-2.0 * (x * 6.0 / self.support) ** 2)
        return np.ones_like(x)

    def sample(self, u: np.ndarray) -> np.ndarray:
        """Offsets in pixels inside the support, distributed as the mixture
        density (monotone in u, so stratified u stay stratified), for
        uniform u in [0, 1)."""
        if self.kind == "BOX":
            return (u - 0.5) * self.support
        return np.interp(u, self._cdf, self._grid)

    def sample_weight(self, x: np.ndarray) -> np.ndarray:
        """f(x) / density(x) of offsets drawn by `sample` (up to a constant
        factor; normalise per pixel)."""
        if self.kind == "BOX":
            return np.ones_like(x)
        return self.profile(x) / self._density(x)

    def _density(self, x: np.ndarray) -> np.ndarray:
        """The sampling density at x, up to a constant factor: the profile
        over its mean on the support, mixed with a constant."""
        return (1 - UNIFORM_SHARE) * self.profile(x) / self._mean + UNIFORM_SHARE
