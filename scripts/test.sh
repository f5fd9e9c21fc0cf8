#!/usr/bin/env bash
# Every test of the project, on a fresh machine: installs what the tests need (a venv with
# Gymnasium + MuJoCo + Box2D, pytest, maturin), checks formatting, lints and API docs, runs the Rust
# tests of the whole workspace in release (learning tests need the speed; one build serves
# all), installs the Python package into the venv as a user does and runs the Python tests
# (mypy included).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
venv="${IIL_VENV:-$root/.venv}"

echo "== system packages: ffmpeg (iil-teach render's MP4 test), chromium and its driver (iil-teach web's browser tests), unshare and ip (the sweep's Ray cluster in a network namespace)"
missing=()
command -v ffmpeg > /dev/null || missing+=(ffmpeg)
command -v unshare > /dev/null || missing+=(util-linux)
command -v ip > /dev/null || missing+=(iproute2)
command -v chromium > /dev/null || missing+=(chromium)
command -v chromedriver > /dev/null || missing+=(chromium-driver)
if [ "${#missing[@]}" -gt 0 ]; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" > /dev/null
fi

echo "== test environment: $venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet -r requirements-test.txt
export IIL_PYTHON="$venv/bin/python"

echo "== Rust: formatting and lints (cargo fmt --check, cargo clippy -D warnings)"
cargo fmt --all --check
cargo clippy --workspace --all-targets --release --locked -- -D warnings

echo "== Rust: the API docs build without a broken link (cargo doc -D warnings)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --release --locked --quiet

echo "== Rust: cargo test --workspace --release"
cargo test --workspace --release --locked

echo "== Python: pip install './crates/iil-py[sweep]' (the package, the iil-teach command and Ray) into the venv"
# The venv's maturin builds it (no build isolation: nothing to download), reusing the release
# build above; the command is the release binary the Rust tests ran.
PATH="$venv/bin:$PATH" "$venv/bin/python" -m pip install --quiet --no-build-isolation \
  './crates/iil-py[sweep]'

echo "== Python: the stubs match the extension module (mypy.stubtest)"
"$venv/bin/python" -m mypy.stubtest iil._iil

echo "== Python: pytest tests/python"
set +e
"$venv/bin/python" -m pytest -q tests/python
rc=$?
set -e
# pytest exits 5 when it collects no tests; that is not a failure of the code under test.
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests"
  rc=0
fi
exit "$rc"
