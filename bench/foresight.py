"""Foresight probes: one planner setting changed at a time, seeded bouts, sides alternating.

The figures of docs/foresight.md (issue #17): a matchup of two styles (a style may
be another with its horizon changed, ``--horizon``) played ``--bouts`` times with the
experiments' seeds, sides and performers, optionally with planner keys overridden (``--set
horizon_strikes=ignore``, ``--set landing_model=chance``, ``--set budget.nodes=400000``), and
what decides the claims: the first style's out-hit share, hits, defenses, counters, attacks,
the attacks thrown at an opponent who could answer them (its action of a category in
``planner.answer_from``: a guard or a transition by default), and the decisions whose search
ran out of nodes (those fall back to the first legal move).

    python -m bench.foresight --tables data/curated --first short --horizon 3 --bouts 40 \\
        --set horizon_strikes=ignore

One suspect the planner itself has no switch for: ``--world threshold`` (strikes land
exactly when the planner's threshold model says, nothing drawn). The opponent model is the
planner's own switch: ``--set opponent_model=nested`` (or own, theirs).
"""

from __future__ import annotations

import argparse
import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from pipeline.executor import map_jobs
from planner.bout import run_bout
from planner.bouts import BoutSpec, _library, bout_rules, group_bout
from planner.styles import style
from planner.verdicts import wilson

# (spec, tables, planner params, the first style's side, world)
Job = tuple[BoutSpec, str, dict[str, Any], str, str]


def _one(job: Job) -> dict[str, Any]:
    spec, curated, cfg, first, world = job
    lib, rules = _library(curated), bout_rules(spec, cfg)
    styles = (style(cfg, spec.a), style(cfg, spec.b))
    bout = run_bout(lib, styles, rules, spec.seconds, spec.seed, bout_id=spec.bout_id,
                    performers=spec.performers, drawn=world == "drawn")
    s = bout.summary
    order = (first, "B" if first == "A" else "A")
    fallback = {f: sum(1 for d in bout.decisions if d.fighter == f and d.nodes == 0)
                for f in "AB"}
    answerable = _answerable(bout.table(), rules.answer_from)
    return {key: [s[key][f] for f in order] for key in ("hits", "defenses", "counters",
                                                          "attacks")} | {
        "first": first, "fallback": [fallback[f] for f in order],
        "answerable": [answerable[f] for f in order]}


def _answerable(table: Any, answer_from: tuple[str, ...]) -> dict[str, int]:
    """Per fighter: its strikes launched while the opponent's action was of a category an
    answer may cut short (whether or not that opponent then answered)."""
    out = {}
    for f, o in (("A", "B"), ("B", "A")):
        theirs = table[table["fighter"] == o]
        starts, ends = theirs["start_t"].to_numpy(), theirs["end_t"].to_numpy()
        cats = theirs["category"].to_numpy()
        launched = table.loc[(table["fighter"] == f) & (table["category"] == "attack"),
                             "start_t"].to_numpy()
        out[f] = int(sum(bool(np.isin(cats[(starts <= t + 1e-9) & (t + 1e-9 < ends)],
                                      answer_from).any()) for t in launched))
    return out


def set_values(items: list[str]) -> dict[str, Any]:
    """``--set KEY=VALUE`` options as {key: value}, each value read as YAML."""
    out = {}
    for item in items:
        key, _, value = item.partition("=")
        out[key] = yaml.safe_load(value)
    return out


def override(cfg: dict[str, Any], key: str, value: Any, shown: str | None = None) -> None:
    """Set the planner key ``key`` (dotted, e.g. budget.nodes) of ``cfg`` to ``value``; a
    key the planner section does not have is an error (a typo would change nothing and look
    like a result). ``shown``: the option as the user wrote it, for the message."""
    node: Any = cfg
    *path, last = key.split(".")
    for part in path:
        node = node.get(part) if isinstance(node, dict) else None
    if not isinstance(node, dict) or last not in node:
        raise SystemExit(f"--set {shown or key}: params.yaml's planner has no key {key!r}")
    node[last] = value


def probe(curated: Path, params: dict[str, Any], first: str, second: str, bouts: int,
          horizon: float | None = None, overrides: dict[str, Any] | None = None,
          jobs: int = 2, world: str = "drawn") -> dict[str, Any]:
    """The matchup ``first`` vs ``second`` over ``bouts`` seeded bouts (the first style's
    horizon set to ``horizon`` if given), with planner keys overridden (dotted names);
    ``world`` threshold as the module says."""
    cfg = copy.deepcopy(params["planner"])
    for key, value in (overrides or {}).items():
        override(cfg, key, value)
    name = first
    if horizon is not None:
        name = f"{first}_{horizon:g}s"
        cfg["styles"][name] = {**cfg["styles"][first], "horizon_s": float(horizon)}
    ex = params["experiments"]
    jobs_list: list[Job] = []
    for k in range(bouts):
        spec, side = group_bout(f"probe_{k:02d}", name, second, k, ex)
        jobs_list.append((spec, str(Path(curated).resolve()), cfg, side, world))
    res = map_jobs(_one, jobs_list, jobs=jobs, names=[j[0].bout_id for j in jobs_list])
    h = np.array([r["hits"] for r in res], dtype=float)
    out: dict[str, Any] = {"first": name, "second": second, "bouts": bouts,
                           "overrides": overrides or {}, "world": world,
                           "first_outhits": wilson(int((h[:, 0] > h[:, 1]).sum()), bouts)}
    for key in ("hits", "defenses", "counters", "attacks", "answerable"):
        out[key] = [round(float(v), 2) for v in np.mean([r[key] for r in res], axis=0)]
    out["fallback_decisions"] = [int(v) for v in np.sum([r["fallback"] for r in res], axis=0)]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tables", type=Path, default=Path("data/curated"))
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--first", default="short")
    parser.add_argument("--second", default="short")
    parser.add_argument("--horizon", type=float, default=None)
    parser.add_argument("--bouts", type=int, default=40)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--world", choices=("drawn", "threshold"), default="drawn")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a planner key (dotted, e.g. budget.nodes) and its value")
    args = parser.parse_args()
    params = yaml.safe_load(args.params.read_text())
    print(json.dumps(probe(args.tables, params, args.first, args.second, args.bouts,
                           args.horizon, set_values(args.set), args.jobs, args.world)))


if __name__ == "__main__":
    main()
