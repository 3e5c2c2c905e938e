"""For analysts: the offense/defense table (every row, sortable, human units), delay histograms
with one bin width and x range, hit against avoided by delay, and unanswered attacks."""

from __future__ import annotations

import pandas as pd
import streamlit as st

from annotate_app.data import DataRoot
from pipeline.interactions import offense_defense
from pipeline.timing_plots import timing_figures

COLUMNS = {"attack_label": "attack", "defense_label": "answer", "count": "times",
           "share": "share", "success_rate": "avoided", "delay_p10_s": "delay p10",
           "delay_median_s": "delay median", "delay_p90_s": "delay p90"}
SECONDS = ["delay p10", "delay median", "delay p90"]
PERCENT = ["share", "avoided"]


def best_timing(row: pd.Series) -> str:
    if pd.isna(row["best_delay_from_s"]):
        return "too few answers to tell"
    return (f"{row['best_delay_from_s']:.2f}-{row['best_delay_to_s']:.2f} s "
            f"({row['best_delay_success_rate']:.0%} avoided)")


data = DataRoot.from_env()
st.title("Timing")
responses = data.table("responses")
if responses.empty:
    st.info("No responses yet: run `make run` (or Rebuild).")
    st.stop()
cfg = data.config().interactions
takes = ["all"] + sorted(responses["take_id"].unique())
c1, c2 = st.columns(2)
take = c1.selectbox("Take", takes, key="timing_take")
fighter = c2.selectbox("Defending fighter", ["both", "A", "B"], key="timing_fighter")
r = responses
if take != "all":
    r = r[r["take_id"] == data.check_take(take)]
if fighter != "both":
    r = r[r["defender"] == fighter]
table = offense_defense(r, cfg)
# Answered and unanswered attacks apart: no empty delay cells, every number sortable.
answered = table[table["defense_label"] != "none"]
shown = answered.rename(columns=COLUMNS)[list(COLUMNS.values())]
shown["best timing"] = answered.apply(best_timing, axis=1) if len(answered) else []
styled = shown.style.format({c: "{:.2f} s" for c in SECONDS} | {c: "{:.0%}" for c in PERCENT})
st.caption(f"{len(r)} attacks, {int(r['defense_label'].notna().sum())} answered · click a column "
           f"header to sort · 'avoided': the share of these answers after which the attack did "
           f"not land · 'best timing': the delay bin that worked best")
st.dataframe(styled, hide_index=True, key="od_table", width="stretch",
             height=min(38 + 35 * len(shown), 1400))
nobody = table[table["defense_label"] == "none"].rename(columns=COLUMNS)
nobody = nobody.assign(landed=1.0 - nobody["avoided"])[["attack", "times", "share", "landed"]]
st.caption("Attacks nobody answered")
st.dataframe(nobody.style.format({"share": "{:.0%}", "landed": "{:.0%}"}), hide_index=True,
             key="unanswered_table", width="stretch", height=min(38 + 35 * len(nobody), 800))
st.download_button("Download as CSV", table.to_csv(index=False), "offense_defense.csv",
                   "text/csv", key="download")
for i, fig in enumerate(timing_figures(r, table, cfg.plot_bin_s)):
    st.plotly_chart(fig, key=f"timing_{i}")
