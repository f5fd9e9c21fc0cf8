"""Runs per CPU second of whole taught runs, the batched evaluation and test episodes against
the serial ones, side by side in one run:

- CartPole-v0 and CartPole-v1: `iil-teach run --test-episodes 0` (D-COACH, the oracle action
  corrector, 50 training episodes each followed by 9 evaluation episodes, logged);
- LunarLander-v3 and LunarLanderContinuous-v3: the shipped `lander_dcoach` and
  `lander_cont_dcoach` configs with `--episodes 40 --test-episodes 0`;
- the shipped `cartpole_dcoach` config as it is (CartPole-v0, 50 training episodes with 9
  evaluation episodes each, then 3000 test episodes, which run in batches too).

Each run is a fresh `iil-teach` process; its CPU time (user + system, all its threads) is
`getrusage(RUSAGE_CHILDREN)`'s, not wall time, which the other processes of a shared machine
move several-fold. The serial path is the same binary with the hidden flag `--serial-eval`
(each evaluation's and the test phase's episodes one after another, as before the batches);
`--baseline BIN` adds another binary run as it is (e.g. a build of the commit before; a line
on stderr says if its log differs). Rounds alternate the paths; each path's figure is its best round. Every round
checks that the batched and the serial run wrote the same log, byte for byte (each run in a
directory of its own with the same relative log path, which the log's config record holds).

    python benchmarks/runs_per_cpu.py [--bin target/release/iil-teach] [--rounds 3]
                                      [--baseline BIN] [--only CartPole-v0 ...]
"""

from __future__ import annotations

import argparse
import pathlib
import resource
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]

#: The workloads: env id (or shipped config) → the arguments of `iil-teach run`.
WORKLOADS = {
    "CartPole-v0": ["--env", "CartPole-v0", "--test-episodes", "0"],
    "CartPole-v1": ["--env", "CartPole-v1", "--test-episodes", "0"],
    "LunarLander-v3": ["--config", "lander_dcoach", "--episodes", "40", "--test-episodes", "0"],
    "LunarLanderContinuous-v3": ["--config", "lander_cont_dcoach", "--episodes", "40",
                                 "--test-episodes", "0"],
    "cartpole_dcoach": ["--config", "cartpole_dcoach"],
}


def children_cpu() -> float:
    """CPU seconds (user + system) of the waited-for children so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed_run(binary: str, args: list[str], workdir: pathlib.Path) -> tuple[float, bytes]:
    """One run in `workdir`: its CPU seconds and its log's bytes."""
    workdir.mkdir(parents=True)
    before = children_cpu()
    subprocess.run([binary, "run", *args, "--out", "runs", "--name", "bench"], cwd=workdir,
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    cpu = children_cpu() - before
    return cpu, (workdir / "runs" / "bench.mcap").read_bytes()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", default=str(ROOT / "target" / "release" / "iil-teach"))
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--baseline", help="another iil-teach binary, run serially as it is")
    parser.add_argument("--only", nargs="*", choices=list(WORKLOADS), default=list(WORKLOADS))
    args = parser.parse_args()
    paths = {"batched": (args.bin, []), "serial": (args.bin, ["--serial-eval"])}
    if args.baseline:
        paths["baseline"] = (args.baseline, [])
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for env in args.only:
            best: dict[str, float] = {}
            for r in range(args.rounds):
                logs = {}
                for name, (binary, extra) in paths.items():
                    cpu, logs[name] = timed_run(binary, WORKLOADS[env] + extra,
                                                pathlib.Path(tmp, env, str(r), name))
                    best[name] = min(best.get(name, cpu), cpu)
                    print(f"{env} round {r + 1}: {name} {cpu:.3f} s of CPU", file=sys.stderr)
                if logs["batched"] != logs["serial"]:
                    sys.exit(f"{env}: the batched and the serial run wrote different logs")
                if "baseline" in logs and logs["baseline"] != logs["batched"]:
                    print(f"{env}: the baseline wrote another log", file=sys.stderr)
            rows.append((env, best))
    names = list(paths)
    print("| run | " + " | ".join(f"{n} s of CPU (runs/s)" for n in names)
          + " | batched ÷ serial |" + (" batched ÷ baseline |" if args.baseline else ""))
    print("|---" * (len(names) + 2 + bool(args.baseline)) + "|")
    for env, best in rows:
        cells = [f"{best[n]:.3f} ({1 / best[n]:.2f})" for n in names]
        ratios = [best["serial"] / best["batched"]]
        if args.baseline:
            ratios.append(best["baseline"] / best["batched"])
        print(f"| {env} | " + " | ".join(cells) + " | "
              + " | ".join(f"{x:.2f}×" for x in ratios) + " |")


if __name__ == "__main__":
    main()
