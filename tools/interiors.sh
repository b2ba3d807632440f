#!/usr/bin/env bash
# Interiors lit through a window, MDLC's indirect light against Cycles:
# rewrites docs/interiors.md and docs/images/interiors_*.png.
#   tools/interiors.sh [--size W H] [--ref-spp N] [--scenes sun sky] [--quick]
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
exec python "$REPO/tools/interiors.py" "$@"
