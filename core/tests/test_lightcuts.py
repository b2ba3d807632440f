"""Light trees, node bounds and lightcuts against the exact sum over the
same light points."""
import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.cuts.arrays import (WALK_LEVELS, gather_nodes, gather_points, light_arrays,
                                   light_nodes)
from mdlc_core.cuts.bounds import pair_bounds
from mdlc_core.cuts.exact import shade_exact
from mdlc_core.cuts.pair_terms import pair_terms
from mdlc_core.cuts.refine import light_representatives, shade_lightcuts
from mdlc_core.gather.points import ShadingPoints
from mdlc_core.gather.tree import build_gather_trees
from mdlc_core.lights.points import DIRECTIONAL, OMNI, ORIENTED, LightPoints, make_points
from mdlc_core.lights.tree import build_light_tree
from mdlc_core.scene import LUMINANCE
from mdlc_core.settings import CutSettings
from checks import assert_within_bound, luminance, relative_errors, render_pair
from scenes import floor_scene, many_lights_scene, translate

BUILDERS = ["agglomerative", "morton"]


def mixed_lights(n=600, seed=0):
    """Every kind with every per-point option: spots, falloff offsets,
    spreads, phase lobes."""
    rng = np.random.default_rng(seed)
    k = n // 4
    pos = np.c_[rng.uniform(-2, 2, (k, 2)), rng.uniform(0.05, 2, k)]
    omni = make_points(OMNI, pos, np.zeros(3), rng.uniform(0, 1, (k, 3)), 0, falloff_offset=0.01)
    lobed = np.arange(k) % 2 == 0  # volume VPLs: Henyey-Greenstein lobes about random axes
    axis = rng.normal(size=(k, 3))
    omni.normal = np.where(lobed[:, None], axis / np.linalg.norm(axis, axis=1, keepdims=True),
                           0.0)
    omni.phase_g = np.where(lobed, rng.uniform(0.0, 0.9, k), 0.0)
    spot_m = np.eye(4)
    spot_m[:3, :3] = [[1, 0, 0], [0, 0.8, -0.6], [0, 0.6, 0.8]]
    spots = make_points(OMNI, pos + 0.3, np.zeros(3), rng.uniform(0, 1, (k, 3)), 1, spot_m,
                        spot=(np.cos(0.5), 4.0))
    normal = rng.normal(size=(k, 3))
    normal[:, 2] = -np.abs(normal[:, 2]) - 0.5
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    area = LightPoints.concatenate([
        make_points(ORIENTED, pos[i:i + 1] - 0.2, normal[i], rng.uniform(0, 1, 3), 2,
                    spread=(np.tan(0.6), 1.0 / (np.tan(0.6) - 0.6)) if i % 2 else None)
        for i in range(k)])
    d = rng.normal(size=(k, 3))
    d[:, 2] = np.abs(d[:, 2])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    sun = make_points(DIRECTIONAL, d, np.zeros(3), rng.uniform(0, 0.1, (k, 3)), 3)
    return LightPoints.concatenate([omni, spots, area, sun])


def random_points(n, glossy, seed=1, volume=None):
    """n gather points above z = -0.2; volume: None, or the anisotropy of
    the half of them that become volume points ("mixed": random in [0,
    0.9]), with random phase axes and a diffuse weight only."""
    rng = np.random.default_rng(seed)
    pos = np.c_[rng.uniform(-2.5, 2.5, (n, 2)), rng.uniform(-0.2, 0.5, n)]
    normal = rng.normal(size=(n, 3))
    normal[:, 2] = np.abs(normal[:, 2]) + 0.3
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    wo = rng.normal(size=(n, 3))
    wo += normal * (np.abs(wo @ np.ones(3))[:, None] + 0.1)
    wo /= np.linalg.norm(wo, axis=1, keepdims=True)
    wo = np.where((np.einsum("ij,ij->i", wo, normal) > 0.05)[:, None], wo, normal)
    coef = rng.uniform(0.01, 0.3, (n, 3 if glossy else 1, 3))
    points = ShadingPoints(pos, normal, normal, wo, rng.uniform(0.01, 0.6, n), coef)
    if volume is not None:
        vol = np.arange(n) % 2 == 0
        g = rng.uniform(0.0, 0.9, n) if volume == "mixed" else np.full(n, float(volume))
        axis = rng.normal(size=(n, 3))
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        points.normal[vol] = np.where((g[vol] > 0)[:, None], axis[vol], 0.0)
        points.geometric_normal = np.where(vol[:, None], 0.0, points.geometric_normal)
        points.coefficient[vol, 1:] = 0.0
        points.volume, points.phase_g = vol, np.where(vol, g, 0.0)
    return points


def leaf_sets(tree):
    """For every node, the light points under it (lists, by DFS)."""
    sets = [None] * len(tree)
    for root in tree.roots:
        stack = [(int(root), False)]
        while stack:
            node, done = stack.pop()
            if tree.left[node] < 0:
                sets[node] = [node]
            elif done:
                sets[node] = sets[tree.left[node]] + sets[tree.right[node]]
            else:
                stack += [(node, True), (int(tree.left[node]), False),
                          (int(tree.right[node]), False)]
    return sets


@pytest.mark.parametrize("builder", BUILDERS)
def test_tree_partitions_the_lights(builder):
    lights = mixed_lights()
    lights.intensity[::37] = 0.0  # zero-power lights stay out of the tree
    tree = build_light_tree(lights, builder)
    sets = leaf_sets(tree)
    under = np.concatenate([sets[r] for r in tree.roots])
    assert sorted(under) == sorted(np.nonzero(lights.intensity.sum(1) > 0)[0])
    assert len(tree.roots) == 3
    inner = np.nonzero(tree.left >= 0)[0]
    for node in inner:
        leaves = np.array(sets[node])
        assert np.allclose(tree.intensity[node], lights.intensity[leaves].sum(0))
        assert (tree.lo[node] <= lights.position[leaves].min(0) + 1e-12).all()
        assert (tree.hi[node] >= lights.position[leaves].max(0) - 1e-12).all()
        assert len(set(lights.kind[leaves])) == 1
        if lights.kind[leaves[0]] == ORIENTED:
            cos = lights.normal[leaves] @ tree.axis[node]
            assert (np.arccos(np.clip(cos, -1, 1)) <= tree.half[node] + 1e-9).all()


def test_light_representatives_follow_luminance():
    """A node's representative under a seed (cuts/refine.py: a seeded walk
    of WALK_LEVELS levels, then one of the representatives stored for the
    node reached) is one of its lights; over seeds the walk reaches each
    node in proportion to its luminance, each stored set takes the first
    child in proportion to its luminance, and two seeds agree as often as
    chance."""
    lights = mixed_lights()
    tree = build_light_tree(lights, "agglomerative")
    lt = light_nodes(tree)
    sets = leaf_sets(tree)
    seeds = np.arange(20000, dtype=np.int64) * 7 + 3
    out = np.zeros(len(seeds), np.int64)
    inner = np.nonzero(tree.left >= 0)[0]
    order = inner[np.argsort(-np.array([len(sets[n]) for n in inner]))]
    for node in order[[0, 5, 40]]:
        leaves = np.array(sets[node])
        light_representatives(lt, np.full(len(seeds), lt.new_id[node]), seeds, out)
        assert set(out) <= set(leaves)
        # The walk's ends (nodes WALK_LEVELS below, or leaves above that)
        # are reached in proportion to luminance: binomial, 4.5 sigma.
        ends = [lt.new_id[node]]
        for _ in range(WALK_LEVELS):
            ends = [c for e in ends for c in (lt.child[e] if lt.child[e, 0] >= 0 else [e])]
        old = np.full(len(lt.child), -1)
        old[lt.new_id[lt.new_id >= 0]] = np.nonzero(lt.new_id >= 0)[0]
        for e in ends:
            under = np.isin(out, sets[old[e]])
            share = tree.lum[old[e]] / tree.lum[node]
            sigma = np.sqrt(share * (1 - share) / len(seeds))
            assert abs(under.mean() - share) <= 4.5 * sigma + 1e-12
    # Each stored set takes a node's first child with its luminance share.
    first = lt.child[:, 0]
    inner_new = np.nonzero(first >= 0)[0]
    share = lt.left_share[inner_new]
    start, stop = first[inner_new], lt.child[inner_new, 1]
    rep_node = lt.new_id[lt.rep[inner_new]]  # (nodes, sets) the leaf nodes of the representatives
    in_first = (rep_node >= start[:, None]) & (rep_node < stop[:, None])
    assert (rep_node >= inner_new[:, None]).all()
    # chi-square over the nodes with both children lit: about 1 per node
    r = lt.rep.shape[1]
    both = (share > 0.05) & (share < 0.95)
    chi2 = ((in_first.sum(1) - r * share) ** 2 / (r * share * (1 - share)))[both]
    assert both.sum() > 100
    assert chi2.mean() < 1 + 5 * np.sqrt(2 / both.sum())
    # Different seeds draw independently: two seeds apart agree as often as chance.
    node = lt.new_id[order[0]]
    a, b = np.zeros_like(out), np.zeros_like(out)
    light_representatives(lt, np.full(len(seeds), node), seeds, a)
    light_representatives(lt, np.full(len(seeds), node), seeds + 1, b)
    lum = tree.lum[np.array(sets[order[0]])] / tree.lum[order[0]]
    assert abs((a == b).mean() - (lum ** 2).sum()) < 0.02


def gather_leaf_sets(gather, node):
    """The gather points under a gather-tree node (a leaf's representative
    is its own point)."""
    if gather.left[node] < 0:
        return [int(gather.rep[0, node])]
    return gather_leaf_sets(gather, gather.left[node]) + gather_leaf_sets(gather, gather.right[node])


@pytest.mark.parametrize("glossy, volume", [(False, None), (True, None), (False, 0.0),
                                            (True, 0.6), (False, "mixed")])
@pytest.mark.parametrize("cluster", [1, 8])
def test_bounds_hold_for_every_pair_of_two_nodes(glossy, volume, cluster):
    """The bound of a (gather node, light node) pair is at least the summed
    unoccluded contribution of all its gather points with all its lights,
    for every kind and lobe: for single gather points (Lightcuts) and for
    gather clusters of 8 points (MDLC's product graph), of surface points
    and of volume points (isotropic, g = 0.6, mixed anisotropies) mixed
    among them."""
    lights = mixed_lights(400)
    tree = build_light_tree(lights, "agglomerative")
    sets = leaf_sets(tree)
    points = random_points(320, glossy, volume=volume)
    groups = len(points) // cluster
    gather = build_gather_trees(points, np.arange(len(points)) // cluster, groups, 0.5)
    gt, lt = gather_nodes(gather), light_nodes(tree)
    gp, lp = gather_points(points), light_arrays(lights)
    members = [gather_leaf_sets(gather, r) for r in gather.roots]
    assert all(len(m) == cluster for m in members)
    rng = np.random.default_rng(5)
    nodes = np.concatenate([rng.choice(np.nonzero(tree.left >= 0)[0], 120, replace=False),
                            rng.choice(np.nonzero(tree.left < 0)[0], 60, replace=False)])
    checked = 0
    for node in nodes:
        leaves = np.array(sets[node])
        b = pair_bounds(gt, gather.roots, lt, np.full(groups, lt.new_id[node]))
        j = np.concatenate([np.repeat(m, len(leaves)) for m in members])
        li = np.tile(leaves, len(j) // len(leaves))
        t, _, _ = pair_terms(gp, j, lp, li, points.lobes)
        value = np.einsum("pl,plc,pc->p", t, points.coefficient[j] * LUMINANCE,
                          lights.intensity[li])
        exact = np.bincount(np.repeat(np.arange(groups), cluster * len(leaves)), weights=value,
                            minlength=groups)
        assert (exact <= b * (1 + 1e-9) + 1e-300).all(), node
        checked += int((exact > 0).sum())
    assert checked > 5000 // cluster


# Largest share of a pixel's gather-light pairs its cut may hold.
PAIR_SHARE = {("LIGHTCUTS", 1000): 0.25, ("LIGHTCUTS", 10000): 0.03,
              ("MDLC", 1000): 0.08, ("MDLC", 10000): 0.015}


@pytest.mark.parametrize("method", ["LIGHTCUTS", "MDLC"])
@pytest.mark.parametrize("count, glossy, size, spp", [
    (1000, False, (32, 24), 16), (1000, True, (32, 24), 16), (10000, False, (24, 18), 16)])
def test_cut_within_twice_the_error_ratio(method, count, glossy, size, spp):
    """The acceptance criterion: 99% of pixels within 2 x error_ratio of the
    exact sum; cuts a small share of the pairs."""
    scene = many_lights_scene(count, *size, glossy=glossy)
    cuts, exact = render_pair(scene, method, spp)
    err = relative_errors(cuts, exact)
    assert len(err) > 0.9 * size[0] * size[1]
    assert np.quantile(err, 0.99) <= 2 * 0.02
    assert np.isfinite(cuts.combined).all()
    share = cuts.stats.cut_per_pixel / cuts.stats.pairs_per_pixel
    assert share < PAIR_SHARE[method, count] * (1.5 if glossy else 1.0)
    assert_within_bound(cuts, exact)  # the Error Bound pass bounds the actual error


def test_max_cut_and_floor():
    scene = many_lights_scene(1000, 16, 12)
    small = m.render(scene, m.RenderSettings(eye_samples=2, cut=CutSettings(max_cut=8)))
    # Every pixel needs more than 8 pairs: every cut stops at exactly 8.
    assert small.stats.max_cut == 8 and (small.cut_size == 8).all()
    assert np.isfinite(small.combined).all() and not small.stats.nonfinite
    # A floor above every pixel's brightness makes the criterion absolute:
    # cuts shrink, and a zero floor refines dark pixels further.
    high = m.render(scene, m.RenderSettings(eye_samples=2, cut=CutSettings(floor=10.0)))
    none = m.render(scene, m.RenderSettings(eye_samples=2, cut=CutSettings(floor=0.0)))
    base = m.render(scene, m.RenderSettings(eye_samples=2))
    assert high.stats.cut_per_pixel < base.stats.cut_per_pixel <= none.stats.cut_per_pixel


def test_lightcuts_at_points_against_exact():
    """Per gather point, on both sides: the cut within its error bound of the
    exact sum, also where the cut stops at max_cut, and on average within
    the error ratio of it (1.8% with cuts truncated, 1.5% without)."""
    scene = many_lights_scene(2000, 8, 6)
    r = m.Renderer(scene, m.RenderSettings(method="LIGHTCUTS"))
    points = random_points(400, glossy=False)
    points.position[:, 2] = 0.0
    points.normal[:] = points.geometric_normal[:] = [0, 0, 1]
    floor = np.full(len(points), 1e-5)
    exact = shade_exact(points, r.light_arrays, r.tracer).radiance @ LUMINANCE
    assert (exact > 0).all()
    for max_cut in (300, 4000):
        settings = CutSettings(max_cut=max_cut)
        cuts = shade_lightcuts(points, floor, r.light_arrays, r.light_nodes, r.tree, r.tracer,
                               settings)
        lum = cuts.radiance @ LUMINANCE
        assert (np.abs(lum - exact) <= cuts.error_bound * (1 + 1e-9)).all()
        assert (cuts.cut_size == max_cut).any() == (max_cut == 300)
        assert np.mean(np.abs(lum - exact) / exact) <= settings.error_ratio


def test_degenerate_lights_stay_finite():
    """Coincident lights, zero-power lights and a light almost touching the
    floor: finite, within the error bound of the exact sum on both sides,
    and the cuts that need more than the maximum stop at it."""
    sc = floor_scene(0.5, width=12, height=12, ortho_scale=2.0)
    for i in range(50):
        sc.lights.append(m.Light(f"same{i}", "POINT", np.ones(3), 10.0, translate(0.3, 0.2, 1)))
        sc.lights.append(m.Light(f"zero{i}", "POINT", np.ones(3), 0.0, translate(0, 0, 2)))
    sc.lights.append(m.Light("touch", "POINT", np.ones(3), 5.0, translate(0, 0, 1e-4)))
    cuts, exact = render_pair(sc, "LIGHTCUTS", 4, cut=CutSettings(max_cut=30))
    assert_within_bound(cuts, exact)
    assert cuts.stats.max_cut == 30
    la, lb = luminance(cuts), luminance(exact)
    assert np.quantile(np.abs(la - lb) / lb, 0.99) <= 0.04
