#!/usr/bin/env bash
# The sweep behind MDLC's defaults: rewrites docs/defaults.md and
# docs/images/defaults_sweep.png.   tools/defaults_sweep.sh [--size W H] [--scenes N ...]
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
exec python "$REPO/tools/defaults_sweep.py" "$@"
