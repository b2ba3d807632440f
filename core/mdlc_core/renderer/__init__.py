"""Renderer: a scene prepared once, then shaded in bands into the passes."""
