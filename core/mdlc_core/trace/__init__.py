"""Trace: world-space triangles, Embree ray queries, surface hits and shadow rays."""
