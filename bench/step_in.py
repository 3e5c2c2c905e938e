"""Claim 4's second half taken apart: where the outboxer's landed hits come from.

The experiments' outboxer-versus-infighter group (their seeds, sides, performers and tie
order), optionally with style keys overridden (``--set outboxer.wf=3.0``, ``--set
infighter.range_m=1.25``, ``--set "outboxer.beam=[30, 30, 8, 3]"``): per bout, both
fighters' hits, the outboxer's landed hits launched within STEP_IN_S after a step forward of
its own (as claim 4 counts them), what the infighter was doing (its action's category) when
each of those hits was launched, and how often each fighter attacked, defended, stepped back
(the ``step_back`` defense) and stepped forward. The figures of README "The paper's
experiments" (why the outboxer does not step in) and of docs/foresight.md.

    python -m bench.step_in --tables data/curated --bouts 40 --set infighter.range_m=1.25
"""

from __future__ import annotations

import argparse
import copy
import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from bench.foresight import override, set_values
from pipeline.executor import map_jobs
from planner.bouts import BoutSpec, _hits_after_step, group_bout, play
from planner.library import load_library

# (spec, tables, planner params, the outboxer's side, its strikes' reach per label)
Job = tuple[BoutSpec, str, dict[str, Any], str, dict[str, float]]
COUNTED = ("attack", "defense", "step_back", "step_forward")


def _one(job: Job) -> dict[str, Any]:
    spec, curated, cfg, side, reach_of = job
    bout = play(spec, Path(curated), cfg)
    table = bout.table()
    other = "B" if side == "A" else "A"
    mine, theirs = table[table["fighter"] == side], table[table["fighter"] == other]
    hit = mine[mine["hit_landed"].fillna(False).astype(bool)]
    landed = hit["start_t"].to_numpy()
    # Pelvis to pelvis when each hit was launched (the planned track), against the striking
    # limb's reach: from further out, the strike's own step in (and the opponent's) closed it.
    tr = bout.track
    at = np.interp(landed, tr[:, 0], np.hypot(tr[:, 4] - tr[:, 1], tr[:, 5] - tr[:, 2]))
    reach = np.array([reach_of[str(label)] for label in hit["label"]])
    starts, ends = theirs["start_t"].to_numpy(), theirs["end_t"].to_numpy()
    cats = theirs["category"].to_numpy()
    during = Counter()
    for t in landed:  # the infighter's action running when the hit was launched
        now = cats[(starts <= t + 1e-9) & (t + 1e-9 < ends)]
        during[str(now[0]) if len(now) else "none"] += 1
    after = _hits_after_step(table)
    return {"hits": [int(len(landed)), int(theirs["hit_landed"].fillna(False).astype(bool).sum())],
            "after_step": int(after[side]), "during": dict(during),
            "launch_m": [round(float(v), 4) for v in at],
            "outside_reach": int((at > reach).sum()),
            "counters": int(hit["counter"].fillna(False).astype(bool).sum()),
            "counts": {who: _counts(rows) for who, rows in (("outboxer", mine),
                                                              ("infighter", theirs))}}


def _counts(rows: pd.DataFrame) -> dict[str, int]:
    return {"attack": int((rows["category"] == "attack").sum()),
            "defense": int((rows["category"] == "defense").sum()),
            "step_back": int((rows["label"] == "step_back").sum()),
            "step_forward": int((rows["label"] == "step_forward").sum())}


def step_in(curated: Path, params: dict[str, Any], bouts: int,
            overrides: dict[str, Any] | None = None, jobs: int = 2) -> dict[str, Any]:
    """The outboxer-versus-infighter figures over ``bouts`` of the experiments' bouts."""
    cfg = copy.deepcopy(params["planner"])
    for key, value in (overrides or {}).items():  # style keys: styles.<style>.<key>
        override(cfg, f"styles.{key}", value, shown=key)
    ex = params["experiments"]
    # Each strike's reach as the game takes it (planner.game: its label's limb in the
    # library), per performer; read here once, not in every bout's job.
    kinds = load_library(Path(curated)).kinds
    reach = {perf: {label: float(cfg["reach_m"].get(k.limb or "", 0.0))
                    for label, k in ks.items()} for perf, ks in kinds.items()}
    jobs_list: list[Job] = []
    for k in range(bouts):
        spec, side = group_bout(f"step_in_{k:02d}", "outboxer", "infighter", k, ex)
        jobs_list.append((spec, str(Path(curated).resolve()), cfg, side,
                          reach[spec.performers["AB".index(side)]]))
    res = map_jobs(_one, jobs_list, jobs=jobs, names=[j[0].bout_id for j in jobs_list])
    hits = np.array([r["hits"] for r in res], dtype=float)
    landed = int(hits[:, 0].sum())
    during: Counter[str] = Counter()
    for r in res:
        during.update(r["during"])
    per_bout = {who: {c: round(float(np.mean([r["counts"][who][c] for r in res])), 2)
                      for c in COUNTED} for who in ("outboxer", "infighter")}
    return {"bouts": bouts, "overrides": overrides or {},
            "hits_per_bout": [round(float(v), 3) for v in hits.mean(axis=0)],
            "outboxer_outhits": round(float((hits[:, 0] > hits[:, 1]).mean()), 3),
            "outboxer_hits": landed,
            "after_step_forward": round(sum(r["after_step"] for r in res) / max(landed, 1), 3),
            # Claim 4's second half read another way: hits launched from beyond the limb's
            # reach (the strike's own step in closed the rest), and counters.
            "launched_outside_reach": round(sum(r["outside_reach"] for r in res)
                                            / max(landed, 1), 3),
            "median_launch_distance_m": round(float(np.median(
                [d for r in res for d in r["launch_m"]] or [0.0])), 3),
            "counters": round(sum(r["counters"] for r in res) / max(landed, 1), 3),
            "infighter_doing": {c: round(n / max(landed, 1), 3) for c, n in during.most_common()},
            "per_bout": per_bout}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tables", type=Path, default=Path("data/curated"))
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--bouts", type=int, default=40)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--set", action="append", default=[], metavar="STYLE.KEY=VALUE",
                        help="a style's key and its value (YAML), e.g. outboxer.wf=3.0")
    args = parser.parse_args()
    params = yaml.safe_load(args.params.read_text())
    print(json.dumps(step_in(args.tables, params, args.bouts, set_values(args.set), args.jobs)))


if __name__ == "__main__":
    main()
