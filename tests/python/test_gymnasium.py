"""The envs through Gymnasium's API: registration, spaces, check_env, bit-for-bit rollouts."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import iil

IDS = iil.ids()


def rust_action(space: gymnasium.Space, value):
    """The same action as the Rust env takes it."""
    return int(value) if isinstance(space, gymnasium.spaces.Discrete) else value


@pytest.mark.parametrize("env_id", IDS)
def test_every_id_is_registered_under_iil(env_id):
    spec = gymnasium.spec(f"iil/{env_id}")
    raw = iil.make(env_id)
    assert spec.max_episode_steps == raw.max_episode_steps
    assert spec.reward_threshold == raw.solved_threshold


@pytest.mark.parametrize("env_id", IDS)
def test_the_static_spec_is_the_built_envs(env_id):
    spec = iil.spec(env_id)
    raw = iil.make(env_id)
    for key in ("id", "observation_space", "action_space", "max_episode_steps",
                "solved_threshold", "control_dt", "state_names", "render_modes"):
        assert spec[key] == getattr(raw, key), key
    assert gymnasium.make(f"iil/{env_id}").unwrapped.metadata["render_modes"] == spec["render_modes"]
    options = spec["options"]
    assert options and all(set(o) == {"default", "schema"} for o in options.values())
    defaults = {name: o["default"] for name, o in options.items()}
    assert iil.spec(env_id, defaults) == spec


def test_spec_takes_options_and_names_bad_ones():
    assert iil.spec("KukaReach-v0", {"observation": "vector"})["observation_space"]["kind"] == "box"
    assert iil.spec("KukaReach-v0")["options"]["width"]["default"] == 64
    with pytest.raises(ValueError, match='`width` = "wide" is not an integer'):
        iil.spec("KukaReach-v0", {"width": "wide"})
    with pytest.raises(KeyError, match="Pong-v5"):
        iil.spec("Pong-v5")


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes(env_id):
    env = gymnasium.make(f"iil/{env_id}")
    check_env(env.unwrapped, skip_render_check=False)


@pytest.mark.parametrize("env_id", IDS)
def test_spaces_are_gymnasiums(env_id):
    env = gymnasium.make(f"iil/{env_id}")
    raw = iil.make(env_id)
    obs_space, act_space = raw.observation_space, raw.action_space
    if obs_space["kind"] == "image":
        assert env.observation_space == gymnasium.spaces.Box(
            0, 255, tuple(obs_space["shape"]), np.uint8
        )
    else:
        assert isinstance(env.observation_space, gymnasium.spaces.Box)
        assert env.observation_space.dtype == np.float32
        np.testing.assert_array_equal(env.observation_space.low, np.float32(obs_space["low"]))
        np.testing.assert_array_equal(env.observation_space.high, np.float32(obs_space["high"]))
    if act_space["kind"] == "discrete":
        assert env.action_space == gymnasium.spaces.Discrete(act_space["n"])
    else:
        assert env.action_space.shape == (len(act_space["low"]),)
    obs, _ = env.reset(seed=0)
    assert obs in env.observation_space


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_loop_matches_the_rust_env_bit_for_bit(env_id):
    env = gymnasium.make(f"iil/{env_id}")
    raw = iil.make(env_id)
    env.action_space.seed(5)
    obs, _ = env.reset(seed=11)
    raw_obs, _ = raw.reset(seed=11)
    assert obs.tobytes() == raw_obs.tobytes()
    episodes = 0
    for _ in range(300):
        action = env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        raw_obs, raw_reward, raw_terminated, raw_truncated, raw_info = raw.step(
            rust_action(env.action_space, action)
        )
        assert obs.tobytes() == raw_obs.tobytes()
        assert (reward, terminated, truncated) == (raw_reward, raw_terminated, raw_truncated)
        # Under Gymnasium's TimeLimit the env inside cannot know its last step, so KUKA's end
        # figures come with every step; at the episode's end the infos are equal.
        if terminated or truncated:
            assert info == raw_info
        else:
            assert raw_info.items() <= info.items()
        if terminated or truncated:
            episodes += 1
            obs, _ = env.reset()
            raw_obs, _ = raw.reset()
            assert obs.tobytes() == raw_obs.tobytes()
    assert episodes >= 1


def test_make_passes_options_and_reset_options():
    env = gymnasium.make("iil/KukaReach-v0", observation="vector", target=2)
    assert env.observation_space.shape == (13,)
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="observation"):
        env.reset(options={"observation": "image"})
    with pytest.raises(ValueError, match="no_such_option"):
        gymnasium.make("iil/CartPole-v0", no_such_option=1)


# Gymnasium's frame sizes where Gymnasium has the env; KUKA's viewer with its camera beside it.
FRAME_SIZES = {
    "CartPole": (400, 600),
    "LunarLander": (400, 600),
    "Reacher": (480, 480),
    "KukaReach": (256, 384),
}


@pytest.mark.parametrize("env_id", iil.ids())
def test_every_env_renders_rgb_array_frames_of_gymnasiums_size(env_id):
    env = gymnasium.make(f"iil/{env_id}", render_mode="rgb_array")
    assert "rgb_array" in env.metadata["render_modes"]
    assert env.metadata["render_fps"] == round(1.0 / env.unwrapped.iil.control_dt)
    env.reset(seed=0)
    first = env.render()
    family = env_id.split("-")[0].replace("Continuous", "").replace("FixedGoal", "")
    assert first.dtype == np.uint8 and first.shape == (*FRAME_SIZES[family], 3)
    for _ in range(10):
        env.step(env.action_space.sample())
    assert not np.array_equal(env.render(), first), "the picture follows the state"


def test_kuka_draws_its_camera_beside_the_viewer():
    env = gymnasium.make("iil/KukaReach-v0", render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    frame = env.render()
    # The agent's 64×64 camera at twice its size in the top right corner of the frame.
    inset = frame[:128, 256:]
    assert np.abs(inset[::2, ::2].astype(int) - obs.astype(int)).mean() < 12


def test_a_render_mode_not_offered_is_refused_naming_the_modes():
    with pytest.raises(ValueError, match="rgb_array"):
        gymnasium.make("iil/CartPole-v0", render_mode="ansi")


@pytest.mark.parametrize("env_id", iil.ids())
def test_record_video_writes_an_episode_of_every_env(env_id, tmp_path):
    env = gymnasium.make(f"iil/{env_id}", render_mode="rgb_array", max_episode_steps=12)
    env = gymnasium.wrappers.RecordVideo(env, str(tmp_path), disable_logger=True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    env.close()
    videos = list(tmp_path.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000



def test_time_limit_is_the_ids_limit():
    env = gymnasium.make("iil/CartPole-v0")
    raw = env.unwrapped.iil
    assert raw.max_episode_steps is None, "the TimeLimit alone cuts episodes"
    env.reset(seed=0)
    steps, done = 0, False
    while not done:
        _, _, terminated, truncated, _ = env.step(raw.expert())
        steps += 1
        done = terminated or truncated
    assert (steps, truncated, terminated) == (200, True, False)


@pytest.mark.parametrize("limit", [120, 350])
def test_make_honours_max_episode_steps_below_and_above_the_ids_limit(limit):
    env = gymnasium.make("iil/CartPole-v0", max_episode_steps=limit)
    assert env.spec.max_episode_steps == limit
    env.reset(seed=0)
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(int(env.unwrapped.iil.expert()))
        assert not terminated, "the expert balances the pole"
        steps += 1
    assert steps == limit


def test_an_env_option_sets_the_step_limit_above_the_ids():
    # `max_episode_steps` as the env's own option: CartPole-v0 balanced for 350 steps.
    env = iil.envs.IilEnv("CartPole-v0", max_episode_steps=350)
    env.reset(seed=0)
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(int(env.iil.expert()))
        assert not terminated, "the expert balances the pole"
        steps += 1
    assert steps == 350


def test_the_vector_env_takes_a_step_limit():
    envs = gymnasium.make_vec("iil/CartPole-v0", num_envs=2, max_episode_steps=3)
    envs.reset(seed=0)
    truncated = [envs.step(np.zeros(2, dtype=np.int64))[3] for _ in range(3)]
    assert not truncated[1].any() and truncated[2].all()
