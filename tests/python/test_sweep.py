"""Sweeps (python -m iil.sweep): the sweep file's expansion, a sweep on Ray on this machine
(resumed, with a refused point), and on a two-node Ray cluster that the test starts in a
network namespace of its own with only loopback, whose worker node is killed mid-sweep."""

from __future__ import annotations

import json
import pathlib
import re
import subprocess
import sys
from collections.abc import Iterator

import pytest

import iil.log
import iil.teach
from binaries import ROOT
from iil.sweep import SweepError, load
from iil.sweep.table import TABLE_FILE

sys.path.insert(0, str(ROOT / "scripts"))
from loopback_cluster import LoopbackCluster  # noqa: E402

SHORT = """
[base]
config = "cartpole_dcoach"
teacher.preset = "oracle"
episodes = 3
eval_episodes = 2
test_episodes = 2
"""


def write(tmp_path: pathlib.Path, text: str, name: str = "sweep.toml") -> pathlib.Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def sweep(*args: str, env: dict[str, str] | None = None,
          prefix: tuple[str, ...] = ()) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*prefix, sys.executable, "-m", "iil.sweep", *args],
                          capture_output=True, text=True, env=env, timeout=600)


def table(out: pathlib.Path) -> list[dict]:
    return [json.loads(line) for line in (out / TABLE_FILE).read_text().splitlines()]


def test_a_grid_is_every_combination_and_names_say_what_varies(tmp_path):
    s = load(write(tmp_path, SHORT + """
[[grid]]
config = ["cartpole_dcoach", "cartpole_tips"]
teacher.person.error_rate = [0.0, 0.1, 0.2]
seed = { range = [0, 4] }
"""))
    assert len(s.points) == 2 * 3 * 4
    names = [p.name for p in s.points]
    assert names[0] == "cartpole_dcoach-error_rate=0-s0"
    assert "cartpole_tips-error_rate=0.2-s3" in names
    point = s.points[-1]
    assert point.config["teacher"]["person"]["error_rate"] == 0.2
    assert point.config["teacher"]["preset"] == "oracle" and point.config["episodes"] == 3
    assert point.config["algorithm"]["name"] == "tips", "the config axis picks the file"
    # The file's own keys stay where the sweep sets none.
    assert point.config["test_episodes"] == 2 and point.seed == 3
    assert {p.group for p in s.points if p.seed == 0} == {p.group for p in s.points}


def test_random_draws_are_reproducible_and_crossed_with_lists(tmp_path):
    text = SHORT + """
[[random]]
draws = 5
rng_seed = 7
"algorithm.config.error_constant" = { log_uniform = [0.1, 10.0] }
"teacher.person.delay" = { integers = [0, 3] }
seed = [0, 1]
"""
    a, b = load(write(tmp_path, text)), load(write(tmp_path, text, "again.toml"))
    assert [p.config for p in a.points] == [p.config for p in b.points]
    assert len(a.points) == 10
    constants = [p.config["algorithm"]["config"]["error_constant"] for p in a.points]
    assert constants[0::2] == constants[1::2], "each draw at both seeds"
    assert len(set(constants)) == 5 and all(0.1 <= c <= 10.0 for c in constants)
    assert all(p.config["teacher"]["person"]["delay"] in range(4) for p in a.points)


@pytest.mark.parametrize("block, said", [
    ("[[grid]]\nseed = { range = [3, 3] }", "empty range"),
    ("[[grid]]\nseed = { range = [0, 2.5] }", "range = [start, stop]"),
    ("[[grid]]\nepisodes = []", "empty list"),
    ("[[grid]]\nx = { uniform = [0, 1] }", "[[random]]"),
    ("[[random]]\ndraws = 0", "`draws` = 0"),
    ("[[random]]\ndraws = 2\nx = { log_uniform = [0, 1] }", "0 < lo"),
    ("[[grids]]\nseed = [1]", "unknown table"),
    ("[[grid]]\nconfig = [\"no_such_config\"]", "no_such_config"),
    ("[[grid]]\nseed = [1, 1]", "same name"),
    ("[base.algorithm]\nseed = { range = [0, 2] }", "axes belong in a [[grid]]"),
])
def test_a_bad_sweep_file_names_the_key(tmp_path, block, said):
    with pytest.raises(SweepError, match=None) as e:
        load(write(tmp_path, SHORT + block))
    assert said in str(e.value), e.value


def test_a_config_path_is_the_sweep_files_neighbour(tmp_path):
    (tmp_path / "mine.toml").write_text('env = "CartPole-v1"\nepisodes = 2\n')
    s = load(write(tmp_path, "[[grid]]\nconfig = [\"mine.toml\"]\nseed = [0, 1]\n"))
    assert [p.name for p in s.points] == ["mine-s0", "mine-s1"]
    assert s.points[0].config["env"] == "CartPole-v1"


def test_a_local_sweep_lands_every_run_resumes_and_reports_a_bad_point(tmp_path):
    path = write(tmp_path, SHORT + """
[[grid]]
teacher.person.error_rate = [0.0, 0.3]
seed = { range = [0, 3] }

[[grid]]
teacher.person.error_rate = 1.5
""")
    out = tmp_path / "out"
    first = sweep(str(path), "--out", str(out))
    assert first.returncode == 1, first.stderr  # the bad point fails, the others run
    assert "error_rate = 1.5 is invalid" in first.stderr
    assert "[6/6] done 6, failed 0, left 0" in first.stderr
    runs = sorted(p.stem for p in out.glob("*.mcap"))
    assert runs == sorted(f"cartpole_dcoach-error_rate={e}-s{s}"
                          for e in ("0", "0.3") for s in range(3))
    assert not list(out.glob(".*.part"))
    rows = table(out)
    assert [r["group"] for r in rows] == [
        {"teacher.person.error_rate": 0.0}, {"teacher.person.error_rate": 0.3},
        {"teacher.person.error_rate": 1.5}]
    assert list(rows[2]["failed"]) == ["cartpole_dcoach-error_rate=1.5-s0"]
    # A group's summary is the experiment's over the same seeds.
    experiment = iil.teach.experiment(
        "cartpole_dcoach", seeds=3, log=False, episodes=3, eval_episodes=2, test_episodes=2,
        teacher={"kind": "action_corrector", "preset": "oracle", "person": {"error_rate": 0.3}})
    assert rows[1]["summary"]["solved_at"]["median"] is not None
    assert [r["eval_means"] for r in rows[1]["summary"]["runs"]] == [
        [t.eval_mean for t in run.training] for run in experiment]
    assert "error_rate=0.3" in first.stdout and "solved at" in first.stdout

    stamps = {p: p.stat().st_mtime_ns for p in out.glob("*.mcap")}
    again = sweep(str(path), "--out", str(out))
    assert "0 to run, 6 complete already, 1 refused" in again.stderr, again.stderr
    assert {p: p.stat().st_mtime_ns for p in out.glob("*.mcap")} == stamps
    assert table(out) == rows

    # A lost run is run again, and its log is the same bytes (the seed decides everything).
    lost = out / "cartpole_dcoach-error_rate=0.3-s1.mcap"
    log = lost.read_bytes()
    lost.unlink()
    (out / "cartpole_dcoach-error_rate=0.3-s1.json").unlink()
    again = sweep(str(path), "--out", str(out))
    assert "1 to run, 5 complete already, 1 refused" in again.stderr, again.stderr
    assert lost.read_bytes() == log
    assert table(out) == rows

    # The report reads the output directory as it reads runs (the table is not a log).
    report = subprocess.run([sys.executable, "-m", "iil.report", str(out), "-o",
                             str(tmp_path / "report")], capture_output=True, text=True)
    assert report.returncode == 0, report.stderr
    assert "6 runs in 2 groups" in report.stdout


def test_with_a_shared_output_the_nodes_write_the_logs(tmp_path):
    path = write(tmp_path, SHORT + "[[grid]]\nseed = [0, 1, 2]\n")
    copied, shared = tmp_path / "copied", tmp_path / "shared"
    assert sweep(str(path), "--out", str(copied)).returncode == 0
    done = sweep(str(path), "--out", str(shared), "--shared")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in shared.iterdir()) == sorted(p.name for p in copied.iterdir())
    assert table(shared) == table(copied)
    for point in load(path).points:
        a, b = (iil.log.read(d / f"{point.name}.mcap") for d in (shared, copied))
        assert a.complete and a.transitions.equals(b.transitions)


def test_a_changed_sweep_under_the_same_output_is_refused(tmp_path):
    out = tmp_path / "out"
    path = write(tmp_path, SHORT + "[[grid]]\nseed = [0]\n")
    assert sweep(str(path), "--out", str(out)).returncode == 0
    path.write_text(SHORT.replace("episodes = 3", "episodes = 4") + "[[grid]]\nseed = [0]\n")
    done = sweep(str(path), "--out", str(out))
    assert done.returncode == 2 and "another config" in done.stderr, done.stderr


# The cluster: a head and a worker node, one CPU each, in a network namespace that has only
# loopback (scripts/loopback_cluster.py), token auth on.
CLUSTER_SWEEP = SHORT.replace("test_episodes = 2", "test_episodes = 150") + """
[[grid]]
teacher.person.error_rate = [0.0, 0.1, 0.2, 0.3]
teacher.person.delay = [0, 4]
seed = { range = [0, 4] }
"""


def nodes(out: pathlib.Path) -> set[str]:
    """The Ray nodes that ran the points finished in ``out``."""
    return {json.loads(p.read_text())["node"] for p in out.glob("*.json")}


@pytest.fixture
def cluster(tmp_path) -> Iterator[LoopbackCluster]:
    with LoopbackCluster(tmp_path) as c:
        yield c


def test_a_sweep_on_a_two_node_cluster_survives_a_killed_node_and_matches_the_local_one(
        tmp_path, cluster):
    path = write(tmp_path, CLUSTER_SWEEP)
    local_out, cluster_out = tmp_path / "local", tmp_path / "cluster"
    local = sweep(str(path), "--out", str(local_out))
    assert local.returncode == 0, local.stderr

    cluster.start_node()
    worker = cluster.start_node()
    assert cluster.node_addresses() == ["127.0.0.1", "127.0.0.1"]

    driver = cluster.popen("-m", "iil.sweep", str(path), "--out", str(cluster_out),
                           "--address", cluster.address, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE)
    assert driver.stderr is not None
    progress, killed_at = [], None
    for line in driver.stderr:
        progress.append(line)
        counted = re.match(r"\[(\d+)/32\] done", line)
        done = int(counted[1]) if counted else 0
        if killed_at is None and done >= 6 and len(nodes(cluster_out)) == 2:
            # Mid-sweep, once both nodes have run points: the worker's running task is
            # retried on the head.
            cluster.kill(worker)
            killed_at = done
    assert killed_at is not None and killed_at < 28, "".join(progress)
    stdout = driver.stdout.read() if driver.stdout else ""
    assert driver.wait() == 0, "".join(progress)
    assert "[32/32] done 32, failed 0, left 0" in "".join(progress)

    records = [json.loads(p.read_text()) for p in cluster_out.glob("*.json")]
    assert sorted(r["name"] for r in records) == sorted(p.name for p in load(path).points)
    assert len(list(cluster_out.glob("*.mcap"))) == 32 and not list(cluster_out.glob(".*"))
    # Runs are deterministic by seed: the same table as on this machine's local Ray.
    assert table(cluster_out) == table(local_out)
    # Ray says on the driver's stdout, before the table, that the node died (and that it
    # retries the task that was running there, when the kill caught one).
    assert "will be retried" in stdout or "marked dead" in stdout, stdout
    assert stdout[stdout.index("group "):] == local.stdout

    resumed = cluster.run("-m", "iil.sweep", str(path), "--out", str(cluster_out),
                          "--address", cluster.address, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert "0 to run, 32 complete already" in resumed.stderr


def test_baseline_points_are_checked_and_need_the_baselines_extra(tmp_path):
    path = write(tmp_path, """
[[grid]]
baselines = { algo = "ppo", env = "CartPole-v0", max_steps = 500 }
seed = [0, 1]

[[grid]]
baselines = { algo = "ppo2", env = "CartPole-v0" }

[[grid]]
baselines = { algo = "dqn", env = "Pong-v5" }
""")
    points = load(path).points
    assert [p.name for p in points] == [
        "baselines-algo=ppo-env=CartPole-v0-max_steps=500-s0",
        "baselines-algo=ppo-env=CartPole-v0-max_steps=500-s1",
        "baselines-algo=ppo2-env=CartPole-v0-s0", "baselines-algo=dqn-env=Pong-v5-s0"]
    assert points[0].is_baseline and points[0].config["baselines"]["env"] == "CartPole-v0"
    done = sweep(str(path), "--out", str(tmp_path / "out"))
    assert done.returncode == 1
    assert "`baselines.algo` = 'ppo2' is not one of" in done.stderr
    assert "`baselines.env` = 'Pong-v5' is not one of" in done.stderr
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        # Without the extra the runs fail, each saying what to install.
        assert done.stderr.count("pip install './crates/iil-py[baselines]'") >= 2, done.stderr
    else:
        name = "baselines-algo=ppo-env=CartPole-v0-max_steps=500-s0.jsonl"
        lines = (tmp_path / "out" / name).read_text()
        assert '"run"' in lines.splitlines()[-1]
