"""Benchmark of scene export: Blender depsgraph -> mdlc_core geometry -> BVH.

Builds, headless from factory settings, scenes of about --triangles
triangles (default 1,000,000) and times each stage of getting them to the
tracer:

  suzanne    one Suzanne with a Subdivision Surface modifier (evaluated, not
             applied), at the smallest level reaching the triangle count;
  instances  linked duplicates of one 968-triangle Suzanne (rotated, scaled,
             every seventh mirrored), as many as reach the triangle count;
  points     (optional, --variant points/all) Geometry Nodes instancing of a
             320-triangle ico sphere on a grid of points.

Each run renders with a stub engine, so the stages see the render depsgraph
the MDLC engine gets. Stages: depsgraph evaluation (from the render operator
to the engine, plus the subdivision Blender 5.0 defers to the first read of
the evaluated mesh; reported, outside the budget: in a real render the
exporter's first `ob.data` read pays it), export_scene
split into mesh data (foreach_get) and the object/instance loop,
build_geometry (flattening to world-space triangles) and the Embree BVH
build (Tracer). The budget is export_scene + build_geometry < 1 s.
Every time is the minimum of --repeats runs (3 by default), in seconds:
wall clock, and CPU time of the process (all threads; a check on wall
times when other work shares the machine).

    /work/venv/bin/python tools/bench_export.py [--triangles N] [--quick]
        [--variant suzanne|instances|points|both|all] [--repeats R] [--profile]

--quick: 100,000 triangles (unless --triangles is given) and one run, as a
smoke test. --profile: cProfile export_scene + build_geometry once per
variant and print the top entries.
"""
from __future__ import annotations

import argparse
import cProfile
import math
import os
import pstats
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# This checkout's add-on and core, ahead of any installed mdlc_core.
for _path in (os.path.join(REPO, "core"), REPO):
    if _path not in sys.path:
        sys.path.insert(0, _path)

import bpy  # noqa: E402
import numpy as np  # noqa: E402

import addon  # noqa: E402
import mdlc_core  # noqa: E402

SUZANNE_TRIANGLES = 968        # triangulated Suzanne, no subdivision
SUZANNE_LEVEL1_TRIANGLES = 3936  # Catmull-Clark level 1: 1968 quads
BUDGET_SECONDS = 1.0


# --- scenes -------------------------------------------------------------------

def _factory_scene():
    """Factory startup scene without its cube; keeps camera and light."""
    bpy.ops.wm.read_factory_settings(use_empty=False)
    scene = bpy.context.scene
    for ob in list(scene.objects):
        if ob.type == "MESH":
            bpy.data.objects.remove(ob)
    scene.render.resolution_x, scene.render.resolution_y = 320, 240
    return scene


def _suzanne_mesh(name: str):
    """A 968-triangle Suzanne mesh datablock with one material."""
    bpy.ops.mesh.primitive_monkey_add()
    ob = bpy.context.active_object
    me = ob.data
    me.name = name
    bpy.data.objects.remove(ob)
    mat = bpy.data.materials.get("Bench") or bpy.data.materials.new("Bench")
    me.materials.append(mat)
    return me


def subdivision_level(triangles: int) -> int:
    """Smallest Catmull-Clark level at which Suzanne has >= triangles."""
    level, n = 1, SUZANNE_LEVEL1_TRIANGLES
    while n < triangles:
        level, n = level + 1, n * 4
    return level


def build_suzanne(triangles: int):
    """Variant (a): one Suzanne, Subdivision Surface modifier (viewport and
    render levels equal)."""
    scene = _factory_scene()
    me = _suzanne_mesh("Suzanne")
    ob = bpy.data.objects.new("Suzanne", me)
    scene.collection.objects.link(ob)
    mod = ob.modifiers.new("Subdivision", "SUBSURF")
    mod.levels = mod.render_levels = subdivision_level(triangles)
    return scene, [ob]


def build_instances(triangles: int):
    """Variant (b): ceil(triangles / 968) linked duplicates of one Suzanne
    mesh on a grid, with varied rotation and scale; every seventh is
    mirrored (negative x scale)."""
    scene = _factory_scene()
    me = _suzanne_mesh("SuzanneShared")
    count = math.ceil(triangles / SUZANNE_TRIANGLES)
    side = math.ceil(math.sqrt(count))
    rng = np.random.default_rng(1)
    objects = []
    for i in range(count):
        ob = bpy.data.objects.new(f"Suzanne.{i:05d}", me)
        ob.location = (2.5 * (i % side - side / 2), 2.5 * (i // side - side / 2), 0.0)
        ob.rotation_euler = tuple(rng.uniform(-math.pi, math.pi, 3))
        s = float(rng.uniform(0.5, 1.0))
        ob.scale = (-s if i % 7 == 0 else s, s, s)
        scene.collection.objects.link(ob)
        objects.append(ob)
    return scene, objects


def build_points(triangles: int):
    """Optional variant: Geometry Nodes Instance on Points of a 320-triangle
    ico sphere (randomly rotated) on a grid of ceil(triangles / 320) points."""
    scene = _factory_scene()
    ob = bpy.data.objects.new("Scatter", bpy.data.meshes.new("Scatter"))
    scene.collection.objects.link(ob)
    tree = bpy.data.node_groups.new("Scatter", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    ob.modifiers.new("Scatter", "NODES").node_group = tree
    side = math.ceil(math.sqrt(math.ceil(triangles / 320)))
    nodes, links = tree.nodes, tree.links
    grid = nodes.new("GeometryNodeMeshGrid")
    grid.inputs["Vertices X"].default_value = grid.inputs["Vertices Y"].default_value = side
    grid.inputs["Size X"].default_value = grid.inputs["Size Y"].default_value = 0.5 * side
    ico = nodes.new("GeometryNodeMeshIcoSphere")
    ico.inputs["Subdivisions"].default_value = 3
    ico.inputs["Radius"].default_value = 0.2
    place = nodes.new("GeometryNodeInstanceOnPoints")
    rotation = nodes.new("FunctionNodeRandomValue")
    rotation.data_type = "FLOAT_VECTOR"
    out = nodes.new("NodeGroupOutput")
    links.new(grid.outputs["Mesh"], place.inputs["Points"])
    links.new(ico.outputs["Mesh"], place.inputs["Instance"])
    links.new(rotation.outputs[0], place.inputs["Rotation"])
    links.new(place.outputs["Instances"], out.inputs[0])
    return scene, [ob]


VARIANTS = {"suzanne": build_suzanne, "instances": build_instances, "points": build_points}
SETS = {"both": ["suzanne", "instances"], "all": list(VARIANTS)}


# --- timing -------------------------------------------------------------------

class _BenchEngine(bpy.types.RenderEngine):
    """Runs the timed stages on the render depsgraph, as the MDLC engine
    sees it (render-mode modifiers, evaluated eagerly), then stops."""
    bl_idname = "MDLC_BENCH"
    bl_label = "MDLC export benchmark"
    job = None    # callable(depsgraph, engine entry time) set by _render
    result = None

    def render(self, depsgraph):
        _BenchEngine.result = _BenchEngine.job(depsgraph, time.perf_counter())


def _render(job):
    """bpy.ops.render.render() with the bench engine; returns job's value and
    the seconds from the operator call until the engine got the depsgraph."""
    scene = bpy.context.scene
    scene.render.engine = _BenchEngine.bl_idname
    _BenchEngine.job, _BenchEngine.result = job, None
    t = time.perf_counter()
    bpy.ops.render.render()
    value, t_entry = _BenchEngine.result
    return value, t_entry - t


def _evaluate_deferred(depsgraph) -> float:
    """Blender 5.0 defers a final Subdivision Surface modifier (so that
    engines may subdivide adaptively) until the evaluated mesh is first read
    through `ob.data`, in render depsgraphs too. Read it here, so that the
    subdivision counts as depsgraph evaluation, not as export; seconds."""
    t = time.perf_counter()
    for inst in depsgraph.object_instances:
        if inst.object.type == "MESH":
            inst.object.data  # noqa: B018 (the access evaluates the subdivision)
    return time.perf_counter() - t


def _stages(depsgraph, t_entry):
    """One pass over the timed stages; returns (({stage: (wall s, cpu s,
    triangles)}, instance count), t_entry). CPU time is of the whole process
    (all threads)."""
    from addon.export import export_scene
    from mdlc_core.trace.geometry import build_geometry
    from mdlc_core.trace.tracer import Tracer

    clock = [(time.perf_counter(), time.process_time())]

    def lap():
        clock.append((time.perf_counter(), time.process_time()))
        (w0, c0), (w1, c1) = clock[-2:]
        return w1 - w0, c1 - c0

    _evaluate_deferred(depsgraph)
    deferred = lap()
    timings = {}
    scene, _region, _report = export_scene(depsgraph, timings)
    export = lap()
    geometry = build_geometry(scene)
    flatten = lap()
    Tracer(geometry, scene.meshes)
    bvh = lap()
    n_in, n_out = scene.triangle_count, geometry.triangle_count
    nan = float("nan")
    return ({
        "  deferred subdivision": (*deferred, n_in),
        "export_scene: meshes": (timings.get("meshes", nan), nan, n_in),
        "export_scene: objects": (timings.get("objects", nan), nan, n_in),
        "export_scene": (*export, n_in),
        "build_geometry": (*flatten, n_out),
        "export total (budget)": (export[0] + flatten[0], export[1] + flatten[1], n_out),
        "BVH build (Tracer)": (*bvh, n_out),
    }, len(scene.instances)), t_entry


def _run_once():
    """Render once with the bench engine; returns ({stage: (wall s, cpu s,
    triangles)}, instance count). 'depsgraph evaluation' is the time from
    bpy.ops.render.render() until the engine receives the evaluated render
    depsgraph, plus the deferred subdivision."""
    (stages, n_instances), t_eval = _render(_stages)
    n = stages["export_scene"][2]
    t_eval += stages["  deferred subdivision"][0]
    return {"depsgraph evaluation": (t_eval, float("nan"), n), **stages}, n_instances


def _profile(top: int = 25):
    """cProfile export_scene + build_geometry on the render depsgraph."""
    from addon.export import export_scene
    from mdlc_core.trace.geometry import build_geometry

    def job(depsgraph, t_entry):
        _evaluate_deferred(depsgraph)
        prof = cProfile.Profile()
        prof.enable()
        scene, _, _ = export_scene(depsgraph)
        build_geometry(scene)
        prof.disable()
        return prof, t_entry

    prof, _ = _render(job)
    pstats.Stats(prof).sort_stats("tottime").print_stats(top)


def bench(variant: str, triangles: int, repeats: int, profile: bool) -> dict:
    _scene, objects = VARIANTS[variant](triangles)
    runs, counts = zip(*(_run_once() for _ in range(repeats)))
    best = {stage: (min(r[stage][0] for r in runs), min(r[stage][1] for r in runs),
                    runs[0][stage][2]) for stage in runs[0]}
    print(f"\n{variant}: {len(objects)} object(s), {counts[0]} mesh instance(s), "
          f"min of {repeats} run(s)")
    print(f"  {'stage':<24}{'seconds':>10}{'cpu s':>8}{'triangles':>14}")
    for stage, (sec, cpu, tris) in best.items():
        cpu_text = "" if math.isnan(cpu) else f"{cpu:.3f}"
        print(f"  {stage:<24}{sec:>10.3f}{cpu_text:>8}{tris:>14,}")
    total = best["export total (budget)"][0]
    verdict = "within" if total < BUDGET_SECONDS else "OVER"
    print(f"  export_scene + build_geometry {total:.3f} s: {verdict} the "
          f"{BUDGET_SECONDS:.0f} s budget")
    if profile:
        _profile()
    return best


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--triangles", type=int, default=None,
                   help="triangles per scene (default 1,000,000; 100,000 with --quick)")
    p.add_argument("--quick", action="store_true", help="small scenes, one run")
    p.add_argument("--variant", choices=[*VARIANTS, *SETS], default="both",
                   help="both = suzanne + instances (default); all adds points")
    p.add_argument("--repeats", type=int, default=None, help="runs per stage (default 3)")
    p.add_argument("--profile", action="store_true",
                   help="cProfile export_scene + build_geometry")
    args = p.parse_args(argv)
    triangles = args.triangles or (100_000 if args.quick else 1_000_000)
    repeats = args.repeats or (1 if args.quick else 3)
    addon.register()
    bpy.utils.register_class(_BenchEngine)
    variants = SETS.get(args.variant, [args.variant])
    print(f"bench_export: {triangles:,} triangles requested, {os.cpu_count()} CPU(s), "
          f"Blender {bpy.app.version_string}, core {os.path.dirname(mdlc_core.__file__)}")
    for v in variants:
        bench(v, triangles, repeats, args.profile)


if __name__ == "__main__":
    main()
