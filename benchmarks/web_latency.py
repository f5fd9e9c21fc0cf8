"""Latency of the browser client: from a key event in the page to the label it becomes in the
learner, on loopback with the realtime clock at 50 Hz.

A daemon serves LunarLanderContinuous-v3 (D-COACH; long episodes) with `--hz 50`, `iil-teach web`
relays it, and headless Chromium opens the page. The benchmark taps an arrow key at random
moments of the training episodes (through the DevTools protocol); the page notes each key
event's time (`performance.timeOrigin + performance.now()`, wall clock). The log's training
transitions carry the wall time of their tick, so for every tap:

- latency = the time of the transition labelled by the tap − the tap's time in the page;
- the tap made the first tick after it, or a later one (the relay and the socket took so long
  that the tick went by).

The key goes to the daemon at once, but the daemon applies keys at ticks: latency includes the
wait for the next tick (up to one period, 20 ms), so its p99 is about a period plus the path's
own delay; the share of taps that made their first tick says how often that delay cost a tick.

    python benchmarks/web_latency.py [--taps 200]

Needs the release `iil-teach` (cargo build --release -p iil-teach), Debian's chromium and
chromium-driver, selenium (requirements-test.txt)."""

from __future__ import annotations

import argparse
import bisect
import json
import pathlib
import random
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np
from selenium import webdriver
from selenium.webdriver.chrome.service import Service

import iil.log

ROOT = pathlib.Path(__file__).resolve().parents[1]
HZ = 50.0
# A tap whose label comes later than this fell between episodes (taps are ≥ 60 ms apart).
UNLABELLED_AFTER_NS = int(3e9 / HZ)
TAP = {"key": "ArrowLeft", "code": "ArrowLeft", "windowsVirtualKeyCode": 37}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--taps", type=int, default=200, help="key taps to measure (default 200)")
    parser.add_argument("--teach", default=str(ROOT / "target/release/iil-teach"), help="the iil-teach binary")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        taps, log_path = measure(pathlib.Path(tmp), args.teach, args.taps)
        report(taps, log_path)


def measure(out: pathlib.Path, teach: str, taps: int) -> tuple[list[float], pathlib.Path]:
    sock = out / "d.sock"
    serve = [teach, "serve", "--socket", str(sock), "--hz", str(HZ), "--env", "LunarLanderContinuous-v3",
             "--episodes", "1000", "--eval-episodes", "1", "--test-episodes", "0", "--out", str(out)]
    daemon = subprocess.Popen(serve, stderr=subprocess.PIPE, text=True)
    while not sock.exists():
        if daemon.poll() is not None:
            sys.exit(f"iil-teach serve failed: {daemon.stderr.read() if daemon.stderr else ''}")
        time.sleep(0.01)
    relay = subprocess.Popen([teach, "web", "--connect", str(sock), "--listen", "127.0.0.1:0"],
                             stdout=subprocess.PIPE, text=True)
    assert relay.stdout is not None
    url = relay.stdout.readline().split("open ", 1)[1].strip()
    options = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
    try:
        driver.get(url)
        rng = random.Random(0)
        done = 0
        while done < taps:
            state = driver.execute_script("return {waiting: iil.waiting !== null, phase: iil.observation && iil.observation.phase};")
            if state["waiting"]:
                driver.execute_script("send({type: 'resume'}); iil.waiting = null;")
                continue
            if state["phase"] != "train":
                time.sleep(0.005)
                continue
            # A random moment within the tick, then a tap well apart from the last one.
            time.sleep(0.06 + rng.random() * 0.05)
            for kind in ("keyDown", "keyUp"):
                driver.execute_cdp_cmd("Input.dispatchKeyEvent", {"type": kind, **TAP})
            done += 1
            print(f"\r{done}/{taps} taps", end="", file=sys.stderr)
        print(file=sys.stderr)
        presses = [e["t"] for e in driver.execute_script("return iil.keyLog;") if e["event"] == "press"]
        driver.execute_script("send({type: 'shutdown'});")
        daemon.wait(timeout=60)
        relay.wait(timeout=20)
    finally:
        driver.quit()
        for p in (relay, daemon):
            if p.poll() is None:
                p.kill()
    return presses, next(out.glob("*.mcap"))


def report(presses_ms: list[float], log_path: pathlib.Path) -> None:
    log = iil.log.read(log_path)
    train = log.transitions[log.transitions.phase == "train"]
    ticks = sorted(int(t) for t in train.log_time)
    labelled = sorted(int(t) for t in train[train.feedback_source == "keyboard"].log_time)
    latencies, first_tick = [], 0
    for press in presses_ms:
        t = int(press * 1e6)
        i = bisect.bisect_left(labelled, t)
        # A tap between two training episodes (the episode just ended) labels nothing: the
        # next label, a tap later, is not its own.
        if i == len(labelled) or labelled[i] - t > UNLABELLED_AFTER_NS:
            continue
        latencies.append((labelled[i] - t) / 1e6)
        first_tick += labelled[i] == ticks[bisect.bisect_left(ticks, t)]
    lat = np.array(latencies)
    result = {
        "taps": len(presses_ms), "labelled": len(lat), "hz": HZ,
        "p50_ms": round(float(np.percentile(lat, 50)), 2), "p99_ms": round(float(np.percentile(lat, 99)), 2),
        "min_ms": round(float(lat.min()), 2), "max_ms": round(float(lat.max()), 2),
        "made_first_tick": round(first_tick / len(lat), 3),
    }
    print(f"key event in the page → label in the learner, {result['labelled']} of {result['taps']} taps at "
          f"{HZ:.0f} Hz: p50 {result['p50_ms']} ms, p99 {result['p99_ms']} ms (min {result['min_ms']}, "
          f"max {result['max_ms']}); {100 * result['made_first_tick']:.1f} % made the first tick after the key")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
