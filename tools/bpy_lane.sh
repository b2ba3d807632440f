#!/usr/bin/env bash
# The second test lane: the whole suite on the newest bpy from PyPI (Python
# 3.13, numpy 2; tools/requirements-bpy-latest.txt), in a virtual environment
# outside the checkout ($MDLC_BPY_LATEST_VENV, default ../.cache/venv-bpy-latest).
#   tools/bpy_lane.sh [--if-cached] [pytest args]
# --if-cached runs only when that environment exists (CI), else says so.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${MDLC_BPY_LATEST_VENV:-$(dirname "$REPO")/.cache/venv-bpy-latest}"
REQ="$REPO/tools/requirements-bpy-latest.txt"
if [ "${1:-}" = "--if-cached" ]; then
    shift
    if [ ! -x "$VENV/bin/python" ]; then
        echo "bpy lane skipped: no environment at $VENV (tools/bpy_lane.sh makes one)"
        exit 0
    fi
fi
if [ ! -x "$VENV/bin/python" ]; then
    PY="${MDLC_PYTHON313:-$(command -v python3.13)}"
    "$PY" -m venv "$VENV"
fi
STAMP="$VENV/.mdlc-requirements"
WANT="$(sha256sum "$REQ" | cut -d' ' -f1)"
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$WANT" ]; then
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r "$REQ"
    echo "$WANT" > "$STAMP"
fi
"$VENV/bin/python" -c "import bpy, numpy, sys; print('bpy', bpy.app.version_string, '| Python', sys.version.split()[0], '| numpy', numpy.__version__)"
cd "$REPO" && PYTHONPATH="$REPO/core" exec "$VENV/bin/python" -m pytest -p no:cacheprovider "$@"
