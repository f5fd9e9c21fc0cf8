"""The experiment protocol's bookkeeping for an RL learner, kept apart from the learner: count
training env steps and episodes, evaluate after each training episode with the frozen policy,
and stop at the first evaluation whose mean reaches the env's threshold
(docs/experiments.md, "The protocol of a run"; scenario 7). Nothing here needs stable-baselines3.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np


@dataclass(frozen=True)
class Evaluation:
    """The evaluation after a training episode."""

    #: Training episodes finished so far (the evaluated one is the last).
    episode: int
    #: Training env steps so far.
    env_steps: int
    #: The finished training episode's return.
    train_return: float
    returns: list[float]
    mean: float
    solved: bool

    def as_dict(self) -> dict[str, Any]:
        """The evaluation as a JSON-ready dict."""
        return asdict(self)


@dataclass
class Progress:
    """Training env steps and episodes, the evaluations, and where the threshold was met."""

    threshold: float
    env_steps: int = 0
    episodes: int = 0
    #: Training episodes that ended since the last evaluation.
    unevaluated: int = 0
    last_return: float = float("nan")
    evaluations: list[Evaluation] = field(default_factory=list)

    def step(self) -> None:
        """One training env step."""
        self.env_steps += 1

    def episode_end(self, episode_return: float) -> None:
        """A training episode ended with `episode_return`."""
        self.episodes += 1
        self.unevaluated += 1
        self.last_return = episode_return

    def evaluated(self, returns: list[float]) -> Evaluation:
        """Records the evaluation of the policy after the latest training episode."""
        if self.unevaluated == 0:
            raise ValueError("no training episode has ended since the last evaluation")
        if not returns:
            raise ValueError("an evaluation needs at least one episode")
        mean = float(np.mean(returns))
        e = Evaluation(self.episodes, self.env_steps, self.last_return, list(returns), mean,
                       mean >= self.threshold)
        self.evaluations.append(e)
        self.unevaluated = 0
        return e

    @property
    def solved_at(self) -> Evaluation | None:
        """The first evaluation that reached the threshold."""
        return next((e for e in self.evaluations if e.solved), None)

    @property
    def best(self) -> Evaluation | None:
        """The first evaluation with the highest mean (what a capped run got to)."""
        return max(self.evaluations, key=lambda e: e.mean, default=None)


class EpisodeRecorder(gym.Wrapper[Any, Any, Any, Any]):
    """Counts the wrapped training env's steps and episodes into a `Progress`."""

    def __init__(self, env: gym.Env[Any, Any], progress: Progress) -> None:
        super().__init__(env)
        self.progress = progress
        self._return = 0.0

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self._return = 0.0
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.progress.step()
        self._return += float(reward)
        if terminated or truncated:
            self.progress.episode_end(self._return)
        return obs, reward, terminated, truncated, info


def evaluate(policy: Callable[[np.ndarray], Any], envs: list[gym.Env[Any, Any]],
             seed: int | None = None) -> list[float]:
    """The returns of one episode of `policy` in each of `envs`, stepped side by side so the
    policy sees one batch of observations per step (one network call for all episodes, not
    one per episode); env i resets with `seed + i` when `seed` is given. `policy` maps the
    stacked observations of the running episodes to their actions."""
    observations = [env.reset(seed=None if seed is None else seed + i)[0]
                    for i, env in enumerate(envs)]
    returns = [0.0] * len(envs)
    running = list(range(len(envs)))
    while running:
        actions = policy(np.stack([observations[i] for i in running]))
        still = []
        for i, action in zip(running, actions):
            observations[i], reward, terminated, truncated, _ = envs[i].step(action)
            returns[i] += float(reward)
            if not (terminated or truncated):
                still.append(i)
        running = still
    return returns
