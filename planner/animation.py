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
from pipeline.skeleton import UNIT_SCALE

COLOURS = {"A": "#d62728", "B": "#1f77b4"}


def _segments(parents: np.ndarray, pos: np.ndarray) -> tuple[list, list, list]:
    """Line coordinates of every bone at one frame (None between bones)."""
    xs, ys, zs = [], [], []
    for j, p in enumerate(parents):
        if p < 0:
            continue
        xs += [pos[p, 0], pos[j, 0], None]
        ys += [pos[p, 2], pos[j, 2], None]  # plotly's z is up: show the floor as x-y
        zs += [pos[p, 1], pos[j, 1], None]
    return xs, ys, zs


def bout_positions(folder: Path) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """fighter -> (parents, positions (F, J, 3) in metres, frame time)."""
    out = {}
    for f in ("A", "B"):
        m = read_bvh(Path(folder) / f"{f}.bvh")
        pos = m.positions()
        stature = float(np.median(pos[:, :, 1].max(axis=1) - pos[:, :, 1].min(axis=1)))
        # The file's units: the one that makes the performer a person's height.
        scale = next((v for v in UNIT_SCALE.values() if 1.0 <= stature * v <= 2.4), 1.0)
        out[f] = (m.parents, pos * scale, m.frame_time)
    return out


def bout_figure(folder: Path, fps: float = 15.0) -> go.Figure:
    """The animation of the bout in ``folder`` at ``fps`` frames per second."""
    data = bout_positions(folder)
    table = pd.read_parquet(Path(folder) / "bout.parquet")
    dt = data["A"][2]
    n = min(len(data["A"][1]), len(data["B"][1]))
    step = max(1, int(round(1.0 / (fps * dt))))
    idx = np.arange(0, n, step)
    allpos = np.concatenate([data[f][1][idx] for f in data])
    lo, hi = allpos.min(axis=(0, 1)), allpos.max(axis=(0, 1))

    def traces(k: int) -> list[go.Scatter3d]:
        out = []
        t = k * dt
        for f, (parents, pos, _) in data.items():
            xs, ys, zs = _segments(parents, pos[k])
            now = table[(table["fighter"] == f) & (table["start_t"] <= t) & (table["end_t"] > t)]
            label = now["label"].iloc[0] if len(now) else ""
            out.append(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines",
                                    line=dict(color=COLOURS[f], width=6), name=f"{f}: {label}"))
        return out

    frames = [go.Frame(data=traces(int(k)), name=f"{k * dt:.2f}") for k in idx]
    fig = go.Figure(data=traces(0), frames=frames)
    fig.update_layout(
        scene=dict(xaxis=dict(range=[lo[0] - 0.3, hi[0] + 0.3], title="x (m)"),
                   yaxis=dict(range=[lo[2] - 0.3, hi[2] + 0.3], title="z (m)"),
                   zaxis=dict(range=[0, hi[1] + 0.1], title="height (m)"),
                   aspectmode="data"),
        height=640, title=f"bout {table['bout_id'].iloc[0]}",
        updatemenus=[dict(type="buttons", buttons=[
            dict(label="play", method="animate",
                 args=[None, dict(frame=dict(duration=1000 / fps, redraw=True),
                                  fromcurrent=True)]),
            dict(label="pause", method="animate",
                 args=[[None], dict(mode="immediate", frame=dict(duration=0))])])],
        sliders=[dict(steps=[dict(method="animate", label=f.name,
                                  args=[[f.name], dict(mode="immediate",
                                                       frame=dict(duration=0, redraw=True))])
                             for f in frames], currentvalue=dict(prefix="t = "))])
    return fig


def timeline_figure(table: pd.DataFrame) -> go.Figure:
    """Both fighters' actions as bars on a time axis, hits marked."""
    fig = go.Figure()
    for f in ("A", "B"):
        mine = table[table["fighter"] == f]
        fig.add_bar(y=[f] * len(mine), x=mine["end_t"] - mine["start_t"], base=mine["start_t"],
                    orientation="h", text=mine["label"], name=f,
                    marker_color=[COLOURS[f] if c == "attack" else "#999999"
                                  for c in mine["category"]],
                    hovertext=[f"{lb} {s:.2f}-{e:.2f} s" + (" (landed)" if h is True else "")
                               for lb, s, e, h in zip(mine["label"], mine["start_t"],
                                                      mine["end_t"], mine["hit_landed"],
                                                      strict=True)])
    fig.update_layout(barmode="overlay", height=220, xaxis_title="seconds", showlegend=False,
                      margin=dict(l=30, r=10, t=10, b=30))
    return fig
