"""Motion graph and action state machine on small synthetic takes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import build_small_data
from scipy.sparse.csgraph import connected_components

from pipeline.stages import StageError, load_features
from planner.motion_graph import GraphError, action_edges, build_frame_graph
from planner.stage import run_graph

ROOT = Path(__file__).resolve().parents[1]
PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    d = build_small_data(tmp_path_factory.mktemp("graph"), takes=2, seconds=30, through="cluster")
    feats, _ = load_features(d / "interim")
    return d, feats, pd.read_parquet(d / "curated" / "actions.parquet")


def test_frame_graph_is_strongly_connected_where_kept(built):
    _, feats, _ = built
    fg = build_frame_graph(feats, "A", PARAMS["graph"])
    assert fg.transitions > len(fg.frames)  # many transitions besides the capture's order
    sub = fg.graph[fg.keep][:, fg.keep]
    n, _ = connected_components(sub, directed=True, connection="strong")
    assert n == 1 and fg.keep.mean() > 0.9
    # the capture's own order is in the graph
    assert fg.graph[10, 11] == 1.0
    # no transition to a frame's own neighbours in time
    coo = fg.graph.tocoo()
    same = (fg.frames["take_id"].to_numpy()[coo.row] == fg.frames["take_id"].to_numpy()[coo.col])
    gap = np.abs(coo.col - coo.row)
    # (a transition i -> j+1 needs |i - j| >= min_gap, so |i - (j+1)| >= min_gap - 1)
    assert ((gap == 1) | (gap >= PARAMS["graph"]["min_gap_frames"] - 1) | ~same).all()


def test_natural_successors_cost_one_frame(built):
    _, feats, actions = built
    fg = build_frame_graph(feats, "B", PARAMS["graph"])
    edges = action_edges(fg, actions)
    mine = actions[actions["fighter"] == "B"].sort_values(["take_id", "start_frame"])
    nxt = mine.groupby("take_id")["label"].shift(-1)
    pairs = mine.assign(next_label=nxt).dropna(subset=["next_label"])
    merged = pairs.merge(edges, left_on=["take_id", "segment_id", "next_label"],
                         right_on=["from_take", "from_segment", "to_label"])
    assert len(merged) > 0.9 * len(pairs)
    assert (merged["path_cost"] <= 1.0 + 1e-9).all()  # the next frame of the capture
    # every label a fighter has is reachable from almost every action
    per_action = edges.groupby(["from_take", "from_segment"])["to_label"].nunique()
    assert (per_action == mine["label"].nunique()).mean() > 0.95


def test_graph_stage_and_report(built):
    d, _, _ = built
    report = run_graph(d / "interim", d / "curated", PARAMS["graph"])
    saved = json.loads((d / "curated" / "graph_report.json").read_text())
    assert saved == report and set(report) == {"A", "B"}
    table = pd.read_parquet(d / "curated" / "action_graph.parquet")
    assert set(table.columns) >= {"from_label", "to_label", "path_cost"}
    assert report["A"]["actions_in_graph"] >= 0.95 * report["A"]["actions"]


def test_bad_inputs_are_clear(built, tmp_path):
    _, feats, _ = built
    with pytest.raises(GraphError, match="no frames of fighter 'C'"):
        build_frame_graph(feats, "C", PARAMS["graph"])
    broken = {t: f.drop(columns=["p_head_x"]) for t, f in feats.items()}
    with pytest.raises(GraphError, match="p_head_x"):
        build_frame_graph(broken, "A", PARAMS["graph"])
    with pytest.raises(StageError, match="run 'ringside cluster' first"):
        run_graph(tmp_path, tmp_path, PARAMS["graph"])
