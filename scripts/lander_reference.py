"""Gymnasium's own figures for the lunar lander, to compare with iil-envs' rapier port.

Run: /work/venv/bin/python scripts/lander_reference.py
Prints, for LunarLander-v3 and LunarLanderContinuous-v3, Gymnasium's `heuristic` over seeds
0-99 (mean return, mean length, episodes ending at rest with +100, crashes with -100), the reset state's
spin-to-push ratio w/vx and leg joint angles, and the free fall from rest at the top to the
first leg contact.
"""

import numpy as np
import gymnasium as gym
from gymnasium.envs.box2d.lunar_lander import heuristic


def heuristic_returns(env_id):
    env = gym.make(env_id)
    returns, lengths, landed, crashed = [], [], 0, 0
    for seed in range(100):
        s, _ = env.reset(seed=seed)
        total, n = 0.0, 0
        while True:
            s, r, terminated, truncated, _ = env.step(heuristic(env, s))
            total += r
            n += 1
            if terminated or truncated:
                break
        returns.append(total)
        lengths.append(n)
        landed += r == 100
        crashed += r == -100
    print(f"{env_id}: heuristic mean return {np.mean(returns):.1f} "
          f"(min {np.min(returns):.1f}), mean length {np.mean(lengths):.1f}, "
          f"at rest +100: {landed}/100, crashes: {crashed}/100")


def reset_state():
    env = gym.make("LunarLander-v3").unwrapped
    for seed in range(5):
        env.reset(seed=seed)
        lander = env.lander
        print(f"seed {seed}: w/vx {lander.angularVelocity / lander.linearVelocity.x:.4f}, "
              f"leg joint angles {[round(l.joint.angle, 4) for l in env.legs]}")


def free_fall():
    env = gym.make("LunarLander-v3").unwrapped
    for seed in range(3):
        env.reset(seed=seed)
        for body in [env.lander] + env.legs:
            body.linearVelocity = (0, 0)
            body.angularVelocity = 0
        steps = 0
        while True:
            s, r, terminated, _, _ = env.step(0)
            steps += 1
            if s[6] or s[7] or terminated:
                break
        print(f"free fall seed {seed}: first leg contact after {steps} steps, "
              f"vy {env.lander.linearVelocity.y:.2f} m/s")


if __name__ == "__main__":
    heuristic_returns("LunarLander-v3")
    heuristic_returns("LunarLanderContinuous-v3")
    reset_state()
    free_fall()
