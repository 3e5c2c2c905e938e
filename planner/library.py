"""What the planner knows about each fighter's actions and how attacks are answered.

``ActionLibrary`` summarises ``actions.parquet`` per fighter and label (how long, how far the
body moves in the start-facing frame, when a strike lands, with which limb) and the
offense/defense table (which answers stop which attack, how often and how late they may
start), and the action graph (which label may follow which, and the frames it takes to get
there). Documented fallbacks, never a silent wrong bout:

- attacks nobody ever answered: no defense is credited against them (success 0);
- labels the action graph cannot reach, or that lead nowhere: dropped from the playable set
  (the largest set of labels closed under "can follow"), listed in ``dropped``; a fighter
  without ``guard`` in that set is an error.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from pipeline.errors import RingsideError
from pipeline.schemas import (
    ACTION_GRAPH_SCHEMA,
    ACTIONS_SCHEMA,
    OFFENSE_DEFENSE_SCHEMA,
    check_columns,
)


class LibraryError(RingsideError):
    """Curated tables the planner cannot use; the message names the file and what is missing."""


@dataclass(frozen=True)
class ActionKind:
    label: str
    category: str
    duration_s: float
    dx: float  # metres, to the fighter's left, in the start-facing frame
    dz: float  # metres, forward
    dyaw: float  # degrees
    impact_s: float | None  # seconds after the start at which a strike lands
    limb: str | None
    count: int
    # Share of the ground displacement done by the impact (the clips lunge before they land,
    # not evenly through the action); None: unknown, the planner interpolates in time.
    impact_share: float | None = None


@dataclass(frozen=True)
class ActionLibrary:
    kinds: dict[str, dict[str, ActionKind]]  # fighter -> label -> kind
    answers: dict[tuple[str, str], float]  # (attack, defense) -> success rate
    unanswered: tuple[str, ...]  # attacks with no answer in the table
    # (attack, defense) -> the latest start after the attack's start that still worked (s)
    latest: dict[tuple[str, str], float] = field(default_factory=dict)
    # fighter -> from label -> to label -> seconds of frame path between them (0 = natural)
    successors: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)
    dropped: dict[str, tuple[str, ...]] = field(default_factory=dict)  # fighter -> labels

    def success(self, attack: str, defense: str) -> float:
        """How often ``defense`` stops ``attack`` (0 when the table never saw the pair)."""
        return self.answers.get((attack, defense), 0.0)

    def playable(self, fighter: str) -> list[str]:
        """The labels ``fighter`` can be planned with, sorted."""
        return sorted(self.successors.get(fighter, self.kinds[fighter]))


def load_library(curated: Path) -> ActionLibrary:
    """The library from ``actions``, ``offense_defense`` and ``action_graph`` in ``curated``."""
    paths = {name: Path(curated) / f"{name}.parquet"
             for name in ("actions", "offense_defense", "action_graph")}
    for name, path in paths.items():
        if not path.exists():
            raise LibraryError(f"{path}: missing; the planner needs the curated {name} table "
                               f"(run `make run`)")
    import pyarrow as pa
    import pyarrow.parquet as pq

    actions_t = pq.read_table(paths["actions"])
    if "impact_share" not in actions_t.column_names:  # written before the column: unknown
        actions_t = actions_t.append_column(
            "impact_share", pa.nulls(actions_t.num_rows, pa.float64()))
    check_columns(actions_t, ACTIONS_SCHEMA, str(paths["actions"]))
    od_t = pq.read_table(paths["offense_defense"])
    check_columns(od_t, OFFENSE_DEFENSE_SCHEMA, str(paths["offense_defense"]))
    graph_t = pq.read_table(paths["action_graph"])
    check_columns(graph_t, ACTION_GRAPH_SCHEMA, str(paths["action_graph"]))
    return build_library(actions_t.to_pandas(), od_t.to_pandas(), graph_t.to_pandas())


def build_library(actions: pd.DataFrame, table: pd.DataFrame,
                  graph: pd.DataFrame | None = None) -> ActionLibrary:
    """The library from the tables as frames; without ``graph`` every label may follow
    every other at no extra cost (for tests and for data without a motion graph)."""
    if actions.empty:
        raise LibraryError("actions table is empty: nothing to plan with")
    kinds: dict[str, dict[str, ActionKind]] = {}
    for (fighter, label), g in actions.groupby(["fighter", "label"], sort=True):
        impact = (g["impact_t"] - g["start_t"]).dropna()
        limb = g["limb"].dropna()
        kinds.setdefault(str(fighter), {})[str(label)] = ActionKind(
            label=str(label), category=str(g["category"].mode().iloc[0]),
            duration_s=float(g["duration_s"].median()), dx=float(g["dx"].median()),
            dz=float(g["dz"].median()), dyaw=float(g["dyaw"].median()),
            impact_s=float(impact.median()) if len(impact) else None,
            limb=str(limb.mode().iloc[0]) if len(limb) else None, count=len(g),
            impact_share=_impact_share(g))
    answers = {(str(r.attack_label), str(r.defense_label)): float(r.success_rate)
               for r in table.itertuples() if r.defense_label != "none"}
    attacks = sorted({k.label for ks in kinds.values() for k in ks.values()
                      if k.category == "attack"})
    answered = {a for a, _ in answers}
    latest = {(str(r.attack_label), str(r.defense_label)): float(r.delay_p90_s)
              for r in table.itertuples()
              if r.defense_label != "none" and pd.notna(r.delay_p90_s)}
    fps = _frame_rate(actions)
    successors, dropped = {}, {}
    for fighter, ks in kinds.items():
        successors[fighter], dropped[fighter] = _closed_successors(fighter, ks, graph, fps)
    return ActionLibrary(kinds, answers, tuple(a for a in attacks if a not in answered),
                         latest, successors, dropped)


def _impact_share(g: pd.DataFrame) -> float | None:
    """Median share of a strike's displacement done at its impact (tables without the
    column, or strikes that hardly move: None)."""
    if "impact_share" not in g:
        return None
    share = g["impact_share"].dropna()
    return float(min(max(share.median(), 0.0), 1.0)) if len(share) else None


def _frame_rate(actions: pd.DataFrame) -> float:
    frames = (actions["end_frame"] - actions["start_frame"]).to_numpy(float)
    return float(pd.Series(frames / actions["duration_s"].to_numpy(float)).median())


def _closed_successors(fighter: str, kinds: dict[str, ActionKind], graph: pd.DataFrame | None,
                       fps: float) -> tuple[dict[str, dict[str, float]], tuple[str, ...]]:
    """label -> successor label -> bridge seconds, over the largest closed set of labels."""
    labels = set(kinds)
    if graph is None:
        succ = {a: dict.fromkeys(labels, 0.0) for a in labels}
    else:
        g = graph[graph["fighter"] == fighter]
        # The cheapest path from any action of a label to the nearest start of the next: the
        # first frame step is the natural one (cost 1), the rest is bridging motion.
        best = g.groupby(["from_label", "to_label"])["path_cost"].min()
        succ = {a: {} for a in labels}
        for (a, b), cost in best.items():
            if a in labels and b in labels:
                succ[a][b] = max(float(cost) - 1.0, 0.0) / fps
    while True:  # drop labels nothing reaches or that lead nowhere, until nothing changes
        reached = {b for a in succ for b in succ[a]}
        keep = {a for a in succ if succ[a] and a in reached}
        if keep == set(succ):
            break
        succ = {a: {b: c for b, c in succ[a].items() if b in keep} for a in keep}
    if "guard" not in succ:
        raise LibraryError(f"fighter {fighter}: the action graph leaves no playable set with "
                           f"'guard' in it (labels {sorted(labels)}); rebuild with "
                           f"'ringside graph' or lower graph.threshold")
    return succ, tuple(sorted(labels - set(succ)))
