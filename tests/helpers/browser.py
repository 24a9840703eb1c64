"""Headless Chromium over the DevTools protocol: ``check_report`` loads a page and
returns what it shows and what Chromium reported as wrong (tests/test_browser.py tests
the checker on small pages, tests/test_reliability.py the CI report)."""

from __future__ import annotations

import base64
import json
import os
import select
import shutil
import subprocess
import time
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
BASH = shutil.which("bash") or "/bin/bash"
# .ci/run sets SMPVISCO_REQUIRE_BROWSER: there a missing browser is a failure, not a skip.
REQUIRED = os.environ.get("SMPVISCO_REQUIRE_BROWSER") == "1"
_skip_without_chromium = pytest.mark.skipif(
    CHROMIUM is None and not REQUIRED,
    reason="chromium is not installed (.ci/run installs Debian's package)",
)


def needs_chromium(test):
    """Mark ``test`` as a browser test, skipped without Chromium (outside CI)."""
    return pytest.mark.browser(_skip_without_chromium(test))


FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--hide-scrollbars",
    "--remote-debugging-pipe",
)
SCREEN = {"width": 1280, "height": 900, "deviceScaleFactor": 1, "mobile": False}
TIMEOUT_S = 120.0

# Evaluated in the page after its load event: every image decoded (or failed), then a
# short pause for anything scheduled by the page's scripts, then what the page shows.
PROBE = """(async () => {
  await Promise.all(Array.from(document.images).map(i => i.decode().catch(() => null)));
  await new Promise(resolve => setTimeout(resolve, 200));
  return {
    images: Array.from(document.images).map(
      img => ({alt: img.alt, width: img.naturalWidth, height: img.naturalHeight})),
    headings: Array.from(document.querySelectorAll("h2")).map(h => h.textContent),
  };
})()"""


class DevTools:
    """Headless Chromium and its DevTools pipe: JSON messages ended by NUL, commands on
    the browser's fd 3, replies and events on its fd 4."""

    def __init__(self, tmp: Path):
        assert CHROMIUM is not None, "chromium is required here (SMPVISCO_REQUIRE_BROWSER=1)"
        command_read, self._command = os.pipe()
        self._replies, reply_write = os.pipe()
        self._log = open(tmp / "chromium.log", "wb")  # noqa: SIM115 (closed in close())
        self.process = subprocess.Popen(
            [  # bash: dash refuses redirections of file descriptors above 9
                BASH,
                "-c",
                f'exec "$0" "$@" 3<&{command_read} 4>&{reply_write}',
                CHROMIUM,
                *FLAGS,
                f"--user-data-dir={tmp / 'chromium-profile'}",
                "about:blank",
            ],
            pass_fds=(command_read, reply_write),
            stdin=subprocess.DEVNULL,
            stdout=self._log,
            stderr=self._log,
        )
        os.close(command_read)
        os.close(reply_write)
        self._buffer, self._last_id, self.events = b"", 0, []

    def call(self, method: str, session: str | None = None, **params) -> dict:
        """Send a command and return its result; events that arrive meanwhile are kept."""
        self._last_id += 1
        message = {"id": self._last_id, "method": method, "params": params}
        if session is not None:
            message["sessionId"] = session
        os.write(self._command, json.dumps(message).encode() + b"\0")
        while True:
            reply = self._receive()
            if reply.get("id") == self._last_id:
                assert "error" not in reply, f"{method}: {reply['error']}"
                return reply.get("result", {})
            self.events.append(reply)

    def wait_for(self, method: str, session: str) -> dict:
        """The first event ``method`` of ``session`` (already received or next)."""
        for event in self.events:
            if event.get("method") == method and event.get("sessionId") == session:
                return event
        while True:
            event = self._receive()
            self.events.append(event)
            if event.get("method") == method and event.get("sessionId") == session:
                return event

    def _receive(self) -> dict:
        deadline = time.monotonic() + TIMEOUT_S
        while b"\0" not in self._buffer:
            remaining = deadline - time.monotonic()
            ready, _, _ = select.select([self._replies], [], [], max(remaining, 0.0))
            assert ready, f"no answer from chromium in {TIMEOUT_S} s"
            data = os.read(self._replies, 1 << 20)
            assert data, "chromium closed its DevTools pipe (see chromium.log)"
            self._buffer += data
        message, _, self._buffer = self._buffer.partition(b"\0")
        return json.loads(message)

    def close(self) -> None:
        try:
            if self.process.poll() is None:
                self.call("Browser.close")
        except (AssertionError, OSError):
            pass  # already gone: killed below if it lingers
        finally:
            try:
                self.process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
            os.close(self._command)
            os.close(self._replies)
            self._log.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _remote_text(value: dict) -> str:
    if "value" in value:
        return str(value["value"])
    return value.get("description", value.get("type", "?"))


def problems_of(events, session: str) -> list[str]:
    """Console errors, uncaught exceptions and error log entries among ``events``."""
    out = []
    for event in events:
        if event.get("sessionId") != session:
            continue
        method, params = event.get("method"), event.get("params", {})
        if method == "Runtime.consoleAPICalled" and params["type"] in ("error", "assert"):
            args = " ".join(_remote_text(a) for a in params.get("args", []))
            out.append(f"console.{params['type']}: {args}")
        elif method == "Runtime.exceptionThrown":
            details = params["exceptionDetails"]
            thrown = details.get("exception", {})
            out.append(f"exception: {thrown.get('description', details.get('text', '?'))}")
        elif method == "Log.entryAdded" and params["entry"]["level"] == "error":
            entry = params["entry"]
            out.append(f"log ({entry['source']}): {entry['text']} {entry.get('url', '')}")
    return out


def check_report(report: Path, tmp: Path, screenshot_name: str = "report_first_screen.png"):
    """Load ``report`` in headless Chromium; returns the findings (images with their
    natural sizes, h2 headings, and the problems Chromium reported) and the screenshot."""
    with DevTools(tmp) as browser:
        target = browser.call("Target.createTarget", url="about:blank")["targetId"]
        session = browser.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log"):
            browser.call(f"{domain}.enable", session)
        browser.call("Emulation.setDeviceMetricsOverride", session, **SCREEN)
        browser.call("Page.navigate", session, url=report.resolve().as_uri())
        browser.wait_for("Page.loadEventFired", session)
        shown = browser.call(
            "Runtime.evaluate", session, expression=PROBE, awaitPromise=True, returnByValue=True
        )
        assert "exceptionDetails" not in shown, shown
        image = browser.call("Page.captureScreenshot", session, format="png")["data"]
        problems = problems_of(browser.events, session)
    artifacts = Path(os.environ.get("SMPVISCO_CI_ARTIFACTS", tmp))
    artifacts.mkdir(parents=True, exist_ok=True)
    screenshot = artifacts / screenshot_name
    screenshot.write_bytes(base64.b64decode(image))
    return {**shown["result"]["value"], "problems": problems}, screenshot


INJECTED = (
    '<script>console.error("injected console error");'
    'throw new Error("injected thrown error");</script>'
)


def inject_errors(report: Path, copy: Path) -> Path:
    """A copy of ``report`` with a console.error and a thrown error at the end of <body>."""
    html = report.read_text()
    assert "</body>" in html
    copy.write_text(html.replace("</body>", INJECTED + "</body>", 1))
    return copy


def assert_injected_errors_caught(findings) -> None:
    problems = findings["problems"]
    assert any(p.startswith("console.error: injected console error") for p in problems), problems
    assert any("exception: Error: injected thrown error" in p for p in problems), problems
