"""The self-contained report in a real browser (headless Chromium from Debian's package).

``check_report`` (tests/helpers/browser.py) drives headless Chromium over the DevTools
protocol on a pipe (``--remote-debugging-pipe``: no port, no extra package) and loads the
report unchanged.
Chromium's own events are the record of what went wrong: ``Runtime.consoleAPICalled``
of type error or assert, ``Runtime.exceptionThrown`` (uncaught errors, also in inline
scripts) and ``Log.entryAdded`` of level error (a resource that failed to load or was
blocked).  After the load event the page is asked for the natural size of every image,
once decoded, and for its section headings; a screenshot of the first screen (1280 x 900)
is kept (``$SMPVISCO_CI_ARTIFACTS`` when set, as .ci/run does: .ci/artifacts; else the
test's tmp folder).  The full report of a CI run is checked in tests/test_reliability.py
(it needs the run), together with a copy of it with an injected ``console.error`` and a
thrown error, which must be caught; here the checker is tested on small pages.
"""

from __future__ import annotations

import base64
from pathlib import Path

from helpers.browser import (
    assert_injected_errors_caught,
    check_report,
    inject_errors,
    needs_chromium,
)

PNG_1x1 = base64.b64encode(
    bytes.fromhex(
        "89504e470d0a1a0a0000000d4948445200000001000000010806000000"
        "1f15c4890000000d49444154789c6360f80f0000010101005f2ab6b60000000049454e44ae426082"
    )
).decode()


def _page(tmp: Path, body: str, name: str = "page.html") -> Path:
    path = tmp / name
    path.write_text(f"<!DOCTYPE html><html><head><title>t</title></head><body>{body}</body></html>")
    return path


@needs_chromium
def test_checker_sees_decoded_images_and_sections(tmp_path):
    page = _page(
        tmp_path,
        f'<h2>Fig. 1</h2><img alt="one" src="data:image/png;base64,{PNG_1x1}"><h2>Claims</h2>'
        '<script>console.log("a log line is no problem"); console.warn("nor a warning")</script>',
    )
    findings, screenshot = check_report(page, tmp_path)
    assert findings["images"] == [{"alt": "one", "width": 1, "height": 1}]
    assert findings["headings"] == ["Fig. 1", "Claims"]
    assert findings["problems"] == []
    assert screenshot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@needs_chromium
def test_checker_catches_a_broken_image_and_a_script_error(tmp_path):
    page = _page(
        tmp_path,
        '<img alt="broken" src="data:image/png;base64,AAAA"><script>undefinedCall();</script>',
    )
    findings, _ = check_report(page, tmp_path)
    assert findings["images"][0]["width"] == 0
    assert any("undefinedCall is not defined" in p for p in findings["problems"])


@needs_chromium
def test_checker_catches_injected_console_error_and_thrown_error(tmp_path):
    # the same injection tests/test_reliability.py makes into a copy of the CI report
    page = _page(tmp_path, f'<h2>Summary</h2><img alt="one" src="data:image/png;base64,{PNG_1x1}">')
    clean, _ = check_report(page, tmp_path)
    assert clean["problems"] == []
    findings, _ = check_report(inject_errors(page, tmp_path / "injected.html"), tmp_path)
    assert_injected_errors_caught(findings)
    assert findings["images"] == clean["images"]  # the page itself still renders


@needs_chromium
def test_checker_catches_a_resource_that_fails_to_load(tmp_path):
    # Chromium's log, not the page: a missing file is reported by the network stack
    page = _page(tmp_path, '<img alt="gone" src="missing.png">')
    findings, _ = check_report(page, tmp_path)
    assert findings["images"][0]["width"] == 0
    assert any(p.startswith("log (network)") and "missing.png" in p for p in findings["problems"])
