#!/usr/bin/env bash
# Speed against accuracy, MDLC and Cycles: rewrites docs/speed_accuracy.md
# and docs/images/speed_accuracy_*.png.   tools/speed_accuracy.sh [--quick]
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
exec python "$REPO/tools/speed_accuracy.py" "$@"
