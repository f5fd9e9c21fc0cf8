"""`python -m iil.sweep SWEEP.toml [--address ADDR] [--out DIR] [--shared]`: every point of a sweep file
(docs/sweeps.md) as a Ray task; the logs and summaries in DIR, a JSON line per group in
DIR/sweep.jsonl and the table on stdout. Without --address Ray runs on this machine with a
worker per CPU; a second invocation runs only what is not complete."""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

from iil.sweep import spec, table
from iil.sweep.engine import run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m iil.sweep", description=__doc__)
    parser.add_argument("sweep", type=pathlib.Path, help="the sweep file (TOML)")
    parser.add_argument("--address", default=None,
                        help="a Ray cluster to join, e.g. 10.0.0.1:6379 or auto (default: "
                             "start Ray on this machine)")
    parser.add_argument("--out", type=pathlib.Path, default=None,
                        help="the output directory (default sweeps/<sweep file's stem>)")
    parser.add_argument("--shared", action="store_true",
                        help="the output directory is the same path on every node (a shared "
                             "file system): the nodes write the logs there and send back only "
                             "the summaries (default: logs travel back to the driver as bytes)")
    parser.add_argument("--list", action="store_true",
                        help="print the points (name and axis values) and run nothing")
    args = parser.parse_args(argv)
    try:
        sweep = spec.load(args.sweep)
    except spec.SweepError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.list:
        for point in sweep.points:
            print(point.name, json.dumps(point.axes))
        return 0
    out = args.out or pathlib.Path("sweeps") / args.sweep.stem
    try:
        outcomes = run(sweep.points, out, args.address, shared=args.shared)
    except spec.SweepError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    rows = table.rows(outcomes)
    path = table.write(out, rows)
    print(table.format_rows(rows))
    failed = [o for o in outcomes if o.error is not None]
    ran = sum(o.ran for o in outcomes)
    print(f"\n{len(outcomes)} points: {ran} ran now, {len(outcomes) - ran - len(failed)} were "
          f"complete, {len(failed)} failed; {path}", file=sys.stderr)
    for o in failed:
        print(f"failed: {o.point.name}: {o.error}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
