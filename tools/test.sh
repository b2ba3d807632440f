#!/usr/bin/env bash
# Run the whole test suite (core and bpy tests). Extra arguments go to pytest.
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
cd "$REPO" && exec python -m pytest "$@"
