"""Animation renders (`-a`): frames are deterministic (every seed comes from
the scene's settings: no clock, no process state) and a still scene seen by
a moving camera does not flicker, because the light points and VPLs are
mostly the same in every frame: Where the Camera Looks places them by the
camera, but traces paths in powers of two times Indirect Paths with the
same random numbers (lights/importance.py).

The scene: a box and a sphere before a wall on a floor, lit by a spot and a
point light with indirect light, seen by an orthographic camera that slides
parallel to the wall by exactly one pixel per frame; so frame f + 1 is
frame f moved one pixel left, up to sampling noise."""
import os
import subprocess
import sys

import numpy as np

import bpy
import harness

RES = (64, 36)
ORTHO_SCALE = 8.0  # metres across the image: 8 pixels per metre
FRAMES = 10


def sliding_camera_scene():
    scene = harness.factory_scene(RES)
    harness.diffuse_materials()
    bpy.ops.mesh.primitive_plane_add(size=40, location=(0, 0, -1))
    bpy.context.object.data.materials.append(harness.diffuse_material("Floor", (0.6, 0.6, 0.6)))
    bpy.ops.mesh.primitive_plane_add(size=40, location=(0, 3, 0), rotation=(np.pi / 2, 0, 0))
    bpy.context.object.data.materials.append(harness.diffuse_material("Wall", (0.7, 0.5, 0.4)))
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.7, location=(2.5, 1.0, -0.3))
    bpy.context.object.data.materials.append(harness.diffuse_material("Ball", (0.2, 0.4, 0.8)))
    light = bpy.data.objects["Light"]
    light.location = (-1.5, -2.0, 2.5)
    light.data.energy = 800.0
    spot = bpy.data.objects.new("Spot", bpy.data.lights.new("Spot", "SPOT"))
    spot.data.energy, spot.data.spot_size = 1500.0, 0.8
    spot.location, spot.rotation_euler = (3.0, -3.0, 3.0), (0.9, 0.0, 0.6)
    scene.collection.objects.link(spot)
    cam = scene.camera
    cam.data.type, cam.data.ortho_scale = "ORTHO", ORTHO_SCALE
    cam.rotation_euler = (np.pi / 2, 0, 0)  # looking along +y at the wall
    scene.frame_start, scene.frame_end = 1, FRAMES
    for f in range(1, FRAMES + 1):
        cam.location = (-2.0 + (f - 1) * ORTHO_SCALE / RES[0], -6.0, 0.5)
        cam.keyframe_insert("location", frame=f)
    scene.render.engine = "MDLC"
    scene.mdlc.eye_samples = 16
    scene.mdlc.indirect_paths = 20000
    scene.frame_set(1)
    return scene


def render_animation(scene, directory) -> list:
    """Each frame's Combined (H, W, 4), through render(animation=True)."""
    image = scene.render.image_settings
    image.media_type = "MULTI_LAYER_IMAGE"
    image.color_depth = "32"
    scene.render.filepath = os.path.join(directory, "frame_####")
    bpy.ops.render.render(animation=True)
    return [harness.read_exr(os.path.join(directory, f"frame_{f:04d}.exr"))["Combined"]
            for f in range(scene.frame_start, scene.frame_end + 1)]


def flicker(frames, shift=1, block=8):
    """Mean relative change from frame to frame of the same scene point
    (frame f + 1 shifted `shift` pixels right onto frame f), per pixel and
    of block x block means (what survives the noise averaging out: jumping
    light points)."""
    pixel, blocks = [], []
    for a, b in zip(frames, frames[1:]):
        a, b = a[..., :3].mean(-1)[:, shift:], b[..., :3].mean(-1)[:, :a.shape[1] - shift]
        pixel.append(np.mean(np.abs(b - a)) / a.mean())
        h, w = (a.shape[0] // block) * block, (a.shape[1] // block) * block
        ma = a[:h, :w].reshape(h // block, block, w // block, block).mean((1, 3))
        mb = b[:h, :w].reshape(h // block, block, w // block, block).mean((1, 3))
        blocks.append(np.mean(np.abs(mb - ma)) / ma.mean())
    return float(np.mean(pixel)), float(np.mean(blocks))


def test_still_scene_with_a_moving_camera_does_not_flicker(tmp_path):
    frames = render_animation(sliding_camera_scene(), str(tmp_path))
    assert all(np.isfinite(f).all() for f in frames)
    pixel, blocks = flicker(frames)
    # The same scene point through another pixel: eye-sample noise only.
    # Measured 1.19% per pixel and 0.17% of 8x8 means without Where the
    # Camera Looks, 1.50% and 0.26% with it (0.55% with paths not rounded
    # to powers of two); with the light points and VPLs seeded by frame
    # instead, 1.66% and 0.79%.
    print(f"\nframe-to-frame change: {100 * pixel:.2f}% per pixel, "
          f"{100 * blocks:.2f}% of 8x8 means")
    assert blocks < 0.005
    assert pixel < 0.02
    # ...while the camera does move the image: compared through the same
    # pixels (shift 0) or two pixels off, the frames differ far more.
    for shift in (0, 2):
        assert flicker(frames, shift)[1] > 2 * blocks


def test_two_processes_render_the_same_frame_bit_for_bit(tmp_path):
    scene = sliding_camera_scene()
    scene.frame_set(4)
    path = str(tmp_path / "sliding.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)
    images = []
    for k in range(2):
        out = str(tmp_path / f"run{k}")
        proc = subprocess.run([sys.executable, os.path.join(harness.REPO, "tools", "render.py"),
                               path, "--output", out, "--frame", "4"],
                              capture_output=True, text=True, timeout=600, cwd=harness.REPO)
        assert proc.returncode == 0, proc.stderr[-3000:]
        images.append(harness.read_exr(out + ".exr")["Combined"])
    assert images[0][..., :3].mean() > 0.01
    assert np.array_equal(images[0], images[1])
