"""The report in a real browser (issue 35): a report of three runs loads in headless Chromium
without console errors, every figure decodes with a non-zero size, and the overview is there.

Needs Playwright (the ``test`` extra) and a Chromium: ``BUNKER_EXUDYN_CHROMIUM`` or Debian's
``/usr/bin/chromium`` / ``chromium-headless-shell`` (``.ci/run`` installs Debian's package). The
test skips, saying which is missing, where either is absent."""
from __future__ import annotations

import os
import shutil

import pytest

from bunker_exudyn.studies.views.report import write_report
from report_runs import SUMMARIES, write_runs  # tests/report_runs.py

sync_api = pytest.importorskip("playwright.sync_api", reason="Playwright is not installed (pip install '.[test]')")
#: Flags for a root, sandboxed, offline machine (no first-run pages, no calls home). [-]
CHROMIUM_FLAGS = ("--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                  "--disable-sync", "--no-first-run", "--disable-quic")


def _chromium() -> str | None:
    candidates = [os.environ.get("BUNKER_EXUDYN_CHROMIUM"), shutil.which("chromium-headless-shell"),
                  shutil.which("chromium"), "/usr/bin/chromium"]
    return next((c for c in candidates if c and os.path.isfile(c) and os.access(c, os.X_OK)), None)


def test_report_of_three_runs_in_headless_chromium(tmp_path):
    executable = _chromium()
    if executable is None:
        pytest.skip("no Chromium (install Debian's chromium or set BUNKER_EXUDYN_CHROMIUM)")
    page_path = write_report(write_runs(tmp_path / "runs"), tmp_path / "runs" / "report.html")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=executable, args=list(CHROMIUM_FLAGS))
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            problems: list[str] = []
            page.on("console", lambda msg: problems.append(f"console {msg.type}: {msg.text}")
                    if msg.type in ("error", "warning") else None)
            page.on("pageerror", lambda exc: problems.append(f"page error: {exc}"))
            page.on("requestfailed", lambda request: problems.append(f"request failed: {request.url}"))
            page.goto(page_path.as_uri(), wait_until="load")
            assert problems == []
            images = page.eval_on_selector_all(
                "img", "els => els.map(e => [e.alt, e.complete, e.naturalWidth, e.naturalHeight])")
            assert len(images) == 4
            for alt, complete, width, height in images:
                assert complete and width > 0 and height > 0, alt
            assert page.title().startswith("BUNKER PRO simulations compared with measurements: 3 runs")
            overview = page.locator("#overview")
            assert overview.is_visible()
            rows = overview.locator("tr")
            assert rows.count() == 1 + len(SUMMARIES)
            assert "step-steer" in rows.nth(2).inner_text() and "run_1_step-steer" in rows.nth(2).inner_text()
            # the raw tables are folded: their rows are not shown until opened
            details = page.locator("details").first
            assert not details.locator("h4").first.is_visible()
            details.locator("summary").click()
            assert details.locator("h4").first.is_visible()
        finally:
            browser.close()
