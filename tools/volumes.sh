#!/usr/bin/env bash
# Volumes against Cycles and their cost: rewrites docs/volumes.md and
# docs/images/volumes.png.   tools/volumes.sh [--size W H]
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
exec python "$REPO/tools/volumes.py" "$@"
