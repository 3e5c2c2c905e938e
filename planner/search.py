"""Game-tree search for the planner: plain minimax and alpha-beta over any ``Game``.

Decisions need not alternate (in temporal expansion a fighter decides whenever its own action
ends), so every node says whose decision it is. Values are from the maximiser's (fighter A's)
point of view: ``f = S_A - S_B``. Alpha-beta returns the same value and the same root move as
minimax: ties go to the move listed first by ``Game.moves``, whatever the search order.

Written by hand: the search is small, and it has to count what it does (nodes, cutoffs, table
hits) and work on the planner's own state type; no library offers that over arbitrary games.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Hashable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Generic, Protocol, TypeVar

S = TypeVar("S")
M = TypeVar("M")

MAX, MIN = 1, -1


class Game(Protocol[S, M]):
    def moves(self, state: S) -> Sequence[M]: ...
    def play(self, state: S, move: M) -> S: ...
    def is_terminal(self, state: S) -> bool: ...
    def value(self, state: S) -> float: ...
    def to_move(self, state: S) -> int: ...  # MAX (+1) or MIN (-1)
    def key(self, state: S) -> Hashable: ...


def _chances(game: object, state: S) -> Sequence[tuple[float, S]]:
    """A chance node's (probability, outcome) pairs; [] for a decision or a leaf (games
    without chance nodes need not define ``chances``)."""
    chances = getattr(game, "chances", None)
    return chances(state) if chances is not None else []


@dataclass
class SearchStats:
    nodes: int = 0  # nodes visited
    leaves: int = 0  # static evaluations
    cutoffs: int = 0
    table_hits: int = 0
    depth: int = 0  # deepest completed iteration
    seconds: float = 0.0
    complete: bool = False  # the last iteration reached a terminal state on every line


@dataclass(frozen=True)
class Result(Generic[M]):
    value: float
    move: M | None
    stats: SearchStats


@dataclass(frozen=True)
class Budget:
    """Stop searching after ``seconds`` or ``nodes`` (whichever first), or at ``depth``."""

    seconds: float = math.inf
    nodes: int = 2**62
    depth: int = 64


class _OutOfBudget(Exception):
    pass


def minimax(game: Game[S, M], state: S, depth: int) -> Result[M]:
    """Exhaustive minimax to ``depth`` decisions (terminal states stop earlier)."""
    stats = SearchStats()

    def rec(s: S, d: int) -> tuple[float, M | None]:
        stats.nodes += 1
        outcomes = _chances(game, s)
        if outcomes:  # expected value; a chance node takes no decision of the depth
            return sum(p * rec(c, d)[0] for p, c in outcomes), None
        if d == 0 or game.is_terminal(s):
            stats.leaves += 1
            stats.depth = max(stats.depth, depth - d)
            return game.value(s), None
        side = game.to_move(s)
        best, best_move = -math.inf * side, None
        for m in game.moves(s):
            v, _ = rec(game.play(s, m), d - 1)
            if (side == MAX and v > best) or (side == MIN and v < best):
                best, best_move = v, m
        return best, best_move

    t0 = time.perf_counter()
    value, move = rec(state, depth)
    stats.seconds = time.perf_counter() - t0  # stats.depth: the deepest line searched
    return Result(value, move, stats)


_EXACT, _LOWER, _UPPER = 0, 1, 2
_WHOLE = 2**62  # table depth of a subtree searched to its end


@dataclass
class Searcher(Generic[S, M]):
    """Alpha-beta with move ordering, a transposition table and iterative deepening.

    ``order(state, moves)`` may reorder moves (best first); the table keeps, per state key,
    the depth searched, a value with its bound type, and the best move, which is tried first
    on the next iteration.

    ``hints`` (with the table): per state key, the ``ident`` of the move an earlier search
    found best there, tried first where this search's table has no best move yet. A bout's
    decisions search overlapping trees, so the previous decision's ``bests`` order the next
    one's moves well (at a 1-s horizon 21% of minimax's nodes over a bout instead of 25%).
    """

    game: Game[S, M]
    order: Callable[[S, Sequence[M]], Sequence[M]] | None = None
    use_table: bool = True
    table: dict[Hashable, tuple[int, float, int, int]] = field(default_factory=dict)
    hints: Mapping[Hashable, Hashable] | None = None
    ident: Callable[[M], Hashable] = lambda m: m  # a move's identity across searches
    bests: dict[Hashable, Hashable] = field(default_factory=dict)  # the hints this one leaves

    def search(self, state: S, depth: int, budget: Budget | None = None,
               stats: SearchStats | None = None) -> Result[M]:
        """Alpha-beta to ``depth``; raises ``_OutOfBudget`` inside iterative deepening."""
        stats = stats if stats is not None else SearchStats()
        t0 = time.perf_counter()
        self._budget, self._t0, self._stats = budget, t0, stats
        self._cuts = 0  # leaves cut by the depth limit (not terminal)
        value, move = self._root(state, depth)
        stats.complete = self._cuts == 0
        stats.seconds = time.perf_counter() - t0
        stats.depth = max(stats.depth, depth)
        return Result(value, move, stats)

    def iterate(self, state: S, budget: Budget) -> Iterator[Result[M]]:
        """Results of depths 1, 2, ... until the budget runs out (the last is the deepest
        completed search; a caller may stop early at any time)."""
        stats = SearchStats()
        t0 = time.perf_counter()
        for depth in range(1, budget.depth + 1):
            try:
                result = self.search(state, depth, budget, stats)
            except _OutOfBudget:
                return
            stats.seconds = time.perf_counter() - t0
            yield Result(result.value, result.move, dataclasses.replace(stats))
            if stats.complete or result.move is None:
                return  # deeper iterations would search the same tree again

    def once(self, state: S, depth: int, budget: Budget) -> Result[M]:
        """One search to ``depth`` within ``budget`` (no deepening); if the budget runs out,
        the first legal move, as ``best`` answers when no iteration completed."""
        try:
            return self.search(state, depth, budget)
        except _OutOfBudget:
            moves = self.game.moves(state)
            return Result(self.game.value(state), moves[0] if moves else None, SearchStats())

    def best(self, state: S, budget: Budget) -> Result[M]:
        """The deepest completed iterative-deepening result within ``budget``."""
        results = list(self.iterate(state, budget))
        last = results[-1] if results else None
        if last is None:  # not even depth 1 fitted: answer with the first legal move
            moves = self.game.moves(state)
            return Result(self.game.value(state), moves[0] if moves else None, SearchStats())
        return last

    # -- internals
    def _tick(self) -> None:
        st, b = self._stats, self._budget
        st.nodes += 1
        if b is not None and (st.nodes >= b.nodes or (
                st.nodes % 256 == 0 and time.perf_counter() - self._t0 >= b.seconds)):
            raise _OutOfBudget

    def _ordered(self, state: S, moves: Sequence[M]) -> list[tuple[int, M]]:
        indexed = list(enumerate(moves))
        if self.order is not None:
            rank = {id(m): k for k, m in enumerate(self.order(state, moves))}
            indexed.sort(key=lambda im: rank.get(id(im[1]), len(moves)))
        if self.use_table:
            key = self.game.key(state)
            entry = self.table.get(key)
            if entry is not None and 0 <= entry[3] < len(moves):
                indexed.sort(key=lambda im: im[0] != entry[3])
            elif self.hints and (hint := self.hints.get(key)) is not None:
                indexed.sort(key=lambda im: self.ident(im[1]) != hint)
        return indexed

    def _remember(self, key: Hashable, entry: tuple[int, float, int, int],
                  moves: Sequence[M]) -> None:
        """Store ``entry`` in the table, and its best move in ``bests``."""
        self.table[key] = entry
        if entry[3] >= 0:
            self.bests[key] = self.ident(moves[entry[3]])
        else:
            self.bests.pop(key, None)

    def _root(self, state: S, depth: int) -> tuple[float, M | None]:
        self._tick()
        game = self.game
        if depth == 0 or game.is_terminal(state):
            self._stats.leaves += 1
            self._cuts += depth == 0 and not game.is_terminal(state)
            return game.value(state), None
        side = game.to_move(state)
        moves = game.moves(state)
        alpha, beta = -math.inf, math.inf
        best_idx, best_val = -1, -math.inf * side
        for idx, m in self._ordered(state, moves):
            child = game.play(state, m)
            if best_idx < 0:
                v = self._ab(child, depth - 1, alpha, beta)
            elif side == MAX:
                # A move listed earlier than the current best wins a tie: widen by one ulp.
                lo = math.nextafter(best_val, -math.inf) if idx < best_idx else best_val
                v = self._ab(child, depth - 1, lo, beta)
            else:
                hi = math.nextafter(best_val, math.inf) if idx < best_idx else best_val
                v = self._ab(child, depth - 1, alpha, hi)
            better = (v > best_val or (v == best_val and idx < best_idx)) if side == MAX else (
                v < best_val or (v == best_val and idx < best_idx))
            if best_idx < 0 or better:
                best_idx, best_val = idx, v
            if side == MAX:
                alpha = max(alpha, best_val)
            else:
                beta = min(beta, best_val)
        if self.use_table:
            self._remember(game.key(state), (depth, best_val, _EXACT, best_idx), moves)
        return best_val, moves[best_idx] if best_idx >= 0 else None

    def _ab(self, state: S, depth: int, alpha: float, beta: float) -> float:
        self._tick()
        game = self.game
        outcomes = _chances(game, state)
        if outcomes:  # expected value, each outcome searched with the full window
            return sum(p * self._ab(c, depth, -math.inf, math.inf) for p, c in outcomes)
        if game.is_terminal(state):
            self._stats.leaves += 1
            return game.value(state)
        if depth == 0:
            self._stats.leaves += 1
            self._cuts += 1
            return game.value(state)
        key = game.key(state) if self.use_table else None
        if key is not None and (entry := self.table.get(key)) is not None and entry[0] >= depth:
            d_entry, v, flag, _ = entry
            if flag == _EXACT or (flag == _LOWER and v >= beta) or (flag == _UPPER and v <= alpha):
                self._stats.table_hits += 1
                self._cuts += d_entry < _WHOLE  # that value came from a depth-limited search
                return v
        side = game.to_move(state)
        moves = game.moves(state)
        a0, b0, cuts0 = alpha, beta, self._cuts
        best, best_idx = -math.inf * side, -1
        ordered = self._ordered(state, moves)
        for k, (idx, m) in enumerate(ordered):
            v = self._ab(game.play(state, m), depth - 1, alpha, beta)
            if (side == MAX and v > best) or (side == MIN and v < best):
                best, best_idx = v, idx
            if side == MAX:
                alpha = max(alpha, best)
            else:
                beta = min(beta, best)
            if alpha >= beta:
                self._stats.cutoffs += k + 1 < len(ordered)  # only when moves are skipped
                break
        if key is not None:
            flag = _EXACT
            if best <= a0:
                flag = _UPPER
            elif best >= b0:
                flag = _LOWER
            # A subtree searched to its terminal states holds for any depth.
            self._remember(key, (depth if self._cuts > cuts0 else _WHOLE, best, flag, best_idx),
                           moves)
        return best


def alphabeta(game: Game[S, M], state: S, depth: int, *,
              order: Callable[[S, Sequence[M]], Sequence[M]] | None = None,
              use_table: bool = False) -> Result[M]:
    """One alpha-beta search to ``depth`` (no iterative deepening)."""
    return Searcher(game, order=order, use_table=use_table).search(state, depth)
