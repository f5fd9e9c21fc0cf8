"""`python -m iil.baselines --algo ppo|a2c|dqn|sac --env ID [--seeds N] [--max-steps S]`:
stable-baselines3 on `iil/<ID>` to the env's threshold, one JSON line per evaluation, one per
finished run, and a last line summarising the runs (median env steps and episodes to the
threshold over the seeds that reached it)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import IO, Any

import numpy as np

from iil.baselines.envs import EnvNotRegistered
from iil.baselines.hyperparameters import ALGORITHMS


#: A run's training env steps at most, and its evaluation episodes, unless given.
DEFAULT_MAX_STEPS, DEFAULT_EVAL_EPISODES = 200_000, 9


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m iil.baselines", description=__doc__)
    parser.add_argument("--algo", choices=ALGORITHMS, required=True)
    parser.add_argument("--env", required=True, help="our env id, e.g. CartPole-v0")
    parser.add_argument("--seeds", type=int, default=1, help="runs, seeds 0..N-1 (default 1)")
    parser.add_argument("--max-steps", type=int, default=DEFAULT_MAX_STEPS,
                        help=f"training env steps per run at most (default {DEFAULT_MAX_STEPS})")
    parser.add_argument("--eval-episodes", type=int, default=DEFAULT_EVAL_EPISODES)
    parser.add_argument("--out", type=argparse.FileType("w"), default=sys.stdout,
                        help="the JSON lines' file (default stdout)")
    args = parser.parse_args(argv)
    for name in ("seeds", "max_steps", "eval_episodes"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    try:
        from iil.baselines.train import run
    except ImportError as e:
        print(f"error: {e}; install the extra: pip install './crates/iil-py[baselines]'",
              file=sys.stderr)
        return 2
    out: IO[str] = args.out
    results = []
    for seed in range(args.seeds):
        def line(e: Any, seed: int = seed) -> None:
            _emit(out, evaluation_line(args.algo, args.env, seed, e))

        try:
            result = run(args.algo, args.env, seed, args.max_steps, args.eval_episodes, line)
        except EnvNotRegistered as e:
            print(f"error: {e}", file=sys.stderr)
            return 1
        results.append(result.as_dict())
        _emit(out, {"run": results[-1]})
    _emit(out, {"summary": summary(results)})
    return 0


def evaluation_line(algo: str, env: str, seed: int, evaluation: Any) -> dict[str, Any]:
    """The JSON line of one evaluation (an ``iil.baselines.Evaluation``) of a run."""
    return {"algo": algo, "env": env, "seed": seed, **evaluation.as_dict()}


def summary(results: list[dict[str, Any]]) -> dict[str, Any]:
    """Runs, how many reached the threshold, the median (min, max) env steps and episodes
    they took, and of all runs the best evaluation mean (what capped runs got to)."""
    solved = [r for r in results if r["solved"]]

    def spread(key: str, runs: list[dict[str, Any]]) -> dict[str, float] | None:
        values = [r[key] for r in runs if r.get(key) is not None]
        if not values:
            return None
        return {"median": float(np.median(values)), "min": min(values), "max": max(values)}

    return {"runs": len(results), "solved": len(solved),
            "steps_to_solve": spread("steps_to_solve", solved),
            "episodes_to_solve": spread("episodes_to_solve", solved),
            "best_mean": spread("best_mean", results)}


def _emit(out: IO[str], record: dict[str, Any]) -> None:
    out.write(json.dumps(record) + "\n")
    out.flush()


if __name__ == "__main__":
    sys.exit(main())
