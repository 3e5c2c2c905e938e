"""What the app reads and writes: the pipeline's tables (read-only) and the label store.

Every take id that reaches here from a widget or a URL is checked against the list of takes;
no path is ever built from user text.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.config import Config, load_config
from pipeline.label_store import Edit, LabelStore, clean_label, paint_ranges
from pipeline.skeleton import CANONICAL_JOINTS
from pipeline.timebase import fps_from_times

CATEGORY_COLOURS = {"attack": "#d62728", "defense": "#1f77b4", "transition": "#2ca02c",
                    "reaction": "#ff7f0e", "idle": "#9e9e9e"}


class UnknownTake(ValueError):
    """A take id that is not one of the takes in the data folder."""


@dataclass(frozen=True)
class DataRoot:
    """The data folder the app works on (``RINGSIDE_DATA``, default ``data/``)."""

    root: Path

    @classmethod
    def from_env(cls) -> DataRoot:
        return cls(Path(os.environ.get("RINGSIDE_DATA", "data")))

    @property
    def frames_dir(self) -> Path:
        return self.root / "interim" / "frames"

    @property
    def curated(self) -> Path:
        return self.root / "curated"

    @property
    def labels_dir(self) -> Path:
        return self.root / "labels"

    @property
    def bouts_dir(self) -> Path:
        return self.root / "bouts"

    def bouts(self) -> list[str]:
        """Bout folders that hold a complete bout (table, both BVH files, summary)."""
        if not self.bouts_dir.is_dir():
            return []
        need = ("bout.parquet", "A.bvh", "B.bvh", "summary.json")
        return sorted(d.name for d in self.bouts_dir.iterdir()
                      if d.is_dir() and all((d / n).exists() for n in need))

    def check_bout(self, bout_id: object) -> Path:
        """The folder of a listed bout; anything else (paths, unknown ids) is refused."""
        if not isinstance(bout_id, str) or bout_id not in self.bouts():
            raise ValueError(f"unknown bout {bout_id!r}")
        return self.bouts_dir / bout_id

    @property
    def crowd_dir(self) -> Path:
        return self.root / "crowd"

    def takes(self) -> list[str]:
        return sorted(p.stem for p in self.frames_dir.glob("*.parquet"))

    def check_take(self, take_id: object) -> str:
        takes = self.takes()
        if not isinstance(take_id, str) or take_id not in takes:
            raise UnknownTake(f"unknown take {str(take_id)[:40]!r}; the takes are "
                              f"{', '.join(takes) or 'none (run make run first)'}")
        return take_id

    def store(self) -> LabelStore:
        return LabelStore(self.labels_dir / "labels.sqlite")

    def actions(self) -> pd.DataFrame:
        path = self.curated / "actions.parquet"
        return pd.read_parquet(path) if path.exists() else pd.DataFrame()

    def frames(self, take_id: str) -> pd.DataFrame:
        return pd.read_parquet(self.frames_dir / f"{self.check_take(take_id)}.parquet")

    def table(self, name: str) -> pd.DataFrame:
        if name not in ("offense_defense", "responses"):
            raise ValueError(f"no table {name!r}")
        path = self.curated / f"{name}.parquet"
        return pd.read_parquet(path) if path.exists() else pd.DataFrame()

    def seed_labels(self) -> pd.DataFrame:
        path = self.labels_dir / "seed_labels.parquet"
        return pd.read_parquet(path) if path.exists() else pd.DataFrame()

    def config(self) -> Config:
        """The project's params.yaml, checked (the app runs from the project folder): the
        same numbers the pipeline computes with."""
        return load_config(Path("params.yaml"))

    def taxonomy(self) -> dict[str, dict]:
        return dict(self.config().document.get("taxonomy", {}))


def poses(frames: pd.DataFrame) -> tuple[dict[str, np.ndarray], float]:
    """fighter -> canonical joint positions (F, J, 3) in metres, and the frame rate."""
    out = {}
    for f in ("A", "B"):
        g = frames[frames["fighter"] == f].sort_values("frame")
        cols = [f"{j}_{a}" for j in CANONICAL_JOINTS for a in "xyz"]
        out[f] = g[cols].to_numpy(np.float32).reshape(len(g), len(CANONICAL_JOINTS), 3)
    return out, fps_from_times(frames.loc[frames["fighter"] == "A", "t"].to_numpy())


def timeline(actions: pd.DataFrame, store: LabelStore, take_id: str, fighter: str,
             taxonomy: dict[str, dict], seeds: pd.DataFrame | None = None) -> pd.DataFrame:
    """One fighter's segments as an annotator sees them now: the pipeline's segments with the
    store's labelled ranges painted over them (so edits show before the next rebuild).
    ``label_source`` is ``seed`` where the pipeline's human label is a generator's seed."""
    segs = actions[(actions["take_id"] == take_id) & (actions["fighter"] == fighter)]
    segs = segs.sort_values("start_t")
    seeded: set[tuple[float, float]] = set()
    if seeds is not None and len(seeds):
        mine = seeds[(seeds["take_id"] == take_id) & (seeds["fighter"] == fighter)]
        seeded = {(round(a, 4), round(b, 4)) for a, b in zip(mine["start_t"], mine["end_t"],
                                                                 strict=True)}
    rows = [[r.start_t, r.end_t, r.label, r.category,
             "seed" if r.label_source == "human" and (round(r.start_t, 4), round(r.end_t, 4))
             in seeded else r.label_source, float(r.confidence), int(r.cluster_id), False, None]
            for r in segs.itertuples()]
    starts, ends = segs["start_t"].to_numpy(), segs["end_t"].to_numpy()
    clusters = segs["cluster_id"].to_numpy()
    human = store.current_labels([take_id])
    for h in human[human["fighter"] == fighter].sort_values("event_id").itertuples():
        category = taxonomy.get(h.label, {}).get("category", "transition")
        inside = np.flatnonzero((starts <= h.start_t) & (h.start_t < ends))
        cluster = int(clusters[inside[0]]) if len(inside) else -1
        rows = paint_ranges(rows, [h.start_t, h.end_t, h.label, category, "human", 1.0, cluster,
                                   bool(h.verified), h.annotator])
    out = pd.DataFrame(rows, columns=["start_t", "end_t", "label", "category", "label_source",
                                      "confidence", "cluster_id", "verified", "annotator"])
    out.insert(0, "segment", np.arange(len(out)))
    return out


def shown_labels(labels: pd.Series, sources: pd.Series) -> list[str]:
    """Labels as the timeline writes them: a suggestion (the classifier's guess, nobody's
    label yet) ends in '?'."""
    return [f"{lab}?" if src == "suggested" else str(lab)
            for lab, src in zip(labels, sources, strict=True)]


def relabel(seg: pd.Series, take_id: str, fighter: str, label: str) -> list[Edit]:
    return [Edit(take_id, fighter, float(seg["start_t"]), float(seg["end_t"]), "label",
                 clean_label(label))]


def split(seg: pd.Series, take_id: str, fighter: str, at_t: float) -> list[Edit]:
    if not float(seg["start_t"]) < at_t < float(seg["end_t"]):
        raise ValueError(f"split: {at_t:.3f} s is not inside the segment "
                         f"[{seg['start_t']:.3f}, {seg['end_t']:.3f})")
    return [Edit(take_id, fighter, float(seg["start_t"]), at_t, "label", seg["label"]),
            Edit(take_id, fighter, at_t, float(seg["end_t"]), "label", seg["label"])]


def merge_next(tl: pd.DataFrame, k: int, take_id: str, fighter: str) -> list[Edit]:
    if k + 1 >= len(tl):
        raise ValueError("merge: the last segment has no next one")
    a, b = tl.iloc[k], tl.iloc[k + 1]
    return [Edit(take_id, fighter, float(a["start_t"]), float(b["end_t"]), "label", a["label"])]


def move_start(tl: pd.DataFrame, k: int, new_t: float, take_id: str, fighter: str) -> list[Edit]:
    """Move the boundary between segment k-1 and k to ``new_t``."""
    if k == 0:
        raise ValueError("move: the first segment's start is the take's start")
    prev, cur = tl.iloc[k - 1], tl.iloc[k]
    if not float(prev["start_t"]) < new_t < float(cur["end_t"]):
        raise ValueError(f"move: {new_t:.3f} s must lie between {prev['start_t']:.3f} and "
                         f"{cur['end_t']:.3f}")
    return [Edit(take_id, fighter, float(prev["start_t"]), new_t, "label", prev["label"]),
            Edit(take_id, fighter, new_t, float(cur["end_t"]), "label", cur["label"])]


def verify(seg: pd.Series, take_id: str, fighter: str) -> list[Edit]:
    return relabel(seg, take_id, fighter, seg["label"]) + [
        Edit(take_id, fighter, float(seg["start_t"]), float(seg["end_t"]), "verify")]


def accept_cluster(actions: pd.DataFrame, cluster_id: int, label: str, take_id: str) -> list[Edit]:
    """Label every segment of ``cluster_id`` in this take (a save is one take)."""
    segs = actions[(actions["cluster_id"] == cluster_id) & (actions["take_id"] == take_id)]
    return [Edit(take_id, r.fighter, float(r.start_t), float(r.end_t), "label", clean_label(label))
            for r in segs.itertuples()]
