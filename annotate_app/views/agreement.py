"""Where several annotators labelled one take: Cohen's kappa on frame labels, boundary F1."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import streamlit as st
from ruptures.metrics import precision_recall
from sklearn.metrics import cohen_kappa_score

from annotate_app.data import DataRoot

FPS = 100.0  # frame grid for comparing labelled ranges (0.01 s)



def _on_grid(labelled: pd.DataFrame, grid: np.ndarray) -> np.ndarray:
    """Each grid instant's label ('' where unlabelled), from one annotator's current ranges."""
    out = np.full(grid.size, "", dtype=object)
    for r in labelled.itertuples():
        out[(grid >= r.start_t) & (grid < r.end_t)] = r.label
    return out


data = DataRoot.from_env()
st.title("Agreement")
store = data.store()
labels = store.live_events()  # undone edits do not count
labels = labels[labels["op"] == "label"]
rows = []
for (take, fighter), g in labels.groupby(["take_id", "fighter"]):
    for a, b in itertools.combinations(sorted(g["annotator"].unique()), 2):
        # Each annotator's word as the store paints it (later edits over earlier ones).
        ga = store.current_labels([take], annotator=a)
        gb = store.current_labels([take], annotator=b)
        ga, gb = ga[ga["fighter"] == fighter], gb[gb["fighter"] == fighter]
        if ga.empty or gb.empty:
            continue
        lo = max(ga["start_t"].min(), gb["start_t"].min())
        hi = min(ga["end_t"].max(), gb["end_t"].max())
        if hi <= lo:
            continue
        grid = np.arange(lo, hi, 1 / FPS)
        la, lb = _on_grid(ga, grid), _on_grid(gb, grid)
        both = (la != "") & (lb != "")
        kappa = float(cohen_kappa_score(la[both], lb[both])) if both.sum() > 1 else np.nan
        ba = sorted({int(round((t - lo) * FPS)) for t in ga["start_t"] if lo < t < hi})
        bb = sorted({int(round((t - lo) * FPS)) for t in gb["start_t"] if lo < t < hi})
        n = grid.size
        f1 = np.nan
        if ba and bb:
            p, rcl = precision_recall([*ba, n], [*bb, n], margin=int(0.1 * FPS))
            f1 = 2 * p * rcl / (p + rcl) if p + rcl else 0.0
        rows.append({"take": take, "fighter": fighter, "annotators": f"{a} / {b}",
                     "kappa": kappa, "boundary_f1": f1, "frames": int(both.sum())})
if not rows:
    st.info("No take has been labelled by two annotators yet.")
    st.stop()
table = pd.DataFrame(rows)
st.dataframe(table, hide_index=True, key="agreement_table")
overall = np.average(table["kappa"].fillna(0), weights=table["frames"])
c1, c2 = st.columns(2)
c1.metric("Overall kappa (frame-weighted)", f"{overall:.3f}")
c2.metric("Overall boundary F1 (mean)", f"{table['boundary_f1'].mean():.3f}")
