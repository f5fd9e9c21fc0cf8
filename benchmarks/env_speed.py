"""Steps per second of Gymnasium's envs and of ours, side by side, in one run.

    /work/venv/bin/python benchmarks/env_speed.py [--seconds 3] [--ids CartPole-v1,...]

Each Gymnasium env (made with `gymnasium.make`, its default wrappers included) runs a seeded
random policy for `--seconds`, resetting when an episode ends; ours then run exactly the same
number of steps in the example `env_speed` of iil-envs (built with `cargo build --release`).
Rates are given per second of CPU time of the measuring process (Python's `process_time`, the
child's rusage), which a busy machine disturbs far less than wall time; wall-time rates are
shown too. Ids that our registry does not have yet are reported as missing.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import resource
import subprocess
import sys
import time

import gymnasium as gym

REPO = pathlib.Path(__file__).resolve().parent.parent
IDS = ["CartPole-v1", "LunarLander-v3", "LunarLanderContinuous-v3", "Reacher-v5"]


def gymnasium_rate(env_id: str, seconds: float) -> tuple[int, float, float]:
    """(steps, steps per CPU second, steps per wall second) of Gymnasium's `env_id`."""
    env = gym.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    steps = 0
    wall, cpu = time.perf_counter(), time.process_time()
    while True:
        if steps % 256 == 0 and time.perf_counter() - wall >= seconds:
            break
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
        steps += 1
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    env.close()
    return steps, steps / cpu, steps / wall


def build_example() -> pathlib.Path:
    """Builds the example in release and returns its executable."""
    command = ["cargo", "build", "--release", "-p", "iil-envs", "--example", "env_speed",
               "--message-format=json-render-diagnostics"]
    out = subprocess.run(command, cwd=REPO, check=True, capture_output=True, text=True)
    for line in out.stdout.splitlines():
        message = json.loads(line)
        if message.get("reason") == "compiler-artifact" and message.get("executable"):
            if message["target"]["name"] == "env_speed":
                return pathlib.Path(message["executable"])
    raise RuntimeError("cargo built no env_speed executable")


def run_example(example: pathlib.Path, args: list[str]) -> tuple[list[dict], float]:
    """The example's JSON lines and the CPU seconds it used."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run([example, *args], check=True, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return [json.loads(line) for line in out.stdout.splitlines() if line.strip()], cpu


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--ids", default=",".join(IDS))
    args = parser.parse_args()

    example = build_example()
    ours_known = {line["id"] for line in run_example(example, ["--steps", "0"])[0]}
    header = ("id", "steps", "Gymnasium steps/s (CPU)", "ours steps/s (CPU)",
              "ours / Gymnasium (CPU)", "Gymnasium steps/s (wall)", "ours steps/s (wall)")
    print("| " + " | ".join(header) + " |")
    print("|" + "|".join("---" for _ in header) + "|")
    for env_id in args.ids.split(","):
        steps, theirs_cpu, theirs_wall = gymnasium_rate(env_id, args.seconds)
        if env_id in ours_known:
            (line,), cpu = run_example(example, ["--ids", env_id, "--steps", str(steps)])
            ours_cpu, ours_wall = steps / cpu, line["steps_per_second"]
            cells = (f"{ours_cpu:,.0f}", f"{ours_cpu / theirs_cpu:.2f}x", f"{ours_wall:,.0f}")
        else:
            cells = ("missing", "-", "missing")
        print(f"| {env_id} | {steps} | {theirs_cpu:,.0f} | {cells[0]} | {cells[1]} "
              f"| {theirs_wall:,.0f} | {cells[2]} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
