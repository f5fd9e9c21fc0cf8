"""Offline analysis of iil's MCAP logs (`docs/mcap.md`), read by the extension's scan, which
decodes the messages into columns (the official `mcap` package's reader with `linear=True`).

>>> import iil.log
>>> log = iil.log.read("runs/CartPole-v0-d-coach-action_corrector-oracle-s0.mcap")
>>> log.evaluations[["after_episode", "mean", "solved"]]      # the learning curve
>>> log.episodes.query("phase == 'test'")["return"].describe()
>>> iil.log.read(path, only={"episodes"}).episodes              # that channel alone: faster
>>> w = log.weights()                                            # numpy arrays by name
>>> w["policy.network.0.weight"].shape
(16, 4)

`frames` replays one episode of a log into a numpy array of pictures (`iil.log.replay`).

`read` scans a log front to back up to its last complete record; for a log whose writer was
killed (no footer) it warns (`TruncatedLogWarning`) and sets `log.complete` to False; damaged
records are skipped, everything intact around them read, named in `log.damaged` with a
`DamagedLogWarning`.
"""

from iil.log.replay import NotReplayableError, frames
from iil.log.run_log import Log, read, weights
from iil.log.safetensors import SafeTensors, SafeTensorsError
from iil.log.safetensors import parse as parse_safetensors
from iil.log.scan import (
    Attachment,
    Contents,
    DamagedLogWarning,
    LogError,
    LogMessage,
    TruncatedLogWarning,
    scan,
)
from iil.log.tables import stack

__all__ = [
    "Attachment",
    "Contents",
    "DamagedLogWarning",
    "Log",
    "LogError",
    "LogMessage",
    "NotReplayableError",
    "SafeTensors",
    "SafeTensorsError",
    "TruncatedLogWarning",
    "frames",
    "parse_safetensors",
    "read",
    "scan",
    "stack",
    "weights",
]
