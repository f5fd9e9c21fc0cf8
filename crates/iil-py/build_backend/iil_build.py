"""The build backend of ``pip install ./crates/iil-py``: maturin's, with the ``iil-teach``
command in the wheel.

maturin builds the extension module ``iil._iil`` and the package. The command is the Rust
binary of ``crates/iil-teach`` (its argument parser and terminal UI stay out of the
extension), built here by cargo into the same target directory, so it reuses what maturin's
build compiled. It goes into maturin's wheel data directory ``iil._iil.data/scripts/``, which
the wheel carries as ``iil-<version>.data/scripts/iil-teach`` and pip installs beside the
interpreter (the environment's ``bin``). The directory exists only while a wheel is built:
``maturin develop`` installs the package without a command (``target/release/iil-teach`` is
the command of a checkout). A command that does not build fails the install.
"""

from __future__ import annotations

import contextlib
import json
import pathlib
import shutil
import subprocess
import sys
from collections.abc import Iterator, Mapping
from typing import Any

import maturin
from maturin import (
    build_sdist,
    get_requires_for_build_editable,
    get_requires_for_build_sdist,
    get_requires_for_build_wheel,
    prepare_metadata_for_build_editable,
    prepare_metadata_for_build_wheel,
)

__all__ = [
    "build_editable",
    "build_sdist",
    "build_wheel",
    "get_requires_for_build_editable",
    "get_requires_for_build_sdist",
    "get_requires_for_build_wheel",
    "prepare_metadata_for_build_editable",
    "prepare_metadata_for_build_wheel",
]

PROJECT = pathlib.Path(__file__).resolve().parents[1]
WHEEL_DATA = PROJECT / "iil._iil.data"
"""maturin's wheel data directory of the module ``iil._iil`` (used when it exists)."""
CLI_MANIFEST = PROJECT.parent / "iil-teach" / "Cargo.toml"


def build_wheel(wheel_directory: str, config_settings: Mapping[str, Any] | None = None,
                metadata_directory: str | None = None) -> str:
    """maturin's wheel with the command in it."""
    with _command_in_wheel_data():
        wheel: str = maturin.build_wheel(wheel_directory, config_settings, metadata_directory)
    return wheel


def build_editable(wheel_directory: str, config_settings: Mapping[str, Any] | None = None,
                   metadata_directory: str | None = None) -> str:
    """maturin's editable wheel with the command in it."""
    with _command_in_wheel_data():
        wheel: str = maturin.build_editable(wheel_directory, config_settings, metadata_directory)
    return wheel


@contextlib.contextmanager
def _command_in_wheel_data() -> Iterator[None]:
    """The freshly built command in the wheel data's ``scripts/`` while the wheel is built."""
    command = _build_command()
    shutil.rmtree(WHEEL_DATA, ignore_errors=True)
    (WHEEL_DATA / "scripts").mkdir(parents=True)
    try:
        shutil.copy2(command, WHEEL_DATA / "scripts" / "iil-teach")
        yield
    finally:
        shutil.rmtree(WHEEL_DATA)


def _build_command() -> pathlib.Path:
    """``cargo build --release`` of the binary ``iil-teach``: its path; exits with the reason
    when it does not build."""
    cargo = ["cargo", "build", "--release", "--manifest-path", str(CLI_MANIFEST),
             "--bin", "iil-teach", "--message-format", "json-render-diagnostics"]
    try:
        done = subprocess.run(cargo, stdout=subprocess.PIPE, text=True, check=False)
    except FileNotFoundError:
        sys.exit("iil: the iil-teach command needs Rust to build: no `cargo` on PATH "
                 "(https://rustup.rs)")
    if done.returncode != 0:
        sys.exit(f"iil: building the iil-teach command failed (`{' '.join(cargo)}` exited "
                 f"{done.returncode}, its errors above); the wheel would lack it")
    for line in done.stdout.splitlines():
        message = json.loads(line)
        if message.get("reason") == "compiler-artifact" and message["target"]["kind"] == ["bin"]:
            return pathlib.Path(message["executable"])
    sys.exit(f"iil: `{' '.join(cargo)}` named no executable")
