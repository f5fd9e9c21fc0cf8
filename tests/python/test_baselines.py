"""The RL baselines' protocol bookkeeping (no stable-baselines3 needed): env steps and
episodes counted on the training env, an evaluation after each training episode, the first
one at the threshold."""

import gymnasium as gym
import pytest

from iil.baselines import EpisodeRecorder, Progress, evaluate
from iil.baselines.__main__ import summary
from iil.baselines.envs import EnvNotRegistered, make
from iil.baselines.hyperparameters import hyperparameters


def test_progress_finds_the_first_evaluation_at_the_threshold():
    p = Progress(threshold=195.0)
    with pytest.raises(ValueError, match="no training episode"):
        p.evaluated([200.0])
    for episode, (length, evaluation) in enumerate(
            [(20, [10.0] * 9), (50, [195.0] * 8 + [194.0]), (200, [195.0] * 9), (200, [1.0])],
            start=1):
        for _ in range(length):
            p.step()
        p.episode_end(float(length))
        e = p.evaluated(evaluation)
        assert (e.episode, e.env_steps, e.train_return) == (episode, p.env_steps, length)
    assert [e.solved for e in p.evaluations] == [False, False, True, False]
    assert p.solved_at is p.evaluations[2]
    assert (p.solved_at.episode, p.solved_at.env_steps) == (3, 270)
    assert p.evaluations[1].mean == pytest.approx(194.888, abs=1e-3)
    assert p.best is p.evaluations[2]  # the first of the highest means


def test_the_best_evaluation_of_a_run_that_never_reaches_the_threshold():
    p = Progress(threshold=200.0)
    assert p.best is None
    for evaluation in ([-150.0], [40.0, 60.0], [-20.0], [50.0]):
        p.step()
        p.episode_end(0.0)
        p.evaluated(evaluation)
    assert p.solved_at is None
    assert (p.best.mean, p.best.episode, p.best.env_steps) == (50.0, 2, 2)


def test_the_recorder_counts_the_training_envs_steps_and_episodes():
    p = Progress(threshold=0.0)
    env = EpisodeRecorder(gym.make("CartPole-v1"), p)
    env.reset(seed=0)
    steps, episodes, length = 0, 0, 0
    while episodes < 3:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        steps, length = steps + 1, length + 1
        if terminated or truncated:
            episodes += 1
            assert p.last_return == length  # reward 1 per step
            length = 0
            env.reset()
    assert (p.env_steps, p.episodes, p.unevaluated) == (steps, 3, 3)


def test_evaluate_runs_one_whole_episode_per_env_side_by_side():
    def left(obs):
        assert obs.ndim == 2 and obs.shape[1] == 4  # a batch of the running episodes
        return [0] * len(obs)

    envs = [gym.make("CartPole-v1") for _ in range(9)]
    returns = evaluate(left, envs, seed=1)
    assert len(returns) == 9
    assert all(5 <= r < 100 for r in returns)  # always pushing left drops the pole quickly
    assert len(set(returns)) > 1  # the envs start apart (seeds 1..9)
    alone = [evaluate(left, [gym.make("CartPole-v1")], seed=1 + i)[0] for i in range(9)]
    assert returns == alone  # stepping side by side changes no episode


def test_an_unregistered_env_is_a_clear_error():
    with pytest.raises(EnvNotRegistered, match="iil/NoSuchEnv-v0 is not a registered"):
        make("NoSuchEnv-v0")


def test_hyperparameters_and_summary():
    assert hyperparameters("ppo", "CartPole-v0").n_envs == 8
    assert hyperparameters("sac", "LunarLanderContinuous-v3").source.startswith("stable")
    with pytest.raises(ValueError, match="unknown algorithm"):
        hyperparameters("trpo", "CartPole-v0")
    runs = [{"solved": True, "steps_to_solve": 1000, "episodes_to_solve": 10, "best_mean": 200},
            {"solved": False, "steps_to_solve": None, "episodes_to_solve": None,
             "best_mean": 12.5},
            {"solved": True, "steps_to_solve": 3000, "episodes_to_solve": 20, "best_mean": 199}]
    s = summary(runs)
    assert (s["runs"], s["solved"]) == (3, 2)
    assert s["steps_to_solve"] == {"median": 2000.0, "min": 1000, "max": 3000}
    assert s["best_mean"] == {"median": 199.0, "min": 12.5, "max": 200}
    assert summary(runs[1:2])["episodes_to_solve"] is None
