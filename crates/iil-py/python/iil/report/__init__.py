"""The report of a set of runs (docs/experiments.md, "The report"), from their MCAP logs alone.

    python -m iil.report runs/*.mcap [baselines.jsonl ...] -o report/

writes `report/README.md` (one table row per run group: seeds, solved-at median and range,
taught steps to solve, final evaluation mean, test mean, feedback rate) and the PNG figures it
links: learning curves, feedback-rate curves and the training episodes' returns (raw and
smoothed, mean ± std over seeds; under direct control the training returns are the teacher's),
test-return histograms, a strip of frames per group (its first run's first, solved-at and last
training episodes and first test episode, replayed from the log with the actions drawn), and
the initial-state plots of scenario 2 (test returns per
initial-state interval or fixed state, one panel per series of groups that differ only in how
their test phase starts, and, for groups tested from an interval, against each test episode's
initial state); with RL baselines (the JSON lines of `python -m iil.baselines`), their
evaluation curves beside the taught runs of the same env, against training env steps.
Runs are grouped by configuration (`iil.report.groups`).
"""

from __future__ import annotations

import os
import pathlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from iil.report import figures, initial_states, table
from iil.report.baselines import BaselineRun, load_baselines
from iil.report.groups import Group, group_runs
from iil.report.runs import Run, load, load_all

__all__ = ["BaselineRun", "Group", "Report", "Run", "group_runs", "load", "load_all",
           "load_baselines", "write"]


@dataclass(frozen=True)
class Report:
    """What `write` wrote: the README and the figures, by path."""

    readme: pathlib.Path
    figures: list[pathlib.Path]
    groups: list[Group]
    baselines: list[BaselineRun]


def write(paths: Iterable[str | os.PathLike[str]], out: str | os.PathLike[str],
          smooth: int = 5, jobs: int | None = None,
          on_loaded: Callable[[int, int], None] | None = None) -> Report:
    """Reads the logs at `paths` (MCAP logs of taught runs, `.jsonl` files of RL baselines),
    writes the report into the directory `out`. The MCAP logs are read by `jobs` processes
    (`load_all`; default one per CPU), `on_loaded(done, total)` called as each is read."""
    files = [pathlib.Path(p) for p in paths]
    runs = load_all([p for p in files if p.suffix != ".jsonl"], jobs, on_loaded)
    baselines = [b for p in files if p.suffix == ".jsonl" for b in load_baselines(p)]
    if not runs:
        raise ValueError("no taught runs (MCAP logs) to report on")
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
    figures.training_returns(groups, draw("Training episodes' returns", "training_returns.png"),
                             smooth)
    tested = [g for g in groups if any(r.test_returns.size for r in g.runs)]
    if tested:
        figures.test_returns(tested, draw("Test-phase returns", "test_returns.png"))
        figures.initial_state_returns(
            tested, draw("Test returns by initial-state interval", "initial_states.png"))
        for g in [g for g in tested if _starts_vary(g)]:
            figures.initial_state_scatter(
                g, draw(f"Test return vs initial state: {g.label}",
                        f"initial_state_scatter_{g.slug}.png"))
    for g in groups:
        path = out / f"episodes_{g.slug}.png"
        if figures.episode_strip(g, path):
            drawn.append((f"Episodes: {g.label}", path))
    if baselines:
        figures.against_env_steps(groups, baselines,
                                  draw("RL baselines and taught runs against env steps",
                                       "env_steps.png"))
    readme = out / "README.md"
    readme.write_text(_readme(groups, baselines, drawn, out, smooth))
    return Report(readme, [p for _, p in drawn], groups, baselines)


def _starts_vary(group: Group) -> bool:
    """Whether the group's test episodes start in an interval (a scatter of returns against
    one fixed start would be a single column)."""
    pooled = initial_states.by_condition(group.runs)
    return any(p.condition.kind == 0 for p in pooled)


def _readme(groups: list[Group], baselines: list[BaselineRun],
            drawn: list[tuple[str, pathlib.Path]], out: pathlib.Path, smooth: int) -> str:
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
        *([table.baselines_markdown(baselines)] if baselines else []),
        f"Curves are smoothed by a trailing mean over {smooth} episodes.",
        "",
        "## Runs",
        "",
        *(f"- {g.label}: " + ", ".join(f"`{r.path}`" for r in g.runs) for g in groups),
        *(f"- {b.label} on {b.env}, seed {b.seed}: `{b.path}`" for b in baselines),
        "",
    ]
    for title, path in drawn:
        lines += [f"## {title}", "", f"![{title}]({path.relative_to(out)})", ""]
    return "\n".join(lines)
