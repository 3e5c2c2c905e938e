"""Quality that generalises: the metrics over a grid of synthetic worlds nobody tuned on.

Seeds x capture lengths x frame rates; every cell generates its takes (90-s takes, 2 for 3
minutes, 6 for 9), runs the real stage functions in this process (segment, cluster with the
label suggester, interactions) for 0, 1 and 3 labels per class, and scores them against the
truth with ``pipeline.metrics``. Reports every cell, the mean and the worst case.

    python -m bench.quality_grid                      # the full grid, into bench/quality_grid.json
    QUALITY_SEEDS=31164 QUALITY_MINUTES=3 QUALITY_FPS=60 python -m bench.quality_grid
    QUALITY_SEEDS=763153,127998 QUALITY_OUT=/tmp/fresh.json python -m bench.quality_grid
    QUALITY_TAKE_S=60 QUALITY_MINUTES=3 QUALITY_FPS=120 python -m bench.quality_grid  # 3 x 60 s
"""

from __future__ import annotations

import dataclasses
import json
import os
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.actions import build_actions
from pipeline.config import Config, load_config
from pipeline.interactions import take_responses
from pipeline.labels import first_per_label
from pipeline.metrics import evaluate, interaction_quality
from pipeline.rehearsal import SyntheticWorld, synthetic_world
from pipeline.stages import segment_all, suggester_of
from pipeline.suggest import LabelSuggester

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).resolve().parent / "quality_grid.json"
# Drawn with secrets.randbelow(10**6) when the grid was written; nothing was tuned on them.
SEEDS = (31164, 954562, 330337, 613371, 51310)
MINUTES = (3, 9)
FPS = (60, 120)
TAKE_S = 90.0
# The goals, all on the worst case; "min" goals are floors, "max" ceilings.
GOALS = {"boundary_f1": ("min", 0.95), "hungarian_0": ("min", 0.85),
         "label_accuracy_3": ("min", 0.93), "label_accuracy_1": ("min", 0.88),
         "pairs_found": ("min", 0.92), "defense_named_right": ("min", 0.93),
         "median_delay_error_s": ("max", 0.03)}


def score_world(cfg: Config, world: SyntheticWorld, suggester: LabelSuggester | None,
                margin_s: float = 0.1) -> dict[str, Any]:
    """One world's figures: boundary F1 and Hungarian accuracy with no labels, label accuracy
    with 1 and 3 per class, and the attack/answer pairing with 3 per class."""
    fps = float(np.median(list(world.fps.values())))
    out: dict[str, Any] = {}
    acts_3 = segs_3 = subset_3 = None
    for k in (0, 1, 3):
        subset = first_per_label(world.seed_labels, k)
        segs = segment_all(world.features, world.fps, subset, cfg.segment)
        acts = build_actions(world.features, world.frames, segs, subset, cfg.cluster,
                             cfg.taxonomy, world.fps, suggester)
        e = evaluate(acts, world.truth, fps, margin_s)
        if k == 0:
            out["boundary_f1"] = e["boundary_f1"]
            out["hungarian_0"] = e["hungarian_accuracy"]
            # The clusterer alone (no suggester): what the metric was before suggestions.
            plain = build_actions(world.features, world.frames, segs, subset, cfg.cluster,
                                  cfg.taxonomy, world.fps, None)
            out["hungarian_0_unsupervised"] = evaluate(plain, world.truth, fps,
                                                       margin_s)["hungarian_accuracy"]
        else:
            out[f"label_accuracy_{k}"] = e["label_accuracy"]
            out[f"hungarian_{k}"] = e["hungarian_accuracy"]
        if k == 3:
            acts_3, segs_3, subset_3 = acts, segs, subset
    q = _pairing(acts_3, world, cfg)
    out["pairs_found"] = q["pairs_found_share"]
    out["defense_named_right"] = q["defense_named_right_share"]
    out["median_delay_error_s"] = q["median_delay_error_s"]
    # The committee changes confidences only, so only what interactions keep: its pairs.
    committee = dataclasses.replace(cfg.cluster, suggest=dataclasses.replace(
        cfg.cluster.suggest, committee=True))
    acts_c = build_actions(world.features, world.frames, segs_3, subset_3, committee,
                           cfg.taxonomy, world.fps, suggester)
    out["pairs_found_committee"] = _pairing(acts_c, world, cfg)["pairs_found_share"]
    return out


def _pairing(acts: pd.DataFrame, world: SyntheticWorld, cfg: Config) -> dict[str, Any]:
    """The attack/answer pairing of ``acts`` (every take) against the generator's truth."""
    parts = [take_responses(a, world.frames[t], cfg.interactions)
             for t, a in acts.groupby("take_id", sort=True)]
    return interaction_quality(pd.concat(parts, ignore_index=True), world.truth_responses)


def quality_grid(cfg: Config, seeds: tuple[int, ...] = SEEDS, minutes: tuple[int, ...] = MINUTES,
                 fps: tuple[int, ...] = FPS, progress: Any = print, take_s: float = TAKE_S
                 ) -> dict[str, Any]:
    """Every cell's figures, then the mean and the worst case of each and the goals met
    (each cell's minutes cut into takes of about ``take_s``)."""
    suggester = suggester_of(cfg)
    cells = []
    for seed in seeds:
        for m in minutes:
            for rate in fps:
                t0 = time.perf_counter()
                with tempfile.TemporaryDirectory(prefix="ringside-grid-") as tmp, \
                        warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    takes = max(1, int(round(m * 60 / take_s)))
                    world = synthetic_world(cfg.document["synth"], Path(tmp), seed=seed,
                                            takes=takes, seconds=m * 60 / takes, fps=rate)
                    cell = {"seed": seed, "minutes": m, "fps": rate, "takes": takes,
                            **score_world(cfg, world, suggester, cfg.metrics.boundary_margin_s)}
                cell["seconds"] = round(time.perf_counter() - t0, 1)
                cells.append(cell)
                if progress:
                    progress(json.dumps(cell))
    return summarise(cells)


def summarise(cells: list[dict[str, Any]]) -> dict[str, Any]:
    keys = [k for k in cells[0] if k not in ("seed", "minutes", "fps", "takes", "seconds")]
    mean, worst = {}, {}
    for k in keys:
        vals = [c[k] for c in cells if c[k] is not None]
        mean[k] = round(float(np.mean(vals)), 4)
        sense = GOALS.get(k, ("min", None))[0]
        worst[k] = round(float(max(vals) if sense == "max" else min(vals)), 4)
    met = {k: (worst[k] >= g if sense == "min" else worst[k] <= g)
           for k, (sense, g) in GOALS.items()}
    return {"cells": cells, "mean": mean, "worst": worst,
            "goals": {k: list(v) for k, v in GOALS.items()}, "goals_met": met}


def _ints(name: str, default: tuple[int, ...]) -> tuple[int, ...]:
    raw = os.environ.get(name, "")
    return tuple(int(x) for x in raw.split(",") if x) or default


def main() -> None:
    from rich.console import Console
    from rich.table import Table

    cfg = load_config(ROOT / "params.yaml")
    result = quality_grid(cfg, _ints("QUALITY_SEEDS", SEEDS), _ints("QUALITY_MINUTES", MINUTES),
                          _ints("QUALITY_FPS", FPS),
                          take_s=float(os.environ.get("QUALITY_TAKE_S", TAKE_S)))
    out = Path(os.environ.get("QUALITY_OUT", OUT))
    out.write_text(json.dumps(result, indent=2) + "\n")
    table = Table(title="quality grid: mean and worst case")
    for col in ("figure", "mean", "worst", "goal", "met"):
        table.add_column(col)
    for k in result["mean"]:
        goal = GOALS.get(k)
        table.add_row(k, str(result["mean"][k]), str(result["worst"][k]),
                      f"{'>=' if goal and goal[0] == 'min' else '<='} {goal[1]}" if goal else "",
                      str(result["goals_met"].get(k, "")))
    Console().print(table)
    print(f"written to {out}")


if __name__ == "__main__":
    main()
