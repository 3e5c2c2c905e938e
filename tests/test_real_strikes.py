"""Strikes of the shared real captures, found independently of the pipeline, against what the
segment and cluster stages (and the label suggester) make of them with nothing labelled.

The reference strikes come from the reference positions (``shared/data/reference``, computed
by independent BVH readers), not from the pipeline's own reader or segmenter: a punch is a
wrist that leaves the body at >= 1.5 statures/s and reaches >= 90% of the arm's length
(shoulder to wrist over the bone lengths), timed at the farthest reach; a kick is a toe
moving at >= 4 statures/s relative to the hips; a fighter whose head is below 70% of its
height is down and throws nothing, and an arm swinging within 0.5 s of a kick balances it.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest
from conftest import REFERENCE
from scipy.signal import find_peaks

from pipeline.actions import build_actions, segment_take
from pipeline.compose import compose
from pipeline.config import load_config
from pipeline.features import take_features
from pipeline.ingest import ingest_one
from pipeline.labels import load_labels
from pipeline.stages import suggester_of

# Each file's joint names for what the reference needs (the two rigs name them differently).
BANDAI = {"l_wrist": "Hand_L", "l_elbow": "LowerArm_L", "l_shoulder": "UpperArm_L",
          "r_wrist": "Hand_R", "r_elbow": "LowerArm_R", "r_shoulder": "UpperArm_R",
          "l_toe": "Toes_L", "r_toe": "Toes_R", "hips": "Hips", "head": "Head"}
RIGS = {
    "Boxing_Toes": {"l_wrist": "LeftWrist", "l_elbow": "LeftElbow", "l_shoulder": "LeftShoulder",
                    "r_wrist": "RightWrist", "r_elbow": "RightElbow",
                    "r_shoulder": "RightShoulder", "l_toe": "LeftToes", "r_toe": "RightToes",
                    "hips": "Hips", "head": "Head"},
    "dataset-1_punch_normal_001": BANDAI,
    "dataset-1_kick_normal_001": BANDAI,
}
# What the issue counts in the two Bandai files; Boxing_Toes' count is whatever the peaks say.
EXPECTED = {"dataset-1_punch_normal_001": {"l_hand": 5}, "dataset-1_kick_normal_001": {"r_foot": 3}}


def reference_strikes(name: str) -> list[tuple[float, str]]:
    """(time in s, limb) of every strike in one real file, from its reference positions."""
    ref = np.load(REFERENCE / f"{name}.npz")
    pos, dt, joints = ref["positions"], float(ref["frame_time"]), list(ref["joints"])
    rig = RIGS[name]

    def at(key: str) -> np.ndarray:
        return pos[:, joints.index(rig[key])]

    floor = pos[:, :, 1].min()
    stature = at("head")[:, 1].max() - floor

    def speed(key: str) -> np.ndarray:
        return np.linalg.norm(np.gradient(at(key) - at("hips"), dt, axis=0), axis=1) / stature

    kicks = []
    for side, limb in (("l", "l_foot"), ("r", "r_foot")):
        peaks, _ = find_peaks(speed(f"{side}_toe"), height=4.0, distance=int(0.5 / dt))
        kicks += [(p * dt, limb) for p in peaks]
    punches = []
    for side, limb in (("l", "l_hand"), ("r", "r_hand")):
        w, e, s = at(f"{side}_wrist"), at(f"{side}_elbow"), at(f"{side}_shoulder")
        arm = np.linalg.norm(w[0] - e[0]) + np.linalg.norm(e[0] - s[0])
        reach = np.linalg.norm(w - s, axis=1) / arm
        v = speed(f"{side}_wrist")
        peaks, _ = find_peaks(reach, height=0.9, prominence=0.15)  # out, then back
        back = int(round(0.3 / dt))
        punches += [(p * dt, limb) for p in peaks
                    if v[max(0, p - back):p + 1].max() >= 1.5
                    and all(abs(p * dt - k) > 0.5 for k, _ in kicks)]
    standing = [(t, limb) for t, limb in kicks + punches
                if at("head")[int(round(t / dt)), 1] - floor >= 0.7 * stature]
    return sorted(standing)


@pytest.fixture(scope="module")
def real_actions(real_dir, tmp_path_factory):
    """Each real file sparring against itself (so the take keeps its whole length), through
    compose, ingest, features, segment and cluster with no labels, suggestions on."""
    cfg = load_config()
    suggester = suggester_of(cfg)
    tmp = tmp_path_factory.mktemp("real_strikes")
    no_labels = load_labels(tmp / "none")
    out = {}
    for name in RIGS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # Boxing_Toes' frame count: a known, kept warning
            compose(real_dir / f"{name}.bvh", real_dir / f"{name}.bvh", tmp / name, distance=2.0)
            ingest_one(tmp / name, tmp / "frames")
        frames = pd.read_parquet(tmp / "frames" / f"{name}.parquet")
        table = take_features(frames)
        feats, fps = table.to_pandas(), float(table.schema.metadata[b"fps"])
        segs = segment_take(feats, no_labels, cfg.segment, fps)
        acts = build_actions({name: feats}, {name: frames}, segs, no_labels, cfg.cluster,
                             cfg.taxonomy, {name: fps}, suggester)
        out[name] = acts[acts["fighter"] == "A"].reset_index(drop=True)
    return out


def _containing(acts: pd.DataFrame, t: float) -> pd.Series:
    return acts[(acts["start_t"] <= t) & (acts["end_t"] > t)].iloc[0]


@pytest.mark.parametrize("name", list(RIGS))
def test_the_reference_finds_the_strikes_the_issue_counts(name):
    strikes = reference_strikes(name)
    counts = pd.Series([limb for _, limb in strikes]).value_counts().to_dict()
    if name in EXPECTED:
        assert counts == EXPECTED[name]
    else:  # Boxing_Toes: punches of both hands, and no kicks
        assert counts.get("l_hand", 0) >= 2 and counts.get("r_hand", 0) >= 5
        assert not {"l_foot", "r_foot"} & set(counts)


@pytest.mark.parametrize("name", list(RIGS))
def test_every_strike_lies_in_a_segment_of_its_own_of_at_most_2_s(real_actions, name):
    acts, strikes = real_actions[name], reference_strikes(name)
    for t, limb in strikes:
        seg = _containing(acts, t)
        inside = [u for u, _ in strikes if seg["start_t"] <= u < seg["end_t"]]
        assert inside == [t], f"{name}: the {limb} strike at {t:.2f} s shares its segment"
        assert seg["end_t"] - seg["start_t"] <= 2.0, f"{name}: strike at {t:.2f} s"


@pytest.mark.parametrize("name", list(RIGS))
def test_repeated_strikes_of_one_limb_share_a_cluster(real_actions, name):
    acts, strikes = real_actions[name], reference_strikes(name)
    by_limb: dict[str, list[int]] = {}
    for t, limb in strikes:
        by_limb.setdefault(limb, []).append(int(_containing(acts, t)["cluster_id"]))
    for limb, clusters in by_limb.items():
        if len(clusters) >= 2:
            share = np.bincount(clusters).max() / len(clusters)
            assert share >= 0.8, f"{name}: {limb} strikes spread over clusters {clusters}"


def test_strikes_are_suggested_as_attacks_of_the_striking_limb(real_actions):
    right = total = 0
    for name, acts in real_actions.items():
        assert (acts["label_source"] == "suggested").all()  # nothing was labelled
        for t, limb in reference_strikes(name):
            seg = _containing(acts, t)
            total += 1
            right += seg["category"] == "attack" and seg["limb"] == limb
    assert right >= 0.8 * total, f"{right} of {total} strikes suggested as the right attack"


def test_suggestions_do_not_call_everything_an_attack(real_actions):
    # Between the strikes there are guards, steps and defenses to confirm too.
    for name, acts in real_actions.items():
        assert set(acts["category"]) - {"attack"}, name
        assert (acts["category"] == "attack").mean() < 0.6, name
