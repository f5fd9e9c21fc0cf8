"""The official Python `mcap` reader opens iil's logs, finished or cut: run with pytest.

Runs the example `sample_log` of the release build to write sample logs and compares what
Python reads (through `iil.log`, the package's reader) with what `iil-teach inspect --json`
reports.
"""

import json

import numpy as np
import pytest

import iil.log
from binaries import iil_teach, inspect, release_binary, run
from read_mcap import read, read_indexed


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    run(release_binary("examples", "sample_log"), str(d))
    return d


def test_complete_log_reads_and_validates(logs):
    s = read(logs / "complete.mcap")
    assert s["complete"]
    assert s["channels"] == {"/iil/camera": 2, "/iil/episode": 3, "/iil/evaluation": 3,
                             "/iil/feedback": 36, "/iil/transition": 360}
    config = s["metadata"]["iil.config"]
    assert json.loads(config["config"])["env"] == "CartPole-v0"
    assert config["seed"] == "0"
    assert s["attachments"][0]["name"] == "policy.safetensors"
    assert s["attachments"][0]["media_type"] == "application/x-safetensors"
    assert read_indexed(logs / "complete.mcap") == s["channels"]
    assert inspect(logs / "complete.mcap")["channels"] == s["channels"]


def test_cut_log_reads_up_to_the_last_complete_chunk(logs):
    s = read(logs / "cut.mcap")
    full = read(logs / "complete.mcap")
    assert not s["complete"]
    assert 0 < s["channels"]["/iil/transition"] < full["channels"]["/iil/transition"]
    # Python's linear read and our own inspect agree message for message.
    assert inspect(logs / "cut.mcap")["channels"] == s["channels"]


def test_recovered_log_is_a_finished_file(logs, tmp_path):
    out = tmp_path / "recovered.mcap"
    iil_teach("recover", str(logs / "cut.mcap"), str(out))
    s = read(out)
    assert s["complete"]
    assert s["channels"] == read(logs / "cut.mcap")["channels"]
    assert read_indexed(out) == s["channels"]


def test_camera_images_decode_to_rgb_arrays(logs):
    log = iil.log.read(logs / "complete.mcap")
    assert len(log.images) == 2
    image = log.images["image"].iloc[0]
    assert image.shape == (4, 4, 3) and image.dtype == np.uint8
    np.testing.assert_array_equal(image.ravel(), np.arange(48))
    assert list(log.images["sequence"]) == [0, 1]
