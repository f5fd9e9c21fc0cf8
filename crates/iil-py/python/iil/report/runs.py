"""What the report needs of one run, taken from its log: the learning and feedback-rate curves,
the test phase's returns and initial states, and the figures of the summary table."""

from __future__ import annotations

import os
import pathlib
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

import iil.log

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Run:
    """One run of the report."""

    path: pathlib.Path
    name: str
    seed: int
    #: The resolved configuration (the `iil.config` record).
    config: dict[str, Any]
    #: The client that taught the run through the daemon; None: the config's own teacher.
    client: str | None
    #: The log had a footer (False: its writer died; the run is cut short).
    complete: bool
    #: Evaluation mean after training episode i (index i, from 0).
    eval_means: FloatArray
    #: Whether that evaluation reached the env's threshold.
    eval_solved: npt.NDArray[np.bool_]
    #: Training episode i's feedback rate, length and return (the return of what acted: the
    #: agent under correction, or the teacher in control).
    feedback_rates: FloatArray
    train_lengths: npt.NDArray[np.int64]
    train_returns: FloatArray
    #: Env steps of the random-policy stage before teaching (TIPS' pre-training), 0 without.
    pretrain_steps: int
    #: The test phase's returns, and each test episode's first state (rows).
    test_returns: FloatArray
    test_starts: FloatArray

    @property
    def solved_at(self) -> int | None:
        """The first training episode (from 1) whose evaluation reached the threshold."""
        hits = np.flatnonzero(self.eval_solved)
        return int(hits[0]) + 1 if hits.size else None

    @property
    def steps_to_solve(self) -> int | None:
        """Taught steps up to and including the solving episode."""
        at = self.solved_at
        return int(self.train_lengths[:at].sum()) if at is not None else None

    @property
    def env_steps(self) -> npt.NDArray[np.int64]:
        """Env steps spent before each evaluation: the pre-training stage and the training
        episodes up to and including episode i (evaluation steps not counted, as for RL)."""
        return self.pretrain_steps + np.cumsum(self.train_lengths)

    @property
    def final_eval(self) -> float | None:
        """The last evaluation's mean."""
        return float(self.eval_means[-1]) if self.eval_means.size else None

    @property
    def test_mean(self) -> float | None:
        """The test phase's mean return."""
        return float(self.test_returns.mean()) if self.test_returns.size else None

    @property
    def feedback_rate(self) -> float | None:
        """The mean feedback rate over the training episodes."""
        return float(self.feedback_rates.mean()) if self.feedback_rates.size else None


#: The DataFrames the report reads of a log: the episode-level channels and, for the test
#: episodes' initial states, the transitions (only each episode's first: `load`).
READ = ("episodes", "evaluations", "transitions")


def load(path: str | os.PathLike[str]) -> Run:
    """The run logged at `path` (of its transitions only each episode's first is decoded)."""
    return from_log(iil.log.read(path, only=READ, episode_starts=True))


def from_log(log: iil.log.Log) -> Run:
    """The run of `log` (its episodes, evaluations and test-phase transitions at step 0)."""
    episodes = log.episodes
    train = episodes[episodes["phase"] == "train"].sort_values("episode")
    pretrain = episodes[episodes["phase"] == "pretrain"]
    test = episodes[episodes["phase"] == "test"].sort_values("episode")
    evaluations = log.evaluations.sort_values("after_episode")
    transitions = log.transitions
    starts = transitions[(transitions["phase"] == "test") & (transitions["step"] == 0)]
    starts = starts.sort_values("episode")
    # A killed run can have a test episode's first transition but not its summary.
    starts = starts[starts["episode"].isin(test["episode"])]
    return Run(
        path=log.path,
        name=log.run,
        seed=log.seed,
        config=log.config,
        client=log.client,
        complete=log.complete,
        eval_means=evaluations["mean"].to_numpy(dtype=np.float64),
        eval_solved=evaluations["solved"].to_numpy(dtype=np.bool_),
        feedback_rates=train["feedback_rate"].to_numpy(dtype=np.float64),
        train_lengths=train["length"].to_numpy(dtype=np.int64),
        train_returns=train["return"].to_numpy(dtype=np.float64),
        pretrain_steps=int(pretrain["length"].sum()),
        test_returns=test["return"].to_numpy(dtype=np.float64),
        test_starts=iil.log.stack(starts["state"]) if len(starts) else np.empty((0, 0)),
    )


def default_jobs() -> int:
    """`load_all`'s default: one process per CPU this process may use."""
    return len(os.sched_getaffinity(0))


def load_all(paths: Sequence[str | os.PathLike[str]], jobs: int | None = None,
             on_loaded: Callable[[int, int], None] | None = None) -> list[Run]:
    """The runs logged at `paths`, in their order, read by `jobs` processes at once (default:
    one per CPU this process may use; 1 reads them in this process). `on_loaded(done, total)`
    follows the reading. The warnings of reading a log (a cut log's
    `iil.log.TruncatedLogWarning`, ...) are issued here, whichever process read it.
    """
    if jobs is not None and jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    jobs = min(jobs or default_jobs(), len(paths))
    runs: dict[int, Run] = {}

    def loaded(i: int, run: Run, caught: list[tuple[type[Warning], str]]) -> None:
        for category, message in caught:
            warnings.warn(message, category, stacklevel=3)
        runs[i] = run
        if on_loaded is not None:
            on_loaded(len(runs), len(paths))

    if jobs <= 1:
        for i, p in enumerate(paths):
            loaded(i, *_load_noting_warnings(p))
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            pending = {pool.submit(_load_noting_warnings, p): i for i, p in enumerate(paths)}
            try:
                for done in as_completed(pending):
                    loaded(pending[done], *done.result())
            except BaseException:
                # A bad log (or ^C) ends the report now, not after the logs still queued.
                pool.shutdown(cancel_futures=True)
                raise
    return [runs[i] for i in range(len(paths))]


def _load_noting_warnings(path: str | os.PathLike[str]
                          ) -> tuple[Run, list[tuple[type[Warning], str]]]:
    """`load(path)`, and the warnings it issued (a worker process' warnings do not reach its
    parent)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run = load(path)
    return run, [(w.category, str(w.message)) for w in caught]
