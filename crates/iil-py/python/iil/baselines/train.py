"""One stable-baselines3 run under the experiment protocol: train on `iil/<ID>` until the
evaluation after a training episode reaches the env's threshold, or `max_steps` env steps.
Needs the `[baselines]` extra (importing this module without it is an ImportError)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import A2C, DQN, PPO, SAC
from stable_baselines3.common.vec_env import DummyVecEnv

from iil.baselines import envs
from iil.baselines.callback import ProtocolCallback
from iil.baselines.hyperparameters import hyperparameters
from iil.baselines.progress import Evaluation, EpisodeRecorder, Progress, evaluate

#: Mixed into a run's seed for its evaluation env.
EVAL_SEED_OFFSET = 1_000_003
#: Torch threads per run: the small MLPs gain nothing from more, and runs go side by side.
TORCH_THREADS = 1


@dataclass(frozen=True)
class RunResult:
    """A finished baseline run."""

    algo: str
    env: str
    seed: int
    threshold: float
    hyperparameters: str
    env_steps: int
    episodes: int
    #: The first evaluation that reached the threshold (`None`: not within the budget).
    solved: Evaluation | None
    #: The first evaluation with the highest mean (`None`: no training episode ended).
    best: Evaluation | None

    def as_dict(self) -> dict[str, Any]:
        """The result as a JSON-ready dict."""
        return {
            "algo": self.algo, "env": self.env, "seed": self.seed, "threshold": self.threshold,
            "hyperparameters": self.hyperparameters, "env_steps": self.env_steps,
            "episodes": self.episodes, "solved": self.solved is not None,
            "episodes_to_solve": self.solved.episode if self.solved else None,
            "steps_to_solve": self.solved.env_steps if self.solved else None,
            "best_mean": self.best.mean if self.best else None,
            "best_at_steps": self.best.env_steps if self.best else None,
        }


def run(algo: str, env_id: str, seed: int, max_steps: int, eval_episodes: int = 9,
        on_evaluation: Callable[[Evaluation], None] = lambda e: None) -> RunResult:
    """Trains `algo` on `env_id` with `seed`; `on_evaluation` sees every evaluation."""
    classes: dict[str, Any] = {"ppo": PPO, "a2c": A2C, "dqn": DQN, "sac": SAC}
    torch.set_num_threads(TORCH_THREADS)
    hp = hyperparameters(algo, env_id)
    progress = Progress(envs.threshold(env_id))

    def training_env() -> gym.Env[Any, Any]:
        return EpisodeRecorder(envs.make(env_id), progress)

    venv = DummyVecEnv([training_env] * hp.n_envs)
    venv.seed(seed)
    eval_envs = [envs.make(env_id) for _ in range(eval_episodes)]
    model = classes[algo]("MlpPolicy", venv, seed=seed, verbose=0, **hp.kwargs)
    discrete = isinstance(eval_envs[0].action_space, gym.spaces.Discrete)

    def policy(obs: np.ndarray) -> list[Any]:
        actions, _ = model.predict(obs, deterministic=True)
        if discrete:
            return [int(a) for a in actions]
        return [np.asarray(a, dtype=np.float32) for a in actions]

    first = [True]

    def evaluation() -> list[float]:
        # Seeded once; later evaluations continue each eval env's own random stream.
        eval_seed = seed + EVAL_SEED_OFFSET if first[0] else None
        first[0] = False
        return evaluate(policy, eval_envs, eval_seed)

    model.learn(total_timesteps=max_steps,
                callback=ProtocolCallback(progress, evaluation, on_evaluation))
    return RunResult(algo, env_id, seed, progress.threshold, hp.source, progress.env_steps,
                     progress.episodes, progress.solved_at, progress.best)
