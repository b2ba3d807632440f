"""Pixel reconstruction filter, importance-sampled as Cycles does
(intern/cycles/scene/film.cpp): a separable 1-D filter whose inverse CDF maps
uniform numbers to offsets from the pixel centre, so every sample carries the
same weight."""
from __future__ import annotations

import numpy as np

_TABLE = 1024


def blackman_harris(v: np.ndarray, width: float) -> np.ndarray:
    """Cycles' filter_func_blackman_harris over v in [-width/2, width/2]."""
    v = 2.0 * np.pi * (v / width + 0.5)
    return 0.35875 - 0.48829 * np.cos(v) + 0.14128 * np.cos(2 * v) - 0.01168 * np.cos(3 * v)


class PixelFilter:
    """kind: 'BLACKMAN_HARRIS', 'GAUSSIAN' or 'BOX'; width: Blender's filter_size
    in pixels."""

    def __init__(self, kind: str = "BLACKMAN_HARRIS", width: float = 1.5):
        self.kind = kind
        self.width = float(width)
        if kind == "BOX" or width <= 0:
            self.support = max(self.width, 1e-6)
            self._inverse = None
            return
        if kind == "BLACKMAN_HARRIS":
            support = 2.0 * self.width  # Cycles doubles the width for this filter
            func = lambda x: blackman_harris(x, support)
        else:
            support = 3.0 * self.width  # Gaussian: Cycles uses a 3x support
            func = lambda x: np.exp(-2.0 * (x * 6.0 / support) ** 2)
        self.support = support
        x = np.linspace(-support / 2, support / 2, 4 * _TABLE + 1)
        f = np.maximum(func(x), 0.0)
        cdf = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]))])
        cdf /= cdf[-1]
        self._inverse = (cdf, x)

    def offsets(self, u: np.ndarray) -> np.ndarray:
        """Uniform numbers in [0, 1) to offsets in pixels from the centre."""
        if self._inverse is None:
            return (u - 0.5) * self.support
        cdf, x = self._inverse
        return np.interp(u, cdf, x)
