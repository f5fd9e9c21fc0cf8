"""The whole Python package and its build backend type-check (mypy, with the package's config in
pyproject.toml)."""

import subprocess
import sys

from binaries import ROOT

PACKAGE = ROOT / "crates" / "iil-py"


def test_the_package_is_mypy_clean():
    done = subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(PACKAGE / "pyproject.toml"),
         "--cache-dir", "/dev/null", str(PACKAGE / "python" / "iil"),
         str(PACKAGE / "build_backend")],
        cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
