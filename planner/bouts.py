"""Bout files and the paper's experiments: the `bout`, `bouts` and `experiments` commands.

A bout folder holds ``bout.parquet`` (one row per action of each fighter), ``A.bvh`` and
``B.bvh`` (the stitched motion), ``summary.json`` and, if asked, ``bout.html`` (a standalone
plotly animation). Everything is written to a temporary file first and renamed.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import pandas as pd

from pipeline.executor import map_jobs
from pipeline.io import atomic_writer, write_json, write_table
from pipeline.schemas import BOUT_SCHEMA, table_from_frame
from planner.bout import Bout, run_bout
from planner.export import export_bvh, feet_report, pool_feet
from planner.library import ActionLibrary, load_library
from planner.styles import TIE_SIDES, Rules, StyleError, load_rules, style


@dataclass(frozen=True)
class BoutSpec:
    bout_id: str
    a: str
    b: str
    seconds: float
    seed: int
    performers: tuple[str, str] = ("A", "B")  # whose actions sides A and B play
    first_at_ties: str | None = None  # who decides first at a tie (None: the rules')


def write_bout(bout: Bout, out: Path, raw: Path, curated: Path, blend_s: float,
               html: bool = False, *, skeletons: Mapping[str, Mapping[str, str]] | None = None,
               feet: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """All of a bout's files in ``out``; returns its summary (``skeletons``: the joint maps
    of params.yaml, for source takes that name one; ``feet``: export.feet, foot locking)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    clips = export_bvh(bout, raw, curated, out, blend_s, skeletons=skeletons, feet=feet)
    table = bout.table()
    src = {f: iter(clips[f]) for f in clips}
    rows = [next(src[f]) for f in table["fighter"]]
    table["source_take"] = [r[0] for r in rows]
    table["source_fighter"] = table["fighter"].map(dict(zip("AB", bout.performers,
                                                              strict=True)))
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
    actions = pd.read_parquet(path)
    if "label_source" in actions:  # suggestions are for annotators to confirm, not to plan from
        actions = actions[actions["label_source"] != "suggested"]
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


def bout_rules(spec: BoutSpec, cfg: Mapping[str, Any]) -> Rules:
    """The planner section ``cfg``'s rules, with the bout's own order at ties if it has one."""
    rules: Rules = load_rules(cfg)
    if spec.first_at_ties is None:
        return rules
    if spec.first_at_ties not in TIE_SIDES:
        raise StyleError(f"bout {spec.bout_id}: first_at_ties must be one of "
                         f"{', '.join(TIE_SIDES)}, got {spec.first_at_ties!r}")
    return dataclasses.replace(rules, first_at_ties=spec.first_at_ties)


def play(spec: BoutSpec, curated: Path, cfg: Mapping[str, Any], search: str = "alphabeta",
         engine: str = "compiled", progress: Callable[[float], None] | None = None,
         library: ActionLibrary | None = None) -> Bout:
    """Plan the bout ``spec`` on the curated tables with the planner section ``cfg`` (or on
    ``library``, one already loaded from them)."""
    lib = library if library is not None else _library(str(Path(curated).resolve()))
    rules = bout_rules(spec, cfg)
    return run_bout(lib, (style(cfg, spec.a), style(cfg, spec.b)), rules, spec.seconds,
                    spec.seed, search=search, bout_id=spec.bout_id, engine=engine,
                    performers=spec.performers, progress=progress)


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
    blend = float(params["graph"]["blend_s"])
    html = bool(params["bouts"]["html"])
    report = {}
    reason = unplayable(curated)
    for spec in bout_specs(params):
        if reason:
            report[spec.bout_id] = write_unplayed(Path(out) / spec.bout_id, reason, raw, html)
            continue
        bout = play(spec, curated, cfg)
        report[spec.bout_id] = write_bout(bout, Path(out) / spec.bout_id, raw, curated, blend,
                                          html, skeletons=params.get("skeletons"),
                                          feet=params["export"]["feet"])
        if progress:
            progress(spec.bout_id)
    return report


# -- the paper's experiments

# (spec, curated dir, planner params, styles, engine, first style's side, feet: the source
# takes, blend frames and export.feet when the experiments report foot skating, else None)
Job = tuple[BoutSpec, str, dict[str, Any], tuple[str, str], str, str, tuple | None]


def _one(job: Job) -> dict[str, Any]:
    """One experiment bout's figures, per style slot (a pure function of the job)."""
    spec, curated, cfg, styles, engine, first, feet = job
    bout = play(spec, Path(curated), cfg, engine=engine)
    s = bout.summary
    # Per style slot, not per side: the first style is on A in even bouts, on B in odd ones,
    # so neither side (nor performer) is favoured, in same-style matchups too.
    second = "B" if first == "A" else "A"
    after = _hits_after_step(bout.table())
    return {"seed": spec.seed, "first_side": first, "performers": list(spec.performers),
            "first_at_ties": spec.first_at_ties,
            "hits": [s["hits"][first], s["hits"][second]],
            "defenses": [s["defenses"][first], s["defenses"][second]],
            "counters": [s["counters"][first], s["counters"][second]],
            "attacks": [s["attacks"][first], s["attacks"][second]],
            "hits_after_step": [after[first], after[second]],
            "mean_distance_m": s["mean_distance_m"], "nodes": s["nodes"],
            "decisions": s["decisions"],  # no timings: the same inputs give the same bytes
            **({"feet": feet_report(bout, Path(feet[0]), Path(curated), *feet[1:])}
               if feet else {})}


def _hits_after_step(table: pd.DataFrame) -> dict[str, int]:
    """Per fighter: landed strikes launched within STEP_IN_S after its own step forward ended."""
    from planner.verdicts import STEP_IN_S

    out = {}
    for f in ("A", "B"):
        mine = table[table["fighter"] == f]
        ends = mine.loc[mine["label"] == "step_forward", "end_t"].to_numpy()
        landed = mine.loc[mine["hit_landed"].fillna(False).astype(bool), "start_t"].to_numpy()
        out[f] = int(sum(bool(((t - ends >= -1e-9) & (t - ends <= STEP_IN_S)).any())
                         for t in landed))
    return out


PERFORMER_DESIGNS = ("same", "crossed")


def alternation(k: int, performers: str = "same") -> tuple[str, str]:
    """Bout ``k`` of a group: the side of the first style, and whose actions sides A and B
    play. The side alternates every bout, the performers every second bout, so over four
    bouts each style fights on each side in each performer's bouts. ``same``: both fighters
    play one performer's actions (A's, then B's), so neither has the other's edge;
    ``crossed``: each plays a different performer's, swapped every second bout (issue #17's
    cause (d): performer A's strikes land sooner, and in crossed same-style bouts the fighter
    playing A's actions out-hit in up to 95%)."""
    if performers not in PERFORMER_DESIGNS:
        raise ValueError(f"experiments.performers: expected one of {', '.join(PERFORMER_DESIGNS)}, "
                         f"found {performers!r}")
    first = "A" if k % 2 == 0 else "B"
    if performers == "same":
        return first, (("A", "A") if k % 4 < 2 else ("B", "B"))
    return first, (("A", "B") if k % 4 < 2 else ("B", "A"))


TIE_DESIGNS = ("alternate", *TIE_SIDES)


def tie_side(k: int, ties: str = "alternate") -> str:
    """Who decides first at ties in bout ``k`` of a group: ``alternate`` switches every
    fourth bout, so each of ``alternation``'s four (side, performers) cells has either
    order equally often over eight bouts; "A" or "B" always."""
    if ties not in TIE_DESIGNS:
        raise ValueError(f"experiments.ties: expected one of {', '.join(TIE_DESIGNS)}, "
                         f"found {ties!r}")
    return ties if ties != "alternate" else TIE_SIDES[(k // 4) % 2]


def group_bout(bout_id: str, first: str, second: str, k: int,
               ex: Mapping[str, Any]) -> tuple[BoutSpec, str]:
    """Bout ``k`` of a group of styles ``first`` and ``second`` under the experiments
    section ``ex`` (its seconds, seed and designs), and the side ``first`` fights on."""
    side, performers = alternation(k, str(ex.get("performers", "same")))
    a, b = (first, second) if side == "A" else (second, first)
    return BoutSpec(bout_id, a, b, float(ex["seconds"]), int(ex["seed"]) + k, performers,
                    tie_side(k, str(ex.get("ties", "alternate")))), side


def horizon_styles(params: Mapping[str, Any]) -> dict[str, float]:
    """The horizon curve's styles (name -> horizon): ``experiments.horizon_style`` with each
    of ``experiments.horizons``, everything else (the beam too) unchanged."""
    ex = params["experiments"]
    return {f"{ex['horizon_style']}_{h:g}s": float(h) for h in ex.get("horizons") or ()}


def horizon_opponent(params: Mapping[str, Any]) -> tuple[str, float | None]:
    """The curve's fixed opponent: ``experiments.horizon_against``, at
    ``experiments.horizon_against_s`` when given (its beam unchanged), as a style name and
    that horizon (None: the style's own)."""
    ex = params["experiments"]
    h = ex.get("horizon_against_s")
    name = str(ex["horizon_against"])
    return (f"{name}_against_{float(h):g}s", float(h)) if h is not None else (name, None)


def experiment_jobs(curated: Path, params: Mapping[str, Any], engine: str = "compiled",
                    raw: Path | None = None) -> tuple[list[Job], list[str], list[str]]:
    """Every experiment bout as a job, its bout id and its group (a matchup or a point of the
    horizon curve): ``experiments.bouts`` per group, sides, performers and the order at ties
    alternating."""
    cfg = dict(params["planner"])
    ex = params["experiments"]
    n = int(ex["bouts"])
    groups = {str(k): (str(v[0]), str(v[1])) for k, v in ex["matchups"].items()}
    curve = horizon_styles(params)
    if curve:
        base = cfg["styles"][ex["horizon_style"]]
        cfg["styles"] = {**cfg["styles"], **{name: {**base, "horizon_s": h}
                                             for name, h in curve.items()}}
        against, h_against = horizon_opponent(params)
        if h_against is not None:
            cfg["styles"][against] = {**cfg["styles"][str(ex["horizon_against"])],
                                      "horizon_s": h_against}
        groups.update({f"horizon_{name}": (name, against) for name in curve})
    for a, b in groups.values():
        style(cfg, a), style(cfg, b)  # unknown styles fail before any bout is played
    feet = (str(raw), float(params["graph"]["blend_s"]),
            dict(params["export"]["feet"])) if raw is not None else None
    jobs_list, names, of = [], [], []
    for name, (a, b) in groups.items():
        for k in range(n):
            spec, first = group_bout(f"{name}_{k:02d}", a, b, k, ex)
            # The feet are measured on the matchups only: stitching costs more than planning.
            jobs_list.append((spec, str(Path(curated).resolve()), cfg, (a, b), engine, first,
                              feet if name in ex["matchups"] else None))
            names.append(spec.bout_id)
            of.append(name)
    return jobs_list, names, of


def run_experiments(curated: Path, params: Mapping[str, Any], jobs: int = 1,
                    progress: Callable[[str], None] | None = None,
                    engine: str = "compiled", raw: Path | None = None) -> dict[str, Any]:
    """``experiments.bouts`` seeded bouts per matchup and per point of the horizon curve
    (sides alternating), the paper's claims checked against them (planner.verdicts); with
    the source takes (``raw``), each bout's foot skating too (export.feet)."""
    from planner.verdicts import aggregate, claims, horizon_curve

    ex = params["experiments"]
    jobs_list, names, of = experiment_jobs(curated, params, engine, raw)
    results = map_jobs(_one, jobs_list, jobs=jobs, names=names, progress=progress)
    per: dict[str, Any] = {}
    for job, group, r in zip(jobs_list, of, results, strict=True):
        per.setdefault(group, {"styles": list(job[3]), "bouts": []})["bouts"].append(r)
    table = {name: aggregate(m["styles"], m["bouts"]) for name, m in per.items()}
    for name, m in per.items():
        if "feet" in m["bouts"][0]:
            table[name]["feet"] = pool_feet([b["feet"] for b in m["bouts"]])
    matchups = {k: v for k, v in table.items() if k in ex["matchups"]}
    curve = {h: table[f"horizon_{name}"] for name, h in horizon_styles(params).items()}
    report = {"bouts_per_matchup": int(ex["bouts"]), "seconds": float(ex["seconds"]),
              "matchups": matchups, "claims": claims(matchups, int(ex["seed"]))}
    if curve:
        report["horizon_curve"] = {**horizon_curve(curve), "against": horizon_opponent(params)[0],
                                   "style": ex["horizon_style"],
                                   "points": {f"{h:g}": table[f"horizon_{n}"]
                                              for n, h in horizon_styles(params).items()}}
        report["claims"]["6_horizon_pays"] = {
            k: report["horizon_curve"][k] for k in ("horizons_s", "outhits", "holds", "verdict")}
    return report


def unplayed_experiments(reason: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """The explicit empty report of experiments that cannot be played, and why."""
    ex = params.get("experiments") or {}
    return {"played": False, "reason": reason, "bouts_per_matchup": int(ex.get("bouts", 20)),
            "seconds": float(ex.get("seconds", 30)), "matchups": {}, "claims": {}}


def write_experiments(report: dict[str, Any], out: Path) -> None:
    """experiments.json and experiments.html: per matchup hits, defenses, counters and
    distance with 95% error bars, the horizon curve, and each claim's verdict."""
    write_json(report, Path(out) / "experiments.json")
    if report.get("played") is False:
        with atomic_writer(Path(out) / "experiments.html") as fh:
            fh.write(_note_page("Experiments not played", report["reason"]))
        return
    with atomic_writer(Path(out) / "experiments.html") as fh:
        fh.write(experiments_html(report))


def _bars(fig: Any, rows: list[dict[str, Any]], key: str, col: int, row: int = 1) -> None:
    labels = [r["label"] for r in rows]
    for k, name in enumerate(("first", "second")):
        y = [r[f"{key}_mean"][k] for r in rows]
        ci = [r[f"{key}_ci"][k] for r in rows]
        fig.add_bar(x=labels, y=y, name=f"{name} style {key}", row=row, col=col,
                    error_y={"type": "data", "symmetric": False,
                             "array": [c[1] - v for c, v in zip(ci, y, strict=True)],
                             "arrayminus": [v - c[0] for c, v in zip(ci, y, strict=True)]})


def experiments_html(report: dict[str, Any]) -> str:
    """The standalone page of the experiments (plotly figure and a verdict table)."""
    from html import escape

    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    rows = list(report["matchups"].values())
    curve = report.get("horizon_curve")
    # The template is given at construction: set later, its bytes depend on plotly's default,
    # which importing Streamlit changes.
    fig = make_subplots(rows=2, cols=3, subplot_titles=(
        "hits per fighter", "defenses per fighter", "counters per fighter",
        "mean distance (m)", "horizon curve: out-hit share against "
        f"{curve['against'] if curve else '-'}", ""),
        figure=go.Figure(layout={"template": "plotly"}))
    _bars(fig, rows, "hits", 1)
    _bars(fig, rows, "defenses", 2)
    _bars(fig, rows, "counters", 3)
    dist = [r["mean_distance_m"] for r in rows]
    fig.add_bar(x=[r["label"] for r in rows], y=[d[0] for d in dist], name="distance",
                row=2, col=1, error_y={"type": "data", "symmetric": False,
                                       "array": [d[2] - d[0] for d in dist],
                                       "arrayminus": [d[0] - d[1] for d in dist]})
    if curve:
        sh = curve["outhits"]
        fig.add_scatter(x=curve["horizons_s"], y=[v[0] for v in sh], mode="lines+markers",
                        name=f"{curve['style']} out-hits {curve['against']}", row=2, col=2,
                        error_y={"type": "data", "symmetric": False,
                                 "array": [v[2] - v[0] for v in sh],
                                 "arrayminus": [v[0] - v[1] for v in sh]})
        fig.update_xaxes(title_text="horizon (s)", row=2, col=2)
        fig.update_yaxes(range=[0, 1.05], row=2, col=2)
    fig.update_layout(barmode="group", height=800, title=(
        f"{report['bouts_per_matchup']} bouts of {report['seconds']:g} s per matchup (sides, "
        f"performers and who decides first at ties alternate); error bars: 95% intervals (t "
        f"for means, Wilson for shares)"))
    verdicts = "".join(
        f"<tr><td>{escape(name)}</td><td>{'holds' if c['holds'] else 'does not hold'}</td>"
        f"<td>{escape(c['verdict'])}</td><td><code>{escape(_figures(c))}</code></td></tr>"
        for name, c in report["claims"].items())
    return ("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>Experiments</title>"
            "</head>\n<body>\n" + fig.to_html(include_plotlyjs=True, full_html=False,
                                              div_id="experiments")
            + "\n<h2>The paper's claims</h2>\n<table border=\"1\" cellpadding=\"4\">"
            "<tr><th>claim</th><th>verdict</th><th>what decides it</th><th>figures</th></tr>"
            + verdicts + "</table>\n</body></html>\n")


def _figures(claim: dict[str, Any]) -> str:
    import json

    return json.dumps({k: v for k, v in claim.items() if k not in ("holds", "verdict")})


def experiments_frame(report: dict[str, Any]) -> pd.DataFrame:
    """One row per matchup, for printing."""
    rows = []
    for r in report["matchups"].values():
        row = {k: v for k, v in r.items()
               if k not in ("per_bout", "feet") and not k.endswith("_ci")}
        for k in ("hits_per_bout", "defenses_per_bout", "attacks_per_bout", "mean_distance_m"):
            row[k] = r[k][0]
        row["first_outhits_ci"] = r["first_outhits"][1:]
        rows.append(row)
    return pd.DataFrame(rows)
