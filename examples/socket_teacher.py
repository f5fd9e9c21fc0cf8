"""A scripted teacher that speaks the daemon's protocol over its Unix socket: it corrects the
agent on CartPole-v0 (D-COACH, discrete feedback) with a pole-balancing rule of thumb.

    cargo build --release -p iil-teach
    IIL_TEACH=target/release/iil-teach python examples/socket_teacher.py [--episodes N]

Prints a line per evaluation; the daemon writes the log to runs/.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import Any

import iil.daemon


def push(state: list[float]) -> int:
    """The push (0 left, 1 right) that catches the pole: towards where it falls."""
    _, _, theta, theta_dot = state
    return 1 if theta + 0.5 * theta_dot > 0 else 0


def teach(client: iil.daemon.Client) -> list[dict[str, Any]]:
    """Answers every observation: in training, the rule's push where the agent's differs;
    returns the daemon's evaluation messages."""
    evaluations = []
    for message in client:
        if message["type"] == "observation":
            wanted = push(message["state"])
            if message["phase"] == "train" and message["proposed"] != wanted:
                client.answer(message, h=[wanted])
            else:
                client.answer(message)
        elif message["type"] == "late":
            # A tick after a training episode's end (with `--credit-delay`): nothing to add.
            client.answer(message)
        elif message["type"] == "evaluation":
            evaluations.append(message)
            print(f"after episode {message['after_episode'] + 1}: eval mean {message['mean']:.1f}")
    return evaluations


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", default="10", help="training episodes (default 10)")
    parser.add_argument("--out", default="runs", help="the log's directory (default runs)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        sock = Path(tmp) / "iil.sock"
        daemon_args = ("--episodes", args.episodes, "--test-episodes", "10", "--out", args.out)
        with iil.daemon.serve(*daemon_args, socket=sock) as daemon:
            with daemon.connect("examples/socket_teacher.py") as client:
                teach(client)
            print(daemon.wait().strip())


if __name__ == "__main__":
    main()
