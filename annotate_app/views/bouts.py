"""Generated bouts: both fighters in 3-D with the action timeline beneath, and the summary."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import streamlit as st

from annotate_app.data import DataRoot
from annotate_app.figure import prebuilt
from planner.animation import bout_figure, timeline_figure

data = DataRoot.from_env()
st.title("Bouts")
bouts = data.bouts()
if not bouts:
    st.info("No bouts yet: run `make run` (the `bouts` stage) or `ringside bout ... --out "
            f"{data.bouts_dir}/<name>`.")
    st.stop()
asked = st.query_params.get("bout")
index = bouts.index(asked) if asked in bouts else 0
bout_id = st.selectbox("Bout", bouts, index=index, key="bout_pick")
folder = data.check_bout(bout_id)
st.query_params["bout"] = bout_id
summary = json.loads((folder / "summary.json").read_text())
styles = summary.get("styles", {})
cols = st.columns(5)
cols[0].metric("A hits", summary["hits"]["A"], help=f"style {styles.get('A', '?')}")
cols[1].metric("B hits", summary["hits"]["B"], help=f"style {styles.get('B', '?')}")
cols[2].metric("defenses A / B", f"{summary['defenses']['A']} / {summary['defenses']['B']}")
cols[3].metric("mean distance", f"{summary['mean_distance_m']:.2f} m")
cols[4].metric("decisions", summary["decisions"],
               help=f"{summary['nodes']} nodes searched in {summary['search_s']:.2f} s")
st.caption(f"A: **{styles.get('A', '?')}** · B: **{styles.get('B', '?')}** · "
           f"{summary['seconds']:g} s · seed {summary['seed']}")


@st.cache_data(show_spinner="building the animation")
def _figure(path: str, mtime: float) -> dict:
    return bout_figure(Path(path))


st.plotly_chart(prebuilt(_figure(str(folder), (folder / "A.bvh").stat().st_mtime)),
                key="bout_3d")
table = pd.read_parquet(folder / "bout.parquet")
st.plotly_chart(timeline_figure(table), key="bout_timeline")
with st.expander("Actions"):
    st.dataframe(table, hide_index=True, key="bout_table")
