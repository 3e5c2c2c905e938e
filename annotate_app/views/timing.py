"""The offense/defense table and, per attack, defense delays stacked by defense."""

from __future__ import annotations

import streamlit as st

from annotate_app.data import DataRoot
from pipeline.interactions import delay_figure, offense_defense

data = DataRoot.from_env()
st.title("Timing")
responses = data.table("responses")
if responses.empty:
    st.info("No responses yet: run `make run` (or Rebuild).")
    st.stop()
takes = ["all"] + sorted(responses["take_id"].unique())
c1, c2 = st.columns(2)
take = c1.selectbox("Take", takes, key="timing_take")
fighter = c2.selectbox("Defending fighter", ["both", "A", "B"], key="timing_fighter")
r = responses
if take != "all":
    r = r[r["take_id"] == data.check_take(take)]
if fighter != "both":
    r = r[r["defender"] == fighter]
table = offense_defense(r, {})
st.dataframe(table, hide_index=True, key="od_table")
st.download_button("Download as CSV", table.to_csv(index=False), "offense_defense.csv",
                   "text/csv", key="download")
st.plotly_chart(delay_figure(r, table), key="delays")
