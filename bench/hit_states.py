"""Where the horizon curve's hits come from: the curve's bouts at one horizon, per performer.

For each side (the ``H``-s fighter, the 1-s one) and each performer's bouts: the out-hit
share and hits, the chance of every strike the world resolved (0, below 0.5, 0.5-0.75, from
0.75) with how many of each landed, and the category of what the victim was doing when hit.
``--swap attack,reaction`` gives performer A the kinds of those categories (or labels) from
performer B's clips, to find which of A's actions hold the curve down (docs/foresight.md).
Uses the experiments' own bouts (seeds, sides, performers).

    python -m bench.hit_states --tables data/curated --horizon 3 [--swap attack,reaction]
"""

from __future__ import annotations

import argparse
import collections
import copy
import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import yaml

import planner.bout as bout_module
import planner.bouts as bouts_module
from planner.library import ActionLibrary, load_library

BINS = (("0", 0.0, 1e-12), ("below 0.5", 1e-12, 0.5), ("0.5-0.75", 0.5, 0.75),
        ("from 0.75", 0.75, 2.0))


def swapped(library: ActionLibrary, which: set[str]) -> ActionLibrary:
    """``library`` with performer A's kinds of the categories (or labels) in ``which``
    replaced by performer B's."""
    kinds = copy.deepcopy(library.kinds)
    for label, kind in library.kinds["B"].items():
        if kind.category in which or label in which:
            kinds["A"][label] = kind
    return dataclasses.replace(library, kinds=kinds)


def hit_states(curated: Path, params: dict[str, Any], horizon: float,
               swap: set[str] | None = None) -> dict[str, Any]:
    """The figures of the module docstring for the curve's bouts at ``horizon``."""
    params = copy.deepcopy(params)
    params["experiments"]["horizons"] = [horizon]
    params["experiments"]["matchups"] = {}
    jobs, _, _ = bouts_module.experiment_jobs(curated, params)
    library = load_library(curated)
    if swap:
        library = swapped(library, swap)
    log: list[tuple[int, float, bool, str, float]] = []
    resolve = bout_module._World._resolve

    def logged(world: Any, state: Any, side: int, ti: float) -> Any:
        attacker, victim = state[side], state[1 - side]
        p, _ = world._chance(attacker, victim, world.kinds[side][attacker.label], ti)
        after = resolve(world, state, side, ti)
        log.append((side, p, after[side].hits > attacker.hits,
                    world.kinds[1 - side][victim.label].category, ti))
        return after

    out: dict[str, Any] = {"horizon_s": horizon, "swap": sorted(swap or ())}
    rows: dict[tuple[str, str], list[tuple[float, bool, str]]] = collections.defaultdict(list)
    hits: dict[str, list[list[int]]] = collections.defaultdict(list)
    bout_module._World._resolve = logged  # type: ignore[method-assign]
    try:
        for job in jobs:
            spec, cfg = job[0], job[2]
            log.clear()
            played = bouts_module.play(spec, curated, cfg, library=library)
            first = 1 if "against" in spec.a else 0  # the side of the far-sighted fighter
            perf = spec.performers[0]
            h = [played.summary["hits"][s] for s in ("A", "B")]
            hits[perf].append([h[first], h[1 - first]])
            for side, p, landed, category, ti in log:
                if ti >= spec.seconds:  # past the bell: the bout counts it for nothing
                    continue
                rows[(perf, "far" if side == first else "1s")].append((p, landed, category))
    finally:
        bout_module._World._resolve = resolve  # type: ignore[method-assign]
    for perf, hs in sorted(hits.items()):
        arr = np.array(hs)
        block: dict[str, Any] = {"bouts": len(arr),
                                 "far_outhits": float(np.mean(arr[:, 0] > arr[:, 1])),
                                 "hits": [float(v) for v in arr.mean(axis=0)]}
        for who in ("far", "1s"):
            strikes = rows[(perf, who)]
            block[who] = {
                "strikes_by_chance": {name: sum(lo <= p < hi for p, _, _ in strikes)
                                      for name, lo, hi in BINS},
                "landed_by_chance": {name: sum(lo <= p < hi and ok for p, ok, _ in strikes)
                                     for name, lo, hi in BINS},
                "victim_when_hit": dict(collections.Counter(c for _, ok, c in strikes if ok))}
        out[perf] = block
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tables", type=Path, default=Path("data/curated"))
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--horizon", type=float, default=3.0)
    parser.add_argument("--swap", default="", help="categories or labels, comma-separated")
    args = parser.parse_args()
    params = yaml.safe_load(args.params.read_text())
    swap = {s for s in args.swap.split(",") if s}
    print(json.dumps(hit_states(args.tables.resolve(), params, args.horizon, swap), indent=1))


if __name__ == "__main__":
    main()
