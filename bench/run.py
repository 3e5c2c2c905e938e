"""`make bench`: speed figures, each a ratio against a baseline measured in the same run.

Writes bench/results.json and prints a table. Every figure is the median of several runs.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from bench.app import bench_app
from bench.crowd import bench_crowd
from bench.feet import bench_feet
from bench.fixtures import SHARED_REAL, irregular_boxing_file, long_boxing_file
from bench.planner import bench_bouts, bench_engines, bench_planner
from pipeline.bvh import BVHWarning, read_bvh

RESULTS = Path(__file__).resolve().parent / "results.json"
CURATED = Path(__file__).resolve().parents[1] / "data" / "curated"
console = Console()


def median_time(fn: Callable[[], object], runs: int) -> tuple[float, list[float]]:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times


def ours(path: Path) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BVHWarning)
        return read_bvh(path).positions()


def pybvh_positions(path: Path) -> np.ndarray:
    import pybvh

    return pybvh.read_bvh_file(path).joint_positions()


def bvhio_positions(path: Path) -> np.ndarray:
    import bvhio

    root = bvhio.readAsHierarchy(str(path))
    joints = [j for j, _, _ in root.layout()]
    out = np.empty((len(root.Keyframes), len(joints), 3))
    for f in range(out.shape[0]):
        root.loadPose(f)
        out[f] = [tuple(j.PositionWorld) for j in joints]
    return out


# VmHWM, not ru_maxrss: Linux carries ru_maxrss over from the forking parent across exec.
_PEAK_SCRIPT = """
import sys, warnings
from pipeline.bvh import read_bvh
def status_kb(key):
    for line in open('/proc/self/status'):
        if line.startswith(key):
            return int(line.split()[1])
warnings.simplefilter('ignore')
read_bvh(sys.argv[2]).positions()  # load the libraries' code pages before the baseline
base = status_kb('VmRSS:')
p = read_bvh(sys.argv[1]).positions()
print(max(status_kb('VmHWM:') - base, 0) * 1024, p.nbytes)
"""


def peak_memory(path: Path) -> tuple[int, int]:
    """Peak resident memory added by read + positions of ``path``, in a fresh process that
    first reads a small file, so library code paged in on first use is not counted."""
    root = Path(__file__).resolve().parents[1]
    warm = SHARED_REAL / "dataset-1_punch_normal_001.bvh"
    out = subprocess.run([sys.executable, "-c", _PEAK_SCRIPT, str(path), str(warm)], check=True,
                         capture_output=True, text=True, cwd=root).stdout.split()
    return int(out[0]), int(out[1])


def bench_bvh(runs: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        long_file = long_boxing_file(Path(tmp) / "boxing_x10.bvh")
        ours(long_file)  # warm imports and thread pools before timing
        t_ours, _ = median_time(lambda: ours(long_file), runs)
        t_pybvh, _ = median_time(lambda: pybvh_positions(long_file), max(3, runs // 2))
        assert np.allclose(ours(long_file), pybvh_positions(long_file), atol=1e-6)
        # The same frames spaced irregularly line by line, timed side by side with pybvh.
        odd_file = irregular_boxing_file(Path(tmp) / "boxing_x10_irregular.bvh")
        assert np.array_equal(read_bvh(odd_file).frames, read_bvh(long_file).frames)
        # Interleaved, so a busy machine slows both readers alike.
        pairs = [(median_time(lambda: ours(odd_file), 1)[0],
                  median_time(lambda: pybvh_positions(odd_file), 1)[0]) for _ in range(runs)]
        t_odd = statistics.median(p[0] for p in pairs)
        t_odd_pybvh = statistics.median(p[1] for p in pairs)
        peaks = [peak_memory(long_file) for _ in range(5)]
        peak, pos_bytes = int(statistics.median(p for p, _ in peaks)), peaks[0][1]
        size = long_file.stat().st_size
        frames = read_bvh(long_file).n_frames
    boxing = SHARED_REAL / "Boxing_Toes.bvh"
    t_small, _ = median_time(lambda: ours(boxing), runs)
    t_bvhio, _ = median_time(lambda: bvhio_positions(boxing), 3)
    limit = 3 * pos_bytes + size
    return {
        "long_file_frames": frames,
        "ours_long_s": round(t_ours, 4),
        "pybvh_long_s": round(t_pybvh, 4),
        "speedup_vs_pybvh": round(t_pybvh / t_ours, 2),
        "speedup_vs_pybvh_goal": 3.0,
        "ours_irregular_s": round(t_odd, 4),
        "pybvh_irregular_s": round(t_odd_pybvh, 4),
        "speedup_vs_pybvh_irregular": round(t_odd_pybvh / t_odd, 2),
        "ours_boxing_s": round(t_small, 4),
        "bvhio_boxing_s": round(t_bvhio, 4),
        "speedup_vs_bvhio": round(t_bvhio / t_small, 1),
        "speedup_vs_bvhio_goal": 50.0,
        "peak_memory_mb": round(peak / 2**20, 1),
        "peak_memory_runs_mb": [round(p / 2**20, 1) for p, _ in peaks],
        "peak_memory_limit_mb": round(limit / 2**20, 1),
        "peak_memory_share_of_limit": round(peak / limit, 3),
    }


def bench_synth(runs: int) -> dict:
    """Generating 10 minutes of paired capture at 60 fps (one take), goal under 20 s."""
    import copy

    import yaml

    from pipeline.synth.generate import generate

    root = Path(__file__).resolve().parents[1]
    cfg = copy.deepcopy(yaml.safe_load((root / "params.yaml").read_text())["synth"])
    cfg.update(takes=1, seconds=600, fps=60)
    with tempfile.TemporaryDirectory() as tmp:
        t, times = median_time(lambda: generate(cfg, Path(tmp) / "raw", None), runs)
    return {"paired_capture_s": 600, "fps": 60, "generate_s": round(t, 3),
            "generate_runs_s": [round(x, 3) for x in times], "goal_s": 20.0,
            "times_faster_than_real_time": round(600 / t, 1)}


def bench_actions(runs: int) -> dict:
    """features + segment + cluster on 10 and 20 minutes of paired 60 fps capture."""
    import copy

    import yaml

    from pipeline.ingest import ingest
    from pipeline.stages import run_cluster, run_features, run_segment
    from pipeline.synth.generate import generate

    root = Path(__file__).resolve().parents[1]
    params = yaml.safe_load((root / "params.yaml").read_text())
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for minutes in (10, 20):
            d = Path(tmp) / f"m{minutes}"
            cfg = copy.deepcopy(params["synth"])
            cfg.update(takes=1, seconds=60 * minutes, fps=60)
            generate(cfg, d / "raw", d / "labels")
            ingest(d / "raw", d / "interim")

            def once(d: Path = d) -> None:
                run_features(d / "interim")
                run_segment(d / "interim", d / "labels", params["segment"])
                run_cluster(d / "interim", d / "labels", d / "curated", params["cluster"],
                            params["taxonomy"])

            t, times = median_time(once, runs)
            out[f"minutes_{minutes}_s"] = round(t, 3)
            out[f"minutes_{minutes}_runs_s"] = [round(x, 3) for x in times]
    out["goal_10_min_s"] = 30.0
    out["ratio_20_to_10"] = round(out["minutes_20_s"] / out["minutes_10_s"], 3)
    out["ratio_goal"] = 2.3
    return out


def bench_pipeline() -> dict:
    """`dvc repro` of the default data in a throwaway copy of the repository, stage by stage."""
    import shutil

    root = Path(__file__).resolve().parents[1]
    bin_dir = Path(sys.executable).parent
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}",
           "GIT_AUTHOR_NAME": "b", "GIT_AUTHOR_EMAIL": "b@b", "GIT_COMMITTER_NAME": "b",
           "GIT_COMMITTER_EMAIL": "b@b"}
    stages = ["synth", "ingest", "labels", "features", "segment", "cluster", "interactions",
              "graph", "metrics"]
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        repo = Path(tmp) / "repo"
        files = subprocess.run(["git", "ls-files"], cwd=root, capture_output=True, text=True,
                               check=True).stdout.split()
        for f in files:
            if f != "dvc.lock" and (root / f).is_file():
                (repo / f).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(root / f, repo / f)
        for cmd in (["git", "init", "-q"], ["git", "add", "-A"], ["git", "commit", "-qm", "b"],
                    [str(bin_dir / "ringside"), "labels", "--init"]):
            subprocess.run(cmd, cwd=repo, env=env, check=True, capture_output=True)
        total = 0.0
        for stage in stages:
            t0 = time.perf_counter()
            subprocess.run([str(bin_dir / "dvc"), "repro", "-s", stage], cwd=repo, env=env,
                           check=True, capture_output=True)
            out[f"{stage}_s"] = round(time.perf_counter() - t0, 2)
            total += out[f"{stage}_s"]
    out["total_s"] = round(total, 2)
    out["goal_s"] = 180.0
    return out


def bench_quality() -> dict:
    """The quality grid (bench/quality_grid.py); every cell in bench/quality_grid.json."""
    from bench.quality_grid import OUT, quality_grid
    from pipeline.config import load_config

    result = quality_grid(load_config(Path(__file__).resolve().parents[1] / "params.yaml"),
                          progress=None)
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    return {"mean": result["mean"], "worst": result["worst"], "goals_met": result["goals_met"]}


def bench_effort() -> dict:
    """The annotation effort loop (bench/annotation_effort.py), its curve in docs/."""
    from bench.annotation_effort import OUT, PLOT, effort, effort_html
    from pipeline.config import load_config
    from pipeline.io import atomic_writer

    result = effort(load_config(Path(__file__).resolve().parents[1] / "params.yaml"))
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    with atomic_writer(PLOT, "w") as fh:
        fh.write(effort_html(result))
    return {k: v for k, v in result.items() if k.startswith("reviewed_to_")}


def main() -> None:
    runs = int(os.environ.get("BENCH_RUNS", "7"))
    results: dict = {"machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0]},
                     "runs": runs}
    # BENCH_ONLY=planner,bouts,engines runs those groups and keeps the others' last figures.
    only = {g for g in os.environ.get("BENCH_ONLY", "").split(",") if g}
    if only and RESULTS.exists():
        results = {**json.loads(RESULTS.read_text()), **results}
    groups: list[tuple[str, str, Callable[[], dict]]] = [
        ("bvh", "BVH read + positions", lambda: bench_bvh(runs)),
        ("synth", "synthetic generator, 10 minutes at 60 fps",
         lambda: bench_synth(max(3, runs // 2))),
        ("actions", "features + segment + cluster, 10 and 20 minutes", lambda: bench_actions(3)),
        ("pipeline", "dvc repro of the default data, stage by stage", bench_pipeline),
        ("app", "annotation app: j presses and frame steps (AppTest and a browser)",
         lambda: bench_app(Path(__file__).resolve().parents[1] / "data", 9)),
        ("planner", "planner: both engines, decisions at 1-3 s, alpha-beta over whole bouts",
         lambda: bench_planner(5, CURATED)),
        ("bouts", "bouts: a 60-s long-versus-long bout, a matchup of 20 bouts",
         lambda: bench_bouts(3, CURATED)),
        ("engines", "both engines on 1,000 states and 10 whole bouts",
         lambda: bench_engines(CURATED)),
        ("feet", "feet: contact speed, skating, junctions, torsos, bvhio, with and without locks",
         lambda: bench_feet(max(3, runs // 2))),
        ("quality", "quality grid: 5 unseen seeds x 3, 9 minutes x 60, 120 fps",
         bench_quality),
        ("effort", "simulated annotator: least confident first against random",
         bench_effort),
        ("crowd", "a 64-fighter x 30-s crowd and 20 bouts on 1 and 2 Dask workers",
         lambda: bench_crowd(CURATED)),
    ]
    for name, what, fn in groups:
        if not only or name in only:
            with console.status(what):
                results[name] = fn()
            # After every group: a later group that fails keeps the figures already measured.
            RESULTS.write_text(json.dumps(results, indent=2, sort_keys=True) + "\n")
    table = Table(title="Ringside bench (medians)")
    table.add_column("figure")
    table.add_column("value", justify="right")
    for group, _, _ in groups:
        for key, value in results.get(group, {}).items():
            table.add_row(f"{group}.{key}", str(value))
    console.print(table)
    console.print(f"written to {RESULTS}")


if __name__ == "__main__":
    main()
