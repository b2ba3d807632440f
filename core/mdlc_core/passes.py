"""Cycles' light passes: the light a pixel's gather points reflect, split
by the kind of the eye path's first bounce (diffuse, glossy, transmission)
and by whether it comes straight from a light (direct) or by way of
another surface (indirect).

At a rough first hit the diffuse lobe's light is diffuse and the specular
lobe's glossy; it is direct from lights, emitters and the world, indirect
from VPLs. Behind a mirror or glass (a specular first bounce: reflected is
glossy, refracted transmission) all reflected light is indirect, and what
the eye ray sees there is direct after one specular bounce and indirect
after more, as Cycles counts bounces. Light a medium scatters towards
the eye at a volume point seen directly is volume light.

Slots of the (..., 8, 3) radiance arrays: kind x 2 + indirect. Cycles
stores each surface pass divided by its kind's colour pass
(light_pass_images), so that (direct + indirect) x colour is the light
again; the volume passes have no colour and are stored as they are.
"""
from __future__ import annotations

import numpy as np

from .jit import inline

DIFFUSE, GLOSSY, TRANSMISSION, VOLUME = 0, 1, 2, 3
NO_CHAIN = -1  # EyeSamples.chain of a ray whose first hit is rough
SLOTS = 8
LIGHT_PASSES = ("diffuse_direct", "diffuse_indirect", "glossy_direct", "glossy_indirect",
                "transmission_direct", "transmission_indirect", "volume_direct",
                "volume_indirect")
COLOR_OF = ("diffuse_color", "glossy_color", "transmission_color", None)  # RenderOutput fields


def slot(kind, indirect):
    """The slot of a kind's direct (indirect = 0) or indirect (1) light."""
    return kind * 2 + indirect


@inline
def lobe_slot(chain, lobe, vpl):
    """The slot of a gather point's lobe (0 diffuse, else specular) lit by
    a light point (a VPL when vpl), for the compiled sums: behind a
    specular bounce (chain) everything is that bounce's kind, indirect; a
    volume point seen directly (chain VOLUME) is volume light."""
    if chain == VOLUME:
        return VOLUME * 2 + (1 if vpl else 0)
    if chain != NO_CHAIN:
        return chain * 2 + 1
    return (DIFFUSE if lobe == 0 else GLOSSY) * 2 + (1 if vpl else 0)


def divide_even(light: np.ndarray, color: np.ndarray) -> np.ndarray:
    """light / color per channel (..., 3), as Cycles divides a light pass by
    its colour pass (safe_divide_even_color): a channel whose colour is 0
    takes the mean of the other channels' ratios (a grey guess), all three 0
    where the colour is black."""
    zero = color == 0
    ratio = np.where(zero, 0.0, light / np.where(zero, 1.0, color))
    known = (~zero).sum(axis=-1, keepdims=True)
    guess = ratio.sum(axis=-1, keepdims=True) / np.maximum(known, 1)
    return np.where(zero, guess, ratio)


def light_pass_images(output) -> dict:
    """{LIGHT_PASSES name: (H, W, 3) float32} of a RenderOutput rendered
    with light passes: each slot's light divided by its kind's colour
    (divide_even), as Cycles stores its Direct and Indirect passes."""
    images = {}
    for k, name in enumerate(LIGHT_PASSES):
        light = output.light_passes[:, :, k].astype(np.float64)
        if COLOR_OF[k // 2] is not None:
            light = divide_even(light, getattr(output, COLOR_OF[k // 2]).astype(np.float64))
        images[name] = light.astype(np.float32)
    return images
