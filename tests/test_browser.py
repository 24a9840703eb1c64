"""The self-contained report in a real browser (headless Chromium from Debian's package).

``check_report`` loads a copy of the report with a small probe script added at the top of
its <head>: the probe records script errors and console errors and, after the page has
loaded, writes the natural size of every image and the section headings into the DOM,
which ``--dump-dom`` returns.  A screenshot of the first screen is kept
(``$SMPVISCO_CI_ARTIFACTS`` when set, as .ci/run does, else the test's tmp folder).
The full report of a CI run is checked in tests/test_reliability.py (it needs the run);
here the checker is tested on small pages, one of them broken, so it can fail.
"""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
# .ci/run sets SMPVISCO_REQUIRE_BROWSER: there a missing browser is a failure, not a skip.
REQUIRED = os.environ.get("SMPVISCO_REQUIRE_BROWSER") == "1"
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None and not REQUIRED,
    reason="chromium is not installed (.ci/run installs Debian's package)",
)

PROBE = """<script>
window.__problems = [];
window.addEventListener("error", function (e) {
  var what = e.message || (e.target && (e.target.src || "").slice(0, 60));
  window.__problems.push("error: " + what);
}, true);
(function () {
  var original = console.error;
  console.error = function () {
    window.__problems.push("console.error: " + Array.from(arguments).join(" "));
    original.apply(console, arguments);
  };
})();
window.addEventListener("load", function () {
  var images = Array.from(document.images).map(function (img) {
    return {alt: img.alt, width: img.naturalWidth, height: img.naturalHeight};
  });
  var headings = Array.from(document.querySelectorAll("h2")).map(function (h) {
    return h.textContent;
  });
  var pre = document.createElement("pre");
  pre.id = "__probe";
  pre.textContent = JSON.stringify({images: images, headings: headings,
                                    problems: window.__problems});
  document.body.appendChild(pre);
});
</script>"""

FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--hide-scrollbars",
)


def _chromium(tmp: Path, *args: str) -> subprocess.CompletedProcess:
    assert CHROMIUM is not None, "chromium is required here (SMPVISCO_REQUIRE_BROWSER=1)"
    profile = tmp / "chromium-profile"
    return subprocess.run(
        [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args],
        capture_output=True,
        text=True,
        timeout=180,
        check=True,
    )


def check_report(report: Path, tmp: Path, screenshot_name: str = "report_first_screen.png"):
    """Load ``report`` in headless Chromium; returns the probe's findings (images with
    their natural sizes, h2 headings, script and console errors) and the screenshot path."""
    html = report.read_text()
    probed = tmp / "probed.html"
    probed.write_text(html.replace("<head>", "<head>" + PROBE, 1))
    dom = _chromium(tmp, "--virtual-time-budget=10000", "--dump-dom", probed.as_uri()).stdout
    match = re.search(r'<pre id="__probe">(.*?)</pre>', dom, flags=re.S)
    assert match, "the probe did not run: the page did not finish loading"
    text = match.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">")
    findings = json.loads(text.replace("&amp;", "&"))
    artifacts = Path(os.environ.get("SMPVISCO_CI_ARTIFACTS", tmp))
    artifacts.mkdir(parents=True, exist_ok=True)
    screenshot = artifacts / screenshot_name
    _chromium(tmp, "--window-size=1280,900", f"--screenshot={screenshot}", report.as_uri())
    return findings, screenshot


PNG_1x1 = base64.b64encode(
    bytes.fromhex(
        "89504e470d0a1a0a0000000d4948445200000001000000010806000000"
        "1f15c4890000000d49444154789c6360f80f0000010101005f2ab6b60000000049454e44ae426082"
    )
).decode()


def _page(tmp: Path, body: str) -> Path:
    path = tmp / "page.html"
    path.write_text(f"<!DOCTYPE html><html><head><title>t</title></head><body>{body}</body></html>")
    return path


@needs_chromium
def test_checker_sees_decoded_images_and_sections(tmp_path):
    page = _page(
        tmp_path,
        f'<h2>Fig. 1</h2><img alt="one" src="data:image/png;base64,{PNG_1x1}"><h2>Claims</h2>',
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
    assert any("undefinedCall" in p for p in findings["problems"])
