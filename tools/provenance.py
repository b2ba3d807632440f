"""Where a generated document comes from: the commit it was measured on."""
import os
import subprocess

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def commit() -> str:
    """The checkout's short commit hash, with "+changes" when the working
    tree differs from it (a measurement of code no commit holds)."""
    def git(*args):
        return subprocess.run(["git", "-C", REPO, *args], capture_output=True, text=True).stdout
    head = git("rev-parse", "--short", "HEAD").strip() or "unknown"
    dirty = git("status", "--porcelain", "--untracked-files=no", "--", "core", "addon", "tools",
                "scenes", "blender_tests").strip()
    return head + ("+changes" if dirty else "")


if __name__ == "__main__":
    print(commit())
