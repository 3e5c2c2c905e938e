"""A crowd scene's files: plan every pair through the executor, then write them all here.

``crowd.parquet`` (every action of every fighter in arena coordinates), ``fighters/<id>.bvh``
(each fighter's motion in arena coordinates: open them together in Blender),
``summary.json`` (counts, areas, planning and per-worker seconds) and ``crowd.html`` (the
arena from above over time and one pair in 3-D). Every file is written to a temporary file
and renamed; all but summary.json (which holds wall-clock seconds) are the same bytes for
the same inputs on any backend and any number of workers.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.bvh import write_bvh
from pipeline.executor import map_jobs
from pipeline.io import atomic_writer, remove_temporaries, write_json, write_table
from pipeline.repro import quantised
from pipeline.schemas import CROWD_SCHEMA, table_from_frame
from planner.crowd import CrowdError, CrowdSpec, Layout, PairJob, PairResult, lay_out, plan_pair

SIDES = ("A", "B")


@dataclass
class CrowdRun:
    layout: Layout
    results: list[PairResult]
    wall_s: float


def fighter_id(k: int) -> str:
    return f"f{k:03d}"


def run_crowd(spec: CrowdSpec, curated: Path, raw: Path, params: Mapping[str, Any],
              progress: Callable[[str], None] | None = None) -> CrowdRun:
    """Lay the crowd out and plan every pair's bout (on the executor in effect)."""
    layout = lay_out(spec)
    jobs = [PairJob(p, spec.seconds, spec.area_m, str(Path(curated).resolve()),
                    str(Path(raw).resolve()), dict(params["planner"]),
                    float(params["graph"]["blend_s"]), params.get("skeletons"),
                    (params.get("export") or {}).get("feet"))
            for p in layout.pairs]
    t0 = time.perf_counter()
    results = map_jobs(plan_pair, jobs, names=[f"pair {p.pair}" for p in layout.pairs],
                       progress=progress)
    return CrowdRun(layout, results, time.perf_counter() - t0)  # type: ignore[arg-type]


def crowd_table(run: CrowdRun) -> pd.DataFrame:
    """Every fighter's actions (the columns of CROWD_SCHEMA), by fighter then step."""
    parts = []
    for r in run.results:
        p = r.pair
        t = r.steps.copy()
        side = t["fighter"].map({"A": 0, "B": 1})
        t["performer"] = t["fighter"]
        t["fighter"] = [fighter_id(p.fighters[k]) for k in side]
        t["opponent"] = [fighter_id(p.fighters[1 - k]) for k in side]
        t["style"] = [p.styles[k] for k in side]
        t["pair"] = p.pair
        parts.append(t)
    table = pd.concat(parts, ignore_index=True).sort_values(["fighter", "step"], kind="stable")
    return table.reset_index(drop=True)


def min_distance_between_pairs(run: CrowdRun) -> float:
    """The closest any two fighters of different pairs came (root to root, metres)."""
    if len(run.results) < 2:
        return math.inf
    roots = np.concatenate([r.roots for r in run.results])  # (N, F, 2)
    pair = np.repeat(np.arange(len(run.results)), 2)
    other = pair[:, None] != pair[None, :]
    best = math.inf
    for k in range(0, roots.shape[1], 240):  # frames in blocks: N x N x block stays small
        block = roots[:, k:k + 240]
        d = np.hypot(*(block[:, None] - block[None, :]).transpose(3, 0, 1, 2))
        best = min(best, float(d[other].min()))
    return best


def write_crowd(run: CrowdRun, out: Path, show_pair: int, *, clearance_m: float,
                extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """All of the crowd's files in ``out``; returns the summary. Fighter files of an earlier,
    larger crowd are removed."""
    out = Path(out)
    if not 0 <= show_pair < len(run.results):
        raise CrowdError(f"--show: expected a pair number 0-{len(run.results) - 1}, "
                         f"found {show_pair}")
    table = crowd_table(run)
    closest = min_distance_between_pairs(run)
    if closest < clearance_m - 1e-6:  # the areas' layout makes this impossible: a bug
        raise AssertionError(f"pairs came {closest:.2f} m close, under {clearance_m} m")
    write_table(quantised(table_from_frame(table, CROWD_SCHEMA)), out / "crowd.parquet")
    fighters_dir = out / "fighters"
    fighters_dir.mkdir(parents=True, exist_ok=True)
    ids = set()
    for r in run.results:
        for k, side in enumerate(SIDES):
            fid = fighter_id(r.pair.fighters[k])
            ids.add(f"{fid}.bvh")
            write_bvh(r.motions[side], fighters_dir / f"{fid}.bvh")
    for stale in fighters_dir.glob("*.bvh"):
        if stale.name not in ids:
            stale.unlink()
    remove_temporaries(fighters_dir)  # of an earlier run that was killed
    remove_temporaries(out)
    summary = crowd_summary(run, closest)
    summary.update(extra or {})
    write_json(summary, out / "summary.json")  # first: the page reads its layout
    with atomic_writer(out / "crowd.html") as fh:
        fh.write(crowd_html(out, show_pair))
    return summary


def write_unplayed_crowd(out: Path, reason: str) -> dict[str, Any]:
    """The explicit empty result of a crowd the tables cannot plan (unlabelled captures): no
    rows, no fighters, the reason in summary.json and crowd.html."""
    from html import escape

    out = Path(out)
    write_table(CROWD_SCHEMA.empty_table(), out / "crowd.parquet")
    fighters_dir = out / "fighters"
    fighters_dir.mkdir(parents=True, exist_ok=True)
    for stale in fighters_dir.glob("*.bvh"):
        stale.unlink()
    summary = {"played": False, "reason": reason}
    write_json(summary, out / "summary.json")
    with atomic_writer(out / "crowd.html") as fh:
        fh.write(f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>Crowd not "
                 f"planned</title></head>\n<body><h1>Crowd not planned</h1>\n<p>{escape(reason)}"
                 f"</p></body></html>\n")
    return summary


def crowd_summary(run: CrowdRun, closest: float) -> dict[str, Any]:
    spec = run.layout.spec
    workers: dict[str, dict[str, float]] = {}
    for r in run.results:
        w = workers.setdefault(r.worker, {"seconds": 0.0, "pairs": 0, "peak_mb": 0.0})
        w["seconds"] = round(w["seconds"] + r.seconds, 3)
        w["pairs"] += 1
        w["peak_mb"] = round(max(w["peak_mb"], r.peak_mb), 1)
    pairs = []
    for r in run.results:
        p = r.pair
        pairs.append({"pair": p.pair, "fighters": [fighter_id(k) for k in p.fighters],
                      "styles": list(p.styles), "area_centre_m": [round(c, 3) for c in p.centre],
                      "heading_deg": round(math.degrees(p.theta), 3), "seed": r.seed,
                      "attempts": r.attempts, "hits": [r.summary["hits"][s] for s in SIDES],
                      "defenses": [r.summary["defenses"][s] for s in SIDES],
                      "nodes": r.summary["nodes"], "worker": r.worker,
                      "seconds": round(r.seconds, 3)})
    planning = sum(r.seconds for r in run.results)
    search = sum(r.summary["search_s"] for r in run.results)
    frames = 30.0 * spec.seconds * spec.fighters  # boxer-frames at the planner's 30 Hz
    return {
        "fighters": spec.fighters, "pairs": len(run.results), "seconds": spec.seconds,
        "seed": spec.seed, "arena_m": list(spec.arena), "styles": dict(spec.mix),
        "clearance_m": spec.clearance_m, "area_m": spec.area_m,
        "closest_between_pairs_m": round(closest, 3),
        "hits": sum(sum(p["hits"]) for p in pairs),
        "defenses": sum(sum(p["defenses"]) for p in pairs),
        "replanned_pairs": sum(1 for r in run.results if r.attempts > 1),
        "planning_s": round(planning, 3), "wall_s": round(run.wall_s, 3),
        # Per boxer-frame at 30 Hz (Lee and Lee 2004: 0.3 ms): the search alone, and the whole
        # job (search, stitching the motion, placing it).
        "search_ms_per_boxer_frame": round(1000 * search / frames, 4),
        "job_ms_per_boxer_frame": round(1000 * planning / frames, 4),
        "search_s": round(search, 3),
        "per_worker": workers, "per_pair": pairs,
    }


# -- crowd.html

STYLE_COLOURS = ("#c62828", "#1565c0", "#2e7d32", "#ef6c00", "#6a1b9a", "#00838f", "#5d4037")


def _ground_tracks(folder: Path, fighters: list[str], hz: float) -> tuple[np.ndarray, ...]:
    """Times (T,) and every fighter's root x, z (N, T) at ``hz``, from its BVH file."""
    from pipeline.bvh import read_bvh
    from planner.crowd import _root_ground

    xs, zs, t = [], [], np.zeros(0)
    for fid in fighters:
        m = read_bvh(Path(folder) / "fighters" / f"{fid}.bvh")
        step = max(1, int(round(1.0 / (hz * m.frame_time))))
        g = _root_ground(m)[::step]
        t = np.arange(len(g)) * step * m.frame_time
        xs.append(g[:, 0])
        zs.append(g[:, 1])
    n = min(len(x) for x in xs)
    return t[:n], np.array([x[:n] for x in xs]), np.array([z[:n] for z in zs])


def overview_figure(folder: Path, hz: float = 5.0) -> dict:
    """The arena from above (a plotly dict): every fighter at ``hz`` over the scene, read
    back from its BVH file, the pairs' areas drawn, play, pause and a slider."""
    folder = Path(folder)
    summary = json.loads((folder / "summary.json").read_text())
    table = pd.read_parquet(folder / "crowd.parquet", columns=["fighter", "pair", "style"])
    who = table.drop_duplicates("fighter").sort_values("fighter")
    styles = list(summary["styles"])
    colour = {s: STYLE_COLOURS[k % len(STYLE_COLOURS)] for k, s in enumerate(styles)}
    t, x, z = _ground_tracks(folder, who["fighter"].tolist(), hz)
    texts = [f"{f} ({s}, pair {p})" for f, s, p in zip(who["fighter"], who["style"], who["pair"],
                                                      strict=True)]
    cols = [colour[s] for s in who["style"]]

    def points(i: int) -> dict:
        return {"type": "scatter", "mode": "markers", "x": np.round(x[:, i], 3).tolist(),
                "y": np.round(z[:, i], 3).tolist(), "text": texts, "hoverinfo": "text",
                "marker": {"color": cols, "size": 9}, "showlegend": False}

    w, d = summary["arena_m"]
    h = summary["area_m"] / 2
    shapes = [{"type": "rect", "x0": 0, "y0": 0, "x1": w, "y1": d, "line": {"color": "#444"}}]
    for p in summary["per_pair"]:
        cx, cz = p["area_centre_m"]
        shapes.append({"type": "circle", "x0": cx - h, "x1": cx + h, "y0": cz - h, "y1": cz + h,
                       "line": {"color": "#bbb", "dash": "dot"}})
    legend = [{"type": "scatter", "mode": "markers", "x": [None], "y": [None], "name": s,
               "marker": {"color": colour[s], "size": 9}} for s in styles]
    frames = [{"name": f"{t[i]:.1f}", "data": [points(i)], "traces": [0]} for i in range(len(t))]
    return {"data": [points(0)] + legend, "frames": frames, "layout": {
        "title": {"text": f"{summary['fighters']} fighters, {summary['pairs']} pairs, "
                          f"{summary['seconds']:g} s (seed {summary['seed']}): the arena "
                          f"from above"},
        "xaxis": {"range": [-0.5, w + 0.5], "title": "x (m)"},
        "yaxis": {"range": [-0.5, d + 0.5], "title": "z (m)", "scaleanchor": "x"},
        "shapes": shapes, "height": 700, "template": "plotly_white", "uirevision": "crowd",
        "updatemenus": [{"type": "buttons", "x": 0.0, "y": -0.08, "xanchor": "left",
                         "direction": "left", "buttons": [
            {"label": "play", "method": "animate",
             "args": [None, {"frame": {"duration": 1000 / hz, "redraw": False},
                             "fromcurrent": True}]},
            {"label": "pause", "method": "animate",
             "args": [[None], {"mode": "immediate", "frame": {"duration": 0}}]}]}],
        "sliders": [{"x": 0.12, "len": 0.88, "y": -0.05, "currentvalue": {"prefix": "t = "},
                     "steps": [{"method": "animate", "label": f["name"],
                                "args": [[f["name"]], {"mode": "immediate",
                                                       "frame": {"duration": 0}}]}
                               for f in frames]}]}}


def pair_view(folder: Path, pair: int, fps: float = 10.0) -> dict:
    """One pair in 3-D (a plotly dict), read back from its fighters' BVH files."""
    from planner.animation import bvh_positions, pair_figure

    folder = Path(folder)
    table = pd.read_parquet(folder / "crowd.parquet")
    mine = table[table["pair"] == pair].copy()
    if mine.empty:
        raise CrowdError(f"{folder}: no pair {pair} in crowd.parquet")
    ids = {perf: g["fighter"].iloc[0] for perf, g in mine.groupby("performer")}
    style = {perf: g["style"].iloc[0] for perf, g in mine.groupby("performer")}
    data = {side: bvh_positions(folder / "fighters" / f"{ids[side]}.bvh") for side in SIDES}
    mine["fighter"] = mine["performer"]
    title = (f"pair {pair}: {ids['A']} ({style['A']}, red) vs {ids['B']} ({style['B']}, blue)")
    return pair_figure(data, mine, title, fps)


def crowd_html(folder: Path, show_pair: int) -> str:
    """``crowd.html``: the overview above the chosen pair's 3-D view; standalone, fixed div
    ids, so the same crowd gives the same bytes."""
    import plotly.graph_objects as go

    top = go.Figure(overview_figure(folder)).to_html(include_plotlyjs=True, full_html=False,
                                                     div_id="crowd", auto_play=False)
    pair = go.Figure(pair_view(folder, show_pair)).to_html(
        include_plotlyjs=False, full_html=False, div_id="crowd_pair", auto_play=False)
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>Ringside crowd</title>"
            "</head><body>" + top + f"<p>Pair {show_pair} in 3-D (performer A's captures in "
            "red, B's in blue)</p>" + pair + "</body></html>")
