"""Participating media: the media table (media.py), the walk along a ray
through the media's boundaries (walk.py: transmittance of shadow rays,
distance samples and emission along eye rays) and the volume gather
points placed along eye rays (gather.py)."""
