"""Crowd scenes: layout, pairing and areas; the files; the same bytes on any backend and
worker count, also when a worker dies mid-run; bad input as one line before any planning."""

from __future__ import annotations

import json
import math
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import yaml
from conftest import build_small_data
from typer.testing import CliRunner

from pipeline.bvh import read_bvh
from pipeline.cli import app
from pipeline.executor import open_executor
from pipeline.io import write_json
from pipeline.schemas import CROWD_SCHEMA
from planner.crowd import CrowdError, CrowdSpec, _root_ground, lay_out, parse_mix
from planner.crowd_scene import run_crowd, write_crowd

ROOT = Path(__file__).resolve().parents[1]
PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())
AREA_M = float(PARAMS["crowd"]["area_m"])  # what the command uses
STYLES = list(PARAMS["planner"]["styles"])
runner = CliRunner()
DETERMINISTIC = ("crowd.parquet", "crowd.html")


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return build_small_data(tmp_path_factory.mktemp("crowd"), takes=2, seconds=30,
                            through="graph")


def spec(**kw) -> CrowdSpec:
    base = dict(fighters=8, arena=(16.0, 16.0), mix={"long": 1.0, "short": 1.0}, seconds=4.0,
                seed=3, clearance_m=1.5, area_m=AREA_M, attempts=8)
    return CrowdSpec(**{**base, **kw})


def crowd_cli(data, out, *args, params=None):
    extra = ["--params", str(params)] if params else []
    return runner.invoke(app, ["crowd", "--tables", str(data / "curated"), "--raw",
                               str(data / "raw"), "--out", str(out), *extra, *args])


def files(out: Path) -> dict[str, bytes]:
    got = {n: (out / n).read_bytes() for n in DETERMINISTIC}
    got.update({f"fighters/{p.name}": p.read_bytes() for p in (out / "fighters").glob("*.bvh")})
    return got


def test_layout_pairs_near_fighters_into_separate_areas():
    s = spec(fighters=16, arena=(24.0, 24.0), mix={"long": 3.0, "short": 1.0})
    lay = lay_out(s)
    again = lay_out(s)
    assert again.pairs == lay.pairs and again.styles == lay.styles  # from the seed alone
    assert sorted(lay.styles) == ["long"] * 12 + ["short"] * 4  # the mix's proportions
    assert sorted(k for p in lay.pairs for k in p.fighters) == list(range(16))
    centres = np.array([p.centre for p in lay.pairs])
    d = np.hypot(*(centres[:, None] - centres[None]).transpose(2, 0, 1))
    assert d[np.triu_indices(8, 1)].min() >= s.area_m + s.clearance_m - 1e-9
    h = s.area_m / 2
    assert (centres >= h - 1e-9).all() and (centres <= 24 - h + 1e-9).all()
    # The first pair is the closest two fighters of all (greedy proximity pairing).
    start = lay.start
    all_d = np.hypot(*(start[:, None] - start[None]).transpose(2, 0, 1))
    i, j = lay.pairs[0].fighters
    assert math.isclose(all_d[i, j], all_d[np.triu_indices(16, 1)].min())
    assert lay_out(spec(fighters=16, arena=(24.0, 24.0), seed=4)).pairs != lay.pairs


@pytest.mark.parametrize("text, expected", [
    ("long:2,short:1", {"long": 2.0, "short": 1.0}),
    ("long, short:0.5", {"long": 1.0, "short": 0.5}),
])
def test_style_mix(text, expected):
    assert parse_mix(text, STYLES) == expected


@pytest.mark.parametrize("args, message", [
    (["--fighters", "8", "--arena", "8", "8"],
     f"--arena 8 8: holds 1 pair area(s) of {AREA_M:g} m at a clearance of 1.5 m (crowd.area_m, "
     "crowd.clearance_m), 8 fighters need 4; make it at least"),
    (["--fighters", "7"], "--fighters: 7 is odd, and every fighter fights one opponent, so one "
                          "fighter would stand without one; use 6 or 8"),
    (["--styles", "long:1,brawler:2"], "--styles: unknown style 'brawler'; planner.styles has"),
    (["--styles", "long:-1"], "--styles: the weight of 'long' must be a positive number, "
                              "found '-1'"),
    (["--styles", "long:lots"], "the weight of 'long' must be a positive number, found 'lots'"),
    (["--styles", "long:0"], "the weight of 'long' must be a positive number, found '0'"),
    (["--scheduler", "tcp://127.0.0.1:1"], "--scheduler tcp://127.0.0.1:1: no Dask scheduler "
                                           "answered within 10 s"),
    (["--show", "9", "--fighters", "4"], "--show: expected a pair number 0-1, found 9"),
])
def test_bad_input_is_one_line_before_planning(data, tmp_path, args, message):
    t0 = time.monotonic()
    result = crowd_cli(data, tmp_path / "out", *args)
    assert result.exit_code == 1, result.output
    text = " ".join(result.output.split())
    assert text.startswith("error: ") and message in text, text
    assert "crowd:" not in text  # no progress: nothing was planned
    assert not (tmp_path / "out").exists()
    assert time.monotonic() - t0 < 13


def test_crowd_files_on_a_two_worker_cluster_match_inline(data, tmp_path):
    two, one = tmp_path / "two", tmp_path / "one"
    result = crowd_cli(data, two, "--fighters", "4", "--arena", "16", "8", "--seconds", "3",
                       "--styles", "long,infighter", "--seed", "2", "--show", "1")
    assert result.exit_code == 0, result.output
    said = " ".join(result.output.split())
    assert "LocalCluster of 2 worker processes, dashboard http://127.0.0.1:" in said
    with open_executor("inline"):
        run = run_crowd(spec(fighters=4, arena=(16.0, 8.0), seconds=3.0, seed=2,
                             mix={"long": 1.0, "infighter": 1.0}), data / "curated",
                        data / "raw", PARAMS)
    write_crowd(run, one, 1, clearance_m=1.5)
    assert files(two) == files(one) and len(files(two)) == 2 + 4
    summary = json.loads((two / "summary.json").read_text())
    assert summary["backend"] == "dask" and summary["workers"] == 2
    assert summary["fighters"] == 4 and summary["pairs"] == 2
    assert summary["closest_between_pairs_m"] >= 1.5
    assert sum(v["pairs"] for v in summary["per_worker"].values()) == 2
    table = pq.read_table(two / "crowd.parquet")
    assert table.schema.names == CROWD_SCHEMA.names
    t = table.to_pandas()
    assert sorted(t["fighter"].unique()) == ["f000", "f001", "f002", "f003"]
    assert summary["hits"] == int((t["hit_landed"] == True).sum())  # noqa: E712
    # Every fighter's BVH stands where the table says it starts each action (arena metres).
    for fid, mine in t.groupby("fighter"):
        motion = read_bvh(two / "fighters" / f"{fid}.bvh")
        ground = _root_ground(motion)
        frames = np.clip(np.round(mine["start_t"].to_numpy() / motion.frame_time).astype(int),
                         0, len(ground) - 1)
        assert np.abs(ground[frames] - mine[["x", "z"]].to_numpy()).max() < 0.05, fid
        assert (mine["opponent"] != fid).all() and mine["style"].nunique() == 1
        assert mine["performer"].nunique() == 1
    # Each pair stays in its area: fighters of different pairs never come near.
    pairs = {p["pair"]: p for p in summary["per_pair"]}
    for fid, mine in t.groupby("fighter"):
        cx, cz = pairs[int(mine["pair"].iloc[0])]["area_centre_m"]
        ground = _root_ground(read_bvh(two / "fighters" / f"{fid}.bvh"))
        assert np.hypot(ground[:, 0] - cx, ground[:, 1] - cz).max() <= 3.0 + 1e-6
    assert not list(two.rglob("*.tmp"))


def test_a_worker_killed_mid_run_gives_the_same_bytes(data, tmp_path):
    from distributed import Client, LocalCluster

    s = spec(fighters=8, arena=(16.0, 16.0), seconds=4.0, seed=5)
    with open_executor("inline"):
        write_crowd(run_crowd(s, data / "curated", data / "raw", PARAMS), tmp_path / "ref", 0,
                    clearance_m=1.5)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, memory_limit=0,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        errors: list[BaseException] = []

        def crowd() -> None:
            try:
                with open_executor("dask", 2, cluster.scheduler_address):
                    run = run_crowd(s, data / "curated", data / "raw", PARAMS)
                write_crowd(run, tmp_path / "killed", 0, clearance_m=1.5)
            except BaseException as exc:  # noqa: BLE001 - reported below
                errors.append(exc)

        worker = threading.Thread(target=crowd)
        worker.start()
        victim, killed, deadline = None, set(), time.monotonic() + 120
        while not killed and time.monotonic() < deadline:
            time.sleep(0.3)  # into the job, not at its start
            busy = {w: keys for w, keys in client.processing().items() if keys}
            if busy:
                victim, keys = next(iter(busy.items()))
                killed = {int(str(k).split()[1].split("-")[0]) for k in keys}
        assert victim is not None, "no job ever ran"
        pid = client.run(os.getpid, workers=[victim])[victim]
        os.kill(pid, signal.SIGKILL)
        worker.join(240)
        assert not worker.is_alive() and not errors, errors
    summary = json.loads((tmp_path / "killed" / "summary.json").read_text())
    assert killed and all(summary["per_pair"][k]["worker"] != victim for k in killed)
    assert files(tmp_path / "killed") == files(tmp_path / "ref")
    assert not list((tmp_path / "killed").rglob("*.tmp"))


def test_crowd_errors_from_the_library(data):
    with pytest.raises(CrowdError, match="expected 2 \\(one pair\\) to 10000 fighters, found 0"):
        lay_out(spec(fighters=0))
    with pytest.raises(CrowdError, match="expected style names with weights"):
        parse_mix(" , ", STYLES)


def test_frame_of_the_table_is_sorted_and_complete(data, tmp_path):
    with open_executor("inline"):
        run = run_crowd(spec(fighters=4, arena=(16.0, 8.0), seconds=3.0, seed=9),
                        data / "curated", data / "raw", PARAMS)
    summary = write_crowd(run, tmp_path / "c", 0, clearance_m=1.5)
    t = pd.read_parquet(tmp_path / "c" / "crowd.parquet")
    for _, mine in t.groupby("fighter"):
        assert (mine["step"].to_numpy() == np.arange(len(mine))).all()
        assert mine["start_t"].iloc[0] == 0 and mine["end_t"].iloc[-1] == pytest.approx(3.0)
    assert summary["job_ms_per_boxer_frame"] > summary["search_ms_per_boxer_frame"] > 0
    assert summary["planning_s"] > 0
    # A second, smaller crowd in the same folder leaves no fighter of the first behind, nor
    # the temporary file of a run killed mid-write.
    (tmp_path / "c" / "fighters" / ".f003.bvh.x1y2.tmp").write_text("half")
    with open_executor("inline"):
        small = run_crowd(spec(fighters=2, arena=(16.0, 8.0), seconds=3.0, seed=9),
                          data / "curated", data / "raw", PARAMS)
    write_crowd(small, tmp_path / "c", 0, clearance_m=1.5)
    assert sorted(p.name for p in (tmp_path / "c" / "fighters").iterdir()) == ["f000.bvh",
                                                                              "f001.bvh"]


def test_the_app_shows_the_crowd(data, tmp_path, monkeypatch):
    import shutil

    from streamlit.testing.v1 import AppTest

    root = tmp_path / "data"
    shutil.copytree(data / "labels", root / "labels")
    monkeypatch.setenv("RINGSIDE_DATA", str(root))
    monkeypatch.chdir(ROOT)
    app_file = str(ROOT / "annotate_app" / "app.py")

    def crowd_page() -> AppTest:
        at = AppTest.from_file(app_file, default_timeout=60)
        at.session_state["annotator"] = "ann"
        at.run()
        at.switch_page("views/crowd.py").run()
        assert not at.exception, at.exception
        return at

    assert "No crowd yet" in crowd_page().info[0].value
    with open_executor("inline"):
        run = run_crowd(spec(fighters=4, arena=(16.0, 8.0), seconds=3.0, seed=2),
                        data / "curated", data / "raw", PARAMS)
    summary = write_crowd(run, root / "crowd", 0, clearance_m=1.5)
    at = crowd_page()
    shown = {m.label: m.value for m in at.metric}
    assert shown["fighters"] == "4" and shown["hits"] == str(summary["hits"])
    assert at.selectbox(key="crowd_pair_pick").value == 0
    assert len(at.get("plotly_chart")) == 2
    overview = json.loads(at.get("plotly_chart")[0].proto.spec)
    assert len(overview["data"][0]["x"]) == 4  # every fighter in the arena
    assert len(overview["layout"]["shapes"]) == 1 + 2  # the arena and both pairs' areas
    at.selectbox(key="crowd_pair_pick").select(1).run()
    assert not at.exception
    pair = json.loads(at.get("plotly_chart")[1].proto.spec)
    assert pair["layout"]["title"]["text"].startswith("pair 1: ")
    assert at.query_params["pair"] in ("1", ["1"])  # a deep link keeps the pair
    write_json({"played": False, "reason": "nobody labelled a guard"},
               root / "crowd" / "summary.json")
    assert "not planned: nobody labelled a guard" in crowd_page().info[0].value
