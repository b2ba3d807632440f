"""Cuts: the pair term, its bounds, and the sums over gather-light pairs."""
