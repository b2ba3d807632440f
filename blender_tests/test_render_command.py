"""The README's render command (tools/render.py) end to end, in a fresh
process: files, passes, statistics, and a non-zero exit for a bad scene."""
import os
import subprocess
import sys

import numpy as np

import bpy
import harness
from addon.passes import pass_name

RENDER = os.path.join(harness.REPO, "tools", "render.py")


def run(*args):
    return subprocess.run([sys.executable, RENDER, *args], capture_output=True, text=True,
                          timeout=300, cwd=harness.REPO)


def test_renders_the_bundled_scene(tmp_path):
    out = tmp_path / "showcase"
    proc = run("--output", str(out), "--percentage", "25", "--samples", "1")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "statistics" in proc.stdout and "shadow rays" in proc.stdout
    passes = harness.read_exr(str(out) + ".exr")
    assert set(passes) >= {"Combined", "Depth", "Normal", pass_name("DiffCol")}
    combined = passes["Combined"]
    assert combined.shape == (45, 80, 4) and np.isfinite(combined).all()
    assert combined[..., :3].mean() > 0.05
    assert os.path.getsize(str(out) + ".png") > 1000


def test_bad_scene_exits_non_zero(scene, tmp_path):
    bpy.data.objects.remove(bpy.data.objects["Cube"])
    path = str(tmp_path / "nothing.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)
    proc = run(path, "--output", str(tmp_path / "nothing"))
    assert proc.returncode != 0
    assert proc.stderr.startswith("error: Nothing to render"), proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
