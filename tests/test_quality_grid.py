"""The quality grid and the annotation-effort loop on one tiny world (the full runs are
benches: `python -m bench.quality_grid`, `python -m bench.annotation_effort`)."""

from __future__ import annotations

import warnings

import pytest

from bench.annotation_effort import annotate, needed
from bench.quality_grid import GOALS, score_world, summarise
from pipeline.config import load_config
from pipeline.rehearsal import synthetic_world
from pipeline.stages import suggester_of


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    cfg = load_config()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        world = synthetic_world(cfg.document["synth"], tmp_path_factory.mktemp("world"),
                                seed=5, takes=1, seconds=30, fps=60)
    return cfg, world, suggester_of(cfg)


def test_one_cell_scores_every_goal(tiny):
    cfg, world, suggester = tiny
    cell = score_world(cfg, world, suggester)
    assert set(GOALS) <= set(cell)
    assert cell["boundary_f1"] > 0.9
    for k in ("hungarian_0", "hungarian_0_unsupervised", "label_accuracy_1",
              "label_accuracy_3", "pairs_found", "defense_named_right"):
        assert 0 <= cell[k] <= 1, k
    # The goals hold on this world too (0.97, 0.99, 1.0 and 0.96 when written).
    assert cell["label_accuracy_1"] >= 0.88 and cell["label_accuracy_3"] >= 0.93
    assert cell["pairs_found"] >= 0.92 and cell["hungarian_0"] >= 0.85
    summary = summarise([{"seed": 5, "minutes": 0.5, "fps": 60, "seconds": 1, **cell},
                         {"seed": 6, "minutes": 0.5, "fps": 60, "seconds": 1,
                          **{**cell, "boundary_f1": 0.5, "median_delay_error_s": 0.5}}])
    assert summary["worst"]["boundary_f1"] == 0.5 and not summary["goals_met"]["boundary_f1"]
    assert summary["worst"]["median_delay_error_s"] == 0.5  # the worst delay is the largest


def test_the_simulated_annotator_raises_the_accuracy(tiny):
    cfg, world, suggester = tiny
    curve = annotate(cfg, world, "least_confident", suggester, batch=10, max_rounds=3)
    assert [p["reviewed"] for p in curve] == [0, 10, 20]
    assert curve[0]["accuracy"] == 0.0  # suggestions never count as labels
    assert curve[-1]["accuracy"] > curve[1]["accuracy"] > 0
    assert all(0 <= p["corrections"] <= p["reviewed"] for p in curve)
    assert needed(curve, 0.01) == 10 and needed(curve, 1.01) is None
