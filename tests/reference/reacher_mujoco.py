"""Gymnasium's MuJoCo Reacher-v5 from a given state: the reference for tests/tests/reacher_mujoco.rs.

Reads one JSON object on stdin,
    {"qpos": [q0, q1], "qvel": [v0, v1], "goal": [x, y], "actions": [[a0, a1], ...]},
puts the env in exactly that state (Gymnasium's `set_state`, target joints at the goal and at
rest), applies the actions with `step`, and prints one JSON object on stdout,
    {"fingertip": [[x, y], ...], "qpos": [...], "qvel": [...], "obs": [...], "reward": [...]},
one entry per step, taken after the step. Needs `pip install "gymnasium[mujoco]"`.
"""

import json
import sys

import gymnasium as gym
import numpy as np


def main() -> None:
    request = json.load(sys.stdin)
    env = gym.make("Reacher-v5").unwrapped
    env.reset(seed=0)
    qpos = np.array([*request["qpos"], *request["goal"]], dtype=np.float64)
    qvel = np.array([*request["qvel"], 0.0, 0.0], dtype=np.float64)
    env.set_state(qpos, qvel)
    out = {"fingertip": [], "qpos": [], "qvel": [], "obs": [], "reward": []}
    for action in request["actions"]:
        obs, reward, _, _, _ = env.step(np.array(action, dtype=np.float64))
        out["fingertip"].append(env.get_body_com("fingertip")[:2].tolist())
        out["qpos"].append(env.data.qpos[:2].tolist())
        out["qvel"].append(env.data.qvel[:2].tolist())
        out["obs"].append(obs.tolist())
        out["reward"].append(float(reward))
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
