"""Every message of a log of every env and algorithm fits the JSON schema stored in the log,
and so does every message example of `docs/mcap.md`: run with pytest.

One short run per env × algorithm (its default teacher; TIPS with a short pre-training, the
budgets of `crates/iil-teach/tests/support/mod.rs`' `pair_toml`), each read back and validated
message by message by `read_mcap.read`.
"""

import json
import pathlib

import jsonschema
import pytest

import iil
from read_mcap import read

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCHEMAS = ROOT / "crates" / "iil-teach" / "src" / "log" / "schemas"
ALGORITHMS = ["d-coach", "tips", "hg-dagger", "bc"]
SHORT_PRETRAINING = {"dynamics": {"pretraining_steps": 120, "pretraining_iterations": 5}}


def short_run(env, algorithm, out_dir):
    """The summary of a two-episode run, or None when the config has no preset for the pair."""
    config = {"name": algorithm}
    if algorithm == "tips":
        config["config"] = SHORT_PRETRAINING
    try:
        return iil.teach.run(env=env, algorithm=config, episodes=2, eval_episodes=1,
                             test_episodes=1, out_dir=str(out_dir))
    except ValueError as e:
        assert "preset" in str(e), e
        return None


def is_discrete(env):
    return iil.make(env).action_space["kind"] == "discrete"


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_every_message_of_every_env_fits_its_schema(algorithm, tmp_path):
    logged = set()
    for env in iil.ids():
        summary = short_run(env, algorithm, tmp_path)
        if summary is None:
            continue
        channels = read(summary.log_path)["channels"]  # raises on a message off its schema
        assert channels["/iil/transition"] > 0, env
        logged.add(is_discrete(env))
    # Both kinds of action space were logged (their corrections differ: `[k]` or per dimension).
    assert logged == {True, False}


def doc_messages():
    """(topic, message) of every example of a channel in docs/mcap.md: the fenced blocks whose
    info string is `json /iil/<channel> ...`, each one JSON value wrapped over lines."""
    out, topic, lines = [], None, []
    for line in (ROOT / "docs" / "mcap.md").read_text().splitlines():
        line = line.strip()
        if topic is None and line.startswith("```json /iil/"):
            topic, lines = line.split()[1], []
        elif topic is not None and line.startswith("```"):
            out.append((topic, json.loads(" ".join(lines))))
            topic = None
        elif topic is not None:
            lines.append(line)
    return out


def test_every_message_example_of_the_doc_fits_its_schema():
    examples = doc_messages()
    for topic, message in examples:
        schema = json.loads((SCHEMAS / f"{topic.removeprefix('/iil/')}.json").read_text())
        jsonschema.Draft202012Validator(schema).validate(message)
    topics = {topic for topic, _ in examples}
    assert topics == {"/iil/transition", "/iil/feedback", "/iil/episode", "/iil/evaluation"}
