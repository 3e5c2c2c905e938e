"""Planner figures on the default tables: time per decision, nodes per second, and alpha-beta's
nodes as a share of plain minimax's (the baseline, searched in the same run on the same states).

The states are those a long-versus-long bout meets (strikes sampled with a fixed seed), so
the searches are the ones a bout asks for, not a hand-picked start position.
"""

from __future__ import annotations

import dataclasses
import statistics
from pathlib import Path
from typing import Any

import numpy as np

from planner.bout import run_bout
from planner.decide import Planner
from planner.game import BoutGame, State
from planner.library import ActionLibrary, load_library
from planner.search import Searcher, minimax
from planner.styles import Rules, load_rules, style


def bout_states(lib: ActionLibrary, cfg: dict[str, Any], a: str, b: str, seconds: float,
                seed: int = 7) -> list[State]:
    """The decision states of a ``seconds``-long bout between styles ``a`` and ``b``."""
    styles = (style(cfg, a), style(cfg, b))
    return run_bout(lib, styles, load_rules(cfg), seconds, seed, start_distance=1.1).states


def _shares(lib: ActionLibrary, rules: Rules, cfg: dict[str, Any], states: list[State],
            name: str, beam: tuple[int, ...] | None = None) -> dict[str, float]:
    """Alpha-beta (ordering + table, one search to the horizon) against minimax, both
    fighters in style ``name`` (with ``beam`` instead of the style's, if given)."""
    st = style(cfg, name)
    if beam is not None:
        st = dataclasses.replace(st, beam=beam)
    game = BoutGame(lib, (st, st), rules)
    ab_nodes, mm_nodes, shares = 0, 0, []
    for s in states:
        game.for_decision(s)
        mm = minimax(game, s, 64)
        ab = Searcher(game, order=game.order).search(s, 64)
        if (ab.value, ab.move) != (mm.value, mm.move):
            raise AssertionError(f"alpha-beta and minimax disagree at t={s.t:.3f}")
        ab_nodes, mm_nodes = ab_nodes + ab.stats.nodes, mm_nodes + mm.stats.nodes
        shares.append(ab.stats.nodes / mm.stats.nodes)
    return {"median_share": round(statistics.median(shares), 4),
            "total_share": round(ab_nodes / mm_nodes, 4),
            "states": len(states)}


def bench_planner(runs: int, curated: Path) -> dict[str, Any]:
    import yaml

    if not (curated / "action_graph.parquet").exists():
        return {"note": "run `make run` first: the planner bench needs the default tables"}
    cfg = yaml.safe_load((curated.parents[1] / "params.yaml").read_text())["planner"]
    lib = load_library(curated)
    rules = load_rules(cfg)
    states = bout_states(lib, cfg, "long", "long", 30.0)
    planner = Planner(lib, (style(cfg, "long"), style(cfg, "long")), rules)
    per_run, rates, depths, complete = [], [], [], []
    for _ in range(runs):
        times, nodes = [], 0
        for s in states:
            _, d = planner.decide(s)
            times.append(d.seconds)
            nodes += d.nodes
            depths.append(d.depth)
            complete.append(d.complete)
        per_run.append(statistics.median(times))
        rates.append(nodes / sum(times))
    out: dict[str, Any] = {
        "decision_ms_3s": round(1000 * statistics.median(per_run), 2),
        "decision_ms_3s_runs": [round(1000 * t, 2) for t in per_run],
        "decision_goal_ms": 50.0,
        "nodes_per_s": round(statistics.median(rates)),
        "depth_median": statistics.median(depths),
        "complete_share": round(float(np.mean(complete)), 3),
        "decisions": len(states),
    }
    # As the styles search (their beams), and at full width (every move that survives the
    # pruning rules: the search's own efficiency, the paper's setting).
    for name, every, beam, tag in (("short", 2, None, ""), ("infighter", 3, None, ""),
                                   ("short", 2, (64, 64, 64, 1), "_full_width")):
        shares = _shares(lib, rules, cfg, states[::every], name, beam)
        key = f"{style(cfg, name).horizon_s:.0f}s{tag}"
        out[f"alphabeta_share_{key}"] = shares["median_share"]
        out[f"alphabeta_total_share_{key}"] = shares["total_share"]
    out["alphabeta_share_goal_1s"] = 0.25
    return out


def bench_bouts(runs: int, curated: Path) -> dict[str, Any]:
    """A 60-s long-versus-long bout (goal: 10x faster than real time, under 6 s, on one core)
    and a matchup of 20 bouts on both cores against the same matchup on one."""
    import time

    import yaml

    from planner.bouts import BoutSpec, play, run_experiments

    if not (curated / "action_graph.parquet").exists():
        return {"note": "run `make run` first: the bout bench needs the default tables"}
    params = yaml.safe_load((curated.parents[1] / "params.yaml").read_text())
    cfg = params["planner"]
    times, bout = [], None
    for k in range(runs):
        t0 = time.perf_counter()
        bout = play(BoutSpec("bench", "long", "long", 60.0, 100 + k), curated, cfg)
        times.append(time.perf_counter() - t0)
    assert bout is not None
    seconds = statistics.median(times)
    import tempfile

    from planner.bouts import write_bout

    writes = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            write_bout(bout, Path(tmp), curated.parents[0] / "raw", curated, 6)
            writes.append(time.perf_counter() - t0)
    matchup = {**params, "experiments": {**params["experiments"], "bouts": 20,
                                         "matchups": {"long_vs_short": ["long", "short"]}}}
    wall = {}
    for jobs in (1, 2):
        t0 = time.perf_counter()
        run_experiments(curated, matchup, jobs=jobs)
        wall[jobs] = time.perf_counter() - t0
    return {"bout_60s_long_long_s": round(seconds, 3),
            "bout_60s_runs_s": [round(t, 3) for t in times],
            "bout_faster_than_real_time": round(60.0 / seconds, 1), "bout_goal_s": 6.0,
            "bout_files_s": round(statistics.median(writes), 3),  # parquet, BVH, summary
            "bout_nodes": bout.summary["nodes"], "bout_decisions": bout.summary["decisions"],
            "matchup_20_bouts_2_cores_s": round(wall[2], 2),
            "matchup_20_bouts_1_core_s": round(wall[1], 2),
            "matchup_speedup": round(wall[1] / wall[2], 2)}
