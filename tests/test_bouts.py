"""Bouts: generation, files, determinism, BVH export quality, experiments, bad input."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import yaml
from conftest import build_small_data
from typer.testing import CliRunner

from pipeline.bvh import Motion, read_bvh
from pipeline.cli import app
from pipeline.schemas import BOUT_SCHEMA
from planner.bouts import (
    BoutSpec,
    alternation,
    bout_rules,
    bout_specs,
    experiment_jobs,
    play,
    run_experiments,
    tie_side,
    write_bout,
)
from planner.export import (
    FADE_SPEED_MPS,
    _cached_source,
    _fade_frames,
    load_source,
    pick_clips,
    source_of,
    stitch,
)
from planner.library import load_library
from planner.styles import StyleError

ROOT = Path(__file__).resolve().parents[1]
PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())
runner = CliRunner()


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return build_small_data(tmp_path_factory.mktemp("bouts"), takes=2, seconds=40,
                            through="graph")


def make_bout(data, out, *args):
    result = runner.invoke(app, ["bout", "--tables", str(data / "curated"), "--raw",
                                 str(data / "raw"), "--out", str(out), *args])
    assert result.exit_code == 0, result.output
    return out


@pytest.fixture(scope="module")
def bout_dir(data):
    return make_bout(data, data / "bouts" / "b1", "--a", "long", "--b", "short",
                     "--seconds", "12", "--seed", "5", "--html")


def test_bout_files_and_table(bout_dir):
    assert {p.name for p in bout_dir.iterdir()} == {"bout.parquet", "A.bvh", "B.bvh",
                                                    "summary.json", "bout.html"}
    table = pq.read_table(bout_dir / "bout.parquet")
    assert table.schema.names == BOUT_SCHEMA.names
    t = table.to_pandas()
    for _, mine in t.groupby("fighter"):
        mine = mine.sort_values("step")
        assert mine["start_t"].iloc[0] == 0.0 and mine["end_t"].iloc[-1] == pytest.approx(12.0)
        # Each fighter's actions tile the bout: every one starts where the last ended.
        assert np.allclose(mine["start_t"].to_numpy()[1:], mine["end_t"].to_numpy()[:-1])
        assert (mine["step"].to_numpy() == np.arange(len(mine))).all()
    s = json.loads((bout_dir / "summary.json").read_text())
    for f in "AB":
        assert s["hits"][f] == int(t[(t.fighter == f) & (t.hit_landed == True)].shape[0])  # noqa: E712
    assert set(s) >= {"hits", "defenses", "mean_distance_m", "nodes", "decisions", "search_s"}
    assert 0.3 < s["mean_distance_m"] < 2.5 and s["incomplete_decisions"] == 0
    # A strike that landed finds the victim reacting: it cut the victim's action with a
    # forced reaction, or the victim was still in one (no stun-lock: it is not restarted).
    for r in t[t.hit_landed == True].itertuples():  # noqa: E712
        victim = t[(t.fighter != r.fighter) & (t.category == "reaction")
                   & (t.start_t <= r.end_t + 1e-9) & (t.end_t >= r.start_t - 1e-9)]
        assert len(victim), r


def test_same_seed_same_bytes_other_seed_other_bout(data, bout_dir, tmp_path):
    again = make_bout(data, tmp_path / "b1", "--a", "long", "--b", "short", "--seconds", "12",
                      "--seed", "5", "--html")
    for name in ("bout.parquet", "A.bvh", "B.bvh", "bout.html"):
        assert (again / name).read_bytes() == (bout_dir / name).read_bytes(), name
    s1, s2 = (json.loads((d / "summary.json").read_text()) for d in (bout_dir, again))
    s1.pop("search_s"), s2.pop("search_s")
    s1.pop("bout_id"), s2.pop("bout_id")
    assert s1 == s2
    other = make_bout(data, tmp_path / "b2", "--a", "long", "--b", "short", "--seconds", "12",
                      "--seed", "6")
    assert (other / "A.bvh").read_bytes() != (bout_dir / "A.bvh").read_bytes()


def test_counters_follow_the_fighters_own_defenses_and_add_up(data):
    cfg = PARAMS["planner"]
    window = cfg["counter_s"]
    total = 0
    # Counters are rare on these small tables: every bout is checked, and the seeds go on
    # (at most 8) until some counter has been seen, so the checks below are not vacuous.
    for seed in range(1, 9):
        if seed > 2 and total:
            break
        bout = play(BoutSpec("c", "long", "short", 20.0, seed), data / "curated", cfg)
        t, s = bout.table(), bout.summary
        attacks = t[t["category"] == "attack"]
        assert attacks["counter"].notna().all() and t.loc[t["category"] != "attack",
                                                         "counter"].isna().all()
        for f in "AB":
            mine = attacks[attacks["fighter"] == f]
            assert s["counters"][f] == int(mine["counter"].sum())
            defenses = t[(t["fighter"] == f) & (t["category"] == "defense")]
            for r in mine[mine["counter"]].itertuples():
                # the defense that counted ran at the strike's impact, before the counter
                before = defenses[defenses["start_t"] < r.start_t]
                assert len(before) and r.start_t - before["start_t"].max() <= window + 1.0
        total += sum(s["counters"].values())
        # every fighter's steps tile the bout, carrying on or not (no step is lost)
        for _, mine in t.groupby("fighter"):
            assert np.allclose(mine["start_t"].to_numpy()[1:], mine["end_t"].to_numpy()[:-1])
        # defenders answered strikes mid-guard: each answer that defended cut its action
        assert sum(s["answer_decisions"].values()) > 0
    assert total > 0


def test_swapped_performers_play_each_others_actions_and_clips(data, tmp_path):
    cfg = PARAMS["planner"]
    lib = load_library(data / "curated")
    bout = play(BoutSpec("sw", "short", "long", 10.0, 4, ("B", "A")), data / "curated", cfg)
    assert bout.summary["performers"] == {"A": "B", "B": "A"}
    t = bout.table()
    for side, performer in (("A", "B"), ("B", "A")):
        whole = t[(t.fighter == side) & ~t.interrupted & (t.end_t < 10.0 - 1e-9)]
        whole = whole[whole.label != "guard"].iloc[1:]  # a step's bridge precedes it
        assert len(whole) >= 3
        both = [lb for lb in whole.label if lb in lib.kinds[side]]
        own = [lib.kinds[performer][lb].duration_s for lb in whole.label]
        other = [lib.kinds[side][lb].duration_s for lb in both]
        # each action lasts what the performer it plays needs (its bridge frames added)
        spans = (whole.end_t - whole.start_t).to_numpy()
        assert (spans >= np.array(own) - 1e-9).all()
        # the two performers' actions differ: the spans are the performer's, not the side's
        assert not np.allclose([lib.kinds[performer][lb].duration_s for lb in both], other)
    write_bout(bout, tmp_path / "sw", data / "raw", data / "curated",
               float(PARAMS["graph"]["blend_s"]))
    stored = pd.read_parquet(tmp_path / "sw" / "bout.parquet")
    actions = pd.read_parquet(data / "curated" / "actions.parquet")
    assert (stored.source_fighter == stored.fighter.map({"A": "B", "B": "A"})).all()
    # every clip comes from the performer it plays, with the step's label
    clips = actions.set_index(["take_id", "fighter", "segment_id"])["label"]
    for r in stored.itertuples():
        assert clips[(r.source_take, r.source_fighter, r.source_segment)] == r.label


def test_sides_and_performers_alternate_over_four_bouts():
    for design, expected in (("same", {("A", "A", "A"), ("B", "A", "A"), ("A", "B", "B"),
                                       ("B", "B", "B")}),
                             ("crossed", {("A", "A", "B"), ("B", "B", "A"), ("A", "B", "A"),
                                          ("B", "A", "B")})):
        seen = set()
        for k in range(4):
            first, performers = alternation(k, design)
            second = "B" if first == "A" else "A"
            # (the first style's side, whose actions it plays, whose its opponent plays)
            seen.add((first, performers["AB".index(first)], performers["AB".index(second)]))
        assert seen == expected, design
    with pytest.raises(ValueError, match="experiments.performers: expected one of same, crossed"):
        alternation(0, "mixed")


@pytest.mark.parametrize(("styles", "performers"), [(("long", "short"), ("A", "B")),
                                                     (("long", "long"), ("A", "A"))])
def test_the_rules_favour_neither_side(data, styles, performers):
    # A bout seen from the other corner (each fighter keeps its style, its performer's
    # actions and the seed; the sides swap, and so does who decides first at ties) is the
    # same bout: what a side wins in the experiments is the seeds' and the performers'
    # doing, not the rules'.
    cfg = PARAMS["planner"]
    here = play(BoutSpec("m0", *styles, 8.0, 40, performers, "A"), data / "curated", cfg)
    there = play(BoutSpec("m1", *styles[::-1], 8.0, 40, performers[::-1], "B"),
                 data / "curated", cfg)
    swap = {"A": "B", "B": "A"}
    for key in ("hits", "defenses", "counters", "attacks"):
        assert there.summary[key] == {swap[f]: v for f, v in here.summary[key].items()}, key
    assert sum(here.summary["attacks"].values()) > 0
    # At the bell both are due: the tie order picks who decides first.
    assert (here.decisions[0].fighter, there.decisions[0].fighter) == ("A", "B")
    assert [(d.t, swap[d.fighter], d.label) for d in here.decisions] == \
        [(d.t, d.fighter, d.label) for d in there.decisions]


def test_the_tie_order_alternates_within_each_side_and_performers_cell():
    cells: dict[tuple, list[str]] = {}
    for k in range(8):
        cells.setdefault(alternation(k, "same"), []).append(tie_side(k))
    assert len(cells) == 4 and all(sorted(v) == ["A", "B"] for v in cells.values())
    assert [tie_side(k, "B") for k in range(3)] == ["B"] * 3
    with pytest.raises(ValueError, match="experiments.ties: expected one of alternate, A, B"):
        tie_side(0, "coin")
    with pytest.raises(StyleError, match="bout t: first_at_ties must be one of A, B, got 'C'"):
        bout_rules(BoutSpec("t", "long", "short", 5.0, 1, ("A", "B"), "C"), PARAMS["planner"])


def test_minimax_and_alphabeta_give_the_identical_bout(data):
    cfg = PARAMS["planner"]
    spec = BoutSpec("mm", "short", "short", 5.0, 11)
    ab = play(spec, data / "curated", cfg, "alphabeta")
    mm = play(spec, data / "curated", cfg, "minimax")
    assert ab.table().equals(mm.table()) and len(ab.table()) > 6
    assert [d.label for d in ab.decisions] == [d.label for d in mm.decisions]
    assert all(d.complete for d in ab.decisions)


def test_bvh_opens_in_other_readers_and_matches_ours(bout_dir):
    import bvhio

    ours = read_bvh(bout_dir / "A.bvh")
    assert ours.n_frames == round(12.0 * ours.fps)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        root = bvhio.readAsHierarchy(str(bout_dir / "A.bvh"))
    pos = ours.positions()
    for k in (0, ours.n_frames // 2, ours.n_frames - 1):
        root.loadPose(k)
        theirs = {j.Name: np.array(j.PositionWorld) for j, _, _ in root.layout()}
        for name in ("Hips", "Head", "LeftWrist", "RightToe"):
            assert np.allclose(theirs[name], pos[k, ours.joint_index(name)], atol=1e-3)
    import pybvh

    assert np.allclose(pybvh.read_bvh_file(bout_dir / "B.bvh").joint_positions(),
                       read_bvh(bout_dir / "B.bvh").positions(), atol=1e-3)


def _positions_m(path):
    m = read_bvh(path)
    return m, m.positions() / 100.0  # the synthetic rig is in cm


def test_no_popping_roots_where_planned_and_bodies_apart(bout_dir, data):
    t = pd.read_parquet(bout_dir / "bout.parquet")
    ma, a = _positions_m(bout_dir / "A.bvh")
    _, b = _positions_m(bout_dir / "B.bvh")
    src = read_bvh(data / "raw" / "synth_000" / "A.bvh").positions() / 100.0
    src_speed = np.linalg.norm(np.diff(src, axis=0), axis=2) * ma.fps
    for fighter, p in (("A", a), ("B", b)):
        speed = np.linalg.norm(np.diff(p, axis=0), axis=2) * ma.fps
        # Never faster than the captures themselves move (a pop would be a spike).
        assert speed.max() <= 1.2 * src_speed.max(), (fighter, speed.max(), src_speed.max())
        mine = t[t.fighter == fighter]
        starts = np.round(mine["start_t"].to_numpy() * ma.fps).astype(int)
        starts = starts[starts < len(p)]
        err = np.hypot(p[starts, 0, 0] - mine["x"].to_numpy()[:len(starts)],
                       p[starts, 0, 2] - mine["z"].to_numpy()[:len(starts)])
        assert np.median(err) < 0.02 and err.max() < 0.08  # each action starts where planned
    torso = [ma.joint_index(n) for n in ("Hips", "Spine1", "Chest", "Neck", "Head")]
    gap = np.linalg.norm(a[:, torso][:, :, None, [0, 2]] - b[:, torso][:, None, :, [0, 2]],
                         axis=3).min(axis=(1, 2))
    assert np.quantile(gap, 0.01) > 0.2 and gap.min() > 0.1


def test_planted_feet_stay_nearly_planted(data):
    cfg = PARAMS["planner"]
    bout = play(BoutSpec("feet", "long", "short", 10.0, 2), data / "curated", cfg)
    actions = pd.read_parquet(data / "curated" / "actions.parquet")
    graph = pd.read_parquet(data / "curated" / "action_graph.parquet")
    steps = sorted((s for s in bout.steps if s.fighter == "A"), key=lambda s: s.start_t)
    clips = pick_clips(steps, actions, graph, "A")
    sources = {take: load_source(data / "raw", take, "A") for take in {c[0] for c in clips}}
    out = stitch(steps, clips, sources, bout.seconds, 0.1)
    p = out.motion.positions() / 100.0
    toe = [out.motion.joint_index(n) for n in ("LeftToe", "RightToe")]
    fps = out.motion.fps
    planted_out, all_out = [], []
    for take, src in sources.items():
        sp = src.motion.positions() / 100.0
        src_speed = np.linalg.norm(np.diff(sp[:, toe], axis=0), axis=2) * fps
        sel = np.flatnonzero(np.array([clips[i][0] == take for i in out.clip[:-1]]))
        frames = np.clip(np.round(out.source_t[sel] * fps).astype(int), 0, len(src_speed) - 1)
        speed = np.linalg.norm(p[sel + 1][:, toe] - p[sel][:, toe], axis=2) * fps
        planted = src_speed[frames] < 0.05
        planted_out.append(speed[planted])
        all_out.append(speed)
    planted_speed = np.concatenate(planted_out)
    # Where the capture had a foot planted it moves well under walking pace (~1.4 m/s).
    assert np.median(planted_speed) < 0.25 and np.quantile(planted_speed, 0.75) < 0.5
    assert np.median(planted_speed) < np.median(np.concatenate(all_out))


def _clips_of_a(data, bout_id: str, seconds: float, seed: int):
    """A long-versus-short bout, and fighter A's steps, their source clips and the takes."""
    bout = play(BoutSpec(bout_id, "long", "short", seconds, seed), data / "curated",
                PARAMS["planner"])
    actions = pd.read_parquet(data / "curated" / "actions.parquet")
    graph = pd.read_parquet(data / "curated" / "action_graph.parquet")
    steps = sorted((s for s in bout.steps if s.fighter == "A"), key=lambda s: s.start_t)
    clips = pick_clips(steps, actions, graph, "A")
    sources = {take: load_source(data / "raw", take, "A") for take in {c[0] for c in clips}}
    return bout, steps, clips, sources


def test_junction_blends_last_a_time_not_a_frame_count(data):
    bout, steps, clips, sources = _clips_of_a(data, "blend", 6.0, 2)
    hard = stitch(steps, clips, sources, bout.seconds, 0.0).motion.frames
    soft = stitch(steps, clips, sources, bout.seconds, 0.1)
    fps = soft.motion.fps
    n = round(0.1 * fps)  # 6 frames at 60 fps, 12 at 120 (issue #19: 6 were too short there)
    starts = np.flatnonzero(np.diff(soft.clip) != 0) + 1
    starts = starts[(starts > 0) & (starts + n < len(hard))]
    assert len(starts) >= 3
    moved = np.abs(soft.motion.frames - hard).max(axis=1) > 1e-9
    checked = 0
    for k in starts:
        if np.diff(soft.clip[k:k + n + 1]).any():
            continue  # a step shorter than the blend
        assert moved[k:k + n].all(), (k, np.flatnonzero(moved[k:k + 2 * n]))  # at least 0.1 s
        checked += 1
    assert checked >= 3
    # Each junction's fade is on record (the feet bench reads its junction frames from it):
    # where it starts, at least 0.1 s long, and nothing offset past its end.
    fades = {int(f0): int(k) for f0, k in soft.fades}
    changes = set((np.flatnonzero(np.diff(soft.clip) != 0) + 1).tolist())
    assert set(starts.tolist()) <= set(fades) <= changes
    bounds = sorted(fades) + [len(hard)]
    for f0, nxt in zip(bounds[:-1], bounds[1:], strict=True):
        assert fades[f0] >= n and not moved[f0 + fades[f0]:nxt].any()


def test_a_source_take_is_read_once_and_afresh_when_its_files_change(data, tmp_path):
    import dataclasses
    import shutil

    from pipeline.bvh import write_bvh
    from pipeline.take import TakeError

    raw = tmp_path / "raw"
    shutil.copytree(data / "raw" / "synth_000", raw / "synth_000")
    plain = load_source(raw, "synth_000", "A")
    first = source_of(raw, "synth_000", "A")
    assert np.array_equal(first.motion.frames, plain.motion.frames)
    assert np.array_equal(first.ground, plain.ground) and first.legs == plain.legs
    first.contacts = np.ones((len(first.ground), 2), dtype=bool)  # stitching sets these
    first.motion.frames[:] = 0.0
    hits = _cached_source.cache_info().hits
    again = source_of(raw, "synth_000", "A")
    assert _cached_source.cache_info().hits == hits + 1  # not read again
    assert again.contacts is None and np.array_equal(again.motion.frames, plain.motion.frames)
    # The take's file rewritten: read afresh, whatever the cache holds.
    bvh = raw / "synth_000" / "A.bvh"
    full = read_bvh(bvh)
    shifted = full.frames.copy()
    shifted[:, 0] += 10.0  # the root's first position channel: the whole take moved
    write_bvh(dataclasses.replace(full, frames=shifted), bvh)
    fresh = source_of(raw, "synth_000", "A")
    assert not np.array_equal(fresh.ground, plain.ground)
    assert np.array_equal(fresh.ground, load_source(raw, "synth_000", "A").ground)
    (raw / "nothing").mkdir()  # a bad take: the error load_take gives, naming the file
    with pytest.raises(TakeError, match=r"nothing.take\.yaml: missing"):
        source_of(raw, "nothing", "A")


def test_every_fade_is_measured_from_the_poses_either_side_of_its_junction(data):
    # The fades are measured in one FK pass per take; each must be what measuring its own
    # junction gives: from the last frame written before it (faded itself, where the fade
    # before reached the end of a short clip) to its clip's first placed pose.
    bout, steps, clips, sources = _clips_of_a(data, "fades", 8.0, 5)
    hard = stitch(steps, clips, sources, bout.seconds, 0.0).motion.frames  # as placed
    longer = covered = 0
    for blend_s in (0.1, 0.4, 0.8):  # 0.8 s: long enough that some fades cover a clip
        soft = stitch(steps, clips, sources, bout.seconds, blend_s)
        n_blend = round(blend_s * soft.motion.fps)
        for f0, n in soft.fades:
            src = sources[clips[soft.clip[f0]][0]]
            assert n == _fade_frames(src, soft.motion.frames[f0 - 1], hard[f0], n_blend), f0
            longer += n > n_blend  # a far jump: the poses decided it
            covered += n >= int((soft.clip == soft.clip[f0]).sum())
    assert longer >= 3 and covered >= 1


def test_a_far_jump_fades_longer_so_the_fade_stays_under_its_speed(data):
    src = load_source(data / "raw", "synth_000", "A")
    m = src.motion
    pose = m.frames[100]
    assert _fade_frames(src, pose, pose, 6) == 6  # nothing to fade: the least
    first = sum(len(c) for c in m.channels[:m.joint_index("LeftHip")])
    thigh = [first + k for k, c in enumerate(m.channels[m.joint_index("LeftHip")])
             if c.endswith("rotation")]
    bent = pose.copy()
    bent[thigh[0]] += 80.0  # the thigh swung 80 degrees: the toe moves most of a metre
    n = _fade_frames(src, pose, bent, 6)
    assert n > 6
    # A linear fade over n frames: its mean rate, which the smoothstep exceeds by 1.5x.
    faded = np.stack([pose + (bent - pose) * w for w in np.linspace(0.0, 1.0, n + 1)])
    p = Motion(m.joint_names, m.parents, m.offsets, m.channels, faded, m.frame_time,
               m.end_sites, [], "fade").positions() * src.scale
    fastest = np.linalg.norm(np.diff(p, axis=0), axis=2).max() / m.frame_time
    # The jump is measured as a chord; the toe swings along an arc 9% longer at 80 degrees.
    assert FADE_SPEED_MPS / 1.5 * 0.8 < fastest <= 1.1 * FADE_SPEED_MPS / 1.5, fastest


def test_bad_input_is_a_clear_error(data, tmp_path):
    bad = runner.invoke(app, ["bout", "--tables", str(data / "curated"), "--a", "brawler",
                              "--b", "short", "--out", str(tmp_path / "x")])
    assert bad.exit_code == 1 and "unknown style 'brawler'" in bad.output
    assert not (tmp_path / "x").exists()
    none = runner.invoke(app, ["bout", "--tables", str(tmp_path), "--a", "long", "--b", "short",
                               "--out", str(tmp_path / "y")])
    assert none.exit_code == 1 and "actions.parquet: missing" in none.output
    short = runner.invoke(app, ["bout", "--tables", str(data / "curated"), "--a", "long",
                                "--b", "short", "--seconds", "0", "--out", str(tmp_path / "z")])
    assert short.exit_code == 1 and "seconds > 0" in short.output
    with pytest.raises(ValueError, match="bouts.list.x needs a, b and seed"):
        bout_specs({"bouts": {"list": {"x": {"a": "long"}}}})


def test_experiments_report_each_matchup_and_the_claims(data):
    params = {**PARAMS, "experiments": {**PARAMS["experiments"], "bouts": 2, "seconds": 4,
                                        "horizons": [0.5, 1.5]}}
    report = run_experiments(data / "curated", params, jobs=2)
    assert set(report["matchups"]) == set(PARAMS["experiments"]["matchups"])
    for m in report["matchups"].values():
        assert m["bouts"] == 2 and len(m["per_bout"]) == 2
        # sides alternate between bouts, in same-style matchups too (performers every second;
        # both fighters play one performer's actions)
        assert [b["first_side"] for b in m["per_bout"]] == ["A", "B"]
        assert [b["performers"] for b in m["per_bout"]] == [["A", "A"], ["A", "A"]]
        share, lo, hi = m["first_outhits"]
        assert lo <= share <= hi and 0 <= lo and hi <= 1
        mean, lo, hi = m["hits_per_bout"]
        assert lo <= mean <= hi
    assert set(report["claims"]) == {"1_short_pair_trades_the_most_hits", "2_long_beats_short",
                                     "3_long_pair_defends_more_hits_less",
                                     "4_outboxer_keeps_distance_and_steps_in",
                                     "5_same_style_sides_even", "6_horizon_pays"}
    assert all(isinstance(c["holds"], bool) and c["verdict"] for c in report["claims"].values())
    curve = report["horizon_curve"]
    # the opponent: the curve's style at horizon_against_s, its beam unchanged
    ex = PARAMS["experiments"]
    assert curve["horizons_s"] == [0.5, 1.5] and curve["style"] == ex["horizon_style"]
    assert curve["against"] == f"{ex['horizon_against']}_against_{ex['horizon_against_s']:g}s"
    jobs, _, groups = experiment_jobs(data / "curated", params)
    spec, _, cfg, styles = jobs[groups.index("horizon_long_1.5s")][:4]
    assert styles == ("long_1.5s", curve["against"])
    long = PARAMS["planner"]["styles"]["long"]
    assert cfg["styles"][curve["against"]] == {**long, "horizon_s": 1.0}
    assert cfg["styles"]["long_1.5s"] == {**long, "horizon_s": 1.5}
    assert len(curve["points"]["1.5"]["per_bout"]) == 2
    again = run_experiments(data / "curated", params, jobs=1)
    assert again == report  # the same bouts whatever the number of processes


def test_bouts_view_plays_a_bout_with_its_timeline_and_summary(data, bout_dir, monkeypatch):
    from streamlit.testing.v1 import AppTest

    monkeypatch.setenv("RINGSIDE_DATA", str(data))
    monkeypatch.chdir(ROOT)
    at = AppTest.from_file(str(ROOT / "annotate_app" / "app.py"), default_timeout=60)
    at.session_state["annotator"] = "ann"
    at.run()
    at.query_params["bout"] = "../../etc"
    at.switch_page("views/bouts.py").run()
    assert not at.exception
    assert at.selectbox(key="bout_pick").value == "b1"  # the made-up id was not followed
    s = json.loads((bout_dir / "summary.json").read_text())
    assert at.metric[0].value == str(s["hits"]["A"]) and at.metric[1].value == str(s["hits"]["B"])
    charts = at.get("plotly_chart")
    assert len(charts) == 2
    anim = json.loads(charts[0].proto.spec)
    assert len(anim["frames"]) > 100  # animated
    fighters = [t for t in anim["data"] if t.get("name", "")[:3] in ("A: ", "B: ")]
    assert [t["line"]["color"] for t in fighters if t["mode"] == "lines"] == ["#c62828", "#1565c0"]
    assert any(t["type"] == "mesh3d" for t in anim["data"])  # the floor
    scene = anim["layout"]["scene"]
    assert scene["aspectmode"] == "manual" and scene["zaxis"]["range"][0] == 0.0  # fixed axes
    # Side-on: the camera looks across the mean line between the fighters (read from their
    # BVH files), not along it; they circle, so the first frame's line can differ.
    from planner.animation import bout_positions

    eye = np.array([scene["camera"]["eye"]["x"], scene["camera"]["eye"]["y"]])
    roots = bout_positions(bout_dir)
    a, b = (roots[f][1][:, 0][:, [0, 2]].mean(axis=0) for f in "AB")
    gap = (b - a) / np.linalg.norm(b - a)
    assert abs(float(eye @ gap)) / np.linalg.norm(eye) < 0.5
    timeline = json.loads(charts[1].proto.spec)
    assert {t["name"] for t in timeline["data"]} == {"A", "B"}


def test_html_animation_stands_alone(bout_dir):
    html = (bout_dir / "bout.html").read_text()
    import re

    assert not re.search(r"<script[^>]+src=", html)  # plotly.js is inside the file
    assert "Plotly.newPlot" in html and len(html) > 3_000_000
    assert html.count('"name":"') > 100  # one named frame per animation step
    assert 'id="bout_timeline"' in html and "plotly_animatingframe" in html  # timeline follows
