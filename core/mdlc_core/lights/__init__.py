"""Lights: every source of light as light points, and the light tree over them."""
