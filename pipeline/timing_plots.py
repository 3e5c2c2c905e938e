"""Plots of defense timing for analysts: the app's Timing view and ``plots/delays.html``.

Every histogram shares one bin width and one x range (the 1st-99th percentile of all
answered delays, so a few outliers cannot squash the rest; how many fall outside is said),
defenses have a palette of their own (not the action categories' colours), and attacks
nobody answered are shown beside those answered.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

# Defenses get their own qualitative palette (plotly's "Dark2" then "Set2"), stable by name.
_PALETTE = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d",
            "#666666", "#66c2a5", "#fc8d62", "#8da0cb", "#e78ac3")
OUTCOME_COLOURS = {"avoided": "#2e7d32", "hit": "#c62828"}
TITLE = "Defense delay after attack start (s)"


def defense_colours(defenses: Sequence[str]) -> dict[str, str]:
    return {d: _PALETTE[i % len(_PALETTE)] for i, d in enumerate(sorted(set(defenses)))}


def delay_bins(delays: np.ndarray, bin_s: float) -> np.ndarray:
    """Bin edges every ``bin_s`` over the 1st-99th percentile of ``delays`` (padded a bin)."""
    if delays.size == 0:
        return np.array([0.0, bin_s])
    lo, hi = np.quantile(delays, [0.01, 0.99])
    lo = np.floor(lo / bin_s) * bin_s - bin_s
    hi = np.ceil(hi / bin_s) * bin_s + bin_s
    return np.round(np.arange(lo, hi + bin_s / 2, bin_s), 6)


def _counts(delays: np.ndarray, edges: np.ndarray) -> np.ndarray:
    return np.histogram(delays, bins=edges)[0]


def _plain() -> Any:
    """A figure with its template set at construction (set later, the bytes would depend on
    plotly's default template, which importing Streamlit changes)."""
    import plotly.graph_objects as go

    return go.Figure(layout={"template": "plotly_white"})


def timing_figures(responses: pd.DataFrame, table: pd.DataFrame, bin_s: float) -> list[Any]:
    """Three plotly figures: delays per attack stacked by defense; hit against avoided by delay
    for each defense; answered against unanswered attacks."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    answered = responses.dropna(subset=["delay_s", "defense_label"])
    delays = answered["delay_s"].to_numpy(dtype=float)
    edges = delay_bins(delays, bin_s)
    centres = (edges[:-1] + edges[1:]) / 2
    outside = int(((delays < edges[0]) | (delays > edges[-1])).sum())
    x_range = [float(edges[0]), float(edges[-1])]
    note = f" · {outside} delays outside {x_range[0]:.2f}-{x_range[1]:.2f} s not shown" \
        if outside else ""
    colours = defense_colours(answered["defense_label"].unique())

    attacks = sorted(answered["attack_label"].unique())
    cols = 3
    n_rows = max(1, -(-len(attacks) // cols))
    titles = []
    for a in attacks:
        t = table[(table["attack_label"] == a) & (table["defense_label"] != "none")]
        titles.append(f"{a}<br><sup>" + ", ".join(
            f"{d} {s:.0%} ok" for d, s in zip(t["defense_label"], t["success_rate"], strict=True))
            + "</sup>")
    by_attack = make_subplots(rows=n_rows, cols=cols, subplot_titles=titles or ["no defenses"],
                              shared_xaxes="all", vertical_spacing=0.5 / max(n_rows, 1) / 2,
                              figure=_plain())
    shown: set[str] = set()
    for k, a in enumerate(attacks):
        sub = answered[answered["attack_label"] == a]
        for d in sorted(sub["defense_label"].unique()):
            counts = _counts(sub.loc[sub["defense_label"] == d, "delay_s"].to_numpy(float), edges)
            by_attack.add_trace(go.Bar(x=centres, y=counts, width=bin_s, name=d, legendgroup=d,
                                       showlegend=d not in shown, marker_color=colours[d]),
                                row=k // cols + 1, col=k % cols + 1)
            shown.add(d)
    by_attack.update_xaxes(range=x_range)
    by_attack.update_layout(barmode="stack", height=max(320, 260 * n_rows),
                            title=TITLE + note, bargap=0,
                            legend_title_text="defense")

    defenses = sorted(answered["defense_label"].unique())
    d_rows = max(1, -(-len(defenses) // cols))
    by_defense = make_subplots(rows=d_rows, cols=cols, subplot_titles=defenses or ["no defenses"],
                               shared_xaxes="all", figure=_plain())
    for k, d in enumerate(defenses):
        sub = answered[answered["defense_label"] == d]
        for outcome in ("avoided", "hit"):
            counts = _counts(sub.loc[sub["outcome"] == outcome, "delay_s"].to_numpy(float), edges)
            by_defense.add_trace(go.Bar(x=centres, y=counts, width=bin_s, name=outcome,
                                        legendgroup=outcome, showlegend=k == 0,
                                        marker_color=OUTCOME_COLOURS[outcome]),
                                 row=k // cols + 1, col=k % cols + 1)
    by_defense.update_xaxes(range=x_range)
    by_defense.update_layout(barmode="stack", height=max(320, 240 * d_rows), bargap=0,
                             title="Hit or avoided, by delay, for each defense (s)" + note)

    per_attack = responses.assign(answered=responses["defense_label"].notna())
    counts = per_attack.groupby(["attack_label", "answered"]).size().unstack(fill_value=0)
    counts = counts.reindex(columns=[True, False], fill_value=0).sort_index()
    unanswered = go.Figure(layout={"template": "plotly_white"}, data=[
        go.Bar(y=counts.index, x=counts[True], name="answered", orientation="h",
               marker_color="#5c6bc0"),
        go.Bar(y=counts.index, x=counts[False], name="nobody answered", orientation="h",
               marker_color="#bdbdbd")])
    unanswered.update_layout(barmode="stack", title="Attacks answered and unanswered",
                             height=120 + 28 * max(len(counts), 1),
                             xaxis_title="attacks")
    return [by_attack, by_defense, unanswered]


def timing_html(responses: pd.DataFrame, table: pd.DataFrame, bin_s: float) -> str:
    """The figures as one standalone HTML page (plotly.js inlined once, fixed div ids, so the
    same responses give the same bytes)."""
    figures = timing_figures(responses, table, bin_s)
    parts = [fig.to_html(include_plotlyjs=i == 0, full_html=False, div_id=f"timing_{i}")
             for i, fig in enumerate(figures)]
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>Ringside: defense timing"
            "</title></head><body>" + "".join(parts) + "</body></html>")
