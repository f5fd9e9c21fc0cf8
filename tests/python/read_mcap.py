"""Read an iil MCAP log with the official `mcap` Python package, as any user would.

    python tests/python/read_mcap.py RUN.mcap [--strict]

Reads the file front to back (mcap's StreamReader), so a log whose writer died (no footer) is
read up to its last complete chunk. Every message is decoded as JSON and validated against its
channel's JSON schema (the schema stored in the file). Prints a JSON summary: messages per
topic, metadata names, attachments, whether the data section ended properly. With --strict it
also reads the file through mcap's indexed reader (make_reader), which needs the summary.
Exits non-zero on any message that fails its schema.

Needs: pip install mcap jsonschema (zstandard comes with mcap).
"""

import argparse
import json
import struct
import sys
from collections import Counter

import jsonschema
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Attachment, Channel, DataEnd, Message, Metadata, Schema
from mcap.stream_reader import StreamReader


def read(path):
    """Summary of the log at `path`; raises jsonschema.ValidationError on a bad message."""
    schemas, channels, validators = {}, {}, {}
    counts = Counter()
    metadata, attachments = {}, []
    complete = False
    first_times = {}
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    channel = channels[record.channel_id]
                    schema = schemas[channel.schema_id]
                    assert schema.encoding == "jsonschema", schema.encoding
                    assert channel.message_encoding == "json", channel.message_encoding
                    if schema.id not in validators:
                        validators[schema.id] = jsonschema.Draft202012Validator(json.loads(schema.data))
                    validators[schema.id].validate(json.loads(record.data))
                    counts[channel.topic] += 1
                    first_times.setdefault(channel.topic, record.log_time)
                elif isinstance(record, Metadata):
                    metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Attachment):
                    attachments.append({"name": record.name, "media_type": record.media_type,
                                        "bytes": len(record.data)})
                elif isinstance(record, DataEnd):
                    complete = True
        except (EndOfFile, struct.error):
            # The file is cut (mcap raises either, depending on where): everything before the
            # cut record has been read.
            complete = False
    return {
        "complete": complete,
        "channels": dict(sorted(counts.items())),
        "metadata": metadata,
        "attachments": attachments,
        "first_log_time": first_times,
    }


def read_indexed(path):
    """Messages per topic through mcap's summary-based reader."""
    counts = Counter()
    with open(path, "rb") as f:
        for _schema, channel, _message in make_reader(f).iter_messages():
            counts[channel.topic] += 1
    return dict(sorted(counts.items()))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file")
    parser.add_argument("--strict", action="store_true",
                        help="also read through the indexed reader (needs a finished file)")
    args = parser.parse_args()
    summary = read(args.file)
    if args.strict:
        indexed = read_indexed(args.file)
        if indexed != summary["channels"]:
            print(f"indexed reader disagrees: {indexed}", file=sys.stderr)
            return 1
    json.dump(summary, sys.stdout, indent=2)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
