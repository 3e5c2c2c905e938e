"""Planner figures on the default tables: the two engines' nodes per second on the same states,
time per decision, alpha-beta's nodes over whole bouts as a share of plain minimax's, the
bout time and the planning cost per boxer-frame; and the full check that both engines play
the same game (values, moves, whole bouts).

The states are those real bouts meet (strikes drawn with fixed seeds), so the searches are
the ones a bout asks for, not a hand-picked start position. "Full width" keeps every move the
pruning rules leave for three decisions, then one (beam ``[64, 64, 64, 1]``).
"""

from __future__ import annotations

import dataclasses
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from planner.bout import Bout, run_bout
from planner.compiled import CompiledPlanner
from planner.game import BoutGame, State
from planner.library import ActionLibrary, load_library
from planner.search import Searcher
from planner.styles import Rules, Style, load_rules, style

FULL = (64, 64, 64, 1)
FRAME_HZ = 30.0  # boxer-frames: Lee and Lee (2004) plan boxers at 0.3 ms per boxer-frame
LEE_LEE_MS = 0.3


def _config(params_dir: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    import yaml

    params = yaml.safe_load((params_dir / "params.yaml").read_text())
    return params, params["planner"]


def bout_states(lib: ActionLibrary, cfg: dict[str, Any], a: str, b: str, seconds: float,
                seed: int = 7) -> list[State]:
    """The decision states of a ``seconds``-long bout between styles ``a`` and ``b``."""
    styles = (style(cfg, a), style(cfg, b))
    return run_bout(lib, styles, load_rules(cfg), seconds, seed, start_distance=1.1).states


def _with(st: Style, horizon: float | None = None, beam: tuple[int, ...] | None = None) -> Style:
    return dataclasses.replace(st, horizon_s=horizon or st.horizon_s, beam=beam or st.beam)


def compile_seconds(curated: Path) -> dict[str, float]:
    """Numba's compile time on first use (a fresh cache), then the same from the cache: the
    first alpha-beta and minimax decisions of a process, less the same searches warm."""
    code = f"""
import time, yaml
from pathlib import Path
from planner.compiled import CompiledPlanner
from planner.library import load_library
from planner.styles import load_rules, style
cfg = yaml.safe_load(Path({str(curated.parents[1] / "params.yaml")!r}).read_text())["planner"]
fast = CompiledPlanner(load_library(Path({str(curated)!r})), (style(cfg, "short"),) * 2,
                       load_rules(cfg))
s = fast.model.start(1.1)
cost = []
for _ in range(2):
    t0 = time.perf_counter()
    fast.run(s), fast.run(s, search="minimax")
    cost.append(time.perf_counter() - t0)
print(cost[0] - cost[1])
"""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = [float(subprocess.run([sys.executable, "-c", code], env=env, check=True,
                                    capture_output=True, text=True).stdout) for _ in range(2)]
    return {"compile_first_use_s": round(out[0], 2), "load_from_cache_s": round(out[1], 3)}


def engine_rates(lib: ActionLibrary, rules: Rules, st: Style, states: list[State],
                 runs: int) -> dict[str, Any]:
    """Nodes per second of both engines on the same states (one search to the horizon each,
    same run, one core); runs alternate so both meet the same machine load."""
    game, fast = BoutGame(lib, (st, st), rules), CompiledPlanner(lib, (st, st), rules)
    ref_rates, fast_rates, ref_ms, fast_ms, nodes = [], [], [], [], []
    for _ in range(runs):
        rn = rt = fn = ft = 0.0
        times = []
        for s in states:
            game.for_decision(s)
            t0 = time.perf_counter()
            ref = Searcher(game, order=game.order).search(s, 64)
            rt += time.perf_counter() - t0
            got = fast.run(s, nodes=0, deepening=False)
            if got.label != ref.move.label or abs(got.value - ref.value) > 1e-9:
                raise AssertionError(f"the engines disagree at t={s.t:.3f}")
            rn, fn, ft = rn + ref.stats.nodes, fn + got.nodes, ft + got.seconds
            times.append(got.seconds)
        ref_rates.append(rn / rt)
        fast_rates.append(fn / ft)
        ref_ms.append(1000 * rt / len(states))
        fast_ms.append(1000 * statistics.median(times))
        nodes.append(fn / len(states))
    ratios = [f / r for f, r in zip(fast_rates, ref_rates, strict=True)]
    return {"reference_nodes_per_s": round(statistics.median(ref_rates)),
            "compiled_nodes_per_s": round(statistics.median(fast_rates)),
            "speedup": round(statistics.median(ratios), 1),
            "speedup_runs": [round(r, 1) for r in ratios], "speedup_goal": 20.0,
            "decision_ms_full_width_3s": round(statistics.median(fast_ms), 2),
            "decision_goal_ms": 50.0, "nodes_per_decision": round(statistics.median(nodes)),
            "states": len(states)}


def decision_medians(lib: ActionLibrary, rules: Rules, cfg: dict[str, Any],
                     states: list[State], runs: int) -> dict[str, Any]:
    """Median time per decision of the compiled planner at horizons 1, 2 and 3 s, with the
    styles' beam (as bouts decide: deepening under the node budget) and at full width."""
    out: dict[str, Any] = {}
    for horizon in (1.0, 2.0, 3.0):
        for beam, tag in ((None, "beam"), (FULL, "full_width")):
            st = _with(style(cfg, "long"), horizon, beam)
            planner = CompiledPlanner(lib, (st, st), rules)
            med = [statistics.median(planner.decide(s)[1].seconds for s in states)
                   for _ in range(runs)]
            out[f"decision_ms_{horizon:.0f}s_{tag}"] = round(1000 * statistics.median(med), 2)
    return out


def _bout(lib: ActionLibrary, rules: Rules, st: Style, seconds: float, seed: int,
          search: str = "alphabeta", engine: str = "compiled",
          other: Style | None = None) -> tuple[Bout, float]:
    t0 = time.perf_counter()
    bout = run_bout(lib, (st, other or st), rules, seconds, seed, search=search,
                    engine=engine)
    return bout, time.perf_counter() - t0


def nested_cost(lib: ActionLibrary, rules: Rules, cfg: dict[str, Any],
                runs: int) -> dict[str, Any]:
    """A 20-s bout of the long style at 3 s against it at 1 s (the horizon curve's last
    point), its opponent modelled as ``own``, as ``nested`` with the replies cut at the
    decider's horizon (``reply_horizon`` decider, the default) and nested with each reply's
    whole horizon (``reply_horizon`` own), runs alternating: wall seconds (medians), their
    ratios and the replies asked for and recalled."""
    far, near = _with(style(cfg, "long"), 3.0), _with(style(cfg, "long"), 1.0)
    models = {"own": dataclasses.replace(rules, opponent_model="own"),
              "nested": dataclasses.replace(rules, opponent_model="nested",
                                            reply_horizon="decider"),
              "nested_whole": dataclasses.replace(rules, opponent_model="nested",
                                                  reply_horizon="own")}
    times: dict[str, list[float]] = {m: [] for m in models}
    tally = {m: [0, 0] for m in models}
    for k in range(runs):
        for model, r in models.items():
            bout, seconds = _bout(lib, r, far, 20.0, 200 + k, other=near)
            times[model].append(seconds)
            tally[model] = [tally[model][0] + bout.replies[0], tally[model][1] + bout.replies[1]]
    med = {m: statistics.median(t) for m, t in times.items()}
    out: dict[str, Any] = {f"bout_20s_3s_vs_1s_{m}_s": round(med[m], 3) for m in models}
    out["nested_over_own"] = round(med["nested"] / med["own"], 2)
    out["nested_cut_over_whole"] = round(med["nested"] / med["nested_whole"], 2)
    for m in ("nested", "nested_whole"):
        asked, recalled = tally[m]
        out.update({f"{m}_replies_asked": asked, f"{m}_replies_recalled": recalled,
                    f"{m}_recall_share": round(recalled / max(asked, 1), 3)})
    return out


def bout_shares(lib: ActionLibrary, rules: Rules, cfg: dict[str, Any]) -> dict[str, Any]:
    """Alpha-beta's nodes over a whole 20-s bout against plain minimax's on the same bout
    (checked identical), with and without iterative deepening, at 1 and 3 s, with the
    previous decision's hints (``_beam``, as bouts decide) and without (``_nohints``)."""
    out: dict[str, Any] = {}
    for horizon in (1.0, 3.0):
        st = _with(style(cfg, "long"), horizon)
        mm, _ = _bout(lib, rules, st, 20.0, 3, search="minimax")  # minimax takes no hints
        for hints, tag in ((True, "beam"), (False, "nohints")):
            key = f"{horizon:.0f}s_{tag}"
            for deepen in (True, False):
                ab, _ = _bout(lib, dataclasses.replace(rules, deepen=deepen, hints=hints), st,
                              20.0, 3)
                if not ab.table().equals(mm.table()):
                    raise AssertionError(f"alpha-beta and minimax bouts differ ({key})")
                name = "deepening" if deepen else "one_search"
                out[f"alphabeta_share_{name}_{key}"] = round(
                    ab.summary["nodes"] / mm.summary["nodes"], 4)
        out[f"minimax_nodes_{horizon:.0f}s"] = mm.summary["nodes"]
    out["alphabeta_share_goal"] = 0.25
    return out


def time_limit_overshoot(lib: ActionLibrary, rules: Rules, cfg: dict[str, Any],
                         states: list[State], limit_s: float = 0.02) -> dict[str, Any]:
    """The time-limited mode (deepening until ``limit_s``): how far past the limit a
    full-width 3-s decision stops (goal: within 5 ms)."""
    st = _with(style(cfg, "long"), 3.0, (64,))
    fast = CompiledPlanner(lib, (st, st), rules)
    over = [fast.run(s, nodes=0, seconds=limit_s, deepening=True).seconds - limit_s
            for s in states]
    return {"time_limit_s": limit_s,
            "time_limit_overshoot_ms_median": round(1000 * statistics.median(over), 3),
            "time_limit_overshoot_ms_max": round(1000 * max(over), 3),
            "time_limit_overshoot_goal_ms": 5.0}


def bench_planner(runs: int, curated: Path) -> dict[str, Any]:
    if not (curated / "action_graph.parquet").exists():
        return {"note": "run `make run` first: the planner bench needs the default tables"}
    _, cfg = _config(curated.parents[1])
    lib, rules = load_library(curated), load_rules(cfg)
    states = bout_states(lib, cfg, "long", "long", 30.0)
    out: dict[str, Any] = compile_seconds(curated)
    out.update(engine_rates(lib, rules, _with(style(cfg, "long"), 3.0, FULL), states[::3],
                            max(3, runs // 2)))
    out.update(decision_medians(lib, rules, cfg, states[::2], max(3, runs // 2)))
    out.update(time_limit_overshoot(lib, rules, cfg, states[::2]))
    out.update(bout_shares(lib, rules, cfg))
    return out


def bench_bouts(runs: int, curated: Path) -> dict[str, Any]:
    """A 60-s long-versus-long bout with the previous decision's hints (as bouts decide) and
    without (goal: under 6 s on one core), the planning cost per boxer-frame, and a matchup
    of 20 bouts on both cores against the same matchup on one."""
    from planner.bouts import run_experiments, write_bout

    if not (curated / "action_graph.parquet").exists():
        return {"note": "run `make run` first: the bout bench needs the default tables"}
    params, cfg = _config(curated.parents[1])
    lib, rules = load_library(curated), load_rules(cfg)
    out: dict[str, Any] = {}
    st = style(cfg, "long")
    for hints, tag in ((True, "beam"), (False, "nohints")):
        times, cpu, search_s, bout = [], [], [], None
        for k in range(runs):
            c0 = time.process_time()
            bout, seconds = _bout(lib, dataclasses.replace(rules, hints=hints), st, 60.0,
                                  100 + k)
            cpu.append(time.process_time() - c0)
            times.append(seconds)
            search_s.append(bout.summary["search_s"])
        assert bout is not None
        out[f"bout_60s_long_long_{tag}_s"] = round(statistics.median(times), 3)
        out[f"bout_60s_{tag}_runs_s"] = [round(t, 3) for t in times]
        # CPU seconds of the one planning process: what one core of its own would take,
        # nearly, when other jobs share the cores (the wall clock then counts their turns).
        out[f"bout_60s_long_long_{tag}_cpu_s"] = round(statistics.median(cpu), 3)
        out[f"bout_60s_{tag}_nodes"] = bout.summary["nodes"]
        out[f"bout_60s_{tag}_incomplete_decisions"] = bout.summary["incomplete_decisions"]
        out[f"ms_per_boxer_frame_{tag}"] = round(
            1000 * statistics.median(search_s) / (60.0 * FRAME_HZ * 2), 4)
    out["bout_goal_s"] = 6.0
    out.update(nested_cost(lib, rules, cfg, 3))
    out["lee_lee_2004_ms_per_boxer_frame"] = LEE_LEE_MS
    ref_bout, ref_s = _bout(lib, rules, style(cfg, "long"), 60.0, 100, engine="reference")
    out["bout_60s_long_long_beam_reference_s"] = round(ref_s, 3)
    writes = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            write_bout(ref_bout, Path(tmp), curated.parents[0] / "raw", curated, 0.1)
            writes.append(time.perf_counter() - t0)
    out["bout_files_s"] = round(statistics.median(writes), 3)  # parquet, BVH, summary
    matchup = {**params, "experiments": {**params["experiments"], "bouts": 20,
                                         "matchups": {"long_vs_short": ["long", "short"]}}}
    wall = {}
    for jobs in (1, 2):
        t0 = time.perf_counter()
        run_experiments(curated, matchup, jobs=jobs)
        wall[jobs] = time.perf_counter() - t0
    out.update({"matchup_20_bouts_2_cores_s": round(wall[2], 2),
                "matchup_20_bouts_1_core_s": round(wall[1], 2),
                "matchup_speedup": round(wall[1] / wall[2], 2)})
    return out


def bench_engines(curated: Path, n_states: int = 1000, seeds: int = 10) -> dict[str, Any]:
    """The full check that the engines play one game: ``n_states`` states from real bouts,
    each searched at horizons 1, 2 and 3 s with the styles' beam and at full width (one
    configuration per state, in turn): the same value within 1e-9 and the same move; and
    ``seeds`` whole bouts whose files are the same bytes."""
    from planner.bouts import write_bout

    if not (curated / "action_graph.parquet").exists():
        return {"note": "run `make run` first: the engine check needs the default tables"}
    params, cfg = _config(curated.parents[1])
    lib, rules = load_library(curated), load_rules(cfg)
    states: list[State] = []
    for seed, (a, b) in enumerate([("long", "short"), ("infighter", "outboxer"),
                                   ("short", "short"), ("long", "long")] * 4):
        states += bout_states(lib, cfg, a, b, 30.0, seed)
    states = states[:n_states]
    configs = [(h, beam) for h in (1.0, 2.0, 3.0) for beam in (None, FULL)]
    pairs = {}
    for h, beam in configs:
        st = _with(style(cfg, "short"), h, beam)
        pairs[(h, beam)] = (BoutGame(lib, (st, st), rules), CompiledPlanner(lib, (st, st), rules))
    worst, moves_differ = 0.0, 0
    for k, s in enumerate(states):
        game, fast = pairs[configs[k % len(configs)]]
        game.for_decision(s)
        ref = Searcher(game, order=game.order).search(s, 64)
        got = fast.run(s, nodes=0, deepening=False)
        worst = max(worst, abs(got.value - ref.value))
        moves_differ += got.label != ref.move.label
    same_files = 0
    blend = float((params.get("graph") or {}).get("blend_s", 0.1))
    for seed in range(seeds):
        files = []
        for engine in ("reference", "compiled"):
            bout = run_bout(lib, (style(cfg, "long"), style(cfg, "short")), rules, 20.0, seed,
                            engine=engine)
            with tempfile.TemporaryDirectory() as tmp:
                write_bout(bout, Path(tmp), curated.parents[0] / "raw", curated, blend)
                files.append({p: (Path(tmp) / p).read_bytes()
                              for p in ("bout.parquet", "A.bvh", "B.bvh")})
        same_files += files[0] == files[1]
    return {"states_checked": len(states), "max_value_difference": worst,
            "moves_differing": moves_differ, "bouts_checked": seeds,
            "bouts_byte_identical": same_files}


if __name__ == "__main__":  # python -m bench.planner: the full engine check alone
    print(json.dumps(bench_engines(Path(__file__).resolve().parents[1] / "data" / "curated"),
                     indent=2))
