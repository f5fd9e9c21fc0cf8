"""RL baseline runs (scenario 7) from the JSON lines `python -m iil.baselines` writes: one line
per evaluation (`algo`, `env`, `seed`, `env_steps`, `mean`, `solved`), one `run` line per seed
(with its `threshold`), and a `summary` line. The report draws them beside the taught runs of the
same env, against training env steps."""

from __future__ import annotations

import json
import os
import pathlib
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from iil.log import LogError

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class BaselineRun:
    """One seed of an RL baseline: its evaluation means against training env steps."""

    path: pathlib.Path
    algo: str
    env: str
    seed: int
    threshold: float
    #: Training env steps at each evaluation, and the evaluation's mean return.
    env_steps: npt.NDArray[np.int64]
    means: FloatArray
    #: Training env steps at the first evaluation that reached the threshold.
    steps_to_solve: int | None

    @property
    def label(self) -> str:
        """`<ALGO> (RL)`, the curve's legend entry."""
        return f"{self.algo.upper()} (RL)"


def load_baselines(path: str | os.PathLike[str]) -> list[BaselineRun]:
    """The runs of one `iil.baselines` JSON-lines file, by seed."""
    path = pathlib.Path(path)
    evaluations: dict[int, list[dict[str, Any]]] = {}
    finished: dict[int, dict[str, Any]] = {}
    with path.open() as f:
        for number, line in enumerate(f, start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError as e:
                raise LogError(f"{path}:{number}: not a JSON line: {e}") from e
            if "run" in record:
                finished[int(record["run"]["seed"])] = record["run"]
            elif "env_steps" in record and "mean" in record:
                evaluations.setdefault(int(record["seed"]), []).append(record)
    if not finished:
        raise LogError(f"{path}: no `run` line: not the output of python -m iil.baselines, "
                       "or the run did not finish")
    return [_run(path, finished[seed], evaluations.get(seed, []))
            for seed in sorted(finished)]


def _run(path: pathlib.Path, run: dict[str, Any],
         evaluations: list[dict[str, Any]]) -> BaselineRun:
    steps = run.get("steps_to_solve")
    return BaselineRun(
        path=path,
        algo=str(run["algo"]),
        env=str(run["env"]),
        seed=int(run["seed"]),
        threshold=float(run["threshold"]),
        env_steps=np.array([e["env_steps"] for e in evaluations], dtype=np.int64),
        means=np.array([e["mean"] for e in evaluations], dtype=np.float64),
        steps_to_solve=None if steps is None else int(steps),
    )
