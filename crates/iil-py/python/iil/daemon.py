"""The teaching daemon from Python: start `iil-teach serve` on a Unix socket, connect to it, read
its messages and answer them (`docs/protocol.md`, protocol version 1).

```python
with iil.daemon.serve("--episodes", "5", socket=path) as daemon, daemon.connect() as client:
    for message in client:
        if message["type"] in ("observation", "late"):
            client.answer(message, h=[...] or None)
```

In lockstep the daemon waits for an answer to every `observation` and, with a credit delay,
to each `late` tick after a training episode's end.

The daemon is the Rust binary; this module only speaks its NDJSON protocol.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

PROTOCOL = 1

Message = dict[str, Any]


class DaemonError(RuntimeError):
    """The daemon did not start, or answered a line with an `error` message."""


def binary() -> str:
    """The `iil-teach` binary: `$IIL_TEACH`, else the one on PATH."""
    found = os.environ.get("IIL_TEACH") or shutil.which("iil-teach")
    if found is None:
        raise DaemonError("no iil-teach binary: set IIL_TEACH or put it on PATH")
    return found


class Client:
    """One teacher connection to a daemon's socket."""

    def __init__(self, path: str | os.PathLike[str], name: str = "iil.daemon") -> None:
        self._socket = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._socket.connect(os.fspath(path))
        self._reader = self._socket.makefile("r", encoding="utf-8", newline="\n")
        self.ready: Message = self._read_ready()
        self.send({"type": "hello", "protocol": PROTOCOL, "client": name})

    def _read_ready(self) -> Message:
        first = self.receive()
        if first is None or first.get("type") != "ready":
            raise DaemonError(f"the daemon's first message is not `ready`: {first!r}")
        return first

    def send(self, message: Message) -> None:
        """Sends one message (a JSON object with a `type`)."""
        self._socket.sendall((json.dumps(message, allow_nan=False) + "\n").encode())

    def receive(self) -> Message | None:
        """The next message, or None once the daemon closed the connection."""
        line = self._reader.readline()
        if not line:
            return None
        message: Message = json.loads(line)
        return message

    def __iter__(self) -> Iterator[Message]:
        """The daemon's messages until it closes the connection; an `error` raises."""
        while (message := self.receive()) is not None:
            if message["type"] == "error":
                raise DaemonError(f"{message['code']}: {message['message']}")
            yield message

    def answer(
        self,
        observation: Message,
        h: Sequence[float | None] | None = None,
        action: Any = None,
    ) -> None:
        """Answers `observation` (lockstep): a correction `h`, an intervention `action`, or
        neither (`step`: no feedback)."""
        step = observation["step"]
        if h is not None:
            self.send({"type": "feedback", "step": step, "h": list(h)})
        elif action is not None:
            self.send({"type": "intervene", "step": step, "action": action})
        else:
            self.send({"type": "step", "step": step})

    def key(self, key: str, event: str) -> None:
        """A key `press` or `release`."""
        self.send({"type": "key", "key": key, "event": event})

    def control(self, kind: str) -> None:
        """`reset`, `pause`, `resume`, `checkpoint`, `status` or `shutdown`."""
        self.send({"type": kind})

    def close(self) -> None:
        """Closes the connection (the daemon then ends the session cleanly)."""
        self._reader.close()
        self._socket.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.close()


class Daemon:
    """A running `iil-teach serve --socket PATH ARGS...` process."""

    def __init__(self, socket_path: str | os.PathLike[str], args: Sequence[str]) -> None:
        self.socket = Path(socket_path)
        command = [binary(), "serve", "--socket", os.fspath(self.socket), *args]
        self.process = subprocess.Popen(
            command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
        )
        self._wait_for_socket(command)

    def _wait_for_socket(self, command: list[str], timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while not self.socket.exists():
            if self.process.poll() is not None:
                _, err = self.process.communicate()
                raise DaemonError(f"{' '.join(command)} exited {self.process.returncode}: {err}")
            if time.monotonic() > deadline:
                self.process.kill()
                raise DaemonError(f"{' '.join(command)}: no socket after {timeout} s")
            time.sleep(0.01)

    def connect(self, name: str = "iil.daemon") -> Client:
        """A teacher connection (one at a time)."""
        return Client(self.socket, name)

    def wait(self, timeout: float | None = 60.0) -> str:
        """Waits for the daemon to exit; returns its report (stderr). A failure raises."""
        _, err = self.process.communicate(timeout=timeout)
        if self.process.returncode != 0:
            raise DaemonError(f"iil-teach serve exited {self.process.returncode}: {err}")
        return err

    def __enter__(self) -> Daemon:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            self.process.wait(timeout=30)


def serve(*args: str, socket: str | os.PathLike[str]) -> Daemon:
    """Starts `iil-teach serve --socket SOCKET ARGS...` (ARGS as for `iil-teach serve --help`)
    and waits for its socket."""
    return Daemon(socket, args)
