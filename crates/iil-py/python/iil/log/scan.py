"""The records of an iil MCAP log, read with the official `mcap` package.

A finished log (footer and summary present) is read through its index (`SeekingReader`). A
log whose writer died has no footer: it is read front to back (`StreamReader`) up to its last
complete record, chunk CRCs checked, and the result says so (`complete` is false, `stopped`
names the reason, and a `TruncatedLogWarning` is issued). The layout is `docs/mcap.md`.
"""

from __future__ import annotations

import io
import os
import struct
import warnings
from dataclasses import dataclass, field
from typing import IO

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

#: What the mcap package raises on a cut or damaged record (a cut record can surface as any of
#: these, depending on where the cut falls; a damaged chunk fails its CRC with a ValueError).
CUT_OR_DAMAGED = (McapError, struct.error, ValueError, zstandard.ZstdError)


class LogError(Exception):
    """A file that is not an iil log (or is damaged before its first message)."""


class TruncatedLogWarning(UserWarning):
    """A log without footer (its writer died) was read up to its last complete record."""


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


def scan(path: str | os.PathLike[str], *, linear: bool = False) -> Contents:
    """Every record of the log at `path`.

    Uses the index of a finished file unless `linear` asks for a front-to-back read; a file
    without footer is always read front to back and issues a `TruncatedLogWarning`.
    """
    with open(path, "rb") as f:
        summary = None if linear else _summary(f)
        contents = _indexed(f, summary) if summary is not None else _linear(f, path)
    if not contents.complete:
        warnings.warn(
            f"{os.fspath(path)} has no footer (its writer died?): read up to its last "
            f"complete record ({contents.stopped})",
            TruncatedLogWarning,
            stacklevel=2,
        )
    return contents


def attachments(path: str | os.PathLike[str]) -> list[Attachment]:
    """The attachments of the log at `path`, through the index when the file has one."""
    with open(path, "rb") as f:
        summary = _summary(f)
        if summary is not None:
            reader = SeekingReader(f, validate_crcs=True)
            return [_attachment(a) for a in reader.iter_attachments()]
    return scan(path, linear=True).attachments


def _summary(f: IO[bytes]) -> Summary | None:
    """The file's summary section, or `None` when it has no footer or no summary (or is too
    short to hold a footer: seeking before its start is an OSError)."""
    try:
        return SeekingReader(f, validate_crcs=True).get_summary()
    except (*CUT_OR_DAMAGED, OSError):
        return None
    finally:
        f.seek(0, io.SEEK_SET)


def _indexed(f: IO[bytes], summary: Summary) -> Contents:
    reader = SeekingReader(f, validate_crcs=True)
    contents = Contents(complete=True, library=reader.get_header().library)
    contents.schemas = {s.name: s.data for s in summary.schemas.values()}
    for schema, channel, message in reader.iter_messages(log_time_order=False):
        contents.messages.append(_message(schema, channel, message))
    for m in reader.iter_metadata():
        contents.metadata[m.name] = dict(m.metadata)
    contents.attachments = [_attachment(a) for a in reader.iter_attachments()]
    return contents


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


def _message(schema: Schema | None, channel: Channel, message: Message) -> LogMessage:
    if channel.message_encoding != "json":
        raise LogError(
            f"channel {channel.topic} has message encoding {channel.message_encoding!r}; "
            "iil logs are JSON throughout"
        )
    return LogMessage(
        topic=channel.topic,
        schema="" if schema is None else schema.name,
        log_time=message.log_time,
        sequence=message.sequence,
        data=message.data,
    )


def _attachment(a: McapAttachment) -> Attachment:
    return Attachment(a.name, a.media_type, a.log_time, a.create_time, a.data)
