"""The app in a real browser: Playwright driving Debian's chromium against the real server
(`python -m annotate_app serve`, what `make app` runs). Every edit test follows a person's
path (select, move on, change the selection, act) and then reads the SQLite store."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import time
from pathlib import Path
from urllib.request import urlopen

import pandas as pd
import psutil
import pytest
import yaml
from conftest import build_small_data

from annotate_app.access import Users
from pipeline.label_store import LabelStore

ROOT = Path(__file__).resolve().parents[1]
ARTIFACTS = ROOT / "tests" / "artifacts"
CHROMIUM = "/usr/bin/chromium"
PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())
BROWSER_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--no-first-run"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve(data: Path, *args: str, env: dict | None = None) -> tuple[subprocess.Popen, str]:
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "annotate_app", "serve", "--port", str(port), *args], cwd=ROOT,
        env={**os.environ, "RINGSIDE_DATA": str(data), **(env or {})},
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    for _ in range(120):
        try:
            urlopen(f"{url}/_stcore/health", timeout=1)
            return proc, url
        except OSError:
            time.sleep(0.5)
    proc.kill()
    pytest.fail("streamlit did not come up")


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    if not Path(CHROMIUM).exists():
        pytest.fail(f"{CHROMIUM} is missing: `make test` installs Debian's chromium")
    d = build_small_data(tmp_path_factory.mktemp("browser") / "data", takes=2, seconds=20,
                         through="graph")
    from planner.bouts import BoutSpec, play, write_bout

    bout = play(BoutSpec("demo", "long", "short", 6.0, 1), d / "curated", PARAMS["planner"])
    write_bout(bout, d / "bouts" / "demo", d / "raw", d / "curated", 0.1)
    return d


@pytest.fixture(scope="module")
def server(data):
    proc, url = _serve(data)  # the default address
    yield url, data, proc
    proc.terminate()
    proc.wait(10)


def _browser(pw):
    from playwright.sync_api import expect

    expect.set_options(timeout=20_000)  # a shared, busy machine: reruns can take seconds
    return pw.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS)


def _settle(page, quiet_ms: int = 600) -> None:
    """Wait until the app has finished its reruns (no run for ``quiet_ms``)."""
    page.wait_for_function("""(quiet) => {
        const app = document.querySelector('[data-testid="stApp"]');
        const now = Date.now();
        if (app.getAttribute("data-test-script-state") === "running") window._busyAt = now;
        return now - (window._busyAt || 0) > quiet;
    }""", arg=quiet_ms, polling=100, timeout=60_000)


def _store(d: Path) -> LabelStore:
    return LabelStore(d / "labels" / "labels.sqlite")


def _segments(d: Path, take: str, fighter: str) -> pd.DataFrame:
    a = pd.read_parquet(d / "curated" / "actions.parquet")
    return a[(a["take_id"] == take) & (a["fighter"] == fighter)].sort_values(
        "start_t", ignore_index=True)


def test_the_server_listens_on_loopback_only(server):
    _, _, proc = server
    listening = [c.laddr for p in [psutil.Process(proc.pid), *psutil.Process(proc.pid).children(
        recursive=True)] for c in p.net_connections("inet") if c.status == psutil.CONN_LISTEN]
    assert listening and {a.ip for a in listening} <= {"127.0.0.1", "::1"}, listening


def test_exposing_without_a_login_refuses_in_one_line(data):
    out = subprocess.run([sys.executable, "-m", "annotate_app", "serve", "--address", "0.0.0.0",
                          "--port", str(_free_port())], cwd=ROOT, capture_output=True, text=True,
                         env={**os.environ, "RINGSIDE_DATA": str(data)}, timeout=60)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and out.stderr.startswith("error: refusing to serve")


def test_edits_act_on_the_selected_segment_whatever_the_route(server):
    from playwright.sync_api import expect, sync_playwright

    url, d, _ = server
    store = _store(d)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as pw:
        browser = _browser(pw)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        page.goto(f"{url}/annotate?take=synth_001")  # a deep link, before the name is known
        page.get_by_label("Your name").fill("browser tester")
        page.get_by_role("button", name="Start").click()
        expect(page.get_by_role("button", name="Relabel")).to_be_visible(timeout=30000)
        segment = page.get_by_label("Segment")
        take_box = page.get_by_role("combobox", name="Take")
        expect(take_box).to_have_value("synth_001")  # the link's take, not the first
        describe = page.get_by_test_id("stMarkdown").filter(has_text=re.compile(r"from .* to "))

        def selected() -> tuple[str, int, float, float]:
            text = describe.first.inner_text()
            a, b = (float(x) for x in re.findall(r"from ([\d.]+) to ([\d.]+) s", text)[0])
            fighter = "A" if page.get_by_role("radio", name="A").is_checked() else "B"
            return fighter, int(segment.input_value()), a, b

        segment.fill("3")  # typing a number
        segment.press("Enter")
        expect(segment).to_have_value("3", timeout=15000)
        page.get_by_role("heading", name="Annotate").click()
        _settle(page)  # leaving the box commits its value again: let that rerun end first
        # The key bindings are a script the page installs once its frame has loaded (slow on
        # a busy machine); a person sees the page before pressing keys, so wait for it too.
        page.wait_for_function("() => !!document.getElementById('ringside-keys')",
                               polling=100, timeout=60_000)
        page.keyboard.press("j")
        expect(segment).to_have_value("4", timeout=30000)
        page.keyboard.press("k")
        expect(segment).to_have_value("3", timeout=30000)
        page.keyboard.press("j")
        page.keyboard.press("j")
        expect(segment).to_have_value("5", timeout=30000)
        segs = _segments(d, "synth_001", "A")
        expect(describe.first).to_contain_text(f"from {segs.loc[5, 'start_t']:.2f} to")
        expect(page.get_by_label("New start (s)")).to_have_value(f"{segs.loc[5, 'start_t']:.3f}")
        page.get_by_role("button", name="Relabel").click()  # untouched: nothing to change
        expect(page.get_by_text("is already this segment's label")).to_be_visible(timeout=15000)
        assert store.events().empty

        # A timeline click on fighter B's row (the lower one) picks that segment.
        chart = page.locator(".js-plotly-plot").first
        plot = chart.locator(".nsewdrag").first.bounding_box()
        page.mouse.click(plot["x"] + plot["width"] * 0.7, plot["y"] + plot["height"] * 0.75)
        # The click's rerun done: one Fighter box again, on B.
        page.wait_for_function("""() => {
            const b = [...document.querySelectorAll('[data-testid="stRadio"] input')]
                .filter((i) => i.closest('label') && i.closest('label').innerText.trim() === 'B');
            return b.length === 1 && b[0].checked;
        }""", polling=100, timeout=30_000)
        _settle(page)
        page.wait_for_timeout(1500)
        fighter, k, a, b = selected()
        segs = _segments(d, "synth_001", fighter)
        assert (round(segs.loc[k, "start_t"], 2), round(segs.loc[k, "end_t"], 2)) == (a, b)
        label_box = page.get_by_role("combobox", name="Label")
        expect(label_box).to_have_value(segs.loc[k, "label"])
        new = "jab" if segs.loc[k, "label"] != "jab" else "guard"
        label_box.click()  # typing filters the options (the list is long and virtualised)
        page.keyboard.type(new)
        page.get_by_role("option", name=new, exact=True).click()
        page.get_by_role("button", name="Relabel").click()
        expect(describe.first).to_contain_text(f"{new} (", timeout=15000)
        cur = store.current_labels()
        assert cur[["take_id", "fighter", "label", "annotator"]].values.tolist() == [
            ["synth_001", fighter, new, "browser tester"]]
        assert (cur["start_t"].iloc[0], cur["end_t"].iloc[0]) == pytest.approx(
            (segs.loc[k, "start_t"], segs.loc[k, "end_t"]))

        # Move on, then move the start one frame later from where the box says it is.
        page.get_by_role("heading", name="Annotate").click()
        page.keyboard.press("j")
        expect(segment).to_have_value(str(k + 1), timeout=15000)
        start = float(segs.loc[k + 1, "start_t"])
        new_start = page.get_by_label("New start (s)")
        expect(new_start).to_have_value(f"{start:.3f}")
        new_start.fill(f"{start + 0.05:.3f}")
        new_start.press("Enter")
        page.get_by_role("button", name="Move start").click()
        expect(describe.first).to_contain_text(f"from {start + 0.05:.2f} to", timeout=15000)
        moved = store.current_labels().sort_values("start_t")
        assert moved["end_t"].tolist()[-2] == pytest.approx(start + 0.05)
        assert moved["start_t"].tolist()[-1] == pytest.approx(start + 0.05)
        assert moved["label"].tolist()[-1] == segs.loc[k + 1, "label"]

        # Accept a cluster for the next segment: the button names that segment's cluster.
        page.get_by_role("heading", name="Annotate").click()
        page.keyboard.press("j")
        expect(segment).to_have_value(str(k + 2), timeout=15000)
        cluster = int(segs.loc[k + 2, "cluster_id"])
        accept = page.get_by_role("button", name=re.compile("^Accept"))
        expect(accept).to_have_text(
            f"Accept '{segs.loc[k + 2, 'label']}' for all of cluster {cluster} in this take")
        before = len(store.events())
        accept.click()
        actions = pd.read_parquet(d / "curated" / "actions.parquet")
        n = int(((actions["cluster_id"] == cluster) & (actions["take_id"] == "synth_001")).sum())
        for _ in range(60):
            if len(store.events()) >= before + n:
                break
            time.sleep(0.25)
        added = store.events().iloc[before:]
        assert len(added) == n and set(added["value"]) == {segs.loc[k + 2, "label"]}
        page.screenshot(path=str(ARTIFACTS / "annotate.png"), full_page=True)

        page.reload()  # the name is kept, and so is the page and the take
        expect(page.get_by_role("button", name="Relabel")).to_be_visible(timeout=30000)
        expect(page.get_by_role("button", name="Start", exact=True)).to_have_count(0)
        expect(take_box).to_have_value("synth_001")
        page.get_by_role("link", name="Timing").click()
        expect(page.get_by_text("Defense delay after attack start")).to_be_visible(timeout=30000)
        expect(page.locator(".js-plotly-plot")).to_have_count(3, timeout=30000)
        page.screenshot(path=str(ARTIFACTS / "timing.png"), full_page=True)
        browser.close()


def test_bouts_view_shows_the_animation_and_the_timeline(server):
    from playwright.sync_api import expect, sync_playwright

    url, d, _ = server
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as pw:
        browser = _browser(pw)
        page = browser.new_page(viewport={"width": 1400, "height": 1400})
        page.goto(f"{url}/bouts")
        page.get_by_label("Your name").fill("viewer")
        page.get_by_role("button", name="Start").click()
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


def test_exposed_app_logs_in_and_records_the_logged_in_name(data, tmp_path):
    from playwright.sync_api import expect, sync_playwright

    users = tmp_path / "users"
    Users(users, create=True).add("dana", "a long passphrase")
    proc, url = _serve(data, "--address", "0.0.0.0", env={"RINGSIDE_APP_USERS": str(users)})
    try:
        with sync_playwright() as pw:
            browser = _browser(pw)
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.goto(f"{url}/annotate?annotator=mallory")  # a name in the URL is no login
            expect(page.get_by_text("served to the network")).to_be_visible(timeout=30000)
            page.get_by_label("User name").fill("dana")
            page.get_by_role("textbox", name="Password").fill("not it")
            page.get_by_role("button", name="Log in").click()
            expect(page.get_by_text("Wrong user name or password")).to_be_visible(timeout=15000)
            page.get_by_role("textbox", name="Password").fill("a long passphrase")
            page.get_by_role("button", name="Log in").click()
            expect(page.get_by_role("button", name="Relabel")).to_be_visible(timeout=30000)
            page.get_by_label("or a new label").fill("from dana")
            page.get_by_label("or a new label").press("Enter")
            before = len(_store(data).events())
            page.get_by_role("button", name="Relabel").click()
            for _ in range(120):  # the typed text shows at once: wait for the store instead
                if len(_store(data).events()) > before:
                    break
                time.sleep(0.25)
            browser.close()
        rows = _store(data).events().iloc[before:]
        assert rows[["value", "annotator"]].values.tolist() == [["from dana", "dana"]]
        assert "mallory" not in set(_store(data).events()["annotator"])
    finally:
        proc.terminate()
        proc.wait(10)
