"""The frames of a logged episode, replayed from the log (`docs/teaching.md`, "Videos of logged
episodes"): the env rebuilt from the log's config, reset with the run's seed and stepped with
the logged executed actions, checked against the log bit for bit at every step, each frame the
env's picture with the proposed, executed and corrected actions as arrows and the phase,
episode, step and actions as text.

>>> import iil.log
>>> frames = iil.log.frames("runs/CartPole-v0-d-coach-action_corrector-oracle-s0.mcap")
>>> frames.shape                    # the last training episode: its steps + 1 frames
(201, 400, 600, 3)
>>> iil.log.frames(path, phase="test", episode=0, size=(300, 200))
>>> iil.log.frames(path, solved=True)   # the training episode the run was solved at
"""

from __future__ import annotations

import os

import numpy as np
import numpy.typing as npt

from iil import _iil

#: A log its env does not reproduce exactly (a mismatch, a resumed session, no config); the
#: message names the first step that differs. A ValueError.
NotReplayableError = _iil.NotReplayableError


def frames(
    path: str | os.PathLike[str],
    episode: int | None = None,
    phase: str = "train",
    solved: bool = False,
    size: tuple[int, int] | None = None,
) -> npt.NDArray[np.uint8]:
    """The frames of one episode of the log at `path`, a `T × H × W × 3` uint8 array with
    T = the episode's steps + 1 (the state before each step, then the last one).

    The episode is `episode` of `phase` (`"train"`, `"eval"`, `"test"` or `"pretrain"`; the
    log's `episode` index, from 0), by default the phase's last finished one; `solved=True`
    picks the training episode at which the run was solved (the first whose evaluation reached
    the env's threshold). `size` is (width, height) in pixels, by default the env's frame size
    (600 × 400 for CartPole). Every episode before the chosen one is replayed too (the env's
    random stream runs across them), so a late episode of a long run takes a while.

    Raises `NotReplayableError` for a log the env does not reproduce exactly, ValueError for an
    episode the log does not have (or a run never solved), OSError for a file that cannot be
    read.
    """
    array = _iil.replay_frames(path, phase, episode, solved, size)
    return np.asarray(array, dtype=np.uint8)
