"""The messages of each channel as a pandas DataFrame: one row per message, the JSON fields as
columns (`docs/mcap.md`, "Channels"), plus the message's `log_time` (ns).

`from_columns` makes the frame of the columns the extension decoded (`iil._iil.read_log`, the
shaping below done in Rust: `iil_teach::log::Tables`); `frame` makes the same frame from the
messages' JSON, decoded here (the `mcap` package's reader, `keep_transition`).

Vector fields (`obs`, `state`, actions, `h`, `label`, `desired_state`, `credited_steps`,
`returns`) stay lists in object columns, as do the actions that some rows lack (`expert`, the
training steps' expert action; `feedback_action`); `stack` turns such a column into a 2-D array. A transition's `feedback` is
split into `feedback_kind`, `feedback_source`, `feedback_h` and `feedback_action`, its `info`
into one float column per key, `info.<key>`.
"""

from __future__ import annotations

import base64
import json
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd

from iil.log.scan import LogMessage

TRANSITION = "/iil/transition"
FEEDBACK = "/iil/feedback"
EPISODE = "/iil/episode"
EVALUATION = "/iil/evaluation"
CAMERA = "/iil/camera"

TRANSITION_COLUMNS = [
    "run", "phase", "episode", "step", "obs", "state", "proposed", "feedback_kind",
    "feedback_source", "feedback_h", "feedback_action", "label", "desired_state", "executed",
    "expert", "credited_steps", "reward", "terminated", "truncated", "log_time",
]
#: Transition fields that are null in some phases (`expert`: training steps only): object
#: columns with `None`, so a frame's dtypes do not depend on which rows it holds.
NULLABLE_TRANSITION_COLUMNS = ["feedback_action", "expert", "credited_steps"]
FEEDBACK_COLUMNS = [
    "run", "arrival_ns", "global_step", "source", "kind", "key", "event", "step", "h", "action",
    "log_time",
]
EPISODE_COLUMNS = [
    "run", "phase", "episode", "return", "length", "feedback_count", "feedback_rate",
    "terminated", "truncated", "log_time",
]
EVALUATION_COLUMNS = ["run", "after_episode", "returns", "mean", "solved", "log_time"]
IMAGE_COLUMNS = ["log_time", "sequence", "width", "height", "encoding", "image"]

Row = dict[str, Any]


def frame(
    messages: Iterable[LogMessage],
    topic: str,
    keep: Callable[[Row], bool] | None = None,
) -> pd.DataFrame:
    """The messages on `topic` as a DataFrame (one of the channels above); with `keep`, only
    the messages whose decoded JSON it accepts."""
    row, _ = ROWS[topic]
    decoded = ((json.loads(m.data), m) for m in messages if m.topic == topic)
    rows = [row(r, m) for r, m in decoded if keep is None or keep(r)]
    return _laid_out(pd.DataFrame(rows), topic)


def from_columns(columns: dict[str, Any], topic: str) -> pd.DataFrame:
    """The DataFrame of `topic` from its decoded columns (name → numpy array, objects where
    the values are not all numbers or booleans, as `iil._iil.read_log` gives them): the same
    frame as `frame` makes of the messages."""
    return _laid_out(pd.DataFrame(columns, copy=False), topic)


def _laid_out(df: pd.DataFrame, topic: str) -> pd.DataFrame:
    """The channel's columns in their order (then any others, sorted), the nullable ones of
    a transition as objects with None."""
    columns = ROWS[topic][1]
    extra = sorted(c for c in df.columns if c not in columns)
    df = df.reindex(columns=columns + extra)
    if topic == TRANSITION:
        for c in NULLABLE_TRANSITION_COLUMNS:
            df[c] = df[c].astype(object).where(df[c].notna(), None)
    return df


def stack(column: pd.Series) -> npt.NDArray[np.float64]:
    """A column of equal-length vectors (`state`, `obs`, ...) as an array of rows; `None`
    components (an uncorrected feature) become NaN."""
    rows = [[np.nan if v is None else v for v in vector] for vector in column]
    return np.asarray(rows, dtype=np.float64).reshape(len(rows), -1)


def _transition(t: Row, m: LogMessage) -> Row:
    feedback = t.pop("feedback") or {}
    row = {
        **t,
        "feedback_kind": feedback.get("kind"),
        "feedback_source": feedback.get("source"),
        "feedback_h": feedback.get("h"),
        "feedback_action": feedback.get("action"),
        "log_time": m.log_time,
    }
    for key, value in row.pop("info").items():
        row[f"info.{key}"] = float(value)
    return row


def _feedback(e: Row, m: LogMessage) -> Row:
    signal = e.pop("signal")
    return {**e, **signal, "log_time": m.log_time}


def _plain(r: Row, m: LogMessage) -> Row:
    return {**r, "log_time": m.log_time}


def _image(r: Row, m: LogMessage) -> Row:
    pixels = np.frombuffer(base64.b64decode(r["data"]), dtype=np.uint8)
    channels = r["step"] // max(r["width"], 1)
    image = pixels.reshape(r["height"], r["width"], channels) if pixels.size else pixels
    return {
        "log_time": m.log_time,
        "sequence": m.sequence,
        "width": r["width"],
        "height": r["height"],
        "encoding": r["encoding"],
        "image": image,
    }


ROWS: dict[str, tuple[Callable[[Row, LogMessage], Row], list[str]]] = {
    TRANSITION: (_transition, TRANSITION_COLUMNS),
    FEEDBACK: (_feedback, FEEDBACK_COLUMNS),
    EPISODE: (_plain, EPISODE_COLUMNS),
    EVALUATION: (_plain, EVALUATION_COLUMNS),
    CAMERA: (_image, IMAGE_COLUMNS),
}
