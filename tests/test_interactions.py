"""Attack -> answer pairing and the contact test on a hand-built exchange."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.config import load_config
from pipeline.interactions import offense_defense, take_responses
from pipeline.skeleton import CANONICAL_JOINTS

FPS = 60


def _frames(n: int, wrist_path: np.ndarray) -> pd.DataFrame:
    """A takes' frames: B stands at z = 1 m; A's right wrist follows ``wrist_path`` (n,3)."""
    rows = []
    for fighter, z in (("A", 0.0), ("B", 1.0)):
        cols = {"take_id": "t", "fighter": fighter, "frame": np.arange(n), "t": np.arange(n) / FPS}
        for j in CANONICAL_JOINTS:
            y = 1.5 if j in ("head", "neck") else 1.0
            cols[f"{j}_x"], cols[f"{j}_y"], cols[f"{j}_z"] = 0.0, y, z
        if fighter == "A":
            cols["r_wrist_x"], cols["r_wrist_y"], cols["r_wrist_z"] = wrist_path.T
        rows.append(pd.DataFrame(cols))
    return pd.concat(rows, ignore_index=True)


def _actions(defense_start_s: float | None) -> pd.DataFrame:
    def seg(f, i, a, b, label, cat, limb=None, impact=None):
        return {"take_id": "t", "fighter": f, "segment_id": i, "start_frame": a, "end_frame": b,
                "start_t": a / FPS, "end_t": b / FPS, "label": label, "category": cat,
                "limb": limb, "impact_t": impact}
    rows = [seg("A", 0, 0, 60, "guard", "idle"),
            seg("A", 1, 60, 90, "cross", "attack", "r_hand", 75 / FPS),
            seg("A", 2, 90, 120, "guard", "idle")]
    if defense_start_s is None:
        rows.append(seg("B", 0, 0, 120, "guard", "idle"))
    else:
        d = int(defense_start_s * FPS)
        rows += [seg("B", 0, 0, d, "guard", "idle"), seg("B", 1, d, d + 25, "slip_left", "defense"),
                 seg("B", 2, d + 25, 120, "guard", "idle")]
    return pd.DataFrame(rows)


def _punch(reach: float) -> np.ndarray:
    z = np.zeros(120)
    z[60:90] = np.sin(np.linspace(0, np.pi, 30)) * reach
    return np.column_stack([np.zeros(120), np.full(120, 1.5), z])


# The project's numbers, with every proposal trusted (the confidence gate has its own test).
ROOT = Path(__file__).resolve().parents[1]
CFG = dataclasses.replace(load_config(ROOT / "params.yaml").interactions,
                          min_defense_confidence=0.0)


def test_landed_strike_without_answer_is_a_hit():
    r = take_responses(_actions(None), _frames(120, _punch(1.0)), CFG)
    row = r[r["attacker"] == "A"].iloc[0]
    assert row["outcome"] == "hit" and pd.isna(row["defense_label"])
    assert row["closest_m"] < 0.01


def test_answered_and_missed_is_avoided_with_its_delay():
    r = take_responses(_actions(1.1), _frames(120, _punch(0.6)), CFG)
    row = r[r["attacker"] == "A"].iloc[0]
    assert row["outcome"] == "avoided" and row["defense_label"] == "slip_left"
    assert row["delay_s"] == np.float64(66 / FPS - 1.0)


def test_defense_outside_the_window_does_not_count():
    r = take_responses(_actions(1.8), _frames(120, _punch(0.6)), CFG)  # long after impact
    assert r.iloc[0]["outcome"] == "no_response" and pd.isna(r.iloc[0]["defense_label"])


def test_offense_defense_table():
    resp = pd.DataFrame({
        "attack_label": ["jab"] * 6 + ["cross"] * 2,
        "defense_label": ["parry", "parry", "parry", "slip_left", None, None, "parry", None],
        "delay_s": [0.02, 0.04, 0.12, 0.08, None, None, 0.1, None],
        "outcome": ["avoided", "avoided", "hit", "avoided", "hit", "no_response", "avoided", "hit"],
    })
    t = offense_defense(resp, dataclasses.replace(CFG, timing_bin_s=0.05, timing_min_count=2)).set_index(
        ["attack_label", "defense_label"])
    assert t.loc[("jab", "parry"), "count"] == 3
    assert t.loc[("jab", "parry"), "share"] == 0.5 and t.loc[("jab", "none"), "share"] == 2 / 6
    assert t.loc[("jab", "parry"), "success_rate"] == 2 / 3
    assert t.loc[("jab", "parry"), "delay_median_s"] == 0.04
    assert t.loc[("jab", "parry"), "best_delay_from_s"] == 0.0  # the 0-0.05 bin: 2 of 2 worked
    assert t.loc[("jab", "none"), "success_rate"] == 0.5  # one of two unanswered missed
    assert np.isnan(t.loc[("jab", "none"), "delay_median_s"])


def test_unsure_defense_labels_are_left_for_review():
    acts = _actions(1.1).assign(confidence=1.0, label_source="propagated")
    unsure = acts["label"] == "slip_left"
    acts.loc[unsure, "confidence"] = 0.4
    cfg = dataclasses.replace(CFG, min_defense_confidence=0.6)
    r = take_responses(acts, _frames(120, _punch(0.6)), cfg)
    assert pd.isna(r.iloc[0]["defense_label"]) and r.iloc[0]["outcome"] == "no_response"
    acts.loc[unsure, "label_source"] = "human"  # a person's label always counts
    r = take_responses(acts, _frames(120, _punch(0.6)), cfg)
    assert r.iloc[0]["defense_label"] == "slip_left"
