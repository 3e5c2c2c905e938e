"""The app in a real browser: Playwright driving Debian's chromium against `streamlit run`."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import time
from pathlib import Path
from urllib.request import urlopen

import pytest
import yaml
from conftest import build_small_data

from pipeline.label_store import LabelStore

ROOT = Path(__file__).resolve().parents[1]
ARTIFACTS = ROOT / "tests" / "artifacts"
CHROMIUM = "/usr/bin/chromium"
PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    if not Path(CHROMIUM).exists():
        pytest.fail(f"{CHROMIUM} is missing: `make test` installs Debian's chromium")
    d = build_small_data(tmp_path_factory.mktemp("browser") / "data", takes=1, seconds=20,
                         through="graph")
    from planner.bouts import BoutSpec, play, write_bout

    bout = play(BoutSpec("demo", "long", "short", 6.0, 1), d / "curated", PARAMS["planner"])
    write_bout(bout, d / "bouts" / "demo", d / "raw", d / "curated", 6)
    port = _free_port()
    env = {**os.environ, "RINGSIDE_DATA": str(d)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "streamlit", "run", str(ROOT / "annotate_app" / "app.py"),
         "--server.headless", "true", "--server.port", str(port), "--server.address",
         "127.0.0.1", "--browser.gatherUsageStats", "false"],
        cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    for _ in range(120):
        try:
            urlopen(f"{url}/_stcore/health", timeout=1)
            break
        except OSError:
            time.sleep(0.5)
    else:
        proc.kill()
        pytest.fail("streamlit did not come up")
    yield url, d
    proc.terminate()
    proc.wait(10)


def test_relabel_persists_and_timing_shows_the_histogram(server):
    from playwright.sync_api import expect, sync_playwright

    url, d = server
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=[
            "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
            "--disable-component-update", "--disable-sync", "--no-first-run"])
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        page.goto(url)
        page.get_by_label("Your name").fill("browser tester")
        page.get_by_role("button", name="Start").click()
        expect(page.get_by_role("heading", name="Takes")).to_be_visible(timeout=30000)
        page.screenshot(path=str(ARTIFACTS / "takes.png"))
        page.get_by_role("link", name="Annotate").click()
        expect(page.get_by_role("button", name="Relabel")).to_be_visible(timeout=30000)
        segment = page.get_by_label("Segment")
        segment.fill("3")
        segment.press("Enter")
        expect(segment).to_have_value("3", timeout=15000)
        page.get_by_role("heading", name="Annotate").click()
        page.keyboard.press("j")  # the keyboard shortcut for the next segment
        expect(segment).to_have_value("4", timeout=15000)
        page.get_by_label("or a new label").fill("browser label")
        page.get_by_label("or a new label").press("Enter")
        page.get_by_role("button", name="Relabel").click()
        expect(page.get_by_text("browser label").first).to_be_visible(timeout=30000)
        page.screenshot(path=str(ARTIFACTS / "annotate.png"), full_page=True)
        page.reload()
        expect(page.get_by_role("button", name="Start")).to_be_visible(timeout=30000)
        stored = LabelStore(d / "labels" / "labels.sqlite").current_labels()
        assert stored["label"].tolist() == ["browser label"]
        assert stored["annotator"].tolist() == ["browser tester"]
        page.get_by_label("Your name").fill("browser tester")
        page.get_by_role("button", name="Start").click()
        page.get_by_role("link", name="Annotate").click()
        expect(page.get_by_text("browser label").first).to_be_visible(timeout=30000)
        page.get_by_role("link", name="Timing").click()
        expect(page.get_by_text("Defense delay after attack start")).to_be_visible(timeout=30000)
        expect(page.locator(".js-plotly-plot").first).to_be_visible()
        page.screenshot(path=str(ARTIFACTS / "timing.png"), full_page=True)
        browser.close()


def test_bouts_view_shows_the_animation_and_the_timeline(server):
    from playwright.sync_api import expect, sync_playwright

    url, d = server
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=[
            "--headless", "--no-sandbox", "--disable-background-networking",
            "--disable-component-update", "--disable-sync", "--no-first-run"])
        page = browser.new_page(viewport={"width": 1400, "height": 1400})
        page.goto(f"{url}/bouts")
        page.get_by_label("Your name").fill("viewer")
        page.get_by_role("button", name="Start").click()
        page.get_by_role("link", name="Bouts").click()
        expect(page.get_by_role("heading", name="Bouts")).to_be_visible(timeout=30000)
        expect(page.locator(".js-plotly-plot")).to_have_count(2, timeout=60000)
        expect(page.get_by_text("A hits")).to_be_visible()
        expect(page.get_by_text("play", exact=True).first).to_be_visible(timeout=30000)
        slider = page.get_by_text(re.compile(r"^t = \d")).first
        expect(slider).to_contain_text("0.00", timeout=30000)
        page.get_by_text("play", exact=True).first.click()  # the animation runs in the page
        page.wait_for_timeout(1500)
        expect(slider).not_to_contain_text("0.00")  # it moved on
        page.screenshot(path=str(ARTIFACTS / "bouts.png"), full_page=True)
        browser.close()
