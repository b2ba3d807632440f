"""Time one core render under two checkouts of the repository, interleaved
(the machine's noise hits both alike): many_lights_scene with 1000 glossy
lights, 64x48 pixels, 16 eye samples, 5,000 VPL paths; per round and
checkout the best of 3 renders in a fresh process. For "a scene without
media pays nothing": compare a commit before media with the current one.

    git worktree add /tmp/old 072d623
    python tools/ab_core.py /tmp/old . [--rounds 5]
"""
import argparse
import os
import statistics
import subprocess
import sys

CHILD = r"""
import sys, time
sys.path[:0] = [sys.argv[1] + "/core", sys.argv[1] + "/core/tests"]
import mdlc_core as m
from mdlc_core.settings import VPLSettings
from scenes import many_lights_scene
sc = many_lights_scene(1000, 64, 48, glossy=True)
st = m.RenderSettings(eye_samples=16, indirect=VPLSettings(paths=5000, bounces=2))
m.render(sc, st)
times = []
for _ in range(3):
    t0 = time.perf_counter()
    m.render(sc, st)
    times.append(time.perf_counter() - t0)
print(min(times))
"""


def run(checkout: str) -> float:
    env = dict(os.environ, PYTHONPATH="")
    out = subprocess.run([sys.executable, "-c", CHILD, os.path.abspath(checkout)], env=env,
                         capture_output=True, text=True, check=True).stdout
    return float(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    a, b = [], []
    for r in range(args.rounds):
        a.append(run(args.a))
        b.append(run(args.b))
        print(f"round {r + 1}: {args.a} {a[-1]:.3f} s, {args.b} {b[-1]:.3f} s")
    ma, mb = statistics.median(a), statistics.median(b)
    print(f"medians {ma:.3f} s and {mb:.3f} s: {mb / ma:.3f}x")


if __name__ == "__main__":
    main()
