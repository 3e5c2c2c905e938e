"""Frame-level motion graph and the action-level state machine above it.

Frame graph (per fighter, over all its takes): a node per frame; an edge to the next frame of
the capture, and a transition edge i -> j+1 wherever frame i's windowed pose (joint positions
in the fighter's facing frame plus their velocities) matches frame j's within
``graph.threshold`` (standardised units). Matches come from a nearest-neighbour search, never
a frames x frames matrix. The graph is cut to its largest strongly connected component, so
every kept frame can reach every other.

State machine: its nodes are the actions of ``actions.parquet``; from each action's last frame
the shortest frame path to the nearest start of an action of each label, by multi-source
Dijkstra on the reversed graph from that label's start frames (one run per label, not per
action pair).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra
from sklearn.neighbors import NearestNeighbors

from pipeline.config import GraphConfig, as_section
from pipeline.errors import RingsideError

GRAPH_JOINTS = ("head", "chest", "l_elbow", "l_wrist", "r_elbow", "r_wrist", "l_knee",
                "l_ankle", "r_knee", "r_ankle")


class GraphError(RingsideError):
    """Inputs the motion graph cannot be built from; the message says what is missing."""


@dataclass
class FrameGraph:
    """One fighter's frame graph: ``frames`` maps node -> (take_id, frame); ``graph`` is a
    CSR matrix of edge costs (1 per frame step; transitions cost their match distance + 1);
    ``keep`` marks the nodes of the largest strongly connected component."""

    fighter: str
    frames: pd.DataFrame
    graph: csr_matrix
    keep: np.ndarray
    transitions: int

    def node(self, take_id: str, frame: int) -> int:
        hit = self.frames.index[(self.frames["take_id"] == take_id) & (self.frames["frame"] == frame)]
        if not len(hit):
            raise GraphError(f"no node for take {take_id!r} frame {frame}")
        return int(hit[0])


def pose_descriptors(features: pd.DataFrame, velocity_weight: float) -> np.ndarray:
    """Windowed pose per frame: facing-frame joint positions and weighted velocities."""
    cols = [f"p_{j}_{a}" for j in GRAPH_JOINTS for a in "xyz"]
    vcols = [f"v_{j}_{a}" for j in GRAPH_JOINTS for a in "xyz"]
    missing = [c for c in cols + vcols if c not in features.columns]
    if missing:
        raise GraphError(f"features lack column(s) {', '.join(missing[:4])}...; run "
                         f"'ringside features' first")
    return np.hstack([features[cols].to_numpy(np.float64),
                      velocity_weight * features[vcols].to_numpy(np.float64)])


def build_frame_graph(features: Mapping[str, pd.DataFrame], fighter: str,
                      cfg: GraphConfig | Mapping[str, Any]) -> FrameGraph:
    """The frame graph of ``fighter`` over the takes in ``features`` (take -> table;
    ``cfg``: params.yaml's ``graph``)."""
    cfg = as_section(GraphConfig, cfg, "graph")
    parts, descs = [], []
    for take_id in sorted(features):
        f = features[take_id]
        f = f[f["fighter"] == fighter].sort_values("frame")
        if f.empty:
            continue
        parts.append(pd.DataFrame({"take_id": take_id, "frame": f["frame"].to_numpy()}))
        descs.append(pose_descriptors(f, cfg.velocity_weight))
    if not parts:
        raise GraphError(f"no frames of fighter {fighter!r} to build a motion graph from")
    frames = pd.concat(parts, ignore_index=True)
    x = np.vstack(descs)
    x = (x - x.mean(axis=0)) / (x.std(axis=0) + 1e-9)
    n = len(frames)
    take_codes = pd.factorize(frames["take_id"])[0]
    # The capture's own order: frame i -> i+1 within a take.
    same_take = take_codes[1:] == take_codes[:-1]
    src = [np.flatnonzero(same_take)]
    dst = [np.flatnonzero(same_take) + 1]
    cost = [np.ones(int(same_take.sum()))]
    k = cfg.neighbours
    threshold = cfg.threshold * np.sqrt(x.shape[1])
    min_gap = cfg.min_gap_frames
    nn = NearestNeighbors(n_neighbors=min(k + 1, n)).fit(x)
    dist, idx = nn.kneighbors(x)
    rows = np.repeat(np.arange(n), idx.shape[1])
    cols, d = idx.ravel(), dist.ravel()
    far_in_time = (take_codes[rows] != take_codes[cols]) | (np.abs(rows - cols) >= min_gap)
    ok = (d <= threshold) & far_in_time & (cols + 1 < n)
    ok &= np.r_[same_take, False][np.minimum(cols, n - 1)]  # j+1 must exist in j's take
    src.append(rows[ok])
    dst.append(cols[ok] + 1)
    cost.append(1.0 + d[ok] / max(threshold, 1e-9))
    s, t, c = np.concatenate(src), np.concatenate(dst), np.concatenate(cost)
    graph = coo_matrix((c, (s, t)), shape=(n, n)).tocsr()
    graph.sum_duplicates()
    _, labels = connected_components(graph, directed=True, connection="strong")
    biggest = np.bincount(labels).argmax()
    keep = labels == biggest
    return FrameGraph(fighter, frames, graph, keep, int(ok.sum()))


def action_edges(fg: FrameGraph, actions: pd.DataFrame) -> pd.DataFrame:
    """For every action of this fighter inside the component: the frame-path length from its
    last frame to the nearest start of an action of each label (and which one)."""
    mine = actions[actions["fighter"] == fg.fighter].copy()
    key = pd.MultiIndex.from_frame(fg.frames[["take_id", "frame"]])
    lookup = pd.Series(np.arange(len(fg.frames)), index=key)
    mine["start_node"] = lookup.reindex(pd.MultiIndex.from_arrays(
        [mine["take_id"], mine["start_frame"]])).to_numpy()
    mine["end_node"] = lookup.reindex(pd.MultiIndex.from_arrays(
        [mine["take_id"], mine["end_frame"] - 1])).to_numpy()
    mine = mine.dropna(subset=["start_node", "end_node"])
    mine = mine.astype({"start_node": int, "end_node": int})
    inside = fg.keep[mine["start_node"]] & fg.keep[mine["end_node"]]
    mine = mine[inside]
    reverse = fg.graph.T.tocsr()
    rows = []
    for label, targets in mine.groupby("label", sort=True):
        starts = targets["start_node"].to_numpy()
        dist, _, source = dijkstra(reverse, directed=True, indices=starts, min_only=True,
                                   return_predecessors=True)
        by_node = dict(zip(starts.tolist(), targets.index.tolist(), strict=True))
        for a in mine.itertuples():
            e = a.end_node
            if not np.isfinite(dist[e]):
                continue
            t = mine.loc[by_node[int(source[e])]]
            rows.append((fg.fighter, a.take_id, int(a.segment_id), a.label, label,
                         t["take_id"], int(t["segment_id"]), float(dist[e])))
    return pd.DataFrame(rows, columns=["fighter", "from_take", "from_segment", "from_label",
                                       "to_label", "to_take", "to_segment", "path_cost"])


def label_summary(edges: pd.DataFrame) -> pd.DataFrame:
    """from_label -> to_label: how many actions can go there and at what frame-path cost."""
    g = edges.groupby(["fighter", "from_label", "to_label"])["path_cost"]
    return g.agg(count="size", cost_median="median", cost_min="min").reset_index()
