"""The SHA-256 of the log of a reduced run of every config in data/experiments/ (2 training
episodes, 1 evaluation episode each, 1 test episode, seed 0): the record a change that must
keep behaviour compares against. `python scripts/log_hashes.py` prints the JSON;
`--write` stores it in data/log_hashes.json, which tests/python/test_log_hashes.py checks.
A change that alters a log on purpose rewrites the file and names the configs it changed."""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import pathlib
import sys
import tempfile
from typing import Any

import iil.teach

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "data" / "experiments"
STORED = ROOT / "data" / "log_hashes.json"
REDUCED: dict[str, Any] = {"episodes": 2, "eval_episodes": 1, "test_episodes": 1, "seed": 0}


def log_hash(config: pathlib.Path) -> str:
    """The SHA-256 of the log of `config`'s reduced run, written below the current directory
    (the log's path is in its config record, so it is relative: the same on every machine)."""
    summary = iil.teach.run(str(config), out_dir=config.stem, name=config.stem, **REDUCED)
    assert summary.log_path is not None
    return hashlib.sha256(summary.log_path.read_bytes()).hexdigest()


def all_hashes() -> dict[str, str]:
    """Config file name → its reduced run's log hash, for every config."""
    with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
        return {c.name: log_hash(c) for c in sorted(CONFIGS.glob("*.toml"))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help=f"store them in {STORED}")
    args = parser.parse_args()
    hashes = all_hashes()
    text = json.dumps(hashes, indent=1, sort_keys=True) + "\n"
    if args.write:
        STORED.write_text(text)
        print(f"wrote {len(hashes)} hashes to {STORED}", file=sys.stderr)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
