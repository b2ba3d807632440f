#!/usr/bin/env bash
# The real-Blender lane: MDLC installed as an extension in Debian 13's packaged
# Blender (4.3, Python 3.13, numpy 2), in a root made with debootstrap.
#   tools/blender_lane.sh               make the root if needed, then run the lane
#   tools/blender_lane.sh --if-cached   run only if the root exists (CI), else say so
# The root lives outside the checkout: $MDLC_BLENDER_ROOT, default ../.cache/debian13-blender.
# Steps: build the extension (linux-x64, Python 3.13) and install it; build
# scenes/showcase.py in that Blender and render it (-f 1, and -a over frames 1-2);
# compare with this checkout's bpy render of the same script (< 0.1% mean
# relative difference); check the panels MDLC opens and a motion-blurred render
# (tools/lane_checks.py);
# check the exit codes of a scene without a camera and one with nothing to render;
# save screenshots of the Render, Material, Light, World and Camera tabs into docs/images;
# time the rendered viewport and material previews (tools/lane_viewport.py) into
# docs/viewport.md with its screenshots.
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
set -euo pipefail
ROOT="${MDLC_BLENDER_ROOT:-$(dirname "$REPO")/.cache/debian13-blender}"
W=96 H=54
t0=$(date +%s)
if [ ! -x "$ROOT/usr/bin/blender" ]; then
    if [ "${1:-}" = "--if-cached" ]; then
        echo "blender lane skipped: no Blender root at $ROOT (tools/blender_lane.sh makes one)"
        exit 0
    fi
    echo "making $ROOT with debootstrap (Debian 13, packaged Blender)"
    mkdir -p "$(dirname "$ROOT")"
    debootstrap --variant=minbase \
        --include=blender,python3-numpy,xvfb,xauth,x11-apps,netpbm,libgl1-mesa-dri \
        trixie "$ROOT" > "$ROOT.log"
fi
mountpoint -q "$ROOT/proc" || mount -t proc proc "$ROOT/proc"
mountpoint -q "$ROOT/dev" || mount --bind /dev "$ROOT/dev"
ln -sf /proc/self/mounts "$ROOT/etc/mtab"
LANE=/tmp/mdlc-lane            # inside the root
rm -rf "$ROOT$LANE" && mkdir -p "$ROOT$LANE/out"
python "$REPO/tools/build_extension.py" --platforms linux-x64 --python 3.13 \
    --output-dir "$(dirname "$ROOT")/mdlc-dist" | tail -1
cp "$(dirname "$ROOT")/mdlc-dist/mdlc-0.1.0.zip" "$ROOT$LANE/mdlc.zip"
cp -r "$REPO/scenes" "$REPO"/tools/lane_*.py "$ROOT$LANE/"
in_root() {
    chroot "$ROOT" env HOME="$LANE" BLENDER_USER_RESOURCES="$LANE/user" "$@"
}
version=$(in_root blender --version | head -1)
echo "$version"
in_root blender --command extension install-file -r user_default -e "$LANE/mdlc.zip" | tail -1
in_root blender -b --python "$LANE/scenes/showcase.py" -- "$LANE/showcase.blend" $W $H | tail -1
in_root blender -b "$LANE/showcase.blend" -E MDLC -o "$LANE/out/frame_####" \
    -F OPEN_EXR_MULTILAYER -f 1 > "$ROOT$LANE/render.log"
grep "^MDLC:" "$ROOT$LANE/render.log" || true
in_root blender -b "$LANE/showcase.blend" -E MDLC -o "$LANE/out/anim_####" \
    -F OPEN_EXR_MULTILAYER -s 1 -e 2 -a > "$ROOT$LANE/anim.log"
ls "$ROOT$LANE/out/anim_0001.exr" "$ROOT$LANE/out/anim_0002.exr" > /dev/null
echo "-a over frames 1-2: both written"
python "$REPO/tools/lane_compare.py" "$ROOT$LANE/out/frame_0001.exr" $W $H 2>&1 | tail -1
in_root blender -b --python "$LANE/lane_checks.py" -- panels 2>&1 | grep -E "panels accept|MISSING"
in_root blender -b --python "$LANE/lane_checks.py" -- motion "$LANE/out" 2>&1 | grep "motion blur"
in_root blender -b --python "$LANE/lane_checks.py" -- denoise 2>&1 | grep "denoise:"
in_root blender -b --python "$LANE/lane_checks.py" -- volume 2>&1 | grep "volume:"
for case in no_camera nothing; do
    in_root blender -b --python "$LANE/lane_checks.py" -- "$case" "$LANE/$case.blend" > /dev/null
    set +e
    in_root blender -b "$LANE/$case.blend" -E MDLC -o "$LANE/out/${case}_####" -f 1 \
        > "$ROOT$LANE/$case.log" 2>&1
    code=$?
    set -e
    said=$(grep -m1 -iE "cannot render|nothing to render|error" "$ROOT$LANE/$case.log" || true)
    echo "$case: exit $code: $said"
    [ "$code" -ne 0 ] || { echo "FAIL: $case rendered with exit 0"; exit 1; }
done
# The Properties editor's tabs under MDLC, in a window on Xvfb, into docs/images.
in_root xvfb-run -s "-screen 0 1600x1000x24" blender "$LANE/showcase.blend" \
    --python "$LANE/lane_screenshots.py" -- "$LANE/shots" > "$ROOT$LANE/shots.log" 2>&1
for tab in render material light world camera; do
    cp "$ROOT$LANE/shots/ui_$tab.png" "$REPO/docs/images/ui_$tab.png"
done
echo "screenshots: docs/images/ui_{render,material,light,world,camera}.png"
# The rendered viewport and material previews, timed, into docs/viewport.md.
in_root xvfb-run -s "-screen 0 1280x720x24" blender "$LANE/showcase.blend" \
    --python "$LANE/lane_viewport.py" -- "$LANE/viewport" > "$ROOT$LANE/viewport.log" 2>&1
grep "^RESULT" "$ROOT$LANE/viewport.log"
(echo "$version"; cat "$ROOT$LANE/viewport.log") > "$ROOT$LANE/viewport_results.log"
for shot in viewport_first viewport_refined preview_diffuse preview_metal preview_glass; do
    cp "$ROOT$LANE/viewport/$shot.png" "$REPO/docs/images/$shot.png"
done
python "$REPO/tools/viewport_doc.py" "$ROOT$LANE/viewport_results.log" > /dev/null
echo "viewport: docs/viewport.md"
echo "blender lane passed in $(( $(date +%s) - t0 )) s"
