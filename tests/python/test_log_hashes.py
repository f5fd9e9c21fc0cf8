"""Behaviour is kept: the log of a reduced run of every shipped config is byte-identical to the
one recorded in data/log_hashes.json (scripts/log_hashes.py). A change that alters logs on
purpose rewrites the record (`python scripts/log_hashes.py --write`) and names the configs."""

from __future__ import annotations

import importlib.util
import json

from binaries import ROOT


def test_every_configs_reduced_log_is_the_recorded_one():
    spec = importlib.util.spec_from_file_location("log_hashes", ROOT / "scripts" / "log_hashes.py")
    assert spec is not None and spec.loader is not None
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    recorded = json.loads(script.STORED.read_text())
    now = script.all_hashes()
    changed = sorted(c for c in recorded.keys() | now.keys() if recorded.get(c) != now.get(c))
    assert not changed, (f"logs changed for {changed}; if on purpose, run "
                         "`python scripts/log_hashes.py --write` and name them in the commit")
