"""The report of a set of runs (experiments.md, "The report"), from their MCAP logs alone.

    python -m iil.report runs/*.mcap -o report/

writes `report/README.md` (one table row per run group: seeds, solved-at median and range,
taught steps to solve, final evaluation mean, test mean, feedback rate) and the PNG figures it
links: learning curves and feedback-rate curves (raw and smoothed, mean ± std over seeds),
test-return histograms, and the initial-state plots of scenario 2 (test returns per
initial-state interval or fixed state, and against each test episode's initial state).
Runs are grouped by configuration (`iil.report.groups`).
"""

from __future__ import annotations

import os
import pathlib
from collections.abc import Iterable
from dataclasses import dataclass

from iil.report import figures, table
from iil.report.groups import Group, group_runs
from iil.report.runs import Run, load

__all__ = ["Group", "Report", "Run", "group_runs", "load", "write"]


@dataclass(frozen=True)
class Report:
    """What `write` wrote: the README and the figures, by path."""

    readme: pathlib.Path
    figures: list[pathlib.Path]
    groups: list[Group]


def write(paths: Iterable[str | os.PathLike[str]], out: str | os.PathLike[str],
          smooth: int = 5) -> Report:
    """Reads the logs at `paths`, writes the report into the directory `out`."""
    runs = [load(p) for p in paths]
    if not runs:
        raise ValueError("no runs to report on")
    groups = group_runs(runs)
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    drawn: list[tuple[str, pathlib.Path]] = []

    def draw(title: str, name: str) -> pathlib.Path:
        path = out / name
        drawn.append((title, path))
        return path

    figures.learning_curves(groups, draw("Learning curves", "learning_curves.png"), smooth)
    figures.feedback_rates(groups, draw("Feedback rate", "feedback_rate.png"), smooth)
    tested = [g for g in groups if any(r.test_returns.size for r in g.runs)]
    if tested:
        figures.test_returns(tested, draw("Test-phase returns", "test_returns.png"))
        figures.initial_state_returns(
            tested, draw("Test returns by initial-state interval", "initial_states.png"))
        for g in tested:
            figures.initial_state_scatter(
                g, draw(f"Test return vs initial state: {g.label}",
                        f"initial_state_scatter_{g.slug}.png"))
    readme = out / "README.md"
    readme.write_text(_readme(groups, drawn, out, smooth))
    return Report(readme, [p for _, p in drawn], groups)


def _readme(groups: list[Group], drawn: list[tuple[str, pathlib.Path]], out: pathlib.Path,
            smooth: int) -> str:
    runs = [r for g in groups for r in g.runs]
    lines = [
        "# Report",
        "",
        f"{len(runs)} runs in {len(groups)} groups (runs of one configuration, seeds apart). "
        "Solved: the first training episode whose evaluation mean reached the env's threshold; "
        "taught steps: the training steps up to it. A run marked (cut) has a log without footer "
        "(its writer died) and counts up to its last complete record.",
        "",
        table.markdown(groups),
        f"Curves are smoothed by a trailing mean over {smooth} episodes.",
        "",
        "## Runs",
        "",
        *(f"- {g.label}: " + ", ".join(f"`{r.path}`" for r in g.runs) for g in groups),
        "",
    ]
    for title, path in drawn:
        lines += [f"## {title}", "", f"![{title}]({path.relative_to(out)})", ""]
    return "\n".join(lines)
