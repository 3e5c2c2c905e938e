"""One fighter's decision: search the bout game from a state and report what the search did."""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from planner.game import SIDES, BoutGame, Move, State
from planner.library import ActionLibrary, load_library
from planner.search import Budget, Result, Searcher, minimax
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
        # opponent_model nested: the replies' own searches, in a game of their own
        self._replies = (_Replies(BoutGame(library, styles, rules, performers), rules)
                         if rules.opponent_model == "nested" else None)

    @property
    def replies(self) -> tuple[int, int]:
        """``opponent_model`` nested: the replies asked for so far, and how many of those the
        memo already had ((0, 0) under another model)."""
        return (0, 0) if self._replies is None else (self._replies.tally[0],
                                                      self._replies.tally[1])

    def decide(self, state: State) -> tuple[Move, Decision]:
        game: Any = self.model.for_decision(state)
        if self._replies is not None:
            game = _Nested(game, self._replies, game.side(state))
        if self.search == "minimax":
            result = minimax(game, state, _MAX_DEPTH)
            self._hints = {}
        else:
            def hinted(hints: dict[Hashable, str]) -> Searcher:
                return Searcher(game, order=game.order,
                                hints=hints if self.rules.hints else None, ident=_label)

            result, searcher = _decision_search(hinted, self._hints, state, self.rules)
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


def _decision_search(searcher: Callable[[dict[Hashable, str]], Searcher],
                     hints: dict[Hashable, str], state: State,
                     rules: Rules) -> tuple[Result[Move], Searcher]:
    """One decision's alpha-beta under the rules' budget, and the searcher that found it:
    iterative deepening, or one search to the horizon; one that runs out of nodes is answered,
    rather than by the first legal move, by the deepest search that fits in a budget of its
    own (a shorter look ahead), hinted by what the one search found (as the compiled engine's
    retry). ``searcher(hints)`` makes a searcher trying ``hints``' moves first."""
    budget = Budget(seconds=rules.budget_s, nodes=rules.budget_nodes, depth=_MAX_DEPTH)
    first = searcher(hints)
    if deepens(rules):
        return first.best(state, budget), first
    result = first.once(state, _MAX_DEPTH, budget)
    if result.stats.nodes != 0:
        return result, first
    retry = searcher(first.bests)
    return retry.best(state, budget), retry


class _Replies:
    """What a fighter's own search chooses at a state (``opponent_model`` nested): its
    horizon and beam, the rules' node budget, no hints; as ``CompiledPlanner.run``.

    The search starts from ``settled(state)``: the score so far and the tallies (damage, hits,
    defenses), which no move depends on, set to 0. A reply is then a function of where the
    fighters are, what they do and how often each has used each label, the same at that state
    in any decision's tree, so it is remembered for the bout (``memo``): the decider's
    successive trees overlap, and each reply is a whole search of its own. Under
    ``reply_horizon`` decider the search ends at ``until`` (the decider's horizon) where its
    own would reach further, and such a reply is remembered with that end."""

    def __init__(self, game: BoutGame, rules: Rules) -> None:
        self.game, self.rules = game, rules
        self.memo: dict[Hashable, str] = {}
        self.tally = [0, 0]  # replies asked for, and how many of them the memo had

    def __call__(self, state: State, until: float = math.inf) -> str:
        state = settled(state)
        end = state.t + self.game.styles[self.game.side(state)].horizon_s
        cut = self.rules.reply_horizon == "decider" and end > until
        key: Hashable = (state, until) if cut else state
        label = self.memo.get(key)
        self.tally[0] += 1
        self.tally[1] += label is not None
        if label is None:
            game = self.game.for_decision(state)
            if cut:
                game.horizon_end = until
            result, _ = _decision_search(lambda _hints: Searcher(game, order=game.order), {},
                                         state, self.rules)
            move = result.move if result.move is not None else game.moves(state)[0]
            label = self.memo[key] = move.label
        return label


def settled(state: State) -> State:
    """``state`` without what only counts the past: score 0, no damage, hits or defenses."""
    return State(*(b._replace(damage=0.0, hits=0, defenses=0) for b in state[:2]), 0.0)


class _Nested:
    """One decision's game as ``opponent_model`` nested has it: at the decisions of an
    opponent who looks less far ahead than the decider (``me``), the one move its own search
    chooses there (the decider can play out a shorter search in its head, not one that sees
    as far as its own); elsewhere the game's own moves (kernel.expand_nested)."""

    def __init__(self, game: BoutGame, replies: _Replies, me: int) -> None:
        self.game, self.replies, self.me = game, replies, me
        self._chosen: dict[State, list[Move]] = {}

    def moves(self, state: State) -> list[Move]:
        side, styles = self.game.side(state), self.game.styles
        if side == self.me or styles[side].horizon_s >= styles[self.me].horizon_s:
            return self.game.moves(state)
        chosen = self._chosen.get(state)
        if chosen is None:
            chosen = self._chosen[state] = [
                self.game.choose(state, self.replies(state, self.game.horizon_end))]
        return chosen

    def __getattr__(self, name: str) -> Any:  # play, value, key, order, ...: the game's own
        return getattr(self.game, name)


def deepens(rules: Rules) -> bool:
    """Whether decisions deepen iteratively: under a time limit always (an answer at any
    time), under a node budget as ``planner.budget.deepen`` says."""
    return rules.deepen or math.isfinite(rules.budget_s)


class Decider(Protocol):
    def decide(self, state: State) -> tuple[Move, Decision]: ...

    @property
    def replies(self) -> tuple[int, int]: ...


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
