"""The annotation app's speed on a 90-s default take: server time per `j` press and per frame
step (AppTest), the same in a real browser (Playwright + Debian's chromium, press to page
updated), and one save. AppTest's own cost is measured on an empty page in the same run."""

from __future__ import annotations

import os
import re
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.request import urlopen

ROOT = Path(__file__).resolve().parents[1]
APP = ROOT / "annotate_app" / "app.py"
CHROMIUM = "/usr/bin/chromium"


def _median_ms(times: list[float]) -> float:
    return round(1000 * statistics.median(times), 1)


def server_times(data: Path, runs: int) -> dict:
    """AppTest: Annotate view of the first take, then `runs` j presses and frame steps."""
    from streamlit import config
    from streamlit.testing.v1 import AppTest

    os.environ["RINGSIDE_DATA"] = str(data)
    config.set_option("server.address", "127.0.0.1")
    at = AppTest.from_file(str(APP), default_timeout=60)
    at.session_state["annotator"] = "bench"
    at.run()
    t0 = time.perf_counter()
    at.switch_page("views/annotate.py").run()
    first = time.perf_counter() - t0
    assert not at.exception, at.exception
    presses, steps = [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        at.button(key="next_seg").click().run()
        presses.append(time.perf_counter() - t0)
    for _ in range(runs):
        frame = at.slider(key="frame").value
        t0 = time.perf_counter()
        at.slider(key="frame").set_value(frame + 1).run()
        steps.append(time.perf_counter() - t0)
    with tempfile.TemporaryDirectory() as tmp:
        empty = Path(tmp) / "empty.py"
        empty.write_text("import streamlit as st\nst.button('x', key='x')\n")
        floor_at = AppTest.from_file(str(empty)).run()
        floor = []
        for _ in range(runs):
            t0 = time.perf_counter()
            floor_at.button(key="x").click().run()
            floor.append(time.perf_counter() - t0)
    return {"annotate_first_view_s": round(first, 3), "j_press_ms": _median_ms(presses),
            "j_goal_ms": 300.0, "frame_step_ms": _median_ms(steps), "frame_step_goal_ms": 200.0,
            "apptest_floor_ms": _median_ms(floor)}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def browser_times(data: Path, runs: int) -> dict:
    """A real browser: key press to the segment box showing the next number, and a frame step
    (the slider's arrow key) to the frame caption showing the next frame."""
    if not Path(CHROMIUM).exists():
        return {"browser_note": f"{CHROMIUM} missing (make test installs it)"}
    from playwright.sync_api import expect, sync_playwright

    port = _free_port()
    proc = subprocess.Popen([sys.executable, "-m", "annotate_app", "serve", "--port", str(port)],
                            cwd=ROOT, env={**os.environ, "RINGSIDE_DATA": str(data)},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    try:
        for _ in range(120):
            try:
                urlopen(f"{url}/_stcore/health", timeout=1)
                break
            except OSError:
                time.sleep(0.5)
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=[
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--no-first-run"])
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            expect.set_options(timeout=30_000)
            page.goto(f"{url}/annotate?annotator=bench")
            segment = page.get_by_label("Segment")
            expect(segment).to_be_visible()
            presses, steps = [], []
            for _ in range(runs):
                page.get_by_role("heading", name="Annotate").click()
                k = int(segment.input_value())
                t0 = time.perf_counter()
                page.keyboard.press("j")
                expect(segment).to_have_value(str(k + 1))
                presses.append(time.perf_counter() - t0)
            slider = page.get_by_role("slider")
            caption = page.get_by_text(re.compile(r"^Frame \d+ ·"))
            for _ in range(runs):
                frame = int(re.findall(r"Frame (\d+)", caption.inner_text())[0])
                slider.focus()
                t0 = time.perf_counter()
                page.keyboard.press("ArrowRight")
                expect(page.get_by_text(f"Frame {frame + 1} ·")).to_be_visible()
                steps.append(time.perf_counter() - t0)
            browser.close()
    finally:
        proc.terminate()
        proc.wait(10)
    return {"browser_j_press_ms": _median_ms(presses),
            "browser_frame_step_ms": _median_ms(steps)}


def bench_app(data: Path, runs: int) -> dict:
    if not (data / "curated" / "actions.parquet").exists():
        return {"note": "run `make run` first: the app bench needs the default data"}
    from pipeline.label_store import Edit, LabelStore

    out = server_times(data, runs) | browser_times(data, runs)
    with tempfile.TemporaryDirectory() as tmp:
        store = LabelStore(Path(tmp) / "labels.sqlite")
        saves = []
        for i in range(5 * runs):
            t0 = time.perf_counter()
            store.save([Edit("synth_000", "A", i * 0.5, i * 0.5 + 0.4, "label", "jab")],
                       annotator="bench", base_revision=store.revision("synth_000"))
            saves.append(time.perf_counter() - t0)
    return out | {"save_ms": _median_ms(saves), "save_goal_ms": 100.0}
