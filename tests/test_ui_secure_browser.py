"""The web page on a secure stack, in a real headless browser: router, sim, service and
`qpservo ui` all `--secure` (the UI as the operator role); the page asks for the operator
token before its first action and refuses a wrong one."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import pytest
from test_ui_browser import CHROMIUM, CHROMIUM_ARGS, free_port, get_json, wait_for_page

from qpservo.security.certificates import Validity
from qpservo.security.init import write_credentials
from qpservo_clients.launch import Stack

pytestmark = pytest.mark.slow
NAME = "ui-secure"


@pytest.fixture(scope="module")
def secure_page_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, str]]:
    """(page URL, operator token) of a secure stack serving the page."""
    secure = write_credentials(tmp_path_factory.mktemp("creds"), [], Validity.days_from_now(1))
    port = free_port()
    with Stack(secure=secure, log_dir=tmp_path_factory.mktemp("logs")) as stack:
        stack.start("sim", ["sim", "panda", "--scene", "ball-1", "--name", NAME])
        stack.start("serve", ["serve", "--robot", "panda", "--name", NAME])
        stack.start("ui", ["ui", "--port", str(port), "--name", NAME])
        url = f"http://127.0.0.1:{port}/"
        wait_for_page(stack, url, lambda state: bool(state["status"] and state["status"]["state"] == "idle"))
        yield url, secure.operator_token()


def _page(browser: Any, url: str, answer: str, dialogs: list[str]) -> Any:
    page = browser.new_context().new_page()

    def on_dialog(dialog: Any) -> None:
        dialogs.append(dialog.message)
        dialog.accept(answer)

    page.on("dialog", on_dialog)
    page.goto(url)
    page.wait_for_function("window.qpui.frames.left >= 1", timeout=20000)
    return page


def test_the_page_asks_for_the_operator_token_and_refuses_a_wrong_one(secure_page_url: tuple[str, str]) -> None:
    url, token = secure_page_url
    if not CHROMIUM.exists():
        pytest.fail(f"{CHROMIUM} is missing (`./dev test` installs Debian's chromium)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        wrong: list[str] = []
        page = _page(browser, url, "not-the-token", wrong)
        page.click("#stop")
        page.wait_for_function("document.getElementById('notice').textContent.includes('operator token')",
                               timeout=5000)
        time.sleep(0.5)
        assert len(wrong) == 1 and "token" in wrong[0].lower()
        assert get_json(url + "api/state")["status"]["state"] != "halted"  # the stop never went out
        right: list[str] = []
        page = _page(browser, url, token, right)
        page.click("#stop")
        page.wait_for_function("document.getElementById('reason').textContent.includes('stopped')", timeout=5000)
        page.click("#resume")  # the token is kept for the tab: asked once
        page.wait_for_function("document.getElementById('state').textContent !== 'halted'", timeout=5000)
        assert len(right) == 1
        browser.close()
