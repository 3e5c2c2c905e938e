"""bench.foresight's two probes the planner has no switch for: the world landing strikes as
the threshold model says, and the nested opponent model."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from conftest import build_small_data

from bench.foresight import NestedDecider, _Nested
from planner.bout import run_bout
from planner.compiled import CompiledPlanner
from planner.game import BoutGame
from planner.library import load_library
from planner.styles import load_rules, style

CFG = yaml.safe_load((Path(__file__).resolve().parents[1] / "params.yaml").read_text())[
    "planner"]
RULES = load_rules(CFG)


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    data = build_small_data(tmp_path_factory.mktemp("probes"), takes=2, seconds=40,
                            through="graph")
    return load_library(data / "curated")


def _bout(lib, seed, **kw):
    styles = (style(CFG, "short"), style(CFG, "short"))
    return run_bout(lib, styles, RULES, 8.0, seed, start_distance=1.1, **kw)


def test_the_threshold_world_draws_nothing(lib):
    # the seeds only draw outcomes once the start distance is given: without draws, two
    # seeds play one bout; with them, they differ
    fixed = [_bout(lib, seed, drawn=False) for seed in (1, 2)]
    assert fixed[0].table().drop(columns="bout_id").equals(fixed[1].table().drop(
        columns="bout_id"))
    drawn = [_bout(lib, seed).summary["hits"] for seed in range(1, 6)]
    assert len({tuple(h.values()) for h in drawn}) > 1
    assert sum(fixed[0].summary["attacks"].values()) > 0


def test_the_nested_opponent_is_the_opponents_own_search(lib):
    styles = (style(CFG, "long"), style(CFG, "short"))
    bout = run_bout(lib, styles, RULES, 6.0, 3, start_distance=1.1,
                    decider=NestedDecider(lib, styles, RULES, ("A", "B"), 0))
    assert {d.fighter for d in bout.decisions} == {"A", "B"}
    opponent = CompiledPlanner(lib, styles, RULES, "alphabeta")
    model = BoutGame(lib, styles, RULES)
    checked = 0
    for state in bout.states:
        if BoutGame.side(state) != 0:
            continue
        nested = _Nested(model.for_decision(state), opponent, 0)
        assert len(nested.moves(state)) >= 1  # the decider's own moves: its beam
        for move in nested.moves(state)[:2]:
            child = move.child
            if BoutGame.side(child) == 1 and not model.is_terminal(child):
                # B's moves in A's tree: the one B's own search (its 1-s horizon) picks
                (reply,) = nested.moves(child)
                assert reply.label == opponent.run(child).label
                checked += 1
    assert checked >= 3
