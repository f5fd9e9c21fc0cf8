"""The report's Markdown table: one row per run group, medians and ranges over its seeds
(docs/experiments.md, "The protocol of a run": median and spread, never a single best seed),
beside the thesis' numbers and our goal for its env and algorithm."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from iil.report.baselines import BaselineRun
from iil.report.groups import Group
from iil.report.targets import target

HEADER = (
    "| group | seeds | solved | solved at episode: median (range) | taught steps to solve: "
    "median | final eval mean: median (range) | test mean: median (range) | test episodes "
    "| feedback rate: mean | thesis / goal |\n"
    "|---|---|---|---|---|---|---|---|---|---|"
)


def markdown(groups: Sequence[Group]) -> str:
    """The table of `groups` (solved-at over the solved runs; `-` where nothing was
    measured)."""
    return "\n".join([HEADER, *(_row(g) for g in groups)]) + "\n"


BASELINE_HEADER = (
    "| RL baseline | env | seeds | reached the threshold | training env steps to it: median "
    "(range) | best evaluation mean: median (range) |\n"
    "|---|---|---|---|---|---|"
)


def baselines_markdown(baselines: Sequence[BaselineRun]) -> str:
    """One row per RL algorithm and env: steps to the threshold over the seeds that reached
    it, the best evaluation mean over all."""
    keys = sorted({(b.algo, b.env) for b in baselines})
    rows = []
    for algo, env in keys:
        runs = [b for b in baselines if (b.algo, b.env) == (algo, env)]
        steps = [float(b.steps_to_solve) for b in runs if b.steps_to_solve is not None]
        best = [float(b.means.max()) for b in runs if b.means.size]
        cells = [runs[0].label, env, ", ".join(str(b.seed) for b in runs),
                 f"{len(steps)}/{len(runs)}", median_range(steps, ".0f"), median_range(best)]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join([BASELINE_HEADER, *rows]) + "\n"


def median_range(values: Sequence[float | None], spec: str = ".1f") -> str:
    """`median (min–max)` of the measured values in format `spec`, `-` if none."""
    got = [v for v in values if v is not None]
    if not got:
        return "-"
    median = format(float(np.median(got)), spec)
    if len(got) == 1:
        return median
    return f"{median} ({format(min(got), spec)}–{format(max(got), spec)})"


def _row(group: Group) -> str:
    runs = group.runs
    seeds = ", ".join(str(r.seed) + ("" if r.complete else " (cut)") for r in runs)
    solved = [r.solved_at for r in runs if r.solved_at is not None]
    steps = [r.steps_to_solve for r in runs if r.steps_to_solve is not None]
    rates = [r.feedback_rate for r in runs if r.feedback_rate is not None]
    cells = [
        group.label,
        seeds,
        f"{len(solved)}/{len(runs)}",
        median_range([float(s) for s in solved], "g"),
        f"{float(np.median(steps)):.0f}" if steps else "-",
        median_range([r.final_eval for r in runs]),
        median_range([r.test_mean for r in runs]),
        str(sum(r.test_returns.size for r in runs)),
        f"{float(np.mean(rates)):.3f}" if rates else "-",
        target(group.env, str(runs[0].config.get("algorithm", {}).get("name", "?"))),
    ]
    return "| " + " | ".join(cells) + " |"
