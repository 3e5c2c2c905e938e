"""Annotators' labels as the pipeline reads them: a table of labelled time ranges.

``data/labels/labels.parquet`` (exported by the ``labels`` stage from the annotation store,
issue #6) wins; until it exists, ``seed_labels.parquet`` (written by ``synth``) is used.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

LABEL_COLUMNS = ["take_id", "fighter", "start_t", "end_t", "label", "annotator"]


def load_labels(folder: Path) -> pd.DataFrame:
    """Labelled ranges (take_id, fighter, start_t, end_t, label, annotator); empty if none."""
    for name in ("labels.parquet", "seed_labels.parquet"):
        path = Path(folder) / name
        if path.exists():
            table = pd.read_parquet(path)
            missing = [c for c in LABEL_COLUMNS if c not in table.columns]
            if missing:
                raise ValueError(f"{path}: missing column(s) {', '.join(missing)}; expected "
                                 f"{', '.join(LABEL_COLUMNS)}")
            return table[LABEL_COLUMNS].sort_values(["take_id", "fighter", "start_t"],
                                                    ignore_index=True)
    return pd.DataFrame({c: pd.Series(dtype="float64" if c.endswith("_t") else "object")
                         for c in LABEL_COLUMNS})


def first_per_label(labels: pd.DataFrame, k: int) -> pd.DataFrame:
    """The first ``k`` labelled ranges of every label (what an annotator's k labels buy)."""
    if k <= 0:
        return labels.iloc[:0]
    return labels.groupby("label", sort=True).head(k).reset_index(drop=True)


def review_next(actions: pd.DataFrame) -> pd.DataFrame:
    """The segments nobody has labelled, in the order to review them: the least confident of
    every cluster first (least confident first among them), then every cluster's second
    least confident, and so on. Ten of one doubtful kind teach the propagation one class;
    one each of ten kinds teach it ten (README "Annotation effort": 95% after 30 segments on
    every seed measured, 40-60 least confident first alone)."""
    todo = actions[~actions["label_source"].isin(["human", "seed"])]
    keys = [c for c in ("take_id", "fighter", "start_t") if c in todo.columns]
    todo = todo.sort_values(["confidence", *keys], kind="stable")
    rank = todo.groupby("cluster_id", sort=False).cumcount()
    return todo.assign(_rank=rank).sort_values(["_rank", "confidence", *keys], kind="stable") \
        .drop(columns="_rank")
