#!/usr/bin/env python3
"""Markdown rows of docs/results.md from experiment summaries (iil-teach experiment --summary).

    scripts/results_table.py data/results/scenario1/*.json

One row per summary: solved runs, solved-at episode per seed and its median over all seeds (an unsolved run counts as later
than the last episode), training steps
to solve (median), final evaluation mean and test mean (median and range over all seeds), the
median fraction of test episodes at or above the threshold, and the mean feedback rate.
"""
import json
import statistics
import sys


def spread(values, digits=1):
    values = [v for v in values if v is not None]
    if not values:
        return "–"
    med = statistics.median(values)
    lo, hi = min(values), max(values)
    f = lambda v: f"{v:.{digits}f}" if v != int(v) else f"{int(v)}"
    return f"{f(med)} ({f(lo)} – {f(hi)})" if lo != hi else f(med)


def median_all(solved, episodes):
    """The median over all seeds, an unsolved run counting as later than any episode."""
    ranked = sorted(float("inf") if x is None else x for x in solved)
    med = statistics.median_low(ranked) if len(ranked) % 2 else (
        ranked[len(ranked) // 2 - 1] + ranked[len(ranked) // 2]) / 2
    return f"> {episodes}" if med == float("inf") else f"{med:g}"


def row(path):
    s = json.load(open(path))
    runs = s["runs"]
    label = path.rsplit("/", 1)[-1].removesuffix(".json")
    solved = [r["solved_at"] for r in runs]
    per_seed = ", ".join("–" if x is None else str(x) for x in solved)
    n = sum(x is not None for x in solved)
    steps = spread([r["solved_after_steps"] for r in runs], 0)
    final = spread([r["eval_means"][-1] if r["eval_means"] else None for r in runs])
    tests = [r["test"] for r in runs if r["test"]]
    test = spread([t["mean"] for t in tests]) if tests else "–"
    frac = spread([100 * t["solved_fraction"] for t in tests], 0) + " %" if tests else "–"
    rates = [x for r in runs for x in r["feedback_rates"]]
    rate = f"{100 * statistics.mean(rates):.1f} %" if rates else "–"
    episodes = max(len(r["eval_means"]) for r in runs)
    return (
        f"| {label} | {n} of {len(runs)} | {per_seed} | {median_all(solved, episodes)} | {steps} "
        f"| {final} | {test} | {frac} | {rate} |"
    )


print(
    "| experiment | solved | solved at, per seed | median, all seeds | steps to solve "
    "| final eval mean | test mean | test ≥ threshold | feedback rate |"
)
print("|---|---|---|---|---|---|---|---|---|")
for p in sys.argv[1:]:
    print(row(p))
