"""`python -m iil.report` turns the logs of `iil-teach run` into figures and a table; the
pieces (grouping, curves, start conditions, the table) measured on their own."""

import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

import iil.log
from binaries import ROOT, iil_teach
from iil.report import curves, groups, initial_states, table
from iil.report.runs import load

BUDGET = ["--episodes", "3", "--test-episodes", "15"]
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """D-COACH with seeds 0 and 1 (one group), TIPS with seed 0, D-COACH taught and tested from
    two narrower starts (an interval ±0.01 and the fixed zero state), and D-COACH taught as
    usual and tested on ±0.002 (scenario 2's `test_env_options`, 10 test episodes)."""
    d = tmp_path_factory.mktemp("runs")
    for seed in ("0", "1"):
        iil_teach("run", *BUDGET, "--seed", seed, "--out", str(d))
    iil_teach("run", *BUDGET, "--algo", "tips", "--seed", "0", "--out", str(d))
    for name, options in [("narrow", "init_range = 0.01"),
                          ("zero", "initial_state = [0.0, 0.0, 0.0, 0.0]")]:
        config = d / f"{name}.toml"
        config.write_text(f'env = "CartPole-v0"\nname = "{name}"\n[env_options]\n{options}\n')
        iil_teach("run", "--config", str(config), *BUDGET, "--seed", "0", "--out", str(d))
    iil_teach("run", "--episodes", "3", "--test-episodes", "10", "--seed", "0",
              "--name", "tested", "--test-env-options", '{"init_range": 0.002}',
              "--out", str(d))
    return d


def test_report_writes_its_figures_and_table(runs, tmp_path):
    out = tmp_path / "report"
    done = subprocess.run([sys.executable, "-m", "iil.report", str(runs), "-o", str(out)],
                          cwd=ROOT, check=True, capture_output=True, text=True)
    assert "6 runs in 5 groups" in done.stdout
    readme = (out / "README.md").read_text()
    figures = sorted(out.glob("*.png"))
    names = {f.name for f in figures}
    assert {"learning_curves.png", "feedback_rate.png", "training_returns.png",
            "test_returns.png", "initial_states.png"} <= names
    # One scatter per group whose test episodes start in an interval (not the zero state).
    assert len([n for n in names if n.startswith("initial_state_scatter_")]) == 4
    # A strip of replayed frames per group.
    assert len([n for n in names if n.startswith("episodes_")]) == 5
    for f in figures:
        assert f.read_bytes()[:8] == PNG and f.stat().st_size > 10_000, f
        assert f"]({f.name})" in readme
    rows = [line for line in readme.splitlines() if line.startswith("| CartPole-v0")]
    assert len(rows) == 5
    dcoach = next(r for r in rows if r.startswith("| CartPole-v0 d-coach action_corrector "
                                                  "oracle test_episodes=15 |"))
    cells = [c.strip() for c in dcoach.strip("|").split("|")]
    assert cells[1] == "0, 1"
    two = [load(p) for p in sorted(runs.glob("*d-coach*oracle-s*.mcap"))]
    assert cells[2] == f"{sum(r.solved_at is not None for r in two)}/2"
    assert cells[7] == "30"  # test episodes over both seeds
    assert cells[9].startswith("thesis: human trials median 9")
    tests = [np.mean(iil.log.read(r.path).episodes.query("phase == 'test'")["return"])
             for r in two]
    for r in two:
        train = iil.log.read(r.path).episodes.query("phase == 'train'").sort_values("episode")
        np.testing.assert_array_equal(r.train_returns, train["return"])
        assert r.train_returns.size == 3
    assert cells[6] == f"{np.median(tests):.1f} ({min(tests):.1f}–{max(tests):.1f})"
    labels = {r.split("|")[1].strip() for r in rows}
    assert ("CartPole-v0 d-coach action_corrector oracle env_options.init_range=0.01 "
            "test_episodes=15") in labels


def test_report_of_nothing_is_an_error(tmp_path):
    done = subprocess.run([sys.executable, "-m", "iil.report", str(tmp_path), "-o",
                           str(tmp_path / "r")], capture_output=True, text=True)
    assert done.returncode == 2 and "no .mcap or .jsonl files" in done.stderr


def test_groups_are_configurations_and_conditions_pool_by_env_options(runs):
    loaded = [load(p) for p in sorted(runs.glob("*.mcap"))]
    found = groups.group_runs(loaded)
    sizes = {g.label: [r.seed for r in g.runs] for g in found}
    assert sizes["CartPole-v0 d-coach action_corrector oracle test_episodes=15"] == [0, 1]
    assert sizes["CartPole-v0 tips state_corrector oracle"] == [0]
    series = {g.series for g in found}
    assert series == {"CartPole-v0 d-coach action_corrector oracle",
                      "CartPole-v0 tips state_corrector oracle"}
    dcoach = [r for g in found if g.series.startswith("CartPole-v0 d-coach") for r in g.runs]
    pooled = initial_states.by_condition(dcoach)
    assert [p.condition.label for p in pooled] == ["±0.05 (default)", "±0.01", "±0.002",
                                                   "s0 = (0, 0, 0, 0)"]
    assert [p.returns.size for p in pooled] == [30, 15, 10, 15]
    assert [p.runs for p in pooled] == [2, 1, 1, 1]
    assert np.max(np.abs(next(r for r in dcoach if r.name == "tested").test_starts)) <= 0.002
    # The fixed start and a frozen policy: one deterministic return.
    assert np.unique(pooled[3].returns).size == 1


def test_start_conditions():
    rng = np.random.default_rng(0)
    interval = rng.uniform(-0.05, 0.05, size=(500, 4))
    assert initial_states.condition(interval, {}).label == "±0.05 (default)"
    assert initial_states.condition(interval, {"init_range": 0.05}).label == "±0.05"
    assert initial_states.condition(np.zeros((3, 4)), {}).label == "s0 = (0, 0, 0, 0)"
    one = initial_states.condition(interval[:1], {"initial_state": [1, 2, 3, 4]})
    assert one.kind == 1
    assert initial_states.condition(np.empty((0, 0)), {}) is None
    order = sorted([initial_states.condition(interval * s, {"init_range": 0.05 * s})
                    for s in (0.01, 1.0, 0.1)] + [initial_states.condition(np.zeros((2, 4)), {})])
    assert [c.label for c in order] == ["±0.05", "±0.005", "±0.0005", "s0 = (0, 0, 0, 0)"]
    assert initial_states.condition(interval * 0.9, {}).label == "±0.05 (default)"
    fixed = sorted(initial_states.condition(np.full((2, 4), v), {}) for v in (0.05, -0.0, -0.02))
    assert [c.label for c in fixed] == ["s0 = (-0.02, -0.02, -0.02, -0.02)",
                                        "s0 = (0, 0, 0, 0)", "s0 = (0.05, 0.05, 0.05, 0.05)"]


def test_smoothing_and_bands():
    np.testing.assert_allclose(curves.smooth(np.array([1.0, 3.0, 5.0, 7.0]), 2),
                               [1.0, 2.0, 4.0, 6.0])
    np.testing.assert_allclose(curves.smooth(np.array([2.0, 4.0]), 5), [2.0, 3.0])
    with pytest.raises(ValueError, match="window"):
        curves.smooth(np.ones(3), 0)
    b = curves.band([np.array([0.0, 10.0, 20.0]), np.array([2.0, 14.0])])
    np.testing.assert_array_equal(b.episode, [1, 2, 3])
    np.testing.assert_allclose(b.mean, [1.0, 12.0, 20.0])
    np.testing.assert_allclose(b.std, [1.0, 2.0, 0.0])
    np.testing.assert_array_equal(b.runs, [2, 2, 1])


def test_labels_name_what_tells_twin_configurations_apart():
    def run(config):
        return _FakeRun(config)

    base = {"env": "E", "algorithm": {"name": "a"}, "teacher_kind": "t",
            "teacher": {"preset": "p"}, "credit_delay": 0, "seed": 0, "name": "x"}
    other = {**base, "credit_delay": 10, "seed": 1, "name": "y"}
    labels = sorted(g.label for g in groups.group_runs([run(base), run(other), run(base)]))
    assert labels == ["E a t p credit_delay=0", "E a t p credit_delay=10"]
    # A preset override (`teacher.person`) is named by its resolved value (`person`) alone.
    zone = [{**base, "teacher": {"preset": "p", "person": {"dead_zone": z}},
             "person": {"dead_zone": z, "p0": 0.6}} for z in (0.01, 0.1)]
    labels = sorted(g.label for g in groups.group_runs([run(c) for c in zone]))
    assert labels == ["E a t p person.dead_zone=0.01", "E a t p person.dead_zone=0.1"]
    # A run taught through the daemon is labelled by its client, apart from the config's teacher.
    served = [_FakeRun(base, "iil-teach tui"), _FakeRun(base)]
    labels = sorted(g.label for g in groups.group_runs(served))
    assert labels == ["E a by iil-teach tui", "E a t p"]
    assert re.fullmatch(r"[A-Za-z0-9.=_-]+",
                        groups.group_runs([run({**base, "env_options": {"x": [1, 2]}})])[0].slug)


class _FakeRun:
    """The fields of `Run` that grouping reads."""

    def __init__(self, config, client=None):
        self.config, self.seed, self.name = config, config["seed"], config["name"]
        self.client = client


def test_median_range():
    assert table.median_range([3.0, None, 1.0, 2.0]) == "2.0 (1.0–3.0)"
    assert table.median_range([4.0], "g") == "4"
    assert table.median_range([None]) == "-"


def test_labels_name_f32_config_values_in_their_shortest_digits() -> None:
    flat = groups._flatten({"person": {"dead_zone": 0.009999999776482582,
                                       "e": [0.15000000596046448, 1]},
                            "init_range": 0.1, "name": "x"})
    assert flat == {"person.dead_zone": "0.01", "person.e": "[0.15,1]", "init_range": "0.1",
                    "name": '"x"'}


def _baseline_lines(algo, seed, evaluations, threshold=195.0):
    """The JSON lines `python -m iil.baselines` writes for one seed: `(env_steps, mean)` per
    evaluation, then its `run` line."""
    lines = [{"algo": algo, "env": "CartPole-v0", "seed": seed, "episode": i + 1,
              "env_steps": steps, "train_return": 0.0, "returns": [mean], "mean": mean,
              "solved": mean >= threshold} for i, (steps, mean) in enumerate(evaluations)]
    solved = next((steps for steps, mean in evaluations if mean >= threshold), None)
    lines.append({"run": {"algo": algo, "env": "CartPole-v0", "seed": seed,
                          "threshold": threshold, "steps_to_solve": solved}})
    return lines


def test_baselines_are_drawn_beside_the_taught_runs(runs, tmp_path):
    import json
    jsonl = tmp_path / "ppo-CartPole-v0.jsonl"
    lines = (_baseline_lines("ppo", 0, [(100, 20.0), (900, 196.0)])
             + _baseline_lines("ppo", 1, [(300, 50.0), (2000, 120.0)])
             + [{"summary": {"runs": 2}}])
    jsonl.write_text("".join(json.dumps(line) + "\n" for line in lines))
    from iil.report import load_baselines
    loaded = load_baselines(jsonl)
    assert [(b.seed, b.steps_to_solve, b.env_steps.tolist()) for b in loaded] == [
        (0, 900, [100, 900]), (1, None, [300, 2000])]
    out = tmp_path / "report"
    done = subprocess.run([sys.executable, "-m", "iil.report", str(runs), str(jsonl),
                           "-o", str(out)], cwd=ROOT, check=True, capture_output=True, text=True)
    assert "6 runs in 5 groups and 2 RL baseline runs" in done.stdout
    assert "15 figures" in done.stdout  # 10, and a strip of frames per group
    png = out / "env_steps.png"
    assert png.read_bytes()[:8] == PNG and png.stat().st_size > 10_000
    readme = (out / "README.md").read_text()
    assert "| PPO (RL) | CartPole-v0 | 0, 1 | 1/2 | 900 | 158.0 (120.0–196.0) |" in readme
    # A taught run's steps count its pre-training stage (TIPS) and its taught episodes.
    tips = load(next(runs.glob("*tips*.mcap")))
    assert tips.pretrain_steps > 0
    assert tips.env_steps[0] == tips.pretrain_steps + tips.train_lengths[0]


def test_baselines_without_a_run_line_are_an_error(tmp_path):
    from iil.log import LogError
    from iil.report import load_baselines
    cut = tmp_path / "cut.jsonl"
    cut.write_text('{"algo": "ppo", "env": "CartPole-v0", "seed": 0, "env_steps": 5, '
                   '"mean": 1.0}\n')
    with pytest.raises(LogError, match="no `run` line"):
        load_baselines(cut)
    (tmp_path / "bad.jsonl").write_text("{not json\n")
    with pytest.raises(LogError, match="bad.jsonl:1: not a JSON line"):
        load_baselines(tmp_path / "bad.jsonl")


def test_logs_read_in_parallel_report_as_read_one_by_one_and_their_cuts_warn(runs, tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    for f in sorted(runs.glob("*.mcap")):
        (logs / f.name).write_bytes(f.read_bytes())
    cut = logs / "cut.mcap"
    whole = next(iter(sorted(runs.glob("*tips*.mcap")))).read_bytes()
    cut.write_bytes(whole[: len(whole) // 2])
    readmes = []
    for jobs in ("1", "2"):
        out = tmp_path / f"report-{jobs}"
        done = subprocess.run([sys.executable, "-m", "iil.report", str(logs), "-o", str(out),
                               "--jobs", jobs], cwd=ROOT, check=True, capture_output=True,
                              text=True)
        assert "7 runs in 5 groups" in done.stdout  # the cut copy joins its seed's group
        assert f"warning: {cut} is incomplete" in done.stderr
        assert "read 7/7 logs" in done.stderr
        readmes.append((out / "README.md").read_text().replace(str(out), "OUT"))
    assert readmes[0] == readmes[1]
    assert "(cut)" in readmes[0]


def test_a_bad_jobs_count_is_named():
    done = subprocess.run([sys.executable, "-m", "iil.report", "x.mcap", "-o", "r", "--jobs",
                           "0"], capture_output=True, text=True)
    assert done.returncode == 2 and "--jobs must be >= 1, got 0" in done.stderr


def test_a_band_shades_no_further_than_the_runs_reached():
    # Two runs at the step limit and one below it: mean ± std would shade above 200.
    b = curves.band([np.array([200.0, 200.0]), np.array([200.0, 200.0]), np.array([140.0, 200.0])])
    assert b.mean[0] + b.std[0] > 200.0
    assert b.high[0] == 200.0 and b.low[0] == pytest.approx(b.mean[0] - b.std[0])
    assert b.low[1] == b.high[1] == 200.0


def test_every_figure_gives_an_algorithm_one_colour():
    from iil.report import figures

    styles = figures._styles(["tips", "d-coach", "tips", "sac"])
    assert [c for c, _ in styles] == ["C1", "C0", "C1", "C4"]
    # Two groups of one algorithm in a panel: one colour, two line styles.
    assert styles[0][1] != styles[2][1]
    assert figures.color_of("D-COACH") == figures.color_of("d-coach")


def test_test_returns_all_equal_are_a_dot_not_a_flat_box():
    from matplotlib.figure import Figure

    from iil.report import figures

    ax = Figure().subplots()
    figures._boxes(ax, [np.full(50, 200.0), np.array([120.0, 180.0, 200.0])], ["solved", "mixed"])
    dots = [line for line in ax.lines if line.get_marker() == "D"]
    assert len(dots) == 1 and list(dots[0].get_xdata()) == [1]
    assert any("all 200" in t.get_text() for t in ax.texts)
    # The one box is the second sample's: its median line sits at 180.
    medians = [line for line in ax.lines if line.get_marker() != "D"
               and len(set(line.get_ydata())) == 1 and line.get_ydata()[0] == 180.0]
    assert medians


def test_a_strip_shows_the_first_solved_last_and_a_test_episode():
    from iil.report import figures
    from iil.report.runs import Run

    def run(evals, tests):
        n = len(evals)
        return Run(pathlib.Path("x.mcap"), "x", 0, {}, None, True, np.zeros(n),
                   np.array(evals), np.zeros(n), np.full(n, 10), np.zeros(n), 0,
                   np.zeros(tests), np.zeros((tests, 4)))

    assert figures.strip_episodes(run([False, True, True, True], 2)) == [
        ("first training episode", "train", 0), ("solved at episode 2", "train", 1),
        ("last training episode (4)", "train", 3), ("first test episode", "test", 0)]
    # Never solved, no test phase, one episode: the first alone.
    assert figures.strip_episodes(run([False], 0)) == [("first training episode", "train", 0)]
