"""`python -m iil.report RUNS... -o DIR`: the report of the runs' MCAP logs, and of RL
baselines' JSON lines (`python -m iil.baselines --out F.jsonl`) beside them; a directory stands
for every `*.mcap` and `*.jsonl` under it (a sweep's output directory: its runs)."""

from __future__ import annotations

import argparse
import pathlib
import sys
import warnings
from concurrent.futures.process import BrokenProcessPool

from iil.log import LogError, TruncatedLogWarning
from iil.report import write
from iil.report.runs import default_jobs
from iil.sweep.table import TABLE_FILE


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m iil.report", description=__doc__)
    parser.add_argument("runs", nargs="+", type=pathlib.Path,
                        help="MCAP logs, iil.baselines .jsonl files, or directories "
                             "holding them")
    parser.add_argument("-o", "--out", type=pathlib.Path, required=True,
                        help="the report's directory (created)")
    parser.add_argument("--smooth", type=int, default=5,
                        help="episodes of the trailing mean of the smoothed curves (default 5)")
    parser.add_argument("-j", "--jobs", type=int, default=None,
                        help="processes reading the logs at once (default: one per CPU, "
                             f"here {default_jobs()})")
    args = parser.parse_args(argv)
    if args.smooth < 1:
        parser.error(f"--smooth must be >= 1, got {args.smooth}")
    if args.jobs is not None and args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    paths = [p for arg in args.runs for p in _logs(arg)]
    if not paths:
        parser.error(f"no .mcap or .jsonl files in {[str(p) for p in args.runs]}")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", TruncatedLogWarning)
        try:
            report = write(paths, args.out, smooth=args.smooth, jobs=args.jobs,
                           on_loaded=_progress)
        except (OSError, LogError, ValueError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 1
        except BrokenProcessPool as e:
            print(f"error: a process reading the logs died (out of memory? try --jobs 1): {e}",
                  file=sys.stderr)
            return 1
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    taught = sum(len(g.runs) for g in report.groups)
    rl = f" and {len(report.baselines)} RL baseline runs" if report.baselines else ""
    print(f"{taught} runs in {len(report.groups)} groups{rl}: {report.readme}, "
          f"{len(report.figures)} figures")
    return 0


def _progress(done: int, total: int) -> None:
    """`read 12/51 logs` on stderr, on one line rewritten in a terminal, else every tenth."""
    line = f"read {done}/{total} logs"
    if sys.stderr.isatty():
        print(f"\r{line}", end="\n" if done == total else "", file=sys.stderr, flush=True)
    elif done == total or done % max(1, total // 10) == 0:
        print(line, file=sys.stderr, flush=True)


def _logs(arg: pathlib.Path) -> list[pathlib.Path]:
    """The logs of a file or directory; a sweep's table is not one (its runs are), nor is a
    file under a hidden directory (a sweep's scratch space)."""
    if arg.is_dir():
        found = [*arg.rglob("*.mcap"), *arg.rglob("*.jsonl")]
        return sorted(p for p in found if p.name != TABLE_FILE
                      and not any(part.startswith(".") for part in p.relative_to(arg).parts))
    return [arg]


if __name__ == "__main__":
    sys.exit(main())
