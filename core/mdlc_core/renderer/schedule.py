"""Top-level renderer: a Scene in, pass images out.

The scene is prepared once (prepared.py); the region is then rendered in
bands of rows (band.py), which run in parallel on the thread pool (Embree
and the numpy kernels release the GIL), and the caller's `on_band`
callback runs on the calling thread between bands (Blender API calls are
only safe there). Each finished band is written into the passes
(film.py). With RenderSettings.edge_samples, a second pass renders the
pixels the first found on high-contrast edges (edge_pixels) again with
that many eye samples, replacing their first estimate: sun patches,
window frames and silhouettes need more pixel-area samples than the
smooth rest of an image.
"""
from __future__ import annotations

import time
from concurrent.futures import FIRST_COMPLETED, wait

import numpy as np

from .. import parallel
from ..scene import LUMINANCE, Scene
from ..settings import RenderSettings
from .band import BandResult, shade_band
from .film import Film, RenderOutput
from .prepared import STAGES, PreparedScene


BANDS_PER_CORE = 8  # bands per core at least (the last ones run while other cores idle)
EDGE_CONTRAST = 3.0  # brightest / darkest pixel in a 3x3 neighbourhood that makes an edge
EDGE_SHARE = 0.05  # expected share of edge pixels, for progress before they are known


def edge_pixels(rgb: np.ndarray, floor: float) -> np.ndarray:
    """Indices (row-major) of the pixels of an (h, w, 3) image whose 3x3
    neighbourhood's luminance spans more than EDGE_CONTRAST (its darkest
    pixel counted at `floor` at least, so that noise in the dark is no
    edge)."""
    lum = np.maximum(rgb @ LUMINANCE, floor)
    pad = np.pad(lum, 1, mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(pad, (3, 3))
    contrast = windows.max(axis=(-1, -2)) / windows.min(axis=(-1, -2))
    return np.flatnonzero(contrast > EDGE_CONTRAST)


class Cancelled(Exception):
    """The caller asked the render to stop."""


def _prepared(name: str) -> property:
    return property(lambda self: getattr(self.prepared, name),
                    doc=f"The prepared scene's `{name}` (PreparedScene).")


class Renderer:
    """Prepares a scene once (geometry, tracer, light points), then renders.
    previous: a Renderer of an earlier version of the scene whose prepared
    stages are reused unless named in `changed` (PreparedScene)."""

    def __init__(self, scene: Scene, settings: RenderSettings,
                 previous: Renderer | None = None, changed=STAGES):
        self.prepared = PreparedScene(scene, settings,
                                      previous.prepared if previous is not None else None,
                                      changed)

    # What callers read of the preparation (tools, tests, the add-on).
    scene = _prepared("scene")
    settings = _prepared("settings")
    stats = _prepared("stats")
    camera = _prepared("camera")
    geometry = _prepared("geometry")
    tracer = _prepared("tracer")
    materials = _prepared("materials")
    lights = _prepared("lights")
    filter = _prepared("filter")
    tree = _prepared("tree")
    light_nodes = _prepared("light_nodes")
    light_arrays = _prepared("light_arrays")
    normal_scale = _prepared("normal_scale")

    def region(self) -> tuple[int, int, int, int]:
        cam = self.scene.camera
        if self.settings.region is None:
            return 0, 0, cam.width, cam.height
        x0, y0, x1, y1 = self.settings.region
        return max(0, x0), max(0, y0), min(cam.width, x1), min(cam.height, y1)

    def _band(self, px: np.ndarray, py: np.ndarray) -> BandResult:
        """Render the pixels (px, py); returns per-pixel sums for the passes."""
        return shade_band(self.prepared, px, py)

    def _bands(self, pixels: int) -> list[tuple[int, int]]:
        """Contiguous runs of the region's pixels (row-major from the bottom):
        at least BANDS_PER_CORE per core, so the cores finish close together
        (a core idles at most about one band at the end), and at most
        `max_band_pixels` pixels and `max_band_gathers` gather points, so
        cancelling and progress stay responsive. The cut kernel's memory does
        not grow with the band (cuts/refine.py refines a window of pixels at
        a time); the exact sum's does, so its bands also hold at most about
        `pairs_per_band` pairs."""
        st = self.settings
        spp = max(1, st.eye_samples)
        per = min(st.max_band_pixels, st.max_band_gathers // spp,
                  -(-pixels // (BANDS_PER_CORE * parallel.THREADS)))
        if self.tree is None:  # every pair is summed
            per = min(per, st.pairs_per_band // max(1, spp * len(self.lights)))
        per = max(16, int(per))
        return [(a, min(pixels, a + per)) for a in range(0, pixels, per)]

    @staticmethod
    def _run(jobs: list, cancelled) -> None:
        """Run jobs (fn, band) on the thread pool, at most one more than
        threads at a time; fn(band) returns a callable that this thread
        calls once the job is done (writing the film, reporting progress).
        Raises Cancelled when cancelled() says so."""
        pending = set()
        queue = list(jobs)
        pool = parallel.band_pool()
        while queue or pending:
            while queue and len(pending) < parallel.THREADS + 1:
                fn, band = queue.pop(0)
                pending.add(pool.submit(fn, band))
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                f.result()()
            if cancelled is not None and cancelled():
                for f in pending:
                    f.cancel()
                wait(pending)
                raise Cancelled()

    def render(self, on_band=None, cancelled=None) -> RenderOutput:
        """Render the region. on_band(fraction_done, output) is called on this
        thread after each band; cancelled() -> True stops with Cancelled."""
        t0 = time.perf_counter()
        x0, y0, x1, y1 = self.region()
        w, h = x1 - x0, y1 - y0
        # A prepared scene may render more than once: count this render only.
        st = self.stats
        st.pixels = st.gather_points = st.eye_rays = st.cut_pairs = st.max_cut = 0
        st.edge_pixels = 0
        st.core_seconds, st.nonfinite = {}, {}
        traced = (self.tracer.shadow_rays, dict(self.tracer.seconds))
        media = self.prepared.media
        walked = media.seconds if media is not None else 0.0
        film = Film(w, h, st, self.scene.film_transparent, len(self.scene.light_groups),
                    self.settings.light_passes)
        out = film.output
        spp = max(1, self.settings.eye_samples)
        edge_spp = self.settings.edge_samples if self.settings.edge_samples > spp else 0
        # Progress counts eye samples; the edge pass's are guessed until known.
        work = [0, w * h * spp + EDGE_SHARE * w * h * edge_spp]

        def report(pixels, samples):
            work[0] += pixels * samples
            if on_band is not None:
                on_band(min(1.0, work[0] / max(1.0, work[1])), out)

        def first(band):
            a, b = band
            idx = np.arange(a, b)
            res = self._band(x0 + idx % w, y0 + idx // w)
            return lambda: (film.add(a, b, res), report(b - a, spp))
        self._run([(first, band) for band in self._bands(w * h)], cancelled)
        if edge_spp:
            edges = edge_pixels(out.combined[..., :3], self.settings.cut.floor)
            work[1] = w * h * spp + len(edges) * edge_spp
            seed = self.settings.seed + 1  # other patterns than the first pass's

            def again(band):
                idx = edges[band[0]:band[1]]
                res = shade_band(self.prepared, x0 + idx % w, y0 + idx // w, edge_spp, seed)
                return lambda: (film.write(idx, res), report(len(idx), edge_spp))
            per = max(16, min(self.settings.max_band_gathers // edge_spp,
                              -(-len(edges) // (BANDS_PER_CORE * parallel.THREADS))))
            self._run([(again, (a, min(len(edges), a + per)))
                       for a in range(0, len(edges), per)], cancelled)
            st.edge_pixels = len(edges)
        film.finish(self.tracer, *traced)
        if media is not None:
            self.stats.ray_seconds["media"] = media.seconds - walked
        self.stats.seconds["shade"] = time.perf_counter() - t0
        return out


def render(scene: Scene, settings: RenderSettings | None = None, on_band=None,
           cancelled=None) -> RenderOutput:
    """Convenience: prepare and render in one call."""
    return Renderer(scene, settings or RenderSettings()).render(on_band, cancelled)
