"""Teaching from Python: configs, scripted sessions, experiments and Python teachers, all on
the Rust Session loop."""

import pathlib
import threading

import numpy as np
import pytest

import iil
import iil.log
from iil.teach import Intervention, RunSummary, Session, TrainingRecord

ROOT = pathlib.Path(__file__).resolve().parents[2]


def balancer(obs, proposed, episode, step):
    """A Python teacher of CartPole from the observation alone: push towards where the pole
    falls (angle and angular velocity), correcting only a wrong proposal."""
    right = int(obs[2] + 0.5 * obs[3] > 0)
    return None if proposed == right else right


def test_config_mirrors_run_config_and_names_bad_keys():
    c = iil.teach.make_config(env="CartPole-v1", credit_delay=3, seed=4)
    d = c.to_dict()
    assert (d["env"], d["credit_delay"], d["seed"], d["episodes"]) == ("CartPole-v1", 3, 4, 50)
    resolved = c.resolve()
    assert resolved["name"] == "CartPole-v1-d-coach-action_corrector-oracle-s4"
    assert resolved["credit_delay"] == 3
    with pytest.raises(ValueError, match="episodse"):
        iil.teach.make_config(episodse=3)
    with pytest.raises(ValueError, match="teacher.kind"):
        iil.teach.make_config(algorithm={"name": "tips"}, teacher={"kind": "action_corrector"}).resolve()


def test_a_teacher_dict_is_the_scripted_teachers_table():
    session = Session(teacher={"preset": "person", "person": {"delay": 3}}, log=False)
    assert session.run_config["teacher"]["preset"] == "person"
    assert session.run_config["person"]["delay"] == 3


def test_a_toml_file_with_overrides():
    path = ROOT / "data" / "experiments" / "cartpole_tips.toml"
    c = iil.teach.make_config(path, episodes=2)
    assert c.to_dict()["algorithm"]["name"] == "tips" and c.to_dict()["episodes"] == 2
    with pytest.raises(ValueError, match="no_such.toml"):
        iil.teach.make_config(ROOT / "no_such.toml")


def test_a_shipped_config_by_name_is_its_file(tmp_path, monkeypatch):
    """Outside the repository, `run("cartpole_tips")` is data/experiments/cartpole_tips.toml:
    the same log, byte for byte (its path, relative, is in the log)."""
    experiments = ROOT / "data" / "experiments"
    assert iil.teach.configs() == sorted(f.stem for f in experiments.glob("*.toml"))
    logs = []
    for where, config in [("file", experiments / "cartpole_tips.toml"), ("name", "cartpole_tips")]:
        (tmp_path / where).mkdir()
        monkeypatch.chdir(tmp_path / where)
        summary = iil.teach.run(config, name="x", out_dir="runs", episodes=1, eval_episodes=1,
                                test_episodes=1)
        logs.append(summary.log_path.read_bytes())
    assert logs[0] == logs[1]
    with pytest.raises(ValueError, match="cartpole_tipz.* shipped config .cartpole_dcoach, "):
        iil.teach.make_config("cartpole_tipz")


def test_scripted_session_phase_by_phase_and_its_log(tmp_path):
    session = Session(episodes=3, test_episodes=2, out_dir=str(tmp_path), name="py-run")
    session.pretrain()
    records = [session.train_episode() for _ in range(3)]
    assert all(isinstance(r, TrainingRecord) for r in records)
    assert [r.episode for r in records] == [1, 2, 3]
    assert all(r.length > 0 and 0.0 <= r.feedback_rate <= 1.0 for r in records)
    test = session.test_episode()
    assert test.phase == "test" and test.feedback_count == 0
    summary = session.finish()
    assert isinstance(summary, RunSummary)
    assert summary.log_path == tmp_path / "py-run.mcap" and summary.log_path.stat().st_size > 0
    assert summary.test_returns == [test.episode_return]
    with pytest.raises(RuntimeError, match="finished"):
        session.train_episode()


def test_phases_by_hand_equal_run_and_pretraining_runs_once():
    tips = {"algorithm": {"name": "tips"}, "episodes": 2, "test_episodes": 1, "log": False}
    whole = iil.teach.run(**tips)
    session = Session(**tips)
    records = [session.train_episode(), session.train_episode()]  # pre-trains first
    session.pretrain()  # already done: nothing more
    session.test_episode()
    by_hand = session.finish()
    assert by_hand.training == records == whole.training
    assert by_hand.test_returns == whole.test_returns
    assert by_hand.pretraining_steps == whole.pretraining_steps > 0


def test_run_matches_the_rust_cli_defaults_for_a_seed():
    """The same config taught twice gives the same records: the loop is deterministic."""
    a = iil.teach.run(episodes=4, test_episodes=0, seed=1, log=False)
    b = iil.teach.run(episodes=4, test_episodes=0, seed=1, log=False)
    assert a.training == b.training and a.log_path is None
    assert len(a.training) == 4


def test_a_python_teacher_teaches_cartpole_to_the_threshold():
    calls = []

    def teacher(obs, proposed, episode, step):
        calls.append((episode, step))
        assert isinstance(obs, np.ndarray) and obs.dtype == np.float32 and obs.shape == (4,)
        assert proposed in (0, 1)
        return balancer(obs, proposed, episode, step)

    summary = iil.teach.run(episodes=10, test_episodes=20, teacher=teacher, log=False)
    assert summary.solved_at is not None and summary.solved_at <= 10, summary.training
    assert summary.test_mean >= 195.0
    # The callable saw every taught step, episode by episode, counted from 0.
    lengths = [r.length for r in summary.training]
    assert len(calls) == sum(lengths)
    assert calls[0] == (0, 0) and calls[lengths[0]] == (1, 0)


def test_no_feedback_teaches_nothing():
    summary = iil.teach.run(episodes=3, test_episodes=0, teacher=lambda *a: None, log=False)
    assert all(r.feedback_rate == 0.0 and r.policy_updates == 0 for r in summary.training)
    assert summary.solved_at is None


def test_an_intervening_python_teacher_drives_hg_dagger():
    def teacher(obs, proposed, episode, step):
        right = int(obs[2] + 0.5 * obs[3] > 0)
        return None if proposed == right else Intervention(right)

    summary = iil.teach.run(
        algorithm={"name": "hg-dagger"}, episodes=3, test_episodes=0, teacher=teacher, log=False
    )
    # Every executed action is the balancer's, so the taught episodes last.
    assert all(r.feedback_rate > 0.0 and r.episode_return >= 195.0 for r in summary.training)


def test_h_lists_are_state_corrections_for_tips_and_action_corrections_for_d_coach():
    seen = []

    def state_teacher(obs, proposed, episode, step):
        # φ of CartPole is the pole tip's velocity: ask it to move where the pole leans.
        return [1.0 if obs[2] > 0 else -1.0] if step % 2 == 0 else [None]

    tips = iil.teach.run(
        algorithm={"name": "tips"}, episodes=2, test_episodes=0, teacher=state_teacher, log=False
    )
    assert tips.pretraining_steps > 0
    # Feedback at the even steps only: [None] corrects nothing and is no feedback.
    for r in tips.training:
        assert r.feedback_rate == ((r.length + 1) // 2) / r.length and r.policy_updates > 0

    def action_teacher(obs, proposed, episode, step):
        seen.append(proposed)
        return np.array([1.0, 0.0], dtype=np.float32)

    reacher = iil.teach.run(
        env="Reacher-v5", episodes=1, test_episodes=0, teacher=action_teacher, log=False
    )
    assert reacher.training[0].feedback_rate == 1.0
    assert all(p.dtype == np.float32 and p.shape == (2,) for p in seen)


def test_a_teachers_exception_reaches_the_caller():
    def teacher(obs, proposed, episode, step):
        if step == 5:
            raise KeyError("the teacher broke")
        return None

    with pytest.raises(KeyError, match="the teacher broke"):
        iil.teach.run(episodes=2, test_episodes=0, teacher=teacher, log=False)
    with pytest.raises(TypeError, match="expected None"):
        iil.teach.run(episodes=1, test_episodes=0, teacher=lambda *a: "left", log=False)


def test_a_teacher_calling_back_into_its_session_is_refused():
    holder = {}

    def teacher(obs, proposed, episode, step):
        holder["session"].train_episode()

    holder["session"] = Session(episodes=1, test_episodes=0, teacher=teacher, log=False)
    with pytest.raises(RuntimeError, match="busy"):
        holder["session"].train_episode()


def test_the_gil_is_released_while_rust_teaches():
    """A Python thread keeps running while a scripted session teaches."""
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    thread = threading.Thread(target=count)
    thread.start()
    session = Session(episodes=3, test_episodes=0, log=False)
    before = len(ticks)
    session.run()
    during = len(ticks) - before
    stop.set()
    thread.join()
    # Holding the GIL, the thread could tick at most once (a switch before the call).
    assert during >= 2


def test_experiment_runs_every_seed_in_order():
    runs = iil.teach.experiment(episodes=2, test_episodes=0, seeds=3, jobs=2, log=False)
    names = [r.name for r in runs]
    assert names == [f"CartPole-v0-d-coach-action_corrector-oracle-s{s}" for s in range(3)]
    single = iil.teach.run(episodes=2, test_episodes=0, seed=2, log=False)
    assert runs[2].training == single.training


def test_a_second_run_of_the_same_name_keeps_the_first_log(tmp_path):
    short = {"episodes": 1, "eval_episodes": 1, "test_episodes": 1, "out_dir": str(tmp_path)}
    first = iil.teach.run(name="again", **short)
    kept = first.log_path.read_bytes()
    with pytest.warns(UserWarning, match=r"again\.mcap exists .*this run logs to .*again-1\.mcap"):
        second = iil.teach.run(name="again", seed=1, **short)
    assert first.log_path == tmp_path / "again.mcap" and first.log_path.read_bytes() == kept
    assert second.log_path == tmp_path / "again-1.mcap" and iil.log.read(second.log_path).complete
    # An experiment's runs too: each keeps the earlier run's file.
    with pytest.warns(UserWarning, match=r"this run logs to .*again-s0-1\.mcap"):
        iil.teach.experiment(name="again", seeds=1, **short)
        (rerun,) = iil.teach.experiment(name="again", seeds=1, **short)
    assert rerun.log_path == tmp_path / "again-s0-1.mcap"


def test_zero_and_none_leave_a_component_uncorrected(tmp_path):
    def teacher(obs, proposed, episode, step):
        return [1.0, None] if step % 2 == 0 else [0.0, None]

    summary = iil.teach.run(
        env="LunarLanderContinuous-v3", episodes=1, eval_episodes=1, test_episodes=0,
        teacher=teacher, out_dir=str(tmp_path),
    )
    train = iil.log.read(summary.log_path).transitions.query("phase == 'train'")
    corrected = train[train.feedback_kind.notna()]
    # Only the even steps are corrected, in the main engine alone: the lateral one keeps the
    # agent's value.
    assert (corrected.step % 2 == 0).all() and len(corrected) == (len(train) + 1) // 2
    for _, t in corrected.iterrows():
        assert list(t.feedback_h) == [1.0, None]
        assert t.label[1] == t.proposed[1]


def test_a_correction_for_an_algorithm_of_interventions_is_refused_in_python_terms():
    def teacher(obs, proposed, episode, step):
        return [1.0]

    with pytest.raises(TypeError, match=r"learns from interventions: return iil\.Intervention"):
        iil.teach.run(algorithm={"name": "hg-dagger"}, episodes=1, test_episodes=0,
                      teacher=teacher, log=False)


def test_errors_speak_python_not_rust_types():
    with pytest.raises(ValueError, match=r"expected an algorithm table: \{ name = \"d-coach\"") as e:
        iil.teach.run(algorithm="d-coach", episodes=1, log=False)
    assert "AlgorithmChoice" not in str(e.value)

    def teacher(obs, proposed, episode, step):
        return [1.0]

    with pytest.raises(TypeError, match=r"an int in 0\.\.2") as e:
        iil.teach.run(episodes=1, test_episodes=0, teacher=teacher, log=False)
    assert "Shift" not in str(e.value) and "Discrete {" not in str(e.value)
