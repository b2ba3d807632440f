"""Shadow-ray stage benchmark: the renderer's occlusion throughput against raw
embreex on the very same rays, in the same run.

Builds a scene with mdlc_core only (no bpy): a floor, a few hundred boxes and
a few thousand floating triangles, point lights, a sphere light and an area
light (128 light points), and renders it with the exact integrator. One render
records every shadow ray the renderer traced (float32, as Embree gets them);
then, three times over:
  render   the whole render, timing every Tracer.occluded call (array
           preparation included);
  raw x2   embreex scene.run(o, d, dists=t, query='OCCLUDED') on the recorded
           rays over two threading.Threads (best case: contiguous float32;
           the faster of one call per thread on two halves and the threads
           pulling 256 k-ray chunks from a shared queue);
  raw x1   the same on one thread.
and prints medians. Stage throughput counts core-seconds: each
Tracer.occluded call occupies, for its duration, the cores its batch was
split over (one when it ran inline on a band worker), and stage Mrays/s =
rays / (core-seconds / THREADS): what the stage delivers per core, times the
cores. CPU utilisation is os.times() user+sys over wall (2.0 = both cores
busy). The machine may be shared: each repeat measures the cores other
processes used meanwhile and is redone when that exceeds --max-foreign.

Usage: python tools/bench_rays.py [--quick] [--width W] [--spp N] [--sweep]
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import threading
import time

import numpy as np

import mdlc_core
from mdlc_core import parallel
from mdlc_core.cuts import exact
from mdlc_core.scene import Camera, Instance, Light, Material, Mesh, Scene
from mdlc_core.settings import LightSampling
from mdlc_core.trace.tracer import Tracer

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "core", "tests"))
from scenes import look_at  # noqa: E402


# ---------------------------------------------------------------- scene ----

def _flat_mesh(name: str, positions: np.ndarray, triangles: np.ndarray) -> Mesh:
    p = positions.astype(np.float32)
    t = triangles.astype(np.int32)
    n = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    corner = np.repeat(n[:, None, :], 3, axis=1).astype(np.float32)
    return Mesh(name, p, t, corner, np.zeros(len(t), np.int32))


def _box_mesh() -> Mesh:
    v = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (0., 1.)])
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    t = [tri for a, b, c, d in quads for tri in ((a, b, c), (a, c, d))]
    return _flat_mesh("box", v, np.array(t))


def build_scene(width: int, height: int, boxes: int = 400, loose: int = 2000,
                seed: int = 1) -> Scene:
    rng = np.random.default_rng(seed)
    floor = _flat_mesh("floor", np.array([[-12, -12, 0], [12, -12, 0], [12, 12, 0], [-12, 12, 0]]),
                       np.array([[0, 1, 2], [0, 2, 3]]))
    # Loose triangles floating 0.3-3 m above the floor, 0.1-0.6 m across.
    centres = np.column_stack([rng.uniform(-8, 8, loose), rng.uniform(-8, 8, loose),
                               rng.uniform(0.3, 3.0, loose)])
    corners = centres[:, None, :] + rng.normal(0, 0.25, (loose, 3, 3))
    shards = _flat_mesh("shards", corners.reshape(-1, 3), np.arange(3 * loose).reshape(-1, 3))
    meshes = [floor, _box_mesh(), shards]
    mats = [Material("grey", np.array([0.7, 0.7, 0.7], np.float32)),
            Material("red", np.array([0.8, 0.3, 0.2], np.float32)),
            Material("blue", np.array([0.2, 0.4, 0.8], np.float32))]
    inst = [Instance(0, np.eye(4), np.array([0], np.int32), "floor"),
            Instance(2, np.eye(4), np.array([2], np.int32), "shards")]
    for k in range(boxes):
        a = rng.uniform(0, 2 * np.pi)
        s = rng.uniform([0.2, 0.2, 0.2], [0.9, 0.9, 1.8])
        m = np.eye(4)
        m[:3, :3] = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]) * s
        m[:3, 3] = [rng.uniform(-9, 9), rng.uniform(-9, 9), 0.0]
        inst.append(Instance(1, m, np.array([1], np.int32), f"box{k}"))
    lights = []
    for k in range(48):
        m = np.eye(4)
        m[:3, 3] = [rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(3.5, 6.0)]
        lights.append(Light(f"point{k}", "POINT", rng.uniform(0.5, 1.0, 3), 150.0, m))
    m = np.eye(4)
    m[:3, 3] = [2.0, -1.0, 5.0]
    lights.append(Light("sphere", "POINT", np.ones(3), 400.0, m, radius=0.4))
    m = np.eye(4)
    m[:3, 3] = [-1.0, 2.0, 7.0]  # faces down (-Z)
    lights.append(Light("area", "AREA", np.ones(3), 2000.0, m, size=3.0))
    cam = Camera(look_at((0.0, -13.0, 8.0), (0.0, 0.0, 0.0)), width, height, lens=35.0)
    return Scene(cam, meshes, inst, mats, lights=lights)


# ----------------------------------------------------------- recording ----

def _cores(n: int) -> int:
    """Cores a Tracer.occluded call of n rays made on this thread, now, runs on."""
    if hasattr(parallel, "cores_for_batch"):
        cores = parallel.cores_for_batch()
    else:  # an older parallel.py: inline on band workers, else split over all
        inline = threading.current_thread().name.startswith(parallel._BAND_PREFIX)
        cores = 1 if inline else parallel.THREADS
    return len(parallel.split_ranges(n, cores, getattr(parallel, "MIN_RANGE", 4096)))


class Probe:
    """Wraps Tracer.occluded: times each call (and optionally keeps copies of
    the rays as float32, outside the timed interval)."""

    def __init__(self, record: bool):
        self.record = record
        self.calls: list[tuple[int, float, float, int]] = []
        self.rays: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        self._original = Tracer.occluded

    def __enter__(self):
        original, probe = self._original, self

        def occluded(tracer, origins, directions, tmax, time_instants=None):
            cores = _cores(len(origins))
            t0 = time.perf_counter()
            blocked = original(tracer, origins, directions, tmax, time_instants)
            t1 = time.perf_counter()
            probe.calls.append((cores, t0, t1, len(origins)))
            if probe.record:  # copies: the kernels reuse their ray buffers
                probe.rays.append((np.array(origins, np.float32),
                                   np.array(directions, np.float32),
                                   np.minimum(tmax, 3.0e38).astype(np.float32),
                                   np.asarray(blocked, bool).copy()))
            return blocked

        Tracer.occluded = occluded
        return self

    def __exit__(self, *exc):
        Tracer.occluded = self._original

    def core_seconds(self) -> float:
        return sum((t1 - t0) * cores for cores, t0, t1, _ in self.calls)

    def union_seconds(self) -> float:
        """Wall time during which at least one thread was inside occluded."""
        spans = sorted((t0, t1) for _, t0, t1, _ in self.calls)
        total, end = 0.0, -np.inf
        for a, b in spans:
            if b <= end:
                continue
            total += b - max(a, end)
            end = b
        return total


def _cpu() -> float:
    t = os.times()
    return t.user + t.system


def _machine_busy() -> float:
    """CPU-seconds all processes have used (Linux /proc/stat; 0 elsewhere)."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return 0.0
    return (sum(v[:8]) - v[3] - v[4]) / os.sysconf("SC_CLK_TCK")


class Load:
    """Cores used by *other* processes while the block runs (a benchmark on a
    shared machine is only meaningful when this stays near 0)."""

    def __enter__(self):
        self.m0, self.c0, self.w0 = _machine_busy(), _cpu(), time.perf_counter()
        return self

    def __exit__(self, *exc):
        wall = time.perf_counter() - self.w0
        self.foreign = max(0.0, (_machine_busy() - self.m0) - (_cpu() - self.c0)) / wall


def timed_render(scene, settings, record=False):
    with Probe(record) as probe:
        c0, w0 = _cpu(), time.perf_counter()
        r = mdlc_core.Renderer(scene, settings)
        w1 = time.perf_counter()
        out = r.render()
        w2 = time.perf_counter()
        c1 = _cpu()
    return probe, r, out, dict(wall=w2 - w1, prep=w1 - w0, cpu=(c1 - c0) / (w2 - w0))


# ------------------------------------------------------------------ raw ----

RAW_CHUNK = 1 << 18


def flat_embreex_scene(geometry):
    """embreex's own scene of the shadow-casting world-space triangles: one
    flat BVH, the reference the renderer's tracer (a BVH per mesh, placed
    by instance transforms) is measured against."""
    from embreex import mesh_construction, rtcore_scene
    ids = np.nonzero(geometry.shadow_mask)[0]
    scene = rtcore_scene.EmbreeScene()
    mesh_construction.TriangleMesh(scene, geometry.vertices,
                                   geometry.triangles[ids].astype(np.int32))
    return scene


def raw_occluded(scene, o, d, t, threads: int, chunk: int | None = None):
    """Occlusion of all rays on `threads` threading.Threads. chunk None: one
    embreex call per thread on contiguous equal parts; else the threads pull
    chunks of that many rays from a shared counter (balanced whatever the
    rays cost). Returns (seconds, cpu utilisation, occluded count)."""
    n = len(o)
    edges = np.linspace(0, n, threads + 1).astype(np.int64)
    hits = np.zeros(threads, np.int64)
    lock = threading.Lock()
    cursor = [0]

    def parts(k):
        if chunk is None:
            yield int(edges[k]), int(edges[k + 1])
            return
        while True:
            with lock:
                s = cursor[0]
                cursor[0] += chunk
            if s >= n:
                return
            yield s, min(n, s + chunk)

    def work(k):
        for s, e in parts(k):
            hits[k] += int((scene.run(o[s:e], d[s:e], dists=t[s:e], query="OCCLUDED") != -1).sum())

    c0, w0 = _cpu(), time.perf_counter()
    if threads == 1:
        work(0)
    else:
        ts = [threading.Thread(target=work, args=(k,)) for k in range(threads)]
        for th in ts:
            th.start()
        for th in ts:
            th.join()
    w1 = time.perf_counter()
    return w1 - w0, (_cpu() - c0) / (w1 - w0), int(hits.sum())


# ----------------------------------------------------------------- main ----

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="small image (~4 M rays), 3 repeats")
    ap.add_argument("--width", type=int, help="image width (height is 3/4 of it)")
    ap.add_argument("--spp", type=int, default=16, help="pixel samples (default 16)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--pairs-per-block", type=int,
                    help="override mdlc_core.cuts.exact.PAIRS_PER_BLOCK (gather/light pairs per "
                         "shadow-ray batch) to see how the stage copes with smaller batches")
    ap.add_argument("--max-foreign", type=float, default=0.2,
                    help="redo a repeat while other processes used more cores than this "
                         "(default 0.2; the machine may be shared)")
    ap.add_argument("--sweep", action="store_true",
                    help="also time raw single-thread embreex per chunk size")
    args = ap.parse_args(argv)
    if args.pairs_per_block:
        exact.PAIRS_PER_BLOCK = args.pairs_per_block
    width = args.width or (56 if args.quick else 128)
    height = max(1, width * 3 // 4)
    scene = build_scene(width, height)
    settings = mdlc_core.RenderSettings(method="EXACT", eye_samples=args.spp,
                                        lights=LightSampling(area=64, sphere=16))
    print(f"threads={parallel.THREADS} cpus={os.cpu_count()} image={width}x{height} "
          f"spp={args.spp} triangles={scene.triangle_count:,} "
          f"pairs/block={exact.PAIRS_PER_BLOCK:,}", flush=True)

    probe, renderer, out, _ = timed_render(scene, settings, record=True)
    o = np.concatenate([r[0] for r in probe.rays])
    d = np.concatenate([r[1] for r in probe.rays])
    t = np.concatenate([r[2] for r in probe.rays])
    blocked = int(sum(r[3].sum() for r in probe.rays))
    n = len(o)
    sizes = [c[3] for c in probe.calls]
    del probe
    emb = flat_embreex_scene(renderer.geometry)
    print(f"recorded {n / 1e6:.2f} M shadow rays in {len(sizes)} calls "
          f"(median {int(np.median(sizes)):,} rays/call), {blocked / max(1, n):.1%} occluded, "
          f"{renderer.stats.light_points} light points, {renderer.stats.gather_points:,} gather "
          f"points; image mean {out.combined[..., :3].mean():.4f}", flush=True)

    rows = {k: [] for k in ("stage", "stage_thread", "union", "render", "frac", "cpu",
                            "raw2", "raw2_cpu", "raw1", "ratio", "foreign")}
    attempts = 0
    while len(rows["ratio"]) < args.repeats and attempts < 4 * args.repeats:
        attempts += 1
        rep = len(rows["ratio"])
        with Load() as load:
            probe, r, _, info = timed_render(scene, settings)
            assert r.tracer.shadow_rays == n, (r.tracer.shadow_rays, n)
            # Raw x2 is the better of two halves and a shared queue of 256 k-ray
            # chunks (halves can be unbalanced when one half's rays cost more).
            s2, cpu2, h2 = min(raw_occluded(emb, o, d, t, 2),
                               raw_occluded(emb, o, d, t, 2, RAW_CHUNK))
            s1, _, h1 = raw_occluded(emb, o, d, t, 1)
        # The flat scene and the renderer's placed BVHs may split ties of
        # coplanar triangles differently: a few rays in ten million.
        assert h1 == h2 and abs(h1 - blocked) <= 1e-5 * n, (h1, h2, blocked)
        core_s = probe.core_seconds()
        stage = n / (core_s / parallel.THREADS)
        thread_s = sum(c[2] - c[1] for c in probe.calls)
        if load.foreign > args.max_foreign and attempts < 4 * args.repeats:
            print(f"  (discarded: other processes used {load.foreign:.2f} cores)", flush=True)
            time.sleep(5.0)
            continue
        rows["foreign"].append(load.foreign)
        raw2 = n / s2
        rows["stage"].append(stage / 1e6)
        rows["stage_thread"].append(n / thread_s / 1e6)
        rows["union"].append(n / probe.union_seconds() / 1e6)
        rows["render"].append(info["wall"])
        rows["frac"].append(core_s / parallel.THREADS / info["wall"])
        rows["cpu"].append(info["cpu"])
        rows["raw2"].append(raw2 / 1e6)
        rows["raw2_cpu"].append(cpu2)
        rows["raw1"].append(n / s1 / 1e6)
        rows["ratio"].append(stage / raw2)
        print(f"  repeat {rep + 1}: stage {stage / 1e6:.2f} Mrays/s, raw x2 {raw2 / 1e6:.2f}, "
              f"raw x1 {n / s1 / 1e6:.2f}, ratio {stage / raw2:.3f}, render {info['wall']:.2f} s, "
              f"cpu {info['cpu']:.2f}, other processes {load.foreign:.2f} cores", flush=True)

    med = {k: statistics.median(v) for k, v in rows.items()}
    print()
    print(f"median of {len(rows['ratio'])} ({attempts - len(rows['ratio'])} discarded for "
          f"foreign load), {n / 1e6:.2f} M shadow rays")
    print(f"| {'measure':<44} | {'value':>10} |")
    print(f"|{'-' * 46}|{'-' * 12}|")
    for label, key, fmt in [
            ("render shadow-ray stage, Mrays/s (core-s)", "stage", "{:.2f}"),
            ("  rays / summed wall time of occluded calls", "stage_thread", "{:.2f}"),
            ("  rays / wall time any thread in occluded", "union", "{:.2f}"),
            ("raw embreex 2 threads, Mrays/s", "raw2", "{:.2f}"),
            ("raw embreex 1 thread, Mrays/s", "raw1", "{:.2f}"),
            ("ratio stage / raw x2", "ratio", "{:.3f}"),
            ("render wall time, s", "render", "{:.2f}"),
            ("fraction of render core time in shadow rays", "frac", "{:.1%}"),
            ("render CPU utilisation (user+sys)/wall", "cpu", "{:.2f}"),
            ("raw x2 CPU utilisation", "raw2_cpu", "{:.2f}"),
            ("cores used by other processes meanwhile", "foreign", "{:.2f}")]:
        print(f"| {label:<44} | {fmt.format(med[key]):>10} |")

    if args.sweep:
        print("\nraw single-thread embreex by chunk size (rays per call):")
        m = min(n, 4_000_000)
        for chunk in (256, 1024, 4096, 16384, 65536, 262144, 1 << 20, m):
            s, _, _ = raw_occluded(emb, o[:m], d[:m], t[:m], 1, chunk)
            print(f"  {chunk:>9,}: {m / s / 1e6:.2f} Mrays/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
