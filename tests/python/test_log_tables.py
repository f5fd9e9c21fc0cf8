"""`iil.log.read`'s DataFrames, decoded into columns in Rust (`iil_teach::log::Tables`), are
the frames of the messages' JSON decoded in Python (the `mcap` package's reader with
`linear=True`): the same columns, dtypes and values, down to each object's type, on a log of
every env id and of every kind of feedback."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import iil
import iil.log
import iil.teach

FRAMES = ["transitions", "feedback", "episodes", "evaluations", "images"]
BUDGET = {"episodes": 2, "eval_episodes": 1, "test_episodes": 2, "seed": 1}

#: A short run of every env id with its default algorithm (but KukaReachContinuous-v0, which no
#: algorithm has a preset for: its camera is KukaReach-v0's), and of the other algorithms and
#: teachers: state corrections with desired states by the erring person model, interventions,
#: direct control, a delayed credit window, an env with info keys.
RUNS = [pytest.param((None, {"env": env}), id=env)
        for env in iil._iil.ids() if env != "KukaReachContinuous-v0"] + [
    pytest.param((config, overrides), id=config)
    for config, overrides in [
        ("cartpole_tips", {}), ("cartpole_hgdagger", {}), ("cartpole_direct", {}),
        ("lander_cont_tips", {"teacher": {"kind": "state_corrector", "preset": "person"}}),
        ("late_cartpole_dcoach", {}), ("reacher_tips", {}), ("kuka_hgdagger", {}),
    ]
]


@pytest.fixture(scope="module", params=RUNS)
def log_path(request, tmp_path_factory):
    config, overrides = request.param
    out = tmp_path_factory.mktemp("logs")
    summary = iil.teach.run(config, out_dir=str(out), **{**BUDGET, **overrides})
    assert summary.log_path is not None
    return summary.log_path


def assert_same_frame(columns: pd.DataFrame, json: pd.DataFrame, name: str) -> None:
    """Equal frames, and every object the same type with the same repr (1 is not 1.0, a
    list not a tuple); images the same arrays."""
    pd.testing.assert_frame_equal(columns, json, check_exact=True, obj=name)
    for c in columns.columns:
        if columns[c].dtype != object:
            continue
        for a, b in zip(columns[c], json[c], strict=True):
            if isinstance(b, np.ndarray):
                assert isinstance(a, np.ndarray) and a.dtype == b.dtype, (name, c)
                np.testing.assert_array_equal(a, b)
            else:
                assert (type(a), repr(a)) == (type(b), repr(b)), (name, c, a, b)


def test_the_columns_are_the_frames_of_the_json(log_path):
    log, json = iil.log.read(log_path), iil.log.read(log_path, linear=True)
    for name in FRAMES:
        assert_same_frame(getattr(log, name), getattr(json, name), name)
    assert len(log.transitions) > 0 and len(log.episodes) > 0
    if log.config["env"].startswith("KukaReach"):
        assert len(log.images) > 0
    for field in ("complete", "stopped", "damaged", "library", "run", "seed", "config",
                  "client", "attachments", "schemas"):
        assert getattr(log, field) == getattr(json, field), field


def test_episode_starts_and_a_selection_of_frames_read_only_those(log_path):
    only = {"episodes", "transitions"}
    log = iil.log.read(log_path, only=only, episode_starts=True)
    json = iil.log.read(log_path, linear=True, only=only, episode_starts=True)
    full = iil.log.read(log_path)
    starts = full.transitions[full.transitions["step"] == 0].reset_index(drop=True)
    # The same rows (a column can type otherwise when fewer rows hold it: None throughout).
    pd.testing.assert_frame_equal(log.transitions[["phase", "episode", "log_time"]],
                                  starts[["phase", "episode", "log_time"]])
    np.testing.assert_array_equal(iil.log.stack(log.transitions["state"]),
                                  iil.log.stack(starts["state"]))
    for name in FRAMES:
        assert_same_frame(getattr(log, name), getattr(json, name), name)
        if name not in only:
            assert getattr(log, name).empty
            assert list(getattr(log, name).columns) == list(getattr(full, name).columns[
                :len(getattr(log, name).columns)])
    assert len(log.transitions) == len(full.episodes) or not full.complete


def test_a_keep_transition_predicate_decodes_the_json(log_path):
    kept = iil.log.read(log_path, keep_transition=lambda t: t["phase"] == "test")
    full = iil.log.read(log_path)
    test = full.transitions[full.transitions["phase"] == "test"].reset_index(drop=True)
    assert len(test) > 0
    pd.testing.assert_frame_equal(kept.transitions[["episode", "step", "reward", "log_time"]],
                                  test[["episode", "step", "reward", "log_time"]])


def test_only_names_frames():
    with pytest.raises(ValueError, match="only must name some of"):
        iil.log.read("whatever.mcap", only={"steps"})
