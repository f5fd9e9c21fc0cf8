"""A Ray cluster of several nodes on this machine, in a network namespace of its own that has
only loopback, and a sweep run on it: how the sweep tests check a cluster (docs/sweeps.md).

    python scripts/loopback_cluster.py SWEEP.toml --out DIR [--nodes 2]

Ray advertises the machine's interface address even with ``--node-ip-address 127.0.0.1``, so
the nodes and the driver run in a namespace where ``lo`` is the only interface (``unshare
--net``; every process enters it with ``nsenter``): every node is at 127.0.0.1 and nothing
listens outside. Token authentication is on (Ray 2.60's default for a started cluster), with
a token made for the cluster. Needs root (for the namespace), util-linux and iproute2.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import secrets
import signal
import subprocess
import sys
import time
from types import TracebackType
from typing import Any

PYTHON = sys.executable
RAY = str(pathlib.Path(PYTHON).with_name("ray"))


class LoopbackCluster:
    """Ray nodes with one CPU each at 127.0.0.1 in a network namespace; ``close()`` (or the
    end of a ``with`` block) kills them and the namespace."""

    def __init__(self, logs: pathlib.Path) -> None:
        self.holder = subprocess.Popen(["unshare", "--net", "sleep", "infinity"])
        self.prefix = ("nsenter", "-t", str(self.holder.pid), "-n")
        self.env = {**os.environ, "RAY_AUTH_MODE": "token",
                    "RAY_AUTH_TOKEN": secrets.token_hex(32), "RAY_USAGE_STATS_ENABLED": "0"}
        self.address = f"127.0.0.1:{6390 + secrets.randbelow(100)}"
        self.nodes: list[subprocess.Popen[bytes]] = []
        self.logs = logs
        # The holder has its namespace once unshare has made it, before it runs sleep.
        own = os.readlink("/proc/self/ns/net")
        for _ in range(100):
            if os.readlink(f"/proc/{self.holder.pid}/ns/net") != own:
                break
            time.sleep(0.05)
        subprocess.run([*self.prefix, "ip", "link", "set", "lo", "up"], check=True)
        links = subprocess.run([*self.prefix, "ip", "-o", "link"], capture_output=True,
                               text=True, check=True).stdout.splitlines()
        if len(links) != 1 or links[0].split(":")[1].strip() != "lo" or ",UP," not in links[0]:
            raise RuntimeError(f"the namespace should have lo alone, and up: {links}")

    def __enter__(self) -> LoopbackCluster:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        self.close()

    def start_node(self) -> subprocess.Popen[bytes]:
        """Starts the head (the first call) or a worker node; returns once it is in the
        cluster. Its output goes to ``<logs>/node<i>.log``."""
        port = self.address.rsplit(":", 1)[1]
        head = not self.nodes
        role = ["--head", f"--port={port}", "--include-dashboard=false"] if head else [
            f"--address={self.address}"]
        log = open(self.logs / f"node{len(self.nodes)}.log", "wb")
        node = subprocess.Popen(
            [*self.prefix, RAY, "start", *role, "--node-ip-address=127.0.0.1",
             "--num-cpus=1", "--disable-usage-stats", "--block"],
            env=self.env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        self.nodes.append(node)
        self.wait_for_nodes(len(self.nodes))
        return node

    def run(self, *args: str, **kw: Any) -> subprocess.CompletedProcess[str]:
        """``python ARGS`` in the namespace, with the cluster's environment."""
        return subprocess.run([*self.prefix, PYTHON, *args], capture_output=True, text=True,
                              env=self.env, **kw)

    def popen(self, *args: str, **kw: Any) -> subprocess.Popen[str]:
        """``python ARGS`` in the namespace, started."""
        return subprocess.Popen([*self.prefix, PYTHON, *args], env=self.env, text=True, **kw)

    def node_addresses(self) -> list[str]:
        """The addresses of the cluster's live nodes, as Ray reports them."""
        probe = (f"import ray; ray.init(address='{self.address}', logging_level='ERROR'); "
                 "print(' '.join(x['NodeManagerAddress'] for x in ray.nodes() if x['Alive']))")
        done = self.run("-c", probe, timeout=120)
        if done.returncode != 0:
            raise RuntimeError(f"cannot reach the cluster: {done.stderr[-2000:]}")
        return done.stdout.split()

    def wait_for_nodes(self, n: int) -> None:
        for _ in range(60):
            try:
                if len(self.node_addresses()) == n:
                    return
            except RuntimeError:
                pass
            time.sleep(0.5)
        raise RuntimeError(f"the cluster never had {n} nodes (logs in {self.logs})")

    @staticmethod
    def kill(node: subprocess.Popen[bytes]) -> None:
        """Kills a node and every process of it at once, as a machine's crash would."""
        try:
            os.killpg(node.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        node.wait()

    def close(self) -> None:
        for node in self.nodes:
            self.kill(node)
        self.holder.kill()
        self.holder.wait()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sweep", type=pathlib.Path)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    parser.add_argument("--nodes", type=int, default=2, help="nodes, one CPU each (default 2)")
    args = parser.parse_args(argv)
    if args.nodes < 1:
        parser.error(f"--nodes must be >= 1, got {args.nodes}")
    logs = args.out / "ray-nodes"
    logs.mkdir(parents=True, exist_ok=True)
    with LoopbackCluster(logs) as cluster:
        for _ in range(args.nodes):
            cluster.start_node()
        print(f"{args.nodes} nodes at {' '.join(cluster.node_addresses())}", file=sys.stderr)
        done = subprocess.run([*cluster.prefix, PYTHON, "-m", "iil.sweep", str(args.sweep),
                               "--out", str(args.out), "--address", cluster.address],
                              env=cluster.env)
    return done.returncode


if __name__ == "__main__":
    sys.exit(main())
