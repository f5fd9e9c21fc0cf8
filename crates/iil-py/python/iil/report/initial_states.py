"""The test phase's initial states (docs/experiments.md, scenario 2; thesis 5.2.4–5.2.5).

The log holds each test episode's first state (the `state` of its step-0 transition) and the
run's test-phase env options (`env_options` with `test_env_options`' keys replaced, from the
`iil.config` record). Runs with the same test-phase options start their test episodes under
one condition: a fixed state when every episode starts in the
same state (or the options ask for one: `initial_state`, `init_range = 0`), otherwise an
interval ±w, w the `init_range` option if the run sets it, else (the env's default interval,
which the log does not state) the largest |component| seen over the starts rounded up to one
significant digit (for many uniform draws on ±0.05, 0.05).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from iil.report.runs import Run

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, order=True)
class StartCondition:
    """How a test phase's episodes start; conditions sort widest interval first, then fixed
    states by their first component."""

    #: 0 for an interval, 1 for a fixed state (the sort's first key).
    kind: int
    #: Minus the interval's half-width (intervals sort widest first); a fixed state's first
    #: component.
    order: float
    label: str


def condition(starts: FloatArray, env_options: dict[str, Any]) -> StartCondition | None:
    """The start condition of test episodes starting at the rows of `starts` under
    `env_options` (`None` without test episodes)."""
    if starts.size == 0:
        return None
    option = env_options.get("init_range")
    fixed_by_option = env_options.get("initial_state") is not None or option == 0
    if fixed_by_option or (len(starts) > 1 and np.all(starts == starts[0])):
        # + 0.0: a zero drawn as -0.0 is named 0.
        state = ", ".join(f"{v + 0.0:.3g}" for v in starts[0])
        return StartCondition(1, float(starts[0][0]) + 0.0, f"s0 = ({state})")
    if isinstance(option, (int, float)):
        width = float(option)
        return StartCondition(0, -width, f"±{width:.2g}")
    width = _round_up(float(np.max(np.abs(starts))))
    return StartCondition(0, -width, f"±{width:.2g} (default)")


def _round_up(x: float) -> float:
    """`x` rounded up to one significant digit: the half-width of a default interval from the
    largest |component| seen (just under it)."""
    if x <= 0:
        return 0.0
    scale = 10.0 ** math.floor(math.log10(x))
    return float(math.ceil(round(x / scale, 9)) * scale)


def test_options(config: dict[str, Any]) -> dict[str, Any]:
    """The env options of a run's test phase: `env_options` with `test_env_options`' keys
    replaced (as the Rust `RunConfig::test_options`)."""
    return {**config.get("env_options", {}), **config.get("test_env_options", {})}


@dataclass(frozen=True)
class ConditionReturns:
    """The test returns of every run starting under one condition."""

    condition: StartCondition
    returns: FloatArray
    runs: int


def by_condition(runs: Iterable[Run]) -> list[ConditionReturns]:
    """The runs' test returns pooled per test-phase env options, in the order of their
    conditions."""
    pooled: dict[str, list[Run]] = {}
    for run in runs:
        if run.test_starts.size:
            options = json.dumps(test_options(run.config), sort_keys=True)
            pooled.setdefault(options, []).append(run)
    out = []
    for options, members in pooled.items():
        starts = np.concatenate([r.test_starts for r in members])
        c = condition(starts, json.loads(options))
        if c is not None:
            returns = np.concatenate([r.test_returns for r in members])
            out.append(ConditionReturns(c, returns, len(members)))
    return sorted(out, key=lambda p: p.condition)
