"""A sweep's table: its points grouped by the values of every axis but the seed, each group
summarised over its seeds as ``iil-teach experiment --summary`` summarises an experiment
(median and range; the same fields, computed by the same Rust code), or, for RL baselines,
as ``python -m iil.baselines`` summarises its runs."""

from __future__ import annotations

import json
import math
import pathlib
from collections.abc import Sequence
from typing import Any

from iil import _iil
from iil.baselines.__main__ import summary as baseline_summary
from iil.sweep.engine import Outcome
from iil.sweep.spec import show

#: The table's file in a sweep's output directory: a JSON line per group.
TABLE_FILE = "sweep.jsonl"

#: A taught group's columns: (heading, summary field).
TAUGHT_COLUMNS = (("solved at", "solved_at"), ("steps to solve", "solved_after_steps"),
                  ("final eval", "final_eval_mean"), ("test mean", "test_mean"),
                  ("test solved", "test_solved_fraction"))


def rows(outcomes: Sequence[Outcome]) -> list[dict[str, Any]]:
    """One row per group, in the order of the groups' first points: the group's axis values,
    its runs and failures, and the summary of the runs that finished."""
    groups: dict[Any, list[Outcome]] = {}
    for outcome in outcomes:
        groups.setdefault(outcome.point.group, []).append(outcome)
    table = []
    for key, members in groups.items():
        finished = [o.result for o in members if o.result is not None]
        baselines = members[0].point.is_baseline
        label = " ".join(f"{k}={v}" for k, v in key) or "all"
        if baselines:
            summary = baseline_summary(finished)
        else:
            summary = json.loads(_iil.experiment_summary(label, [json.dumps(r) for r in finished]))
        table.append({
            "group": {k: v for k, v in members[0].point.axes.items() if k != "seed"},
            "kind": "baselines" if baselines else "taught",
            "runs": [o.point.name for o in members],
            "failed": {o.point.name: o.error for o in members if o.error is not None},
            "summary": summary,
        })
    return table


def write(out: pathlib.Path, table: Sequence[dict[str, Any]]) -> pathlib.Path:
    """Writes ``table`` into the output directory ``out``; the file's path."""
    path = out / TABLE_FILE
    path.write_text("".join(json.dumps(row) + "\n" for row in table))
    return path


def format_rows(table: Sequence[dict[str, Any]]) -> str:
    """The table as text: a line per group, medians with their ranges."""
    lines = []
    taught = [r for r in table if r["kind"] == "taught"]
    if taught:
        lines.append(_text_table(
            ["group", "runs", *[h for h, _ in TAUGHT_COLUMNS]],
            [[_label(r), _runs(r), *[_spread(r["summary"][f]) for _, f in TAUGHT_COLUMNS]]
             for r in taught]))
    baselines = [r for r in table if r["kind"] == "baselines"]
    if baselines:
        lines.append(_text_table(
            ["group", "runs", "solved", "steps to solve", "episodes to solve", "best mean"],
            [[_label(r), _runs(r), str(r["summary"]["solved"]),
              *[_spread(r["summary"][f]) for f in
                ("steps_to_solve", "episodes_to_solve", "best_mean")]]
             for r in baselines]))
    return "\n\n".join(lines)


def _label(row: dict[str, Any]) -> str:
    return " ".join(f"{k.rsplit('.', 1)[-1]}={show(v)}" for k, v in row["group"].items()) or "all"


def _runs(row: dict[str, Any]) -> str:
    failed = len(row["failed"])
    return f"{len(row['runs']) - failed}" + (f" ({failed} failed)" if failed else "")


def _spread(spread: dict[str, Any] | None) -> str:
    if not spread or spread.get("median") is None:
        return "–"
    median, lo, hi = spread["median"], spread["min"], spread["max"]
    n = f" n={spread['n']}" if "n" in spread else ""
    return f"{_number(median)} [{_number(lo)}, {_number(hi)}]{n}"


def _number(x: float) -> str:
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return f"{x:.3g}" if abs(x) < 1000 else f"{x:.0f}"


def _text_table(headings: list[str], body: list[list[str]]) -> str:
    widths = [max(len(r[i]) for r in [headings, *body]) for i in range(len(headings))]
    line = "  ".join
    return "\n".join([line(h.ljust(w) for h, w in zip(headings, widths, strict=True)),
                      line("-" * w for w in widths),
                      *[line(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in body]])
