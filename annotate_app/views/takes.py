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
current = store.current_labels()
actions_path = data.curated / "actions.parquet"
built = actions_path.stat().st_mtime if actions_path.exists() else 0.0
rows = []
for take in takes:
    acts = actions[actions["take_id"] == take] if len(actions) else actions
    ev = events[events["take_id"] == take]
    labelled = ev[ev["op"] == "label"]
    verified = current[(current["take_id"] == take) & current["verified"]]
    last = ev.iloc[-1] if len(ev) else None
    newest = pd.Timestamp(last["created_at"]).timestamp() if last is not None else 0.0
    rows.append({
        "take": take,
        "length_s": round(float(acts["end_t"].max()), 1) if len(acts) else None,
        "actions": len(acts),
        "verified_share": round(len(verified) / max(len(acts), 1), 3),
        "human_labels": len(labelled),
        "last_annotator": last["annotator"] if last is not None else "",
        "stale": bool(newest > built),
    })
table = pd.DataFrame(rows)
st.dataframe(table, hide_index=True, width="stretch", key="takes_table")
if table["stale"].any():
    st.warning("Some takes have edits newer than the curated tables: open **Rebuild**.")
