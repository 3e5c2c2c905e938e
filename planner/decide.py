"""One fighter's decision: search the bout game from a state and report what the search did."""

from __future__ import annotations

import math
from collections.abc import Hashable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from planner.game import SIDES, BoutGame, Move, State
from planner.library import ActionLibrary, load_library
from planner.search import Budget, Searcher, minimax
from planner.styles import Rules, Style, load_rules, style

SEARCHES = ("alphabeta", "minimax")
ENGINES = ("compiled", "reference")  # the same game; compiled is planner.kernel (numba)
_MAX_DEPTH = 64  # decisions; the horizon ends every line long before (actions last >= 0.1 s)


@dataclass(frozen=True)
class Decision:
    """What one search chose and how: nodes visited, cutoffs, table hits, the depth reached
    (decisions ahead) and whether it searched every line to the horizon."""

    fighter: str
    t: float
    label: str
    value: float
    nodes: int
    cutoffs: int
    table_hits: int
    depth: int
    complete: bool
    seconds: float


class Planner:
    """Decides for whichever fighter's action ends next, with that fighter's horizon; both
    fighters are modelled with their own styles (A maximises f = S_A - S_B, B minimises it)."""

    def __init__(self, library: ActionLibrary, styles: tuple[Style, Style], rules: Rules,
                 search: str = "alphabeta", performers: tuple[str, str] = SIDES) -> None:
        if search not in SEARCHES:
            raise ValueError(f"search must be one of {', '.join(SEARCHES)}, got {search!r}")
        self.model = BoutGame(library, styles, rules, performers)
        self.search, self.rules = search, rules
        self._hints: dict[Hashable, str] = {}  # the previous decision's best moves (labels)

    def decide(self, state: State) -> tuple[Move, Decision]:
        game = self.model.for_decision(state)
        if self.search == "minimax":
            result = minimax(game, state, _MAX_DEPTH)
            self._hints = {}
        else:
            budget = Budget(seconds=self.rules.budget_s, nodes=self.rules.budget_nodes,
                            depth=_MAX_DEPTH)
            def hinted(hints: dict[Hashable, str]) -> Searcher:
                return Searcher(game, order=game.order,
                                hints=hints if self.rules.hints else None, ident=_label)

            searcher = hinted(self._hints)
            if deepens(self.rules):
                result = searcher.best(state, budget)
            else:
                result = searcher.once(state, _MAX_DEPTH, budget)
                if result.stats.nodes == 0:
                    # The one search ran out of nodes: rather than the first legal move, the
                    # deepest search that fits in a budget of its own (a shorter look ahead),
                    # hinted by what the one search found (as the compiled engine's retry).
                    searcher = hinted(searcher.bests)
                    result = searcher.best(state, budget)
            self._hints = searcher.bests
        move = result.move
        if move is None:  # cannot happen while the horizon lies ahead; say so if it does
            raise RuntimeError(f"no move found at t={state.t:.3f} s")
        st = result.stats
        complete = st.complete if self.search == "alphabeta" else True
        return move, Decision(SIDES[game.side(state)], state.t, move.label, result.value,
                              st.nodes, st.cutoffs, st.table_hits, st.depth, complete, st.seconds)


def _label(move: Move) -> str:
    return move.label


def deepens(rules: Rules) -> bool:
    """Whether decisions deepen iteratively: under a time limit always (an answer at any
    time), under a node budget as ``planner.budget.deepen`` says."""
    return rules.deepen or math.isfinite(rules.budget_s)


class Decider(Protocol):
    def decide(self, state: State) -> tuple[Move, Decision]: ...


def make_planner(library: ActionLibrary, styles: tuple[Style, Style], rules: Rules,
                 search: str = "alphabeta", engine: str = "compiled",
                 performers: tuple[str, str] = SIDES) -> Decider:
    """The planner of ``engine``: ``compiled`` (planner.compiled) or ``reference``; sides A
    and B play the actions of ``performers`` (the curated tables' fighters)."""
    if engine == "reference":
        return Planner(library, styles, rules, search, performers)
    if engine == "compiled":
        from planner.compiled import CompiledPlanner

        return CompiledPlanner(library, styles, rules, search, performers)
    raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")


def planner_from_params(curated: Path, params: dict[str, Any], a: str, b: str,
                        search: str = "alphabeta", engine: str = "compiled") -> Decider:
    """A planner over the curated tables with styles ``a`` and ``b`` from params.yaml."""
    cfg = params.get("planner") or {}
    return make_planner(load_library(curated), (style(cfg, a), style(cfg, b)), load_rules(cfg),
                        search, engine)
