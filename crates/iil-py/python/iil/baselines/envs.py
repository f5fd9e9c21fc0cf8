"""Our envs through their Gymnasium registration (`gymnasium.make("iil/<ID>")`, registered by
`import iil`), and each env's solved threshold."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

import iil

NAMESPACE = "iil"


class EnvNotRegistered(LookupError):
    """`iil/<ID>` is not a registered Gymnasium id."""


def gym_id(env_id: str) -> str:
    """The Gymnasium id of our env `env_id`."""
    return f"{NAMESPACE}/{env_id}"


def make(env_id: str) -> gym.Env[Any, Any]:
    """A Gymnasium env of our env `env_id`; a clear error when it is not registered."""
    name = gym_id(env_id)
    if name not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith(f"{NAMESPACE}/"))
        hint = (f"registered iil ids: {', '.join(known)}" if known else
                "this build of iil registers no envs with Gymnasium (`import iil` does once "
                "the Gymnasium registration is built in)")
        raise EnvNotRegistered(f"{name} is not a registered Gymnasium env; {hint}")
    return gym.make(name)


def threshold(env_id: str) -> float:
    """The mean evaluation return at which `env_id` counts as solved."""
    return float(iil.spec(env_id)["solved_threshold"])
