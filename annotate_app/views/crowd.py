"""The crowd scene: the arena from above over time, one pair in 3-D, the pairs' table."""

from __future__ import annotations

import json

import pandas as pd
import streamlit as st

from annotate_app.data import DataRoot
from annotate_app.figure import prebuilt
from planner.crowd_scene import overview_figure, pair_view

data = DataRoot.from_env()
st.title("Crowd")
folder = data.crowd_dir
if not (folder / "summary.json").exists() or not (folder / "crowd.parquet").exists():
    st.info("No crowd yet: run `make run` (the `crowd` stage) or `ringside crowd ... --out "
            f"{folder}`.")
    st.stop()
summary = json.loads((folder / "summary.json").read_text())
if summary.get("played") is False:  # the tables could not plan bouts (own, unlabelled data)
    st.info(f"The crowd was not planned: {summary.get('reason', 'no reason recorded')}")
    st.stop()
cols = st.columns(5)
cols[0].metric("fighters", summary["fighters"], help=f"{summary['pairs']} pairs")
cols[1].metric("hits", summary["hits"])
cols[2].metric("defenses", summary["defenses"])
cols[3].metric("closest pairs", f"{summary['closest_between_pairs_m']:.2f} m",
               help=f"fighters of different pairs never closer (clearance "
                    f"{summary['clearance_m']:g} m)")
cols[4].metric("planning", f"{summary['wall_s']:.1f} s",
               help=f"{summary['search_ms_per_boxer_frame']:.2f} ms of search per boxer-frame on "
                    f"{summary.get('workers', '?')} worker(s) ({summary.get('backend', '?')})")
st.caption(f"arena {summary['arena_m'][0]:g} x {summary['arena_m'][1]:g} m · "
           f"{summary['seconds']:g} s · seed {summary['seed']} · styles "
           + ", ".join(f"{k} {v:g}" for k, v in summary["styles"].items()))
stamp = (folder / "crowd.parquet").stat().st_mtime


@st.cache_data(show_spinner="reading the fighters")
def _overview(path: str, mtime: float) -> dict:
    return overview_figure(folder)


@st.cache_data(show_spinner="building the pair's animation")
def _pair(path: str, pair: int, mtime: float) -> dict:
    return pair_view(folder, pair)


st.plotly_chart(prebuilt(_overview(str(folder), stamp)), key="crowd_overview")
pairs = pd.DataFrame(summary["per_pair"])
labels = {int(p["pair"]): f"pair {p['pair']}: {p['fighters'][0]} ({p['styles'][0]}) vs "
                          f"{p['fighters'][1]} ({p['styles'][1]})" for p in summary["per_pair"]}
asked = st.query_params.get("pair")
options = list(labels)
index = options.index(int(asked)) if asked is not None and asked.isdigit() \
    and int(asked) in labels else 0
pair = st.selectbox("Pair in 3-D", options, index=index, format_func=labels.get,
                    key="crowd_pair_pick")
st.query_params["pair"] = str(pair)
st.plotly_chart(prebuilt(_pair(str(folder), int(pair), stamp)), key="crowd_pair_3d")
with st.expander("Pairs"):
    st.dataframe(pairs.drop(columns=["worker"], errors="ignore"), hide_index=True,
                 key="crowd_pairs")
