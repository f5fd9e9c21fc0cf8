"""One run's MCAP log as pandas DataFrames (`read`) and its weights as numpy arrays
(`weights`)."""

from __future__ import annotations

import json
import os
import pathlib
from collections.abc import Callable, Collection
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd

from iil.log import safetensors, tables
from iil.log.scan import MAGIC, Attachment, LogError, attachments, scan, scan_tables

#: The metadata record holding the run's configuration.
CONFIG_METADATA = "iil.config"

#: The metadata record naming the client that taught a run through the daemon.
CLIENT_METADATA = "iil.client"
#: The media type of weights attachments.
SAFETENSORS = "application/x-safetensors"


@dataclass(frozen=True)
class Log:
    """A run's log: its configuration and one DataFrame per channel (`iil.log.tables`)."""

    path: pathlib.Path
    #: False for a file without footer (a writer that died), read up to its last complete
    #: record; `stopped` then says where the read ended.
    complete: bool
    stopped: str | None
    #: The damaged records the read skipped (kind, byte range, why); the rest is all read.
    damaged: list[str]
    #: The writer (`iil-teach <version>`).
    library: str
    #: The `iil.config` record: the run's name, seed, crate version and resolved
    #: configuration (`env`, `algorithm`, `teacher`, `episodes`, ...).
    run: str
    seed: int
    crate_version: str
    config: dict[str, Any]
    #: Who taught through the daemon (the `iil.client` record's `hello.client`, "unnamed" for
    #: a client that gave none); None for a run taught in-process by its config's teacher.
    client: str | None
    transitions: pd.DataFrame
    feedback: pd.DataFrame
    episodes: pd.DataFrame
    evaluations: pd.DataFrame
    images: pd.DataFrame
    attachments: list[Attachment]
    #: Each channel's JSON schema (as stored in the file) by schema name.
    schemas: dict[str, dict[str, Any]]

    def weights(self, name: str | None = None) -> dict[str, npt.NDArray[np.generic]]:
        """The tensors of the safetensors attachment `name` (default: the last one)."""
        return weights(_pick(self.attachments, name, self.path))


#: The DataFrames of a `Log` by attribute, and the channel each holds.
TABLES = {
    "transitions": tables.TRANSITION,
    "feedback": tables.FEEDBACK,
    "episodes": tables.EPISODE,
    "evaluations": tables.EVALUATION,
    "images": tables.CAMERA,
}


def read(
    path: str | os.PathLike[str],
    *,
    linear: bool = False,
    only: Collection[str] | None = None,
    episode_starts: bool = False,
    keep_transition: Callable[[dict[str, Any]], bool] | None = None,
) -> Log:
    """The log at `path`.

    The file is read front to back up to its last complete record by the extension's scan
    (`iil.log.scan`), which decodes the messages into columns as it goes; a file without
    footer issues a `TruncatedLogWarning`, one with damaged records (skipped, the rest read)
    a `DamagedLogWarning`. `only` names the DataFrames to fill (of "transitions", "feedback",
    "episodes", "evaluations", "images"; the others are empty and their messages not
    decoded), `episode_starts` keeps only each episode's first transition (step 0; the
    others are read no further than their step), e.g. `only={"episodes", "transitions"},
    episode_starts=True` for the episodes and the state each began in.

    `linear` reads with the `mcap` package's `StreamReader` instead and decodes each message's
    JSON here (slower, an independent reader of the same records and frames).
    `keep_transition` keeps only the transitions whose JSON record (`docs/mcap.md`) it
    accepts; it needs each message's JSON decoded here too (the extension's scan, then
    `json.loads`), about ten times slower (docs/performance.md, "Reading logs").
    """
    selected = _selected(only)
    if linear or keep_transition is not None:
        contents = scan(path, linear=linear)

        def keep(t: dict[str, Any]) -> bool:
            return ((not episode_starts or t["step"] == 0)
                    and (keep_transition is None or keep_transition(t)))

        filtered = keep if episode_starts or keep_transition is not None else None
        frames = {name: tables.frame(contents.messages if name in selected else [], topic,
                                     filtered if name == "transitions" else None)
                  for name, topic in TABLES.items()}
    else:
        contents, columns = scan_tables(path, [TABLES[name] for name in selected],
                                        episode_starts)
        frames = {name: tables.from_columns(columns.get(topic, {}), topic)
                  for name, topic in TABLES.items()}
    record = contents.metadata.get(CONFIG_METADATA)
    if record is None:
        raise LogError(f"{os.fspath(path)} has no {CONFIG_METADATA} metadata record "
                       f"(records: {sorted(contents.metadata)})")
    try:
        config = json.loads(record["config"])
        seed = int(record["seed"])
        run, crate_version = record["run"], record["crate_version"]
    except (KeyError, ValueError) as e:
        raise LogError(f"{os.fspath(path)}: bad {CONFIG_METADATA} record {record}: {e}") from e
    return Log(
        path=pathlib.Path(path),
        complete=contents.complete,
        stopped=contents.stopped,
        damaged=contents.damaged,
        library=contents.library,
        run=run,
        seed=seed,
        crate_version=crate_version,
        config=config,
        client=_client(contents.metadata.get(CLIENT_METADATA)),
        attachments=contents.attachments,
        schemas={name: json.loads(data) for name, data in contents.schemas.items()},
        **frames,
    )


def _selected(only: Collection[str] | None) -> list[str]:
    """The DataFrames `only` names (all by default), checked."""
    if only is None:
        return list(TABLES)
    if isinstance(only, str) or not set(only) <= TABLES.keys():
        raise ValueError(f"only must name some of {list(TABLES)}, got {only!r}")
    return [name for name in TABLES if name in only]


def _client(record: dict[str, str] | None) -> str | None:
    """The client an `iil.client` record names (None: no record, an in-process run)."""
    if record is None:
        return None
    return record.get("client") or "unnamed"


def weights(
    source: str | os.PathLike[str] | bytes | Attachment, name: str | None = None
) -> dict[str, npt.NDArray[np.generic]]:
    """The tensors of a safetensors file, nested network blobs expanded
    (`policy.network.0.weight`, ...).

    `source` is the file's bytes, an `Attachment`, a `.safetensors` path, or an MCAP log's
    path (its attachment `name`, default the last safetensors attachment).
    """
    if isinstance(source, Attachment):
        data = source.data
    elif isinstance(source, bytes):
        data = source
    else:
        path = pathlib.Path(source)
        with open(path, "rb") as f:
            is_mcap = f.read(len(MAGIC)) == MAGIC
        data = _pick(attachments(path), name, path).data if is_mcap else path.read_bytes()
    return safetensors.flatten(safetensors.parse(data))


def _pick(found: list[Attachment], name: str | None, path: pathlib.Path) -> Attachment:
    candidates = [a for a in found if (a.name == name if name else a.media_type == SAFETENSORS)]
    if not candidates:
        have = [a.name for a in found]
        wanted = repr(name) if name else "a safetensors attachment"
        raise LogError(f"{path} has no {wanted} (attachments: {have})")
    return candidates[-1]
