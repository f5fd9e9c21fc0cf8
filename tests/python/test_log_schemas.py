"""Every message of a log of every env and algorithm fits the JSON schema stored in the log:
run with pytest.

One short run per env × algorithm (its default teacher; TIPS with a short pre-training, the
budgets of `crates/iil-teach/tests/support/mod.rs`' `pair_toml`), each read back and validated
message by message by `read_mcap.read`.
"""

import pytest

import iil
from read_mcap import read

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
