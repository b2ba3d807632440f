#!/usr/bin/env bash
# Regenerate every measured document and chart of docs/ in one run:
# docs/benchmarks.md and docs/mdlc.md (tools/benchmarks.sh), docs/speed_accuracy.md
# (tools/speed_accuracy.sh), docs/defaults.md (tools/defaults_sweep.sh),
# docs/motion_blur.md (tools/motion_blur.sh), docs/volumes.md (tools/volumes.sh),
# docs/interiors.md (tools/interiors.sh),
# docs/denoise.md (tools/denoise_compare.sh),
# docs/validation.md (tools/validate_cycles.py), docs/viewport.md and the
# Properties screenshots (tools/blender_lane.sh, real Blender), with their
# images. Each header names the commit it was measured at.   tools/docs.sh
set -e
HERE="$(dirname "${BASH_SOURCE[0]}")"
"$HERE/benchmarks.sh"
"$HERE/speed_accuracy.sh"
"$HERE/defaults_sweep.sh"
"$HERE/motion_blur.sh"
"$HERE/volumes.sh"
"$HERE/interiors.sh"
"$HERE/denoise_compare.sh"
source "$HERE/env.sh"
python "$HERE/validate_cycles.py"
"$HERE/blender_lane.sh"
