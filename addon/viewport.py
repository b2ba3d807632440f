"""The rendered viewport's worker: one ViewportSession per 3D view renders
the latest exported scene on its own thread, progressively, while the
main thread goes on exporting edits (view_update) and drawing (view_draw).

The session never touches Blender data or the engine (which Blender may
free while the thread runs): the main thread hands it a core Scene and
the stale stages, and reads back `frame`. Each submit cancels the work in
progress at its next band. A job renders the LADDER's passes in order,
each over the last (pixels not yet rendered show the previous pass,
enlarged), reusing the prepared stages of the previous job that did not
change; it stops early at the time limit, keeping the image it has.
"""
from __future__ import annotations

import threading
import time
import traceback
import weakref
from dataclasses import dataclass, field, replace

import mdlc_core
import numpy as np
from mdlc_core.renderer.prepared import STAGES, light_inputs
from mdlc_core.settings import RenderSettings

from . import denoise

#: The passes of a job: (resolution divisor, eye samples, error ratio); None
#: takes the job's own settings (the preview's), a divisor of None
#: coarse_divisor's. The coarse pass renders about COARSE_PIXELS pixels
#: with one eye sample: on the showcase (1057x618) 96x56 pixels in 0.18 s
#: on two cores (10,000 pixels took 0.24 s).
LADDER = ((None, 1, 0.1), (1, None, None))
COARSE_PIXELS = 6000
PUBLISH_EVERY = 0.5  # seconds between the partial images of a pass
#: Pixels per band: a new job waits for the bands in flight, about 0.1 s
#: each at this size on the showcase (a final render's 4096 took 0.7 s).
BAND_PIXELS = 1024


#: The coarse pass's light points when it must build them (after an edit):
#: (light paths, area, sphere, sun, emission, world points), at most.
COARSE_LIGHTS = (1000, 8, 4, 4, 64, 64)


def coarse_lights(st: RenderSettings) -> RenderSettings:
    """st with at most COARSE_LIGHTS light points and paths."""
    paths, area, sphere, sun, emission, world = COARSE_LIGHTS
    lights = st.lights
    return replace(st, indirect=replace(st.indirect, paths=min(st.indirect.paths, paths)),
                   lights=replace(lights, area=min(lights.area, area),
                                  sphere=min(lights.sphere, sphere), sun=min(lights.sun, sun),
                                  emission=min(lights.emission, emission),
                                  world=min(lights.world, world)))


def coarse_divisor(width: int, height: int) -> int:
    """The coarse pass's resolution divisor: at least 4, and about
    COARSE_PIXELS pixels."""
    return max(4, int(np.ceil(np.sqrt(width * height / COARSE_PIXELS))))

#: The sessions alive in this process (for scripts that time the viewport).
LIVE = weakref.WeakSet()


@dataclass
class Frame:
    """An image to show: pixels (h, w, 4) float32 scene-linear RGBA, row 0
    at the bottom, possibly smaller than the view (drawn stretched);
    generation: the job it belongs to; done: refined (or stopped by the
    time limit); status: a line for the viewport's header; seconds since
    the job was submitted."""
    pixels: np.ndarray
    generation: int
    done: bool
    status: str
    seconds: float


@dataclass
class Job:
    generation: int
    scene: mdlc_core.Scene
    settings: mdlc_core.RenderSettings
    time_limit: float = 0.0  # seconds after submit to stop refining; 0: none
    use_denoising: bool = False
    submitted: float = field(default_factory=time.perf_counter)


class _TimeUp(Exception):
    """The job reached its time limit."""


def enlarge(pixels: np.ndarray, w: int, h: int) -> np.ndarray:
    """Nearest-neighbour resize of (h0, w0, C) to (h, w, C)."""
    h0, w0 = pixels.shape[:2]
    return pixels[(np.arange(h) * h0 // h)][:, (np.arange(w) * w0 // w)]


class ViewportSession:
    """A worker thread rendering the jobs submitted to it, newest first."""

    def __init__(self):
        self._cond = threading.Condition()
        self._job: Job | None = None
        self._stale = set(STAGES)
        self._stopped = False
        self.generation = 0
        self.frame: Frame | None = None
        self.error: str | None = None
        self.renderer: mdlc_core.Renderer | None = None  # the worker's last preparation
        self.scene: mdlc_core.Scene | None = None  # what the main thread submitted last
        self.sync = None  # the main thread's SceneSync (export/sync.py)
        self.view = None  # the main thread's last view (matrices, size)
        self.drawn: Frame | None = None  # the frame view_draw showed last
        self._thread = threading.Thread(target=self._run, name="MDLC viewport", daemon=True)
        self._thread.start()
        LIVE.add(self)

    def submit(self, scene: mdlc_core.Scene, stale, settings: mdlc_core.RenderSettings,
               time_limit: float = 0.0, use_denoising: bool = False) -> int:
        """Render `scene` instead of whatever is in progress; `stale`: the
        stages that changed since the last submit. Returns the job's
        generation."""
        with self._cond:
            self.generation += 1
            self.scene = scene
            self._job = Job(self.generation, scene, settings, time_limit, use_denoising)
            self._stale |= set(stale)
            self.error = None
            self._cond.notify_all()
            return self.generation

    def stop(self):
        """End the thread (at its next band); the session is not used again."""
        with self._cond:
            self._stopped = True
            self._cond.notify_all()

    def join(self, timeout: float | None = None) -> bool:
        self._thread.join(timeout)
        return not self._thread.is_alive()

    @property
    def busy(self) -> bool:
        """A job is waiting or its image is not refined yet."""
        f = self.frame
        return self.error is None and not self._stopped and (
            f is None or f.generation != self.generation or not f.done)

    def wait(self, generation: int, done: bool = True, timeout: float = 60.0) -> Frame | None:
        """For tests and scripts: the first frame of `generation` (refined if
        `done`), or None after `timeout` seconds."""
        end = time.perf_counter() + timeout
        while time.perf_counter() < end:
            f = self.frame
            if f is not None and f.generation >= generation and (f.done or not done):
                return f
            if self.error is not None:
                return None
            time.sleep(0.005)
        return None

    def _current(self, job: Job) -> bool:
        return not self._stopped and self.generation == job.generation

    def _run(self):
        done = 0
        while True:
            with self._cond:
                while not self._stopped and (self._job is None or self._job.generation == done):
                    self._cond.wait()
                if self._stopped:
                    return
                job = self._job
            done = job.generation
            try:
                self._render(job)
            except mdlc_core.Cancelled:
                pass
            except Exception as e:  # shown in the viewport instead of a frozen image
                traceback.print_exc()
                self.error = f"MDLC viewport: {type(e).__name__}: {e}"

    def _prepare(self, scene, settings) -> mdlc_core.Renderer:
        with self._cond:
            stale, self._stale = self._stale, set()
        try:
            renderer = mdlc_core.Renderer(scene, settings, previous=self.renderer, changed=stale)
        except BaseException:
            with self._cond:
                self._stale = set(STAGES)
            self.renderer = None
            raise
        self.renderer = renderer
        return renderer

    def _publish(self, job: Job, pixels, done: bool, status: str):
        if self._current(job):
            self.frame = Frame(pixels, job.generation, done,
                               status, time.perf_counter() - job.submitted)

    def _render(self, job: Job):
        cam = job.scene.camera
        image = None

        def cancelled():
            """A newer job cancels; the time limit stops refining once the
            coarse pass is shown."""
            if not self._current(job):
                return True
            if (job.time_limit > 0 and image is not None
                    and time.perf_counter() - job.submitted > job.time_limit):
                raise _TimeUp()
            return False

        # The coarse pass builds its own few light points when the lights
        # must be built anyway; after a view move it reuses the last ones.
        previous = self.renderer
        with self._cond:
            kept = previous is not None and not self._stale and light_inputs(
                previous.settings) in (light_inputs(job.settings),
                                       light_inputs(coarse_lights(job.settings)))
        for k, (divisor, spp, ratio) in enumerate(LADDER):
            divisor = divisor or coarse_divisor(cam.width, cam.height)
            w, h = max(1, cam.width // divisor), max(1, cam.height // divisor)
            scene = replace(job.scene, camera=replace(cam, width=w, height=h))
            st = job.settings
            if k == 0:
                lit = previous.settings if kept else coarse_lights(st)
                st = replace(st, lights=lit.lights, indirect=lit.indirect)
            st = replace(st, region=None, max_band_pixels=BAND_PIXELS,
                         eye_samples=spp or st.eye_samples,
                         cut=replace(st.cut, error_ratio=ratio or st.cut.error_ratio))
            renderer = self._prepare(scene, st)
            if not self._current(job):
                return
            base = None if image is None else enlarge(image, w, h)
            label = f"pass {k + 1}/{len(LADDER)}"
            shown = [time.perf_counter()]

            def show(fraction, out, base=base, label=label, shown=shown):
                if time.perf_counter() - shown[0] < PUBLISH_EVERY:
                    return
                shown[0] = time.perf_counter()
                pixels = out.combined.copy() if base is None else np.where(
                    out.written[..., None], out.combined, base)
                self._publish(job, pixels, False, f"{label}, {int(100 * fraction)}%")

            try:
                out = renderer.render(on_band=show, cancelled=cancelled)
            except _TimeUp:
                self._publish(job, self.frame.pixels, True, "time limit reached")
                return
            image = out.combined
            last = k == len(LADDER) - 1
            if last and job.use_denoising:
                try:
                    image = denoise.denoise(out.combined, out.diffuse_color, out.normal)
                except denoise.DenoiseError as e:
                    print(f"MDLC viewport: {e}; the viewport is not denoised")
            self._publish(job, image, last, "done" if last else label)
