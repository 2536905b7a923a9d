"""The point-and-click page in a real headless browser (Debian's Chromium driven by Playwright)
against real processes: router, `qpservo sim panda --scene ball-1`, `qpservo serve`, `qpservo ui`.

The test reads the ball's marker pixels from `{ns}/sim/truth` to know where a person would
click; the page itself never sees the truth. Screenshots and the measured figures go to
`$QPSERVO_TEST_OUT/ui/` (default `out/test/ui/`).
"""

from __future__ import annotations

import json
import os
import socket
import threading
import time
import urllib.request
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import zenoh

from qpservo.messages import encode
from qpservo.transport import make_config
from qpservo_clients.launch import Stack

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
OUT = Path(os.environ.get("QPSERVO_TEST_OUT", REPO / "out" / "test")) / "ui"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
NAME = "ui-e2e"
NS = f"qpservo/{NAME}"
VIEWPORT = {"width": 1500, "height": 1150}
MAX_ANSWER_MS = 200.0
MIN_FPS = 10.0


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def get_json(url: str) -> dict[str, Any]:
    with urllib.request.urlopen(url, timeout=5) as response:
        return dict(json.loads(response.read()))


class Truth:
    """`{ns}/sim/truth`, the latest and the last few hundred by `seq` (test-side only)."""

    def __init__(self, session: zenoh.Session) -> None:
        self._lock = threading.Lock()
        self.latest: dict[str, Any] | None = None
        self.by_seq: dict[int, dict[str, Any]] = {}
        self._sub = session.declare_subscriber(f"{NS}/sim/truth", self._on)

    def _on(self, sample: zenoh.Sample) -> None:
        message = json.loads(sample.payload.to_bytes())
        with self._lock:
            self.latest = message
            self.by_seq[message["seq"]] = message
            while len(self.by_seq) > 600:
                del self.by_seq[min(self.by_seq)]

    def get(self) -> dict[str, Any]:
        deadline = time.monotonic() + 10
        while True:
            with self._lock:
                if self.latest is not None:
                    return self.latest
            assert time.monotonic() < deadline, "no sim/truth"
            time.sleep(0.05)


@pytest.fixture(scope="module")
def stack() -> Iterator[tuple[Stack, str]]:
    """Router + sim + service + UI as real processes; yields (stack, page URL)."""
    port = free_port()
    with Stack(log_dir=OUT / "logs") as st:
        st.start("sim", ["sim", "panda", "--scene", "ball-1", "--name", NAME])
        st.start("serve", ["serve", "--robot", "panda", "--name", NAME])
        st.start("ui", ["ui", "--port", str(port), "--name", NAME])
        url = f"http://127.0.0.1:{port}/"
        wait_for_page(st, url, lambda state: bool(state["cameras"] and state["cameras"]["F"] and state["status"]
                                                   and state["status"]["state"] == "idle"))
        yield st, url


def wait_for_page(stack: Stack, url: str, ready: Callable[[dict[str, Any]], bool], timeout_s: float = 90.0) -> None:
    """Until the page's `/api/state` is `ready` (the stack's processes alive meanwhile)."""
    deadline = time.monotonic() + timeout_s
    while True:
        stack.check_alive()
        try:
            if ready(get_json(url + "api/state")):
                return
        except OSError:
            pass
        assert time.monotonic() < deadline, f"the stack did not come up (logs in {stack.log_dir})"
        time.sleep(0.2)


@pytest.fixture(scope="module")
def session(stack: tuple[Stack, str]) -> Iterator[zenoh.Session]:
    s = zenoh.open(make_config("client", connect=[stack[0].endpoint]))
    yield s
    s.close()


@pytest.fixture(scope="module")
def truth(session: zenoh.Session) -> Truth:
    return Truth(session)


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    if not CHROMIUM.exists():
        pytest.fail(f"{CHROMIUM} is missing: `./dev test` installs Debian's chromium (as root), "
                    "or run `sudo apt-get install chromium`")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser: Any, stack: tuple[Stack, str]) -> Iterator[Any]:
    """A fresh page showing both camera views."""
    context = browser.new_context(viewport=VIEWPORT)
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda exc: errors.append(str(exc)))
    pg.goto(stack[1])
    pg.wait_for_function("window.qpui.frames.left >= 3 && window.qpui.frames.right >= 3", timeout=20000)
    yield pg
    context.close()
    assert errors == [], f"JavaScript errors on the page: {errors}"


# ---------------------------------------------------------------------- helpers
def view_point(page: Any, side: str, uv: list[float]) -> tuple[float, float]:
    """Page coordinates of image pixel `uv` (pixel centres at integers) in a view."""
    box = page.locator(f"#canvas-{side}").bounding_box()
    w, h = page.evaluate(f"[document.getElementById('canvas-{side}').width, "
                         f"document.getElementById('canvas-{side}').height]")
    return box["x"] + (uv[0] + 0.5) * box["width"] / w, box["y"] + (uv[1] + 0.5) * box["height"] / h


def click_view(page: Any, side: str, uv: list[float]) -> None:
    page.mouse.click(*view_point(page, side, uv))


def centre(page: Any, selector: str) -> tuple[float, float]:
    box = page.locator(selector).bounding_box()
    return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2


def press(page: Any, selector: str) -> None:
    """Click a button with the mouse at its centre (no auto-wait: timing stays the page's)."""
    page.mouse.click(*centre(page, selector))


def state_on_page(page: Any) -> str:
    return str(page.locator("#state").text_content())


def notice(page: Any) -> str:
    box = page.locator("#notice")
    return str(box.text_content()) if box.is_visible() else ""


def image_spread(page: Any, side: str) -> float:
    """Standard deviation of the grey levels drawn in a view (0 for a blank canvas)."""
    return float(page.evaluate(
        """(side) => { const c = document.getElementById(`canvas-${side}`);
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let s = 0, s2 = 0, n = 0;
        for (let i = 0; i < d.length; i += 4 * 97) {
          const g = (d[i] + d[i + 1] + d[i + 2]) / 3; s += g; s2 += g * g; n++; }
        return Math.sqrt(s2 / n - (s / n) ** 2); }""", side))


def save(page: Any, name: str) -> Path:
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / name
    page.screenshot(path=str(path), full_page=True)
    return path


# ---------------------------------------------------------------------- tests
def test_two_clicks_and_go_make_the_arm_converge_on_the_page(page: Any, truth: Truth) -> None:
    deadline = time.monotonic() + 5.0  # one CI run caught a view at spread 6.5 on its first frames (19 drawn)
    while not (image_spread(page, "left") > 10 and image_spread(page, "right") > 10) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert image_spread(page, "left") > 10 and image_spread(page, "right") > 10, "views are blank"
    assert state_on_page(page) in ("idle", "halted"), "no live state, or the arm is already at a target"
    marker = truth.get()["objects"]["ball"]["marker_px"]

    click_view(page, "left", marker["left"])
    click_view(page, "right", marker["right"])
    readout = page.locator("#click-left").text_content()
    assert readout == f"({marker['left'][0]:.1f}, {marker['left'][1]:.1f}) px", readout
    # the right click is on the left click's epipolar line (a true match, calibrated cameras)
    epi = str(page.locator("#epi-check").text_content())
    assert epi.startswith("right click is ") and float(epi.split()[3]) < 2.0, epi
    save(page, "ui-clicked.png")

    # the measuring window: from "go" until the page reads converged (no screenshots inside it)
    frames_before = page.evaluate("window.qpui.maxFrameGapMs = {left: 0, right: 0}, ({...window.qpui.frames})")
    go_s = window_s = time.monotonic()
    press(page, "#go")
    answer_ms: list[float] = []
    drawn_ms: list[float] = []
    while state_on_page(page) != "converged":
        assert time.monotonic() - go_s < 30, f"no convergence on the page; state {state_on_page(page)}"
        # while the arm moves: a button press answered by the server, timed from the test
        n = page.evaluate("window.qpui.acks.length")
        button = centre(page, "#clear-queue")
        t0 = time.monotonic()
        page.mouse.click(*button)
        page.wait_for_function(f"window.qpui.acks.length > {n}", timeout=2000, polling="raf")
        answer_ms.append((time.monotonic() - t0) * 1e3)
        # and a click in a view (on the same point: the target stays), answered by drawing it
        n = page.evaluate("window.qpui.clickLatencyMs.length")
        xy = view_point(page, "left", marker["left"])
        t0 = time.monotonic()
        page.mouse.click(*xy)
        page.wait_for_function(f"window.qpui.clickLatencyMs.length > {n}", timeout=2000, polling="raf")
        drawn_ms.append((time.monotonic() - t0) * 1e3)
        time.sleep(0.05)
    moving_s = time.monotonic() - window_s
    converged_s = time.monotonic() - go_s
    frames_after = page.evaluate("({...window.qpui.frames})")
    max_gap_ms = page.evaluate("({...window.qpui.maxFrameGapMs})")
    time.sleep(0.3)
    shot = save(page, "ui-converged.png")

    # the arm really is at the ball: the fingertip centre within 2 cm of the marked point
    t = truth.get()
    distance_m = float(np.linalg.norm(np.subtract(t["tcp_world"], t["objects"]["ball"]["marker_world"])))
    page_figures = page.evaluate("({clicks: window.qpui.clickLatencyMs, acks: window.qpui.acks})")
    go = next(a for a in page_figures["acks"] if a["action"] == "replace")  # a press can be answered first
    fps = {s: (frames_after[s] - frames_before[s]) / moving_s for s in ("left", "right")}
    figures = {
        "converged_s": converged_s, "measured_while_moving_s": moving_s, "tcp_to_marker_m": distance_m,
        "page_fps_while_moving": fps,
        "longest_frame_gap_ms_while_moving": max_gap_ms,
        "click_to_drawn_ms_in_page": page_figures["clicks"],
        "click_to_drawn_ms_while_moving_from_test": drawn_ms,
        "go_to_server_ack_ms": go["serverMs"],
        "go_to_service_ack_ms": go["serviceMs"],
        "button_to_answer_ms_while_moving_in_page": [a["serverMs"] for a in page_figures["acks"] if a is not go],
        "button_to_answer_ms_while_moving_from_test": answer_ms,
        "screenshot": str(shot),
    }
    (OUT / "ui-figures.json").write_text(json.dumps(figures, indent=2))
    print(json.dumps(figures, indent=2))

    assert distance_m < 0.02
    assert min(fps.values()) >= MIN_FPS, f"frames on the page while moving: {fps}"
    # frames keep arriving: no stall of a second (380 ms gaps were seen with the whole suite on 2 cores)
    assert max(max_gap_ms.values()) < 1000.0, f"frames stalled while moving: {max_gap_ms} ms"
    assert len(answer_ms) >= 2, "too few presses while moving to judge"
    # answered on the page (from the click event to the answer shown): the requirement. A click
    # is drawn by the page itself (2-18 ms): every one is held to it. A button's answer is a round
    # trip through the UI server (and the service) while the sim, service, router and chromium
    # share 2 cores: held to it as the median of the presses; one press can meet a scheduler
    # hiccup (222 ms seen once in a full CI run, 8-125 ms otherwise), so each is only bounded
    # by the stall limit. All figures are in ui-figures.json.
    assert max(page_figures["clicks"]) < MAX_ANSWER_MS
    server_ms = [a["serverMs"] for a in page_figures["acks"]]
    assert float(np.median(server_ms)) < MAX_ANSWER_MS, server_ms
    assert max(server_ms) < 1000.0, server_ms
    assert figures["go_to_service_ack_ms"] is not None and figures["go_to_service_ack_ms"] < 1000.0
    # the figures seen from the test add Playwright's own round trips (100-300 ms on a busy
    # 2-core machine): reported in ui-figures.json, not a property of the page
    assert "converged" in str(page.locator("#state").get_attribute("class"))


def test_bad_input_is_refused_in_the_page_and_by_the_service(page: Any, session: zenoh.Session,
                                                              truth: Truth) -> None:
    before = page.evaluate("window.qpui.acks.length")
    target_before = get_json(page.url + "api/state")["status"]["target_id"]
    marker = truth.get()["objects"]["ball"]["marker_px"]

    # a click beside the image (on the frame around it)
    box = page.locator("#canvas-left").bounding_box()
    page.mouse.click(box["x"] - 6, box["y"] + 100)
    assert "outside the 640×480 image" in notice(page)
    assert page.locator("#click-left").text_content() == "not clicked"

    # only one view clicked
    click_view(page, "left", marker["left"])
    assert notice(page) == ""
    press(page, "#go")
    assert "right view too" in notice(page)

    # an angle that is not a number
    click_view(page, "right", marker["right"])
    page.fill("#angle", "abc")
    assert "must be a number" in notice(page)
    press(page, "#go")
    assert "not \"abc\"" in notice(page)
    assert "invalid" in str(page.locator("#angle").get_attribute("class"))
    page.fill("#angle", "")

    time.sleep(0.3)
    assert page.evaluate("window.qpui.acks.length") == before, "a refused target reached the server"
    assert get_json(page.url + "api/state")["status"]["target_id"] == target_before

    # input the page cannot catch (another client's), refused by the service, shown on the page
    session.put(f"{NS}/target", encode({"left": [900.0, 10.0], "right": [10.0, 10.0]}))
    page.wait_for_function("document.getElementById('log').textContent.includes('Refused by the service')",
                           timeout=5000)
    assert "Refused by the service" in notice(page) and "outside the 640x480 image" in notice(page)
    save(page, "ui-refused.png")


def test_queue_is_listed_and_cleared(page: Any, truth: Truth) -> None:
    marker = truth.get()["objects"]["ball"]["marker_px"]
    press(page, "#stop")
    page.wait_for_function("document.getElementById('reason').textContent.includes('stopped')", timeout=5000)
    assert state_on_page(page) == "halted"
    click_view(page, "left", marker["left"])
    click_view(page, "right", marker["right"])
    press(page, "#go")
    # the approach angle by dragging from the clicked point: 40 px right and 40 px down is +45 deg (v down)
    x, y = view_point(page, "left", [marker["left"][0], marker["left"][1] - 30])
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 20, y + 20)
    page.mouse.move(x + 40, y + 40)
    page.mouse.up()
    assert page.locator("#angle").input_value() == "45.0"
    click_view(page, "right", [marker["right"][0], marker["right"][1] - 30])
    press(page, "#queue")
    # ... or typed
    click_view(page, "left", [marker["left"][0], marker["left"][1] - 60])
    click_view(page, "right", [marker["right"][0], marker["right"][1] - 60])
    page.fill("#angle", "90")
    press(page, "#queue")
    items = page.locator("#queue-list li")
    page.wait_for_function("document.querySelectorAll('#queue-list li').length === 2 && "
                           "document.getElementById('f-queue').textContent === '2'", timeout=5000)
    assert "45.0°" in str(items.nth(0).text_content()) and "90.0°" in str(items.nth(1).text_content())
    save(page, "ui-queue.png")
    press(page, "#clear-queue")
    page.wait_for_function("document.getElementById('f-queue').textContent === '0'", timeout=5000)
    assert str(page.locator("#queue-list").text_content()) == "empty"
    press(page, "#resume")
    try:
        page.wait_for_function("document.getElementById('state').textContent === 'converged'", timeout=30000)
    except Exception as exc:
        raise AssertionError(f"no convergence after resume: {get_json(page.url + 'api/state')}") from exc


def test_error_vectors_are_drawn_while_moving(page: Any, truth: Truth) -> None:
    """A picture mid-motion, like the paper's Fig. 2: from the ball to 60 px above it in both views."""
    marker = truth.get()["objects"]["ball"]["marker_px"]
    click_view(page, "left", [marker["left"][0], marker["left"][1] - 60])
    click_view(page, "right", [marker["right"][0], marker["right"][1] - 60])
    press(page, "#go")
    # the overlay as drawn in the frame where both arrows show (read in that frame: a second
    # round trip from the test can land after the arm got within the arrow's 14 px)
    overlay = page.wait_for_function(
        "document.getElementById('state').textContent === 'servoing' && "
        "['left', 'right'].every((s) => window.qpui.overlay[s] && window.qpui.overlay[s].arrow) && "
        "JSON.parse(JSON.stringify(window.qpui.overlay))", timeout=5000, polling="raf").json_value()
    save(page, "ui-moving.png")
    # the gripper drawn (target + status error) is where the gripper really is, with the error vector
    for side in ("left", "right"):
        drawn = overlay[side]
        assert drawn is not None and drawn["arrow"], f"no error vector drawn in the {side} view"
        np.testing.assert_allclose(drawn["target"], [marker[side][0], marker[side][1] - 60], atol=0.01)
        tcp_px = truth.by_seq[drawn["frame_seq"]]["tcp_px"][side]  # the frame the error was measured in
        assert float(np.linalg.norm(np.subtract(drawn["gripper"], tcp_px))) < 4.0, (drawn, tcp_px)
    page.wait_for_function("document.getElementById('state').textContent === 'converged'", timeout=30000)
