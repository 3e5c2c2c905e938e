"""Every take: length, actions, share verified by a human, last annotator, staleness."""

from __future__ import annotations

import pandas as pd
import streamlit as st

from annotate_app.data import DataRoot

data = DataRoot.from_env()
st.title("Takes")
takes = data.takes()
if not takes:
    st.info(f"No takes in {data.frames_dir}: run `make run` first.")
    st.stop()
actions = data.actions()
store = data.store()
events = store.events()
current = store.current_labels()  # undo applied: what the store says now
seeds = data.seed_labels()
actions_path = data.curated / "actions.parquet"
built = actions_path.stat().st_mtime if actions_path.exists() else 0.0
rows = []
for take in takes:
    acts = actions[actions["take_id"] == take] if len(actions) else actions
    ev = events[events["take_id"] == take]
    mine = current[current["take_id"] == take]
    last = ev.iloc[-1] if len(ev) else None
    newest = pd.Timestamp(last["created_at"]).timestamp() if last is not None else 0.0
    rows.append({
        "take": take,
        "length_s": round(float(acts["end_t"].max()), 1) if len(acts) else None,
        "actions": len(acts),
        "verified_share": round(int(mine["verified"].sum()) / max(len(acts), 1), 3),
        "human_labels": len(mine),
        "seed_labels": int((seeds["take_id"] == take).sum()) if len(seeds) else 0,
        "last_annotator": last["annotator"] if last is not None else "",
        "stale": bool(newest > built),
    })
table = pd.DataFrame(rows)
st.dataframe(table, hide_index=True, width="stretch", key="takes_table", column_config={
    "length_s": st.column_config.NumberColumn("length (s)", format="%.1f"),
    "verified_share": st.column_config.NumberColumn("verified", format="percent"),
    "human_labels": st.column_config.NumberColumn("human labels", help="current (undo applied)"),
    "seed_labels": st.column_config.NumberColumn("seed labels", help="the generator's seeds"),
    "last_annotator": "last annotator"})
if table["stale"].any():
    st.warning("Some takes have edits newer than the curated tables: open **Rebuild**.")
