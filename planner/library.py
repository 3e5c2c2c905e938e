"""What the planner knows about each fighter's actions and how attacks are answered.

``ActionLibrary`` summarises ``actions.parquet`` per fighter and label (how long, how far the
body moves in the start-facing frame, when a strike lands, with which limb) and the
offense/defense table (which answers stop which attack, and how often). Attacks nobody ever
answered get a documented fallback: no defense is credited against them (every answer's
success is 0 unless the table says otherwise).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from pipeline.schemas import ACTIONS_SCHEMA, OFFENSE_DEFENSE_SCHEMA, check_columns


class LibraryError(ValueError):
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


@dataclass(frozen=True)
class ActionLibrary:
    kinds: dict[str, dict[str, ActionKind]]  # fighter -> label -> kind
    answers: dict[tuple[str, str], float]  # (attack, defense) -> success rate
    unanswered: tuple[str, ...]  # attacks with no answer in the table

    def success(self, attack: str, defense: str) -> float:
        """How often ``defense`` stops ``attack`` (0 when the table never saw the pair)."""
        return self.answers.get((attack, defense), 0.0)


def load_library(curated: Path) -> ActionLibrary:
    """The library from ``curated/actions.parquet`` and ``curated/offense_defense.parquet``."""
    paths = {name: Path(curated) / f"{name}.parquet" for name in ("actions", "offense_defense")}
    for name, path in paths.items():
        if not path.exists():
            raise LibraryError(f"{path}: missing; the planner needs the curated {name} table "
                               f"(run `make run`)")
    import pyarrow.parquet as pq

    actions_t = pq.read_table(paths["actions"])
    check_columns(actions_t, ACTIONS_SCHEMA, str(paths["actions"]))
    od_t = pq.read_table(paths["offense_defense"])
    check_columns(od_t, OFFENSE_DEFENSE_SCHEMA, str(paths["offense_defense"]))
    return build_library(actions_t.to_pandas(), od_t.to_pandas())


def build_library(actions: pd.DataFrame, table: pd.DataFrame) -> ActionLibrary:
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
            limb=str(limb.mode().iloc[0]) if len(limb) else None, count=len(g))
    answers = {(str(r.attack_label), str(r.defense_label)): float(r.success_rate)
               for r in table.itertuples() if r.defense_label != "none"}
    attacks = sorted({k.label for ks in kinds.values() for k in ks.values()
                      if k.category == "attack"})
    answered = {a for a, _ in answers}
    return ActionLibrary(kinds, answers, tuple(a for a in attacks if a not in answered))
