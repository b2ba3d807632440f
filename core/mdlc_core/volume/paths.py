"""Light paths through media (the VPL tracer's part, lights/vpl.py): each
segment of a light path either scatters in the media it crosses or
reaches the surface at its end, chosen with the probability of scattering
before it, P = 1 - exp(-mean optical depth); a scattering path leaves a
volume VPL there (an OMNI light point of intensity Phi_s / (4 pi) times
the phase function's lobe about the path's direction, LightPoints.phase_g)
and continues in a direction drawn from the Henyey-Greenstein phase
function; a path reaching the surface carries Phi T / (1 - P).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sampling import to_frames
from .tracing import MediaTracer


@dataclass
class SegmentFates:
    """Per light-path segment (N,): scatter (bool) whether it scatters in a
    medium, at position (N, 3), with the scattered flux factor (N, 3) and
    anisotropy g (N,); for the others, surface_factor (N, 3) the flux
    factor of reaching the segment's end."""
    scatter: np.ndarray
    position: np.ndarray
    scatter_factor: np.ndarray
    anisotropy: np.ndarray
    surface_factor: np.ndarray


def segment_fates(media: MediaTracer, origin, direction, end, time, gen) -> SegmentFates:
    """Where light-path segments (origin, unit direction, end distance (inf:
    none)) scatter, drawn with gen."""
    n = len(origin)
    u = gen.random((n, 2))
    through, _, dist, weight, g = media.eye_segments(origin, direction, end, time, u[:, :1])
    with np.errstate(divide="ignore"):
        mean_depth = -np.log(np.maximum(through, 0.0)).mean(axis=1)
    p = -np.expm1(-mean_depth)  # probability of scattering before the end
    scatter = (u[:, 1] < p) & np.isfinite(dist[:, 0])
    safe_p = np.where(p > 0, p, 1.0)[:, None]
    reach = np.where((p < 1)[:, None], through / np.where(p < 1, 1.0 - p, 1.0)[:, None], 0.0)
    position = origin + np.where(scatter, dist[:, 0], 0.0)[:, None] * direction
    return SegmentFates(scatter, position, weight[:, 0] / safe_p, g[:, 0], reach)


def phase_directions(direction: np.ndarray, g: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Directions (N, 3) scattered from the unit propagation directions by
    the Henyey-Greenstein phase function of anisotropy g (N,), from uniform
    numbers u (N, 2)."""
    small = np.abs(g) < 1e-3
    gs = np.where(small, 0.5, g)
    s = (1.0 - gs * gs) / (1.0 - gs + 2.0 * gs * u[:, 0])
    cos = np.where(small, 1.0 - 2.0 * u[:, 0], (1.0 + gs * gs - s * s) / (2.0 * gs))
    cos = np.clip(cos, -1.0, 1.0)
    sin = np.sqrt(np.maximum(1.0 - cos * cos, 0.0))
    phi = 2.0 * np.pi * u[:, 1]
    local = np.stack([sin * np.cos(phi), sin * np.sin(phi), cos], axis=1)
    return to_frames(local, direction)
