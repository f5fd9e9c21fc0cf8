#!/usr/bin/env python3
"""The strips of episode frames in docs/results.md: one run (seed 0) of a scenario's config,
its first, solved-at and last training episodes and first test episode replayed from its log
(`iil.report.figures.episode_strip`).

    python scripts/episode_strips.py [--only NAME ...]

Each run is `iil-teach run --config NAME --seed 0` with the scenario's budget (below; one test
episode: the strip shows the first, and the test phase starts after all training), logged to
a temporary directory; the strip goes to `docs/figures/<scenario>/episodes_<NAME>.png`.
"""

from __future__ import annotations

import argparse
import pathlib
import subprocess
import tempfile
import time

from iil.report import figures, group_runs, load

ROOT = pathlib.Path(__file__).resolve().parent.parent
#: (scenario directory, config, extra flags: the scenario's budget where it is reduced).
STRIPS = [
    ("scenario1", "cartpole_dcoach", []),
    ("scenario1", "cartpole_tips", []),
    ("scenario3", "reacher_tips", []),
    ("scenario4", "lander_cont_dcoach", ["--episodes", "60", "--eval-episodes", "3"]),
    ("scenario6", "kuka_dcoach", ["--eval-episodes", "3"]),
    ("scenario6", "kuka_dcoach_overhead", []),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", help="configs to draw (default: all)")
    args = parser.parse_args()
    binary = ROOT / "target" / "release" / "iil-teach"
    with tempfile.TemporaryDirectory() as tmp:
        for scenario, name, flags in STRIPS:
            if args.only and name not in args.only:
                continue
            out = pathlib.Path(tmp) / name
            start = time.perf_counter()
            subprocess.run([str(binary), "run", "--config", name, "--seed", "0",
                            "--test-episodes", "1", *flags, "--out", str(out)],
                           check=True, stdout=subprocess.DEVNULL)
            (group,) = group_runs([load(p) for p in out.glob("*.mcap")])
            path = ROOT / "docs" / "figures" / scenario / f"episodes_{name}.png"
            if not figures.episode_strip(group, path):
                raise SystemExit(f"{name}: the log does not replay")
            print(f"{path.relative_to(ROOT)}  ({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
