"""A sweep's points as Ray tasks, one run per task, and their files in the output directory.

Each taught run writes its MCAP log on the node that runs it, in a temporary directory, and
the task returns the log's bytes with the run's summary: the driver writes both into the
output directory. Logs travel back as bytes so that a cluster needs no shared file system
(the nodes' disks and the driver's are all it uses), at the price of every log passing
through the driver; ``docs/sweeps.md`` says where that stops scaling. Where the output
directory is a path that every node sees (``shared``: a cluster file system), the nodes write
the logs there themselves and only the summaries travel.

A baseline point (stable-baselines3) returns the JSON lines ``python -m iil.baselines`` writes
of its seed, which land as ``<out>/<name>.jsonl``; ``python -m iil.report`` reads both kinds.

A point is complete when ``<out>/<name>.json`` exists: it is written, by rename, after the
log, so a crash never leaves a complete-looking run. A second invocation runs only the
points that are not complete (a point whose file holds another config is an error: the
sweep file changed under the same output directory). A task whose worker or node dies is
retried by Ray (``RETRIES`` times); a run that fails for its config fails once, with its
error, and the others go on.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import logging
import os
import pathlib
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from typing import IO, Any

from iil import _iil
from iil.baselines.__main__ import DEFAULT_EVAL_EPISODES, DEFAULT_MAX_STEPS, evaluation_line
from iil.sweep.spec import BASELINES, Point, SweepError

#: How often Ray re-runs a task whose worker process or node died.
RETRIES = 3
#: Tasks submitted and not yet collected, per CPU of the cluster.
IN_FLIGHT_PER_CPU = 2
#: The fields of a baseline point's ``baselines`` table, with their defaults
#: (``python -m iil.baselines``' options).
BASELINE_FIELDS = {"algo": None, "env": None, "max_steps": DEFAULT_MAX_STEPS,
                   "eval_episodes": DEFAULT_EVAL_EPISODES}


@dataclass(frozen=True)
class Outcome:
    """What became of one point."""

    point: Point
    #: The run's summary (a taught run's ``RunSummary`` fields; a baseline's result), or None.
    result: dict[str, Any] | None
    #: Why the run failed, or None.
    error: str | None = None
    #: Whether this invocation ran it (False: complete from an earlier invocation).
    ran: bool = False


def teach(config: dict[str, Any], name: str, scratch: str,
          shared: str | None) -> tuple[str, bytes | None]:
    """Runs a taught point on this node: its summary (JSON) and its log's bytes. The log is
    written in ``<the node's temporary directory>/<scratch>/<name>/``, a path that depends on
    the sweep and the point alone, since the log records it: the same sweep gives the same
    logs, byte for byte, wherever its points run. With ``shared``, the output directory as
    every node sees it, the log is written in ``<shared>/.scratch/<name>/`` and moved into
    place by this node, and only the summary travels back (no bytes: None)."""
    root = pathlib.Path(shared, ".scratch") if shared else pathlib.Path(tempfile.gettempdir(),
                                                                          scratch)
    tmp = root / name
    shutil.rmtree(tmp, ignore_errors=True)  # what a killed attempt left
    try:
        run_config = _iil.RunConfig(None, {**config, "out_dir": str(tmp), "name": name})
        summary = _iil.Session(run_config, None, True).run()
        log = pathlib.Path(json.loads(summary)["log_path"])
        if shared is None:
            return summary, log.read_bytes()
        os.replace(log, pathlib.Path(shared, f"{name}.mcap"))
        return summary, None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def scratch_name(out: pathlib.Path) -> str:
    """The name of the nodes' scratch directory for the sweep whose output is ``out``."""
    return "iil-sweep-" + hashlib.sha256(str(out.resolve()).encode()).hexdigest()[:12]


def baseline(config: dict[str, Any]) -> str:
    """Runs an RL baseline point on this node (stable-baselines3): the JSON lines that
    ``python -m iil.baselines`` writes of one seed (its evaluations, then its ``run``)."""
    try:
        from iil.baselines.train import run
    except ImportError as e:
        raise RuntimeError(f"{e}; install the extra on every node: "
                           "pip install './crates/iil-py[baselines]'") from e
    b = {**BASELINE_FIELDS, **config[BASELINES]}
    seed = int(config.get("seed", 0))
    lines: list[dict[str, Any]] = []
    result = run(b["algo"], b["env"], seed, b["max_steps"], b["eval_episodes"],
                 lambda e: lines.append(evaluation_line(b["algo"], b["env"], seed, e)))
    lines.append({"run": result.as_dict()})
    return "".join(json.dumps(line) + "\n" for line in lines)


def _task(config: dict[str, Any], name: str, is_baseline: bool, scratch: str,
          shared: str | None) -> tuple[str, Any]:
    """A point's Ray task: the id of the node that ran it, and what the point returns."""
    import ray

    node = ray.get_runtime_context().get_node_id()
    return node, baseline(config) if is_baseline else teach(config, name, scratch, shared)


def check(point: Point) -> str | None:
    """Why ``point`` cannot run, checked on the driver before any task starts; None if it can."""
    if point.is_baseline:
        return _check_baseline(point.config)
    try:
        _iil.RunConfig(None, point.config).resolve()
    except ValueError as e:
        return str(e)
    return None


def _check_baseline(config: dict[str, Any]) -> str | None:
    from iil.baselines.hyperparameters import ALGORITHMS

    table = config[BASELINES]
    if not isinstance(table, dict):
        return f"`{BASELINES}` = {table!r} is not a table"
    unknown = set(table) - set(BASELINE_FIELDS) or set(config) - {BASELINES, "seed"}
    if unknown:
        return (f"unknown key(s) {sorted(unknown)} of a baseline point; it takes seed and "
                f"{BASELINES}.{{{', '.join(BASELINE_FIELDS)}}}")
    b = {**BASELINE_FIELDS, **table}
    if b["algo"] not in ALGORITHMS:
        return f"`{BASELINES}.algo` = {b['algo']!r} is not one of {list(ALGORITHMS)}"
    if b["env"] not in _iil.ids():
        return f"`{BASELINES}.env` = {b['env']!r} is not one of {_iil.ids()}"
    for key in ("max_steps", "eval_episodes"):
        if not isinstance(b[key], int) or b[key] < 1:
            return f"`{BASELINES}.{key}` = {b[key]!r} is not a positive integer"
    return None


def completed(out: pathlib.Path, point: Point) -> dict[str, Any] | None:
    """The result of ``point`` from an earlier invocation, or None if it is not complete."""
    path = out / f"{point.name}.json"
    if not path.exists():
        return None
    stored = json.loads(path.read_text())
    if stored.get("config") != point.config:
        raise SweepError(f"{path} holds a run of another config than the sweep's point "
                         f"{point.name}: the sweep changed; give another --out")
    result: dict[str, Any] = stored["result"]
    return result


def store(out: pathlib.Path, point: Point, result: dict[str, Any], log: bytes | None,
          suffix: str, node: str) -> dict[str, Any]:
    """Writes a finished point's files: its log (``.mcap``; a baseline's JSON lines,
    ``.jsonl``; None: the node wrote it into ``out``), then its JSON (the mark of a complete
    run, with the id of the Ray node that ran it), each by rename so that neither is ever half
    written; the result as stored (with its log's path)."""
    path = out / f"{point.name}{suffix}"
    if log is not None:
        _write_atomically(path, log)
    elif not path.exists():
        raise SweepError(f"{path} is missing although its node wrote it: with --shared the "
                         "output directory must be the same path on every node")
    result = {**result, "log_path": str(path)}
    record = {"name": point.name, "axes": point.axes, "config": point.config, "node": node,
              "result": result}
    _write_atomically(out / f"{point.name}.json", json.dumps(record, indent=1).encode())
    return result


def _write_atomically(path: pathlib.Path, data: bytes) -> None:
    part = path.with_name(f".{path.name}.part")
    with open(part, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(part, path)


def run(points: Sequence[Point], out: pathlib.Path, address: str | None = None,
        progress: IO[str] = sys.stderr, shared: bool = False) -> list[Outcome]:
    """Runs every point of ``points`` that is not complete in ``out``, on the Ray cluster at
    ``address`` (None: a local one, a worker per CPU); the outcome of every point, in order.
    ``shared``: ``out`` is a path every node sees, where the nodes write the logs."""
    out.mkdir(parents=True, exist_ok=True)
    outcomes: dict[str, Outcome] = {}
    todo = []
    for point in points:
        result = completed(out, point)
        problem = None if result is not None else check(point)
        if result is not None:
            outcomes[point.name] = Outcome(point, result)
        elif problem is not None:
            outcomes[point.name] = Outcome(point, None, problem)
        else:
            todo.append(point)
    report = _Progress(len(todo), progress)
    report.start(outcomes.values())
    if todo:
        for outcome in _run_on_ray(todo, out, address, shared, report.finished):
            outcomes[outcome.point.name] = outcome
        if shared:
            with contextlib.suppress(OSError):  # left when a node died mid-run
                (out / ".scratch").rmdir()
    return [outcomes[p.name] for p in points]


def _run_on_ray(points: list[Point], out: pathlib.Path, address: str | None, shared: bool,
                finished: Callable[[Outcome], None]) -> list[Outcome]:
    import ray

    started = not ray.is_initialized()
    if started:
        # "local" starts Ray here even where another instance runs (None would join it).
        ray.init(address=address or "local", num_cpus=None if address else os.cpu_count(),
                 include_dashboard=False, log_to_driver=False, logging_level=logging.WARNING)
    try:
        # SPREAD: the runs are independent and CPU-bound, so a cluster's nodes share them from
        # the start instead of filling the driver's node first.
        task = ray.remote(num_cpus=1, max_retries=RETRIES, scheduling_strategy="SPREAD")(_task)
        queue, scratch = iter(points), scratch_name(out)
        shared_dir = str(out.resolve()) if shared else None
        pending: dict[Any, Point] = {}

        def submit() -> None:
            # A few tasks per CPU of the cluster (as it is now) in flight, not the whole sweep:
            # the driver's and the scheduler's memory stay bounded however many points.
            window = IN_FLIGHT_PER_CPU * max(1, int(ray.cluster_resources().get("CPU", 1)))
            for p in itertools.islice(queue, max(0, window - len(pending))):
                pending[task.remote(p.config, p.name, p.is_baseline, scratch, shared_dir)] = p

        submit()
        outcomes = []
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            point = pending.pop(ready[0])
            outcome = _collect(ray, ready[0], point, out)
            outcomes.append(outcome)
            finished(outcome)
            submit()
        return outcomes
    finally:
        if started:
            ray.shutdown()


def _collect(ray: Any, ref: Any, point: Point, out: pathlib.Path) -> Outcome:
    try:
        value = ray.get(ref)
    except ray.exceptions.RayTaskError as e:
        # The run's own exception (a bad config the driver could not see, a failed env): the
        # message without Ray's traceback of the worker.
        return Outcome(point, None, str(e.cause) if e.cause is not None else str(e), ran=True)
    except ray.exceptions.RayError as e:
        return Outcome(point, None, f"{type(e).__name__}: {e}", ran=True)
    node, value = value
    try:
        if point.is_baseline:
            lines = value.splitlines()
            stored = store(out, point, json.loads(lines[-1])["run"], value.encode(), ".jsonl",
                           node)
        else:
            text, log = value
            stored = store(out, point, json.loads(text), log, ".mcap", node)
    except SweepError as e:
        return Outcome(point, None, str(e), ran=True)
    return Outcome(point, stored, ran=True)


class _Progress:
    """A line per finished run: done / failed / left, and the time left at this pace."""

    def __init__(self, total: int, stream: IO[str]) -> None:
        self.total, self.stream = total, stream
        self.done = self.failed = 0
        self.begun = time.monotonic()

    def start(self, known: Collection[Outcome]) -> None:
        refused = [o for o in known if o.error is not None]
        for o in refused:
            self._say(f"refused: {o.point.name}: {o.error}")
        complete = sum(o.error is None for o in known)
        self._say(f"{self.total} to run, {complete} complete already, {len(refused)} refused")

    def finished(self, outcome: Outcome) -> None:
        if outcome.error is None:
            self.done += 1
        else:
            self.failed += 1
        n = self.done + self.failed
        left = self.total - n
        eta = (time.monotonic() - self.begun) / n * left
        what = "failed: " + outcome.error.splitlines()[0] if outcome.error else "done"
        self._say(f"[{n}/{self.total}] done {self.done}, failed {self.failed}, left {left}, "
                  f"ETA {_duration(eta)}  {outcome.point.name} {what}")

    def _say(self, line: str) -> None:
        print(line, file=self.stream, flush=True)


def _duration(seconds: float) -> str:
    minutes, s = divmod(int(round(seconds)), 60)
    hours, m = divmod(minutes, 60)
    return f"{hours}h{m:02d}m" if hours else f"{m}m{s:02d}s"
