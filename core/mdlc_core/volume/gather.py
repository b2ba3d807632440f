"""Volume gather points: distance samples along the eye rays' segments
through media (Multidimensional Lightcuts 2006, section 3: a gather point
per sampled distance, its "BRDF" the phase function).

Each segment gets K distance samples stratified over the probability of
meeting the medium, drawn in proportion to sigma_t e^(-tau) (walk.py),
and the strata are shared out among a pixel's eye samples (each takes
every K-th of spp x K finer strata, by its own stratum in [0, spp)), so
that a pixel's rays, which cross about the same medium, sample it as one
stratified set of spp x K distances (a thin light shaft is then met by
about as many of them as its share of the ray's scattering probability);
a sample's strength S_j x throughput x T(t) sigma_s(t) / (pdf(t) K), over
4 pi for the phase function's ratio to isotropic (cuts/pair_terms.py),
makes the sum over the points an unbiased estimate of the light the
medium scatters towards the eye, and the discretised sum MDLC's cuts and
the exact sum evaluate. Surface hits behind the medium are attenuated by
the segments' transmittance, and the media's emission along the segments
is added as light the eye sees.
"""
from __future__ import annotations

import numpy as np

from ..gather.eye import EyeSamples, hashed_uniforms
from ..gather.points import ShadingPoints
from ..passes import NO_CHAIN, VOLUME
from .tracing import MediaTracer


def volume_points(media: MediaTracer, s: EyeSamples, segments: list, per_ray: int,
                  key: np.ndarray, stratum: np.ndarray, spp: int, light_seed: np.ndarray):
    """The volume gather points of eye samples s along their `segments`
    (trace_eye_samples), per_ray distance samples per segment; key (N,)
    the samples' hash keys (eye.hashed_uniforms), stratum (N,) each
    sample's stratum among its pixel's spp samples (eye.sample_strata),
    light_seed (N,) their light representatives' seeds. Multiplies s.throughput by the segments'
    transmittance in place. Returns (ShadingPoints, sample (P,) the eye
    sample of each point, emitted (N, 3) the media's emission the samples
    see, already weighted by their throughput, not by S_j)."""
    n = len(s.pixel)
    along = np.ones((n, 3))  # transmittance of the earlier segments
    emitted = np.zeros((n, 3))
    parts = []
    for index, (rows, o, d, end, before) in enumerate(segments):
        if len(rows) == 0:
            continue
        jitter = hashed_uniforms(key[rows], per_ray, 7919 * (index + 1))
        fine = (stratum[rows, None] + jitter) / spp  # within each of the K strata
        u = (np.arange(per_ray)[None, :] + fine) / per_ray
        through, emit, dist, weight, phase_g = media.eye_segments(o, d, end, s.time[rows], u)
        factor = before * along[rows]
        emitted[rows] += factor * emit
        along[rows] *= through
        r, k = np.nonzero(np.isfinite(dist) & (weight.max(axis=2) > 0))
        if len(r) == 0:
            continue
        sample = rows[r]
        g = phase_g[r, k]
        axis = np.where(g[:, None] >= 0, d[r], -d[r]) * (g != 0)[:, None]
        strength = (s.weight[sample, None] * factor[r] * weight[r, k]) / (4.0 * np.pi)
        chain = s.chain[sample] if index else np.full(len(r), NO_CHAIN, np.int8)
        chain = np.where(chain == NO_CHAIN, VOLUME, chain).astype(np.int8)
        parts.append((sample, ShadingPoints(
            position=o[r] + dist[r, k, None] * d[r], normal=axis, geometric_normal=np.zeros_like(axis),
            wo=-d[r], alpha=np.ones(len(r)), coefficient=strength[:, None, :],
            light_seed=light_seed[sample], time=s.time[sample], chain=chain,
            volume=np.ones(len(r), bool), phase_g=np.abs(g))))
    s.throughput *= along
    if not parts:
        empty = np.zeros((0, 3))
        return (ShadingPoints(empty, empty, empty, empty, np.zeros(0), np.zeros((0, 1, 3))),
                np.zeros(0, np.int64), emitted)
    points = parts[0][1]
    for _, more in parts[1:]:
        points = ShadingPoints.concatenate(points, more)
    return points, np.concatenate([p[0] for p in parts]), emitted
