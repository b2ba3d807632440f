"""The packaged extension, tested as a user gets it: build the zip for this
platform and Python with tools/build_extension.py, install it into a throwaway
Blender profile in a fresh interpreter that cannot see this checkout, and
render the factory scene with it.

The wheels are downloaded at build time into a cache that outlives the test
(MDLC_WHEEL_CACHE, default REPO/dist/.wheel-cache), so a warm run needs no
network. The test is skipped only when pip cannot reach the package index.
"""
from __future__ import annotations

import importlib.util
import io
import json
import os
import subprocess
import sys
import textwrap
import zipfile

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULT_MARK = "MDLC_EXTENSION_RESULT "

# Run with `python -I` (no PYTHONPATH, no user site, no script folder on
# sys.path) from a temporary cwd. argv: REPO ZIP EXR.
PROBE = textwrap.dedent(r'''
    import importlib.machinery, importlib.util, json, os, sys, time, traceback

    REPO, ZIP, EXR = sys.argv[1:4]
    t0 = time.perf_counter()
    out = {"errors": [], "timings": {}}

    def inside(path, folder):
        path, folder = os.path.realpath(path), os.path.realpath(folder)
        return os.path.commonpath([path, folder]) == folder

    # The venv may hold an editable install of mdlc_core pointing into the
    # checkout (a setuptools meta-path finder): remove it and any sys.path
    # entry inside the checkout, then make sure neither the core nor the
    # add-on package of the checkout can be imported.
    sys.meta_path[:] = [f for f in sys.meta_path
                        if not getattr(f, "__module__", "").startswith("__editable__")]
    # (The checkout's own virtual environment, e.g. REPO/.venv, stays: it is
    # where bpy comes from.)
    venv = sys.prefix
    sys.path[:] = [p for p in sys.path if "__editable__" not in p
                   and (inside(p, venv) or not (os.path.isabs(p) and inside(p, REPO)))]
    out["checkout_importable"] = {
        name: importlib.util.find_spec(name) is not None for name in ("mdlc_core", "addon")}

    try:
        t = time.perf_counter()
        import bpy
        out["timings"]["import_bpy"] = time.perf_counter() - t

        # Modules the extension bundles must come from its wheels, as in a
        # real Blender whose Python has none of them (the venv does).
        site = os.path.join(bpy.utils.user_resource("EXTENSIONS"), ".local", "lib",
                            "python%d.%d" % sys.version_info[:2], "site-packages")
        bundled = ("mdlc_core", "embreex", "OpenEXR", "Imath", "numba", "llvmlite")
        out["preloaded"] = [m for m in bundled if m in sys.modules]

        class OnlyFromExtension:
            @staticmethod
            def find_spec(name, path=None, target=None):
                if name not in bundled:
                    return None
                spec = importlib.machinery.PathFinder.find_spec(name, [site])
                if spec is None:
                    raise ModuleNotFoundError(
                        "%s is not in the extension site-packages %s" % (name, site), name=name)
                return spec

        sys.meta_path.insert(0, OnlyFromExtension)

        t = time.perf_counter()
        bpy.ops.wm.read_factory_settings(use_empty=False)  # before installing: it resets add-ons
        out["timings"]["factory_settings"] = time.perf_counter() - t
        prefs = bpy.context.preferences
        out["repos"] = {r.module: r.directory for r in prefs.extensions.repos}

        t = time.perf_counter()
        res = bpy.ops.extensions.package_install_files(
            filepath=ZIP, repo="user_default", enable_on_install=True)
        out["timings"]["install"] = time.perf_counter() - t
        out["install_result"] = sorted(res)
        out["addons"] = [a.module for a in prefs.addons]
        engines = {getattr(e, "bl_idname", None): e for e in bpy.types.RenderEngine.__subclasses__()}
        out["engines"] = sorted(k for k in engines if k)
        out["engine_module"] = getattr(engines.get("MDLC"), "__module__", None)
        out["extension_site_packages"] = site
        out["site_packages_listing"] = sorted(os.listdir(site)) if os.path.isdir(site) else None
        out["module_files"] = {
            m: getattr(sys.modules.get(m), "__file__", None)
            for m in ("mdlc_core", "embreex", "numba", "llvmlite")}
        out["checkout_modules_loaded"] = sorted(
            name for name, mod in list(sys.modules.items())
            if isinstance(getattr(mod, "__file__", None), str) and inside(mod.__file__, REPO)
            and not inside(mod.__file__, venv))

        scene = bpy.context.scene
        world = scene.world or bpy.data.worlds.new("World")
        scene.world = world
        world.color = (0, 0, 0)
        if world.node_tree is not None:
            for n in world.node_tree.nodes:
                if n.type == "BACKGROUND":
                    n.inputs["Color"].default_value = (0, 0, 0, 1)
                    n.inputs["Strength"].default_value = 0.0
        r = scene.render
        r.resolution_x, r.resolution_y, r.resolution_percentage = 48, 27, 100
        r.engine = "MDLC"
        scene.mdlc.eye_samples = 4
        r.image_settings.media_type = "MULTI_LAYER_IMAGE"
        r.image_settings.color_depth = "32"
        r.filepath = EXR
        r.use_file_extension = False
        t = time.perf_counter()
        bpy.ops.render.render(write_still=True, scene=scene.name)
        out["timings"]["render"] = time.perf_counter() - t
        cache = os.environ.get("MDLC_CACHE_DIR", "")
        out["kernel_cache"] = cache
        out["kernel_cache_files"] = sum(len(f) for _, _, f in os.walk(cache)) if cache else 0

        import numpy as np
        import OpenEXR
        out["module_files"]["OpenEXR"] = OpenEXR.__file__
        combined = {}
        with OpenEXR.File(EXR, separate_channels=True) as f:
            out["exr_parts"] = [p.name() for p in f.parts]
            for part in f.parts:
                for name, ch in part.channels.items():
                    bits = name.split(".")
                    if len(bits) >= 2 and bits[-2] == "Combined":
                        combined[bits[-1]] = np.asarray(ch.pixels, dtype=np.float64)
        out["combined_channels"] = sorted(combined)
        rgb = np.stack([combined[c] for c in "RGB" if c in combined], axis=-1)
        out["combined"] = {
            "shape": list(rgb.shape),
            "all_finite": bool(np.isfinite(rgb).all()),
            "max": float(np.nanmax(rgb)),
            "mean": float(np.nanmean(rgb)),
            "nonzero_fraction": float((rgb.max(axis=-1) > 0).mean()),
        }
    except Exception:
        out["errors"].append(traceback.format_exc())
    out["timings"]["total"] = time.perf_counter() - t0
    print("MDLC_EXTENSION_RESULT " + json.dumps(out), flush=True)
''')


def _load_builder():
    spec = importlib.util.spec_from_file_location(
        "mdlc_build_extension", os.path.join(REPO, "tools", "build_extension.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _clean_env(profile: str) -> dict:
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("PYTHON", "BLENDER_USER_"))}
    env["BLENDER_USER_RESOURCES"] = profile
    for kind in ("CONFIG", "SCRIPTS", "EXTENSIONS", "DATAFILES"):
        env["BLENDER_USER_" + kind] = os.path.join(profile, kind.lower())
    return env


def test_extension_zip_installs_and_renders(tmp_path):
    builder = _load_builder()
    cache = os.environ.get("MDLC_WHEEL_CACHE") or os.path.join(REPO, "dist", ".wheel-cache")
    try:
        zips = builder.build(platforms=["linux-x64"], pythons=["%d.%d" % sys.version_info[:2]],
                             output_dir=str(tmp_path / "dist"), cache_dir=cache)
    except builder.DownloadError as ex:
        pytest.skip("pip could not download the bundled wheels: %s\n%s" % (ex, ex.pip_output[-3000:]))
    assert len(zips) == 1
    zip_path = zips[0]

    with zipfile.ZipFile(zip_path) as zf:
        names = zf.namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")
                or n.startswith("tests/") or "/tests/" in n]
    wheels = sorted(n for n in names if n.startswith("wheels/"))
    assert [w.split("-")[0] for w in wheels] == ["wheels/embreex", "wheels/llvmlite",
                                                 "wheels/mdlc_core", "wheels/numba",
                                                 "wheels/openexr"]
    # The core's wheel holds every module of the checkout's core, its
    # sub-packages (one per pipeline stage) included.
    core_wheel = next(w for w in wheels if w.startswith("wheels/mdlc_core-"))
    with zipfile.ZipFile(zip_path) as zf:
        wheel = zipfile.ZipFile(io.BytesIO(zf.read(core_wheel)))
    bundled = sorted(n for n in wheel.namelist() if n.endswith(".py"))
    core = os.path.join(REPO, "core")
    checkout = sorted(os.path.relpath(os.path.join(root, f), core).replace(os.sep, "/")
                      for root, _, files in os.walk(os.path.join(core, "mdlc_core"))
                      for f in files if f.endswith(".py"))
    assert bundled == checkout, sorted(set(checkout) ^ set(bundled))

    probe = tmp_path / "probe.py"
    probe.write_text(PROBE)
    profile = tmp_path / "profile"
    profile.mkdir()
    exr = tmp_path / "out.exr"
    proc = subprocess.run(
        [sys.executable, "-I", str(probe), REPO, zip_path, str(exr)],
        cwd=str(tmp_path), env=_clean_env(str(profile)),
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300,
    )
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith(RESULT_MARK)]
    assert proc.returncode == 0 and lines, proc.stdout[-5000:]
    res = json.loads(lines[-1][len(RESULT_MARK):])
    log = proc.stdout[-5000:]
    assert not res["errors"], res["errors"][0] + "\n" + log
    print("timings (s):", {k: round(v, 2) for k, v in res["timings"].items()})

    assert res["checkout_importable"] == {"mdlc_core": False, "addon": False}
    assert res["preloaded"] == []
    assert res["install_result"] == ["FINISHED"], log
    # Blender names an installed extension bl_ext.<repo>.<id>.
    assert "bl_ext.user_default.mdlc" in res["addons"], res["addons"]
    assert "MDLC" in res["engines"], res["engines"]
    assert res["engine_module"].startswith("bl_ext.user_default.mdlc"), res["engine_module"]
    # Wheels unpack into EXTENSIONS/.local/lib/pythonX.Y/site-packages.
    site = res["extension_site_packages"]
    assert site.startswith(str(profile)), site
    for m in ("mdlc_core", "embreex", "OpenEXR", "numba", "llvmlite"):
        f = res["module_files"][m]
        assert f and f.startswith(site + os.sep), (m, f)
    # The compiled kernels are cached in the extension's user directory.
    assert res["kernel_cache"].startswith(str(profile)), res["kernel_cache"]
    assert res["kernel_cache_files"] > 0
    assert res["checkout_modules_loaded"] == []

    c = res["combined"]
    assert c["shape"] == [27, 48, 3]
    assert c["all_finite"]
    assert c["max"] > 0 and c["mean"] > 0
    assert c["nonzero_fraction"] > 0.05, c
