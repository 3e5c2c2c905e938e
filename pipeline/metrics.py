"""Segmentation and labelling quality against the synthetic generator's truth.

Boundary precision/recall use ruptures' ``precision_recall`` (a boundary counts when within
the margin of a true one, each matched once); clustering is scored by frame accuracy after a
one-to-one Hungarian matching of clusters to true labels; labelling by frame accuracy.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from ruptures.metrics import precision_recall

from pipeline.clustering import hungarian_accuracy


def _per_take(raw: Path, take_ids: list[str], name: str) -> pd.DataFrame | None:
    """``raw/<take>/<name>`` of these takes, or None when any take has none (real captures)."""
    parts = []
    for tid in take_ids:
        path = Path(raw) / tid / name
        if not path.exists():
            return None
        parts.append(pd.read_parquet(path))
    return pd.concat(parts, ignore_index=True) if parts else None


def load_truth(raw: Path, take_ids: list[str]) -> pd.DataFrame | None:
    """Truth segments of these takes (None for takes without truth)."""
    return _per_take(raw, take_ids, "truth.parquet")


def _frame_labels(segs: pd.DataFrame, column: str) -> np.ndarray:
    segs = segs.sort_values("start_frame")
    return np.repeat(segs[column].to_numpy(), (segs["end_frame"] - segs["start_frame"]).to_numpy())


def evaluate(actions: pd.DataFrame, truth: pd.DataFrame, fps: float,
             margin_s: float = 0.1) -> dict[str, Any]:
    """Boundary P/R/F1, Hungarian cluster accuracy and label accuracy, pooled over takes."""
    margin = max(1, int(round(margin_s * fps)))
    tp_p = n_pred = tp_r = n_true = 0.0
    true_labels, clusters, labels = [], [], []
    for (tid, fighter), pred in actions.groupby(["take_id", "fighter"], sort=True):
        tr = truth[(truth["take_id"] == tid) & (truth["fighter"] == fighter)]
        n = int(tr["end_frame"].max())
        t_b = sorted(tr["start_frame"].to_numpy()[1:].tolist())
        p_b = sorted(pred["start_frame"].to_numpy()[1:].tolist())
        if t_b and p_b:
            p, r = precision_recall([*t_b, n], [*p_b, n], margin=margin)
            tp_p += p * len(p_b)
            tp_r += r * len(t_b)
        n_pred += len(p_b)
        n_true += len(t_b)
        tl = _frame_labels(tr, "label")
        true_labels.append(tl)
        clusters.append(_frame_labels(pred, "cluster_id")[: len(tl)])
        # Suggestions are the machine's guesses, not labels: they never count as right.
        named = pred["label"].where(pred["label_source"] != "suggested", "") \
            if "label_source" in pred else pred["label"]
        labels.append(_frame_labels(pred.assign(label=named), "label")[: len(tl)])
    precision = tp_p / n_pred if n_pred else 0.0
    recall = tp_r / n_true if n_true else 0.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    tl_all = np.concatenate(true_labels)
    return {
        "boundary_precision": round(precision, 4), "boundary_recall": round(recall, 4),
        "boundary_f1": round(f1, 4), "boundaries_true": int(n_true),
        "boundaries_found": int(n_pred),
        "hungarian_accuracy": round(hungarian_accuracy(tl_all, np.concatenate(clusters)), 4),
        "label_accuracy": round(float(np.mean(tl_all == np.concatenate(labels))), 4),
        "frames": int(tl_all.size), "segments": int(len(actions)),
    }


def load_truth_responses(raw: Path, take_ids: list[str]) -> pd.DataFrame | None:
    """True attack/answer pairs of these takes (None for takes without truth)."""
    return _per_take(raw, take_ids, "truth_responses.parquet")


def _shares(responses: pd.DataFrame) -> pd.Series:
    r = responses.assign(defense=responses["defense_label"].fillna("none"))
    counts = r.groupby(["attack_label", "defense"]).size()
    return counts / counts.groupby(level=0).transform("sum")


def interaction_quality(responses: pd.DataFrame, truth: pd.DataFrame,
                        tolerance_s: float = 0.1) -> dict[str, Any]:
    """How well the responses recover the true attack/defense pairs and the table's shares."""
    found = named = 0
    errors = []
    pairs = truth[truth["defense_label"].notna()]
    by_key = {k: g for k, g in responses.groupby(["take_id", "attacker"])}
    for t in pairs.itertuples():
        cand = by_key.get((t.take_id, t.attacker))
        if cand is None or cand.empty:
            continue
        gap = (cand["attack_start_t"] - t.attack_start_t).abs()
        if gap.min() > tolerance_s:
            continue
        p = cand.loc[gap.idxmin()]
        if pd.isna(p["defense_label"]):
            continue
        found += 1
        if p["defense_label"] == t.defense_label:
            named += 1
            errors.append(abs(float(p["delay_s"]) - float(t.delay_s)))
    true_sh, pred_sh = _shares(truth), _shares(responses)
    keys = true_sh.index.union(pred_sh.index)
    diff = (true_sh.reindex(keys, fill_value=0) - pred_sh.reindex(keys, fill_value=0)).abs()
    worst = diff.idxmax() if len(diff) else None
    outcomes = responses["outcome"].value_counts().to_dict()
    return {
        "true_pairs": int(len(pairs)), "pairs_found_share": round(found / max(len(pairs), 1), 4),
        "defense_named_right_share": round(named / max(found, 1), 4),
        "median_delay_error_s": round(float(np.median(errors)), 4) if errors else None,
        "max_share_error": round(float(diff.max()), 4) if len(diff) else None,
        "max_share_error_at": " / ".join(worst) if worst is not None else None,
        "outcomes": {k: int(v) for k, v in sorted(outcomes.items())},
    }
