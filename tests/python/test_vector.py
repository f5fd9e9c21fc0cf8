"""The Rust-stepped vector env against Gymnasium's SyncVectorEnv of the same iil envs."""

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import iil
from iil.vector import IilVectorEnv

IDS = iil.ids()


def sync_of(env_id: str, n: int) -> SyncVectorEnv:
    """Gymnasium's own vectoriser over our single envs: the reference behaviour."""
    return SyncVectorEnv(
        [lambda: gymnasium.make(f"iil/{env_id}") for _ in range(n)],
        autoreset_mode=AutoresetMode.NEXT_STEP,
    )


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_uses_the_rust_vector_env(env_id):
    envs = gymnasium.make_vec(f"iil/{env_id}", num_envs=3)
    assert isinstance(envs, IilVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    reference = sync_of(env_id, 3)
    assert envs.observation_space == reference.observation_space
    assert envs.action_space == reference.action_space


@pytest.mark.parametrize(
    "env_id", ["CartPole-v1", "LunarLanderContinuous-v3", "Reacher-v5", "LunarLander-v3"]
)
def test_steps_and_autoresets_as_sync_vector_env(env_id):
    n = 4
    ours, reference = gymnasium.make_vec(f"iil/{env_id}", num_envs=n), sync_of(env_id, n)
    obs, info = ours.reset(seed=3)
    ref_obs, ref_info = reference.reset(seed=3)
    assert obs.tobytes() == ref_obs.tobytes() and info == ref_info == {}
    ours.action_space.seed(1)
    resets = 0
    for _ in range(250):
        actions = ours.action_space.sample()
        got = ours.step(actions)
        want = reference.step(actions)
        for a, b in zip(got[:4], want[:4]):
            assert a.dtype == b.dtype and a.shape == b.shape
            assert a.tobytes() == b.tobytes()
        assert got[4].keys() == want[4].keys()
        for key in got[4]:
            np.testing.assert_array_equal(got[4][key], want[4][key])
        resets += int(np.sum(got[2] | got[3]))
    assert resets >= 1


def test_seeds_may_be_a_list_and_bad_input_names_the_problem():
    envs = gymnasium.make_vec("iil/CartPole-v0", num_envs=2)
    a, _ = envs.reset(seed=[7, 8])
    b, _ = envs.reset(seed=7)
    assert a.tobytes() == b.tobytes()
    with pytest.raises(ValueError, match="seeds for 2 envs"):
        envs.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="2 actions"):
        envs.step(np.array([0, 1, 1]))
    with pytest.raises(ValueError, match="CartPole-v0"):
        envs.step(np.array([0, 5]))
    with pytest.raises(ValueError, match="num_envs"):
        iil.make_vec("CartPole-v0", 0)


def test_a_bad_action_steps_no_env():
    envs = iil.make_vec("CartPole-v0", 2)
    twin = iil.make_vec("CartPole-v0", 2)
    envs.reset(seed=0)
    twin.reset(seed=0)
    with pytest.raises(ValueError, match="index out of range"):
        envs.step(np.array([1, 7]))
    assert envs.step(np.array([0, 1]))[0].tobytes() == twin.step(np.array([0, 1]))[0].tobytes()


def test_image_batches_are_uint8():
    envs = gymnasium.make_vec("iil/KukaReach-v0", num_envs=2, width=16, height=16)
    obs, _ = envs.reset(seed=0)
    assert obs.dtype == np.uint8 and obs.shape == (2, 16, 16, 3)
    obs, *_ = envs.step(envs.action_space.sample())
    assert obs.shape == (2, 16, 16, 3)
    frames = envs.unwrapped.iil.render()
    # Each env's picture: the viewer (256 × 256) with its 16 × 16 camera beside it.
    assert len(frames) == 2 and frames[0].shape == (256, 384, 3)
