"""Reading logs, the columns decoded in Rust against each message's JSON decoded in Python, side
by side in one run:

- `iil.log.read` of one default CartPole-v0 D-COACH log (`iil-teach run --config
  cartpole_dcoach`: 50 training episodes, 9 evaluations each, 3000 test episodes);
- the report's reading of a group of 51 logs made as scenario 2 makes them
  (`scripts/scenario.sh 2`: for each of three agents, the 3000 test episodes of eight
  initial-state intervals, ten from each of eight fixed starts, and 60 training episodes),
  and the whole `python -m iil.report` of it (its figures and replayed strips included).

Each reader runs in a fresh process: its wall time (best of `--rounds`, old and new
alternating) and its peak resident memory, for `read` above what the process held before
the read. "Before" is today's path: the extension's scan, then `json.loads` of every message
and a DataFrame of the decoded records (`iil.log.read` still takes it for `keep_transition`,
here a predicate that keeps every transition; the report as it read its runs before, with
`keep_transition` keeping the test episodes' first transitions).

    python benchmarks/log_read.py [--logs DIR] [--rounds 3] [--report-rounds 1]
                                  [--bin target/release/iil-teach]

The logs (about 1 GB) are written to DIR (default `runs/log_read`) unless they are there.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

ROOT = pathlib.Path(__file__).resolve().parents[1]

#: Scenario 2's agents (scripts/scenario.sh, `weakest` and `IIL_IMPERFECT`) and its tests.
AGENTS = {"oracle": ["--preset", "oracle"], "person": ["--preset", "person"],
          "imperfect": ["--preset", "oracle", "--error-rate", "0.3"]}
RANGES = ["0.05", "0.02", "0.01", "5e-3", "1e-4", "1e-5", "1e-6", "0"]
FIXED = ["0.05", "0.02", "0.01", "5e-3", "-5e-3", "-0.01", "-0.02", "-0.05"]

#: What a fresh process runs: one reader of one log, or the report of a directory.
CHILD = """
import json, pathlib, resource, sys, time
mode, path, out = sys.argv[1:4]
import iil.log, iil.report.runs
def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096
if mode == "read-old":
    read = lambda p: iil.log.read(p, keep_transition=lambda t: True)
elif mode == "read-new":
    read = iil.log.read
else:
    if mode.endswith("-old"):
        # The report's reading as it was: the JSON of every message decoded in Python.
        def load(p):
            start = lambda t: t["phase"] == "test" and t["step"] == 0
            return iil.report.runs.from_log(iil.log.read(p, keep_transition=start))
        iil.report.runs.load = load
    import iil.report.__main__
    begin = time.perf_counter()
    if mode.startswith("load"):
        paths = sorted(pathlib.Path(path).rglob("*.mcap"))
        status = len(iil.report.runs.load_all(paths)) != len(paths)
    else:
        status = iil.report.__main__.main([path, "-o", out])
    print(json.dumps({"seconds": time.perf_counter() - begin, "status": status}))
    sys.exit(0)
before = rss()
begin = time.perf_counter()
log = read(path)
seconds = time.perf_counter() - begin
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps({"seconds": seconds, "peak": peak, "before": before,
                  "rows": len(log.transitions),
                  "frame": int(log.transitions.memory_usage(deep=True).sum())}))
"""


def make_logs(logs: pathlib.Path, binary: str) -> tuple[pathlib.Path, pathlib.Path]:
    """The default CartPole log and the scenario-2 group under `logs`, written if missing."""
    single, group = logs / "default", logs / "scenario2"
    if not any(single.glob("*.mcap")):
        subprocess.run([binary, "run", "--config", "cartpole_dcoach", "--out", str(single)],
                       check=True, stdout=subprocess.DEVNULL)
    commands = []
    for agent, flags in AGENTS.items():
        out = group / agent
        runs = [[f"range-{r}", "--test-episodes", "3000", "--test-env-options",
                 f'{{"init_range": {r}}}'] for r in RANGES]
        runs += [[f"fixed-{v}", "--test-episodes", "10", "--test-env-options",
                  f'{{"initial_state": [{v}, {v}, {v}, {v}]}}'] for v in FIXED]
        runs += [["reinforced", "--test-episodes", "3000", "--episodes", "60"]]
        commands += [[binary, "experiment", "cartpole_dcoach", "--seeds", "1", "--jobs", "1",
                      *flags, *more, "--name", name, "--out", str(out)]
                     for name, *more in runs if not any(out.glob(f"{name}-s*.mcap"))]
    with ThreadPoolExecutor(os.cpu_count()) as pool:
        for done in pool.map(lambda c: subprocess.run(c, stdout=subprocess.DEVNULL), commands):
            done.check_returncode()
    return next(single.glob("*.mcap")), group


def child(mode: str, path: pathlib.Path, out: str = "") -> dict:
    """Runs `mode` in a fresh interpreter: what it reports."""
    proc = subprocess.run([sys.executable, "-c", CHILD, mode, str(path), out],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{mode} failed: {proc.stderr}")
    result: dict = json.loads(proc.stdout.strip().splitlines()[-1])
    if result.get("status", 0) != 0:
        raise RuntimeError(f"{mode} failed: {proc.stderr}")
    return result


def uncompressed_size(path: pathlib.Path) -> int:
    """The bytes of the log's chunks once decompressed (its summary's chunk index)."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return sum(c.uncompressed_size for c in summary.chunk_indexes)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", type=pathlib.Path, default=ROOT / "runs" / "log_read")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--report-rounds", type=int, default=1,
                        help="rounds of the whole report (its figures take most of it)")
    parser.add_argument("--bin", default=str(ROOT / "target" / "release" / "iil-teach"))
    args = parser.parse_args()
    single, group = make_logs(args.logs, args.bin)
    size, raw = single.stat().st_size, uncompressed_size(single)
    print(f"log: {single} ({size / 1e6:.0f} MB, {raw / 1e6:.0f} MB uncompressed)")
    group_size = sum(p.stat().st_size for p in group.rglob("*.mcap"))
    print(f"group: {group} ({len(list(group.rglob('*.mcap')))} logs, {group_size / 1e6:.0f} MB)")
    best: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as out:
        for r in range(args.rounds):
            modes = ["read-old", "read-new", "load-old", "load-new"]
            if r < args.report_rounds:
                modes += ["report-old", "report-new"]
            for mode in modes:
                result = child(mode, single if mode.startswith("read") else group, out)
                print(f"round {r + 1} {mode}: {result['seconds']:.2f} s", flush=True)
                if mode not in best or result["seconds"] < best[mode]["seconds"]:
                    best[mode] = result
    old, new = best["read-old"], best["read-new"]
    print(f"\niil.log.read, {old['rows']} transitions:")
    for label, read in (("before", old), ("now", new)):
        grown = (read["peak"] - read["before"]) / 1e6
        print(f"  {label:6s} {read['seconds']:6.2f} s, peak {read['peak'] / 1e6:.0f} MB "
              f"({grown:.0f} MB over the {read['before'] / 1e6:.0f} MB before it: "
              f"{grown * 1e6 / raw:.2f}× the uncompressed log), "
              f"transitions' frame {read['frame'] / 1e6:.0f} MB (deep)")
    print(f"  {old['seconds'] / new['seconds']:.1f}× as fast")
    for mode, what in (("load", "the report's reading of the group (iil.report.runs.load_all)"),
                       ("report", "python -m iil.report of the group, figures included")):
        old, new = best[f"{mode}-old"], best[f"{mode}-new"]
        print(f"\n{what}: before {old['seconds']:.1f} s, now {new['seconds']:.1f} s, "
              f"{old['seconds'] / new['seconds']:.1f}× as fast")


if __name__ == "__main__":
    main()
