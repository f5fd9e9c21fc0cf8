"""The release build's binaries, for the Python tests (shared by the test modules)."""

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


def run(binary: pathlib.Path, *args: str) -> str:
    """Runs `binary` with `args` in the workspace root; its stdout."""
    out = subprocess.run([str(binary), *args], cwd=ROOT, check=True, capture_output=True,
                         text=True)
    return out.stdout


def iil_teach(*args: str) -> str:
    """Runs the release `iil-teach` with `args`; its stdout."""
    return run(release_binary("iil-teach"), *args)
