"""The edge pass (renderer/schedule.py): pixels on high-contrast edges are
rendered again with RenderSettings.edge_samples eye samples, the rest of
the image is left as the first pass made it."""
import numpy as np

import mdlc_core as m
from mdlc_core.renderer.schedule import EDGE_CONTRAST, edge_pixels
from scenes import floor_scene, plane, translate


def _dark_panel():
    """The sun straight down on a grey floor, part of the view covered by a
    dark panel 1 m up whose edge runs diagonally across the pixels."""
    scene = floor_scene(0.5, width=24, height=24, ortho_scale=2.4)
    scene.meshes.append(plane(4.0, name="panel"))
    turn = translate(-2.0, -2.0, 1.0)
    c, s = np.cos(0.6), np.sin(0.6)
    turn[:2, :2] = [[c, -s], [s, c]]
    scene.materials.append(m.Material("dark", np.full(3, 0.02, np.float32)))
    scene.instances.append(m.Instance(1, turn, np.array([1])))
    scene.lights.append(m.Light("sun", "SUN", np.ones(3), 3.0, np.eye(4), angle=0.0))
    return scene


def test_edge_pixels_are_where_the_neighbourhood_spans_more_than_the_contrast():
    rgb = np.ones((6, 7, 3))
    rgb[:, 4:] = 0.1  # a step of 10x between columns 3 and 4
    rgb[0, 0] = 0.9 * EDGE_CONTRAST  # a bump, under the contrast
    rgb[5, 0] = 1.1 * EDGE_CONTRAST  # a spot, over it
    found = edge_pixels(rgb, floor=1e-3)
    want = np.zeros((6, 7), bool)
    want[:, 3:5] = True
    want[4:, :2] = True
    assert set(found) == set(np.flatnonzero(want))
    # Noise in the dark (below the floor) is no edge, above it it is.
    noise = np.random.default_rng(1).uniform(1e-5, 1e-4, (6, 7, 1)) * np.ones(3)
    assert len(edge_pixels(noise, floor=1e-3)) == 0
    assert len(edge_pixels(noise, floor=1e-6)) > 0


def test_edge_pass_renders_edges_again_and_leaves_the_rest():
    scene = _dark_panel()
    base = dict(method="MDLC", eye_samples=4)
    first = m.render(scene, m.RenderSettings(**base))
    again = m.render(scene, m.RenderSettings(edge_samples=64, **base))
    ref = m.render(scene, m.RenderSettings(method="MDLC", eye_samples=1024)).combined[..., :3]
    edges = np.zeros(24 * 24, bool)
    edges[edge_pixels(first.combined[..., :3], 1e-3)] = True
    edges = edges.reshape(24, 24)
    assert again.stats.edge_pixels == edges.sum()
    assert 24 <= edges.sum() <= 24 * 6  # the diagonal, a few pixels wide
    # Off the edges, the first pass's pixels as they were.
    assert np.array_equal(again.combined[~edges], first.combined[~edges])
    assert np.isfinite(again.combined).all()
    err_first = np.abs(first.combined[..., :3] - ref)[edges].mean()
    err_again = np.abs(again.combined[..., :3] - ref)[edges].mean()
    assert err_again < 0.4 * err_first  # measured: 0.0357 -> 0.0052
    # Every pixel counted once; the gather points of both passes.
    assert again.stats.pixels == 24 * 24
    assert again.stats.gather_points == first.stats.gather_points + 64 * edges.sum()
