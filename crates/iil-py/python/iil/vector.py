"""N iil envs stepped in Rust in one call, as a Gymnasium ``VectorEnv``; the cart-poles share
one rapier world (each runs bit for bit as a single env, at a third of the cost per step).

>>> import gymnasium, iil
>>> envs = gymnasium.make_vec("iil/CartPole-v1", num_envs=8)
>>> obs, info = envs.reset(seed=0)          # envs i get seeds 0 + i
>>> obs, rewards, terminated, truncated, info = envs.step(envs.action_space.sample())

Autoreset is Gymnasium's ``AutoresetMode.NEXT_STEP`` (its ``SyncVectorEnv``'s default): the
step after an episode ends resets that env, returning its first observation with reward 0
and both flags false. Observations, rewards and flags are numpy arrays of the batch; info
holds, for each figure an env reported, its values and the mask ``_<key>``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from iil import _iil
from iil.envs import to_space


class IilVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` copies of the iil env ``env_id`` with the same ``options``; ``.iil`` is
    the Rust ``VecEnv``."""

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        env_id: str,
        num_envs: int,
        max_episode_steps: int | None = None,
        **options: Any,
    ) -> None:
        if max_episode_steps is not None:
            options["max_episode_steps"] = max_episode_steps
        self.iil = _iil.make_vec(env_id, num_envs, options or None)
        self.num_envs = num_envs
        self.single_observation_space = to_space(self.iil.observation_space)
        self.single_action_space = to_space(self.iil.action_space)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed if isinstance(seed, int) else None)
        return self.iil.reset(seed, options)

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        return self.iil.step(actions)
