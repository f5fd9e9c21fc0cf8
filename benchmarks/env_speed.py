"""Steps per second of Gymnasium's envs and of ours, side by side, in one run.

    /work/venv/bin/python benchmarks/env_speed.py [--seconds 3] [--ids CartPole-v1,...]

Each Gymnasium env (made with `gymnasium.make`, its default wrappers included) runs a seeded
random policy for `--seconds`, resetting when an episode ends; ours then run exactly the same
number of steps through `cargo run --release -p iil-envs --example env_speed`. Ids that our
registry does not have yet are reported as missing.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import subprocess
import sys
import time

import gymnasium as gym

REPO = pathlib.Path(__file__).resolve().parent.parent
IDS = ["CartPole-v1", "LunarLander-v3", "LunarLanderContinuous-v3", "Reacher-v5"]


def gymnasium_rate(env_id: str, seconds: float) -> tuple[int, float]:
    """(steps, steps per second) of Gymnasium's `env_id` under random actions."""
    env = gym.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    steps = 0
    start = time.perf_counter()
    while True:
        if steps % 256 == 0 and time.perf_counter() - start >= seconds:
            break
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
        steps += 1
    elapsed = time.perf_counter() - start
    env.close()
    return steps, steps / elapsed


def registered_ids() -> set[str]:
    """Our registered ids (the example with zero steps prints one line per id)."""
    lines = run_example(["--steps", "0"])
    return {line["id"] for line in lines}


def run_example(args: list[str]) -> list[dict]:
    command = ["cargo", "run", "--quiet", "--release", "-p", "iil-envs", "--example",
               "env_speed", "--", *args]
    out = subprocess.run(command, cwd=REPO, check=True, capture_output=True, text=True)
    return [json.loads(line) for line in out.stdout.splitlines() if line.strip()]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--ids", default=",".join(IDS))
    args = parser.parse_args()

    ours_known = registered_ids()
    rows = []
    for env_id in args.ids.split(","):
        steps, theirs = gymnasium_rate(env_id, args.seconds)
        if env_id in ours_known:
            (line,) = run_example(["--ids", env_id, "--steps", str(steps)])
            ours = line["steps_per_second"]
            rows.append((env_id, steps, theirs, f"{ours:,.0f}", f"{ours / theirs:.2f}x"))
        else:
            rows.append((env_id, steps, theirs, "missing", "-"))

    header = ("id", "steps", "gymnasium steps/s", "ours steps/s", "ours / gymnasium")
    print("| " + " | ".join(header) + " |")
    print("|" + "|".join("---" for _ in header) + "|")
    for env_id, steps, theirs, ours, ratio in rows:
        print(f"| {env_id} | {steps} | {theirs:,.0f} | {ours} | {ratio} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
