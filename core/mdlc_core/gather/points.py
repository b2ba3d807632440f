"""Gather points as the light sums see them (ShadingPoints: position,
normals, lobe weights, representative set, time instant), and how the eye
samples that hit a rough surface become them (shading_points)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..passes import NO_CHAIN
from .eye import EyeSamples

NO_LIMIT = 1 << 30  # ShadingPoints.bounce_limit of points that see all light


@dataclass
class ShadingPoints:
    """P gather points to light: position, normal (shading, facing the eye),
    geometric_normal, wo (unit, towards the eye) (P, 3); alpha (P,) GGX
    roughness; coefficient (P, L, 3) RGB weight of each lobe's term: L = 1
    (diffuse only) or 3 (diffuse, specular F0, specular white); light_seed (P,)
    the seed of the light representatives its cuts draw (cuts/refine.py); time
    (P,) its time instant (shadow rays are traced then); terminator (P, 3)
    and terminator_cutoff (P,): where shadow rays of smooth-shaded surfaces
    start near the terminator (trace/shadow.py; None: flat, no offset);
    chain (P,) int8 the kind of the specular bounce the eye ray met first
    (EyeSamples.chain; passes.NO_CHAIN: none; passes.VOLUME: a volume
    point seen directly), for the light passes; volume (P,) bool, a point
    in a medium (gather/volume points: `normal` is then its phase axis,
    the eye ray's direction for forward scattering, its reverse for
    backward, zero for an isotropic medium, and the diffuse lobe's term is
    the phase function's ratio to isotropic, media.phase_ratio) with
    phase_g (P,) its |anisotropy|; bounce_limit (P,) int32 the most
    bounces a light point's light may have made to count at the point
    (LightPoints.bounce; NO_LIMIT for eye gather points, less for the
    clamp's compensation points, gather/compensation.py)."""
    position: np.ndarray
    normal: np.ndarray
    geometric_normal: np.ndarray
    wo: np.ndarray
    alpha: np.ndarray
    coefficient: np.ndarray
    light_seed: np.ndarray | None = None
    time: np.ndarray | None = None
    terminator: np.ndarray | None = None
    terminator_cutoff: np.ndarray | None = None
    chain: np.ndarray | None = None
    volume: np.ndarray | None = None
    phase_g: np.ndarray | None = None
    bounce_limit: np.ndarray | None = None

    def __post_init__(self):
        if self.light_seed is None:
            self.light_seed = np.zeros(len(self.position), np.int64)
        if self.time is None:
            self.time = np.zeros(len(self.position), np.int32)
        if self.chain is None:
            self.chain = np.full(len(self.position), NO_CHAIN, np.int8)
        if self.volume is None:
            self.volume = np.zeros(len(self.position), bool)
        if self.phase_g is None:
            self.phase_g = np.zeros(len(self.position))
        if self.bounce_limit is None:
            self.bounce_limit = np.full(len(self.position), NO_LIMIT, np.int32)

    def __len__(self) -> int:
        return len(self.position)

    def subset(self, idx: np.ndarray) -> "ShadingPoints":
        smooth = self.terminator is not None
        return ShadingPoints(self.position[idx], self.normal[idx], self.geometric_normal[idx],
                             self.wo[idx], self.alpha[idx], self.coefficient[idx],
                             self.light_seed[idx], self.time[idx],
                             self.terminator[idx] if smooth else None,
                             self.terminator_cutoff[idx] if smooth else None,
                             self.chain[idx], self.volume[idx], self.phase_g[idx],
                             self.bounce_limit[idx])

    @staticmethod
    def concatenate(a: "ShadingPoints", b: "ShadingPoints") -> "ShadingPoints":
        """a's points then b's, with as many lobes as the one with more
        (missing lobes weigh zero)."""
        lobes = max(a.lobes, b.lobes)

        def coefficient(p):
            c = np.zeros((len(p), lobes, 3))
            c[:, :p.lobes] = p.coefficient
            return c
        smooth = a.terminator is not None or b.terminator is not None

        def terminator(p):
            return p.terminator if p.terminator is not None else np.zeros((len(p), 3))

        def cutoff(p):
            return p.terminator_cutoff if p.terminator is not None else np.zeros(len(p))
        join = np.concatenate
        return ShadingPoints(
            join([a.position, b.position]), join([a.normal, b.normal]),
            join([a.geometric_normal, b.geometric_normal]), join([a.wo, b.wo]),
            join([a.alpha, b.alpha]), join([coefficient(a), coefficient(b)]),
            join([a.light_seed, b.light_seed]), join([a.time, b.time]),
            join([terminator(a), terminator(b)]) if smooth else None,
            join([cutoff(a), cutoff(b)]) if smooth else None,
            join([a.chain, b.chain]), join([a.volume, b.volume]), join([a.phase_g, b.phase_g]),
            join([a.bounce_limit, b.bounce_limit]))

    @property
    def lobes(self) -> int:
        return self.coefficient.shape[1]


def shading_points(s: EyeSamples, lit: np.ndarray, light_seed: np.ndarray) -> ShadingPoints:
    """The eye samples `lit` as gather points: lobe weights times the filter
    weight S_j; three lobes only when some point is glossy."""
    weight = s.weight[lit, None] * s.throughput[lit]  # S_j x what mirrors and glass pass
    diffuse = weight * s.albedo[lit] / np.pi
    if (s.specular_white[lit] > 0).any():
        white = weight * s.specular_white[lit, None]
        coefficient = np.stack([diffuse, weight * s.specular_f0[lit], white], axis=1)
    else:
        coefficient = diffuse[:, None, :]
    # Cycles offsets shadow rays of smooth-shaded triangles only: flat ones
    # (zero offset) keep the plain origin.
    offset = s.terminator[lit]
    cutoff = np.where(offset.any(axis=1), s.terminator_cutoff[lit], 0.0)
    smooth = bool((cutoff > 0).any())
    return ShadingPoints(s.position[lit], s.normal[lit], s.geometric_normal[lit],
                         -s.direction[lit], s.alpha[lit], coefficient, light_seed, s.time[lit],
                         offset if smooth else None, cutoff if smooth else None,
                         s.chain[lit])
