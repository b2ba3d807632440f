"""BSDF: materials as lobe weights, GGX microfacet terms and image textures."""
