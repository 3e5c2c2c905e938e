"""The `graph` stage: features + actions -> action_graph.parquet and a report."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from pipeline.io import write_json, write_table
from pipeline.repro import quantised
from pipeline.schemas import ACTION_GRAPH_SCHEMA, table_from_frame
from pipeline.stages import StageError, load_features
from planner.motion_graph import action_edges, build_frame_graph, label_summary


def run_graph(interim: Path, curated: Path, cfg: Mapping[str, Any]) -> dict[str, Any]:
    path = Path(curated) / "actions.parquet"
    if not path.exists():
        raise StageError(f"{path}: not there; run 'ringside cluster' first")
    actions = pd.read_parquet(path)
    feats, _ = load_features(interim)
    edges, report = [], {}
    for fighter in sorted(actions["fighter"].unique()):
        fg = build_frame_graph(feats, str(fighter), cfg)
        e = action_edges(fg, actions)
        mine = actions[actions["fighter"] == fighter]
        reached = set(zip(e["from_take"], e["from_segment"], strict=True))
        report[str(fighter)] = {
            "frames": len(fg.frames), "transitions": fg.transitions,
            "component_share": round(float(fg.keep.mean()), 4),
            "actions": len(mine), "actions_in_graph": len(reached),
            "labels": int(mine["label"].nunique()),
            "label_pairs": int(len(label_summary(e))) if len(e) else 0,
        }
        edges.append(e)
    table = pd.concat(edges, ignore_index=True)
    write_table(quantised(table_from_frame(table, ACTION_GRAPH_SCHEMA)),
                Path(curated) / "action_graph.parquet")
    write_json(report, Path(curated) / "graph_report.json")
    return report
