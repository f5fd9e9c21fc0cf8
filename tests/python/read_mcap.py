"""Read an iil MCAP log with the package's reader (`iil.log.scan`, on the official `mcap`
package) and validate every message against the JSON schema stored in the file.

    python tests/python/read_mcap.py RUN.mcap [--strict]

Reads the file front to back, so a log whose writer died (no footer) is read up to its last
complete chunk. Prints a JSON summary: messages per topic, metadata, attachments, whether the
file ended with its footer. With --strict it also reads the file through its index (which
needs the summary) and checks that both reads agree. Exits non-zero on any message that fails
its schema.

Needs: the iil package (pip install ./crates/iil-py) and jsonschema.
"""

import argparse
import json
import sys
import warnings
from collections import Counter

import jsonschema

import iil.log


def read(path):
    """Summary of the log at `path` read front to back; raises jsonschema.ValidationError on
    a bad message."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", iil.log.TruncatedLogWarning)
        contents = iil.log.scan(path, linear=True)
    validators = {name: jsonschema.Draft202012Validator(json.loads(data))
                  for name, data in contents.schemas.items()}
    counts = Counter()
    first_times = {}
    for m in contents.messages:
        validators[m.schema].validate(json.loads(m.data))
        counts[m.topic] += 1
        first_times.setdefault(m.topic, m.log_time)
    return {
        "complete": contents.complete,
        "channels": dict(sorted(counts.items())),
        "metadata": contents.metadata,
        "attachments": [{"name": a.name, "media_type": a.media_type, "bytes": len(a.data)}
                        for a in contents.attachments],
        "first_log_time": first_times,
    }


def read_indexed(path):
    """Messages per topic read through the file's index."""
    contents = iil.log.scan(path)
    return dict(sorted(Counter(m.topic for m in contents.messages).items()))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file")
    parser.add_argument("--strict", action="store_true",
                        help="also read through the index (needs a finished file)")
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
