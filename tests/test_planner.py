"""The planner on the curated tables of real (synthetic) captures: alpha-beta = minimax."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import build_small_data

from planner.bout import run_bout
from planner.decide import planner_from_params
from planner.game import BoutGame
from planner.library import load_library
from planner.search import Searcher, minimax
from planner.styles import load_rules, style

PARAMS = yaml.safe_load((Path(__file__).resolve().parents[1] / "params.yaml").read_text())
CFG = PARAMS["planner"]


@pytest.fixture(scope="module")
def curated(tmp_path_factory):
    return build_small_data(tmp_path_factory.mktemp("plan"), takes=2, seconds=40,
                            through="graph") / "curated"


def real_states(curated, n, seed=3):
    """States met in a short bout between two short-horizon fighters (strikes sampled)."""
    lib = load_library(curated)
    rules = load_rules(CFG)
    styles = (style(CFG, "short"), style(CFG, "short"))
    out = run_bout(lib, styles, rules, 1.0 * n, seed, start_distance=1.1).states[:n]
    assert len(out) == n
    return lib, rules, out


@pytest.mark.parametrize("horizon", [1.0, 2.0])
def test_alphabeta_equals_minimax_on_real_states(curated, horizon):
    lib, rules, states = real_states(curated, 12)
    shares = []
    # The styles' own beam, and full width (every move the pruning rules leave) at 1 s.
    for beam in (None, (64, 64, 64, 1)) if horizon == 1.0 else (None,):
        st = dataclasses.replace(style(CFG, "short"), horizon_s=horizon)
        st = st if beam is None else dataclasses.replace(st, beam=beam)
        game = BoutGame(lib, (st, st), rules)
        for s in states[:: 2 if horizon > 1 else 1]:
            game.for_decision(s)
            want = minimax(game, s, 64)
            for order, table in ((None, False), (game.order, True)):
                got = Searcher(game, order=order, use_table=table).search(s, 64)
                assert got.value == want.value and got.move.label == want.move.label
            if beam is not None:
                shares.append(got.stats.nodes / want.stats.nodes)
    if shares:  # at full width, ordering and the table prune most of the tree
        assert np.median(shares) < 0.3


def test_decisions_report_their_search_and_repeat_exactly(curated):
    _, _, states = real_states(curated, 6)
    planner = planner_from_params(curated, PARAMS, "long", "short")
    for s in states:
        move, d = planner.decide(s)
        again, d2 = planner.decide(s)
        assert (move.label, d.value) == (again.label, d2.value)
        assert d.fighter in "AB" and d.nodes > 1 and d.depth >= 1 and d.complete
        assert d.table_hits >= 0 and d.cutoffs >= 0
    mm = planner_from_params(curated, PARAMS, "short", "short", search="minimax")
    ab = planner_from_params(curated, PARAMS, "short", "short")
    for s in states:
        (m1, d1), (m2, d2) = mm.decide(s), ab.decide(s)
        assert m1.label == m2.label and d1.value == d2.value and d1.complete


def test_unknown_search_is_refused(curated):
    with pytest.raises(ValueError, match="search must be one of alphabeta, minimax"):
        planner_from_params(curated, PARAMS, "short", "short", search="mcts")
