"""A sweep file: a base run config and blocks of axes, expanded into points (one run each).

A key of a block is a run config's key, nested as in the config's TOML or dotted
(``teacher.person.error_rate``); ``config`` picks the config file or shipped config the point
starts from, ``baselines`` makes the point an RL baseline instead of a taught run. In a
``[[grid]]`` block a list is an axis and the block's points are every combination of its
axes; a table ``{range = [start, stop]}`` (``step`` optional, stop excluded) is an axis of
integers; any other value is fixed for the block's points. A ``[[random]]`` block draws
``draws`` points (numpy's ``default_rng(rng_seed)``), each value of a table
``{uniform = [lo, hi]}``, ``{log_uniform = [lo, hi]}`` or ``{integers = [lo, hi]}`` (both
ends included) drawn once per draw, and crosses each draw with the block's lists (``seed =
[0, 1, 2]``: every draw at three seeds). The sweep is the blocks' points in order; a point's
name (its log's) says its config and the values that vary, and ends in ``-s<seed>``.
"""

from __future__ import annotations

import copy
import itertools
import math
import os
import pathlib
import re
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from iil.teach import make_config

#: The key that picks the config file (or shipped config) a point starts from.
CONFIG = "config"
#: The key whose table makes a point an RL baseline (``iil.baselines``: algo, env, max_steps,
#: eval_episodes) instead of a taught run.
BASELINES = "baselines"
#: Per-axis tables of a block.
RANGE, DRAWS = "range", ("uniform", "log_uniform", "integers")


class SweepError(ValueError):
    """A sweep file that cannot be expanded: the message names the key and value."""


@dataclass(frozen=True)
class Point:
    """One run of a sweep."""

    #: The run's name: its files are ``<out>/<name>.mcap`` and ``<out>/<name>.json``.
    name: str
    #: The values of the keys the sweep varies (dotted key → value), in the sweep's key order.
    axes: dict[str, Any]
    #: The run's config: a run config's keys (the file's, the base's, the point's) or, for a
    #: baseline, ``{"baselines": {...}, "seed": n}``.
    config: dict[str, Any] = field(repr=False)

    @property
    def is_baseline(self) -> bool:
        """Whether the point is an RL baseline (``iil.baselines``) rather than a taught run."""
        return BASELINES in self.config

    @property
    def seed(self) -> int:
        """The run's seed."""
        return int(self.config.get("seed", 0))

    @property
    def group(self) -> tuple[tuple[str, Any], ...]:
        """The axes' values other than the seed: the runs of one group differ only in it."""
        return tuple((k, _hashable(v)) for k, v in self.axes.items() if k != "seed")


@dataclass(frozen=True)
class Sweep:
    """A sweep file, expanded."""

    path: pathlib.Path
    points: list[Point]


def load(path: str | os.PathLike[str]) -> Sweep:
    """The sweep of the TOML file at ``path``."""
    path = pathlib.Path(path)
    try:
        text = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise SweepError(f"{path}: {e}") from e
    unknown = set(text) - {"base", "grid", "random"}
    if unknown:
        raise SweepError(f"{path}: unknown table(s) {sorted(unknown)}; a sweep has [base], "
                         "[[grid]] and [[random]]")
    base = _flatten(text.get("base", {}))
    axes = [k for k, v in base.items() if isinstance(v, Mapping) and _is_axis_table(v)]
    if axes:
        raise SweepError(f"{path}: [base] `{axes[0]}` = {base[axes[0]]}: axes belong in a "
                         "[[grid]] or [[random]] block")
    blocks = [(b, "grid", i) for i, b in enumerate(text.get("grid", []))]
    blocks += [(b, "random", i) for i, b in enumerate(text.get("random", []))]
    if not blocks:
        blocks = [({}, "grid", 0)]
    assignments = [a for block, kind, i in blocks for a in _expand(block, kind, f"{kind}[{i}]")]
    varied = _varied_keys(base, assignments)
    points = [_point(base, assignment, varied, path.parent) for assignment in assignments]
    names = [p.name for p in points]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise SweepError(f"{path}: points with the same name (the same values twice?): "
                         f"{duplicates[:5]}")
    return Sweep(path, points)


def _flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``table``'s leaves by dotted key: values that are not tables, and axis tables
    (``range``, ``uniform``, ...)."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping) and not _is_axis_table(value):
            nested = _flatten(value, dotted + ".")
            if not nested:
                out[dotted] = {}
            out.update(nested)
        else:
            out[dotted] = value
    return out


def _is_axis_table(value: Mapping[str, Any]) -> bool:
    return len(value) >= 1 and next(iter(value)) in (RANGE, *DRAWS)


def _expand(block: Mapping[str, Any], kind: str, where: str) -> Iterator[dict[str, Any]]:
    """The assignments (dotted key → value) of one block."""
    block = dict(block)
    draws, rng_seed = 1, 0
    if kind == "random":
        draws = block.pop("draws", None)
        rng_seed = block.pop("rng_seed", 0)
        if not isinstance(draws, int) or draws < 1:
            raise SweepError(f"{where}: `draws` = {draws!r} is not a positive integer")
    leaves = _flatten(block)
    fixed: dict[str, Any] = {}
    axes: dict[str, list[Any]] = {}
    drawn: dict[str, tuple[str, float, float]] = {}
    for key, value in leaves.items():
        if isinstance(value, list):
            if not value:
                raise SweepError(f"{where}: `{key}` is an empty list: an axis needs values")
            axes[key] = value
        elif isinstance(value, Mapping) and _is_axis_table(value):
            if RANGE in value:
                axes[key] = _range(key, value, where)
            elif kind == "random":
                drawn[key] = _draw_spec(key, value, where)
            else:
                raise SweepError(f"{where}: `{key}` = {value}: draws ({', '.join(DRAWS)}) "
                                 "belong in a [[random]] block")
        else:
            fixed[key] = value
    rng = np.random.default_rng(rng_seed)
    for _ in range(draws):
        values = {key: _draw(rng, *spec) for key, spec in drawn.items()}
        for combination in itertools.product(*axes.values()):
            yield {**fixed, **values, **dict(zip(axes, combination, strict=True))}


def _range(key: str, value: Mapping[str, Any], where: str) -> list[int]:
    bounds, step = value[RANGE], value.get("step", 1)
    extra = set(value) - {RANGE, "step"}
    ok = (isinstance(bounds, list) and len(bounds) == 2
          and all(isinstance(b, int) for b in bounds) and isinstance(step, int) and step != 0)
    if extra or not ok:
        raise SweepError(f"{where}: `{key}` = {value} is not {{range = [start, stop]}} of "
                         "integers (with an optional non-zero integer `step`)")
    values = list(range(bounds[0], bounds[1], step))
    if not values:
        raise SweepError(f"{where}: `{key}` = {value} is an empty range")
    return values


def _draw_spec(key: str, value: Mapping[str, Any], where: str) -> tuple[str, float, float]:
    how, bounds = next(iter(value.items()))
    ok = (len(value) == 1 and isinstance(bounds, list) and len(bounds) == 2
          and all(isinstance(b, int | float) for b in bounds) and bounds[0] <= bounds[1])
    if ok and how == "log_uniform":
        ok = bounds[0] > 0
    if ok and how == "integers":
        ok = all(isinstance(b, int) for b in bounds)
    if not ok:
        raise SweepError(f"{where}: `{key}` = {value} is not one of {{uniform = [lo, hi]}}, "
                         "{log_uniform = [lo, hi]} (0 < lo) or {integers = [lo, hi]} "
                         "with lo <= hi")
    return str(how), bounds[0], bounds[1]


def _draw(rng: np.random.Generator, how: str, lo: float, hi: float) -> float | int:
    if how == "uniform":
        return float(rng.uniform(lo, hi))
    if how == "log_uniform":
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    return int(rng.integers(int(lo), int(hi), endpoint=True))


def _varied_keys(base: Mapping[str, Any], assignments: list[dict[str, Any]]) -> list[str]:
    """The keys whose value differs between points (or from the base), in first-seen order:
    they name the points."""
    keys: list[str] = []
    for assignment in assignments:
        keys += [k for k in assignment if k not in keys]
    varied = []
    for key in keys:
        values = {repr(a.get(key, base.get(key))) for a in assignments}
        if len(values) > 1 or key in (CONFIG, "seed"):
            varied.append(key)
    return varied


def _point(base: dict[str, Any], assignment: dict[str, Any], varied: list[str],
           root: pathlib.Path) -> Point:
    flat = {**base, **assignment}
    axes = {k: flat[k] for k in varied if k in flat}
    if any(k == BASELINES or k.startswith(BASELINES + ".") for k in flat):
        config = _nest({k: v for k, v in flat.items() if k != CONFIG})
        stem = "baselines"
    else:
        source = flat.pop(CONFIG, None)
        config = _run_config(source, flat, root)
        stem = _stem(source)
    return Point(_name(stem, axes, config.get("seed", 0)), axes, config)


def _run_config(source: Any, flat: dict[str, Any], root: pathlib.Path) -> dict[str, Any]:
    """The config file's (or shipped config's, or the defaults') keys with ``flat``'s set
    into them; a relative path is the sweep file's neighbour."""
    if source is not None and not isinstance(source, str):
        raise SweepError(f"`{CONFIG}` = {source!r} is not a config's path or name")
    if source is not None and not os.path.isabs(source) and (root / source).exists():
        source = str(root / source)
    try:
        config: dict[str, Any] = copy.deepcopy(make_config(source).to_dict())
    except ValueError as e:
        raise SweepError(f"`{CONFIG}` = {source!r}: {e}") from e
    for key, value in flat.items():
        _set(config, key, value)
    return config


def _nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    nested: dict[str, Any] = {}
    for key, value in flat.items():
        _set(nested, key, value)
    return nested


def _set(table: dict[str, Any], dotted: str, value: Any) -> None:
    *path, last = dotted.split(".")
    for part in path:
        below = table.get(part)
        if not isinstance(below, dict):
            below = table[part] = {}
        table = below
    table[last] = copy.deepcopy(value)


def _stem(source: str | None) -> str:
    return "default" if source is None else pathlib.Path(source).stem


def _name(stem: str, axes: Mapping[str, Any], seed: Any) -> str:
    """``<config>-<key>=<value>...-s<seed>``; a key is its last part unless two share it."""
    keys = [k for k in axes if k not in (CONFIG, "seed")]
    last = [k.rsplit(".", 1)[-1] for k in keys]
    parts = [f"{short if last.count(short) == 1 else key}={show(axes[key])}"
             for key, short in zip(keys, last, strict=True)]
    name = "-".join([stem, *parts, f"s{seed}"])
    return re.sub(r"[^A-Za-z0-9.=_+-]+", "_", name)


def show(value: Any) -> str:
    """A value as a point's name and the table show it."""
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "x".join(show(v) for v in value)
    return str(value)


def _hashable(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_hashable(v) for v in value)
    if isinstance(value, dict):
        return tuple(sorted((k, _hashable(v)) for k, v in value.items()))
    return value
