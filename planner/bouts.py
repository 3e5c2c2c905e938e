"""Bout files and the paper's experiments: the `bout`, `bouts` and `experiments` commands.

A bout folder holds ``bout.parquet`` (one row per action of each fighter), ``A.bvh`` and
``B.bvh`` (the stitched motion), ``summary.json`` and, if asked, ``bout.html`` (a standalone
plotly animation). Everything is written to a temporary file first and renamed.
"""

from __future__ import annotations

import dataclasses
import statistics
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.executor import map_jobs
from pipeline.io import atomic_writer, write_json, write_table
from pipeline.schemas import BOUT_SCHEMA, table_from_frame
from planner.bout import Bout, run_bout
from planner.export import export_bvh
from planner.library import ActionLibrary, load_library
from planner.styles import Rules, StyleError, load_rules, style


@dataclass(frozen=True)
class BoutSpec:
    bout_id: str
    a: str
    b: str
    seconds: float
    seed: int


def write_bout(bout: Bout, out: Path, raw: Path, curated: Path, blend_frames: int,
               html: bool = False, *, skeletons: Mapping[str, Mapping[str, str]] | None = None
               ) -> dict[str, Any]:
    """All of a bout's files in ``out``; returns its summary (``skeletons``: the joint maps
    of params.yaml, for source takes that name one)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    clips = export_bvh(bout, raw, curated, out, blend_frames, skeletons=skeletons)
    table = bout.table()
    src = {f: iter(clips[f]) for f in clips}
    rows = [next(src[f]) for f in table["fighter"]]
    table["source_take"] = [r[0] for r in rows]
    table["source_fighter"] = table["fighter"]
    table["source_segment"] = [r[1] for r in rows]
    write_table(table_from_frame(table, BOUT_SCHEMA), out / "bout.parquet")
    write_json(bout.summary, out / "summary.json")
    if html:
        from planner.animation import bout_html

        with atomic_writer(out / "bout.html") as fh:
            fh.write(bout_html(out))
    return bout.summary


# What a bout needs of each fighter, by category (defenses are optional: without them a
# fighter just never defends).
NEEDED = {"idle": "guard", "attack": "attacks", "reaction": "reactions"}
WHAT_TO_DO = "label some in the app (`make app`), then rebuild (`dvc repro` or `make run`)"


def unplayable(curated: Path) -> str | None:
    """Why no bout can be planned on the curated tables (None: bouts can be played).

    Captures nobody has labelled yet have only ``cluster_NN`` actions, so no fighter has a
    guard, attacks or reactions to plan with."""
    path = Path(curated) / "actions.parquet"
    if not path.exists():
        return None  # load_library names the missing table
    actions = pd.read_parquet(path, columns=["fighter", "label", "category"])
    lacking: dict[tuple[str, ...], list[str]] = {}
    for fighter in ("A", "B"):
        mine = actions[actions["fighter"] == fighter]
        have = set(mine["category"]) - {"idle"}
        if (mine["label"] == "guard").any():  # the planner starts and rests in 'guard' itself
            have.add("idle")
        gap = tuple(name for cat, name in NEEDED.items() if cat not in have)
        if gap:
            lacking.setdefault(gap, []).append(fighter)
    if not lacking:
        return None
    parts = []
    for gap, fighters in lacking.items():
        what = gap[0] if len(gap) == 1 else f"{', '.join(gap[:-1])} or {gap[-1]}"
        who = (f"fighter {fighters[0]} has" if len(fighters) == 1
               else f"fighters {' and '.join(fighters)} have")
        parts.append(f"{who} no labelled {what}")
    return f"{'; '.join(parts)} yet: {WHAT_TO_DO}"


def write_unplayed(out: Path, reason: str, raw: Path, html: bool = False) -> dict[str, Any]:
    """The explicit empty result of a bout that cannot be played: no rows in bout.parquet,
    A.bvh and B.bvh with the first take's rigs and no frames, the reason in summary.json
    (and bout.html)."""
    from pipeline.bvh import write_bvh
    from planner.export import load_source

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_table(BOUT_SCHEMA.empty_table(), out / "bout.parquet")
    first = min(p.parent.name for p in Path(raw).glob("*/take.yaml"))
    for fighter in ("A", "B"):
        rig = load_source(raw, first, fighter).motion
        write_bvh(dataclasses.replace(rig, frames=rig.frames[:0]), out / f"{fighter}.bvh")
    summary = {"played": False, "reason": reason}
    write_json(summary, out / "summary.json")
    if html:
        with atomic_writer(out / "bout.html") as fh:
            fh.write(_note_page("Bout not played", reason))
    return summary


def _note_page(title: str, text: str) -> str:
    from html import escape

    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{escape(title)}</title>"
            f"</head>\n<body><h1>{escape(title)}</h1>\n<p>{escape(text)}</p></body></html>\n")


@lru_cache(maxsize=4)
def _library(curated: str) -> ActionLibrary:
    return load_library(Path(curated))


def play(spec: BoutSpec, curated: Path, cfg: Mapping[str, Any], search: str = "alphabeta",
         engine: str = "compiled", progress: Callable[[float], None] | None = None) -> Bout:
    """Plan the bout ``spec`` on the curated tables with the planner section ``cfg``."""
    lib = _library(str(Path(curated).resolve()))
    rules: Rules = load_rules(cfg)
    return run_bout(lib, (style(cfg, spec.a), style(cfg, spec.b)), rules, spec.seconds,
                    spec.seed, search=search, bout_id=spec.bout_id, engine=engine,
                    progress=progress)


def bout_specs(params: Mapping[str, Any]) -> list[BoutSpec]:
    """The bouts listed under ``bouts.list`` in params.yaml."""
    cfg = params.get("bouts") or {}
    listed = cfg.get("list") or {}
    if not isinstance(listed, Mapping):
        raise StyleError("bouts.list must map bout ids to {a, b, seed}")
    out = []
    for bout_id, f in listed.items():
        try:
            out.append(BoutSpec(str(bout_id), str(f["a"]), str(f["b"]),
                                float(f.get("seconds", cfg["seconds"])), int(f["seed"])))
        except (KeyError, TypeError, ValueError) as exc:
            raise StyleError(f"bouts.list.{bout_id} needs a, b and seed "
                             f"({exc})") from None
    return out


def run_bouts(curated: Path, raw: Path, out: Path, params: Mapping[str, Any],
              progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Every bout of params.yaml into ``out/<bout_id>/``; a stale bout folder is removed."""
    cfg = params["planner"]
    blend = int(params["graph"]["blend_frames"])
    html = bool(params["bouts"]["html"])
    report = {}
    reason = unplayable(curated)
    for spec in bout_specs(params):
        if reason:
            report[spec.bout_id] = write_unplayed(Path(out) / spec.bout_id, reason, raw, html)
            continue
        bout = play(spec, curated, cfg)
        report[spec.bout_id] = write_bout(bout, Path(out) / spec.bout_id, raw, curated, blend,
                                          html, skeletons=params.get("skeletons"))
        if progress:
            progress(spec.bout_id)
    return report


# -- the paper's experiments

def _one(job: tuple[BoutSpec, str, dict[str, Any], tuple[str, str], str]) -> dict[str, Any]:
    spec, curated, cfg, styles, engine = job
    s = play(spec, Path(curated), cfg, engine=engine).summary
    # Per style, not per side: sides alternate between bouts so neither performer is favoured.
    first = "A" if spec.a == styles[0] else "B"
    second = "B" if first == "A" else "A"
    return {"seed": spec.seed, "sides": {styles[0]: first, styles[1]: second},
            "hits": [s["hits"][first], s["hits"][second]],
            "defenses": [s["defenses"][first], s["defenses"][second]],
            "attacks": [s["attacks"][first], s["attacks"][second]],
            "mean_distance_m": s["mean_distance_m"], "nodes": s["nodes"],
            "decisions": s["decisions"]}  # no timings: the same inputs give the same bytes


def run_experiments(curated: Path, params: Mapping[str, Any], jobs: int = 1,
                    progress: Callable[[str], None] | None = None,
                    engine: str = "compiled") -> dict[str, Any]:
    """``experiments.bouts`` seeded bouts per matchup (sides alternating) and the paper's
    four claims checked against them."""
    cfg = params["planner"]
    ex = params["experiments"]
    n, seconds, seed0 = int(ex["bouts"]), float(ex["seconds"]), int(ex["seed"])
    matchups = {str(k): (str(v[0]), str(v[1])) for k, v in ex["matchups"].items()}
    for a, b in matchups.values():
        style(cfg, a), style(cfg, b)  # unknown styles fail before any bout is played
    jobs_list, names = [], []
    for name, (a, b) in matchups.items():
        for k in range(n):
            sa, sb = (a, b) if k % 2 == 0 else (b, a)
            spec = BoutSpec(f"{name}_{k:02d}", sa, sb, seconds, seed0 + k)
            jobs_list.append((spec, str(Path(curated).resolve()), dict(cfg), (a, b), engine))
            names.append(spec.bout_id)
    results = map_jobs(_one, jobs_list, jobs=jobs, names=names, progress=progress)
    per: dict[str, Any] = {}
    for (spec, _, _, styles, _), r in zip(jobs_list, results, strict=True):
        name = spec.bout_id.rsplit("_", 1)[0]
        per.setdefault(name, {"styles": list(styles), "bouts": []})["bouts"].append(r)
    table = {name: _aggregate(m) for name, m in per.items()}
    return {"bouts_per_matchup": n, "seconds": seconds, "matchups": table,
            "claims": _claims(table)}


def unplayed_experiments(reason: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """The explicit empty report of experiments that cannot be played, and why."""
    ex = params.get("experiments") or {}
    return {"played": False, "reason": reason, "bouts_per_matchup": int(ex.get("bouts", 20)),
            "seconds": float(ex.get("seconds", 30)), "matchups": {}, "claims": {}}


def _aggregate(m: dict[str, Any]) -> dict[str, Any]:
    bouts = m["bouts"]
    h = np.array([b["hits"] for b in bouts], dtype=float)
    d = np.array([b["defenses"] for b in bouts], dtype=float)
    first, second = m["styles"]
    return {
        "styles": m["styles"], "bouts": len(bouts),
        "hits_mean": [round(float(x), 3) for x in h.mean(axis=0)],
        "defenses_mean": [round(float(x), 3) for x in d.mean(axis=0)],
        "hits_per_bout": round(float(h.sum(axis=1).mean()), 3),
        "defenses_per_bout": round(float(d.sum(axis=1).mean()), 3),
        "first_outhits_share": round(float(np.mean(h[:, 0] > h[:, 1])), 3),
        "mean_distance_m": round(statistics.mean(b["mean_distance_m"] for b in bouts), 4),
        "nodes_per_bout": round(statistics.mean(b["nodes"] for b in bouts)),
        "label": f"{first} vs {second}",
        "per_bout": bouts,
    }


def _claims(t: dict[str, Any]) -> dict[str, Any]:
    """The paper's four findings as checks over the matchup table (None: matchup missing)."""
    out: dict[str, Any] = {}
    ss, ls, ll = t.get("short_vs_short"), t.get("long_vs_short"), t.get("long_vs_long")
    oi, ii = t.get("outboxer_vs_infighter"), t.get("infighter_vs_infighter")
    if ss:
        out["1_short_fighters_trade_hits"] = {
            "hits_per_bout": ss["hits_per_bout"], "defenses_per_bout": ss["defenses_per_bout"],
            "holds": ss["hits_per_bout"] > 2 * ss["defenses_per_bout"]}
    if ls:
        out["2_long_outhits_short"] = {"share": ls["first_outhits_share"], "goal": 0.8,
                                       "holds": ls["first_outhits_share"] >= 0.8}
    if ss and ll:
        out["3_long_pair_defends_more_hits_less"] = {
            "long_defenses": ll["defenses_per_bout"], "short_defenses": ss["defenses_per_bout"],
            "long_hits": ll["hits_per_bout"], "short_hits": ss["hits_per_bout"],
            "holds": ll["defenses_per_bout"] > ss["defenses_per_bout"]
            and ll["hits_per_bout"] < ss["hits_per_bout"]}
    if oi and ii:
        out["4_outboxer_keeps_distance_and_lands"] = {
            "outboxer_distance_m": oi["mean_distance_m"],
            "infighters_distance_m": ii["mean_distance_m"],
            "outboxer_hits_mean": oi["hits_mean"][0],
            "holds": oi["mean_distance_m"] > ii["mean_distance_m"] and oi["hits_mean"][0] > 0}
    return out


def write_experiments(report: dict[str, Any], out: Path) -> None:
    """experiments.json and experiments.html (hits, defenses and distance per matchup)."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    write_json(report, Path(out) / "experiments.json")
    if report.get("played") is False:
        with atomic_writer(Path(out) / "experiments.html") as fh:
            fh.write(_note_page("Experiments not played", report["reason"]))
        return
    rows = list(report["matchups"].values())
    labels = [r["label"] for r in rows]
    # The template is given at construction: set later, its bytes depend on plotly's default,
    # which importing Streamlit changes.
    fig = make_subplots(rows=1, cols=3, subplot_titles=("hits per fighter", "defenses per fighter",
                                                        "mean distance (m)"),
                        figure=go.Figure(layout={"template": "plotly"}))
    for k, name in enumerate(("first", "second")):
        fig.add_bar(x=labels, y=[r["hits_mean"][k] for r in rows], name=f"{name} style hits",
                    row=1, col=1)
        fig.add_bar(x=labels, y=[r["defenses_mean"][k] for r in rows],
                    name=f"{name} style defenses", row=1, col=2)
    fig.add_bar(x=labels, y=[r["mean_distance_m"] for r in rows], name="distance", row=1, col=3)
    fig.update_layout(barmode="group", title=f"{report['bouts_per_matchup']} bouts of "
                      f"{report['seconds']:g} s per matchup (sides alternate)", height=450)
    with atomic_writer(Path(out) / "experiments.html") as fh:
        fh.write(fig.to_html(include_plotlyjs=True, full_html=True, div_id="experiments"))


def experiments_frame(report: dict[str, Any]) -> pd.DataFrame:
    """One row per matchup, for printing."""
    return pd.DataFrame([{k: v for k, v in r.items() if k != "per_bout"}
                         for r in report["matchups"].values()])
