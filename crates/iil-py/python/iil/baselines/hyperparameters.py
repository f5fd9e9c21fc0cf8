"""Hyperparameters per algorithm and env: rl-baselines3-zoo's tuned values
(`hyperparams/<algo>.yml` of DLR-RM/rl-baselines3-zoo) where the zoo tunes our env's reference
(CartPole-v1 for our CartPoles), stable-baselines3's defaults otherwise. A linear schedule
`lin_x` of the zoo is `linear(x)`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

ALGORITHMS = ("ppo", "a2c", "dqn", "sac")


@dataclass(frozen=True)
class Hyperparameters:
    """Keyword arguments of the SB3 algorithm, and the parallel training envs."""

    n_envs: int = 1
    kwargs: dict[str, Any] = field(default_factory=dict)
    #: Where the values come from.
    source: str = "stable-baselines3 defaults"


def linear(start: float) -> Callable[[float], float]:
    """SB3's schedule of the zoo's `lin_<start>`: `start` × the progress remaining (1 → 0)."""
    return lambda remaining: remaining * start


def hyperparameters(algo: str, env_id: str) -> Hyperparameters:
    """The hyperparameters of `algo` on `env_id`."""
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; one of {', '.join(ALGORITHMS)}")
    if env_id.startswith("CartPole-"):
        zoo = CARTPOLE.get(algo)
        if zoo is not None:
            return zoo()
    return Hyperparameters()


def _ppo_cartpole() -> Hyperparameters:
    return Hyperparameters(
        n_envs=8,
        kwargs={"n_steps": 32, "batch_size": 256, "gae_lambda": 0.8, "gamma": 0.98,
                "n_epochs": 20, "ent_coef": 0.0, "learning_rate": linear(0.001),
                "clip_range": linear(0.2)},
        source="rl-baselines3-zoo ppo.yml CartPole-v1",
    )


def _a2c_cartpole() -> Hyperparameters:
    return Hyperparameters(n_envs=8, kwargs={"ent_coef": 0.0},
                           source="rl-baselines3-zoo a2c.yml CartPole-v1")


def _dqn_cartpole() -> Hyperparameters:
    return Hyperparameters(
        kwargs={"learning_rate": 2.3e-3, "batch_size": 64, "buffer_size": 100_000,
                "learning_starts": 1000, "gamma": 0.99, "target_update_interval": 10,
                "train_freq": 256, "gradient_steps": 128, "exploration_fraction": 0.16,
                "exploration_final_eps": 0.04, "policy_kwargs": {"net_arch": [256, 256]}},
        source="rl-baselines3-zoo dqn.yml CartPole-v1",
    )


CARTPOLE: dict[str, Callable[[], Hyperparameters]] = {
    "ppo": _ppo_cartpole,
    "a2c": _a2c_cartpole,
    "dqn": _dqn_cartpole,
}
