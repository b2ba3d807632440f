"""Gather: eye rays into gather points and the per-pixel gather trees over them."""
