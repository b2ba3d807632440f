#!/usr/bin/env bash
# Run the benchmarks and rewrite docs/benchmarks.md with their tables.
#   tools/benchmarks.sh [--quick]
# Ratios matter more than seconds: each benchmark measures its reference
# (raw embreex, the exporter's stages) in the same run.
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
set -eo pipefail  # a failing benchmark stops here instead of writing a broken table
out="$REPO/docs/benchmarks.md"
quick="${1:-}"
{
    echo "# Benchmarks"
    echo
    echo "Written by \`tools/benchmarks.sh $quick\` at commit $(python "$REPO/tools/provenance.py") on $(date -u +%Y-%m-%d), $(nproc) cores,"
    echo "$(python -c 'import platform; print(platform.processor() or platform.machine())')."
    echo
    echo "## Lightcuts against the exact sum over the same light points"
    echo
    python "$REPO/tools/bench_lightcuts.py" $quick
    echo
    echo "## The bias of the VPL clamp"
    echo
    python "$REPO/tools/bench_vpl_clamp.py" $quick
    echo
    echo "## Shadow rays: the exact renderer's stage against raw embreex on the same rays"
    echo
    echo '```'
    python "$REPO/tools/bench_rays.py" $quick
    echo '```'
    echo
    echo "## Export of 1 M triangles"
    echo
    echo '```'
    python "$REPO/tools/bench_export.py" $quick 2>&1 | grep -v "^[0-9][0-9]:[0-9][0-9]\."
    echo '```'
} > "$out.tmp"
mv "$out.tmp" "$out"
echo "wrote $out"
mdlc="$REPO/docs/mdlc.md"
{
    echo "# Multidimensional lightcuts: accuracy and scaling"
    echo
    echo "Written by \`tools/benchmarks.sh $quick\` at commit $(python "$REPO/tools/provenance.py") on $(date -u +%Y-%m-%d), $(nproc) cores"
    echo "(\`tools/bench_mdlc.py\`; the method is described in docs/architecture.md)."
    echo
    python "$REPO/tools/bench_mdlc.py" $quick
} > "$mdlc.tmp"
mv "$mdlc.tmp" "$mdlc"
echo "wrote $mdlc"
