"""Synthetic takes run through the real stage functions in one process: the yardstick of the
quality grid (``bench/quality_grid.py``) and the labelled repertoire the label suggester
learns from (``pipeline/suggest.py``).

``synthetic_world`` generates takes with the generator of ``ringside synth`` into a folder,
ingests them and computes their features exactly as the ``ingest`` and ``features`` stages
do, so what is measured on them is what the pipeline does.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from pipeline.features import take_features
from pipeline.ingest import ingest_one
from pipeline.synth.generate import generate


@dataclass(frozen=True)
class SyntheticWorld:
    """Generated takes with everything the stages and the metrics read, keyed by take id."""

    features: dict[str, pd.DataFrame]
    frames: dict[str, pd.DataFrame]
    fps: dict[str, float]
    truth: pd.DataFrame
    truth_responses: pd.DataFrame
    seed_labels: pd.DataFrame


def synthetic_world(synth: Mapping[str, Any], folder: Path, *, seed: int, takes: int,
                    seconds: float, fps: float, labels_per_class: int = 3) -> SyntheticWorld:
    """Generate ``takes`` takes of ``seconds`` at ``fps`` from ``seed`` (every other number
    from ``synth``, params.yaml's section) under ``folder``, ingest them, add features."""
    cfg = copy.deepcopy(dict(synth))
    cfg.update(seed=int(seed), takes=int(takes), seconds=float(seconds), fps=float(fps),
               seed_labels_per_class=int(labels_per_class))
    raw, interim, labels = Path(folder) / "raw", Path(folder) / "frames", Path(folder) / "labels"
    for p in (raw, interim, labels):
        p.mkdir(parents=True, exist_ok=True)
    ids = generate(cfg, raw, labels)
    feats, frames, rates, truth, responses = {}, {}, {}, [], []
    for tid in ids:
        ingest_one(raw / tid, interim)
        frames[tid] = pd.read_parquet(interim / f"{tid}.parquet")
        table = take_features(frames[tid])
        feats[tid] = table.to_pandas()
        rates[tid] = float(table.schema.metadata[b"fps"])
        truth.append(pd.read_parquet(raw / tid / "truth.parquet"))
        responses.append(pd.read_parquet(raw / tid / "truth_responses.parquet"))
    return SyntheticWorld(feats, frames, rates, pd.concat(truth, ignore_index=True),
                          pd.concat(responses, ignore_index=True),
                          pd.read_parquet(labels / "seed_labels.parquet"))
