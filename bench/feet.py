"""The `feet` bench group: do bouts keep planted feet planted (issue #19's goals)?

On the default tables and, with ``FEET_SEEDS`` (e.g. ``FEET_SEEDS=777`` or ``777:120``, a
synthetic seed and a frame rate), on tables built from fresh synthetic takes: each bout of
``bouts.list`` (and ``FEET_BOUT_SEEDS`` more seeds of each matchup) is stitched with and
without foot locking and measured against its source takes:

- the toes' horizontal speed while within ``export.feet.floor_m`` of the floor (p50, p95)
  and the skate metric, bout against sources (goal: p95 within 1.1x, median no worse);
- joint speed at the junctions (the frames around each step start) against the fastest
  joint of the source takes (goal: under it);
- the two fighters' torsos (1st percentile of their horizontal distance; goal > 0.2 m);
- the written BVH read back by bvhio (positions within 1e-3 of ours);
- the time locking adds to stitching (median of runs, against stitching alone in the same run).

``python -m bench.feet`` runs the group alone and prints it.
"""

from __future__ import annotations

import json
import os
import statistics
import tempfile
import time
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from bench.fixtures import synthetic_tables
from pipeline.bvh import read_bvh, write_bvh

ROOT = Path(__file__).resolve().parents[1]
TORSO = ("Hips", "Spine1", "Chest", "Neck", "Head")


def bvhio_gap(motion: Any, frames: int = 12) -> float:
    """Largest difference between our positions and bvhio's on ``frames`` frames of the
    written file (in the file's units)."""
    import bvhio

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "A.bvh"
        write_bvh(motion, path)
        ours = read_bvh(path)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            root = bvhio.readAsHierarchy(str(path))
        pos = ours.positions()
        worst = 0.0
        for k in np.linspace(0, ours.n_frames - 1, frames).astype(int):
            root.loadPose(int(k))
            theirs = {j.Name: np.array(j.PositionWorld) for j, _, _ in root.layout()}
            worst = max(worst, max(float(np.abs(theirs[n] - pos[k, i]).max())
                                   for i, n in enumerate(ours.joint_names)))
    return worst


def _speeds_m(motion: Any, scale: float) -> np.ndarray:
    """(F-1, J) joint speeds in m/s."""
    p = motion.positions() * scale
    return np.linalg.norm(np.diff(p, axis=0), axis=2) / motion.frame_time


def measure_bout(bout: Any, data: Path, params: Mapping[str, Any], runs: int) -> dict[str, Any]:
    """Locked and unlocked figures of one bout (both fighters)."""
    from planner.export import stitch_bout

    feet = dict(params["export"]["feet"])
    blend = float(params["graph"]["blend_s"])
    raw, curated = data / "raw", data / "curated"
    out: dict[str, Any] = {}
    times = {True: [], False: []}
    made = {}
    for lock in (False, True):
        for _ in range(runs):
            t0 = time.perf_counter()
            made[lock] = stitch_bout(bout, raw, curated, blend, feet={**feet, "lock": lock})
            times[lock].append(time.perf_counter() - t0)
    torso = {}
    for fighter in ("A", "B"):
        held, free = made[True][fighter], made[False][fighter]
        first = next(iter(held.sources.values()))
        src_max = max(float(_speeds_m(s.motion, s.scale).max()) for s in held.sources.values())
        k = int(round(blend / held.motion.frame_time))  # the blend's frames at this rate
        # Each junction from blend_s before it to the end of its own fade (longer where the
        # pose jumps far: planner.export._fade_frames), so no faded frame is left out.
        near = np.unique(np.concatenate(
            [np.arange(f0 - k, f0 + max(n, k) + 1) for f0, n in held.stitched.fades]
            or [np.zeros(0, dtype=int)]).clip(0, held.motion.n_frames - 2))
        speed = _speeds_m(held.motion, first.scale)[near]
        out[fighter] = {
            "locked": held.feet["bout"], "unlocked": free.feet["bout"],
            "source": held.feet["source"],
            "junction_speed_max_mps": round(float(speed.max()), 3),
            "junction_fastest_joint": held.motion.joint_names[int(speed.max(axis=0).argmax())],
            "junction_speed_max_unlocked_mps": round(float(
                _speeds_m(free.motion, first.scale)[near].max()), 3),
            "source_speed_max_mps": round(src_max, 3),
            "bvhio_max_difference": bvhio_gap(held.motion),
        }
        idx = [held.motion.joint_index(n) for n in TORSO]
        torso[fighter] = held.motion.positions()[:, idx][:, :, [0, 2]] * first.scale
    gap = np.linalg.norm(torso["A"][:, :, None] - torso["B"][:, None], axis=3).min(axis=(1, 2))
    out["torso_distance_p01_m"] = round(float(np.quantile(gap, 0.01)), 3)
    out["stitch_s"] = round(statistics.median(times[False]), 3)
    out["stitch_and_lock_s"] = round(statistics.median(times[True]), 3)
    return out


def summarise(per_bout: dict[str, Any]) -> dict[str, Any]:
    """The goals over every bout and fighter: the worst case of each."""
    fighters = [(b, f, m[f]) for b, m in per_bout.items() for f in ("A", "B")]

    def worst(key: str, which: str) -> float:
        return round(max(x[which][key] / max(x["source"][key], 1e-9) for _, _, x in fighters), 3)

    return {
        "p95_ratio_locked_worst": worst("contact_speed_p95", "locked"),
        "p95_ratio_unlocked_worst": worst("contact_speed_p95", "unlocked"),
        "p50_ratio_locked_worst": worst("contact_speed_p50", "locked"),
        "skate_ratio_locked_worst": worst("skate_mps", "locked"),
        "skate_ratio_unlocked_worst": worst("skate_mps", "unlocked"),
        "junction_over_source_max_worst": round(max(
            x["junction_speed_max_mps"] / x["source_speed_max_mps"] for _, _, x in fighters), 3),
        "torso_distance_p01_min_m": min(m["torso_distance_p01_m"] for m in per_bout.values()),
        "bvhio_max_difference": max(x["bvhio_max_difference"] for _, _, x in fighters),
        "lock_time_ratio": round(statistics.median(
            m["stitch_and_lock_s"] / m["stitch_s"] for m in per_bout.values()), 3),
        "goals_met": None,  # filled below
    }


def bench_feet(runs: int = 3) -> dict[str, Any]:
    """The group: the default tables, then each of ``FEET_SEEDS``."""
    from planner.bouts import BoutSpec, bout_specs, play

    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    extra = int(os.environ.get("FEET_BOUT_SEEDS", "1"))
    sets: list[tuple[str, Path | None, int, float]] = [("default", ROOT / "data", 0, 0.0)]
    for item in filter(None, os.environ.get("FEET_SEEDS", "").split(",")):
        seed, _, fps = item.partition(":")
        sets.append((f"seed_{seed}_{fps or '60'}fps", None, int(seed), float(fps or 60)))
    results: dict[str, Any] = {}
    for name, data, seed, fps in sets:
        with tempfile.TemporaryDirectory() as tmp:
            if data is None:
                data = synthetic_tables(Path(tmp), params, seed=seed, fps=fps, takes=3,
                                        seconds=60.0)
            if not (data / "curated" / "action_graph.parquet").exists():
                results[name] = {"note": "run `make run` first: no default tables"}
                continue
            per_bout = {}
            for spec in bout_specs(params):
                for k in range(1 + extra):
                    s = BoutSpec(f"{spec.bout_id}_{k}", spec.a, spec.b, spec.seconds,
                                 spec.seed + 100 * k)
                    bout = play(s, data / "curated", params["planner"])
                    per_bout[s.bout_id] = measure_bout(bout, data, params, runs)
        summary = summarise(per_bout)
        summary["goals_met"] = bool(
            summary["p95_ratio_locked_worst"] <= 1.1 and summary["p50_ratio_locked_worst"] <= 1.0
            and summary["junction_over_source_max_worst"] < 1.0
            and summary["torso_distance_p01_min_m"] > 0.2
            and summary["bvhio_max_difference"] < 1e-3)
        results[name] = {**summary, "bouts": per_bout}
    return results


if __name__ == "__main__":
    print(json.dumps(bench_feet(int(os.environ.get("BENCH_RUNS", "3"))), indent=2))
