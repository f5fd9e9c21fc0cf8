"""Frames per second of Gymnasium's own `rgb_array` render and of ours, side by side, in one run.

    python benchmarks/render.py [--frames 300] [--rounds 3]

For each pair (Gymnasium's CartPole-v1, LunarLander-v3, Reacher-v5 and iil's same ids, both
through `gymnasium.make(..., render_mode="rgb_array")`), a seeded random policy steps the env
and every step's frame is rendered; only the `render()` calls are timed, in CPU seconds of this
process (`process_time`, which a busy machine disturbs less than wall time). The rounds
alternate Gymnasium and ours, and the best round of each is reported with the ratio. MuJoCo
draws through EGL (`MUJOCO_GL=egl` unless set: Mesa's software renderer on a machine without a
GPU).
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np

import iil  # noqa: F401  (registers the iil/ ids)

IDS = ["CartPole-v1", "LunarLander-v3", "Reacher-v5"]


def frames_per_second(env_id: str, frames: int) -> tuple[float, tuple[int, ...]]:
    """Frames per CPU second of `env_id`'s `render()`, and the frame's shape."""
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    env.action_space.seed(0)
    spent, shape = 0.0, ()
    for _ in range(frames):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
        start = time.process_time()
        frame = env.render()
        spent += time.process_time() - start
        shape = np.asarray(frame).shape
    env.close()
    return frames / spent, shape


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300, help="frames per round (default 300)")
    parser.add_argument("--rounds", type=int, default=3, help="rounds per env (default 3)")
    args = parser.parse_args()
    print(f"{'env':<16} {'Gymnasium fps':>14} {'iil fps':>10} {'ratio':>7}  frame")
    for env_id in IDS:
        theirs, ours, shape = [], [], ()
        for _ in range(args.rounds):
            theirs.append(frames_per_second(env_id, args.frames)[0])
            rate, shape = frames_per_second(f"iil/{env_id}", args.frames)
            ours.append(rate)
        best_theirs, best_ours = max(theirs), max(ours)
        print(
            f"{env_id:<16} {best_theirs:>14.0f} {best_ours:>10.0f} "
            f"{best_ours / best_theirs:>6.2f}×  {shape[1]}×{shape[0]}"
        )


if __name__ == "__main__":
    main()
