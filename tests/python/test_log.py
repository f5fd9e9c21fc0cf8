"""`iil.log` reads the logs `iil-teach run` writes: finished, cut at or inside a chunk, and
killed mid-run; weights load from an attachment or a safetensors file."""

import json
import signal
import struct
import subprocess
import time
import warnings

import numpy as np
import pandas as pd
import pytest

import iil.log
from binaries import ROOT, iil_teach, inspect, release_binary

BUDGET = ["--episodes", "3", "--test-episodes", "12"]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    d = tmp_path_factory.mktemp("finished")
    iil_teach("run", *BUDGET, "--seed", "3", "--out", str(d))
    (path,) = d.glob("*.mcap")
    return path


def read_quietly(path, **kwargs):
    """`iil.log.read`, asserting whether it warned of a missing footer."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        log = iil.log.read(path, **kwargs)
    truncated = [w for w in caught if issubclass(w.category, iil.log.TruncatedLogWarning)]
    assert bool(truncated) == (not log.complete), [str(w.message) for w in caught]
    return log


def counts(log):
    """Messages per topic, as `iil-teach inspect --json` reports them."""
    return {t: n for t, n in [("/iil/episode", len(log.episodes)),
                              ("/iil/evaluation", len(log.evaluations)),
                              ("/iil/feedback", len(log.feedback)),
                              ("/iil/transition", len(log.transitions)),
                              ("/iil/camera", len(log.images))] if n}


def assert_contiguous(log):
    """Every episode's steps run 0, 1, ... and every summarised episode has its steps."""
    t = log.transitions
    for (phase, episode), steps in t.groupby(["phase", "episode"])["step"]:
        assert list(steps) == list(range(len(steps))), (phase, episode)
    lengths = t.groupby(["phase", "episode"]).size()
    for e in log.episodes.itertuples():
        assert lengths[(e.phase, e.episode)] == e.length
    assert list(log.evaluations["after_episode"]) == list(range(len(log.evaluations)))


def test_a_finished_run_reads_whole(finished):
    log = read_quietly(finished)
    assert log.complete and log.stopped is None
    assert log.library.startswith("iil-teach ")
    assert log.config["env"] == "CartPole-v0" and log.seed == 3 == log.config["seed"]
    assert log.run == log.config["name"]
    phases = log.episodes["phase"].value_counts().to_dict()
    assert phases == {"train": 3, "eval": 27, "test": 12}
    assert log.transitions["reward"].sum() == pytest.approx(log.episodes["return"].sum())
    for e in log.evaluations.itertuples():
        assert e.mean == pytest.approx(np.mean(e.returns))
    assert_contiguous(log)
    # Every feedback column is filled exactly where the step had feedback.
    taught = log.transitions[log.transitions["feedback_kind"].notna()]
    assert set(taught["phase"]) == {"train"} and len(taught) > 0
    assert taught["label"].map(lambda v: v is not None).all()
    train = log.episodes[log.episodes["phase"] == "train"]
    assert len(taught) == train["feedback_count"].sum()
    assert len(log.feedback) > 0 and set(log.feedback["kind"]) == {"correction"}
    assert counts(log) == inspect(finished)["channels"]
    assert set(log.schemas) >= {"iil.Transition", "iil.EpisodeSummary"}


def test_the_mcap_packages_read_of_a_finished_file_equals_the_extensions_scan(finished):
    scanned, linear = read_quietly(finished), read_quietly(finished, linear=True)
    assert linear.complete
    for name in ("transitions", "feedback", "episodes", "evaluations"):
        pd.testing.assert_frame_equal(getattr(scanned, name), getattr(linear, name))
    assert scanned.attachments == linear.attachments
    assert (scanned.schemas, scanned.library) == (linear.schemas, linear.library)


def test_keep_transition_filters_the_transitions(finished):
    starts = read_quietly(finished, keep_transition=lambda t: t["step"] == 0)
    episodes = read_quietly(finished).episodes
    assert len(starts.transitions) == len(episodes)
    assert (starts.transitions["step"] == 0).all()
    np.testing.assert_array_equal(iil.log.stack(starts.transitions["state"]).shape,
                                  (len(episodes), 4))


def test_weights_load_from_the_attachment_and_from_a_safetensors_file(finished, tmp_path):
    log = read_quietly(finished)
    (attachment,) = log.attachments
    assert attachment.media_type == "application/x-safetensors"
    w = log.weights()
    # The default CartPole policy: 4 → 16 → 16 → 2 (iil-core's checkpoint nests the network).
    assert w["policy.network.0.weight"].shape == (16, 4)
    assert w["policy.network.4.weight"].shape == (2, 16)
    assert w["policy.network.0.weight"].dtype == np.float32
    assert np.isfinite(w["policy.network.0.weight"]).all()
    assert np.abs(w["policy.network.0.weight"]).sum() > 0
    file = tmp_path / "agent.safetensors"
    file.write_bytes(attachment.data)
    for other in (iil.log.weights(file), iil.log.weights(finished), iil.log.weights(attachment)):
        assert other.keys() == w.keys()
        for k in w:
            np.testing.assert_array_equal(other[k], w[k])
    with pytest.raises(iil.log.LogError, match="no 'policy.safetensors'"):
        iil.log.weights(finished, "policy.safetensors")


def safetensors_file(tensors, metadata=None):
    """A safetensors file built by hand: (name, dtype, shape, raw bytes) per tensor."""
    header, data = {}, b""
    for name, dtype, shape, raw in tensors:
        offsets = [len(data), len(data) + len(raw)]
        header[name] = {"dtype": dtype, "shape": shape, "data_offsets": offsets}
        data += raw
    if metadata:
        header["__metadata__"] = metadata
    text = json.dumps(header).encode()
    return struct.pack("<Q", len(text)) + text + data


def test_safetensors_dtypes_and_nesting():
    inner = safetensors_file([("w", "F64", [2], struct.pack("<2d", 1.5, -2.0))])
    data = safetensors_file([
        ("a", "I32", [2, 2], struct.pack("<4i", 1, -2, 3, 4)),
        ("b", "BF16", [2], struct.pack("<2H", 0x3F80, 0xC000)),  # 1.0, -2.0
        ("net", "U8", [len(inner)], inner),
    ], {"format": "test"})
    parsed = iil.log.parse_safetensors(data)
    assert parsed.metadata == {"format": "test"}
    w = iil.log.weights(data)
    np.testing.assert_array_equal(w["a"], [[1, -2], [3, 4]])
    np.testing.assert_array_equal(w["b"], np.array([1.0, -2.0], dtype=np.float32))
    np.testing.assert_array_equal(w["net.w"], [1.5, -2.0])
    assert set(w) == {"a", "b", "net.w"}
    for bad, message in [(data[:5], "shorter"), (data[:20], "does not fit"),
                         (safetensors_file([("x", "F32", [3], b"\0" * 8)]), "8 bytes for shape")]:
        with pytest.raises(iil.log.SafeTensorsError, match=message):
            iil.log.parse_safetensors(bad)


def chunk_ends(path):
    """The end offset of every chunk of a finished log, from its summary."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return [c.chunk_start_offset + c.chunk_length for c in summary.chunk_indexes]


def test_a_file_cut_at_or_inside_a_chunk_reads_up_to_the_last_whole_chunk(finished, tmp_path):
    data = finished.read_bytes()
    full = read_quietly(finished)
    ends = chunk_ends(finished)
    assert len(ends) > 4
    previous = None
    for k in (1, len(ends) // 2, len(ends) - 2):
        at, inside = tmp_path / f"at{k}.mcap", tmp_path / f"inside{k}.mcap"
        at.write_bytes(data[: ends[k]])
        inside.write_bytes(data[: (ends[k] + ends[k + 1]) // 2])
        cut, cut_inside = read_quietly(at), read_quietly(inside)
        assert not cut.complete and cut.stopped
        # Cut inside chunk k + 1: exactly the messages of chunks 0..k, and the `mcap`
        # package's reader finds the same.
        pd.testing.assert_frame_equal(cut.transitions, cut_inside.transitions)
        for f in (at, inside):
            linear = read_quietly(f, linear=True)
            assert "cut or damaged" in linear.stopped
            pd.testing.assert_frame_equal(cut.transitions, linear.transitions)
        n = len(cut.transitions)
        pd.testing.assert_frame_equal(cut.transitions, full.transitions.iloc[:n])
        assert previous is None or n > previous
        previous = n
        assert counts(cut) == inspect(at)["channels"]
        assert cut.attachments == []
        with pytest.raises(iil.log.LogError, match="no a safetensors attachment"):
            cut.weights()


def test_a_damaged_chunk_is_skipped_and_everything_around_it_read(finished, tmp_path):
    from mcap.reader import make_reader

    data = bytearray(finished.read_bytes())
    ends = chunk_ends(finished)
    data[ends[2] - 20] ^= 0xFF  # inside chunk 2's compressed records
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        log = iil.log.read(damaged)
    assert [w.category for w in caught] == [iil.log.DamagedLogWarning], caught
    assert log.complete and len(log.damaged) == 1, log.damaged
    assert log.damaged[0].startswith("chunk 2 at bytes "), log.damaged
    # Lost: exactly chunk 2's steps (log times rise through the file); the final agent
    # attachment is read.
    full = read_quietly(finished)
    with open(finished, "rb") as f:
        chunk = make_reader(f).get_summary().chunk_indexes[2]
    t = full.transitions
    outside = (t.log_time < chunk.message_start_time) | (t.log_time > chunk.message_end_time)
    assert outside.sum() < len(t)
    pd.testing.assert_frame_equal(log.transitions, t[outside].reset_index(drop=True))
    assert log.attachments == full.attachments
    assert counts(log) == inspect(damaged)["channels"]
    # The `mcap` package's reader stops at the damaged chunk.
    linear = read_quietly(damaged, linear=True)
    assert "cut or damaged" in linear.stopped
    pd.testing.assert_frame_equal(linear.transitions, t[t.log_time < chunk.message_start_time])


def test_a_killed_run_reads_by_linear_scan_and_recovers(tmp_path):
    out = tmp_path / "killed"
    child = subprocess.Popen(
        [str(release_binary("iil-teach")), "run", "--episodes", "100000", "--test-episodes", "0",
         "--out", str(out), "--name", "killed"],
        cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    path = out / "killed.mcap"
    deadline = time.monotonic() + 120
    try:
        while not (path.exists() and path.stat().st_size > 150_000):
            assert child.poll() is None, "the run ended before it could be killed"
            assert time.monotonic() < deadline, "the run wrote too little in 120 s"
            time.sleep(0.05)
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    log = read_quietly(path)
    assert not log.complete and log.attachments == []
    assert log.config["episodes"] == 100000
    assert len(log.evaluations) >= 1
    assert_contiguous(log)
    assert counts(log) == inspect(path)["channels"]
    pd.testing.assert_frame_equal(log.transitions, read_quietly(path, linear=True).transitions)
    recovered = tmp_path / "recovered.mcap"
    iil_teach("recover", str(path), str(recovered))
    fixed = read_quietly(recovered)
    assert fixed.complete
    pd.testing.assert_frame_equal(fixed.transitions, log.transitions)
    pd.testing.assert_frame_equal(fixed.evaluations, log.evaluations)


def test_what_is_not_a_log_is_a_clear_error(tmp_path):
    for name, data in [("empty.mcap", b""), ("text.mcap", b"hello, not an mcap file")]:
        path = tmp_path / name
        path.write_bytes(data)
        with pytest.raises(iil.log.LogError, match="not an MCAP log"):
            iil.log.read(path)
