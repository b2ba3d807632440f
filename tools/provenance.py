"""Where a generated document comes from: the commit it was measured on."""
import os
import subprocess
import sys
import time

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


def written_by(command: str, argv=None) -> str:
    """The opening of a generated document's header: "Written by `command
    ARGS` at commit C on DATE, N cores" (ARGS: argv, else the process's)."""
    args = "".join(f" {a}" for a in (argv if argv is not None else sys.argv[1:]))
    return (f"Written by `{command}{args}` at commit {commit()} on "
            f"{time.strftime('%Y-%m-%d', time.gmtime())}, {os.cpu_count()} cores")


def write_doc(name: str, lines: list[str]) -> None:
    """Write docs/NAME from `lines` and print it."""
    text = "\n".join(lines)
    with open(os.path.join(REPO, "docs", name), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    print(commit())
