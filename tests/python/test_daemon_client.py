"""The daemon from Python: `iil.daemon` starts `serve` on a socket, the example teacher in
examples/ teaches CartPole-v0 through it, and the log holds what was said."""

from __future__ import annotations

import importlib.util
import pathlib

import pytest

import iil.daemon
import iil.log
from binaries import release_binary
from iil.report.groups import group_runs
from iil.report.runs import load

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def teach_binary(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("IIL_TEACH", str(release_binary("iil-teach")))


def example_teacher():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("socket_teacher", ROOT / "examples/socket_teacher.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_example_teacher_teaches_cartpole_over_the_socket(tmp_path: pathlib.Path) -> None:
    sock = tmp_path / "iil.sock"
    args = ("--episodes", "10", "--test-episodes", "3", "--out", str(tmp_path))
    with iil.daemon.serve(*args, socket=sock) as daemon:
        with daemon.connect("test") as client:
            assert client.ready["env"] == "CartPole-v0"
            assert client.ready["feedback"]["kind"] == "discrete_action"
            evaluations = example_teacher().teach(client)
        report = daemon.wait()
    assert not sock.exists(), "the daemon removes its socket on exit"
    assert len(evaluations) == 10
    assert max(e["mean"] for e in evaluations) >= 195, [e["mean"] for e in evaluations]
    log = iil.log.read(next(tmp_path.glob("*.mcap")))
    assert log.complete
    assert log.client == "test", "the log names the client that taught"
    [group] = group_runs([load(log.path)])
    assert group.label == "CartPole-v0 d-coach by test"
    train = log.transitions[log.transitions.phase == "train"]
    assert train.feedback_kind.notna().sum() > 0
    assert (train.feedback_source.dropna() == "protocol").all()
    assert "final eval mean" in report


def test_a_second_client_is_refused_and_errors_raise(tmp_path: pathlib.Path) -> None:
    sock = tmp_path / "iil.sock"
    with iil.daemon.serve("--episodes", "1", "--out", str(tmp_path), socket=sock) as daemon:
        with daemon.connect("first") as client:
            with pytest.raises(iil.daemon.DaemonError, match="busy"):
                iil.daemon.Client(sock, "second")
            first = next(iter(client))
            assert first["type"] == "observation"
            client.send({"type": "step", "step": first["step"] + 7})
            with pytest.raises(iil.daemon.DaemonError, match="wrong_step"):
                next(iter(client))
            client.control("shutdown")
        daemon.wait()


def test_a_daemon_that_cannot_start_says_why(tmp_path: pathlib.Path) -> None:
    with pytest.raises(iil.daemon.DaemonError, match="NoSuchEnv"):
        iil.daemon.serve("--env", "NoSuchEnv-v0", socket=tmp_path / "s.sock")
