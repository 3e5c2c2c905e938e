"""Which defense answers which attack, how late, and did the strike land.

``responses``: for every attack segment, the defender's first defense segment starting inside
``[attack start - window.before_s, impact + window.after_s]`` (or, failing that, a defense
still running when the attack starts); ``delay_s`` = defense start
minus attack start; ``outcome`` from a contact test on the frames: ``hit`` when the striking
wrist (punches) or toe (kicks) comes within ``contact_m`` of the defender's head, neck or
torso during the attack, else ``avoided`` when a defense answered, else ``no_response``.

``offense_defense``: per attack label, each answer's count and share (no answer as ``none``),
delay quantiles, success rate, and the best timing (the delay bin with the best success).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from pipeline.config import InteractionsConfig, as_section, load_config
from pipeline.features import joint_positions
from pipeline.skeleton import CANONICAL_JOINTS

STRIKING_JOINT = {"l_hand": "l_wrist", "r_hand": "r_wrist", "l_foot": "l_toe", "r_foot": "r_toe"}
TARGET_JOINTS = ("head", "neck", "chest", "spine", "pelvis")
RESPONSE_COLUMNS = ["take_id", "attacker", "attack_segment_id", "attack_label", "attack_start_t",
                    "impact_t", "defender", "defense_segment_id", "defense_label", "delay_s",
                    "closest_m", "outcome"]


def take_responses(actions: pd.DataFrame, frames: pd.DataFrame,
                   cfg: InteractionsConfig | Mapping[str, Any]) -> pd.DataFrame:
    """Responses of one take (both fighters' actions and frames; ``cfg``: params.yaml's
    ``interactions``)."""
    cfg = as_section(InteractionsConfig, cfg, "interactions")
    before, after = cfg.window.before_s, cfg.window.after_s
    contact = cfg.contact_m
    # Proposals the labeller is unsure of are for review, not for the table.
    min_conf = cfg.min_defense_confidence
    pos = {f: joint_positions(g.sort_values("frame")) for f, g in frames.groupby("fighter")}
    targets = [CANONICAL_JOINTS.index(j) for j in TARGET_JOINTS]
    rows = []
    for attacker, defender in (("A", "B"), ("B", "A")):
        mine = actions[actions["fighter"] == attacker]
        sure = ((actions["confidence"] >= min_conf) | (actions["label_source"] == "human")
                if "confidence" in actions else True)
        theirs = actions[(actions["fighter"] == defender) & (actions["category"] == "defense")
                         & sure]
        theirs = theirs.sort_values("start_t")
        for a in mine[mine["category"] == "attack"].itertuples():
            impact = a.impact_t if pd.notna(a.impact_t) else (a.start_t + a.end_t) / 2
            inside = theirs[(theirs["start_t"] >= a.start_t - before)
                            & (theirs["start_t"] <= impact + after)]
            # Otherwise a defense already under way when the window opens (one merged with the
            # step it cut) still answers this attack.
            running = theirs[(theirs["start_t"] < a.start_t - before)
                             & (theirs["end_t"] > a.start_t)]
            d = inside.iloc[0] if len(inside) else (running.iloc[-1] if len(running) else None)
            joint = STRIKING_JOINT.get(str(a.limb), "r_wrist")
            lo, hi = int(a.start_frame), max(int(a.end_frame), int(a.start_frame) + 1)
            hi = min(hi, pos[attacker].shape[0], pos[defender].shape[0])
            tip = pos[attacker][lo:hi, CANONICAL_JOINTS.index(joint)]
            body = pos[defender][lo:hi][:, targets]
            closest = float(np.linalg.norm(body - tip[:, None], axis=2).min()) if hi > lo else np.inf
            outcome = "hit" if closest <= contact else ("avoided" if d is not None else "no_response")
            rows.append({
                "take_id": a.take_id, "attacker": attacker, "attack_segment_id": int(a.segment_id),
                "attack_label": a.label, "attack_start_t": float(a.start_t), "impact_t": float(impact),
                "defender": defender,
                "defense_segment_id": int(d["segment_id"]) if d is not None else None,
                "defense_label": str(d["label"]) if d is not None else None,
                "delay_s": float(d["start_t"] - a.start_t) if d is not None else None,
                "closest_m": closest, "outcome": outcome,
            })
    out = pd.DataFrame(rows, columns=RESPONSE_COLUMNS)
    return out.astype({"defense_segment_id": "Int32"})


TABLE_COLUMNS = ["attack_label", "defense_label", "count", "share", "success_rate", "delay_p10_s",
                 "delay_median_s", "delay_p90_s", "best_delay_from_s", "best_delay_to_s",
                 "best_delay_success_rate"]


def offense_defense(responses: pd.DataFrame,
                    cfg: InteractionsConfig | Mapping[str, Any]) -> pd.DataFrame:
    """The offense/defense table (see module docstring; ``cfg``: params.yaml's
    ``interactions``, e.g. ``load_config(path).interactions``)."""
    if isinstance(cfg, Mapping) and not cfg:
        # Until the app passes its configuration: the project's numbers, never code defaults.
        warnings.warn("offense_defense(responses, {}): pass load_config(path).interactions; "
                      "reading ./params.yaml", DeprecationWarning, stacklevel=2)
        cfg = load_config().interactions
    cfg = as_section(InteractionsConfig, cfg, "interactions")
    bin_s = cfg.timing_bin_s
    min_count = cfg.timing_min_count
    rows = []
    r = responses.assign(defense=responses["defense_label"].fillna("none"))
    for attack, g in r.groupby("attack_label", sort=True):
        for defense, h in g.groupby("defense", sort=True):
            delays = h["delay_s"].dropna().to_numpy(dtype=float)
            ok = (h["outcome"] != "hit").to_numpy()
            row = {"attack_label": attack, "defense_label": defense, "count": len(h),
                   "share": len(h) / len(g), "success_rate": float(ok.mean()),
                   "delay_p10_s": np.nan, "delay_median_s": np.nan, "delay_p90_s": np.nan,
                   "best_delay_from_s": np.nan, "best_delay_to_s": np.nan,
                   "best_delay_success_rate": np.nan}
            if delays.size:
                row["delay_p10_s"], row["delay_median_s"], row["delay_p90_s"] = (
                    float(x) for x in np.quantile(delays, [0.1, 0.5, 0.9]))
                bins = np.floor(h["delay_s"].to_numpy(dtype=float) / bin_s).astype(int)
                best = None
                for b in np.unique(bins):
                    sel = bins == b
                    if sel.sum() >= min_count:
                        rate = float(ok[sel].mean())
                        if best is None or rate > best[0]:
                            best = (rate, b)
                if best is not None:
                    row["best_delay_from_s"] = best[1] * bin_s
                    row["best_delay_to_s"] = (best[1] + 1) * bin_s
                    row["best_delay_success_rate"] = best[0]
            rows.append(row)
    return pd.DataFrame(rows, columns=TABLE_COLUMNS)


def delay_histogram(responses: pd.DataFrame, bin_s: float = 0.025) -> pd.DataFrame:
    """Counts of defense delays per attack, defense and delay bin (the plots' data)."""
    r = responses.dropna(subset=["delay_s"])
    if r.empty:
        return pd.DataFrame(columns=["attack", "defense", "delay_s", "count"])
    bins = np.floor(r["delay_s"].to_numpy(dtype=float) / bin_s) * bin_s + bin_s / 2
    h = pd.DataFrame({"attack": r["attack_label"].to_numpy(), "defense": r["defense_label"].to_numpy(),
                      "delay_s": np.round(bins, 4)})
    return h.groupby(["attack", "defense", "delay_s"], as_index=False).size().rename(
        columns={"size": "count"})
