"""The release build's binaries, for the Python tests (shared by the test modules)."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def release_binary(*parts: str) -> pathlib.Path:
    """A binary of the workspace's release build (`cargo test --workspace --release`, which
    scripts/test.sh runs first, builds the examples and binaries too). Running them directly
    avoids a second build of the dependencies under other feature unification."""
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    path = target / "release" / pathlib.Path(*parts)
    if not path.exists():
        pytest.fail(f"{path} is missing: run `cargo test --workspace --release` first "
                    "(scripts/test.sh does)")
    return path


def run(binary: pathlib.Path, *args: str, statuses: tuple[int, ...] = (0,)) -> str:
    """Runs `binary` with `args` in the workspace root; its stdout. An exit status not in
    `statuses` fails."""
    out = subprocess.run([str(binary), *args], cwd=ROOT, capture_output=True, text=True)
    if out.returncode not in statuses:
        raise subprocess.CalledProcessError(out.returncode, out.args, out.stdout, out.stderr)
    return out.stdout


def iil_teach(*args: str, statuses: tuple[int, ...] = (0,)) -> str:
    """Runs the release `iil-teach` with `args`; its stdout."""
    return run(release_binary("iil-teach"), *args, statuses=statuses)


def inspect(path: pathlib.Path) -> dict:
    """`iil-teach inspect --json` of the log at `path`, complete (exit 0), damaged (3) or cut
    (4)."""
    return json.loads(iil_teach("inspect", "--json", str(path), statuses=(0, 3, 4)))
