"""The analysis packages type-check (mypy, with the package's config in pyproject.toml)."""

import subprocess
import sys

from binaries import ROOT

PACKAGE = ROOT / "crates" / "iil-py"


def test_log_report_and_baselines_are_mypy_clean():
    paths = [str(PACKAGE / "python" / "iil" / p) for p in ("log", "report", "baselines")]
    done = subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(PACKAGE / "pyproject.toml"),
         "--cache-dir", "/dev/null", *paths],
        cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
