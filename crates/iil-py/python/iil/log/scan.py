"""The records of an iil MCAP log.

A log is read front to back up to its last complete record, chunk CRCs checked, by iil-teach's
scan in the extension module (`iil._iil.scan_log`; about twice as fast as the `mcap` package's
reader, 0.26–0.37 s against 0.59–0.63 s for a log of 100,000 messages). A log whose writer died
has no footer: the result says so (`complete` is false, `stopped` names the reason, and a
`TruncatedLogWarning` is issued). A damaged chunk or record is skipped, everything intact before
and after it read: `damaged` names each one skipped, and a `DamagedLogWarning` is issued.
`linear=True` reads with the official `mcap` package's `StreamReader` instead, an independent
reader of the same records (the tests compare the two), which stops at the first damaged one.
The layout is `docs/mcap.md`.
"""

from __future__ import annotations

import io
import os
import struct
import warnings
from dataclasses import dataclass, field
from typing import IO, Any

import zstandard
from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import (
    Attachment as McapAttachment,
)
from mcap.records import (
    Channel,
    DataEnd,
    Footer,
    Header,
    Message,
    Metadata,
    Schema,
)
from mcap.stream_reader import StreamReader
from mcap.summary import Summary

from iil import _iil

#: What the mcap package raises on a cut or damaged record (a cut record can surface as any of
#: these, depending on where the cut falls; a damaged chunk fails its CRC with a ValueError).
CUT_OR_DAMAGED = (McapError, struct.error, ValueError, zstandard.ZstdError)

#: The bytes an MCAP file starts and ends with.
MAGIC = b"\x89MCAP0\r\n"


class LogError(Exception):
    """A file that is not an iil log (or is damaged before its first message)."""


class TruncatedLogWarning(UserWarning):
    """A log without footer (its writer died) was read up to its last complete record."""


class DamagedLogWarning(UserWarning):
    """A log's damaged records were skipped (`Contents.damaged` names them)."""


@dataclass(frozen=True)
class LogMessage:
    """One message: its channel's topic and schema name, times and JSON payload."""

    topic: str
    schema: str
    log_time: int
    sequence: int
    data: bytes


@dataclass(frozen=True)
class Attachment:
    """An attachment record (weights: `application/x-safetensors`)."""

    name: str
    media_type: str
    log_time: int
    create_time: int
    data: bytes


@dataclass
class Contents:
    """Everything a log holds, in file order."""

    #: The file ends with a footer (the writer finished it).
    complete: bool
    #: The Header's library string (`iil-teach <version>`).
    library: str
    messages: list[LogMessage] = field(default_factory=list)
    #: Each schema's data (a JSON schema) by schema name (`iil.Transition`, ...).
    schemas: dict[str, bytes] = field(default_factory=dict)
    #: Metadata records by name (`iil.config`).
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    attachments: list[Attachment] = field(default_factory=list)
    #: Why a linear read stopped before the footer (`None` for a complete file).
    stopped: str | None = None
    #: The damaged records skipped, each named: kind, byte range, why (the scan's; the
    #: `linear` read stops at the first instead).
    damaged: list[str] = field(default_factory=list)


def scan(path: str | os.PathLike[str], *, linear: bool = False) -> Contents:
    """Every record of the log at `path`, read by the extension's scan, or by the `mcap`
    package's `StreamReader` when `linear` asks for it. A file without footer issues a
    `TruncatedLogWarning`, one whose damaged records were skipped a `DamagedLogWarning`.
    """
    if linear:
        with open(path, "rb") as f:
            contents = _linear(f, path)
    else:
        contents = _scanned(path)
    warn_if_incomplete(contents, path)
    return contents


def scan_tables(path: str | os.PathLike[str], topics: list[str], episode_starts: bool = False
                ) -> tuple[Contents, dict[str, dict[str, Any]]]:
    """The records of the log at `path` but its messages, and the messages of `topics`
    decoded into columns (`iil._iil.read_log`: topic → {column: numpy array}); with
    `episode_starts` only the transitions at step 0. Warns as `scan` does."""
    try:
        found = _iil.read_log(os.fspath(path), topics, episode_starts)
    except _iil.UndecodableLogError as e:
        raise LogError(f"{os.fspath(path)}: {e}") from e
    except ValueError as e:
        raise LogError(f"{os.fspath(path)}: not an MCAP log ({e})") from e
    contents = _contents(found, path)
    warn_if_incomplete(contents, path)
    return contents, found["tables"]


def warn_if_incomplete(contents: Contents, path: str | os.PathLike[str]) -> None:
    """Issues a `TruncatedLogWarning` for a read without footer, a `DamagedLogWarning` for
    one that skipped damaged records."""
    if not contents.complete:
        warnings.warn(
            f"{os.fspath(path)} is incomplete (its writer died, or it is damaged): read up to "
            f"its last complete record ({contents.stopped})",
            TruncatedLogWarning,
            stacklevel=3,
        )
    if contents.damaged:
        warnings.warn(
            f"{os.fspath(path)} is damaged: skipped {len(contents.damaged)} damaged records, "
            f"read everything intact around them ({'; '.join(contents.damaged)})",
            DamagedLogWarning,
            stacklevel=3,
        )


def attachments(path: str | os.PathLike[str]) -> list[Attachment]:
    """The attachments of the log at `path`, through the index when the file has one (a file
    damaged before an intact footer still has its attachments listed there)."""
    with open(path, "rb") as f:
        summary = _summary(f)
        if summary is not None:
            reader = SeekingReader(f, validate_crcs=True)
            return [_attachment(a) for a in reader.iter_attachments()]
    return scan(path).attachments


def _summary(f: IO[bytes]) -> Summary | None:
    """The file's summary section, or `None` when it has no footer or no summary (or is too
    short to hold a footer: seeking before its start is an OSError)."""
    try:
        return SeekingReader(f, validate_crcs=True).get_summary()
    except (*CUT_OR_DAMAGED, OSError):
        return None
    finally:
        f.seek(0, io.SEEK_SET)


def _scanned(path: str | os.PathLike[str]) -> Contents:
    try:
        found = _iil.scan_log(os.fspath(path))
    except ValueError as e:
        raise LogError(f"{os.fspath(path)}: not an MCAP log ({e})") from e
    contents = _contents(found, path)
    channels = found["channels"]
    contents.messages = [LogMessage(channels[c][0], channels[c][1], log_time, sequence, data)
                         for c, log_time, sequence, data in found["messages"]]
    return contents


def _contents(found: dict[str, Any], path: str | os.PathLike[str]) -> Contents:
    """The extension scan's records but the messages (`iil._iil.scan_log`, `read_log`)."""
    # The scan ends at the data section's end record; the writer finished the file if the
    # footer and the closing magic follow it.
    footer = found["ends_with_magic"]
    complete = found["complete"] and footer
    stopped = found["stopped"]
    if found["complete"] and not complete:
        stopped = "the data section is whole, but the footer is missing"
    elif not found["complete"] and footer:
        stopped = f"damaged before its footer: {stopped}"
    if not found["library"]:
        raise LogError(f"{os.fspath(path)}: not an MCAP log (no header)")
    for topic, _, encoding in found["channels"].values():
        if encoding != "json":
            raise LogError(_not_json(topic, encoding))
    return Contents(complete=complete, library=found["library"], stopped=stopped,
                    damaged=found["damaged"], schemas=found["schemas"],
                    metadata={name: dict(m) for name, m in found["metadata"]},
                    attachments=[Attachment(*a) for a in found["attachments"]])


def _linear(f: IO[bytes], path: str | os.PathLike[str]) -> Contents:
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    contents = Contents(complete=False, library="")
    section = "data"
    try:
        for record in StreamReader(f, validate_crcs=True).records:
            if isinstance(record, Header):
                contents.library = record.library
            elif isinstance(record, Schema):
                schemas[record.id] = record
                contents.schemas[record.name] = record.data
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None:
                    raise LogError(
                        f"{os.fspath(path)}: a message on channel {record.channel_id}, "
                        "which no Channel record defines"
                    )
                contents.messages.append(_message(schemas.get(channel.schema_id), channel, record))
            elif isinstance(record, Metadata):
                contents.metadata[record.name] = dict(record.metadata)
            elif isinstance(record, McapAttachment):
                contents.attachments.append(_attachment(record))
            elif isinstance(record, DataEnd):
                section = "summary"
            elif isinstance(record, Footer):
                contents.complete = True
    except CUT_OR_DAMAGED as e:
        contents.stopped = (f"a cut or damaged record in the {section} section: "
                            f"{type(e).__name__} {e}")
    if not contents.library:
        raise LogError(f"{os.fspath(path)}: not an MCAP log ({contents.stopped})")
    return contents


def _not_json(topic: str, encoding: str) -> str:
    return (f"channel {topic} has message encoding {encoding!r}; "
            "iil logs are JSON throughout")


def _message(schema: Schema | None, channel: Channel, message: Message) -> LogMessage:
    if channel.message_encoding != "json":
        raise LogError(_not_json(channel.topic, channel.message_encoding))
    return LogMessage(
        topic=channel.topic,
        schema="" if schema is None else schema.name,
        log_time=message.log_time,
        sequence=message.sequence,
        data=message.data,
    )


def _attachment(a: McapAttachment) -> Attachment:
    return Attachment(a.name, a.media_type, a.log_time, a.create_time, a.data)
