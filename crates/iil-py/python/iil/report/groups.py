"""Runs grouped by configuration: the runs of one group differ only in their seed (and name and
log path). A group is labelled `<env> <algorithm> <teacher> <preset>` (a run taught through the daemon:
`<env> <algorithm> by <client>`), and where two groups share that label, by the configuration keys that tell them apart. Groups that differ only in
how their test phase starts (scenario 2's intervals and fixed states) form one series."""

from __future__ import annotations

import json
import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from iil.report.runs import Run

#: Keys of the resolved configuration that vary between the seeds of one configuration.
PER_RUN_KEYS = ("seed", "name", "log_path")

#: The config's overrides of the teacher preset's person model, whose resolved values are the
#: keys under `person.`: a label names those alone.
PERSON_OVERRIDES = "teacher.person."

#: Keys (and key prefixes) of the flattened configuration that say how, and how often, the test
#: phase starts: the groups of one series differ only in them.
START_CONDITION_KEYS = ("env_options", "test_env_options", "test_episodes")


@dataclass(frozen=True)
class Group:
    """Runs of one configuration, ordered by seed."""

    label: str
    runs: list[Run]
    #: The label without the start-condition keys: the series the group's test phase is one
    #: condition of.
    series: str

    @property
    def env(self) -> str:
        """The env id."""
        return str(self.runs[0].config.get("env", "?"))

    @property
    def algorithm(self) -> str:
        """The algorithm's name."""
        return str(self.runs[0].config.get("algorithm", {}).get("name", "?"))

    @property
    def slug(self) -> str:
        """The label as a file name."""
        return re.sub(r"[^A-Za-z0-9.=_-]+", "_", self.label).strip("_")


def group_runs(runs: Iterable[Run]) -> list[Group]:
    """`runs` grouped by configuration, groups ordered by label."""
    by_config: dict[str, list[Run]] = {}
    for run in runs:
        by_config.setdefault(_shared_config(run), []).append(run)
    configs = {key: _flatten(json.loads(key)["config"]) for key in by_config}
    bases = {key: base_label(runs[0].config, runs[0].client) for key, runs in by_config.items()}
    trained = {key: {k: v for k, v in c.items() if not _is_start_condition(k)}
               for key, c in configs.items()}
    groups = []
    for key, members in by_config.items():
        twins = [k for k in by_config if bases[k] == bases[key] and k != key]
        label = bases[key] + _difference(configs[key], [configs[k] for k in twins])
        series = bases[key] + _difference(trained[key], [trained[k] for k in twins])
        groups.append(Group(label, sorted(members, key=lambda r: (r.seed, r.name)), series))
    return sorted(groups, key=lambda g: g.label)


def _is_start_condition(key: str) -> bool:
    return any(key == k or key.startswith(k + ".") for k in START_CONDITION_KEYS)


def base_label(config: dict[str, Any], client: str | None = None) -> str:
    """`<env> <algorithm> <teacher> <preset>` of a resolved configuration; for a run taught
    through the daemon by `client`, `<env> <algorithm> by <client>` (the config's teacher did
    not teach it)."""
    algorithm = config.get("algorithm", {}).get("name", "?")
    if client is not None:
        return f"{config.get('env', '?')} {algorithm} by {client}"
    teacher = config.get("teacher_kind", "?")
    preset = config.get("teacher", {}).get("preset", "?")
    return f"{config.get('env', '?')} {algorithm} {teacher} {preset}"


def _shared_config(run: Run) -> str:
    """What the seeds of one group share: the configuration but its per-run keys, and the
    client that taught."""
    config = {k: v for k, v in run.config.items() if k not in PER_RUN_KEYS}
    return json.dumps({"config": config, "client": run.client}, sort_keys=True)


def _difference(mine: dict[str, str], others: list[dict[str, str]]) -> str:
    """` key=value ...` for the keys `mine` sets differently from any of `others` (a key
    only another sets is that one's to name, so the defaults keep the plain label)."""
    keys = {k for other in others for k in mine if mine[k] != other.get(k)}
    keys -= {k for k in keys
             if k.startswith(PERSON_OVERRIDES) and "person." + k[len(PERSON_OVERRIDES):] in keys}
    return "".join(f" {k}={mine[k]}" for k in sorted(keys))


def _flatten(value: Any, prefix: str = "") -> dict[str, str]:
    """A nested JSON value as `a.b.c` → JSON text of the leaf (an empty object has none)."""
    if isinstance(value, dict):
        out: dict[str, str] = {}
        for k, v in value.items():
            out.update(_flatten(v, f"{prefix}{k}."))
        return out
    return {prefix.rstrip("."): _leaf(value)}


def _leaf(value: Any) -> str:
    """JSON text of a leaf, but a float that is exactly an f32 (the Rust configs' f32 fields)
    in the shortest digits naming that f32: 0.01, not 0.009999999776482582."""
    if isinstance(value, list):
        return "[" + ",".join(_leaf(v) for v in value) + "]"
    if isinstance(value, float) and float(np.float32(value)) == value:
        return str(np.float32(value))
    return json.dumps(value, separators=(",", ":"))
