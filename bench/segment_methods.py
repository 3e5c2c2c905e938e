"""Segmentation method comparison on synthetic takes (how the detector was chosen).

Runs the activity-minima detector and ruptures' KernelCPD (rbf kernel, PELT search, on the
same activity signal and on the upper-body velocity features) on the first takes of the
default data, and prints boundary F1 at +-0.1 s and time per take.
    python -m bench.segment_methods [--takes 2]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd
import ruptures as rpt
import yaml

from pipeline.features import velocity_columns
from pipeline.metrics import evaluate
from pipeline.segmentation import BoundaryDetector, activity_signal
from pipeline.stages import load_features


def _segments(take_id: str, fighter: str, bounds: list[int], n: int, fps: float) -> pd.DataFrame:
    starts = [0, *bounds]
    return pd.DataFrame({"take_id": take_id, "fighter": fighter, "start_frame": starts,
                         "end_frame": [*bounds, n], "cluster_id": 0, "label": "x",
                         "start_t": np.array(starts) / fps})


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--takes", type=int, default=2)
    parser.add_argument("--interim", type=Path, default=Path("data/interim"))
    parser.add_argument("--raw", type=Path, default=Path("data/raw"))
    args = parser.parse_args()
    params = yaml.safe_load(Path("params.yaml").read_text())
    cfg = params["segment"]
    feats, fps_by_take = load_features(args.interim)
    takes = sorted(feats)[: args.takes]
    truth = pd.concat([pd.read_parquet(args.raw / t / "truth.parquet") for t in takes])
    results = {}
    methods = {
        "activity_minima": None,
        "kernelcpd_activity_pen1": ("activity", 1.0),
        "kernelcpd_activity_pen3": ("activity", 3.0),
        "kernelcpd_velocities_pen1": ("velocities", 1.0),
        "kernelcpd_velocities_pen0.2": ("velocities", 0.2),
    }
    for name, spec in methods.items():
        parts, elapsed = [], 0.0
        for t in takes:
            fps = fps_by_take[t]
            for fighter, f in feats[t].groupby("fighter"):
                f = f.sort_values("frame").reset_index(drop=True)
                signal = activity_signal(f, **cfg["activity"])
                t0 = time.perf_counter()
                if spec is None:
                    det = {k: v for k, v in cfg.items() if k != "activity"}
                    bounds = BoundaryDetector(fps=fps, **det).fit(signal).boundaries_.tolist()
                else:
                    kind, pen = spec
                    x = signal[:, None] if kind == "activity" else f[velocity_columns()].to_numpy()
                    x = (x - x.mean(0)) / (x.std(0) + 1e-9)
                    algo = rpt.KernelCPD(kernel="rbf", min_size=int(0.15 * fps)).fit(x)
                    bounds = [b for b in algo.predict(pen=pen) if b < len(f)]
                elapsed += time.perf_counter() - t0
                parts.append(_segments(t, str(fighter), bounds, len(f), fps))
        m = evaluate(pd.concat(parts), truth, float(np.median(list(fps_by_take.values()))))
        results[name] = {"boundary_f1": m["boundary_f1"], "precision": m["boundary_precision"],
                         "recall": m["boundary_recall"],
                         "seconds_per_take": round(elapsed / len(takes), 3)}
        print(name, results[name], flush=True)
    Path("bench").mkdir(exist_ok=True)
    (Path("bench") / "segment_methods.json").write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
