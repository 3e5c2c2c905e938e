"""The compiled engine: the planner's searches run by planner.kernel over packed states.

``CompiledPlanner`` answers like ``planner.decide.Planner`` (the reference): the same move,
the same value to 1e-9 and, for alpha-beta, the same nodes, cutoffs, table hits and depth,
because the kernel is the reference's search step by step. Its own buffers (a state per ply,
candidates per ply, the bounded transposition table) are allocated once per planner.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from planner import kernel
from planner.decide import Decision, deepens
from planner.game import CARRY_ON, SIDES, BoutGame, Move, State
from planner.library import ActionLibrary
from planner.packed import pack_game, pack_state
from planner.styles import Rules, Style

_MAX_DEPTH = kernel.MAX_DEPTH  # decisions, as the reference
_PLIES = 2 * _MAX_DEPTH + 2  # decisions and the chance nodes between them
_MEMO = 1 << 18  # nested replies remembered per bout (4 MB; a 30-s bout asks for fewer)


@dataclass(frozen=True)
class Outcome:
    """One search: the value, the chosen label (None: no move) and what it cost."""

    value: float
    label: str | None
    nodes: int
    cutoffs: int
    table_hits: int
    depth: int
    complete: bool
    seconds: float


class CompiledPlanner:
    """Decides for whichever fighter's action ends next, like ``Planner``, compiled.

    ``search``: ``alphabeta`` (ordering, table, iterative deepening under the node budget,
    as the reference) or ``minimax``.
    """

    def __init__(self, library: ActionLibrary, styles: tuple[Style, Style], rules: Rules,
                 search: str = "alphabeta", performers: tuple[str, str] = SIDES) -> None:
        from planner.decide import SEARCHES

        if search not in SEARCHES:
            raise ValueError(f"search must be one of {', '.join(SEARCHES)}, got {search!r}")
        self.model = BoutGame(library, styles, rules, performers)
        self.search, self.rules = search, rules
        self.packed = pack_game(self.model)
        self._g = self.packed.arrays
        n, m, width = len(self.packed.labels), self.packed.successors.shape[2], self.packed.width
        m += 1  # the last candidate slot of each ply is carrying on (an answer decision)
        self._carry = m - 1
        self._w = _work(width, m)
        self._stack = self._w[0]
        size = 1 << max(int(rules.table_entries) - 1, 1).bit_length()  # a power of two
        # Two tables, used in turn: a decision searches in one and reads the other, the
        # previous decision's, for hints (its best moves, tried first). Generations start at
        # -1 so that nothing is a hint before the first decision.
        self._tables = (_table(size), _table(size))
        self._ctr = np.zeros(kernel.N_COUNTERS, dtype=np.int64)
        self._frames = _frames()
        self._n = n
        self._deepen, self._minimax = kernel.deepen, kernel.minimax
        # Replies asked for and recalled (kernel.reply's memo counts them; 0 unless nested).
        self._tally = np.zeros(2, dtype=np.int64)
        if rules.opponent_model == "nested":
            # The replies' own search: its buffers, one table (no hints), its budget, and
            # the bout's replies so far (kernel.reply's memo: keys, candidate slots, and
            # how many replies were asked for and how many of them it had).
            ctl = np.array([0.0, 0.0, math.inf, 0.0, _node_limit(rules.budget_nodes),
                            float(deepens(rules))])
            memo = (np.zeros(_MEMO, dtype=np.uint64), np.full(_MEMO, -1, dtype=np.int64),
                    self._tally)
            self._w = (*self._w, (_work(width, m), _table(size), ctl,
                                  np.zeros(kernel.N_COUNTERS, dtype=np.int64), _frames(),
                                  np.zeros(7), memo))
            self._deepen, self._minimax = kernel.deepen_nested, kernel.minimax_nested

    @property
    def replies(self) -> tuple[int, int]:
        """``opponent_model`` nested: the replies its searches asked for so far, and how many
        of those the memo already had ((0, 0) under another model)."""
        return int(self._tally[0]), int(self._tally[1])

    def run(self, state: State, *, search: str | None = None, deepening: bool | None = None,
            use_table: bool = True, nodes: int | None = None,
            seconds: float | None = None, hints: bool = False) -> Outcome:
        """One decision's search from ``state`` with the decider's horizon and beam.
        ``nodes``/``seconds``/``deepening`` default to the rules' (``nodes=0``: unlimited);
        ``hints``: try first the moves the previous ``run`` found best (as bouts decide)."""
        search = search or self.search
        if deepening is None:
            deepening = deepens(self.rules)
        side = self.model.side(state)
        self._stack[0] = pack_state(state, self._n)
        t0 = time.perf_counter()
        budget_s = self.rules.budget_s if seconds is None else seconds
        ctl = np.array([state.t + self.model.styles[side].horizon_s, side,
                        t0 + budget_s if math.isfinite(budget_s) and budget_s > 0 else math.inf,
                        sum(state.a.usage) + sum(state.b.usage)], dtype=float)
        self.packed.rules[kernel.R_HORIZON_END] = ctl[kernel.CTL_HORIZON_END]
        self.packed.rules[kernel.R_T0] = state.t
        self.packed.rules[kernel.R_HALF_LIFE] = self.packed.style[side, kernel.S_HALF_LIFE]
        ctr = self._ctr
        gen = ctr[kernel.N_GEN] + 1
        ctr[:] = 0
        ctr[kernel.N_GEN], ctr[kernel.N_USE_TABLE], ctr[kernel.N_HINTS] = gen, use_table, hints
        ctr[kernel.N_BUDGET] = _node_limit(self.rules.budget_nodes if nodes is None else nodes)
        if search == "minimax":
            value = self._minimax(self._w, self._g, ctl, ctr, self._frames, _MAX_DEPTH)
            return Outcome(value, self._label(side, int(self._w[6][0])), int(ctr[kernel.N_NODES]),
                           0, 0, int(ctr[kernel.N_DEEPEST]), True, time.perf_counter() - t0)
        out = np.zeros(7)
        table, previous = self._tables[gen % 2], self._tables[(gen - 1) % 2]
        done = self._deepen(self._w, self._g, table, previous, ctl, ctr, self._frames, out,
                             _MAX_DEPTH, deepening)
        seconds_used = time.perf_counter() - t0
        if not done and not deepening:  # as the reference: the deepest search that fits
            return self.run(state, search=search, deepening=True, use_table=use_table,
                            nodes=nodes, seconds=seconds, hints=hints)  # hinted by this one
        if not done:  # not even depth 1 fitted: the first legal move, as the reference
            kernel.first_move(self._w, self._g, ctl)
            return Outcome(state.score, self._label(side, 0), 0, 0, 0, 0, False, seconds_used)
        return Outcome(float(out[0]), self._label(side, int(out[1])), int(out[2]), int(out[3]),
                       int(out[4]), int(out[5]), bool(out[6]), seconds_used)

    def _label(self, side: int, position: int) -> str | None:
        """The label of the move at ``position`` in the root's move list."""
        if position < 0:
            return None
        j = int(self._w[3][0, position])
        if j == self._carry:
            return CARRY_ON
        cur = int(self._stack[0, kernel.BODY + kernel.BODY_WIDTH * side + kernel.LABEL])
        return self.packed.labels[int(self.packed.successors[side, cur, j])]

    def decide(self, state: State) -> tuple[Move, Decision]:
        result = self.run(state, hints=self.rules.hints)
        if result.label is None:
            raise RuntimeError(f"no move found at t={state.t:.3f} s")
        move = self.model.for_decision(state).choose(state, result.label)
        return move, Decision(SIDES[self.model.side(state)], state.t, result.label, result.value,
                              result.nodes, result.cutoffs, result.table_hits, result.depth,
                              result.complete, result.seconds)


def _node_limit(nodes: int) -> int:
    """A node budget as the kernel counts it: ``nodes``, 0 meaning unlimited."""
    return nodes if nodes > 0 else 2**62


def _work(width: int, m: int) -> tuple[np.ndarray, ...]:
    """One search's buffers: a state per ply, its candidates, its decision's facts, the moves
    kept and their order, the screen's flags, the chosen move, a key's scratch row."""
    return (np.zeros((_PLIES, width)), np.zeros((_PLIES, m, kernel.N_CAND)),
            np.zeros((_PLIES, kernel.N_META)), np.zeros((_PLIES, m), dtype=np.int64),
            np.zeros((_PLIES, m), dtype=np.int64), np.zeros(2 * m, dtype=np.bool_),
            np.zeros(1, dtype=np.int64), np.zeros(width))


def _table(size: int) -> tuple[np.ndarray, ...]:
    """A transposition table of ``size`` slots (kernel.TB_*): one 64-byte row a slot, on a
    cache line of its own, as int64 (generation -1: none yet), uint64 (the key) and float64
    (the value) views of the same memory."""
    raw = np.zeros(size * kernel.TB_WIDTH + 8, dtype=np.int64)
    skip = (-raw.ctypes.data % 64) // 8  # rows start at a 64-byte boundary
    ints = raw[skip:skip + size * kernel.TB_WIDTH].reshape(size, kernel.TB_WIDTH)
    ints[:, kernel.TB_GEN] = -1
    return ints, ints.view(np.uint64), ints.view(np.float64)


def _frames() -> tuple[np.ndarray, ...]:
    """A search's frames, one per ply (kernel's ff, fi and keys)."""
    return (np.zeros((_PLIES, 6)), np.zeros((_PLIES, 6), dtype=np.int64),
            np.zeros(_PLIES, dtype=np.uint64))
