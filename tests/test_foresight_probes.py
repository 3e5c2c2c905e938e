"""bench.foresight's probe the planner has no switch for: the world landing strikes as the
threshold model says (the nested opponent model is the planner's own: test_compiled)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import build_small_data

from planner.bout import run_bout
from planner.library import load_library
from planner.styles import load_rules, style

CFG = yaml.safe_load((Path(__file__).resolve().parents[1] / "params.yaml").read_text())[
    "planner"]
RULES = load_rules(CFG)


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    data = build_small_data(tmp_path_factory.mktemp("probes"), takes=2, seconds=40,
                            through="graph")
    return load_library(data / "curated")


def _bout(lib, seed, **kw):
    styles = (style(CFG, "short"), style(CFG, "short"))
    return run_bout(lib, styles, RULES, 8.0, seed, start_distance=1.1, **kw)


def test_the_threshold_world_draws_nothing(lib):
    # the seeds only draw outcomes once the start distance is given: without draws, two
    # seeds play one bout; with them, they differ
    fixed = [_bout(lib, seed, drawn=False) for seed in (1, 2)]
    assert fixed[0].table().drop(columns="bout_id").equals(fixed[1].table().drop(
        columns="bout_id"))
    drawn = [_bout(lib, seed).summary["hits"] for seed in range(1, 6)]
    assert len({tuple(h.values()) for h in drawn}) > 1
    assert sum(fixed[0].summary["attacks"].values()) > 0


def test_hit_states_counts_what_the_bouts_did_and_swaps_only_performer_a(tmp_path_factory):
    from bench.hit_states import hit_states, swapped

    params = yaml.safe_load((Path(__file__).resolve().parents[1] / "params.yaml").read_text())
    params["experiments"].update(bouts=4, seconds=8)
    curated = build_small_data(tmp_path_factory.mktemp("hits"), takes=2, seconds=40,
                               through="graph") / "curated"
    got = hit_states(curated, params, horizon=1.5)
    assert set(got) >= {"A", "B"} and got["A"]["bouts"] + got["B"]["bouts"] == 4
    for perf in "AB":
        for who in ("far", "1s"):
            block = got[perf][who]
            landed = sum(block["landed_by_chance"].values())
            assert landed == sum(block["victim_when_hit"].values())
            assert all(block["landed_by_chance"][k] <= n
                       for k, n in block["strikes_by_chance"].items())
            assert block["landed_by_chance"]["0"] == 0  # a strike of chance 0 never lands
        hits = got[perf]["hits"]  # the bouts' own counts, averaged
        n = got[perf]["bouts"]
        assert round(hits[0] * n) == sum(got[perf]["far"]["landed_by_chance"].values())
    lib = load_library(curated)
    mixed = swapped(lib, {"attack"})
    for label, kind in lib.kinds["A"].items():
        want = lib.kinds["B"].get(label, kind) if kind.category == "attack" else kind
        assert mixed.kinds["A"][label] == want
    assert mixed.kinds["B"] == lib.kinds["B"] and mixed.kinds["A"] != lib.kinds["A"]


def test_step_in_counts_the_experiments_own_bouts_and_rejects_unknown_style_keys(
        tmp_path_factory):
    from bench.step_in import step_in
    from planner.bouts import _one, experiment_jobs

    params = yaml.safe_load((Path(__file__).resolve().parents[1] / "params.yaml").read_text())
    params["experiments"].update(bouts=4, seconds=8, horizons=[],
                                 matchups={"outboxer_vs_infighter": ["outboxer", "infighter"]})
    curated = build_small_data(tmp_path_factory.mktemp("step_in"), takes=2, seconds=40,
                               through="graph") / "curated"
    got = step_in(curated, params, bouts=4, jobs=1)
    # the experiments' own figures for the same group (planner.bouts._one, per style slot)
    jobs, _, _ = experiment_jobs(curated, params)
    own = [_one(job) for job in jobs]
    assert got["outboxer_hits"] == sum(r["hits"][0] for r in own)
    assert got["hits_per_bout"][1] == pytest.approx(sum(r["hits"][1] for r in own) / 4)
    after = sum(r["hits_after_step"][0] for r in own)
    assert got["after_step_forward"] == round(after / max(got["outboxer_hits"], 1), 3)
    if got["outboxer_hits"]:
        assert sum(got["infighter_doing"].values()) == pytest.approx(1.0, abs=0.01)
    assert got["per_bout"]["infighter"]["attack"] == pytest.approx(
        sum(r["attacks"][1] for r in own) / 4)
    # launch distances read again from the bouts' own rows: each fighter's pose at its
    # actions' starts, linear in between, against the reach of the limb the library names
    from planner.bouts import group_bout, play

    launched, outside, counters = [], 0, 0
    for k in range(4):
        spec, side = group_bout(f"step_in_{k:02d}", "outboxer", "infighter", k,
                                params["experiments"])
        bout = play(spec, curated, params["planner"])
        t = bout.table()
        mine, theirs = t[t["fighter"] == side], t[t["fighter"] != side]
        kinds = load_library(curated).kinds[bout.performers["AB".index(side)]]
        for r in mine[mine["hit_landed"].fillna(False).astype(bool)].itertuples():
            ox = np.interp(r.start_t, theirs["start_t"], theirs["x"])
            oz = np.interp(r.start_t, theirs["start_t"], theirs["z"])
            d = float(np.hypot(r.x - ox, r.z - oz))
            launched.append(d)
            outside += d > params["planner"]["reach_m"][kinds[r.label].limb]
            counters += bool(r.counter)
    assert len(launched) == got["outboxer_hits"]
    if launched:
        n = len(launched)
        assert abs(got["launched_outside_reach"] * n - outside) <= 1.01  # 30-Hz track
        assert got["median_launch_distance_m"] == pytest.approx(np.median(launched), abs=0.03)
        assert got["counters"] == round(counters / n, 3)
    with pytest.raises(SystemExit, match="outboxer.reach"):
        step_in(curated, params, bouts=1, overrides={"outboxer.reach": 1.0}, jobs=1)
