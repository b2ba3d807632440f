"""Build the MDLC Blender extension zip with its Python dependencies bundled.

    python tools/build_extension.py [--platforms linux-x64,windows-x64,macos-arm64]
                                    [--python 3.11,3.13] [--output-dir dist]
                                    [--cache-dir DIR] [--split-platforms]

Steps:
1. build the `mdlc_core` wheel (py3-none-any) from `core/` with `pip wheel --no-deps`;
2. fetch binary wheels of the bundled packages (embreex, OpenEXR, numba, llvmlite), pinned to the
   versions in `requirements.txt`, for every requested Blender platform and
   Python version with `pip download --only-binary=:all: --no-deps --platform
   TAG --python-version VER --implementation cp`; a combination PyPI has no
   wheel for is skipped with a note;
3. copy `addon/` into a staging folder with a `wheels/` folder and fill in the
   manifest's `wheels = [...]` and `platforms = [...]`;
4. run Blender's own extension builder (`blender_ext.py build`, then
   `validate`) from the installed `bpy` wheel with this Python, and print the
   zip's path and size.

Downloaded wheels are kept in a cache (default `OUTPUT_DIR/.wheel-cache`,
one folder per platform and Python version); a wheel already there is reused
without asking the index again, so a warm build needs no network. Downloads
happen only here, at build time, never when the add-on renders.

numpy is not bundled: Blender ships its own.
"""
from __future__ import annotations

import argparse
import glob
import hashlib
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ADDON_DIR = os.path.join(REPO, "addon")
CORE_DIR = os.path.join(REPO, "core")
REQUIREMENTS = os.path.join(REPO, "requirements.txt")

# Distributions bundled as wheels (names as in requirements.txt).
BUNDLED = ("embreex", "OpenEXR", "numba", "llvmlite")

DEFAULT_PLATFORMS = ("linux-x64", "windows-x64", "macos-arm64")
DEFAULT_PYTHONS = ("3.11", "3.13")

# Blender platform -> pip `--platform` tags to try, most compatible first (pip
# prefers earlier tags among wheels of the same version). Linux stops at glibc
# 2.28, the floor of Blender 4.2+ itself. macOS goes up to 15 because embreex
# ships only macosx_13_0_arm64; Blender's installer ignores the macOS version
# in a wheel's tag, so such a wheel is bundled but needs macOS 13+ to load.
PLATFORM_TAGS = {
    "linux-x64": ["manylinux2014_x86_64"]
    + ["manylinux_2_%d_x86_64" % v for v in range(17, 29)],
    "linux-arm64": ["manylinux2014_aarch64"]
    + ["manylinux_2_%d_aarch64" % v for v in range(17, 29)],
    "windows-x64": ["win_amd64"],
    "windows-arm64": ["win_arm64"],
    "macos-arm64": ["macosx_%d_0_arm64" % v for v in (11, 12, 13, 14, 15)]
    + ["macosx_10_9_universal2", "macosx_11_0_universal2"],
    "macos-x64": ["macosx_10_%d_x86_64" % v for v in (9, 13, 15)]
    + ["macosx_%d_0_x86_64" % v for v in (11, 12, 13)]
    + ["macosx_10_9_universal2", "macosx_11_0_universal2"],
}

# Only these appear in the extension zip's Python sources.
STAGE_IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.pyo", "tests", "test_*.py", ".*", "*.zip")

# pip output that means the index could not be reached (as opposed to "it has
# no wheel for this platform").
_NETWORK_MARKERS = (
    "Retrying (Retry(",
    "NewConnectionError",
    "ConnectTimeoutError",
    "ReadTimeoutError",
    "Max retries exceeded",
    "Failed to establish a new connection",
    "Temporary failure in name resolution",
    "Name or service not known",
    "Network is unreachable",
    "ProxyError",
    "SSLError",
    "Connection refused",
)


class BuildError(RuntimeError):
    """The extension could not be built (bad input, failing tool)."""


class DownloadError(BuildError):
    """pip could not reach the package index; `.pip_output` holds its log."""

    def __init__(self, message: str, pip_output: str = ""):
        super().__init__(message)
        self.pip_output = pip_output


def log(msg: str) -> None:
    print(msg, flush=True)


def pinned_versions(requirements: str = REQUIREMENTS) -> dict[str, str]:
    """{'embreex': '4.4.0.post1', 'OpenEXR': '3.5.3'} from `name==version` lines."""
    pins: dict[str, str] = {}
    with open(requirements, encoding="utf-8") as fh:
        for line in fh:
            line = line.split("#", 1)[0].strip()
            m = re.fullmatch(r"([A-Za-z0-9_.\-]+)\s*==\s*([^\s;]+)", line)
            if m:
                pins[m.group(1)] = m.group(2)
    by_lower = {k.lower(): (k, v) for k, v in pins.items()}
    out = {}
    for name in BUNDLED:
        if name.lower() not in by_lower:
            raise BuildError("%s has no `==` pin in %s" % (name, requirements))
        out[name] = by_lower[name.lower()][1]
    return out


def wheel_prefix(name: str, version: str) -> str:
    """Start of a wheel's file name (PEP 427 escaping, lower-cased)."""
    return "%s-%s-" % (re.sub(r"[-_.]+", "_", name).lower(), version)


def python_tag(version: str) -> str:
    major, minor = version.split(".")[:2]
    return "cp%s%s" % (major, minor)


def find_blender_ext() -> str:
    """Path of `blender_ext.py` in the installed bpy wheel (bpy is not imported)."""
    spec = importlib.util.find_spec("bpy")
    roots = []
    if spec is not None and spec.submodule_search_locations:
        roots.extend(spec.submodule_search_locations)
    elif spec is not None and spec.origin:
        roots.append(os.path.dirname(spec.origin))
    for root in roots:
        hits = glob.glob(os.path.join(root, "*", "scripts", "addons_core", "bl_pkg", "cli", "blender_ext.py"))
        if hits:
            return sorted(hits)[-1]
    raise BuildError("bpy is not installed for %s: cannot find Blender's blender_ext.py" % sys.executable)


def _run(cmd: list[str], what: str, cwd: str | None = None) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if proc.returncode != 0:
        raise BuildError("%s failed (exit %d):\n$ %s\n%s" % (what, proc.returncode, " ".join(cmd), proc.stdout))
    return proc


_CORE_IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info", "build", "dist", "tests", ".*")


def _core_source_digest() -> str:
    """Hash of the files the mdlc_core wheel is built from."""
    h = hashlib.sha256()
    for root, dirs, files in os.walk(CORE_DIR):
        ignored = _CORE_IGNORE(root, dirs + files)
        dirs[:] = sorted(d for d in dirs if d not in ignored)
        for f in sorted(files):
            if f in ignored:
                continue
            path = os.path.join(root, f)
            h.update(os.path.relpath(path, CORE_DIR).replace(os.sep, "/").encode() + b"\0")
            with open(path, "rb") as fh:
                h.update(fh.read() + b"\0")
    return h.hexdigest()[:16]


def build_core_wheel(cache_dir: str) -> str:
    """mdlc_core's wheel (py3-none-any), built with `pip wheel --no-deps`
    unless one built from identical sources is in the cache; returns its path.

    The source is copied first so the in-tree build leaves no `build/` or
    `*.egg-info` in the checkout. The wheel's version carries the sources'
    digest as a local label (0.1.0+g<digest>): Blender reinstalls an
    extension's wheels only when their file names change, so a rebuilt
    core must not keep the name of the last one."""
    digest = _core_source_digest()
    dest = os.path.join(cache_dir, "mdlc_core", digest)
    pattern = os.path.join(dest, "mdlc_core-*-py3-none-any.whl")
    if glob.glob(pattern):
        return sorted(glob.glob(pattern))[-1]
    with tempfile.TemporaryDirectory(prefix="mdlc-core-src-") as tmp:
        src = os.path.join(tmp, "core")
        shutil.copytree(CORE_DIR, src, ignore=_CORE_IGNORE)
        project = os.path.join(src, "pyproject.toml")
        with open(project) as f:
            text = f.read()
        version = re.search(r'^version = "([^"+]+)"$', text, re.M)
        if version is None:
            raise BuildError("core/pyproject.toml has no version line")
        with open(project, "w") as f:
            f.write(text.replace(version.group(0),
                                 f'version = "{version.group(1)}+g{digest}"', 1))
        out = os.path.join(tmp, "wheel")
        cmd = [sys.executable, "-m", "pip", "wheel", "--disable-pip-version-check", "--no-deps",
               "--wheel-dir", out]
        if all(importlib.util.find_spec(m) is not None for m in ("setuptools", "wheel")):
            # The build backend is already here: no index access needed.
            cmd.append("--no-build-isolation")
        cmd.append(src)
        proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if proc.returncode != 0:
            if any(m in proc.stdout for m in _NETWORK_MARKERS):
                raise DownloadError("pip could not fetch the build backend for mdlc_core", proc.stdout)
            raise BuildError("building the mdlc_core wheel failed:\n%s" % proc.stdout)
        wheels = glob.glob(os.path.join(out, "mdlc_core-*-py3-none-any.whl"))
        if len(wheels) != 1:
            raise BuildError("expected one mdlc_core py3-none-any wheel, pip made %s:\n%s" % (wheels, proc.stdout))
        os.makedirs(dest, exist_ok=True)
        shutil.copy2(wheels[0], dest)
    return os.path.join(dest, os.path.basename(wheels[0]))


def fetch_wheel(name: str, version: str, platform: str, python: str, cache_dir: str) -> str | None:
    """Path of the cached wheel of name==version for (platform, python),
    downloading it if needed; None when PyPI has no such wheel."""
    folder = os.path.join(cache_dir, platform, python_tag(python))
    prefix = wheel_prefix(name, version)

    def cached():
        hits = sorted(f for f in os.listdir(folder) if f.lower().startswith(prefix) and f.endswith(".whl"))
        return os.path.join(folder, hits[0]) if hits else None

    os.makedirs(folder, exist_ok=True)
    if (hit := cached()) is not None:
        return hit
    cmd = [
        sys.executable, "-m", "pip", "download", "--disable-pip-version-check",
        "--only-binary=:all:", "--no-deps", "--implementation", "cp",
        "--python-version", python, "--retries", "2", "--timeout", "30",
        "--dest", folder,
    ]
    for tag in PLATFORM_TAGS[platform]:
        cmd += ["--platform", tag]
    cmd.append("%s==%s" % (name, version))
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if proc.returncode != 0:
        if any(m in proc.stdout for m in _NETWORK_MARKERS):
            raise DownloadError(
                "pip could not download %s==%s for %s / Python %s" % (name, version, platform, python),
                proc.stdout,
            )
        if "No matching distribution found" in proc.stdout:
            return None
        raise BuildError("pip download failed:\n$ %s\n%s" % (" ".join(cmd), proc.stdout))
    hit = cached()
    if hit is None:
        raise BuildError("pip reported success but no %s*.whl is in %s:\n%s" % (prefix, folder, proc.stdout))
    return hit


def collect_wheels(platforms, pythons, cache_dir):
    """Bundled wheels per platform: ({platform: [paths]}, [(platform, python)
    combinations with a complete set], [notes])."""
    pins = pinned_versions()
    per_platform: dict[str, list[str]] = {}
    found: list[tuple[str, str]] = []
    notes: list[str] = []
    for platform in platforms:
        for python in pythons:
            got, missing = [], []
            for name in BUNDLED:
                path = fetch_wheel(name, pins[name], platform, python, cache_dir)
                if path:
                    got.append(path)
                else:
                    missing.append("%s==%s" % (name, pins[name]))
            if missing:
                notes.append("no wheel of %s for %s / Python %s: skipping that combination"
                             % (", ".join(missing), platform, python))
                log("note: " + notes[-1])
                continue
            for path in got:
                m = re.search(r"macosx_(\d+)_(\d+)_", os.path.basename(path))
                if m and int(m.group(1)) > 11:
                    log("note: %s needs macOS %s.%s or newer" % (os.path.basename(path), m.group(1), m.group(2)))
            found.append((platform, python))
            per_platform.setdefault(platform, []).extend(got)
            log("wheels for %s / Python %s: %s" % (platform, python, ", ".join(os.path.basename(p) for p in got)))
        if platform in per_platform:
            have = [py for pl, py in found if pl == platform]
            if len(have) < len(pythons):
                notes.append("%s is listed but only for Python %s; Blender there with another Python"
                             " will not find the bundled modules" % (platform, ", ".join(have)))
                log("warning: " + notes[-1])
    return per_platform, found, notes


def _toml_list(items) -> str:
    return "[" + ", ".join('"%s"' % s for s in items) + "]"


def write_manifest(path: str, platforms: list[str], wheels: list[str]) -> None:
    """Replace the manifest's top-level `platforms = [...]` and `wheels = [...]`."""
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    for key, items in (("platforms", platforms), ("wheels", wheels)):
        pattern = re.compile(r"^%s\s*=\s*\[[^\]]*\]" % key, re.M)
        line = "%s = %s" % (key, _toml_list(items))
        if pattern.search(text):
            text = pattern.sub(lambda _m: line, text, count=1)
        else:  # insert before the first table so it stays top-level
            m = re.search(r"^\[", text, re.M)
            at = m.start() if m else len(text)
            text = text[:at] + line + "\n" + text[at:]
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)


def stage_addon(stage: str, wheel_paths: list[str], platforms: list[str]) -> None:
    shutil.copytree(ADDON_DIR, stage, ignore=STAGE_IGNORE)
    wheel_dir = os.path.join(stage, "wheels")
    os.makedirs(wheel_dir)
    rel = []
    for p in wheel_paths:
        shutil.copy2(p, wheel_dir)
        rel.append("./wheels/" + os.path.basename(p))
    write_manifest(os.path.join(stage, "blender_manifest.toml"), platforms, sorted(set(rel)))


def check_zip(path: str) -> list[str]:
    """Names in the zip; raises if caches or tests slipped in."""
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
    bad = [n for n in names if "__pycache__" in n or n.endswith((".pyc", ".pyo"))
           or re.search(r"(^|/)(tests?/|test_[^/]*\.py$)", n)]
    if bad:
        raise BuildError("%s contains files that must not ship: %s" % (path, bad[:10]))
    if "blender_manifest.toml" not in names or "__init__.py" not in names:
        raise BuildError("%s has no top-level blender_manifest.toml / __init__.py" % path)
    return names


def build(platforms=DEFAULT_PLATFORMS, pythons=DEFAULT_PYTHONS, output_dir=None, cache_dir=None,
          split_platforms=False) -> list[str]:
    """Build the extension; returns the zip path(s). Raises DownloadError
    when the index cannot be reached, BuildError for anything else."""
    platforms = list(dict.fromkeys(platforms))
    pythons = list(dict.fromkeys(pythons))
    for p in platforms:
        if p not in PLATFORM_TAGS:
            raise BuildError("unknown platform %r (known: %s)" % (p, ", ".join(PLATFORM_TAGS)))
    for v in pythons:
        if not re.fullmatch(r"3\.\d+", v):
            raise BuildError("bad Python version %r (expected e.g. 3.11)" % v)
    output_dir = os.path.abspath(output_dir or os.path.join(REPO, "dist"))
    cache_dir = os.path.abspath(cache_dir or os.path.join(output_dir, ".wheel-cache"))
    os.makedirs(output_dir, exist_ok=True)
    blender_ext = find_blender_ext()

    per_platform, found, _notes = collect_wheels(platforms, pythons, cache_dir)
    if not per_platform:
        raise BuildError("no platform / Python combination has all of %s" % ", ".join(BUNDLED))
    platforms_ok = [p for p in platforms if p in per_platform]

    with tempfile.TemporaryDirectory(prefix="mdlc-ext-") as tmp:
        core_wheel = build_core_wheel(cache_dir)
        log("core wheel: %s" % os.path.relpath(core_wheel, cache_dir))
        wheels = [core_wheel] + [w for p in platforms_ok for w in per_platform[p]]
        stage = os.path.join(tmp, "mdlc")
        stage_addon(stage, wheels, platforms_ok)

        cmd = [sys.executable, blender_ext, "build", "--source-dir", stage, "--output-dir", output_dir]
        if split_platforms:
            cmd.append("--split-platforms")
        proc = _run(cmd, "blender_ext.py build")
        # It prints "building: NAME.zip" for each archive (with
        # --split-platforms only the last one also gets a "created:" line).
        zips = [os.path.join(output_dir, z) for z in re.findall(r"^building: (\S+\.zip)$", proc.stdout, re.M)]
        if not zips or not all(os.path.isfile(z) for z in zips):
            raise BuildError("blender_ext.py build wrote no zip:\n%s" % proc.stdout)

    for z in zips:
        _run([sys.executable, blender_ext, "validate", z], "blender_ext.py validate")
        check_zip(z)
        log("%s  %.1f MiB" % (z, os.path.getsize(z) / 2**20))
    log("platform / Python combinations bundled: %s"
        % ", ".join("%s/%s" % (pl, py) for pl, py in found))
    return zips


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--platforms", default=",".join(DEFAULT_PLATFORMS),
                    help="comma-separated Blender platforms (default: %(default)s)")
    ap.add_argument("--python", default=",".join(DEFAULT_PYTHONS),
                    help="comma-separated Python versions of the target Blenders (default: %(default)s)")
    ap.add_argument("--output-dir", default=os.path.join(REPO, "dist"), help="where the zip goes (default: %(default)s)")
    ap.add_argument("--cache-dir", default=None, help="downloaded wheels (default: OUTPUT_DIR/.wheel-cache)")
    ap.add_argument("--split-platforms", action="store_true", help="one zip per platform instead of one for all")
    args = ap.parse_args(argv)

    def split(s):
        return [x.strip() for x in s.split(",") if x.strip()]

    try:
        build(split(args.platforms), split(args.python), args.output_dir, args.cache_dir, args.split_platforms)
    except DownloadError as ex:
        print("error: %s\n%s" % (ex, ex.pip_output), file=sys.stderr)
        return 2
    except BuildError as ex:
        print("error: %s" % ex, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
