"""The synthetic paired-sparring generator: determinism, truth, distributions, plausibility."""

from __future__ import annotations

import copy
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from scipy import stats

from pipeline.bvh import read_bvh
from pipeline.ingest import ingest, load_fighters
from pipeline.skeleton import CANONICAL_JOINTS
from pipeline.synth.director import delay_distribution
from pipeline.synth.generate import SynthError, generate
from pipeline.synth.repertoire import REPERTOIRE
from pipeline.take import load_take

ROOT = Path(__file__).resolve().parents[1]
CFG = yaml.safe_load((ROOT / "params.yaml").read_text())["synth"]
STRIKING_JOINT = {"jab": "l_wrist", "lead_hook": "l_wrist", "lead_uppercut": "l_wrist",
                  "cross": "r_wrist", "rear_hook": "r_wrist", "rear_uppercut": "r_wrist",
                  "body_shot": "r_wrist"}


def _cfg(**changes):
    cfg = copy.deepcopy(CFG)
    cfg.update(changes)
    return cfg


@pytest.fixture(scope="session")
def long_take(tmp_path_factory):
    """One 400-second take: enough attacks for distribution tests."""
    out = tmp_path_factory.mktemp("synth_long")
    generate(_cfg(takes=1, seconds=400, seed=777), out / "raw", out / "labels")
    folder = out / "raw" / "synth_000"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fighters = load_fighters(load_take(folder))
    return {"folder": folder, "labels": out / "labels", "fighters": fighters,
            "truth": pd.read_parquet(folder / "truth.parquet"),
            "responses": pd.read_parquet(folder / "truth_responses.parquet")}


def test_same_params_same_bytes_other_seed_other_takes(tmp_path):
    cfg = _cfg(takes=2, seconds=12)
    generate(cfg, tmp_path / "a", tmp_path / "la")
    generate(cfg, tmp_path / "b", tmp_path / "lb")
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*") if p.is_file())
    assert len(files) == 10  # 2 takes x (take.yaml, A.bvh, B.bvh, truth, truth_responses)
    for rel in files:
        assert (tmp_path / "a" / rel).read_bytes() == (tmp_path / "b" / rel).read_bytes(), rel
    assert (tmp_path / "la/seed_labels.parquet").read_bytes() == \
        (tmp_path / "lb/seed_labels.parquet").read_bytes()
    generate(_cfg(takes=2, seconds=12, seed=CFG["seed"] + 1), tmp_path / "c", None)
    assert (tmp_path / "c/synth_000/A.bvh").read_bytes() != (tmp_path / "a/synth_000/A.bvh").read_bytes()
    # The two takes of one run differ from each other too.
    assert (tmp_path / "a/synth_000/A.bvh").read_bytes() != (tmp_path / "a/synth_001/A.bvh").read_bytes()


def test_rig_is_centimetres_zxy_and_two_statures(long_take):
    a = read_bvh(long_take["folder"] / "A.bvh")
    b = read_bvh(long_take["folder"] / "B.bvh")
    assert a.n_joints >= 20
    assert all(c[-3:] == ("Zrotation", "Xrotation", "Yrotation") for c in a.channels)
    head = CANONICAL_JOINTS.index("head")
    heights = {f: np.median(ff.positions[:, head, 1]) for f, ff in long_take["fighters"].items()}
    assert 1.3 < heights["B"] < heights["A"] < 1.8  # metres after unit conversion: two statures
    assert a.positions()[:, a.joint_index("Head"), 1].max() > 100  # the file itself is in cm
    assert b.frame_time == pytest.approx(1 / 60)


def test_foreign_reader_agrees(tmp_path):
    bvhio = pytest.importorskip("bvhio")
    generate(_cfg(takes=1, seconds=4), tmp_path, None)
    path = tmp_path / "synth_000" / "B.bvh"
    ours = read_bvh(path).positions()
    root = bvhio.readAsHierarchy(str(path))
    joints = [j for j, _, _ in root.layout()]
    assert [j.Name for j in joints] == read_bvh(path).joint_names
    for f in (0, 77, ours.shape[0] - 1):
        root.loadPose(f)
        theirs = np.array([tuple(j.PositionWorld) for j in joints])
        assert np.abs(theirs - ours[f]).max() < 1e-3


def test_truth_covers_every_frame_once_and_the_repertoire(long_take):
    truth = long_take["truth"]
    n = long_take["fighters"]["A"].positions.shape[0]
    for _, segs in truth.groupby("fighter"):
        segs = segs.sort_values("start_frame")
        assert segs["start_frame"].iloc[0] == 0 and segs["end_frame"].iloc[-1] == n
        assert (segs["start_frame"].to_numpy()[1:] == segs["end_frame"].to_numpy()[:-1]).all()
        assert (segs["end_frame"] > segs["start_frame"]).all()
        assert list(segs["segment_id"]) == list(range(len(segs)))
    assert set(truth["label"]) == set(REPERTOIRE)  # all 25 actions appear
    assert set(truth["category"]) == {"attack", "defense", "transition", "reaction", "idle"}
    for label, category in zip(truth["label"], truth["category"], strict=True):
        assert REPERTOIRE[label].category == category


def test_responses_point_at_true_segments(long_take):
    truth = long_take["truth"].set_index(["fighter", "segment_id"])
    resp = long_take["responses"]
    assert set(resp["outcome"]) <= {"hit", "avoided", "no_response"}
    assert {"hit", "avoided"} <= set(resp["outcome"])
    for r in resp.itertuples():
        attack = truth.loc[(r.attacker, r.attack_segment_id)]
        assert attack["label"] == r.attack_label and attack["category"] == "attack"
        assert attack["start_t"] == pytest.approx(r.attack_start_t)
        if pd.notna(r.defense_segment_id):
            defense = truth.loc[(r.defender, int(r.defense_segment_id))]
            assert defense["label"] == r.defense_label and defense["category"] == "defense"
            assert abs(defense["start_t"] - (r.attack_start_t + r.delay_s)) < 1.01 / 60
        else:
            assert pd.isna(r.defense_label) and pd.isna(r.delay_s)
        if r.outcome == "hit":  # a landed strike is answered by a reaction at impact
            later = truth.loc[r.defender]
            after = later[later["start_t"] > r.attack_start_t].iloc[0:3]
            assert "reaction" in set(after["category"])


def test_delays_follow_the_configured_distributions(long_take):
    resp = long_take["responses"].dropna(subset=["sampled_delay_s"])
    table = CFG["offense_defense"]
    # Each drawn delay through its own pair's CDF: together they must be uniform on [0, 1].
    u = [delay_distribution(table[a][d]).cdf(x)
         for a, d, x in zip(resp["attack_label"], resp["sampled_defense_label"],
                            resp["sampled_delay_s"], strict=True)]
    assert len(u) > 150
    assert stats.kstest(u, "uniform").pvalue > 0.01
    # and pair by pair where there are enough samples
    for (a, d), g in resp.groupby(["attack_label", "sampled_defense_label"]):
        if len(g) >= 25:
            assert stats.kstest(g["sampled_delay_s"], delay_distribution(table[a][d]).cdf).pvalue > 0.001


def test_invisible_defenses_are_not_in_the_visible_truth(long_take):
    resp = long_take["responses"]
    shown = resp["defense_label"].notna()
    # What the capture shows is what was drawn, except defenses begun too late to be seen.
    assert (resp.loc[shown, "defense_label"] == resp.loc[shown, "sampled_defense_label"]).all()
    hidden = resp[~shown & resp["sampled_defense_label"].notna()]
    assert (hidden["outcome"] == "hit").all()
    impact = {a: REPERTOIRE[a].impact * REPERTOIRE[a].duration_s for a in REPERTOIRE
              if REPERTOIRE[a].impact}
    # (durations vary +-20%, so compare against the earliest possible impact time)
    late = hidden["sampled_delay_s"] > hidden["attack_label"].map(impact) * 0.8 - CFG["min_segment_s"]
    assert late.all()


def test_defense_shares_follow_the_table(long_take):
    resp = long_take["responses"].fillna({"sampled_defense_label": "none"})
    resp = resp.assign(defense_label=resp["sampled_defense_label"])
    for attack, g in resp.groupby("attack_label"):
        n = len(g)
        for defense, pair in CFG["offense_defense"][attack].items():
            p = pair["share"]
            observed = (g["defense_label"] == defense).mean()
            assert abs(observed - p) <= 4 * np.sqrt(p * (1 - p) / n) + 1e-9, (attack, defense)


def _positions(ff):
    return ff.positions


def test_physically_plausible(long_take):
    fps = 60
    tors = [CANONICAL_JOINTS.index(j) for j in ("pelvis", "spine", "chest", "neck", "head")]
    pa, pb = (_positions(long_take["fighters"][f]) for f in ("A", "B"))
    for pos in (pa, pb):
        speed = np.linalg.norm(np.diff(pos, axis=0), axis=2) * fps
        assert speed.max() < 14.0  # m/s: no joint faster than a kicking foot
        for foot in ("l_ankle", "r_ankle"):
            k = CANONICAL_JOINTS.index(foot)
            y = pos[:, k, 1]
            w = 6  # frames: drift over 0.1 s, so capture jitter does not count as sliding
            planted = (y[:-w] < y.min() + 0.004) & (y[w:] < y.min() + 0.004)
            drift = np.linalg.norm(pos[w:, k][:, [0, 2]] - pos[:-w, k][:, [0, 2]], axis=1) * fps / w
            assert planted.mean() > 0.3
            assert np.percentile(drift[planted], 95) < 0.05  # m/s
    between = np.linalg.norm(pa[:, tors, None] - pb[:, None, tors], axis=3).min(axis=(1, 2))
    assert between.min() > 0.25  # torsos never interpenetrate


def test_every_kick_lifts_its_foot(tmp_path):
    """A kick thrown on the frame the last one ended once left its foot on the floor: seed
    607477's third and fourth takes throw one after a front kick and one after a roundhouse."""
    generate(_cfg(seed=607477, takes=4, seconds=16, fps=90), tmp_path / "raw", tmp_path / "labels")
    after_a_kick = 0
    for folder in sorted((tmp_path / "raw").glob("synth_*")):
        truth = pd.read_parquet(folder / "truth.parquet")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fighters = load_fighters(load_take(folder))
        kicks = truth[truth["label"].str.endswith("kick")]
        ends = set(zip(kicks["fighter"], kicks["end_frame"], strict=True))
        for k in kicks.itertuples():
            ankle = fighters[k.fighter].positions[k.start_frame:k.end_frame, CANONICAL_JOINTS.index(
                f"{REPERTOIRE[k.label].limb[0]}_ankle")]
            assert ankle[:, 1].max() - ankle[:, 1].min() > 0.3, k  # metres
            after_a_kick += (k.fighter, k.start_frame) in ends
    assert after_a_kick >= 2


def test_landed_punches_touch_and_avoided_ones_do_not(long_take):
    truth = long_take["truth"].set_index(["fighter", "segment_id"])
    body = [CANONICAL_JOINTS.index(j) for j in ("head", "chest", "spine", "pelvis")]
    closest = {"hit": [], "avoided": []}
    for r in long_take["responses"].itertuples():
        if r.attack_label not in STRIKING_JOINT or r.outcome not in closest:
            continue
        seg = truth.loc[(r.attacker, r.attack_segment_id)]
        a, b = int(seg["start_frame"]), int(seg["end_frame"])
        fist = long_take["fighters"][r.attacker].positions[a:b, CANONICAL_JOINTS.index(
            STRIKING_JOINT[r.attack_label])]
        target = long_take["fighters"][r.defender].positions[a:b][:, body]
        closest[r.outcome].append(np.linalg.norm(target - fist[:, None], axis=2).min())
    hits, avoided = np.array(closest["hit"]), np.array(closest["avoided"])
    assert len(hits) > 20 and len(avoided) > 50
    assert (hits < 0.135).mean() > 0.9
    assert (avoided > 0.135).mean() > 0.95


def test_seed_labels_are_true_segments(long_take):
    seeds = pd.read_parquet(long_take["labels"] / "seed_labels.parquet")
    assert (seeds["annotator"] == "seed").all()
    assert seeds.groupby("label").size().max() <= CFG["seed_labels_per_class"]
    assert set(seeds["label"]) == set(long_take["truth"]["label"])
    truth = long_take["truth"]
    for s in seeds.itertuples():
        match = truth[(truth.fighter == s.fighter) & (truth.start_t == s.start_t) &
                      (truth.end_t == s.end_t)]
        assert list(match["label"]) == [s.label]


def test_other_frame_rate_and_ingest(tmp_path):
    generate(_cfg(takes=1, seconds=5, fps=120), tmp_path / "raw", None)
    assert read_bvh(tmp_path / "raw/synth_000/A.bvh").frame_time == pytest.approx(1 / 120)
    report = ingest(tmp_path / "raw", tmp_path / "interim")
    assert report.takes_read == 1 and report.frames == 2 * 600
    assert any("units guessed as cm" in w for w in report.warnings)


def test_bad_table_names_the_field(tmp_path):
    cfg = _cfg(takes=1, seconds=5)
    cfg["offense_defense"] = copy.deepcopy(cfg["offense_defense"])
    cfg["offense_defense"]["jab"]["none"]["share"] = 0.9
    with pytest.raises(SynthError, match=r"synth\.offense_defense\.jab: shares sum to 1\.650"):
        generate(cfg, tmp_path, None)


def test_fewer_takes_remove_stale_folders(tmp_path):
    generate(_cfg(takes=2, seconds=3), tmp_path, None)
    generate(_cfg(takes=1, seconds=3), tmp_path, None)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["synth_000"]
