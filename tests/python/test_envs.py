"""The Rust envs through the Python bindings: every registered id, the same contract."""

import numpy as np
import pytest

import iil

IDS = iil.ids()


def random_action(env: iil.Env, rng: np.random.Generator):
    space = env.action_space
    if space["kind"] == "discrete":
        return int(rng.integers(space["n"]))
    low, high = np.array(space["low"]), np.array(space["high"])
    return rng.uniform(low, high).astype(np.float32)


def rollout(env_id: str, seed: int, steps: int = 60) -> list[np.ndarray]:
    env = iil.make(env_id)
    rng = np.random.default_rng(1234)
    obs, _ = env.reset(seed=seed)
    path = [obs]
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(random_action(env, rng))
        path.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
            path.append(obs)
    return path


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_trajectory_bitwise(env_id):
    a, b = rollout(env_id, seed=7), rollout(env_id, seed=7)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.tobytes() == y.tobytes()


@pytest.mark.parametrize("env_id", IDS)
def test_different_seeds_differ(env_id):
    a, b = rollout(env_id, seed=1), rollout(env_id, seed=2)
    assert any(x.tobytes() != y.tobytes() for x, y in zip(a, b))


@pytest.mark.parametrize("env_id", IDS)
def test_observations_match_the_declared_space(env_id):
    env = iil.make(env_id)
    obs, info = env.reset(seed=0)
    space = env.observation_space
    assert info == {}
    if space["kind"] == "image":
        assert obs.dtype == np.uint8 and obs.shape == tuple(space["shape"])
    else:
        assert obs.dtype == np.float32 and obs.shape == (len(space["low"]),)
    assert env.state().shape == (len(env.state_names),)


@pytest.mark.parametrize("env_id", IDS)
def test_bad_action_raises_value_error_naming_env_and_value(env_id):
    env = iil.make(env_id)
    env.reset(seed=0)
    bad = 10**6 if env.action_space["kind"] == "discrete" else [float("nan")] * 7
    with pytest.raises(ValueError, match=env_id):
        env.step(bad)


@pytest.mark.parametrize("env_id", IDS)
def test_clone_is_a_snapshot(env_id):
    env = iil.make(env_id)
    env.reset(seed=3)
    twin = env.clone()
    action = env.expert()
    assert env.step(action)[0].tobytes() == twin.step(action)[0].tobytes()


def test_unknown_id_lists_the_known_ones():
    with pytest.raises(KeyError, match="known ids"):
        iil.make("NoSuchEnv-v9")


@pytest.mark.parametrize("env_id", IDS)
def test_unknown_option_names_the_key(env_id):
    with pytest.raises(ValueError, match="no_such_option"):
        iil.make(env_id, {"no_such_option": 1})
