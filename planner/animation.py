"""A bout as a plotly 3-D animation: both stick figures, the current actions, a time slider.

Read back from the bout folder's own files (A.bvh, B.bvh, bout.parquet), so what it shows is
what an animator gets.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from pipeline.bvh import read_bvh
from pipeline.skeleton import auto_joint_map, scale_of_stature
from pipeline.stick_figure import (
    FIGHTER_COLOURS,
    bar_text,
    bones_from_parents,
    fighter_traces,
    floor_traces,
    scene_layout,
)


def bvh_positions(path: Path) -> tuple[np.ndarray, np.ndarray, float, int]:
    """(parents, positions (F, J, 3) in metres, frame time, head joint index) of a BVH file."""
    m = read_bvh(path)
    pos = m.positions()
    stature = float(np.median(pos[:, :, 1].max(axis=1) - pos[:, :, 1].min(axis=1)))
    scale = scale_of_stature(stature)
    head = auto_joint_map(m.joint_names).get("head")
    # No joint called head: the topmost joint of the first frame stands for it.
    index = m.joint_names.index(head) if head else int(np.argmax(pos[0, :, 1]))
    return m.parents, pos * scale, m.frame_time, index


def bout_positions(folder: Path) -> dict[str, tuple[np.ndarray, np.ndarray, float, int]]:
    """fighter -> (parents, positions (F, J, 3) in metres, frame time, head joint index)."""
    return {f: bvh_positions(Path(folder) / f"{f}.bvh") for f in ("A", "B")}


def bout_figure(folder: Path, fps: float = 15.0) -> dict:
    """The animation of the bout in ``folder`` at ``fps`` frames per second (a plotly dict):
    side-on to the mean line between the fighters, fixed axes, a floor, play, pause, slider."""
    table = pd.read_parquet(Path(folder) / "bout.parquet")
    return pair_figure(bout_positions(folder), table, f"bout {table['bout_id'].iloc[0]}", fps)


def pair_figure(data: dict[str, tuple[np.ndarray, np.ndarray, float, int]],
                table: pd.DataFrame, title: str, fps: float = 15.0) -> dict:
    """Two fighters ``data`` ("A", "B": see :func:`bout_positions`) with their actions
    (``table``: fighter, label, start_t, end_t) as a 3-D animation (a plotly dict)."""
    dt = data["A"][2]
    n = min(len(data["A"][1]), len(data["B"][1]))
    step = max(1, int(round(1.0 / (fps * dt))))
    idx = np.arange(0, n, step)
    rigs = {f: (bones_from_parents(parents), head) for f, (parents, _, _, head) in data.items()}
    roots = {f: data[f][1][idx, 0] for f in data}
    allpos = np.concatenate([data[f][1][idx] for f in data])
    lo, hi = allpos.min(axis=(0, 1)), allpos.max(axis=(0, 1))
    half = float(max(hi[0] - lo[0], hi[2] - lo[2])) / 2 + 0.5
    scene = scene_layout(roots["A"], roots["B"], half_width_m=half)
    centre = ((lo + hi) / 2)[[0, 2]]
    scene["xaxis"]["range"] = [float(centre[0] - half), float(centre[0] + half)]
    scene["yaxis"]["range"] = [float(centre[1] - half), float(centre[1] + half)]
    floor = floor_traces(tuple(scene["xaxis"]["range"]), tuple(scene["yaxis"]["range"]))
    scene.pop("floor")

    def traces(k: int) -> list[dict]:
        out = []
        t = k * dt
        for f, (_, pos, _, _) in data.items():
            now = table[(table["fighter"] == f) & (table["start_t"] <= t) & (table["end_t"] > t)]
            label = now["label"].iloc[0] if len(now) else ""
            out += fighter_traces(pos[k], rigs[f][0], rigs[f][1], f, f"{f}: {label}")
        return out

    moving = list(range(len(floor), len(floor) + 4))
    frames = [{"name": f"{k * dt:.2f}", "data": traces(int(k)), "traces": moving} for k in idx]
    return {"data": floor + traces(0), "frames": frames, "layout": {
        "scene": scene, "height": 640, "uirevision": "bout", "template": "plotly_white",
        "title": {"text": title},
        "margin": {"l": 0, "r": 0, "t": 40, "b": 0},
        "legend": {"x": 0.01, "y": 0.95, "bgcolor": "rgba(255,255,255,0.7)"},
        "updatemenus": [{"type": "buttons", "x": 0.01, "y": 0.02, "xanchor": "left",
                         "yanchor": "bottom", "direction": "left", "buttons": [
            {"label": "play", "method": "animate",
             "args": [None, {"frame": {"duration": 1000 / fps, "redraw": True},
                             "fromcurrent": True}]},
            {"label": "pause", "method": "animate",
             "args": [[None], {"mode": "immediate", "frame": {"duration": 0}}]}]}],
        "sliders": [{"x": 0.15, "len": 0.85, "currentvalue": {"prefix": "t = "},
                     "tickcolor": "rgba(0,0,0,0)", "font": {"color": "rgba(0,0,0,0)"},
                     "steps": [{"method": "animate", "label": f["name"],
                                "args": [[f["name"]], {"mode": "immediate",
                                                       "frame": {"duration": 0,
                                                                 "redraw": True}}]}
                               for f in frames]}]}}


# Moves the timeline's playhead as the 3-D animation plays (both figures are in the page).
_PLAYHEAD_JS = """<script>
const bout = document.getElementById("bout"), tl = document.getElementById("bout_timeline");
bout.on("plotly_animatingframe", (e) => {
  const t = parseFloat(e.name);
  Plotly.relayout(tl, {"shapes[0].x0": t, "shapes[0].x1": t});
});
</script>"""


def bout_html(folder: Path) -> str:
    """``bout.html``: the 3-D animation above the action timeline, whose playhead follows it;
    standalone (plotly.js inlined), fixed div ids so the same bout gives the same bytes."""
    import plotly.graph_objects as go

    table = pd.read_parquet(Path(folder) / "bout.parquet")
    anim = go.Figure(bout_figure(folder)).to_html(include_plotlyjs=True, full_html=False,
                                                  div_id="bout", auto_play=False)
    tl = timeline_figure(table)
    tl.add_shape(type="line", x0=0, x1=0, y0=-0.5, y1=1.5, line=dict(color="black", width=2))
    timeline = tl.to_html(include_plotlyjs=False, full_html=False, div_id="bout_timeline")
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>Ringside bout</title>"
            "</head><body>" + anim + timeline + _PLAYHEAD_JS + "</body></html>")


def timeline_figure(table: pd.DataFrame) -> go.Figure:
    """Both fighters' actions as bars on a time axis, hits marked."""
    fig = go.Figure(layout={"template": "plotly"})  # at construction: see write_experiments
    for f in ("A", "B"):
        mine = table[table["fighter"] == f]
        dur = mine["end_t"] - mine["start_t"]
        fig.add_bar(y=[f] * len(mine), x=dur, base=mine["start_t"], orientation="h",
                    text=bar_text(mine["label"].tolist(), dur, 1300 / max(table["end_t"].max(), 1)),
                    textangle=0, textposition="inside", insidetextanchor="middle", name=f,
                    marker_color=[FIGHTER_COLOURS[f] if c == "attack" else "#999999"
                                  for c in mine["category"]],
                    hovertext=[f"{lb} {s:.2f}-{e:.2f} s" + (" (landed)" if h is True else "")
                               for lb, s, e, h in zip(mine["label"], mine["start_t"],
                                                      mine["end_t"], mine["hit_landed"],
                                                      strict=True)])
    fig.update_layout(barmode="overlay", height=220, xaxis_title="seconds", showlegend=False,
                      margin=dict(l=30, r=10, t=10, b=30))
    return fig
