# Source this: creates or reuses the project's virtual environment with the
# pinned requirements and puts it first on PATH.
#   MDLC_VENV  where the environment lives (default: <repo>/.venv)
#   MDLC_PYTHON  the interpreter to build it with (default: python3.11 or python3)
set -e
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${MDLC_VENV:-$REPO/.venv}"
PY="${MDLC_PYTHON:-$(command -v python3.11 || command -v python3)}"
if [ ! -x "$VENV/bin/python" ]; then
    "$PY" -m venv "$VENV"
fi
STAMP="$VENV/.mdlc-requirements"
WANT="$(cat "$REPO/requirements.txt" | sha256sum | cut -d' ' -f1)"
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$WANT" ]; then
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r "$REPO/requirements.txt"
    echo "$WANT" > "$STAMP"
fi
export PATH="$VENV/bin:$PATH"
export PYTHONPATH="$REPO/core${PYTHONPATH:+:$PYTHONPATH}"
set +e
