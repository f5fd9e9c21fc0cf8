"""The browser client in a real browser: `iil-teach serve` on a socket, `iil-teach web` relaying
it to a page, and headless Chromium (Debian's `chromium` and `chromium-driver`, driven by
selenium) opening the page. The keys pressed in the page reach the log, the page draws the
env from its scene (its pixels are checked), the charts follow the evaluations, the server
refuses requests without the token and a second browser; and a scripted person who reads only
what the page shows teaches CartPole-v0 to the solved threshold through it."""

from __future__ import annotations

import contextlib
import io
import pathlib
import shutil
import subprocess
import time
import urllib.error
import urllib.request
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
from PIL import Image
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

import iil.log
from binaries import release_binary

# CartPole's scene colours (crates/iil-envs/src/cartpole/scene.rs).
CART = (0, 0, 0)
POLE = (202, 152, 101)
# The evaluation chart's line (page.html).
EVAL_LINE = (34, 170, 102)


@contextlib.contextmanager
def web_session(tmp_path: pathlib.Path, *serve: str) -> Iterator[tuple[str, pathlib.Path]]:
    """A daemon serving CartPole-v0 (D-COACH) with `serve`'s options and the web relay to it;
    the page's URL and the run's log."""
    teach = str(release_binary("iil-teach"))
    sock = tmp_path / "d.sock"
    daemon = subprocess.Popen([teach, "serve", "--socket", str(sock), "--out", str(tmp_path), *serve],
                              stderr=subprocess.PIPE, text=True)
    relay = None
    try:
        wait_for(sock.exists, 20, "the daemon's socket")
        relay = subprocess.Popen([teach, "web", "--connect", str(sock), "--listen", "127.0.0.1:0"],
                                 stdout=subprocess.PIPE, text=True)
        assert relay.stdout is not None
        line = relay.stdout.readline()
        assert line.startswith("iil-teach web: open http://127.0.0.1:"), line
        yield line.split("open ", 1)[1].strip(), tmp_path
        assert daemon.wait(timeout=120) == 0
        assert relay.wait(timeout=20) == 0
    finally:
        for p in (relay, daemon):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait()


@pytest.fixture
def browser() -> Iterator[webdriver.Chrome]:
    driver_path = shutil.which("chromedriver")
    if driver_path is None:
        pytest.fail("chromedriver is missing: scripts/test.sh installs Debian's chromium-driver")
    options = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1200,1000"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(driver_path), options=options)
    try:
        yield driver
    finally:
        driver.quit()


def wait_for(condition: Callable[[], Any], seconds: float, what: str) -> Any:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.02)
    pytest.fail(f"no {what} within {seconds} s")


def js(driver: webdriver.Chrome, expression: str) -> Any:
    return driver.execute_script(f"return {expression};")


def pixels(png: bytes) -> npt.NDArray[np.int16]:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def where(image: npt.NDArray[np.int16], colour: tuple[int, int, int], tolerance: int = 12) -> npt.NDArray[np.intp]:
    """The (row, column) of every pixel within `tolerance` of `colour`."""
    close = (np.abs(image - np.array(colour)) <= tolerance).all(axis=2)
    return np.argwhere(close)


def press(driver: webdriver.Chrome, key: str, hold: float = 0.0) -> None:
    ActionChains(driver).key_down(key).pause(hold).key_up(key).perform()


def test_a_person_teaches_from_the_browser_in_realtime(tmp_path: pathlib.Path, browser: webdriver.Chrome) -> None:
    serve = ("--hz", "50", "--episodes", "2", "--eval-episodes", "3", "--test-episodes", "1")
    with web_session(tmp_path, *serve) as (url, out):
        base = url.split("?", 1)[0]
        for bad in (base, base + "?token=0"):
            with pytest.raises(urllib.error.HTTPError) as refused:
                urllib.request.urlopen(bad, timeout=5)
            assert refused.value.code == 403, bad

        browser.get(url)
        wait_for(lambda: js(browser, "iil.waiting !== null"), 20, "`waiting` before the first episode")
        # The page draws the first observation's scene: the cart, and the pole standing on it.
        scene = pixels(browser.find_element(By.ID, "scene").screenshot_as_png)
        cart, pole = where(scene, CART, 40), where(scene, POLE)
        assert len(cart) > 500 and len(pole) > 300, (len(cart), len(pole))
        assert pole[:, 0].mean() < cart[:, 0].mean(), "the pole is above the cart"
        assert abs(pole[:, 1].mean() - cart[:, 1].mean()) < 25, "the pole stands on the cart"

        # One browser at a time: a second tab gets `busy`.
        first = browser.current_window_handle
        browser.switch_to.new_window("tab")
        browser.get(url)
        wait_for(lambda: "another browser" in browser.title, 10, "the busy answer")
        browser.close()
        browser.switch_to.window(first)

        press(browser, Keys.ENTER)
        press(browser, Keys.ARROW_LEFT, hold=0.3)
        press(browser, Keys.ARROW_RIGHT)
        wait_for(lambda: js(browser, "iil.evaluations.length") >= 1, 60, "an evaluation")
        chart = browser.find_element(By.ID, "chart-eval")
        assert chart.get_attribute("data-points") == "1"
        assert len(where(pixels(chart.screenshot_as_png), EVAL_LINE, 20)) > 4, "the chart draws its point"
        wait_for(lambda: js(browser, "iil.waiting !== null"), 30, "`waiting` before the second episode")
        press(browser, Keys.ENTER)
        finished = wait_for(lambda: js(browser, "iil.finished"), 60, "`finished`")
        assert finished["episodes"] == 2 and len(finished["test_returns"]) == 1
        assert browser.find_element(By.ID, "summary").is_displayed()

    log = iil.log.read(next(out.glob("*.mcap")))
    assert log.complete
    assert log.client == "iil-teach web"
    keys = log.feedback[log.feedback.kind == "key"]
    assert (keys.source == "keyboard").all()
    pressed = keys[keys.event == "press"]
    assert {"left", "right"} <= set(pressed.key), keys
    train = log.transitions[log.transitions.phase == "train"]
    assert (train.feedback_source == "keyboard").sum() >= 2, "the held key corrected its ticks"


def pushes_right(state: list[float]) -> bool:
    """A person's rule for CartPole: push towards where the pole falls, damped by the cart."""
    x, x_dot, theta, theta_dot = state
    return 0.1 * x + 0.5 * x_dot + 10 * theta + 2 * theta_dot > 0


# What the scripted person reads of the page: only what it shows (the state table, the
# proposed action, whether it waits for a start or for this step's answer).
READ_PAGE = """return {
  waiting: iil.waiting !== null,
  finished: iil.finished !== null,
  pending: iil.pending,
  phase: iil.observation && iil.observation.phase,
  step: iil.observation && iil.observation.step,
  state: [...document.querySelectorAll('#state td[data-name]')].map(td => Number(td.textContent)),
  proposed: document.getElementById('proposed') && document.getElementById('proposed').textContent,
  solved: iil.evaluations.some(e => e.solved),
};"""


def test_a_scripted_person_teaches_cartpole_to_solved_through_the_page(
        tmp_path: pathlib.Path, browser: webdriver.Chrome) -> None:
    # Lockstep: the page answers a step when the person presses Enter (0 steps/s), so the
    # person's keys for a step are the ones pressed before it; evaluations run at once.
    serve = ("--episodes", "12", "--test-episodes", "0")
    corrected = 0
    with web_session(tmp_path, *serve) as (url, out):
        browser.get(url)
        wait_for(lambda: js(browser, "iil.ready !== null"), 20, "the page's `ready`")
        browser.execute_script("document.getElementById('rate').value = 0;")
        while True:
            page = browser.execute_script(READ_PAGE)
            if page["finished"] or page["solved"]:
                break
            if page["waiting"]:
                press(browser, Keys.ENTER)
            elif page["phase"] == "train" and page["pending"] == page["step"] and len(page["state"]) == 4:
                right = pushes_right(page["state"])
                if page["proposed"].strip() != str(int(right)):
                    press(browser, Keys.ARROW_RIGHT if right else Keys.ARROW_LEFT)
                    corrected += 1
                press(browser, Keys.ENTER)
            else:
                time.sleep(0.002)
        assert page["solved"], "the person taught CartPole-v0 to its threshold within 12 episodes"
        browser.find_element(By.ID, "shutdown").click()
        browser.switch_to.alert.accept()

    log = iil.log.read(next(out.glob("*.mcap")))
    assert log.client == "iil-teach web"
    solved = log.evaluations[log.evaluations.solved]
    assert len(solved) >= 1 and solved["mean"].iloc[0] >= 195
    train = log.transitions[log.transitions.phase == "train"]
    assert (train.feedback_source == "keyboard").sum() == corrected, "every correction the person gave, and only those"
