"""Foresight probes: one planner setting changed at a time, seeded bouts, sides alternating.

The figures of README "Foresight, measured" (issue #17): a matchup of two styles (a style may
be another with its horizon changed, ``--horizon``) played ``--bouts`` times with the
experiments' seeds, sides and performers, optionally with planner keys overridden (``--set
horizon_strikes=ignore``, ``--set landing_model=chance``, ``--set budget.nodes=400000``), and
what decides the claims: the first style's out-hit share, hits, defenses, counters, attacks,
and the decisions whose search ran out of nodes (those fall back to the first legal move).

    python -m bench.foresight --tables data/curated --first short --horizon 3 --bouts 40 \\
        --set horizon_strikes=ignore

Two suspects the planner itself has no switch for: ``--opponent nested`` (the first style
models its opponent by the opponent's own search, its horizon and beam, run at every
opponent decision of its tree: a nested search, Python over the compiled engine, about 20x
slower) and ``--world threshold`` (strikes land exactly when the planner's threshold model
says, nothing drawn).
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
from planner.bouts import BoutSpec, _library, alternation
from planner.compiled import CompiledPlanner
from planner.decide import Decision
from planner.game import SIDES, BoutGame, Move, State
from planner.search import Budget, Searcher
from planner.styles import load_rules, style
from planner.verdicts import wilson

# (spec, tables, planner params, the first style's side, opponent model, world)
Job = tuple[BoutSpec, str, dict[str, Any], str, str, str]
_NESTED_NODES = 200_000  # the nested decider's own tree (its opponent's searches apart)


class _Nested:
    """The bout game of one decision, with the opponent's moves cut to the one its own
    search (its horizon, its beam, from that state) would choose."""

    def __init__(self, game: BoutGame, opponent: CompiledPlanner, me: int) -> None:
        self.game, self.opponent, self.me = game, opponent, me
        self._replies: dict[State, list[Move]] = {}

    def moves(self, state: State) -> list[Move]:
        if self.game.side(state) == self.me:
            return list(self.game.moves(state))
        reply = self._replies.get(state)
        if reply is None:
            label = self.opponent.run(state).label
            reply = self._replies[state] = [self.game.choose(state, label)]
        return reply

    def __getattr__(self, name: str) -> Any:  # play, value, key, chances: the game's own
        return getattr(self.game, name)


class NestedDecider:
    """Decides for side ``me`` over ``_Nested`` (the reference search, Python) and for the
    other side with the compiled planner, as the bouts do."""

    def __init__(self, library: Any, styles: Any, rules: Any, performers: tuple[str, str],
                 me: int) -> None:
        self.base = CompiledPlanner(library, styles, rules, "alphabeta", performers)
        self.opponent = CompiledPlanner(library, styles, rules, "alphabeta", performers)
        self.model = BoutGame(library, styles, rules, performers)
        self.me = me

    def decide(self, state: State) -> tuple[Move, Decision]:
        side = BoutGame.side(state)
        if side != self.me:
            return self.base.decide(state)
        game = self.model.for_decision(state)
        r = Searcher(_Nested(game, self.opponent, side), order=game.order).once(
            state, 64, Budget(nodes=_NESTED_NODES))
        if r.move is None:
            raise RuntimeError(f"no move found at t={state.t:.3f} s")
        st = r.stats
        return r.move, Decision(SIDES[side], state.t, r.move.label, r.value, st.nodes,
                                st.cutoffs, st.table_hits, st.depth, st.complete, st.seconds)


def _one(job: Job) -> dict[str, Any]:
    spec, curated, cfg, first, opponent, world = job
    lib, rules = _library(curated), load_rules(cfg)
    styles = (style(cfg, spec.a), style(cfg, spec.b))
    decider = (NestedDecider(lib, styles, rules, spec.performers, SIDES.index(first))
               if opponent == "nested" else None)
    bout = run_bout(lib, styles, rules, spec.seconds, spec.seed, bout_id=spec.bout_id,
                    performers=spec.performers, decider=decider, drawn=world == "drawn")
    s = bout.summary
    order = (first, "B" if first == "A" else "A")
    fallback = {f: sum(1 for d in bout.decisions if d.fighter == f and d.nodes == 0)
                for f in "AB"}
    return {key: [s[key][f] for f in order] for key in ("hits", "defenses", "counters",
                                                          "attacks")} | {
        "first": first, "fallback": [fallback[f] for f in order]}


def _value(text: str) -> Any:
    return yaml.safe_load(text)


def probe(curated: Path, params: dict[str, Any], first: str, second: str, bouts: int,
          horizon: float | None = None, overrides: dict[str, Any] | None = None,
          jobs: int = 2, opponent: str = "search", world: str = "drawn") -> dict[str, Any]:
    """The matchup ``first`` vs ``second`` over ``bouts`` seeded bouts (the first style's
    horizon set to ``horizon`` if given), with planner keys overridden (dotted names);
    ``opponent`` nested and ``world`` threshold as the module says."""
    cfg = copy.deepcopy(params["planner"])
    for key, value in (overrides or {}).items():
        node = cfg
        *path, last = key.split(".")
        for part in path:
            node = node[part]
        node[last] = value
    name = first
    if horizon is not None:
        name = f"{first}_{horizon:g}s"
        cfg["styles"][name] = {**cfg["styles"][first], "horizon_s": float(horizon)}
    ex = params["experiments"]
    jobs_list: list[Job] = []
    for k in range(bouts):
        side, performers = alternation(k, str(ex.get("performers", "same")))
        a, b = (name, second) if side == "A" else (second, name)
        jobs_list.append((BoutSpec(f"probe_{k:02d}", a, b, float(ex["seconds"]),
                                   int(ex["seed"]) + k, performers),
                          str(Path(curated).resolve()), cfg, side, opponent, world))
    res = map_jobs(_one, jobs_list, jobs=jobs, names=[j[0].bout_id for j in jobs_list])
    h = np.array([r["hits"] for r in res], dtype=float)
    out: dict[str, Any] = {"first": name, "second": second, "bouts": bouts,
                           "overrides": overrides or {}, "opponent": opponent, "world": world,
                           "first_outhits": wilson(int((h[:, 0] > h[:, 1]).sum()), bouts)}
    for key in ("hits", "defenses", "counters", "attacks"):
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
    parser.add_argument("--opponent", choices=("search", "nested"), default="search")
    parser.add_argument("--world", choices=("drawn", "threshold"), default="drawn")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a planner key (dotted, e.g. budget.nodes) and its value")
    args = parser.parse_args()
    params = yaml.safe_load(args.params.read_text())
    overrides = {}
    for item in args.set:
        key, _, value = item.partition("=")
        overrides[key] = _value(value)
    print(json.dumps(probe(args.tables, params, args.first, args.second, args.bouts,
                           args.horizon, overrides, args.jobs, args.opponent, args.world)))


if __name__ == "__main__":
    main()
