"""Persistent Data (render.use_persistent_data): a second F12 of an
unchanged scene reuses the export and every prepared stage (no geometry,
BVH or light stage in its timings), an edit rebuilds only what it
changed, and every render equals the one a fresh engine makes."""
import bpy
import numpy as np

import harness
from addon.engine import last_render

RES = (48, 27)
SETTINGS = dict(eye_samples=2, indirect_paths=2000, indirect_bounces=2)


def _scene(persistent: bool):
    """Set up once: setting render.engine again, even to MDLC, frees
    Blender's persistent engines."""
    scene = harness.factory_scene(RES)
    harness.add_floor(0.5)
    scene.render.use_persistent_data = persistent
    scene.render.engine = "MDLC"
    for name, value in SETTINGS.items():
        setattr(scene.mdlc, name, value)
    return scene


def _render(scene):
    out = harness.render_to_passes(scene)["Combined"]
    stats = last_render["stats"]
    return out, last_render["rebuilt"], dict(stats.seconds, shadow_rays=stats.shadow_rays)


def test_second_render_reuses_the_export_and_prepared_stages():
    scene = _scene(True)
    first, rebuilt, seconds = _render(scene)
    before = seconds
    assert rebuilt == ["geometry", "lights", "materials"]
    assert {"geometry", "bvh", "lights", "light_tree"} <= set(seconds)
    rays = seconds["shadow_rays"]
    again, rebuilt, seconds = _render(scene)
    assert rebuilt == []
    assert seconds["shadow_rays"] == rays  # this render's rays, not the tracer's total
    assert not {"geometry", "bvh", "lights", "light_tree"} & set(seconds)
    np.testing.assert_array_equal(again, first)
    def stages(times):
        return ", ".join(f"{k} {1e3 * v:.1f} ms" for k, v in times.items() if k != "shadow_rays")
    print(f"\npersistent data, first render: {stages(before)}; second: {stages(seconds)}")
    bpy.data.lights["Light"].energy *= 0.5
    dimmer, rebuilt, _ = _render(scene)
    assert rebuilt == ["lights"]
    bpy.data.objects["Cube"].location.x += 0.3
    moved, rebuilt, _ = _render(scene)
    assert rebuilt == ["geometry", "lights"]
    # The same edits in a scene rendered afresh give the same image.
    scene.render.use_persistent_data = False
    fresh, rebuilt, _ = _render(scene)
    assert rebuilt is None
    np.testing.assert_array_equal(moved, fresh)
    assert abs(dimmer.mean() - first.mean()) > 0.05 * first.mean()
