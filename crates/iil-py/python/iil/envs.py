"""The iil envs as Gymnasium envs: ``gymnasium.make("iil/CartPole-v0")`` after ``import iil``.

Every id of ``iil.ids()`` is registered under the namespace ``iil/`` with its step limit and
solved threshold; keyword arguments of ``gymnasium.make`` are the env's options
(``gymnasium.make("iil/KukaReach-v0", observation="vector")``). As with Gymnasium's own envs,
the step limit is ``gymnasium.make``'s ``TimeLimit``, so ``max_episode_steps=N`` holds below and
above the id's limit (the env inside has none of its own). ``gymnasium.make_vec`` gives the
Rust-stepped :class:`iil.vector.IilVectorEnv`.

Spaces: ``Discrete(n)``; ``Box(low, high, float32)`` for vectors; camera images are
``Box(0, 255, (height, width, 3), uint8)``. Every env draws itself (``render_mode="rgb_array"``,
at Gymnasium's frame size where Gymnasium has the env; KUKA: a viewer's camera with the agent's
beside it), at ``render_fps`` = the control rate. ``iil.spec(id, options)`` tells the spaces,
limits, render modes and the options an env takes (with their defaults and types) without
building the env.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from iil import _iil

NAMESPACE = "iil"


def to_space(space: dict[str, Any]) -> spaces.Space[Any]:
    """The Gymnasium space of an iil space dict (``Env.observation_space``, ...)."""
    kind = space["kind"]
    if kind == "discrete":
        return spaces.Discrete(space["n"])
    if kind == "box":
        low = np.array(space["low"], dtype=np.float32)
        high = np.array(space["high"], dtype=np.float32)
        return spaces.Box(low, high, dtype=np.float32)
    if kind == "image":
        return spaces.Box(0, 255, tuple(space["shape"]), dtype=np.uint8)
    raise ValueError(f"unknown space kind {kind!r} in {space}")


class IilEnv(gymnasium.Env[np.ndarray, Any]):
    """An iil env (Rust) behind Gymnasium's ``Env`` API; ``.iil`` is the Rust env itself
    (``expert()``, ``state()``, ``clone()``)."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, env_id: str, render_mode: str | None = None, **options: Any) -> None:
        self.iil = _iil.make(env_id, options or None)
        self.observation_space = to_space(self.iil.observation_space)
        self.action_space = to_space(self.iil.action_space)
        self.metadata = {
            "render_modes": self.iil.render_modes,
            "render_fps": round(1.0 / self.iil.control_dt),
        }
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"{env_id}: render_mode {render_mode!r} is not one of "
                f"{self.metadata['render_modes']}"
            )
        self.render_mode = render_mode
        # The Rust env's own step, bound on the instance: Gymnasium's wrappers call it with no
        # Python frame of ours in between (the method below says what it does).
        self.step = self.iil.step  # type: ignore[method-assign]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        return self.iil.reset(seed, options)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        return self.iil.step(action)

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return self.iil.render()
        return None


class GymnasiumEnv(IilEnv):
    """The env of ``gymnasium.make("iil/<id>")``: an :class:`IilEnv` without a step limit of its
    own, since ``gymnasium.make`` wraps it in a ``TimeLimit`` of the id's limit or of its
    ``max_episode_steps``."""

    def __init__(self, env_id: str, render_mode: str | None = None, **options: Any) -> None:
        super().__init__(env_id, render_mode, max_episode_steps=None, **options)


def register() -> None:
    """Registers every iil env id as ``iil/<id>`` (a second call changes nothing), from its
    static spec (``iil.spec``): no env is built."""
    for env_id in _iil.ids():
        name = f"{NAMESPACE}/{env_id}"
        if name in gymnasium.registry:
            continue
        spec = _iil.spec(env_id)
        gymnasium.register(
            id=name,
            entry_point="iil.envs:GymnasiumEnv",
            vector_entry_point="iil.vector:IilVectorEnv",
            kwargs={"env_id": env_id},
            max_episode_steps=spec["max_episode_steps"],
            reward_threshold=spec["solved_threshold"],
        )
