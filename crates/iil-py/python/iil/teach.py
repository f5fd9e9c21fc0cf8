"""Teaching from Python on iil-teach's one loop (the GIL is released while Rust works).

A run is configured as ``iil-teach run`` is: a TOML file, or the name of a config shipped with
iil (``configs()``: ``"cartpole_dcoach"`` is the repository's
``data/experiments/cartpole_dcoach.toml``; a file that exists wins), and/or keyword arguments
with the keys of ``RunConfig`` (``env``, ``env_options``, ``algorithm``, ``teacher``,
``episodes``, ``eval_episodes``, ``test_episodes``, ``credit_delay``, ``seed``, ``out_dir``,
``name``); a keyword replaces the file's key as a whole. ``teacher=`` takes the ``[teacher]``
table as a dict, or a Python teacher (a callable, below).

A run logs to ``<out_dir>/<name>.mcap`` and never over an existing file: when that file is
there (an earlier run of the same name), the log goes to ``<name>-1.mcap`` (``-2``, …), a
``UserWarning`` says so, and ``RunSummary.log_path`` names the file.

>>> import iil.teach
>>> summary = iil.teach.run(episodes=10, test_episodes=0, log=False)   # D-COACH, oracle
>>> summary.solved_at   # the first training episode whose evaluation reached 195
6
>>> summary = iil.teach.run("cartpole_tips", episodes=2, test_episodes=0, log=False)

A teacher written in Python is a callable ``teacher(obs, proposed, episode, step)``, called
at every step of a taught episode (``episode`` counts training episodes from 0, ``step`` the
steps of the episode) with the agent's observation (a float32 vector; a camera image as an
H×W×3 float32 array scaled to [0, 1], as the agent sees it) and its proposed action (an int
or a float32 array). It returns the feedback:

- ``None``: no feedback;
- a correction ``h``, a sequence of floats (0 or None: that component not corrected, but
  in state space a 0 beside a None is "stay here"; an h correcting nothing is no
  feedback): in action space for D-COACH, in state space (the env's φ) for TIPS;
- an int: D-COACH in a discrete action space, the corrected action;
- ``Intervention(action)``: the teacher takes over (HG-DAgger, BC).

>>> def teacher(obs, proposed, episode, step):
...     right = int(obs[2] + 0.5 * obs[3] > 0)
...     return None if proposed == right else right
>>> summary = iil.teach.run(episodes=10, test_episodes=0, teacher=teacher, log=False)
"""

from __future__ import annotations

import json
import os
import pathlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from iil import _iil
from iil._iil import Intervention, RunConfig

Feedback = None | int | Sequence[float | None] | np.ndarray | Intervention
"""What a Python teacher returns."""

Teacher = Callable[[np.ndarray, Any, int, int], Feedback]
"""``teacher(obs, proposed, episode, step) -> Feedback``."""

ConfigLike = str | os.PathLike[str] | Mapping[str, Any] | RunConfig | None
"""A TOML file's path or a shipped config's name (``configs()``), a dict of a file's keys, a
``RunConfig``, or None (the defaults)."""

__all__ = [
    "ConfigLike",
    "EpisodeSummary",
    "Feedback",
    "Intervention",
    "RunConfig",
    "RunSummary",
    "Session",
    "Teacher",
    "TrainingRecord",
    "configs",
    "experiment",
    "make_config",
    "run",
]


@dataclass(frozen=True)
class TrainingRecord:
    """One training episode and the evaluation after it (a learning-curve point)."""

    episode: int
    episode_return: float
    length: int
    feedback_rate: float
    policy_updates: int
    eval_mean: float
    numerical_trouble: int

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> TrainingRecord:
        return cls(**_episode_return(data))


def _episode_return(data: Mapping[str, Any]) -> dict[str, Any]:
    """The fields of a Rust record with its `return` (a Python keyword) as `episode_return`."""
    fields = dict(data)
    fields["episode_return"] = fields.pop("return")
    return fields


@dataclass(frozen=True)
class EpisodeSummary:
    """One finished episode of any phase."""

    run: str
    phase: str
    episode: int
    episode_return: float
    length: int
    feedback_count: int
    feedback_rate: float
    terminated: bool
    truncated: bool

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> EpisodeSummary:
        return cls(**_episode_return(data))


@dataclass(frozen=True)
class RunSummary:
    """A finished run: every training record, when it was solved, the test returns."""

    name: str
    log_path: pathlib.Path | None
    threshold: float
    pretraining_steps: int
    training: list[TrainingRecord]
    solved_at: int | None
    solved_after_steps: int | None
    test_returns: list[float]

    @classmethod
    def from_json(cls, data: Mapping[str, Any], logged: bool) -> RunSummary:
        fields = dict(data)
        fields["log_path"] = pathlib.Path(fields["log_path"]) if logged else None
        fields["training"] = [TrainingRecord.from_json(r) for r in fields["training"]]
        return cls(**fields)

    @property
    def final_eval_mean(self) -> float | None:
        """The last evaluation mean."""
        return self.training[-1].eval_mean if self.training else None

    @property
    def test_mean(self) -> float | None:
        """The test phase's mean return."""
        return float(np.mean(self.test_returns)) if self.test_returns else None


def configs() -> list[str]:
    """The names of the run configs shipped with iil, sorted (``iil-teach configs``; each is
    the repository's ``data/experiments/<name>.toml``): each a ``config`` of ``run``,
    ``Session``, ``experiment`` and ``make_config``, wherever the program runs."""
    return _iil.configs()


def make_config(config: ConfigLike = None, **overrides: Any) -> RunConfig:
    """The run config of a TOML file or shipped config's name / dict / ``RunConfig`` with
    ``overrides``."""
    if isinstance(config, RunConfig):
        return RunConfig(None, {**config.to_dict(), **overrides})
    if isinstance(config, Mapping):
        return RunConfig(None, {**config, **overrides})
    path = None if config is None else os.fspath(config)
    return RunConfig(path, overrides or None)


class Session:
    """One run in progress, phase by phase: ``pretrain()`` (optional), ``train_episode()``
    per taught episode, ``test_episode()``, ``finish()``; or ``run()`` for the rest.
    ``teacher`` is a callable replacing the run's scripted teacher, or a dict: the config's
    ``[teacher]`` table of the scripted one; ``log=False`` writes no MCAP file."""

    def __init__(
        self,
        config: ConfigLike = None,
        *,
        teacher: Teacher | Mapping[str, Any] | None = None,
        log: bool = True,
        **overrides: Any,
    ) -> None:
        if isinstance(teacher, Mapping):
            # The config's `[teacher]` table (kind, preset, person, ...), not a callable.
            overrides["teacher"], teacher = teacher, None
        self._log = log
        self._session = _iil.Session(make_config(config, **overrides), teacher, log)

    @property
    def run_config(self) -> dict[str, Any]:
        """The resolved run (every default filled in)."""
        return self._session.run_config()

    def pretrain(self) -> None:
        """The random-policy pre-training of TIPS (nothing for the other algorithms). It runs
        once: the first taught or test episode runs it if it has not run."""
        self._session.pretrain()

    def train_episode(self) -> TrainingRecord:
        """One taught episode and the evaluation after it."""
        return TrainingRecord.from_json(json.loads(self._session.train_episode()))

    def test_episode(self) -> EpisodeSummary:
        """One test episode with the frozen policy."""
        return EpisodeSummary.from_json(json.loads(self._session.test_episode()))

    def finish(self) -> RunSummary:
        """Attaches the agent's final state, closes the log; the run's summary."""
        return RunSummary.from_json(json.loads(self._session.finish()), self._log)

    def run(self) -> RunSummary:
        """The rest of the protocol (pre-training if nothing ran yet, the remaining training
        and test episodes), then ``finish()``."""
        return RunSummary.from_json(json.loads(self._session.run()), self._log)


def run(
    config: ConfigLike = None,
    *,
    teacher: Teacher | Mapping[str, Any] | None = None,
    log: bool = True,
    **overrides: Any,
) -> RunSummary:
    """One whole run (``iil-teach run``): its summary."""
    return Session(config, teacher=teacher, log=log, **overrides).run()


def experiment(
    config: ConfigLike = None,
    *,
    seeds: int = 6,
    jobs: int | None = None,
    log: bool = True,
    **overrides: Any,
) -> list[RunSummary]:
    """``iil-teach experiment``: the config over ``seeds`` seeds (``seed``, ``seed + 1``, ...)
    with its scripted teacher, ``jobs`` runs at once on Rust threads (default: the cores)."""
    if seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {seeds}")
    configs = make_config(config, **overrides).seeds(seeds)
    return [
        RunSummary.from_json(json.loads(text), log) for text in _iil.experiment(configs, jobs, log)
    ]
