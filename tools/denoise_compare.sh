#!/usr/bin/env bash
# Denoising against converged Cycles at equal time: rewrites docs/denoise.md.
#   tools/denoise_compare.sh [--size W H]
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
exec python "$REPO/tools/denoise_compare.py" "$@"
