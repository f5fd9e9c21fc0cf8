"""`iil.log.frames` replays a logged episode into a numpy array of pictures with the overlays:
a frame per state, the same pixels as `iil-teach render`'s lossless WebP, the correction's
arrow on the steps with feedback; a log the env does not reproduce raises NotReplayableError."""

import json

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer
from PIL import Image, ImageSequence

import iil.log
from binaries import iil_teach

BUDGET = ["--episodes", "2", "--eval-episodes", "1", "--test-episodes", "1"]
#: The colour of the teacher's correction arrows (`iil_teach::replay::CORRECTION`).
CORRECTION = (255, 0, 255)


@pytest.fixture(scope="module")
def cartpole(tmp_path_factory):
    d = tmp_path_factory.mktemp("replay")
    iil_teach("run", *BUDGET, "--out", str(d))
    (path,) = d.glob("*.mcap")
    return path


def correction_pixels(frame):
    return int(np.all(frame == CORRECTION, axis=-1).sum())


def test_the_last_training_episode_has_a_frame_per_state(cartpole):
    log = iil.log.read(cartpole)
    train = log.episodes.query("phase == 'train'")
    frames = iil.log.frames(cartpole)
    assert frames.dtype == np.uint8
    assert frames.shape == (train["length"].iloc[-1] + 1, 400, 600, 3)
    # The cart and pole move: consecutive frames differ.
    assert (frames[1] != frames[0]).any()
    solved_at = log.evaluations.query("solved")["after_episode"].iloc[0]
    solved = iil.log.frames(cartpole, solved=True)
    assert len(solved) == train.query("episode == @solved_at")["length"].iloc[0] + 1
    small = iil.log.frames(cartpole, phase="test", episode=0, size=(300, 200))
    test = log.episodes.query("phase == 'test'")
    assert small.shape == (test["length"].iloc[0] + 1, 200, 300, 3)


def test_the_frames_are_those_of_iil_teach_render(cartpole, tmp_path):
    video = tmp_path / "episode.webp"
    iil_teach("render", str(cartpole), "--episode", "0", "-o", str(video))
    frames = iil.log.frames(cartpole, episode=0)
    with Image.open(video) as webp:
        decoded = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(webp)]
    assert len(decoded) == len(frames)
    assert all((d == f).all() for d, f in zip(decoded, frames))


def test_the_correction_arrow_is_on_the_steps_with_feedback(cartpole):
    log = iil.log.read(cartpole)
    steps = log.transitions.query("phase == 'train' and episode == 0")
    frames = iil.log.frames(cartpole, episode=0)
    corrected = steps["feedback_kind"].notna().to_numpy()
    assert corrected.any() and not corrected.all()
    pixels = np.array([correction_pixels(f) for f in frames[:-1]])
    assert (pixels[corrected] > 50).all()
    assert (pixels[~corrected] == 0).all()


def tampered(path, out):
    """A copy of the log at `path` with training episode 1's executed action at step 5 the
    other CartPole push."""
    with open(path, "rb") as f, open(out, "wb") as g:
        reader = make_reader(f)
        writer = Writer(g)
        writer.start(profile="", library="test")
        channels = {}
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, record.metadata)
        for schema, channel, message in reader.iter_messages():
            if channel.id not in channels:
                schema_id = writer.register_schema(schema.name, schema.encoding, schema.data)
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schema_id, channel.metadata)
            data = message.data
            if channel.topic == "/iil/transition":
                t = json.loads(data)
                if (t["phase"], t["episode"], t["step"]) == ("train", 1, 5):
                    t["executed"] = 1 - t["executed"]
                    data = json.dumps(t).encode()
            writer.add_message(channels[channel.id], message.log_time, data,
                               message.publish_time, message.sequence)
        writer.finish()
    return out


def test_a_log_the_env_does_not_reproduce_is_refused(cartpole, tmp_path):
    bad = tampered(cartpole, tmp_path / "tampered.mcap")
    # The episode before the change replays; the changed one parts from the env at the step
    # after the changed action.
    assert len(iil.log.frames(bad, episode=0)) == len(iil.log.frames(cartpole, episode=0))
    with pytest.raises(iil.log.NotReplayableError, match="train episode 1, step 6"):
        iil.log.frames(bad)
    assert issubclass(iil.log.NotReplayableError, ValueError)


def test_bad_choices_are_value_errors(cartpole):
    with pytest.raises(ValueError, match="no finished train episode 9"):
        iil.log.frames(cartpole, episode=9)
    with pytest.raises(ValueError, match="unknown phase"):
        iil.log.frames(cartpole, phase="warmup")
    with pytest.raises(ValueError, match="size"):
        iil.log.frames(cartpole, size=(0, 100))
    with pytest.raises(ValueError, match="not both"):
        iil.log.frames(cartpole, episode=0, solved=True)
    with pytest.raises(OSError):
        iil.log.frames(cartpole.with_name("missing.mcap"))
