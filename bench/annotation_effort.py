"""Annotation effort, measured: a simulated annotator works through the review-next list.

The annotator is the generator's truth. Each round it takes 10 segments nobody has labelled
yet, in the app's review-next order (the least confident of each cluster first), least
confident first alone or in a random order (three of them, the median compared), and labels
each as a careful annotator would: the true action under the segment's middle, with its true
start and end (so a wrong boundary is corrected too). Then the segment and cluster stages run
again (annotators' boundaries win, their labels propagate) and the frame label accuracy of
the table is measured. Suggestions never count: before the first round the accuracy is 0.

    python -m bench.annotation_effort     # bench/annotation_effort.json, docs/annotation_effort.html
"""

from __future__ import annotations

import dataclasses
import json
import os
import tempfile
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.actions import build_actions
from pipeline.config import Config, load_config
from pipeline.labels import LABEL_COLUMNS, review_next
from pipeline.metrics import evaluate
from pipeline.rehearsal import SyntheticWorld, synthetic_world
from pipeline.stages import segment_all, suggester_of
from pipeline.suggest import LabelSuggester

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).resolve().parent / "annotation_effort.json"
PLOT = ROOT / "docs" / "annotation_effort.html"
SEED = 613371  # one of the quality grid's seeds nobody tuned on (the loop was tried on 777)
BATCH = 10
TARGETS = (0.95, 0.98)


def _truth_under(world: SyntheticWorld, row: pd.Series) -> dict[str, Any]:
    """The true action under the middle of one segment, as a labelled range."""
    tr = world.truth[(world.truth["take_id"] == row["take_id"])
                     & (world.truth["fighter"] == row["fighter"])]
    mid = 0.5 * (row["start_t"] + row["end_t"])
    hit = tr[(tr["start_t"] <= mid) & (tr["end_t"] > mid)].iloc[0]
    return {"take_id": row["take_id"], "fighter": row["fighter"], "start_t": float(hit["start_t"]),
            "end_t": float(hit["end_t"]), "label": str(hit["label"]), "annotator": "oracle"}


def annotate(cfg: Config, world: SyntheticWorld, order: str, suggester: LabelSuggester | None,
             *, batch: int = BATCH, target: float = max(TARGETS), max_rounds: int = 200,
             seed: int = 0) -> list[dict[str, Any]]:
    """The curve of one order (``review_next``, ``least_confident`` or ``random``): after
    every round, the segments reviewed, how many of them were wrong (corrections) and the
    frame accuracy."""
    rng = np.random.default_rng(seed)
    fps = float(np.median(list(world.fps.values())))
    labels = pd.DataFrame({c: pd.Series(dtype="float64" if c.endswith("_t") else "object")
                           for c in LABEL_COLUMNS})
    curve = [{"reviewed": 0, "corrections": 0, "accuracy": 0.0}]
    reviewed = corrections = 0
    for _ in range(max_rounds):
        segs = segment_all(world.features, world.fps, labels, cfg.segment)
        acts = build_actions(world.features, world.frames, segs, labels, cfg.cluster,
                             cfg.taxonomy, world.fps, suggester)
        if reviewed:
            accuracy = evaluate(acts, world.truth, fps)["label_accuracy"]
            curve.append({"reviewed": reviewed, "corrections": corrections,
                          "accuracy": accuracy})
            if accuracy >= target:
                break
        todo = acts[acts["label_source"] != "human"]
        if todo.empty:
            break
        if order == "review_next":
            picked = review_next(todo).head(batch)
        elif order == "least_confident":
            picked = todo.sort_values(["confidence", "take_id", "fighter", "start_t"]).head(batch)
        else:
            picked = todo.iloc[rng.permutation(len(todo))[:batch]]
        new = [_truth_under(world, r) for _, r in picked.iterrows()]
        corrections += sum(n["label"] != r["label"] for n, (_, r) in
                           zip(new, picked.iterrows(), strict=True))
        reviewed += len(new)
        labels = pd.concat([labels, pd.DataFrame(new)], ignore_index=True).drop_duplicates(
            ["take_id", "fighter", "start_t", "end_t"], keep="last", ignore_index=True)
    return curve


def needed(curve: list[dict[str, Any]], target: float) -> int | None:
    """Segments reviewed until the accuracy first reached ``target`` (None: never)."""
    return next((p["reviewed"] for p in curve if p["accuracy"] >= target), None)


def with_committee(cfg: Config, on: bool) -> Config:
    """``cfg`` with ``cluster.suggest.committee`` set to ``on``."""
    suggest = dataclasses.replace(cfg.cluster.suggest, committee=on)
    return dataclasses.replace(cfg, cluster=dataclasses.replace(cfg.cluster, suggest=suggest))


# The orders compared: the app's review-next list (the least confident of each cluster
# first, ``pipeline.labels.review_next``), least confident first alone (without and with the
# suggester's committee doubt, cluster.suggest.committee, on by default), and random.
ORDERS = {"review_next": ("review_next", True), "least_confident": ("least_confident", False),
          "least_confident_committee": ("least_confident", True), "random": ("random", False)}
RATIOS = ("review_next", "least_confident", "least_confident_committee")
RANDOM_ORDERS = 3


def effort(cfg: Config, *, seed: int = SEED, takes: int = 1, seconds: float = 60.0,
           fps: float = 60.0) -> dict[str, Any]:
    suggester = suggester_of(cfg)
    with tempfile.TemporaryDirectory(prefix="ringside-effort-") as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        world = synthetic_world(cfg.document["synth"], Path(tmp), seed=seed, takes=takes,
                                seconds=seconds, fps=fps, labels_per_class=0)
        curves = {name: annotate(with_committee(cfg, committee), world, order, suggester,
                                 seed=seed)
                  for name, (order, committee) in ORDERS.items()}
        # One random order is luck: the baseline is the median of RANDOM_ORDERS of them.
        randoms = [curves["random"]] + [
            annotate(with_committee(cfg, False), world, "random", suggester, seed=seed + i)
            for i in range(1, RANDOM_ORDERS)]
    out: dict[str, Any] = {"seed": seed, "takes": takes, "seconds": seconds, "fps": fps,
                           "batch": BATCH, "curves": curves}
    for t in TARGETS:
        runs = [needed(c, t) for c in randoms]
        rnd = float(np.median(runs)) if None not in runs else None
        row: dict[str, Any] = {name: needed(c, t) for name, c in curves.items()}
        row["random"], row["random_orders"] = rnd, runs
        for name in RATIOS:
            row[f"{name}_ratio"] = round(row[name] / rnd, 3) if row[name] and rnd else None
        out[f"reviewed_to_{round(t * 100)}"] = row
    return out


def effort_html(result: dict[str, Any]) -> str:
    import plotly.graph_objects as go

    fig = go.Figure()
    for order, colour in (("review_next", "#1e8449"), ("least_confident", "#c0392b"),
                          ("least_confident_committee", "#e67e22"),
                          ("random", "#2471a3")):
        c = result["curves"][order]
        fig.add_trace(go.Scatter(x=[p["reviewed"] for p in c], y=[p["accuracy"] for p in c],
                                 mode="lines+markers", name=order.replace("_", " "),
                                 line={"color": colour}))
    for t in TARGETS:
        fig.add_hline(y=t, line_dash="dot", annotation_text=f"{t:.0%}")
    fig.update_layout(title=f"Frame label accuracy against segments reviewed (batches of "
                            f"{result['batch']}; seed {result['seed']}, {result['takes']} x "
                            f"{result['seconds']:.0f} s at {result['fps']:.0f} fps)",
                      xaxis_title="segments reviewed by the annotator",
                      yaxis_title="frame label accuracy", yaxis={"range": [0, 1.01]})
    # plotly.js from its CDN: the page lives in docs/ (git), where 4.6 MB of script is too much
    return fig.to_html(include_plotlyjs="cdn", full_html=True, div_id="annotation_effort")


def main() -> None:
    from pipeline.io import atomic_writer

    cfg = load_config(ROOT / "params.yaml")
    result = effort(cfg, seed=int(os.environ.get("EFFORT_SEED", SEED)))
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    with atomic_writer(PLOT, "w") as fh:
        fh.write(effort_html(result))
    for t in TARGETS:
        print(f"to {t:.0%}: {result[f'reviewed_to_{round(t * 100)}']}")
    print(f"written to {OUT} and {PLOT}")


if __name__ == "__main__":
    main()
